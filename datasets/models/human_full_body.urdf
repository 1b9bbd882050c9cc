<?xml version="1.0"?>
<!--
  oac human_full_body: 24-DOF full body (paper 05, depth tracking).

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

  Root link `world`; floating joint `base` (world -> pelvis) with identity origin: its six
  values are the pose of the pelvis frame (midpoint of the hip joint centres; base_tz =
  0.9275 m stands the model on the floor z = 0). Per side: shoulder 3, elbow 1, hip 3,
  knee 1, ankle 1 = 9; total 6 + 18 = 24. Wrists, spine and neck are rigid.
-->
<robot name="oac_human_full_body">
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

  <!-- pelvis, 10.650 kg (0.142 M); frame at the midpoint of the hip joint centres -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.1074" rpy="0 0 0"/>
      <mass value="10.65"/>
      <inertia ixx="0.126522" ixy="0" ixz="0" iyy="0.071" iyz="0" izz="0.126522"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32025 0.2"/></geometry>
      <material name="trunk"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32025 0.2"/></geometry>
    </collision>
  </link>
  <!-- 6-DOF base: pelvis frame in the world -->
  <joint name="base" type="floating">
    <parent link="world"/>
    <child link="pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- thorax and abdomen, 26.625 kg (0.355 M) -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.14208" rpy="0 0 0"/>
      <mass value="26.625"/>
      <inertia ixx="0.578695" ixy="0" ixz="0" iyy="0.461722" iyz="0" izz="0.294473"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3045 0.35"/></geometry>
      <material name="trunk"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.35" rpy="1.570796 0 0"/>
      <geometry><capsule radius="0.06" length="0.23"/></geometry>
      <material name="trunk"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3045 0.35"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.35" rpy="1.570796 0 0"/>
      <geometry><capsule radius="0.06" length="0.23"/></geometry>
    </collision>
  </link>
  <!-- lumbar joint (about L4/L5, iliac crest level); rigid -->
  <joint name="spine" type="fixed">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>

  <!-- head and neck: sphere r 0.10 m (top at H), 6.075 kg (0.081 M) -->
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
    <origin xyz="0 0 0.384" rpy="0 0 0"/>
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
    <origin xyz="0 -0.226625 0.384" rpy="0 0 0"/>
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
  <!-- wrist (rigid) -->
  <joint name="r_wrist" type="fixed">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
  </joint>

  <!-- massless intermediate link of the hip -->
  <link name="r_hip_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- hip: flexion (+) about y, then abduction, then axial rotation -->
  <joint name="r_hip_flex" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip_flex_link"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="2.094395" effort="200" velocity="15"/>
  </joint>

  <!-- massless intermediate link of the hip -->
  <link name="r_hip_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- hip abduction (+) / adduction about x -->
  <joint name="r_hip_abd" type="revolute">
    <parent link="r_hip_flex_link"/>
    <child link="r_hip_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523599" upper="0.785398" effort="150" velocity="15"/>
  </joint>

  <!-- thigh: 0.245 H = 0.4287 m, 7.500 kg (0.100 M) -->
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.185649" rpy="0 0 0"/>
      <mass value="7.5"/>
      <inertia ixx="0.143838" ixy="0" ixz="0" iyy="0.143838" iyz="0" izz="0.022306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.214375" rpy="0 0 0"/>
      <geometry><capsule radius="0.077125" length="0.42875"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.214375" rpy="0 0 0"/>
      <geometry><capsule radius="0.077125" length="0.42875"/></geometry>
    </collision>
  </link>
  <!-- hip internal (+) / external rotation about the thigh's axis -->
  <joint name="r_hip_rot" type="revolute">
    <parent link="r_hip_abd_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="80" velocity="15"/>
  </joint>

  <!-- shank: 0.246 H = 0.4305 m, 3.487 kg (0.0465 M) -->
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.186407" rpy="0 0 0"/>
      <mass value="3.4875"/>
      <inertia ixx="0.0589487" ixy="0" ixz="0" iyy="0.0589487" iyz="0" izz="0.00435938"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.21525" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.4305"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.21525" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.4305"/></geometry>
    </collision>
  </link>
  <!-- knee flexion (+) about y -->
  <joint name="r_knee_flex" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.42875" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.087266" upper="2.356194" effort="200" velocity="20"/>
  </joint>

  <!-- foot: length 0.152 H = 0.2660 m, width 0.055 H, ankle height 0.039 H, 1.088 kg (0.0145 M) -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0.07315 0 -0.034125" rpy="0 0 0"/>
      <mass value="1.0875"/>
      <inertia ixx="0.00126169" ixy="0" ixz="0" iyy="0.00525176" iyz="0" izz="0.00525176"/>
    </inertial>
    <visual>
      <origin xyz="0.0798 0 -0.034125" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09625 0.06825"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0798 0 -0.034125" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09625 0.06825"/></geometry>
    </collision>
  </link>
  <!-- ankle dorsiflexion (+) / plantarflexion about y -->
  <joint name="r_ankle_flex" type="revolute">
    <parent link="r_shank"/>
    <child link="r_foot"/>
    <origin xyz="0 0 -0.4305" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872665" upper="0.349066" effort="150" velocity="20"/>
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
    <origin xyz="0 0.226625 0.384" rpy="0 0 0"/>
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
  <!-- wrist (rigid) -->
  <joint name="l_wrist" type="fixed">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0 0 -0.2555" rpy="0 0 0"/>
  </joint>

  <!-- massless intermediate link of the hip -->
  <link name="l_hip_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- hip: flexion (+) about y, then abduction, then axial rotation -->
  <joint name="l_hip_flex" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip_flex_link"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="2.094395" effort="200" velocity="15"/>
  </joint>

  <!-- massless intermediate link of the hip -->
  <link name="l_hip_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- hip abduction (+) / adduction about x -->
  <joint name="l_hip_abd" type="revolute">
    <parent link="l_hip_flex_link"/>
    <child link="l_hip_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523599" upper="0.785398" effort="150" velocity="15"/>
  </joint>

  <!-- thigh: 0.245 H = 0.4287 m, 7.500 kg (0.100 M) -->
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.185649" rpy="0 0 0"/>
      <mass value="7.5"/>
      <inertia ixx="0.143838" ixy="0" ixz="0" iyy="0.143838" iyz="0" izz="0.022306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.214375" rpy="0 0 0"/>
      <geometry><capsule radius="0.077125" length="0.42875"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.214375" rpy="0 0 0"/>
      <geometry><capsule radius="0.077125" length="0.42875"/></geometry>
    </collision>
  </link>
  <!-- hip internal (+) / external rotation about the thigh's axis -->
  <joint name="l_hip_rot" type="revolute">
    <parent link="l_hip_abd_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.785398" upper="0.785398" effort="80" velocity="15"/>
  </joint>

  <!-- shank: 0.246 H = 0.4305 m, 3.487 kg (0.0465 M) -->
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.186407" rpy="0 0 0"/>
      <mass value="3.4875"/>
      <inertia ixx="0.0589487" ixy="0" ixz="0" iyy="0.0589487" iyz="0" izz="0.00435938"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.21525" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.4305"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.21525" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.4305"/></geometry>
    </collision>
  </link>
  <!-- knee flexion (+) about y -->
  <joint name="l_knee_flex" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.42875" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.087266" upper="2.356194" effort="200" velocity="20"/>
  </joint>

  <!-- foot: length 0.152 H = 0.2660 m, width 0.055 H, ankle height 0.039 H, 1.088 kg (0.0145 M) -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0.07315 0 -0.034125" rpy="0 0 0"/>
      <mass value="1.0875"/>
      <inertia ixx="0.00126169" ixy="0" ixz="0" iyy="0.00525176" iyz="0" izz="0.00525176"/>
    </inertial>
    <visual>
      <origin xyz="0.0798 0 -0.034125" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09625 0.06825"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0798 0 -0.034125" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09625 0.06825"/></geometry>
    </collision>
  </link>
  <!-- ankle dorsiflexion (+) / plantarflexion about y -->
  <joint name="l_ankle_flex" type="revolute">
    <parent link="l_shank"/>
    <child link="l_foot"/>
    <origin xyz="0 0 -0.4305" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872665" upper="0.349066" effort="150" velocity="20"/>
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
  <!-- wrist joint centre -->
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
  <!-- hip joint centre -->
  <link name="marker_r_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_hip_joint" type="fixed">
    <parent link="r_thigh"/>
    <child link="marker_r_hip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- knee joint centre -->
  <link name="marker_r_knee">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_knee_joint" type="fixed">
    <parent link="r_shank"/>
    <child link="marker_r_knee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- ankle joint centre -->
  <link name="marker_r_ankle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_r_ankle_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="marker_r_ankle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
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
  <!-- wrist joint centre -->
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
  <!-- hip joint centre -->
  <link name="marker_l_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_hip_joint" type="fixed">
    <parent link="l_thigh"/>
    <child link="marker_l_hip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- knee joint centre -->
  <link name="marker_l_knee">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_knee_joint" type="fixed">
    <parent link="l_shank"/>
    <child link="marker_l_knee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- ankle joint centre -->
  <link name="marker_l_ankle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_l_ankle_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="marker_l_ankle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- pelvis frame origin (midpoint of the hip joint centres) -->
  <link name="marker_pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="marker_pelvis_joint" type="fixed">
    <parent link="pelvis"/>
    <child link="marker_pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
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
    <origin xyz="0.1 0 0.3" rpy="0 0 0"/>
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
