<?xml version="1.0"?>
<!--
  PUMA 560 with a touch probe, for planar-constraint calibration.

  Kinematics: the paper's nominal parameters (Craig's standard DH, see
  ../shared/paper-notes.md), a2 = 431.8 mm, d3 = 149.09 mm, a3 = -20.32 mm,
  d4 = 433.07 mm, twists -90/0/90/-90/90 deg. Every joint axis is the local z.
  Base frame (base_link) = the paper's frame {0}: the intersection of axes 1
  and 2, z up along axis 1. Units: metres and radians.

  Collision geometry: simple boxes and cylinders in each link's frame; the
  pedestal is the base link's column below the shoulder. The visuals are the
  same shapes (so RViz and Foxglove's URDF layer draw the arm). The probe is a
  housing and a 1 mm stylus shaft on link 6, ending in a 3 mm ruby ball whose
  centre is the probe_tip frame (0.200 m along the flange z axis).
  Checks: q = 0 puts the ball centre at (0.41148, 0.14909, 0.63307);
  q = (0, -90, 90, 0, 0, 0) deg at (-0.02032, 0.14909, 1.06487).
-->
<robot name="puma560">
  <link name="base_link">
    <!-- pedestal column, floor (z = -0.75) to just below the trunk -->
    <visual>
      <origin xyz="0 0 -0.465" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.57"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.465" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.57"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" effort="100" velocity="2.0"/>
  </joint>
  <link name="link1">
    <!-- trunk and shoulder housing, turning about axis 1 -->
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.25"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.25"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" effort="100" velocity="2.0"/>
  </joint>
  <link name="link2">
    <!-- upper arm, shoulder to elbow along x, offset along axis 2 -->
    <visual>
      <origin xyz="0.2159 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.57 0.12 0.08"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.2159 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.57 0.12 0.08"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <origin xyz="0.4318 0 0.14909" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" effort="100" velocity="2.0"/>
  </joint>
  <link name="link3">
    <!-- elbow housing -->
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint4" type="revolute">
    <origin xyz="-0.02032 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9198621771937625" upper="2.9670597283903604" effort="50" velocity="4.0"/>
  </joint>
  <link name="link4">
    <!-- forearm along axis 4 -->
    <visual>
      <origin xyz="0 0 0.215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.33"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.33"/></geometry>
    </collision>
  </link>

  <joint name="joint5" type="revolute">
    <origin xyz="0 0 0.43307" rpy="-1.5707963267948966 0 0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" effort="20" velocity="4.0"/>
  </joint>
  <link name="link5">
    <!-- wrist housing around axis 5 -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" effort="20" velocity="4.0"/>
  </joint>
  <link name="link6">
    <!-- flange -->
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link6"/>
    <child link="probe"/>
  </joint>
  <link name="probe">
    <!-- probe housing -->
    <visual>
      <origin xyz="0 0 0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.065"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.065"/></geometry>
    </collision>
    <!-- stylus shaft, thinner than the ball so the ball always touches first -->
    <visual>
      <origin xyz="0 0 0.16975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.001" length="0.0595"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.16975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.001" length="0.0595"/></geometry>
    </collision>
  </link>

  <joint name="tip_joint" type="fixed">
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <parent link="probe"/>
    <child link="probe_tip"/>
  </joint>
  <link name="probe_tip">
    <!-- ruby ball, 3 mm diameter, centred on the probe_tip frame -->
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
