<?xml version="1.0"?>
<!-- Compound double pendulum (§5): two uniform rods of 1 m and 1 kg (radius 0.02 m) hanging along −z from
     the origin, joints about y ("continuous": no limits). q = 0 hangs straight down. The frame "tip" is the
     end of the second rod. Pinocchio models a URDF "continuous" joint with cos/sin coordinates (nq = 4, nv = 2). -->
<robot name="planar_double_pendulum">
  <link name="base_link"/>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>
  </joint>
  <link name="link1">
    <!-- uniform solid cylinder: mass 1.0 kg, length 1.0 m, radius 0.02 m, centre of mass at mid-length -->
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0834333" ixy="0" ixz="0" iyy="0.0834333" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="link1_color"><color rgba="0.85 0.35 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>
  </joint>
  <link name="link2">
    <!-- uniform solid cylinder: mass 1.0 kg, length 1.0 m, radius 0.02 m, centre of mass at mid-length -->
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0834333" ixy="0" ixz="0" iyy="0.0834333" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="link2_color"><color rgba="0.1 0.45 0.85 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="tip_fixed_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
