<?xml version="1.0"?>
<!-- A small arm for the forward kinematics tests: a continuous, a revolute and a prismatic joint, a fixed
     flange with an rpy origin, and a gripper whose right finger mimics the left one. -->
<robot name="test_arm">
  <link name="base"/>
  <link name="shoulder"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="flange"/>
  <link name="finger_left"/>
  <link name="finger_right"/>
  <link name="floating_thing"/>
  <joint name="pan" type="continuous">
    <parent link="base"/><child link="shoulder"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="lift" type="revolute">
    <parent link="shoulder"/><child link="upper_arm"/>
    <origin xyz="0.05 0 0.1" rpy="0.1 -0.2 0.4"/>
    <axis xyz="0 1 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="10" velocity="1"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="forearm"/><child link="flange"/>
    <origin xyz="0.1 0.02 -0.01" rpy="1.5707963267948966 0 -0.7"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="flange"/><child link="finger_left"/>
    <origin xyz="0 0.02 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="flange"/><child link="finger_right"/>
    <origin xyz="0 -0.02 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="1" velocity="1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="0.001"/>
  </joint>
  <joint name="loose" type="floating">
    <parent link="base"/><child link="floating_thing"/>
  </joint>
</robot>
