<?xml version="1.0"?>
<!--
  The Franka Emika Panda arm with a Franka Hand, written for pivot.

  Where the numbers come from:
  - Joint frames, joint limits, velocity and torque limits: Franka Emika's published control
    parameters (the modified Denavit-Hartenberg table in Craig's convention), as copied into
    shared/reference/FACTS.md. Joint i's <origin> is Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Trans_z(d_i),
    written as xyz = (a, -d sin(alpha), d cos(alpha)) and rpy = (alpha, 0, 0); the joint turns about
    its own z axis. The flange (panda_link8) sits 0.107 m along link 7's z axis.
  - panda_hand_tcp: the Franka Hand's end-effector frame, 0.1034 m along the flange z axis and turned
    -45 degrees about it (FACTS.md, "Franka Hand").
  - panda_fingertip: the tip of the extended fingers, 0.07 m along the flange z axis from the flange,
    with the flange's orientation (FACTS.md, "end-effector offset of the extended fingers").
  - Collision shapes are pivot's own rough fit around each link (radii about 0.045 to 0.07 m).
    URDF has no capsule, so pivot reads every collision <cylinder radius="r" length="L"> as a capsule:
    radius r, hemisphere centres L apart along the shape's z axis (the solid reaches r past each end).
  - Masses and inertias are rough estimates (solid cylinders of plausible mass), good enough for
    kinematics and display; they are not the identified dynamics of the real arm.
-->
<robot name="panda">

  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.03 0 0.08"/>
      <mass value="2.9"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.010"/>
    </inertial>
    <!-- base plate with the connector block behind the column -->
    <collision>
      <origin xyz="-0.03 0 0.025"/>
      <geometry><box size="0.22 0.20 0.05"/></geometry>
    </collision>
    <!-- column up to the shoulder housing: capsule z 0.075 .. 0.20 -->
    <collision>
      <origin xyz="0 0 0.1375"/>
      <geometry><cylinder radius="0.07" length="0.125"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>

  <link name="panda_link1">
    <inertial>
      <origin xyz="0 -0.03 -0.12"/>
      <mass value="2.7"/>
      <inertia ixx="0.011" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.005"/>
    </inertial>
    <!-- shoulder column: capsule z -0.20 .. -0.03 -->
    <collision>
      <origin xyz="0 0 -0.115"/>
      <geometry><cylinder radius="0.06" length="0.17"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>

  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.07 0.03"/>
      <mass value="2.7"/>
      <inertia ixx="0.011" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.011"/>
    </inertial>
    <!-- lower upper arm: capsule along -y, 0 .. 0.13 from the shoulder axis -->
    <collision>
      <origin xyz="0 -0.065 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>

  <link name="panda_link3">
    <inertial>
      <origin xyz="0.04 0.02 -0.07"/>
      <mass value="2.4"/>
      <inertia ixx="0.009" ixy="0" ixz="0" iyy="0.009" iyz="0" izz="0.004"/>
    </inertial>
    <!-- upper upper arm: capsule z -0.18 .. -0.02 -->
    <collision>
      <origin xyz="0 0 -0.10"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
    </collision>
    <!-- offset to the elbow housing: capsule x 0 .. 0.0825 -->
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.570796327948966 0"/>
      <geometry><c1linder radius="0.055" length="0.0825"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>

  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.04 0.06 0.02"/>
      <mass value="2.4"/>
      <inertia ixx="0.009" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.009"/>
    </inertial>
    <!-- elbow to the start of the forearm: capsule (0,0,0) .. (-0.0825,0.12,0) -->
    <collision>
      <origin xyz="-0.04125 0.06 0" rpy="0 1.5707963267948966 2.1731"/>
      <geometry><cylinder radius="0.055" length="0.1456"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
.   <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>

  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0.04 -0.15"/>
      <mass value="2.6"/>
      <inertia ixx="0.016" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.004"/>
    </inertial>
    <!-- forearm: capsule z -0.27 .. -0.03 -->
    <collision>
      <origin xyz="0 0 -0.15"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
    </collision>
    <!-- the rib under the forearm: capsule z -0.22 .. -0.08 at y 0.08 -->
    <collision>
      <origin xyz="0 0.08 -0.15"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>

  <link name="panda_link6">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
    <!-- wrist housing about the joint 6 axis: capsule z -0.04 .. 0.02 -->
    <collision>
      <origin xyz="0 0 -0.01"/>
      <geometry><cylinder radius="0.055" length="0.06"/></geometry>
    </collision>
    <!-- arm out to the joint 7 axis: capsule x 0 .. 0.088 -->
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.088"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>

  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.5"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0005"/>
    </inertial>
    <!-- wrist flange housing: capsule z -0.03 .. 0.06 -->
    <collision>
      <origin xyz="0 0 0.015"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>

  <!-- the flange -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>

  <!-- the Franka Hand, mounted turned -45 degrees about the flange z axis -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="0.73"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0023"/>
    </inertial>
    <!-- hand body; the fingers open along the hand's y axis -->
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.065 0.20 0.06"/></geometry>
    </collision>
    <!-- the two closed fingers as one block, from the finger base to just past the TCP -->
    <collision>
      <origin xyz="0 0 0.0854"/>
      <geometry><box size="0.02 0.04 0.054"/></geometry>
    </collision>
  </link>

  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand_tcp"/>

  <joint name="panda_fingertip_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_fingertip"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <link name="panda_fingertip"/>

</robot>
