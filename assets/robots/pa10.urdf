<?xml version="1.0"?>
<!--
  Mitsubishi PA-10 7C (7-DOF, 7 revolute joints S1 S2 S3 E1 E2 W1 W2), flat URDF for drmap.

  SOURCES
  [K] Kinematics, joint position limits, joint velocity limits, viscous damping, and every
      mass, centre of mass and inertia (except the one value marked [E] below):
      repository ubi-agni/pa10_7c_description (Bielefeld University; authors Guillaume Walck and
      Robert Haschke; licence "BSD" per its package.xml; the repository has no separate licence
      file or copyright line), file urdf/pa10-7c.urdf.xacro, unchanged from commit 78ca6399 (2015)
      to HEAD bb0cb0cd (2024). The numbers were added in commit b134f1a5 (2014-10-10), whose message
      says: "Set pa10 correct masses according to mitsubishi documentation and quite good inertia
      estimation". So the MASSES are Mitsubishi's 7C data as transcribed there; the CENTRES OF MASS
      and INERTIAS are that author's ESTIMATES, not identified or manufacturer values.
      No paper with identified PA-10 inertia tensors could be found and checked here (Kennedy & Desai,
      IEEE/ASME T-Mech 2005, and Bompos et al., IEEE/ASME AIM 2007, were searched for but not found).
  [E] Estimated here: pa10_link3 izz. The source gives ixx = iyy = 0.028, izz = 0.073, which breaks
      the triangle inequality (ixx + iyy = 0.056 < izz), so it is not a rigid body. izz was replaced
      by a uniform solid cylinder about the link axis: izz = m r^2 / 2 with m = 2.97 kg and
      r = 0.06 m (the radius of that link's collision shapes in [K] and in [C]) = 0.005346 kg m^2.
  [T] Effort limits: the software torque clamp of a public controller for a real PA-10,
      repository RoboticsFeng/PA10_Training, file cfg_arm.h (MAX_TORQUE1..7 = 200 200 80 80 15 15 10
      N m; no licence stated). NOT a Mitsubishi specification. [K] has the placeholder 100 on every joint.
  [C] Cross-check only (not used): OpenHRP3 fkanehiro/openhrp3 sample/model/PA10/pa10.main.wrl and
      Choreonoid share/model/PA10/PA10.body (data "provided by Mitsubishi Heavy Industries") are
      the 6-DOF-layout PA-10 (0.315/0.45/0.50/0.08 m), masses 3.04 9.78 8.41 3.52 4.31 3.45 1.46 0.24
      kg (sum 34.2 kg) and identity placeholder inertias.

  KINEMATICS (equal to the published DH set: a_i = 0, alpha alternating +-90 deg,
  d1 = 0.317, d3 = 0.450, d5 = 0.480, d7 = 0.070 m). Every frame is parallel to the base frame at
  q = 0 (the arm stands straight up); axes alternate z (S1 S3 E2 W2) and y (S2 E1 W1).
  Flange (pa10_flange, leaf tip) at z = 0.317 + 0.450 + 0.480 + 0.070 = 1.317 m at q = 0.
  Total mass of the moving links 1..7 = 32.12 kg; with the base 39.00 kg.
  Damping 0.2 N m s/rad is the Gazebo value of [K], not an identified friction coefficient.
-->
<robot name="pa10_7c">

  <!-- base (fixed to the world; the root) -->
  <link name="pa10_base_link">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 0.091" rpy="0 0 0"/>
      <mass value="6.88"/>
      <inertia ixx="0.043" ixy="0" ixz="0" iyy="0.043" iyz="0" izz="0.0416"/>
    </inertial>
  </link>

  <link name="pa10_link1">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 0.160" rpy="0 0 0"/>
      <mass value="7.33"/>
      <inertia ixx="0.11" ixy="0" ixz="0" iyy="0.11" iyz="0" izz="0.037"/>
    </inertial>
  </link>

  <link name="pa10_link2">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 0.063" rpy="0 0 0"/>
      <mass value="10.76"/>
      <inertia ixx="0.168" ixy="0" ixz="0" iyy="0.168" iyz="0" izz="0.026"/>
    </inertial>
  </link>

  <link name="pa10_link3">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM, ixx, iyy: [K] author's estimate;
           izz: [E] ESTIMATED here (solid cylinder r = 0.06 m), replaces the invalid 0.073 of [K] -->
      <origin xyz="0 0 0.346" rpy="0 0 0"/>
      <mass value="2.97"/>
      <inertia ixx="0.028" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.005346"/>
    </inertial>
  </link>

  <link name="pa10_link4">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 0.0485" rpy="0 0 0"/>
      <mass value="4.86"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0055" iyz="0" izz="0.0073"/>
    </inertial>
  </link>

  <link name="pa10_link5">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 0.368" rpy="0 0 0"/>
      <mass value="3.08"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.0046"/>
    </inertial>
  </link>

  <link name="pa10_link6">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 -0.042" rpy="0 0 0"/>
      <mass value="3.00"/>
      <inertia ixx="0.011" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.0038"/>
    </inertial>
  </link>

  <link name="pa10_link7">
    <inertial>
      <!-- [K] mass (Mitsubishi data via [K]); COM and inertia: [K] author's estimate -->
      <origin xyz="0 0 -0.048" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.000052" ixy="0" ixz="0" iyy="0.000052" iyz="0" izz="0.000096"/>
    </inertial>
  </link>

  <!-- tool flange: massless frame, the leaf tip (the tool_mount of [K]) -->
  <link name="pa10_flange"/>

  <!-- joints. origin: [K] (= DH d1 d3 d5 d7). limit lower/upper and velocity: [K]
       (S1 +-177, S2 +-94, S3 +-174, E1 +-137, E2 +-255, W1 +-165, W2 +-255 deg; 1, 1, 2, 2, 6.28,
       6.28, 6.28 rad/s). effort: [T]. damping: [K] (Gazebo value). -->
  <joint name="S1" type="revolute">
    <parent link="pa10_base_link"/>
    <child link="pa10_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.089233" upper="3.089233" effort="200" velocity="1.0"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="S2" type="revolute">
    <parent link="pa10_link1"/>
    <child link="pa10_link2"/>
    <origin xyz="0 0 0.317" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.640609" upper="1.640609" effort="200" velocity="1.0"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="S3" type="revolute">
    <parent link="pa10_link2"/>
    <child link="pa10_link3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.036873" upper="3.036873" effort="80" velocity="2.0"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="E1" type="revolute">
    <parent link="pa10_link3"/>
    <child link="pa10_link4"/>
    <origin xyz="0 0 0.450" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.391101" upper="2.391101" effort="80" velocity="2.0"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="E2" type="revolute">
    <parent link="pa10_link4"/>
    <child link="pa10_link5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.450590" upper="4.450590" effort="15" velocity="6.28"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="W1" type="revolute">
    <parent link="pa10_link5"/>
    <child link="pa10_link6"/>
    <origin xyz="0 0 0.480" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.879793" upper="2.879793" effort="15" velocity="6.28"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <joint name="W2" type="revolute">
    <parent link="pa10_link6"/>
    <child link="pa10_link7"/>
    <origin xyz="0 0 0.070" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.450590" upper="4.450590" effort="10" velocity="6.28"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>

  <!-- [K]: the tool mount coincides with the W2 frame (d7 = 0.070 m ends at the flange face) -->
  <joint name="pa10_flange_joint" type="fixed">
    <parent link="pa10_link7"/>
    <child link="pa10_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

</robot>
