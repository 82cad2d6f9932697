<?xml version="1.0"?>
<!-- A test fixture: one revolute joint about y carrying a 1 kg point-like bob 0.5 m out
     along x, so at q = 0 the arm is horizontal and falls under gravity (−z). Its
     velocity limit (0.5 rad/s) is far below the free-fall speed √(2 g / l) ≈ 6.3 rad/s
     at the bottom. -->
<robot name="slow-pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="swing" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" velocity="0.5" effort="50"/>
  </joint>
</robot>
