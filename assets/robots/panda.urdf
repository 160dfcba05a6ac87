<?xml version="1.0"?>
<!--
  Franka Emika Panda (7 revolute joints) with the Franka Hand, flat URDF for drmap.

  DERIVED FROM franka_ros, franka_description (repository frankaemika/franka_ros, commit
  c11f000c2737acc22ed8dfeff40555b2644a4294, 2023-12-20). Licensed under the Apache License 2.0.
  Its NOTICE file reads:
      franka_ros
      Copyright 2023 Franka Robotics GmbH
      Licensed under the Apache License, Version 2.0 (the "License");
      you may not use this file except in compliance with the License.
      You may obtain a copy of the License at
          http://www.apache.org/licenses/LICENSE-2.0
      Unless required by applicable law or agreed to in writing, software
      distributed under the License is distributed on an "AS IS" BASIS,
      WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
      See the License for the specific language governing permissions and
      limitations under the License.
  THIS FILE WAS MODIFIED from the originals: the xacro macros and YAML files below were expanded
  by hand into one flat URDF; visual/collision meshes, the *_sc self-collision links,
  <safety_controller> tags and the non-standard <dynamics> attributes (D K mu_coulomb mu_viscous)
  were dropped; the hand_tcp frame was dropped.

  SOURCES (all paths inside frankaemika/franka_ros at the commit above)
  [A] franka_description/robots/common/franka_arm.xacro: joint origins, axes, <dynamics damping
      friction>, the fixed joint8 (flange, 0.107 m).
  [L] franka_description/robots/panda/joint_limits.yaml: lower, upper, velocity, effort
      (these match Franka's published Panda limits).
  [G] franka_description/robots/common/inertial.yaml, entries link0..link7: mass, COM, inertia
      about the COM in the link frame. The file says these are not official values but the
      identification of C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
      "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible
      Parameters Using Penalty-Based Optimization", IEEE Robotics and Automation Letters 4(4),
      2019, pp. 4147-4154. The link frames are Franka's modified-DH frames, the same as in [A].
  [H] franka_description/robots/common/inertial.yaml, entries hand, leftfinger, rightfinger
      (not part of Gaz et al.; Franka's simulation values), and
      franka_description/robots/common/franka_hand.xacro: finger joint origin, axes, limits,
      mimic, damping; franka_description/robots/common/franka_robot.xacro: hand mounted on
      link8 with rpy 0 0 -pi/4. The TCP of the hand is 0.1034 m along panda_hand z (not a link here).
  Nothing in this file is estimated.
  At q = 0 panda_link8 (the flange) is at (0.088, 0, 0.926) m in panda_link0.
-->
<robot name="panda">

  <link name="panda_link0">
    <inertial>
      <!-- [G] -->
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
  </link>

  <link name="panda_link1">
    <inertial>
      <!-- [G] -->
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
  </link>

  <link name="panda_link2">
    <inertial>
      <!-- [G] -->
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
  </link>

  <link name="panda_link3">
    <inertial>
      <!-- [G] -->
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
  </link>

  <link name="panda_link4">
    <inertial>
      <!-- [G] -->
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
  </link>

  <link name="panda_link5">
    <inertial>
      <!-- [G] -->
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
  </link>

  <link name="panda_link6">
    <inertial>
      <!-- [G] -->
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
  </link>

  <link name="panda_link7">
    <inertial>
      <!-- [G] -->
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
  </link>

  <!-- flange: massless frame in [A] -->
  <link name="panda_link8"/>

  <link name="panda_hand">
    <inertial>
      <!-- [H] -->
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
  </link>

  <link name="panda_leftfinger">
    <inertial>
      <!-- [H] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>

  <link name="panda_rightfinger">
    <inertial>
      <!-- [H] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>

  <!-- arm joints: origin, axis, damping, friction [A]; limit [L] -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87.0" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87.0" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12.0" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <!-- [A] flange -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

  <!-- [H] hand on the flange, yawed -pi/4; panda_hand is the preset's tip (the hand) -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <!-- [H] fingers, off the chain: drmap locks them (default 0 m) and counts them in the hand's body. -->
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <dynamics damping="0.3"/>
  </joint>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
    <dynamics damping="0.3"/>
  </joint>

</robot>
