<?xml version="1.0"?>
<robot name="cobot6">
  <link name="base_link">
    <inertial><mass value="4.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.09" length="0.08"/></geometry><material name="dark"><color rgba="0.3 0.3 0.3 1"/></material></visual>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.09035"/><mass value="7.369"/><inertia ixx="0.030414" iyy="0.030414" izz="0.0207253" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.09035" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.1807"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="330.0" velocity="2.094395"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type><joint name="joint1"/><actuator name="motor1"/></transmission>
  <link name="link2">
    <inertial><origin xyz="-0.30635 0 0"/><mass value="13.051"/><inertia ixx="0.0367059" iyy="0.426633" izz="0.426633" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="-0.30635 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.075" length="0.6127"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.1807" rpy="1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="330.0" velocity="2.094395"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t2"><type>transmission_interface/SimpleTransmission</type><joint name="joint2"/><actuator name="motor2"/></transmission>
  <link name="link3">
    <inertial><origin xyz="-0.285775 0 0"/><mass value="3.989"/><inertia ixx="0.0071802" iyy="0.11218" izz="0.11218" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="-0.285775 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.06" length="0.57155"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="-0.6127 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150.0" velocity="3.141593"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t3"><type>transmission_interface/SimpleTransmission</type><joint name="joint3"/><actuator name="motor3"/></transmission>
  <link name="link4">
    <inertial><origin xyz="0 0 0.087075"/><mass value="2.1"/><inertia ixx="0.00637056" iyy="0.00637056" izz="0.00212625" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.087075" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.17415"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="-0.57155 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="56.0" velocity="3.141593"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t4"><type>transmission_interface/SimpleTransmission</type><joint name="joint4"/><actuator name="motor4"/></transmission>
  <link name="link5">
    <inertial><origin xyz="0 0 0.059925"/><mass value="1.98"/><inertia ixx="0.00337244" iyy="0.00337244" izz="0.00200475" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.059925" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11985"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.17415" rpy="1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="56.0" velocity="3.141593"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t5"><type>transmission_interface/SimpleTransmission</type><joint name="joint5"/><actuator name="motor5"/></transmission>
  <link name="link6">
    <inertial><origin xyz="0 0 0.058275"/><mass value="0.615"/><inertia ixx="0.00100752" iyy="0.00100752" izz="0.000622687" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.058275" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11655"/></geometry><material name="grey"><color rgba="0.75 0.75 0.78 1"/></material></visual>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.11985" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="56.0" velocity="3.141593"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="t6"><type>transmission_interface/SimpleTransmission</type><joint name="joint6"/><actuator name="motor6"/></transmission>
  <link name="flange"/>
  <joint name="flange_joint" type="fixed"><parent link="link6"/><child link="flange"/><origin xyz="0 0 0.11655" rpy="0 0 0"/></joint>
</robot>
