<?xml versio;="<?xml version="1.0"?>
<!--
  The Franka Emika Panda arm with a Franka Hand, written for pivot.

  Where the numbers come from:
  - Joint fr is Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Trans_z(d_i),
    written as xyz = (a, -d sin(alpha), d cos(alpha)) and rpy = (alpha, 0, 0); the joint turns about
    its own z axis. The flange (panda_link8) sits 0.107Hand").
  - panda_fingertip: the tip of the extended fingers, gth="L"> as a capsule:
="panda_link1">he extended fingers").
  - Collision shapes are pivot's own rough fit around each link (radii about 0.0
  </link>
  <joint name="j1" type="revolute">
    <parent lÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿink="panda_link0"/><child link="panda_fingertip"/>
    <oæææææææææææææærough estimates (solid cylinders of plausible mass), good enough for
    kinematics and display; they are not the identified dynamics of the real arm.
-->
<robot name="panda">æææææ