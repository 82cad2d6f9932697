<?xml version="1.0"?>
<!-- quanser4 (seed 000) qarm, written by hilo model urdf. z up, gravity -z. -->
<robot name="quanser4-qarm">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0018" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="waist" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00027" ixy="0" ixz="0" iyy="0.00626" iyz="0" izz="0.00626"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00215" ixy="0" ixz="0" iyy="0.00215" iyz="0" izz="0.000125"/>
    </inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00016" ixy="0" ixz="0" iyy="0.00016" iyz="0" izz="0.0000675"/>
    </inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="payload_joint" type="fixed">
    <parent link="link4"/>
    <child link="payload"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
  </joint>
</robot>
