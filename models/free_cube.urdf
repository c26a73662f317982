<?xml version="1.0"?>
<!-- Free-flying cube (§2.6, §5): a 0.2 m cube of 1 kg with uniform density, I = m a² / 6 about each axis.
     A URDF cannot declare the floating root: robokit.load("free_cube") adds the free-flyer joint. -->
<robot name="free_cube">
  <link name="cube">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00666667" ixy="0" ixz="0" iyy="0.00666667" iyz="0" izz="0.00666667"/>
    </inertial>
    <visual>
      <geometry><box size="0.2 0.2 0.2"/></geometry>
      <material name="cube_color"><color rgba="0.2 0.6 0.9 1"/></material>
    </visual>
    <collision>
      <geometry><box size="0.2 0.2 0.2"/></geometry>
    </collision>
  </link>
</robot>
