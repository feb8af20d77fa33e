<?xml version="1.0"?>
<!--
  MetraLabs SCITOS G5 mobile base as used in the STRANDS project, written for spair.

  Link and joint names follow STRANDS' scitos_description xacro (base_footprint,
  base_link, base_laser_link / base_laser_joint, base_halo, ptu_pan_motor,
  ptu_tilt_motor / pan, ptu_hinge / tilt, ptu_mount, head_xtion_link, the
  head_base_frame / HeadPan / HeadTilt head with its eyes, the xtion optical frames).
  That xacro has no wheels; this file adds the differential drive: two driven wheels
  on continuous joints (left_wheel_joint, right_wheel_joint, axis +y so that positive
  speed drives forward) and a castor (caster_swivel_joint, caster_wheel_joint).

  Dimensions: the body, halo and head shapes are the xacro's primitives. The drive
  geometry (wheel radius 0.095 m, wheel separation 0.46 m, castor 0.25 m behind the
  axle), the chassis cylinder and the mount poses that the xacro reads from
  scitos_calibration.xacro (laser, pan-tilt plate, xtion; not shipped with it) are
  approximations for simulation, not calibration data: check them against the robot.

  Speed limits: the SCITOS G5 drives at up to about 1.0 m/s translational (STRANDS'
  navigation ran it slower). The wheel joints' velocity limit is that speed over the
  wheel radius: 1.0 / 0.095 = 10.53 rad/s.
  Footprint: a circle of radius 0.30 m about base_link (the chassis cylinder).

  Units: SI (m, kg, kg m^2, rad, rad/s, N m).
