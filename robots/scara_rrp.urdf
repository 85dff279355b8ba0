<?xml version="1.0"?>
<!--
  3-DOF RRP SCARA with a touch probe, for the paper's single-plate example
  (section 3.2: with the plate normal along x, the prismatic joint offset is
  unobservable). Units: metres and radians.

  Base frame at the top of the pedestal on axis 1, z up. Links of 0.35 m and
  0.30 m; joint 3 is a vertical quill moving down (axis -z), 0 to 0.15 m. The
  probe is a 1 mm stylus hanging 0.15 m below the quill, ending in a 3 mm ball
  whose centre is probe_tip. At q = 0 the ball centre is at (0.65, 0, -0.25).
  The visuals are the collision shapes.
-->
<robot name="scara_rrp">
  <link name="base_link">
    <!-- pedestal column -->
    <visual>
      <origin xyz="0 0 -0.33" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.33" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6179938779914944" upper="2.6179938779914944" effort="100" velocity="3.0"/>
  </joint>
  <link name="link1">
    <visual>
      <origin xyz="0.175 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.43 0.08 0.04"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.175 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.43 0.08 0.04"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.530727415391778" upper="2.530727415391778" effort="100" velocity="3.0"/>
  </joint>
  <link name="link2">
    <visual>
      <origin xyz="0.15 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.38 0.07 0.04"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.15 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.38 0.07 0.04"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="prismatic">
    <origin xyz="0.30 0 -0.05" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.15" effort="100" velocity="0.5"/>
  </joint>
  <link name="link3">
    <!-- quill, sticking up through the arm -->
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.3"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.3"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <parent link="link3"/>
    <child link="probe"/>
  </joint>
  <link name="probe">
    <!-- stylus shaft, thinner than the ball -->
    <visual>
      <origin xyz="0 0 -0.07425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.001" length="0.1485"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.07425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.001" length="0.1485"/></geometry>
    </collision>
  </link>

  <joint name="tip_joint" type="fixed">
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <parent link="probe"/>
    <child link="probe_tip"/>
  </joint>
  <link name="probe_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0015"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0015"/></geometry>
    </collision>
  </link>
</robot>
