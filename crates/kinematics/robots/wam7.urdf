<?xml version="1.0"?>
<!--
riepbd model of the Barrett WAM 7-DOF arm (no hand), without meshes, written
by riepbd's robots/tools/write_urdf.py.
Figures (joint origins, axes, limits; link masses, centres of mass, inertias)
are Barrett Technology's published WAM parameters as given in jhu-lcsr/barrett_model
(commit b58cf4c0fbb0cd32fc0e8729f10a3d57d52715fc; original URDF by RE2, Inc.;
that package is GPL-licensed). This file restates those numerical figures only;
it contains no text or structure of the GPL files beyond the names of links and joints.
Mounting: wam/base_link 1.0 m above world, as in the package's example.
Note: the published wam/wrist_yaw_link inertia tensor is not positive definite.
Chain: wam/base_link -> wam/wrist_palm_stump_link.
-->
<robot name="wam">
  <link name="world"/>
  <joint name="wam/wam_fixed_joint" type="fixed">
    <parent link="world"/>
    <child link="wam/base_link"/>
    <origin xyz="0.0 0.0 1.0" rpy="0 0 0"/>
  </joint>
  <link name="wam/base_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="wam/base_yaw_joint" type="revolute">
    <parent link="wam/base_link"/>
    <child link="wam/shoulder_yaw_link"/>
    <origin xyz="0 0 0.346" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="60" velocity="2.0"/>
  </joint>
  <link name="wam/shoulder_yaw_link">
    <inertial>
      <origin xyz="-.00443422 -.00066489 -0.1289039"/>
      <mass value="5.0"/>
      <inertia ixx=".13488033" ixy="-0.00012485" ixz="0.00213041" iyy=".09046330" iyz="-.00068555" izz=".11328369"/>
    </inertial>
  </link>
  <joint name="wam/shoulder_pitch_joint" type="revolute">
    <parent link="wam/shoulder_yaw_link"/>
    <child link="wam/shoulder_pitch_link"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.985" upper="1.985" effort="60" velocity="2.0"/>
  </joint>
  <link name="wam/shoulder_pitch_link">
    <inertial>
      <origin xyz="-.00236981 -.01542114 .03105614"/>
      <mass value="3.87493756"/>
      <inertia ixx="0.02140958" ixy="-0.00002461" ixz="0.00027172" iyy="0.015589060" iyz="0.0018192" izz="0.01377875"/>
    </inertial>
  </link>
  <joint name="wam/shoulder_yaw_joint" type="revolute">
    <parent link="wam/shoulder_pitch_link"/>
    <child link="wam/upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="45" velocity="2.0"/>
  </joint>
  <link name="wam/upper_arm_link">
    <inertial>
      <origin xyz="0.00683258580000000 0.000033090000000 0.392492300000000"/>
      <mass value="2.20228141"/>
      <inertia ixx=".05911077" ixy="-0.00000738" ixz="-0.00249612" iyy="0.05927043" iyz="0.00001767" izz="0.0032455"/>
    </inertial>
  </link>
  <joint name="wam/elbow_pitch_joint" type="revolute">
    <parent link="wam/upper_arm_link"/>
    <child link="wam/forearm_link"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.141592653589793" effort="30" velocity="2.00"/>
  </joint>
  <link name="wam/forearm_link">
    <inertial>
      <origin xyz="-0.04001488 -.14271662 -.00022942" rpy="0 0 0"/>
      <mass value="0.50016804"/>
      <inertia ixx="0.01491672" ixy="0.001506040000000" ixz="0.000017410000000" iyy="0.002944630000000" iyz="0.000021090000000" izz="0.014829880000000"/>
    </inertial>
  </link>
  <joint name="wam/wrist_yaw_joint" type="revolute">
    <parent link="wam/forearm_link"/>
    <child link="wam/wrist_yaw_link"/>
    <origin xyz="-0.045 -0.3 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.55" upper="1.25" effort="10" velocity="2.0"/>
  </joint>
  <link name="wam/wrist_yaw_link">
    <inertial>
      <origin xyz="0.00008921 0.00435824 -0.00511217"/>
      <mass value="1.05376019"/>
      <inertia ixx="0.00005029" ixy="0.00000020" ixz="0.00007582" iyy="0.00007582" iyz="-0.00000359" izz="0.00006270"/>
    </inertial>
  </link>
  <joint name="wam/wrist_pitch_joint" type="revolute">
    <parent link="wam/wrist_yaw_link"/>
    <child link="wam/wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707" upper="1.5707" effort="10" velocity="2.00"/>
  </joint>
  <link name="wam/wrist_pitch_link">
    <inertial>
      <origin xyz="-0.00012262 -0.02468336 -0.01703194" rpy="0 0 0"/>
      <mass value="0.51797364"/>
      <inertia ixx="0.00055516" ixy="0.00000061" ixz="-0.00000074" iyy="0.00024367" iyz="-0.00004590" izz="0.00045358"/>
    </inertial>
  </link>
  <joint name="wam/palm_yaw_joint" type="revolute">
    <parent link="wam/wrist_pitch_link"/>
    <child link="wam/wrist_palm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="2.00"/>
  </joint>
  <link name="wam/wrist_palm_link">
    <inertial>
      <origin xyz="0.0 0.0 0.055" rpy="0 0 0"/>
      <mass value="0.08286134"/>
      <inertia ixx="0.00010859" ixy="0.00000000" ixz="-0.00000000" iyy="0.00020683" iyz="-0.0000000" izz="0.00010851"/>
    </inertial>
  </link>
  <joint name="wam/wrist_palm_stump_joint" type="fixed">
    <parent link="wam/wrist_palm_link"/>
    <child link="wam/wrist_palm_stump_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
  </joint>
  <link name="wam/wrist_palm_stump_link">
    <inertial>
      <mass value="0.000001"/>
      <inertia ixx="0.0000001" ixy="0.0" ixz="0.0" iyy="0.0000001" iyz="0.0" izz="0.0000001"/>
    </inertial>
  </link>
</robot>
