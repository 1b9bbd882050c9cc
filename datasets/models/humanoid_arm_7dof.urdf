<?xml version="1.0"?>
<!--
  oac humanoid_arm_7dof: a human-sized right arm on a fixed trunk (paper 01, throwing).

  Units SI (m, kg, rad). Generated from Winter's anthropometry for a 1.75 m, 75 kg adult;
  see docs/models.md for the segment table, the joint conventions and the sources of the
  ranges of motion.
  Neutral pose (all joints 0): standing, arms hanging at the sides, palms facing the
  thighs, thumbs forward. Body frame: x forward, y left, z up; every link frame is
  parallel to it at the neutral pose. Right side r_, left side l_. Positive joint angles:
  flexion, abduction, internal rotation, pronation, palmar flexion, radial deviation,
  dorsiflexion, on both sides (left axes are the mirrored right axes).
  3-DOF joints are flex (y) -> abd (x) -> rot (z, along the segment) through massless links.
  Markers: links marker_<name> on fixed joints (no geometry).

  Root link `base`: frame at the pelvis (midpoint of the hip joint centres, 0.9275 m above
  the floor when standing); the shoulder joint centre is at (0, -0.2266, 0.5040) in it.
  7 revolute joints: shoulder_flex, shoulder_abd, shoulder_rot, elbow_flex, wrist_pron,
  wrist_flex, wrist_dev.
-->
<robot name="oac_humanoid_arm_7dof">
  <material name="body"><color rgba="0.85 0.65 0.5 1"/></material>
  <material name="trunk"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="head"><color rgba="0.9 0.7 0.55 1"/></material>

  <!-- fixed trunk (pelvis to shoulders), 37.275 kg (0.497 M); frame at the pelvis -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.252" rpy="0 0 0"/>
      <mass value="37.275"/>
      <inertia ixx="1.40626" ixy="0" ixz="0" iyy="1.2425" iyz="0" izz="0.412262"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32025 0.2"/></geometry>
      <material name="trunk"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.295" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3045 0.35"/></geometry>
      <material name="trunk"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.47" rpy="1.570796 0 0"/>
      <geometry><capsule radius="0.06" length="0.23"/></geometry>
      <material name="trunk"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32025 0.2"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.295" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3045 0.35"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.47" rpy="1.570796 0 0"/>
      <geometry><capsule radius="0.06" length="0.23"/></geometry>
    </collision>
  </link>

  <!-- massless intermediate link of the shoulder -->
  <link name="shoulder_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- shoulder: flexion (+) / extension about the body y axis; then abduction, then axial rotation (singular only at |abduction| = 90 deg) -->
  <joint name="shoulder_flex" type="revolute">
    <parent link="base"/>
    <child link="shoulder_flex_link"/>
    <origin xyz="0 -0.226625 0.504" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- massless intermediate link of the shoulder -->
  <link name="shoulder_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- abduction (+) / adduction about the flexed frame's x axis -->
  <joint name="shoulder_abd" type="revolute">
    <parent link="shoulder_flex_link"/>
    <child link="shoulder_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523599" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- upper arm: 0.186 H = 0.3255 m, 2.100 kg (0.028 M) -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.141918" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.0230692" ixy="0" ixz="0" iyy="0.0230692" iyz="0" izz="0.00212625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.16275" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.3255"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.16275" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.3255"/></geometry>
    </collision>
  </link>
  <!-- internal (+) / external rotation about the upper arm's long axis (z) -->
  <joint name="shoulder_rot" type="revolute">
    <parent link="shoulder_abd_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.22173" effort="60" velocity="50"/>
  </joint>

  <!-- forearm: 0.146 H = 0.2555 m, 1.200 kg (0.016 M) -->
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.109865" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00719198" ixy="0" ixz="0" iyy="0.00719198" iyz="0" izz="0.0008214"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.12775" rpy="0 0 0"/>
      <geometry><capsule radius="0.037" length="0.2555"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.12775" rpy="0 0 0"/>
      <geometry><capsule radius="0.037" length="0.2555"/></geometry>
    </collision>
  </link>
  <!-- elbow flexion (+) about y -->
  <joint name="elbow_flex" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.3255" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.087266" upper="2.617994" effort="70" velocity="40"/>
  </joint>

  <!-- massless intermediate link of the wrist -->
  <link name="wrist_pron_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- forearm pronation (+) / supination about the forearm's long axis; 0 = palm facing the thigh (thumb forward), placed at the wrist centre -->
  <joint name="wrist_pron" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_pron_link"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.396263" upper="1.396263" effort="10" velocity="40"/>
  </joint>

  <!-- massless intermediate link of the wrist -->
  <link name="wrist_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- wrist palmar flexion (+) / extension about x (normal to the thumb-little finger plane) -->
  <joint name="wrist_flex" type="revolute">
    <parent link="wrist_pron_link"/>
    <child link="wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.22173" upper="1.396263" effort="15" velocity="30"/>
  </joint>

  <!-- hand: 0.108 H = 0.1890 m (palm 0.1096 + fingers 0.0794, grasp-ready), 0.450 kg (0.006 M) -->
  <link name="hand">
    <inertial>
      <origin xyz="0 0 -0.055468" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.000476985" ixy="0" ixz="0" iyy="0.00033389" iyz="0" izz="0.000238493"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
      <geometry><box size="0.08505 0.03 0.10962"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0.006787 -0.128268" rpy="0.349066 0 0"/>
      <geometry><box size="0.080797 0.02 0.03969"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0.027607 -0.160949" rpy="0.785398 0 0"/>
      <geometry><box size="0.076545 0.018 0.03969"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0.05587 0.024856 -0.057258" rpy="-2.71002 0.58151 -1.877138"/>
      <geometry><capsule radius="0.011" length="0.085"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
      <geometry><box size="0.08505 0.03 0.10962"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.006787 -0.128268" rpy="0.349066 0 0"/>
      <geometry><box size="0.080797 0.02 0.03969"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.027607 -0.160949" rpy="0.785398 0 0"/>
      <geometry><box size="0.076545 0.018 0.03969"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.05587 0.024856 -0.057258" rpy="-2.71002 0.58151 -1.877138"/>
      <geometry><capsule radius="0.011" length="0.085"/></geometry>
    </collision>
  </link>
  <!-- wrist radial (+) / ulnar deviation about y -->
  <joint name="wrist_dev" type="revolute">
    <parent link="wrist_flex_link"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="15" velocity="30"/>
  </joint>

  <!-- marker points: massless links without geometry on fixed joints -->
  <!-- shoulder (glenohumeral) joint centre -->
  <link name="marker_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_shoulder_joint" type="fixed">
    <parent link="upper_arm"/>
    <child link="marker_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- elbow joint centre -->
  <link name="marker_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_elbow_joint" type="fixed">
    <parent link="forearm"/>
    <child link="marker_elbow"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- wrist joint centre (on the forearm) -->
  <link name="marker_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_wrist_joint" type="fixed">
    <parent link="forearm"/>
    <child link="marker_wrist"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
  </joint>
  <!-- palm centre: hand point / ball release point -->
  <link name="marker_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_palm_joint" type="fixed">
    <parent link="hand"/>
    <child link="marker_palm"/>
    <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
  </joint>
</robot>
