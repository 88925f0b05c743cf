<?xml version="1.0"?>
<!-- babble test arm: six revolute joints in a UR5-like layout (numbers are babble's own),
     a fixed world->base frame, a fixed sensor frame on the base and a fixed tool frame `ee_link`. -->
<robot name="six_axis_tool">
  <link name="world"/>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0072"/>
    </inertial>
  </link>
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.1 -0.2 0.5" rpy="0 0 0.7"/>
  </joint>
  <link name="base_sensor"/>
  <joint name="base_sensor_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_sensor"/>
    <origin xyz="0.05 0 0.01" rpy="0 0 3.14159265359"/>
  </joint>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0103" ixy="0" ixz="0" iyy="0.0103" iyz="0" izz="0.0067"/>
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <mass value="8.4"/>
      <inertia ixx="0.227" ixy="0" ixz="0" iyy="0.227" iyz="0" izz="0.0151"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.136 0" rpy="0 1.5707963267949 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.0494" ixy="0.001" ixz="0" iyy="0.0494" iyz="0" izz="0.0041"/>
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 -0.12 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_1">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0.1 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0021"/>
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_1"/>
    <origin xyz="0 0 0.392" rpy="0 1.5707963267949 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_2">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0021"/>
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_3">
    <inertial>
      <origin xyz="0 0.07 0" rpy="1.5707963267949 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00013"/>
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2"/>
    <child link="wrist_3"/>
    <origin xyz="0 0 0.095" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="ee_link">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3"/>
    <child link="ee_link"/>
    <origin xyz="0 0.082 0" rpy="0 0 1.5707963267949"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed">
    <parent link="wrist_3"/>
    <child link="tool0"/>
    <origin xyz="0 0.082 0" rpy="-1.5707963267949 0 0"/>
  </joint>
</robot>
