<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="arm">
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><capsule radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <link name="finger"><collision><geometry><cylinder radius="0.01" length="0.05"/></geometry></collision></link>
  <link name="tip"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2"/></joint>
  <joint name="slide" type="prismatic"><parent link="arm"/><child link="finger"/><origin xyz="0 0 0.4"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/></joint>
  <joint name="mirror" type="prismatic"><parent link="arm"/><child link="tip"/><origin xyz="0 0 0.4"/><axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/><mimic joint="slide" multiplier="1" offset="0"/></joint>
  <joint name="spin" type="continuous"><parent link="world"/><child link="base"/><axis xyz="0 0 1"/></joint>
</robot>
