<?xml version="1.0"?>
<!-- swivel test fixture: the iiwa 7 of issue 12 written as ROS descriptions write it: every axis "0 0 1" in a joint frame turned by rpy,
     the lateral offsets of the real arm (along the joint axes), and the arm mounted on a wall by a fixed joint from "world". -->
<robot name="iiwa7_wall">
  <link name="world"/>
  <link name="link_0"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="link_7"/>
  <link name="link_ee"/>
  <joint name="wall_mount" type="fixed">
    <parent link="world"/>
    <child link="link_0"/>
    <origin xyz="0 0.05 1.0" rpy="1.5708 0 0"/>
  </joint>
  <joint name="A1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.15" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="1.710422666954443"/>
  </joint>
  <joint name="A2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.0 -0.011 0.19000000000000003" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="1.710422666954443"/>
  </joint>
  <joint name="A3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.0 -0.21000000000000002 0.011000000000000012" rpy="-1.5707963267948966 0.0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="1.7453292519943295"/>
  </joint>
  <joint name="A4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.0 -0.011 0.18999999999999995" rpy="1.5707963267948966 0.0 -3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="2.2689280275926285"/>
  </joint>
  <joint name="A5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.19000000000000006 0.011000000000000012" rpy="-0.7853981633974483 1.5707963267948966 0.7853981633974483"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="2.443460952792061"/>
  </joint>
  <joint name="A6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="-0.062 0.0 0.20999999999999985" rpy="1.5707963267948966 0.0 1.5707963267948968"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="3.141592653589793"/>
  </joint>
  <joint name="A7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0.0 0.09100000000000019 0.062000000000000006" rpy="0.7853981633974483 1.5707963267948966 2.3561944901923453"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="300" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_ee" type="fixed">
    <parent link="link_7"/>
    <child link="link_ee"/>
    <origin xyz="0.0 0.0 0.03499999999999992" rpy="0.0 0.0 1.5707963267948966"/>
  </joint>
</robot>
