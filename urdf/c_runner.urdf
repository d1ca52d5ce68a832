<?xml version="1.0"?>
<!--
  seawalk's C-Runner-like planar biped (sagittal plane, x forward, z up,
  all joints about +y). Not DLR's CAD data: link lengths, masses and
  inertias are seawalk's own choice, made so that the published figures hold
  (README "The robot"): total mass 67 kg, CoM height about 0.94 m in the
  nominal walking posture, link-side hip inertia about 2.7 kg m^2.
  The trunk frame sits on the hip axis. Each foot carries a fixed sole frame
  (l_sole / r_sole) on the ground plane below the ankle; the foot's heel/toe
  extent along the sole is its collision box.
  SEA data (stiffness, motor inertia, limits, gains) live in c_runner.toml.
-->
<robot name="c_runner">
  <link name="trunk">
    <inertial>
      <origin xyz="0.0 0.0 0.28" rpy="0 0 0"/>
      <mass value="37.0"/>
      <inertia ixx="1.60" ixy="0" ixz="0" iyy="1.90" iyz="0" izz="0.70"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 0.35" rpy="0 0 0"/>
      <geometry><box size="0.20 0.30 0.70"/></geometry>
    </collision>
  </link>

  <!-- left leg -->
  <joint name="l_hip" type="revolute">
    <parent link="trunk"/>
    <child link="l_thigh"/>
    <origin xyz="0.0 0.10 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.0" effort="200" velocity="10"/>
  </joint>
  <link name="l_thigh">
    <inertial>
      <origin xyz="0.0 0.0 -0.14" rpy="0 0 0"/>
      <mass value="10.5"/>
      <inertia ixx="0.22" ixy="0" ixz="0" iyy="0.22" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="2.4" effort="200" velocity="10"/>
  </joint>
  <link name="l_shank">
    <inertial>
      <origin xyz="0.0 0.0 -0.20" rpy="0 0 0"/>
      <mass value="3.3"/>
      <inertia ixx="0.075" ixy="0" ixz="0" iyy="0.075" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="l_ankle" type="revolute">
    <parent link="l_shank"/>
    <child link="l_foot"/>
    <origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.9" upper="0.9" effort="200" velocity="10"/>
  </joint>
  <link name="l_foot">
    <inertial>
      <origin xyz="0.04 0.0 -0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0.0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.26 0.10 0.02"/></geometry>
    </collision>
  </link>
  <joint name="l_sole_fixed" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0.0 0.0 -0.08" rpy="0 0 0"/>
  </joint>
  <link name="l_sole"/>

  <!-- right leg -->
  <joint name="r_hip" type="revolute">
    <parent link="trunk"/>
    <child link="r_thigh"/>
    <origin xyz="0.0 -0.10 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.0" effort="200" velocity="10"/>
  </joint>
  <link name="r_thigh">
    <inertial>
      <origin xyz="0.0 0.0 -0.14" rpy="0 0 0"/>
      <mass value="10.5"/>
      <inertia ixx="0.22" ixy="0" ixz="0" iyy="0.22" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="2.4" effort="200" velocity="10"/>
  </joint>
  <link name="r_shank">
    <inertial>
      <origin xyz="0.0 0.0 -0.20" rpy="0 0 0"/>
      <mass value="3.3"/>
      <inertia ixx="0.075" ixy="0" ixz="0" iyy="0.075" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="r_ankle" type="revolute">
    <parent link="r_shank"/>
    <child link="r_foot"/>
    <origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.9" upper="0.9" effort="200" velocity="10"/>
  </joint>
  <link name="r_foot">
    <inertial>
      <origin xyz="0.04 0.0 -0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0.0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.26 0.10 0.02"/></geometry>
    </collision>
  </link>
  <joint name="r_sole_fixed" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0.0 0.0 -0.08" rpy="0 0 0"/>
  </joint>
  <link name="r_sole"/>
</robot>
