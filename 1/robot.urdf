<?xml version="1.0"?>
<robot name="Table 1 of the paper">
  <!-- written by scaralab from the robot 'Table 1 of the paper': SI units, angles in rad -->
  <link name="base_link" />
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.083" />
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.083" />
    </inertial>
  </link>
  <link name="quill">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link" />
    <child link="link1" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <!-- effort and velocity unknown (no [drives.motor] in the robot file): written as 0 -->
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0" />
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="1.0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <!-- effort and velocity unknown (no [drives.motor] in the robot file): written as 0 -->
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0" />
  </joint>
  <joint name="quill" type="prismatic">
    <parent link="link2" />
    <child link="quill" />
    <origin xyz="1.0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <!-- effort and velocity unknown (no [drives.motor] in the robot file): written as 0 -->
    <limit lower="-0.2" upper="0" effort="0" velocity="0" />
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="quill" />
    <child link="tool" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <!-- effort and velocity unknown (no [drives.motor] in the robot file): written as 0 -->
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0" />
  </joint>
  <joint name="payload" type="fixed">
    <parent link="tool" />
    <child link="payload" />
    <origin xyz="0 0 0" rpy="0 0 0" />
  </joint>
</robot>