-->
<robot name="scitos_g5">
  <material name="Red"><color rgba="0.8 0.0 0.0 1.0"/></material>
  <material name="Black"><color rgba="0.02 0.02 0.02 1.0"/></material>
  <material name="Aluminium"><color rgba="0.65 0.65 0.65 1.0"/></material>
  <material name="yellow"><color rgba="1 1 0 1"/></material>
  <material name="gray"><color rgba="0.7 0.7 0.7 1"/></material>
  <material name="white"><color rgba="1 1 1 1"/></material>
  <material name="glass"><color rgba="1 1 1 0.2"/></material>

  <!-- base_footprint: on the floor below the drive axle's centre (for move_base) -->
  <link name="base_footprint"/>

  <!-- base_link: the robot body; chassis (footprint) plus the xacro's body column -->
  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.2"/>
      <mass value="60.0"/>
      <inertia ixx="1.9625" ixy="0" ixz="0" iyy="1.9625" iyz="0" izz="2.7"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.175"/>
      <geometry><cylinder length="0.35" radius="0.3"/></geometry>
      <material name="Red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.175"/>
      <geometry><cylinder length="0.35" radius="0.3"/></geometry>
    </collision>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.3"/>
      <geometry><cylinder length="0.6" radius="0.2"/></geometry>
    </collision>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.021"/>
    <parent link="base_footprint"/>
    <child link="base_link"/>
  </joint>

  <!-- Differential drive: wheel centres at z = 0.095 - 0.021 in base_link -->
  <link name="left_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0029575" ixy="0" ixz="0" iyy="0.005415" iyz="0" izz="0.0029575"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.05" radius="0.095"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.05" radius="0.095"/></geometry>
    </collision>
  </link>
  <link name="right_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0029575" ixy="0" ixz="0" iyy="0.005415" iyz="0" izz="0.0029575"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.05" radius="0.095"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.05" radius="0.095"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0 0.23 0.074"/>
    <axis xyz="0 1 0"/>
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <limit effort="40.0" velocity="10.53"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0 -0.23 0.074"/>
    <axis xyz="0 1 0"/>
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <limit effort="40.0" velocity="10.53"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>

  <!-- Castor: a free swivel about z and a free wheel (radius 0.04 m, trail 0.03 m) -->
  <link name="caster_swivel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="6.16667e-05" ixy="0" ixz="0" iyy="6.16667e-05" iyz="0" izz="4e-05"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.03"/>
      <geometry><cylinder length="0.05" radius="0.02"/></geometry>
      <material name="Aluminium"/>
    </visual>
  </link>
  <link name="caster_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001425" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.0001425"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.03" radius="0.04"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.03" radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="caster_swivel_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.25 0 0.1"/>
    <axis xyz="0 0 1"/>
    <parent link="base_link"/>
    <child link="caster_swivel"/>
  </joint>
  <joint name="caster_wheel_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.03 0 -0.081"/>
    <axis xyz="0 1 0"/>
    <parent link="caster_swivel"/>
    <child link="caster_wheel"/>
  </joint>

  <!-- base_laser_link: the front SICK S300 scanner, scan plane 0.2 m above the floor -->
  <link name="base_laser_link">
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.09"/>
      <geometry><cylinder length="0.18" radius="0.04"/></geometry>
      <material name="yellow"/>
    </visual>
  </link>
  <joint name="base_laser_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0.26 0 0.179"/>
    <parent link="base_link"/>
    <child link="base_laser_link"/>
  </joint>

  <!-- base_halo: the metal frame the pan-tilt unit sits on -->
  <link name="base_halo">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.25"/>
      <mass value="5.0"/>
      <inertia ixx="0.182292" ixy="0" ixz="0" iyy="0.182292" iyz="0" izz="0.15625"/>
    </inertial>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.25"/>
      <geometry><cylinder length="0.5" radius="0.25"/></geometry>
    </collision>
  </link>
  <joint name="base_halo_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="base_link"/>
    <child link="base_halo"/>
  </joint>

  <!-- Pan-tilt unit with the xtion camera -->
  <link name="ptu_pan_motor">
    <visual>
      <origin rpy="0 0 0" xyz="0 0.015 0"/>
      <geometry><box size="0.04 0.07 0.05"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.015 0"/>
      <geometry><box size="0.04 0.07 0.05"/></geometry>
    </collision>
  </link>
  <joint name="pantilt_joint" type="fixed">
    <origin rpy="0 0 0" xyz="-0.05 0 1.5"/>
    <parent link="base_link"/>
    <child link="ptu_pan_motor"/>
  </joint>
  <link name="ptu_tilt_motor">
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.04 0.04 0.06"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.04 0.04 0.06"/></geometry>
    </collision>
  </link>
  <joint name="pan" type="continuous">
    <origin rpy="1.57 0 0" xyz="0 0 0.04572"/>
    <axis xyz="0 1 0"/>
    <parent link="ptu_pan_motor"/>
    <child link="ptu_tilt_motor"/>
  </joint>
  <link name="ptu_hinge">
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.03 0.27 0.004"/></geometry>
    </collision>
  </link>
  <joint name="tilt" type="continuous">
    <origin rpy="-1.57 0 0" xyz="0 0.045974 0"/>
    <axis xyz="0 1 0"/>
    <parent link="ptu_tilt_motor"/>
    <child link="ptu_hinge"/>
  </joint>
  <link name="ptu_mount">
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.03 0.27 0.004"/></geometry>
      <material name="Aluminium"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.03 0.27 0.004"/></geometry>
    </collision>
  </link>
  <joint name="hinge_to_mount" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.039116"/>
    <parent link="ptu_hinge"/>
    <child link="ptu_mount"/>
  </joint>
  <link name="head_xtion_link">
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><box size="0.04 0.18 0.03"/></geometry>
      <material name="Black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><box size="0.04 0.18 0.03"/></geometry>
    </collision>
  </link>
  <joint name="head_xtion_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.01"/>
    <parent link="ptu_mount"/>
    <child link="head_xtion_link"/>
  </joint>
  <link name="head_xtion_depth_frame"/>
  <link name="head_xtion_rgb_frame"/>
  <link name="head_xtion_depth_optical_frame"/>
  <link name="head_xtion_rgb_optical_frame"/>
  <joint name="head_xtion_base_link" type="fixed">
    <origin rpy="0 0 0" xyz="0 0.045 0"/>
    <parent link="head_xtion_link"/>
    <child link="head_xtion_depth_frame"/>
  </joint>
  <joint name="head_xtion_base_link1" type="fixed">
    <origin rpy="0 0 0" xyz="0 0.02 0"/>
    <parent link="head_xtion_link"/>
    <child link="head_xtion_rgb_frame"/>
  </joint>
  <joint name="head_xtion_base_link2" type="fixed">
    <origin rpy="-1.5707963267948966 0 -1.5707963267948966" xyz="0 0 0"/>
    <parent link="head_xtion_depth_frame"/>
    <child link="head_xtion_depth_optical_frame"/>
  </joint>
  <joint name="head_xtion_base_link3" type="fixed">
    <origin rpy="-1.5707963267948966 0 -1.5707963267948966" xyz="0 0 0"/>
    <parent link="head_xtion_rgb_frame"/>
    <child link="head_xtion_rgb_optical_frame"/>
  </joint>

  <!-- The SCITOS head: pan and tilt, two eyes with tilt and pan -->
  <link name="head_base_frame">
    <visual>
      <geometry><sphere radius="0.15"/></geometry>
      <material name="glass"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.15"/></geometry>
    </collision>
  </link>
  <joint name="base_link_to_head" type="fixed">
    <origin rpy="0 0 0" xyz="-0.075 0 1.32"/>
    <parent link="base_link"/>
    <child link="head_base_frame"/>
  </joint>
  <link name="head_swivel_frame">
    <visual>
      <geometry><cylinder length="0.1" radius="0.05"/></geometry>
      <material name="gray"/>
    </visual>
  </link>
  <joint name="HeadPan" type="continuous">
    <axis xyz="0 0 1"/>
    <parent link="head_base_frame"/>
    <child link="head_swivel_frame"/>
  </joint>
  <link name="head_frame">
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry><box size="0.175 0.19 0.07"/></geometry>
      <material name="gray"/>
    </visual>
  </link>
  <joint name="HeadTilt" type="continuous">
    <axis xyz="0 1 0"/>
    <parent link="head_swivel_frame"/>
    <child link="head_frame"/>
  </joint>
  <link name="left_eye_base_frame"/>
  <link name="left_eye_swivel_frame"/>
  <link name="left_eye_frame">
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="white"/>
    </visual>
  </link>
  <joint name="HeadToLeftEyeBase" type="fixed">
    <origin rpy="0 0 0" xyz="0.08 0.05 0.02"/>
    <parent link="head_frame"/>
    <child link="left_eye_base_frame"/>
  </joint>
  <joint name="EyesTilt" type="continuous">
    <axis xyz="0 1 0"/>
    <parent link="left_eye_base_frame"/>
    <child link="left_eye_swivel_frame"/>
  </joint>
  <joint name="EyesPan" type="continuous">
    <axis xyz="0 0 1"/>
    <parent link="left_eye_swivel_frame"/>
    <child link="left_eye_frame"/>
  </joint>
  <link name="right_eye_base_frame"/>
  <link name="right_eye_swivel_frame"/>
  <link name="right_eye_frame">
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="white"/>
    </visual>
  </link>
  <joint name="head_to_right_eye_base" type="fixed">
    <origin rpy="0 0 0" xyz="0.08 -0.05 0.02"/>
    <parent link="head_frame"/>
    <child link="right_eye_base_frame"/>
  </joint>
  <joint name="RightEyeBaseToRightEyeSwivel" type="continuous">
    <axis xyz="0 1 0"/>
    <parent link="right_eye_base_frame"/>
    <child link="right_eye_swivel_frame"/>
  </joint>
  <joint name="RightEyeSwivelToRightEye" type="continuous">
    <axis xyz="0 0 1"/>
    <parent link="right_eye_swivel_frame"/>
    <child link="right_eye_frame"/>
  </joint>
</robot>
