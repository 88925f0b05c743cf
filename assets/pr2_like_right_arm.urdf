<?xml version="1.0"?>
<!-- A PR2-like 7-DOF right arm for the drawer task of Takahashi thesis sec. 2.4 (the PR2
     hardware experiment). babble has no PR2: this model STANDS IN FOR THE HARDWARE.
     Joint order and axes follow the PR2 (pr2_description): shoulder pan (z), shoulder lift (y),
     upper-arm roll (x), elbow flex (y), forearm roll (x), wrist flex (y), wrist roll (x).
     Lengths: shoulder pan -> lift 0.100 m, upper arm (shoulder lift -> elbow flex) 0.400 m,
     forearm (elbow flex -> wrist flex) 0.321 m, wrist roll -> tool point 0.180 m.
     Masses and centres of mass are rounded from the public pr2_description; rotational
     inertias are diagonal approximations of its values. Joint limits are the PR2 right arm's;
     the two continuous roll joints (forearm roll, wrist roll) are given +-pi so that every
     joint-angle channel has a finite range for the fixed [0.1, 0.9] scaling. Viscous damping is
     the pr2_description <dynamics damping>; Coulomb friction 0 (pr2_description gives none).
     The passive spring counterbalance of shoulder lift, upper-arm roll and elbow flex (sec. 2.4.1)
     is NOT in this file (URDF has no such element): babble-lab's tasks::pr2::Counterbalance adds
     it as a joint torque derived from a potential. Root frame: torso (x forward, y left, z up),
     the shoulder 0.188 m to the right; gravity -9.81 m/s^2 along z. -->
<robot name="pr2_like_right_arm">
  <link name="torso_link"/>
  <link name="r_shoulder_pan_link">
    <inertial>
      <origin xyz="-0.0012 0.0245 -0.0982" rpy="0 0 0"/>
      <mass value="25.8"/>
      <inertia ixx="0.866" ixy="0.0" ixz="0.0" iyy="0.874" iyz="0.0" izz="0.273"/>
    </inertial>
  </link>
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0.0 -0.188 0.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2853981634" upper="0.7146018366" effort="30.0" velocity="2.088"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="r_shoulder_lift_link">
    <inertial>
      <origin xyz="0.0220 -0.0266 -0.0313" rpy="0 0 0"/>
      <mass value="2.75"/>
      <inertia ixx="0.0210" ixy="0.0" ixz="0.0" iyy="0.0212" iyz="0.0" izz="0.0197"/>
    </inertial>
  </link>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30.0" velocity="2.082"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="r_upper_arm_link">
    <inertial>
      <origin xyz="0.2140 -0.0162 -0.0002" rpy="0 0 0"/>
      <mass value="6.12"/>
      <inertia ixx="0.0254" ixy="0.0" ixz="0.0" iyy="0.0866" iyz="0.0" izz="0.0868"/>
    </inertial>
  </link>
  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" effort="30.0" velocity="3.27"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_elbow_flex_link">
    <inertial>
      <origin xyz="0.0101 0.0003 -0.0121" rpy="0 0 0"/>
      <mass value="1.90"/>
      <inertia ixx="0.0035" ixy="0.0" ixz="0.0" iyy="0.0044" iyz="0.0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30.0" velocity="3.3"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_forearm_link">
    <inertial>
      <origin xyz="0.1796 -0.0002 -0.0087" rpy="0 0 0"/>
      <mass value="2.68"/>
      <inertia ixx="0.0036" ixy="0.0" ixz="0.0" iyy="0.0150" iyz="0.0" izz="0.0165"/>
    </inertial>
  </link>
  <joint name="r_forearm_roll_joint" type="revolute">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="30.0" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_wrist_flex_link">
    <inertial>
      <origin xyz="-0.0016 0.0 -0.0008" rpy="0 0 0"/>
      <mass value="0.61"/>
      <inertia ixx="0.00065" ixy="0.0" ixz="0.0" iyy="0.00020" iyz="0.0" izz="0.00064"/>
    </inertial>
  </link>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10.0" velocity="3.078"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_wrist_roll_link">
    <inertial>
      <origin xyz="0.0662 0.0005 -0.0012" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.0010" ixy="0.0" ixz="0.0" iyy="0.0016" iyz="0.0" izz="0.0014"/>
    </inertial>
  </link>
  <joint name="r_wrist_roll_joint" type="revolute">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10.0" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="ee_link"/>
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="ee_link"/>
    <origin xyz="0.18 0.0 0.0" rpy="0 0 0"/>
  </joint>
</robot>
