<?xml version="1.0"?>
<!-- ACTOROID right arm of Takahashi thesis sec. 2.3.1 (Table 2.1 DH read in the MODIFIED
     (Craig) convention T_i = Rx(alpha_i) Tx(a_i) Rz(theta_i + q_i) Tz(d_i); Table 2.2 links:
     1.0 kg, centre of mass at the link origin, identity inertia). Each revolute joint origin is
     Rx(alpha) Tx(a) Tz(d) Rz(theta) (Tz and Rz commute), axis z. The fixed joint RARM_BASE_FIXED
     (rpy 0 pi 0) turns the DH base so that the straight arm at q = 0 hangs along -z of base_link
     (x forward, y left, z up), the shoulder 0.171 m to the right (-y). Gravity: -9.81 m/s^2 along z.
     Joint passive terms (sec. 2.3.1): <dynamics damping="d" friction="c"/> and the babble extension
     <babble_stiffness value="k" rest="q0"/> (spring torque -k (q - q0), Nm/rad). effort (torque
     limit, 200 Nm) and velocity (10 rad/s, not enforced) are not given in the thesis. -->
<robot name="actoroid_right_arm">
  <link name="base_link"/>
  <link name="RARM_DH_BASE"/>
  <joint name="RARM_BASE_FIXED" type="fixed">
    <parent link="base_link"/>
    <child link="RARM_DH_BASE"/>
    <origin xyz="0 0 0" rpy="0 3.141592653589793 0"/>
  </joint>
  <link name="RARM_LINK0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_SHOULDER_P" type="revolute">
    <parent link="RARM_DH_BASE"/>
    <child link="RARM_LINK0"/>
    <origin xyz="0.0 -0.171 0.0" rpy="1.5707963267948966 -1.5707963267948966 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8726646259971648" upper="3.141592653589793" effort="200.0" velocity="10.0"/>
    <dynamics damping="10.0" friction="10.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_SHOULDER_R" type="revolute">
    <parent link="RARM_LINK0"/>
    <child link="RARM_LINK1"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -1.5707963267948966 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5235987755982988" upper="2.443460952792061" effort="200.0" velocity="10.0"/>
    <dynamics damping="10.0" friction="10.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_SHOULDER_Y" type="revolute">
    <parent link="RARM_LINK1"/>
    <child link="RARM_LINK2"/>
    <origin xyz="0.0 -0.273 0.0" rpy="1.5707963267948966 -1.5707963267948966 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3962634015954636" upper="1.9198621771937625" effort="200.0" velocity="10.0"/>
    <dynamics damping="10.0" friction="10.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_ELBOW" type="revolute">
    <parent link="RARM_LINK2"/>
    <child link="RARM_LINK3"/>
    <origin xyz="-0.009 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.530727415391778" effort="200.0" velocity="10.0"/>
    <dynamics damping="10.0" friction="10.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_WRIST_Y" type="revolute">
    <parent link="RARM_LINK3"/>
    <child link="RARM_LINK4"/>
    <origin xyz="0.0 0.24 0.0" rpy="-1.5707963267948966 1.5707963267948966 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4835298641951802" upper="1.5707963267948966" effort="200.0" velocity="10.0"/>
    <dynamics damping="50.0" friction="50.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_WRIST_P" type="revolute">
    <parent link="RARM_LINK4"/>
    <child link="RARM_LINK5"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4835298641951802" upper="1.4835298641951802" effort="200.0" velocity="10.0"/>
    <dynamics damping="50.0" friction="50.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="RARM_LINK6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="RARM_WRIST_R" type="revolute">
    <parent link="RARM_LINK5"/>
    <child link="RARM_LINK6"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9599310885968813" upper="0.2617993877991494" effort="200.0" velocity="10.0"/>
    <dynamics damping="50.0" friction="50.0"/>
    <babble_stiffness value="0.2" rest="0.0"/>
  </joint>
  <link name="ee_link"/>
  <joint name="RARM_EE_FIXED" type="fixed">
    <parent link="RARM_LINK6"/>
    <child link="ee_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
