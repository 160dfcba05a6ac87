<?xml version="1.0"?>
<!--
  my_arm: a made-up 7-joint arm for drmap's examples (README.md, "A tour of the commands").
  Not a real robot: every link is a uniform solid cylinder along its z axis (ixx = iyy =
  m (3 r^2 + h^2) / 12, izz = m r^2 / 2), joints alternate about z and y, and at q = 0 the arm
  stands straight up. Limits are in radians, as URDF has them (drmap's command line and CSV
  files take degrees).

  The flange link7 carries two children, so the tree branches and drmap needs the hand named
  (its tip flag): tool0, a massless tool frame 0.10 m beyond the flange face (fixed joint).
  finger_joint is a prismatic finger off the chain; drmap holds it where its lock flag says
  (in metres; default 0), and the finger's body still counts in the inertia matrix.
  The README runs: drmap eval, urdf examples/my_arm.urdf, tip tool0, task pose,
  lock finger_joint=0.02, configs examples/q.csv.
-->
<robot name="my_arm">

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.009733" ixy="0" ixz="0" iyy="0.009733" iyz="0" izz="0.0128"/>
    </inertial>
  </link>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0127" ixy="0" ixz="0" iyy="0.0127" iyz="0" izz="0.0054"/>
    </inertial>
  </link>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0252" ixy="0" ixz="0" iyy="0.0252" iyz="0" izz="0.0054"/>
    </inertial>
  </link>

  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.009896" ixy="0" ixz="0" iyy="0.009896" iyz="0" izz="0.003125"/>
    </inertial>
  </link>

  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01625" ixy="0" ixz="0" iyy="0.01625" iyz="0" izz="0.0025"/>
    </inertial>
  </link>

  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.003413" ixy="0" ixz="0" iyy="0.003413" iyz="0" izz="0.0012"/>
    </inertial>
  </link>

  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001233" ixy="0" ixz="0" iyy="0.001233" iyz="0" izz="0.0008"/>
    </inertial>
  </link>

  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000304" ixy="0" ixz="0" iyy="0.000304" iyz="0" izz="0.0004"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="50" velocity="2.0"/>
    <dynamics damping="1.0"/>
  </joint>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="50" velocity="2.0"/>
    <dynamics damping="1.0"/>
  </joint>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="50" velocity="2.0"/>
    <dynamics damping="0.5"/>
  </joint>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3562" upper="2.3562" effort="50" velocity="2.0"/>
    <dynamics damping="0.5"/>
  </joint>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="50" velocity="2.0"/>
    <dynamics damping="0.2"/>
  </joint>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="50" velocity="2.0"/>
    <dynamics damping="0.2"/>
  </joint>

  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="50" velocity="2.0"/>
    <dynamics damping="0.1"/>
  </joint>

  <!-- the tool frame: the hand of the example -->
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>

  <!-- a finger off the chain (a 0.02 x 0.01 x 0.05 m box of 0.1 kg), locked -->
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.17e-05" ixy="0" ixz="0" iyy="2.42e-05" iyz="0" izz="4.2e-06"/>
    </inertial>
  </link>
  <joint name="finger_joint" type="prismatic">
    <parent link="link7"/>
    <child link="finger"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
  </joint>
</robot>
