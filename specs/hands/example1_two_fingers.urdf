<?xml version="1.0"?>
<!-- The two fingers of Example 1 (specs/example1.yaml; the sliding/rolling paper, Tables 1-2) as a
     planar URDF: four revolute joints about z per finger, links of 0.02 m, the fingertip centre
     0.02 m past the last joint and turned by +-30 deg, the fingertip's surface 0.005 m further along
     its x axis (hand.fingers[].contact_offset). The root link "base" is the grasp's base frame.
     Joint values (the configuration of Table 1) are in the spec, not here. Lengths m, angles rad. -->
<robot name="example1_two_fingers">
  <link name="base"/>
  <link name="right_l1"/> <link name="right_l2"/> <link name="right_l3"/> <link name="right_l4"/>
  <link name="right_tip"/>
  <joint name="right_j1" type="revolute">
    <parent link="base"/> <child link="right_l1"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="right_j2" type="revolute">
    <parent link="right_l1"/> <child link="right_l2"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="right_j3" type="revolute">
    <parent link="right_l2"/> <child link="right_l3"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="right_j4" type="revolute">
    <parent link="right_l3"/> <child link="right_l4"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_l4"/> <child link="right_tip"/>
    <origin xyz="0.02 0 0" rpy="0 0 0.5235987755982988"/>
  </joint>
  <link name="left_l1"/> <link name="left_l2"/> <link name="left_l3"/> <link name="left_l4"/>
  <link name="left_tip"/>
  <joint name="left_j1" type="revolute">
    <parent link="base"/> <child link="left_l1"/>
    <origin xyz="-0.025 0 0" rpy="0 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="left_j2" type="revolute">
    <parent link="left_l1"/> <child link="left_l2"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="left_j3" type="revolute">
    <parent link="left_l2"/> <child link="left_l3"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="left_j4" type="revolute">
    <parent link="left_l3"/> <child link="left_l4"/>
    <origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/>
  </joint>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_l4"/> <child link="left_tip"/>
    <origin xyz="0.02 0 0" rpy="0 0 -0.5235987755982988"/>
  </joint>
</robot>
