<?xml version="1.0"?>
<!-- swivel test fixture: the iiwa 7 of issue 12 with its zero bent at the elbow (the forearm along x at A4 = 0, A4 limited to +-80 deg), so the import needs a joint offset of pi/2 on joint 4 -->
<robot name="bent_arm">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="l7"/>
  <link name="tcp"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.15"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.19"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0 0 0.21"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0 0 0.19"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.3962634015954636" upper="1.3962634015954636" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0.19 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="0.21 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="1.5"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="l6"/>
    <child link="l7"/>
    <origin xyz="0.091 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="100" velocity="1.5"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="l7"/>
    <child link="tcp"/>
    <origin xyz="0.035 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
