<?xml version="1.0"?>
<!-- babble test arm: a double pendulum on a fixed base frame, joint1 continuous and joint2 revolute
     with a <limit> that gives no range (lower = upper = 0, as urdfdom reads a missing range). -->
<robot name="double_pendulum_free">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.021" ixy="0" ixz="0" iyy="0.021" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.02 0.25" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.017" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.1 0.5" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="10"/>
  </joint>
</robot>
