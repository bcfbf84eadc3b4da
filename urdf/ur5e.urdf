<?xml version="1.0"?>
<!--
  Universal Robots UR5e: the one robot file of samlfd_ros.
  Pinocchio (samlfd_ros.robot.model) and MuJoCo (samlfd_ros.robot.sim, via mujoco.MjSpec)
  both load this file, so planner and simulator share one kinematic and inertial model.

  Kinematics: the DH parameters Universal Robots publishes for the UR5e
    d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 [m]
    alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)
  Each joint origin is Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i) of the DH chain, written as URDF
  xyz/rpy, so every link frame is the DH frame i-1 turned by its joint angle. tool0 is DH
  frame 6 (the flange, z out of the tool plate). As in ur_description, base_link is the REP-103
  frame and the DH base frame ("base", the controller's frame) is base_link turned by pi about z.
  Joint names, link names, base_link and tool0 follow ur_description.

  Limits: position +-2 pi (elbow +-pi), velocity pi rad/s (180 deg/s), effort 150 N m for
  the first three joints and 28 N m for the wrists.

  Inertial parameters: link masses of ur_description's UR5e physical parameters
  (3.761, 8.058, 2.846, 1.37, 1.3, 0.365 kg; base 4.0 kg) and the centres of mass Universal
  Robots publishes (given in DH frame i, expressed here in the link frame). Inertia tensors
  are uniform solid cylinders of each link's size about its centre of mass (an approximation).

  Geometry: simple cylinders for both visual and collision.
-->
<robot name="ur5e">
  <material name="ur_grey">
    <color rgba="0.7 0.7 0.7 1.0"/>
  </material>
  <material name="ur_blue">
    <color rgba="0.2 0.45 0.75 1.0"/>
  </material>

  <link name="base_link"/>

  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443333" ixy="0" ixz="0" iyy="0.00443333" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.086"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.086"/></geometry>
    </collision>
  </link>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 -0.02561" rpy="0 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.0104368" ixy="0" ixz="0" iyy="0.0104368" iyz="0" izz="0.0067698"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0117486" ixy="0" ixz="0" iyy="0.127164" iyz="0" izz="0.127164"/>
    </inertial>
    <visual>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.069" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.138"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
    </collision>
  </link>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.0022768" ixy="0" ixz="0" iyy="0.0375824" iyz="0" izz="0.0375824"/>
    </inertial>
    <visual>
      <origin xyz="-0.1961 0 0.01" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3922"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.14"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="-0.1961 0 0.01" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3922"/></geometry>
    </collision>
  </link>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 -0.0018" rpy="0 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.00233756" ixy="0" ixz="0" iyy="0.00233756" iyz="0" izz="0.00138713"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 -0.0018" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00221813" ixy="0" ixz="0" iyy="0.00221813" iyz="0" izz="0.00131625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.001159" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.000164524" ixy="0" ixz="0" iyy="0.000164524" iyz="0" izz="0.000256641"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01725" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.0345"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01725" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.0345"/></geometry>
    </collision>
  </link>

  <link name="base"/>
  <link name="flange"/>
  <link name="tool0"/>

  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793"
           effort="150.0"/>
  </joint>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793"
           effort="150.0"/>
  </joint>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.141592653589793"
           effort="150.0"/>
  </joint>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793"
           effort="28.0"/>
  </joint>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.0997 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793"
           effort="28.0"/>
  </joint>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0996 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793"
           effort="28.0"/>
  </joint>

  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>

  <joint name="wrist_3_link-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>

  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
