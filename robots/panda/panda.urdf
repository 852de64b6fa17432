<?xml version="1.0"?>
<!-- vcmp built-in Franka Emika Panda: 7 revolute joints, hand with fingers held fixed (open 4 cm each).
     Kinematics, limits and masses are the public Panda description values. Collision spheres are
     vcmp's own set, fitted by robots/tools/fit_spheres.py (see robots/README.md). -->
<robot name="panda">
  <link name="panda_link0">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.9"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.085"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial><origin xyz="0 -0.04 -0.05"/><mass value="2.7"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.17"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 -0.03 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 -0.12"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 -0.08 0"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link2">
    <inertial><origin xyz="0 -0.04 0.06"/><mass value="2.73"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 -0.17 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 -0.12 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link3">
    <inertial><origin xyz="0.01 0.01 -0.05"/><mass value="2.04"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.1"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0.08 0.06 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.08 0.02 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.06"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <link name="panda_link4">
    <inertial><origin xyz="-0.03 0.03 0.02"/><mass value="2.08"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="-0.08 0.095 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 0.06"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="-0.08 0.06 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <link name="panda_link5">
    <inertial><origin xyz="0 0.04 -0.12"/><mass value="3.0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0.06 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 -0.22"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0.05 -0.18"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0 0.075 0"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0.01 0.085 -0.11"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.01 0.09 -0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.01 0.08 -0.14"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.01 0.085 -0.11"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.01 0.09 -0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="panda_link6">
    <inertial><origin xyz="0.04 0 0"/><mass value="1.3"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.08 0.035 0"/><geometry><sphere radius="0.057"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.08 -0.01 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <link name="panda_link7">
    <inertial><origin xyz="0 0 0.08"/><mass value="0.2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.07"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.04 0.06 0.085"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.045 0.025 0.081"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0.06 0.04 0.085"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.02 0.04 0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="87" velocity="2.3925"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="1.8326" effort="87" velocity="2.3925"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="87" velocity="2.3925"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="0.0873" effort="87" velocity="2.3925"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="12" velocity="2.871"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0873" upper="3.8223" effort="12" velocity="2.871"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="12" velocity="2.871"/>
  </joint>
  <!-- Flange, 0.107 m along link 7 z. -->
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107"/>
  </joint>
  <!-- Hand, turned -pi/4 about the flange z axis. -->
  <link name="panda_hand">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.81"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 -0.045 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 0.015 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 0.075 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 0.045 0.045"/><geometry><sphere radius="0.029"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.05"/><geometry><sphere radius="0.029"/></geometry></collision>
    <collision><origin xyz="0 0.075 0.05"/><geometry><sphere radius="0.029"/></geometry></collision>
    <collision><origin xyz="0 -0.075 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 -0.045 0.05"/><geometry><sphere radius="0.029"/></geometry></collision>
    <collision><origin xyz="0 0.015 0.05"/><geometry><sphere radius="0.029"/></geometry></collision>
    <collision><origin xyz="0 0.045 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.01"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 -0.075 0.05"/><geometry><sphere radius="0.029"/></geometry></collision>
  </link>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="panda_leftfinger">
    <inertial><origin xyz="0 0.01 0.02"/><mass value="0.1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0.015 0.022"/><geometry><sphere radius="0.017"/></geometry></collision>
    <collision><origin xyz="0 0.008 0.044"/><geometry><sphere radius="0.017"/></geometry></collision>
  </link>
  <joint name="panda_finger_joint1" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0.065 0.0584"/>
  </joint>
  <link name="panda_rightfinger">
    <inertial><origin xyz="0 -0.01 0.02"/><mass value="0.1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 -0.008 0.044"/><geometry><sphere radius="0.017"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.022"/><geometry><sphere radius="0.017"/></geometry></collision>
  </link>
  <joint name="panda_finger_joint2" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 -0.065 0.0584"/>
  </joint>
  <!-- Grasp target: 0.212 m along link 7 z (0.107 + 0.105), turned -pi/4 with the hand. -->
  <link name="panda_grasptarget"/>
  <joint name="panda_grasptarget_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_grasptarget"/>
    <origin xyz="0 0 0.105"/>
  </joint>
</robot>
