<?xml version="1.0"?>
<!--
  Baxter research robot (Rethink Robotics), written for spair.

  Kinematics (joint names, origins, axes, position / velocity / effort limits) and the
  arm links' masses and inertias are Baxter's published parameters, as in the
  manufacturer's baxter_description (BSD); spair's tests check that this file gives
  the same forward kinematics as that description for every link the two share,
  except the gripper endpoints (`*_gripper`), which are moved to the fingertip pads
  of the electric gripper modelled here.

  Collision shapes are primitives only (cylinders, boxes, spheres; no meshes): the
  arm links use the manufacturer's collision cylinders, torso, pedestal and head
  use approximate boxes / cylinders / spheres. Visuals repeat the collision shapes.
  head_pan is a revolute joint (the head display pans); there is no head_nod joint
  (the screen tilt is fixed, as on the robot's description).

  Units: SI (m, kg, kg m^2, rad, rad/s, N m, N, m/s).
-->
<robot name="baxter">
  <material name="baxter_red"><color rgba="0.5 0.1 0.1 1"/></material>
  <material name="baxter_grey"><color rgba="0.3 0.3 0.3 1"/></material>
  <material name="baxter_black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="pad_blue"><color rgba="0.1 0.2 0.7 1"/></material>
  <!-- base: the robot frame, at the top of the pedestal -->
  <link name="base"/>
  <!-- torso: approximate box hull of the manufacturer's torso mesh -->
  <link name="torso">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="35.336455"/>
      <inertia ixx="1.849155" ixy="-0.000354" ixz="-0.154188" iyy="1.662671" iyz="0.003292" izz="0.802239"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.06 0 0.26"/>
      <geometry>
        <box size="0.32 0.36 0.72"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="-0.06 0 0.26"/>
      <geometry>
        <box size="0.32 0.36 0.72"/>
      </geometry>
    </collision>
  </link>
  <!-- pedestal: column and foot as a cylinder and a box -->
  <link name="pedestal">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="60.86397744"/>
      <inertia ixx="5.0635929" ixy="0.00103417" ixz="0.80199628" iyy="6.08689388" iyz="0.00105311" izz="4.96191932"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.04 0 -0.5"/>
      <geometry>
        <cylinder length="0.62" radius="0.12"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="-0.04 0 -0.5"/>
      <geometry>
        <cylinder length="0.62" radius="0.12"/>
      </geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="-0.04 0 -0.87"/>
      <geometry>
        <box size="0.75 0.75 0.08"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="-0.04 0 -0.87"/>
      <geometry>
        <box size="0.75 0.75 0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="head">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.547767"/>
      <inertia ixx="0.004641" ixy="0.000159" ixz="0.000242" iyy="0.003295" iyz="-0.001324" izz="0.003415"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.02 0 0.01"/>
      <geometry>
        <sphere radius="0.09"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.02 0 0.01"/>
      <geometry>
        <sphere radius="0.09"/>
      </geometry>
    </collision>
  </link>
  <link name="screen">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.440171"/>
      <inertia ixx="0.004006" ixy="0.000230" ixz="0.000002" iyy="0.002800" iyz="0.000029" izz="0.001509"/>
    </inertial>
    <visual>
      <origin rpy="0 -1.57079632679 0" xyz="0 -0.01 0"/>
      <geometry>
        <box size="0.015 0.30 0.20"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 -1.57079632679 0" xyz="0 -0.01 0"/>
      <geometry>
        <box size="0.015 0.30 0.20"/>
      </geometry>
    </collision>
  </link>
  <link name="display">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="head_camera">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="sonar_ring">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="-0.0347 0 0.00953"/>
      <geometry>
        <cylinder length="0.01" radius="0.085"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <link name="left_torso_itb">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="right_torso_itb">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="torso_t0" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="base"/>
    <child link="torso"/>
  </joint>
  <joint name="pedestal_fixed" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="torso"/>
    <child link="pedestal"/>
  </joint>
  <joint name="left_torso_itb_fixed" type="fixed">
    <origin rpy="-1.57079632679 3.1415 0" xyz="-0.08897 0.15593 0.389125"/>
    <parent link="torso"/>
    <child link="left_torso_itb"/>
  </joint>
  <joint name="right_torso_itb_fixed" type="fixed">
    <origin rpy="1.57079632679 0 0" xyz="-0.08897 -0.15593 0.389125"/>
    <parent link="torso"/>
    <child link="right_torso_itb"/>
  </joint>
  <joint name="head_pan" type="revolute">
    <origin rpy="0 0 0" xyz="0.06 0 0.686"/>
    <axis xyz="0 0 1"/>
    <parent link="torso"/>
    <child link="head"/>
    <limit effort="50000" lower="-1.57079632679" upper="1.57079632679" velocity="10000"/>
  </joint>
  <joint name="head_nod" type="fixed">
    <origin rpy="1.75057 0 1.57079632679" xyz=".1227 0 0"/>
    <parent link="head"/>
    <child link="screen"/>
  </joint>
  <joint name="head_camera" type="fixed">
    <origin rpy="1.75057 0 1.57079632679" xyz="0.12839 0 0.06368"/>
    <parent link="head"/>
    <child link="head_camera"/>
  </joint>
  <joint name="display_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0.0 -0.016 0.0"/>
    <parent link="screen"/>
    <child link="display"/>
  </joint>
  <joint name="sonar_s0" type="fixed">
    <origin rpy="0 0 0" xyz="0.0947 0 .817"/>
    <parent link="torso"/>
    <child link="sonar_ring"/>
  </joint>
  <!-- ================= right arm ================= -->
  <link name="right_arm_mount">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="right_upper_shoulder">
    <inertial>
      <origin rpy="0 0 0" xyz="0.01783 0.00086 0.19127"/>
      <mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.1361"/>
      <geometry>
        <cylinder length="0.2722" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.1361"/>
      <geometry>
        <cylinder length="0.2722" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_lower_shoulder">
    <inertial>
      <origin rpy="0 0 0" xyz="0.06845 0.00269 -0.00529"/>
      <mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.12" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.12" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_upper_elbow">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.00276 0.00132 0.18086"/>
      <mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0535"/>
      <geometry>
        <cylinder length="0.107" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0535"/>
      <geometry>
        <cylinder length="0.107" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_upper_elbow_visual">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.1365"/>
      <geometry>
        <cylinder length="0.273" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.1365"/>
      <geometry>
        <cylinder length="0.273" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_lower_elbow">
    <inertial>
      <origin rpy="0 0 0" xyz="0.02611 0.00159 -0.01117"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_upper_forearm">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.00168 0.0046 0.13952"/>
      <mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.044"/>
      <geometry>
        <cylinder length="0.088" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.044"/>
      <geometry>
        <cylinder length="0.088" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_upper_forearm_visual">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.136"/>
      <geometry>
        <cylinder length="0.272" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.136"/>
      <geometry>
        <cylinder length="0.272" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_arm_itb">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="right_lower_forearm">
    <inertial>
      <origin rpy="0 0 0" xyz="0.06041 0.00697 0.006"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_wrist">
    <inertial>
      <origin rpy="0 0 0" xyz="0.00198 0.00125 0.01855"/>
      <mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="0.00000575311" ixz="-0.00000159345" iyy="0.0002688601" iyz="-0.00000519818" izz="0.0003074118"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.165" radius="0.06"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.165" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_hand">
    <inertial>
      <origin rpy="0 0 0" xyz="0.01093 0.00042 -0.01532"/>
      <mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="0.00000147073" ixz="0.0000243633" iyy="0.00021166377" iyz="0.00000172689" izz="0.00023745397"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0232"/>
      <geometry>
        <cylinder length="0.0464" radius="0.04"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0232"/>
      <geometry>
        <cylinder length="0.0464" radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="right_hand_camera">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.01" radius="0.02"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <link name="right_hand_camera_axis">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="right_hand_range">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.005 0.02 0.005"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <link name="right_hand_accelerometer">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.01 0.01 0.01"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <joint name="right_torso_arm_mount" type="fixed">
    <origin rpy="0 0 -0.7854" xyz="0.024645 -0.219645 0.118588"/>
    <parent link="torso"/>
    <child link="right_arm_mount"/>
  </joint>
  <joint name="right_s0" type="revolute">
    <origin rpy="0 0 0" xyz="0.055695 0 0.011038"/>
    <axis xyz="0 0 1"/>
    <parent link="right_arm_mount"/>
    <child link="right_upper_shoulder"/>
    <limit effort="50.0" lower="-1.70167993878" upper="1.70167993878" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_s1" type="revolute">
    <origin rpy="-1.57079632679 0 0" xyz="0.069 0 0.27035"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_shoulder"/>
    <child link="right_lower_shoulder"/>
    <limit effort="100.0" lower="-2.147" upper="1.047" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_e0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.102 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow"/>
    <limit effort="50.0" lower="-3.05417993878" upper="3.05417993878" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_e0_fixed" type="fixed">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.107 0 0"/>
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow_visual"/>
  </joint>
  <joint name="right_e1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.069 0 0.26242"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_elbow"/>
    <child link="right_lower_elbow"/>
    <limit effort="50.0" lower="-0.05" upper="2.618" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_w0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.10359 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm"/>
    <limit effort="15.0" lower="-3.059" upper="3.059" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_w0_fixed" type="fixed">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.088 0 0"/>
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm_visual"/>
  </joint>
  <joint name="right_w0_to_itb_fixed" type="fixed">
    <origin rpy="-1.57079632679 0 1.57079632679" xyz="-0.0565 0 0.12"/>
    <parent link="right_upper_forearm"/>
    <child link="right_arm_itb"/>
  </joint>
  <joint name="right_w1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.01 0 0.2707"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_forearm"/>
    <child link="right_lower_forearm"/>
    <limit effort="15.0" lower="-1.57079632679" upper="2.094" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_w2" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.115975 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_forearm"/>
    <child link="right_wrist"/>
    <limit effort="15.0" lower="-3.059" upper="3.059" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_hand" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.11355"/>
    <parent link="right_wrist"/>
    <child link="right_hand"/>
  </joint>
  <joint name="right_hand_camera" type="fixed">
    <origin rpy="0 0 -1.57079633" xyz="0.03825 0.012 0.015355"/>
    <parent link="right_hand"/>
    <child link="right_hand_camera"/>
  </joint>
  <joint name="right_hand_camera_axis" type="fixed">
    <origin rpy="0 0 0" xyz="0.03825 0.012 0.015355"/>
    <parent link="right_hand"/>
    <child link="right_hand_camera_axis"/>
  </joint>
  <joint name="right_hand_range" type="fixed">
    <origin rpy="0 -1.57079632679 -1.57079632679" xyz="0.032 -0.020245 0.0288"/>
    <parent link="right_hand"/>
    <child link="right_hand_range"/>
  </joint>
  <joint name="right_hand_accelerometer" type="fixed">
    <origin rpy="0 0 0" xyz="0.00198 0.000133 -0.0146"/>
    <parent link="right_hand"/>
    <child link="right_hand_accelerometer"/>
  </joint>
  <!-- right electric parallel gripper: body on the hand, two prismatic fingers along the
       hand y axis (right_gripper_r_finger_joint mimics the l finger with multiplier -1).
       At 0 the fingers are closed (pad surfaces touch at y = 0); each finger travels 0.020833 m,
       so the grasp width is 0 to 0.041666 m. Fingers: 0.02 x 0.008 x 0.08 m. -->
  <link name="right_gripper_base">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00045"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry>
        <box size="0.06 0.12 0.04"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry>
        <box size="0.06 0.12 0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="right_gripper_l_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <mass value="0.02"/>
      <inertia ixx="1.0773333e-05" ixy="0" ixz="0" iyy="1.1333333e-05" iyz="0" izz="7.7333333e-07"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="right_gripper_l_finger_tip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <!-- Tactile pads: 4 x 7 taxels (4 across the finger along x, 7 along it along z),
       taxel pitch 0.004 m, active area 0.016 x 0.028 m; the pad is a thin box
       0.018 x 0.003 x 0.030 m (x, y, z) on the finger's inner face. The pad frame is at the
       centre of the contact surface with the axes of right_gripper_base (x across the finger,
       y across the gap, z along the finger); the l pad faces -y, the r pad +y;
       taxel (row r = 0..6, column c = 0..3) is at x = (c - 1.5) * 0.004, z = (r - 3) * 0.004. -->
  <link name="right_gripper_l_finger_tip_pad">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.515e-07" ixy="0" ixz="0" iyy="2.04e-07" iyz="0" izz="5.55e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
      <material name="pad_blue"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
    </collision>
  </link>
  <link name="right_gripper_r_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <mass value="0.02"/>
      <inertia ixx="1.0773333e-05" ixy="0" ixz="0" iyy="1.1333333e-05" iyz="0" izz="7.7333333e-07"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="right_gripper_r_finger_tip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="right_gripper_r_finger_tip_pad">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.515e-07" ixy="0" ixz="0" iyy="2.04e-07" iyz="0" izz="5.55e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
      <material name="pad_blue"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_gripper_base" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="right_hand"/>
    <child link="right_gripper_base"/>
  </joint>
  <joint name="right_gripper_l_finger_joint" type="prismatic">
    <origin rpy="0 0 0" xyz="0 0.003 0.04"/>
    <axis xyz="0 1 0"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper_l_finger"/>
    <limit effort="20.0" lower="0.0" upper="0.020833" velocity="0.1"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="right_gripper_r_finger_joint" type="prismatic">
    <origin rpy="0 0 0" xyz="0 -0.003 0.04"/>
    <axis xyz="0 1 0"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper_r_finger"/>
    <limit effort="20.0" lower="-0.020833" upper="0.0" velocity="0.1"/>
    <dynamics damping="0.7" friction="0.0"/>
    <mimic joint="right_gripper_l_finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="right_gripper_l_finger_tip_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.08"/>
    <parent link="right_gripper_l_finger"/>
    <child link="right_gripper_l_finger_tip"/>
  </joint>
  <joint name="right_gripper_l_finger_tip_pad_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 -0.003 -0.015"/>
    <parent link="right_gripper_l_finger_tip"/>
    <child link="right_gripper_l_finger_tip_pad"/>
  </joint>
  <joint name="right_gripper_r_finger_tip_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.08"/>
    <parent link="right_gripper_r_finger"/>
    <child link="right_gripper_r_finger_tip"/>
  </joint>
  <joint name="right_gripper_r_finger_tip_pad_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0.003 -0.015"/>
    <parent link="right_gripper_r_finger_tip"/>
    <child link="right_gripper_r_finger_tip_pad"/>
  </joint>
  <!-- right_gripper: the tool frame, midway between the pad centres (the manufacturer's
       description without a gripper puts it 0.025 m above right_hand). -->
  <link name="right_gripper">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="right_endpoint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.105"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper"/>
  </joint>
  <!-- ================= left arm ================= -->
  <link name="left_arm_mount">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="left_upper_shoulder">
    <inertial>
      <origin rpy="0 0 0" xyz="0.01783 0.00086 0.19127"/>
      <mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.1361"/>
      <geometry>
        <cylinder length="0.2722" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.1361"/>
      <geometry>
        <cylinder length="0.2722" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_lower_shoulder">
    <inertial>
      <origin rpy="0 0 0" xyz="0.06845 0.00269 -0.00529"/>
      <mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.12" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.12" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_upper_elbow">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.00276 0.00132 0.18086"/>
      <mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0535"/>
      <geometry>
        <cylinder length="0.107" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0535"/>
      <geometry>
        <cylinder length="0.107" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_upper_elbow_visual">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.1365"/>
      <geometry>
        <cylinder length="0.273" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.1365"/>
      <geometry>
        <cylinder length="0.273" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_lower_elbow">
    <inertial>
      <origin rpy="0 0 0" xyz="0.02611 0.00159 -0.01117"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_upper_forearm">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.00168 0.0046 0.13952"/>
      <mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.044"/>
      <geometry>
        <cylinder length="0.088" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.044"/>
      <geometry>
        <cylinder length="0.088" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_upper_forearm_visual">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.136"/>
      <geometry>
        <cylinder length="0.272" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.136"/>
      <geometry>
        <cylinder length="0.272" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_arm_itb">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="left_lower_forearm">
    <inertial>
      <origin rpy="0 0 0" xyz="0.06041 0.00697 0.006"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.10" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_wrist">
    <inertial>
      <origin rpy="0 0 0" xyz="0.00198 0.00125 0.01855"/>
      <mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="0.00000575311" ixz="-0.00000159345" iyy="0.0002688601" iyz="-0.00000519818" izz="0.0003074118"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.165" radius="0.06"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.165" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="left_hand">
    <inertial>
      <origin rpy="0 0 0" xyz="0.01093 0.00042 -0.01532"/>
      <mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="0.00000147073" ixz="0.0000243633" iyy="0.00021166377" iyz="0.00000172689" izz="0.00023745397"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0232"/>
      <geometry>
        <cylinder length="0.0464" radius="0.04"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0232"/>
      <geometry>
        <cylinder length="0.0464" radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="left_hand_camera">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.01" radius="0.02"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <link name="left_hand_camera_axis">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="left_hand_range">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.005 0.02 0.005"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <link name="left_hand_accelerometer">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.01 0.01 0.01"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
  </link>
  <joint name="left_torso_arm_mount" type="fixed">
    <origin rpy="0 0 0.7854" xyz="0.024645 0.219645 0.118588"/>
    <parent link="torso"/>
    <child link="left_arm_mount"/>
  </joint>
  <joint name="left_s0" type="revolute">
    <origin rpy="0 0 0" xyz="0.055695 0 0.011038"/>
    <axis xyz="0 0 1"/>
    <parent link="left_arm_mount"/>
    <child link="left_upper_shoulder"/>
    <limit effort="50.0" lower="-1.70167993878" upper="1.70167993878" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_s1" type="revolute">
    <origin rpy="-1.57079632679 0 0" xyz="0.069 0 0.27035"/>
    <axis xyz="0 0 1"/>
    <parent link="left_upper_shoulder"/>
    <child link="left_lower_shoulder"/>
    <limit effort="100.0" lower="-2.147" upper="1.047" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_e0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.102 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow"/>
    <limit effort="50.0" lower="-3.05417993878" upper="3.05417993878" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_e0_fixed" type="fixed">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.107 0 0"/>
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow_visual"/>
  </joint>
  <joint name="left_e1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.069 0 0.26242"/>
    <axis xyz="0 0 1"/>
    <parent link="left_upper_elbow"/>
    <child link="left_lower_elbow"/>
    <limit effort="50.0" lower="-0.05" upper="2.618" velocity="1.5"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_w0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.10359 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm"/>
    <limit effort="15.0" lower="-3.059" upper="3.059" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_w0_fixed" type="fixed">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.088 0 0"/>
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm_visual"/>
  </joint>
  <joint name="left_w0_to_itb_fixed" type="fixed">
    <origin rpy="-1.57079632679 0 1.57079632679" xyz="-0.0565 0 0.12"/>
    <parent link="left_upper_forearm"/>
    <child link="left_arm_itb"/>
  </joint>
  <joint name="left_w1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.01 0 0.2707"/>
    <axis xyz="0 0 1"/>
    <parent link="left_upper_forearm"/>
    <child link="left_lower_forearm"/>
    <limit effort="15.0" lower="-1.57079632679" upper="2.094" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_w2" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.115975 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="left_lower_forearm"/>
    <child link="left_wrist"/>
    <limit effort="15.0" lower="-3.059" upper="3.059" velocity="4.0"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_hand" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.11355"/>
    <parent link="left_wrist"/>
    <child link="left_hand"/>
  </joint>
  <joint name="left_hand_camera" type="fixed">
    <origin rpy="0 0 -1.57079633" xyz="0.03825 0.012 0.015355"/>
    <parent link="left_hand"/>
    <child link="left_hand_camera"/>
  </joint>
  <joint name="left_hand_camera_axis" type="fixed">
    <origin rpy="0 0 0" xyz="0.03825 0.012 0.015355"/>
    <parent link="left_hand"/>
    <child link="left_hand_camera_axis"/>
  </joint>
  <joint name="left_hand_range" type="fixed">
    <origin rpy="0 -1.57079632679 -1.57079632679" xyz="0.032 -0.020245 0.0288"/>
    <parent link="left_hand"/>
    <child link="left_hand_range"/>
  </joint>
  <joint name="left_hand_accelerometer" type="fixed">
    <origin rpy="0 0 0" xyz="0.00198 0.000133 -0.0146"/>
    <parent link="left_hand"/>
    <child link="left_hand_accelerometer"/>
  </joint>
  <!-- left electric parallel gripper: body on the hand, two prismatic fingers along the
       hand y axis (left_gripper_r_finger_joint mimics the l finger with multiplier -1).
       At 0 the fingers are closed (pad surfaces touch at y = 0); each finger travels 0.020833 m,
       so the grasp width is 0 to 0.041666 m. Fingers: 0.02 x 0.008 x 0.08 m. -->
  <link name="left_gripper_base">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00045"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry>
        <box size="0.06 0.12 0.04"/>
      </geometry>
      <material name="baxter_black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <geometry>
        <box size="0.06 0.12 0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="left_gripper_l_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <mass value="0.02"/>
      <inertia ixx="1.0773333e-05" ixy="0" ixz="0" iyy="1.1333333e-05" iyz="0" izz="7.7333333e-07"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="left_gripper_l_finger_tip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <!-- Tactile pads: 4 x 7 taxels (4 across the finger along x, 7 along it along z),
       taxel pitch 0.004 m, active area 0.016 x 0.028 m; the pad is a thin box
       0.018 x 0.003 x 0.030 m (x, y, z) on the finger's inner face. The pad frame is at the
       centre of the contact surface with the axes of left_gripper_base (x across the finger,
       y across the gap, z along the finger); the l pad faces -y, the r pad +y;
       taxel (row r = 0..6, column c = 0..3) is at x = (c - 1.5) * 0.004, z = (r - 3) * 0.004. -->
  <link name="left_gripper_l_finger_tip_pad">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.515e-07" ixy="0" ixz="0" iyy="2.04e-07" iyz="0" izz="5.55e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
      <material name="pad_blue"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
    </collision>
  </link>
  <link name="left_gripper_r_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <mass value="0.02"/>
      <inertia ixx="1.0773333e-05" ixy="0" ixz="0" iyy="1.1333333e-05" iyz="0" izz="7.7333333e-07"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
      <material name="baxter_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.004 0.04"/>
      <geometry>
        <box size="0.02 0.008 0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="left_gripper_r_finger_tip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <link name="left_gripper_r_finger_tip_pad">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.515e-07" ixy="0" ixz="0" iyy="2.04e-07" iyz="0" izz="5.55e-08"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
      <material name="pad_blue"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 -0.0015 0"/>
      <geometry>
        <box size="0.018000000000000002 0.003 0.03"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_gripper_base" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="left_hand"/>
    <child link="left_gripper_base"/>
  </joint>
  <joint name="left_gripper_l_finger_joint" type="prismatic">
    <origin rpy="0 0 0" xyz="0 0.003 0.04"/>
    <axis xyz="0 1 0"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper_l_finger"/>
    <limit effort="20.0" lower="0.0" upper="0.020833" velocity="0.1"/>
    <dynamics damping="0.7" friction="0.0"/>
  </joint>
  <joint name="left_gripper_r_finger_joint" type="prismatic">
    <origin rpy="0 0 0" xyz="0 -0.003 0.04"/>
    <axis xyz="0 1 0"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper_r_finger"/>
    <limit effort="20.0" lower="-0.020833" upper="0.0" velocity="0.1"/>
    <dynamics damping="0.7" friction="0.0"/>
    <mimic joint="left_gripper_l_finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="left_gripper_l_finger_tip_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.08"/>
    <parent link="left_gripper_l_finger"/>
    <child link="left_gripper_l_finger_tip"/>
  </joint>
  <joint name="left_gripper_l_finger_tip_pad_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 -0.003 -0.015"/>
    <parent link="left_gripper_l_finger_tip"/>
    <child link="left_gripper_l_finger_tip_pad"/>
  </joint>
  <joint name="left_gripper_r_finger_tip_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.08"/>
    <parent link="left_gripper_r_finger"/>
    <child link="left_gripper_r_finger_tip"/>
  </joint>
  <joint name="left_gripper_r_finger_tip_pad_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0.003 -0.015"/>
    <parent link="left_gripper_r_finger_tip"/>
    <child link="left_gripper_r_finger_tip_pad"/>
  </joint>
  <!-- left_gripper: the tool frame, midway between the pad centres (the manufacturer's
       description without a gripper puts it 0.025 m above left_hand). -->
  <link name="left_gripper">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="left_endpoint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.105"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper"/>
  </joint>
</robot>
