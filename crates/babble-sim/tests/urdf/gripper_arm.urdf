<?xml version="1.0"?>
<!-- babble test arm: four revolute joints in a Panda-like layout (numbers are babble's own), a fixed
     hand and two prismatic fingers (0 to 0.04 m) off the chain to `hand`. -->
<robot name="gripper_arm">
  <link name="link0">
    <inertial>
      <origin xyz="-0.03 0 0.05" rpy="0 0 0"/>
      <mass value="2.9"/>
      <inertia ixx="0.012" ixy="0" ixz="0.001" iyy="0.015" iyz="0" izz="0.013"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.03 -0.07" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.016" iyz="0.002" izz="0.006"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.175"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 -0.07 0.03" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.016" ixy="0" ixz="0" iyy="0.006" iyz="-0.002" izz="0.017"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.76" upper="1.76" effort="87" velocity="2.175"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.04 0.03 -0.07" rpy="0.2 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.008" ixy="-0.001" ixz="0.001" iyy="0.009" iyz="0.001" izz="0.004"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="87" velocity="2.175"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="-0.04 0.05 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.008" ixy="0.001" ixz="0.001" iyy="0.004" iyz="-0.001" izz="0.009"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.07" upper="-0.07" effort="87" velocity="2.175"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0017"/>
    </inertial>
  </link>
  <joint name="hand_joint" type="fixed">
    <parent link="link4"/>
    <child link="hand"/>
    <origin xyz="0 0 0.2" rpy="0 0 -0.785398163397"/>
  </joint>
  <link name="leftfinger">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.4e-05" ixy="0" ixz="0" iyy="2.4e-05" iyz="0" izz="8e-06"/>
    </inertial>
  </link>
  <joint name="finger_joint_left" type="prismatic">
    <parent link="hand"/>
    <child link="leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="rightfinger">
    <inertial>
      <origin xyz="0 -0.01 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.4e-05" ixy="0" ixz="0" iyy="2.4e-05" iyz="0" izz="8e-06"/>
    </inertial>
  </link>
  <joint name="finger_joint_right" type="prismatic">
    <parent link="hand"/>
    <child link="rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 3.14159265359"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
</robot>
