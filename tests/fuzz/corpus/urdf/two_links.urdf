<?xml version="1.0"?>
<robot name="two">
  <link name="panda_link0"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="panda_fingertip">
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.05"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="panda_link0"/><child link="panda_fingertip"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
