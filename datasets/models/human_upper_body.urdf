<?xml version="1.0"?>
<!--
  oac human_upper_body: 18-DOF upper body (papers 02/03 markers, 04 stereo tracking).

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

  Root link `world`; floating joint `base` (world -> torso) with identity origin: its six
  values (base_tx, _ty, _tz, _rz, _ry, _rx) are the pose of the torso frame, which sits at
  the pelvis (midpoint of the hip joint centres; base_tz = 0.9275 m stands the model on the
  floor z = 0). Per side: shoulder 3 + elbow 1 + wrist 2 (flex, dev) = 6; total 6 + 12 = 18.
  The 14-DOF tracking model of paper 04 locks <side>_wrist_flex and <side>_wrist_dev at 0.
-->
<robot name="oac_human_upper_body">
  <material name="body"><color rgba="0.85 0.65 0.5 1"/></material>
  <material name="trunk"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="head"><color rgba="0.9 0.7 0.55 1"/></material>

  <!-- world frame (z up, floor at z = 0) -->
  <link name="world">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>

  <!-- torso (pelvis to shoulders), 37.275 kg (trunk 0.497 M); frame at the pelvis -->
  <link name="torso">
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
  <!-- 6-DOF base: torso frame (at the pelvis) in the world -->
  <joint name="base" type="floating">
    <parent link="world"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- head and neck: sphere r 0.10 m (top at H), neck capsule, 6.075 kg (0.081 M) -->
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.2185" rpy="0 0 0"/>
      <mass value="6.075"/>
      <inertia ixx="0.0710656" ixy="0" ixz="0" iyy="0.0710656" iyz="0" izz="0.0243"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><capsule radius="0.055" length="0.11"/></geometry>
      <material name="head"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.2185" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="head"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><capsule radius="0.055" length="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.2185" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
  </link>
  <!-- neck base (C7) at shoulder height; rigid -->
  <joint name="neck" type="fixed">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.504" rpy="0 0 0"/>
  </joint>

  <!-- massless intermediate link of the shoulder -->
  <link name="r_shoulder_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- shoulder: flexion (+) / extension about the body y axis; then abduction, then axial rotation (singular only at |abduction| = 90 deg) -->
  <joint name="r_shoulder_flex" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder_flex_link"/>
    <origin xyz="0 -0.226625 0.504" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- massless intermediate link of the shoulder -->
  <link name="r_shoulder_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- abduction (+) / adduction about the flexed frame's x axis -->
  <joint name="r_shoulder_abd" type="revolute">
    <parent link="r_shoulder_flex_link"/>
    <child link="r_shoulder_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523599" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- upper arm: 0.186 H = 0.3255 m, 2.100 kg (0.028 M) -->
  <link name="r_upper_arm">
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
  <joint name="r_shoulder_rot" type="revolute">
    <parent link="r_shoulder_abd_link"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.22173" effort="60" velocity="50"/>
  </joint>

  <!-- forearm: 0.146 H = 0.2555 m, 1.200 kg (0.016 M) -->
  <link name="r_forearm">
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
  <joint name="r_elbow_flex" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.3255" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.087266" upper="2.617994" effort="70" velocity="40"/>
  </joint>

  <!-- massless intermediate link of the wrist -->
  <link name="r_wrist_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- wrist palmar flexion (+) / extension about x (normal to the thumb-little finger plane) -->
  <joint name="r_wrist_flex" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.22173" upper="1.396263" effort="15" velocity="30"/>
  </joint>

  <!-- hand: 0.108 H = 0.1890 m (palm 0.1096 + fingers 0.0794, grasp-ready), 0.450 kg (0.006 M) -->
  <link name="r_hand">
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
  <joint name="r_wrist_dev" type="revolute">
    <parent link="r_wrist_flex_link"/>
    <child link="r_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="15" velocity="30"/>
  </joint>

  <!-- massless intermediate link of the shoulder -->
  <link name="l_shoulder_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- shoulder: flexion (+) / extension about the body y axis; then abduction, then axial rotation (singular only at |abduction| = 90 deg) -->
  <joint name="l_shoulder_flex" type="revolute">
    <parent link="torso"/>
    <child link="l_shoulder_flex_link"/>
    <origin xyz="0 0.226625 0.504" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- massless intermediate link of the shoulder -->
  <link name="l_shoulder_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- abduction (+) / adduction about the flexed frame's x axis -->
  <joint name="l_shoulder_abd" type="revolute">
    <parent link="l_shoulder_flex_link"/>
    <child link="l_shoulder_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523599" upper="3.141593" effort="90" velocity="25"/>
  </joint>

  <!-- upper arm: 0.186 H = 0.3255 m, 2.100 kg (0.028 M) -->
  <link name="l_upper_arm">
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
  <joint name="l_shoulder_rot" type="revolute">
    <parent link="l_shoulder_abd_link"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.570796" upper="1.22173" effort="60" velocity="50"/>
  </joint>

  <!-- forearm: 0.146 H = 0.2555 m, 1.200 kg (0.016 M) -->
  <link name="l_forearm">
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
  <joint name="l_elbow_flex" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0 -0.3255" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.087266" upper="2.617994" effort="70" velocity="40"/>
  </joint>

  <!-- massless intermediate link of the wrist -->
  <link name="l_wrist_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- wrist palmar flexion (+) / extension about x (normal to the thumb-little finger plane) -->
  <joint name="l_wrist_flex" type="revolute">
    <parent link="l_forearm"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.22173" upper="1.396263" effort="15" velocity="30"/>
  </joint>

  <!-- hand: 0.108 H = 0.1890 m (palm 0.1096 + fingers 0.0794, grasp-ready), 0.450 kg (0.006 M) -->
  <link name="l_hand">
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
      <origin xyz="0 -0.006787 -0.128268" rpy="-0.349066 0 0"/>
      <geometry><box size="0.080797 0.02 0.03969"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 -0.027607 -0.160949" rpy="-0.785398 0 0"/>
      <geometry><box size="0.076545 0.018 0.03969"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0.05587 -0.024856 -0.057258" rpy="2.71002 0.58151 1.877138"/>
      <geometry><capsule radius="0.011" length="0.085"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
      <geometry><box size="0.08505 0.03 0.10962"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.006787 -0.128268" rpy="-0.349066 0 0"/>
      <geometry><box size="0.080797 0.02 0.03969"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.027607 -0.160949" rpy="-0.785398 0 0"/>
      <geometry><box size="0.076545 0.018 0.03969"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.05587 -0.024856 -0.057258" rpy="2.71002 0.58151 1.877138"/>
      <geometry><capsule radius="0.011" length="0.085"/></geometry>
    </collision>
  </link>
  <!-- wrist radial (+) / ulnar deviation about y -->
  <joint name="l_wrist_dev" type="revolute">
    <parent link="l_wrist_flex_link"/>
    <child link="l_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="15" velocity="30"/>
  </joint>

  <!-- marker points: massless links without geometry on fixed joints -->
  <!-- shoulder joint centre -->
  <link name="marker_r_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_shoulder_joint" type="fixed">
    <parent link="r_upper_arm"/>
    <child link="marker_r_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- elbow joint centre -->
  <link name="marker_r_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_elbow_joint" type="fixed">
    <parent link="r_forearm"/>
    <child link="marker_r_elbow"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- wrist joint centre (on the forearm) -->
  <link name="marker_r_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_wrist_joint" type="fixed">
    <parent link="r_forearm"/>
    <child link="marker_r_wrist"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
  </joint>
  <!-- back of the hand over the 3rd MCP joint -->
  <link name="marker_r_knuckles">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_knuckles_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="marker_r_knuckles"/>
    <origin xyz="0 -0.015 -0.10962" rpy="0 0 0"/>
  </joint>
  <!-- index fingertip (grasp-ready hand) -->
  <link name="marker_r_index_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_index_tip_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="marker_r_index_tip"/>
    <origin xyz="0.028272 0.04164 -0.174981" rpy="0 0 0"/>
  </joint>
  <!-- thumb tip -->
  <link name="marker_r_thumb_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_thumb_tip_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="marker_r_thumb_tip"/>
    <origin xyz="0.085256 0.043556 -0.097865" rpy="0 0 0"/>
  </joint>
  <!-- palm centre (hand point; paper 04's hand blob, paper 03's mid-hand sensor) -->
  <link name="marker_r_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_palm_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="marker_r_palm"/>
    <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
  </joint>
  <!-- shoulder joint centre -->
  <link name="marker_l_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_shoulder_joint" type="fixed">
    <parent link="l_upper_arm"/>
    <child link="marker_l_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- elbow joint centre -->
  <link name="marker_l_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_elbow_joint" type="fixed">
    <parent link="l_forearm"/>
    <child link="marker_l_elbow"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- wrist joint centre (on the forearm) -->
  <link name="marker_l_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_wrist_joint" type="fixed">
    <parent link="l_forearm"/>
    <child link="marker_l_wrist"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
  </joint>
  <!-- back of the hand over the 3rd MCP joint -->
  <link name="marker_l_knuckles">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_knuckles_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="marker_l_knuckles"/>
    <origin xyz="0 0.015 -0.10962" rpy="0 0 0"/>
  </joint>
  <!-- index fingertip (grasp-ready hand) -->
  <link name="marker_l_index_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_index_tip_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="marker_l_index_tip"/>
    <origin xyz="0.028272 -0.04164 -0.174981" rpy="0 0 0"/>
  </joint>
  <!-- thumb tip -->
  <link name="marker_l_thumb_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_thumb_tip_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="marker_l_thumb_tip"/>
    <origin xyz="0.085256 -0.043556 -0.097865" rpy="0 0 0"/>
  </joint>
  <!-- palm centre (hand point; paper 04's hand blob, paper 03's mid-hand sensor) -->
  <link name="marker_l_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_palm_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="marker_l_palm"/>
    <origin xyz="0 0 -0.05481" rpy="0 0 0"/>
  </joint>
  <!-- front of the chest over the sternum body -->
  <link name="marker_sternum">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_sternum_joint" type="fixed">
    <parent link="torso"/>
    <child link="marker_sternum"/>
    <origin xyz="0.1 0 0.42" rpy="0 0 0"/>
  </joint>
  <!-- neck base (C7 level, on the midline): paper 03's neck sensor -->
  <link name="marker_neck">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_neck_joint" type="fixed">
    <parent link="head"/>
    <child link="marker_neck"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- head centre (sphere centre) -->
  <link name="marker_head">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_head_joint" type="fixed">
    <parent link="head"/>
    <child link="marker_head"/>
    <origin xyz="0 0 0.2185" rpy="0 0 0"/>
  </joint>
</robot>
