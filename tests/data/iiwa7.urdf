<?xml version="1.0"?>
<!-- swivel test fixture written from issue 12's numbers: axes z, y, z, -y, z, y, z; origins along z, lateral offsets along the joint axes; link_ee 0.035 m beyond joint 7's frame (LBR iiwa 7 R800) -->
<robot name="lbr_iiwa7_r800">
  <link name="link_0"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="link_7"/>
  <link name="link_ee"/>
  <joint name="A1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="1.710422666954443"/>
  </joint>
  <joint name="A2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0.01 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="1.710422666954443"/>
  </joint>
  <joint name="A3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 -0.01 0.21" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="1.7453292519943295"/>
  </joint>
  <joint name="A4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0.02 0.19" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="2.2689280275926285"/>
  </joint>
  <joint name="A5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 -0.02 0.19" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="2.443460952792061"/>
  </joint>
  <joint name="A6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0.005 0.21" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="3.141592653589793"/>
  </joint>
  <joint name="A7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 -0.005 0.091" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="300" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_ee" type="fixed">
    <parent link="link_7"/>
    <child link="link_ee"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
</robot>
