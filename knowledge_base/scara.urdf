<?xml version="1.0"?>
<!-- An Adept Two-like SCARA, matching knowledge_base/workcell.yaml: links of 425 and
     375 mm, a 200 mm quill (prismatic, downwards) and a wrist rotation. Metres, as URDF
     requires. The flange is 0.300 m above the table with the quill up. -->
<robot name="adept_two_like_scara">
  <material name="grey"><color rgba="0.75 0.76 0.78 1"/></material>
  <material name="dark"><color rgba="0.30 0.32 0.35 1"/></material>
  <link name="base">
    <inertial><mass value="20"/><inertia ixx="0.2" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.08" length="0.4"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.08" length="0.4"/></geometry></collision>
  </link>
  <link name="link_1">
    <inertial><origin xyz="0.2125 0 0"/><mass value="6"/><inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.2125 0 0"/><geometry><box size="0.485 0.12 0.08"/></geometry><material name="grey"/></visual>
  </link>
  <link name="link_2">
    <inertial><origin xyz="0.1875 0 0"/><mass value="4"/><inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.1875 0 -0.07"/><geometry><box size="0.435 0.10 0.06"/></geometry><material name="grey"/></visual>
  </link>
  <link name="quill">
    <inertial><mass value="1"/><inertia ixx="0.001" iyy="0.001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.012" length="0.2"/></geometry><material name="dark"/></visual>
  </link>
  <link name="flange">
    <inertial><mass value="0.3"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.01"/><geometry><cylinder radius="0.03" length="0.02"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link_1"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="1.8326" effort="200" velocity="6.3"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link_1"/><child link="link_2"/><origin xyz="0.425 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.618" effort="100" velocity="10.5"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="link_2"/><child link="quill"/><origin xyz="0.375 0 -0.1"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.2" effort="200" velocity="1.1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="quill"/><child link="flange"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20" velocity="26"/>
  </joint>
</robot>
