<!--
  A 6-axis cobot shaped after the Doosan A0509 (reach 900 mm), with a parallel gripper and a
  `tcp` site. Kinematic only: nothing here is actuated; the simulator checks its motion for collisions.

  Kinematics (joint origins, axes, limits): from Doosan's public ROS 2 description,
  doosan-robot2, dsr_description2/xacro/macro.a0509.white.xacro:
    joint_1  xyz 0 0 0.1555                        limit ±6.2832
    joint_2  rpy 0 -1.571 -1.571                   limit ±6.2832
    joint_3  xyz 0.409 0 0    rpy 0 0 1.571        limit ±2.7925 (160°)
    joint_4  xyz 0 -0.367 0   rpy 1.571 0 0        limit ±6.2832
    joint_5  rpy -1.571 0 0                        limit ±6.2832
    joint_6  xyz 0 -0.124 0   rpy 1.571 0 0        limit ±6.2832
  (1.571 rad is written π/2 exactly here.) 0.409 + 0.367 + 0.124 = 0.900 m, the A0509's reach.
  At zero the arm stands upright, as the real one does.

  Approximate (not from Doosan): the link shapes (capsules and cylinders instead of the meshes),
  the colours, and the whole gripper: a generic parallel gripper with 45 mm strokes per finger,
  the TCP 130 mm from the flange at the fingertips (tool z out of the flange, fingers closing
  along tool y; the fingers end at the TCP, so that a grasp at a block's centre keeps them off
  what the block stands on; their inertia is the 80 mm fingers' they replaced, so that the IK's
  Jacobians, which MuJoCo takes about the centre of mass, round as before). Every geom is named
  after its body, for the collision checker's messages.

  Body names are the TF frame names: base_link, link1 .. link6, tool0 (the flange).
-->
<mujoco model="a0509">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="a0509">
      <geom contype="0" conaffinity="0" material="a0509_white"/>
      <joint type="hinge" axis="0 0 1" limited="true"/>
      <default class="finger">
        <joint type="slide" range="0 0.045"/>
        <geom type="box" material="a0509_dark"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="a0509_white" rgba="0.92 0.92 0.90 1"/>
    <material name="a0509_grey" rgba="0.49 0.49 0.486 1"/>
    <material name="a0509_dark" rgba="0.18 0.18 0.20 1"/>
  </asset>

  <worldbody>
    <body name="base_link" childclass="a0509">
      <geom name="base" type="cylinder" size="0.075 0.045" pos="0 0 0.045" material="a0509_grey"/>
      <body name="link1" pos="0 0 0.1555">
        <joint name="joint1" range="-6.2832 6.2832"/>
        <geom name="link1_column" type="cylinder" size="0.065 0.06" pos="0 0 -0.05"/>
        <geom name="link1_shoulder" type="cylinder" size="0.068 0.075" quat="0.7071068 0.7071068 0 0"/>
        <body name="link2" quat="0.5 -0.5 -0.5 -0.5">
          <joint name="joint2" range="-6.2832 6.2832"/>
          <geom name="link2_upper_arm" type="capsule" size="0.055" fromto="0.04 0 0.11 0.37 0 0.11"/>
          <geom name="link2_shoulder_cap" type="cylinder" size="0.06 0.03" pos="0 0 0.09"/>
          <geom name="link2_elbow_cap" type="cylinder" size="0.058 0.03" pos="0.409 0 0.09"/>
          <body name="link3" pos="0.409 0 0" quat="0.7071068 0 0 0.7071068">
            <joint name="joint3" range="-2.7925 2.7925"/>
            <geom name="link3_elbow" type="cylinder" size="0.058 0.06" pos="0 0 0.03" material="a0509_grey"/>
            <geom name="link3_forearm" type="capsule" size="0.045" fromto="0 -0.06 0 0 -0.30 0"/>
            <body name="link4" pos="0 -0.367 0" quat="0.7071068 0.7071068 0 0">
              <joint name="joint4" range="-6.2832 6.2832"/>
              <geom name="link4_wrist1" type="cylinder" size="0.045 0.05" pos="0 0 -0.03"/>
              <body name="link5" quat="0.7071068 -0.7071068 0 0">
                <joint name="joint5" range="-6.2832 6.2832"/>
                <geom name="link5_wrist2" type="cylinder" size="0.045 0.05" material="a0509_grey"/>
                <geom name="link5_wrist3" type="capsule" size="0.04" fromto="0 -0.03 0 0 -0.09 0"/>
                <body name="link6" pos="0 -0.124 0" quat="0.7071068 0.7071068 0 0">
                  <joint name="joint6" range="-6.2832 6.2832"/>
                  <geom name="link6_flange" type="cylinder" size="0.04 0.012" pos="0 0 -0.012" material="a0509_grey"/>
                  <body name="tool0">
                    <inertial pos="0 0 0.03" mass="0.36" diaginertia="0.000408 0.00021599999999999996 0.000408"/>
                    <geom name="gripper_body" type="box" size="0.03 0.035 0.03" pos="0 0 0.03" material="a0509_dark"/>
                    <site name="tcp" pos="0 0 0.13" size="0.006" rgba="1 0.3 0 1"/>
                    <body name="finger_left">
                      <inertial pos="0 0.006 0.105" mass="0.023039999999999998"
                                diaginertia="1.2564479999999998e-05 1.339392e-05 1.3823999999999999e-06"/>
                      <joint name="finger_left" class="finger" axis="0 1 0"/>
                      <geom name="finger_left" class="finger" size="0.007 0.006 0.0325" pos="0 0.006 0.0975"/>
                    </body>
                    <body name="finger_right">
                      <inertial pos="0 -0.006 0.105" mass="0.023039999999999998"
                                diaginertia="1.2564479999999998e-05 1.339392e-05 1.3823999999999999e-06"/>
                      <joint name="finger_right" class="finger" axis="0 -1 0"/>
                      <geom name="finger_right" class="finger" size="0.007 0.006 0.0325" pos="0 -0.006 0.0975"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- Doosan's usual home: elbow and wrist bent 90°, tool pointing down; gripper open. -->
    <key name="home" qpos="0 0 1.5708 0 1.5708 0 0.045 0.045"/>
  </keyframe>
</mujoco>
