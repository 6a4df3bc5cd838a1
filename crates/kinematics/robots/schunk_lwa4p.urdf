<?xml version="1.0"?>
<!--
riepbd model of the Schunk LWA4P (Powerball) 6-DOF arm (no gripper), without
meshes, written by riepbd's robots/tools/write_urdf.py.
Figures (joint origins, axes, limits) as published by ipa320/schunk_modular_robotics,
schunk_description/urdf/lwa4p/lwa4p.urdf.xacro (commit b2d73bdd333eceda0e91b4f8d4e8881433dc243a),
Apache-2.0 licence, instantiated on a podest 0.052 m above world, safety_offset 0.02.
Inertials are the package's placeholders (0.01 kg at each link origin), not real masses.
Chain: arm_base_link -> arm_6_link.
-->
<robot name="lwa4p">
  <link name="world"/>
  <joint name="arm_podest_joint" type="fixed">
    <parent link="world"/>
    <child link="arm_podest_link"/>
    <origin xyz="0 0 0.052" rpy="0 0 0"/>
  </joint>
  <link name="arm_podest_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_base_joint" type="fixed">
    <parent link="arm_podest_link"/>
    <child link="arm_base_link"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
  </joint>
  <link name="arm_base_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_1_joint" type="revolute">
    <parent link="arm_base_link"/>
    <child link="arm_1_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.947" upper="2.947" effort="370" velocity="1.26"/>
  </joint>
  <link name="arm_1_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_2_joint" type="revolute">
    <parent link="arm_1_link"/>
    <child link="arm_2_link"/>
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.947" upper="2.947" effort="370" velocity="1.26"/>
  </joint>
  <link name="arm_2_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_3_joint" type="revolute">
    <parent link="arm_2_link"/>
    <child link="arm_3_link"/>
    <origin xyz="0 0.350 0" rpy="0 3.14159 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.694" upper="2.694" effort="176" velocity="1.26"/>
  </joint>
  <link name="arm_3_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_4_joint" type="revolute">
    <parent link="arm_3_link"/>
    <child link="arm_4_link"/>
    <origin xyz="0 0 0" rpy="-1.5708 3.14159 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.947" upper="2.947" effort="176" velocity="1.26"/>
  </joint>
  <link name="arm_4_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_5_joint" type="revolute">
    <parent link="arm_4_link"/>
    <child link="arm_5_link"/>
    <origin xyz="0 0.005263 0.305" rpy="1.5708 0 3.14159"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.947" upper="2.947" effort="41.6" velocity="1.26"/>
  </joint>
  <link name="arm_5_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="arm_6_joint" type="revolute">
    <parent link="arm_5_link"/>
    <child link="arm_6_link"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.947" upper="2.947" effort="20.1" velocity="1.26"/>
  </joint>
  <link name="arm_6_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
</robot>
