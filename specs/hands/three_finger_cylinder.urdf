<?xml version="1.0"?>
<!-- The three-finger hand of specs/modal_three_finger_cylinder.yaml (Zhen Lu 1994, Sec. 12) as a URDF:
     each D-H row a_i, alpha_i, d_i, theta_i becomes a revolute joint about z at the previous link, its
     origin Trans_z(d) Trans_x(a) Rot_x(alpha) of the row before; the finger bases sit where the D-H
     spec places them (the fingertips on the contacts P_A, P_B, P_C); the root link "palm" is the
     object frame (origin at the cylinder centroid, its axis along y). Lengths m, angles rad. -->
<robot name="three_finger_cylinder_hand">
  <link name="palm"/>
  <link name="a_link1"/>
  <joint name="a_j1" type="revolute">
    <parent link="palm"/>
    <child link="a_link1"/>
    <origin xyz="0.0 -0.08535533905932739 -0.11535533905932738" rpy="0.0 0.0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="a_link2"/>
  <joint name="a_j2" type="revolute">
    <parent link="a_link1"/>
    <child link="a_link2"/>
    <origin xyz="0.05 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="a_link3"/>
  <joint name="a_j3" type="revolute">
    <parent link="a_link2"/>
    <child link="a_link3"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="a_tip"/>
  <joint name="a_tip_joint" type="fixed">
    <parent link="a_link3"/>
    <child link="a_tip"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="b_link1"/>
  <joint name="b_j1" type="revolute">
    <parent link="palm"/>
    <child link="b_link1"/>
    <origin xyz="-0.09990065408754482 -0.08535533905932739 0.05767766952966367" rpy="2.0943951023931953 0.0 1.5707963267948968"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="b_link2"/>
  <joint name="b_j2" type="revolute">
    <parent link="b_link1"/>
    <child link="b_link2"/>
    <origin xyz="0.05 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="b_link3"/>
  <joint name="b_j3" type="revolute">
    <parent link="b_link2"/>
    <child link="b_link3"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="b_tip"/>
  <joint name="b_tip_joint" type="fixed">
    <parent link="b_link3"/>
    <child link="b_tip"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="c_link1"/>
  <joint name="c_j1" type="revolute">
    <parent link="palm"/>
    <child link="c_link1"/>
    <origin xyz="0.0999006540875448 -0.08535533905932739 0.05767766952966372" rpy="-2.0943951023931957 0.0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="c_link2"/>
  <joint name="c_j2" type="revolute">
    <parent link="c_link1"/>
    <child link="c_link2"/>
    <origin xyz="0.05 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="c_link3"/>
  <joint name="c_j3" type="revolute">
    <parent link="c_link2"/>
    <child link="c_link3"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="c_tip"/>
  <joint name="c_tip_joint" type="fixed">
    <parent link="c_link3"/>
    <child link="c_tip"/>
    <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
