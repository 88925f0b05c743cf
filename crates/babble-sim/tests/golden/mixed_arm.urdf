<?xml version="1.0"?>
<!-- A 5-DOF test arm for the loader and the dynamics: unaligned axes, a prismatic joint, a
     massive link behind a fixed joint (merged), offset centres of mass and rotated inertias. -->
<robot name="mixed_arm">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.02 -0.01 0.10" rpy="0.1 0.2 0.3"/><mass value="2.0"/>
      <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0005" izz="0.01"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.15 0.0 0.01" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.021"/></inertial>
  </link>
  <link name="l2_bracket">
    <inertial><origin xyz="0.0 0.03 0.0" rpy="0.4 -0.3 0.2"/><mass value="0.7"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.003" iyz="0.0002" izz="0.0015"/></inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.0 0.0 0.12" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="l4">
    <inertial><origin xyz="0.05 0.02 0.0" rpy="0 0.5 0"/><mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0.0001" iyy="0.0015" iyz="0" izz="0.0012"/></inertial>
  </link>
  <link name="l5">
    <inertial><origin xyz="0.0 0.0 0.04" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/></inertial>
  </link>
  <link name="ee_link"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.0 0.05 0.2" rpy="0.3 0 0"/><axis xyz="0 1 0.2"/><limit lower="-1.5" upper="1.5" effort="50" velocity="3"/></joint>
  <joint name="j2_fixed" type="fixed"><parent link="l2"/><child link="l2_bracket"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.3 -0.4"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2_bracket"/><child link="l3"/>
    <origin xyz="0.02 0 0" rpy="0 1.2 0"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.2" effort="100" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.25" rpy="-0.5 0.1 0"/><axis xyz="1 0.3 -0.2"/><limit lower="-2.0" upper="2.0" effort="20" velocity="3"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0.1 0 0" rpy="0 0 0.7"/><axis xyz="0 0 1"/><limit lower="-2.0" upper="2.0" effort="20" velocity="3"/></joint>
  <joint name="ee_fixed" type="fixed"><parent link="l5"/><child link="ee_link"/>
    <origin xyz="0.0 0.01 0.08" rpy="0.1 0.2 0.3"/></joint>
</robot>
