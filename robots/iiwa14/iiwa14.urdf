<?xml version="1.0"?>
<!-- vcmp built-in KUKA LBR iiwa 14 R820, one arm on a fixed base. Kinematics, limits and inertias are
     the public iiwa14 description values. Collision spheres are vcmp's own set, fitted by
     robots/tools/fit_spheres.py (see robots/README.md). Flange frame: iiwa_link_ee (tool0 convention:
     0.045 m along link 7 z, x axis along the tool direction); iiwa_link_ee_kuka has z along the tool. -->
<robot name="iiwa14">
  <link name="base"/>
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07"/><mass value="5"/><inertia ixx="0.05" iyy="0.06" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><sphere radius="0.125"/></geometry></collision>
    <collision><origin xyz="0 0 0.14"/><geometry><sphere radius="0.105"/></geometry></collision>
    <collision><origin xyz="-0.08 0 0.103"/><geometry><sphere radius="0.085"/></geometry></collision>
    <collision><origin xyz="-0.08 0 0.04"/><geometry><sphere radius="0.085"/></geometry></collision>
  </link>
  <joint name="iiwa_base_joint" type="fixed">
    <parent link="base"/>
    <child link="iiwa_link_0"/>
  </joint>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.03 0.12"/><mass value="5.76"/><inertia ixx="0.033" iyy="0.0333" izz="0.0123" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.001"/><geometry><sphere radius="0.085"/></geometry></collision>
    <collision><origin xyz="0 -0.043 0.102"/><geometry><sphere radius="0.076"/></geometry></collision>
    <collision><origin xyz="0.01 -0.025 0.043"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.025 0.043"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.045 0.102"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0.0003 0.059 0.042"/><mass value="6.35"/><inertia ixx="0.0305" iyy="0.011" izz="0.0304" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.01"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0.18 0"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0 0 0.045"/><geometry><sphere radius="0.095"/></geometry></collision>
    <collision><origin xyz="0 0.085 0.037"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="0 0.13 0.02"/><geometry><sphere radius="0.071"/></geometry></collision>
    <collision><origin xyz="0 0.04 0.054"/><geometry><sphere radius="0.076"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.03 0.13"/><mass value="3.5"/><inertia ixx="0.025" iyy="0.0238" izz="0.0076" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0.045 0.215"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0 0 0.035"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0 0 0.215"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0 0.048 0.126"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="-0.01 0.023 0.086"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0.005 0.056 0.175"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0.01 0.023 0.086"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="-0.01 0.056 0.175"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="176" velocity="1.7453292519943295"/>
  </joint>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0.067 0.034"/><mass value="3.5"/><inertia ixx="0.017" iyy="0.006" izz="0.0164" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0.01 0.046"/><geometry><sphere radius="0.083"/></geometry></collision>
    <collision><origin xyz="0 0.184 0"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0.01 0.06 0.052"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="-0.01 0.12 0.034"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0.01 0.12 0.034"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="176" velocity="1.3089969389957472"/>
  </joint>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0.0001 0.021 0.076"/><mass value="3.5"/><inertia ixx="0.01" iyy="0.0087" izz="0.00449" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.034"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision><origin xyz="0 0.065 0.166"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0.012 0.06 0.116"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="-0.012 0.031 0.075"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="-0.011 0.065 0.18"/><geometry><sphere radius="0.041"/></geometry></collision>
    <collision><origin xyz="0.012 0.031 0.075"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.012 0.065 0.185"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="-0.012 0.06 0.116"/><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.0006 0.0004"/><mass value="1.8"/><inertia ixx="0.0049" iyy="0.0047" izz="0.0036" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.085"/></geometry></collision>
    <collision><origin xyz="0 0 -0.059"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.03 0.011"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.02"/><mass value="1.2"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.001"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_flange_joint" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <link name="iiwa_link_ee_kuka"/>
  <joint name="iiwa_flange_kuka_joint" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee_kuka"/>
    <origin xyz="0 0 0.045"/>
  </joint>
</robot>
