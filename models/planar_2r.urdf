<?xml version="1.0"?>
<!-- Planar 2R arm of the course notes (§3.1, §3.2): 2 revolute joints about y, so the arm moves in the
     x-z plane (the vertical plane: gravity −z acts in it). At q = 0 the arm is stretched along +x.
     Link lengths [1.0, 0.8] m, masses [1.0, 0.8] kg, each a uniform solid cylinder of radius 0.025 m.
     The frame "ee" is the tip of the last link. -->
<robot name="planar_2r">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.12"/></geometry>
      <material name="base_color"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>
  </joint>
  <link name="link1">
    <!-- uniform solid cylinder: mass 1.0 kg, length 1.0 m, radius 0.025 m, centre of mass at mid-length -->
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0003125" ixy="0" ixz="0" iyy="0.0834896" iyz="0" izz="0.0834896"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="1.0"/></geometry>
      <material name="link1_color"><color rgba="0.85 0.35 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="5"/>
  </joint>
  <link name="link2">
    <!-- uniform solid cylinder: mass 0.8 kg, length 0.8 m, radius 0.025 m, centre of mass at mid-length -->
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.0427917" iyz="0" izz="0.0427917"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.8"/></geometry>
      <material name="link2_color"><color rgba="0.1 0.45 0.85 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.8"/></geometry>
    </collision>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
