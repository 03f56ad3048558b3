format: symbolctl-skills
version: 1
task: machine_tending
config: {name: machine_tending, hash: 59d5f4ed2892a23e}
constants: [WRF]
skills:
- name: reorient_p0_p6
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_39, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_59, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.008161, 0.04442, -0.065586]
    orientation: [0.021702, -0.300345, 0.919238, 0.253621]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000836, -0.000635, -9.4e-05]
    orientation: [0.021702, -0.300343, 0.919239, 0.253619]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.000836, -0.000635, -9.4e-05]
    orientation: [0.021702, -0.300343, 0.919239, 0.253619]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.051601, 0.040989, -0.099682]
    orientation: [0.021702, -0.300343, 0.919239, 0.253619]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.053699, 0.042653, -0.103665]
    orientation: [-0.331727, -0.180425, 0.857571, 0.34925]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.001261, 0.00103, -0.004076]
    orientation: [-0.331727, -0.180425, 0.857571, 0.34925]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.001261, 0.00103, -0.004076]
    orientation: [-0.331727, -0.180425, 0.857571, 0.34925]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.05686, 0.007249, -0.061261]
    orientation: [-0.331727, -0.180425, 0.857571, 0.34925]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.001906, 0.001676, -0.005059]
    orientation: [-0.178512, -0.259612, -0.208613, 0.92586]
  demonstrations:
  - {source: reorient_p0_p6.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000005800000000}
- name: reorient_p6_p0
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_59, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_59, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.009677, 0.043909, -0.065852]
    orientation: [0.29669, 0.018911, -0.256402, 0.919715]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000289, -0.000527, 7.0e-06]
    orientation: [0.29669, 0.01891, -0.256402, 0.919715]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.000289, -0.000527, 7.0e-06]
    orientation: [0.29669, 0.01891, -0.256402, 0.919715]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.026551, 0.082195, -0.082676]
    orientation: [0.29669, 0.018911, -0.256403, 0.919715]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.025478, 0.078887, -0.07937]
    orientation: [0.372227, 0.369431, -0.123347, 0.842469]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.001363, -0.003834, 0.003314]
    orientation: [0.372228, 0.369431, -0.123346, 0.842469]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.001363, -0.003834, 0.003314]
    orientation: [0.372228, 0.369431, -0.123346, 0.842469]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.041089, 0.05363, -0.032681]
    orientation: [0.372227, 0.369431, -0.123347, 0.842469]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.000886, -0.003171, 0.00403]
    orientation: [0.17942, 0.269178, 0.203412, 0.924108]
  demonstrations:
  - {source: reorient_p6_p0.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006200000000}
- name: reorient_p6_p2
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_59, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_54, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_59, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.04277, 0.057833, -0.036765]
    orientation: [0.368487, -0.372841, 0.843592, 0.116443]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [2.0e-05, 0.000643, -0.000731]
    orientation: [0.368487, -0.37284, 0.843593, 0.116441]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [2.0e-05, 0.000643, -0.000731]
    orientation: [0.368487, -0.37284, 0.843593, 0.116441]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.027074, 0.083493, -0.083204]
    orientation: [0.368487, -0.37284, 0.843593, 0.116441]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.027119, 0.083632, -0.083343]
    orientation: [0.017609, -0.299899, 0.920392, 0.250257]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-2.6e-05, 0.000782, -0.000869]
    orientation: [0.017609, -0.299899, 0.920392, 0.250257]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-2.6e-05, 0.000782, -0.000869]
    orientation: [0.017609, -0.299899, 0.920392, 0.250257]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.009389, 0.045651, -0.06643]
    orientation: [0.017609, -0.299899, 0.920392, 0.250257]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.000247, 0.000631, 0.000515]
    orientation: [-0.183056, -0.262991, -0.205064, 0.924811]
  demonstrations:
  - {source: reorient_p6_p2.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000005800000000}
- name: reorient_p2_p6
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_54, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_59, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_54, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.041287, 0.058273, -0.036342]
    orientation: [0.378704, 0.363599, -0.120199, 0.842574]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000448, 0.000226, -0.000442]
    orientation: [0.378705, 0.363598, -0.120199, 0.842574]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.000448, 0.000226, -0.000442]
    orientation: [0.378705, 0.363598, -0.120199, 0.842574]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.089841, 0.077323, -0.017875]
    orientation: [0.378705, 0.363598, -0.120199, 0.842574]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.08969, 0.077194, -0.017846]
    orientation: [0.395876, 0.65836, 0.033875, 0.639294]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.0006, 9.8e-05, -0.000412]
    orientation: [0.395877, 0.65836, 0.033875, 0.639293]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.0006, 9.8e-05, -0.000412]
    orientation: [0.395877, 0.65836, 0.033875, 0.639293]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.068888, 0.037021, 0.014012]
    orientation: [0.395876, 0.65836, 0.033875, 0.639294]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.000518, 0.000212, 0.001095]
    orientation: [0.183607, 0.256466, 0.202725, 0.927047]
  demonstrations:
  - {source: reorient_p2_p6.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006200000000}
- name: reorient_p2_p0
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_54, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_54, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.016553, 0.055983, -0.055009]
    orientation: [0.346319, 0.192522, -0.187334, 0.898835]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000754, 0.000407, -0.000129]
    orientation: [0.34632, 0.192522, -0.187334, 0.898835]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.000754, 0.000407, -0.000129]
    orientation: [0.34632, 0.192522, -0.187334, 0.898835]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.090209, 0.076615, -0.01796]
    orientation: [0.34632, 0.192522, -0.187334, 0.898835]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.08642, 0.073439, -0.017218]
    orientation: [0.37735, 0.771706, 0.11242, 0.499439]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.004545, -0.002767, 0.000619]
    orientation: [0.37735, 0.771703, 0.11242, 0.499442]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.004545, -0.002767, 0.000619]
    orientation: [0.37735, 0.771703, 0.11242, 0.499442]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.06391, 0.013505, 0.038681]
    orientation: [0.37735, 0.771706, 0.11242, 0.499438]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.005017, -0.002897, 0.000678]
    orientation: [0.338925, 0.484883, 0.382688, 0.709625]
  demonstrations:
  - {source: reorient_p2_p0.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000007630000000}
- name: reorient_p8_p2
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_78, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_54, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_78, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.069963, 0.035854, 0.014124]
    orientation: [0.388719, 0.663383, 0.034526, 0.638458]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-4.9e-05, -0.00019, -0.000465]
    orientation: [0.388719, 0.663383, 0.034526, 0.638458]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-4.9e-05, -0.00019, -0.000465]
    orientation: [0.388719, 0.663383, 0.034526, 0.638458]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.10233, 0.024053, 0.05742]
    orientation: [0.388719, 0.663383, 0.034526, 0.638458]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.102502, 0.024093, 0.057517]
    orientation: [0.345917, 0.857213, 0.180654, 0.335993]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.00022, -0.000148, -0.000367]
    orientation: [0.345918, 0.857213, 0.180654, 0.335992]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.00022, -0.000148, -0.000367]
    orientation: [0.345918, 0.857213, 0.180654, 0.335992]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.056301, -0.00633, 0.056348]
    orientation: [0.345917, 0.857213, 0.180654, 0.335993]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.000254, -6.0e-06, -0.000336]
    orientation: [0.180476, 0.264226, 0.207183, 0.924494]
  demonstrations:
  - {source: reorient_p8_p2.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006200000000}
- name: reorient_p1_p8
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_77, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_78, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_77, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.056354, -0.005284, 0.057091]
    orientation: [0.346552, 0.856862, 0.180394, 0.336374]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000235, 0.000797, 0.0004]
    orientation: [0.346552, 0.856862, 0.180393, 0.336374]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.000235, 0.000797, 0.0004]
    orientation: [0.346552, 0.856862, 0.180393, 0.336374]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.053505, -0.040475, 0.099692]
    orientation: [0.346552, 0.856862, 0.180393, 0.336374]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.055636, -0.042126, 0.103663]
    orientation: [-0.251139, -0.920362, -0.299281, 0.017138]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.002365, -0.000853, 0.004372]
    orientation: [-0.251139, -0.920362, -0.299281, 0.017139]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.002365, -0.000853, 0.004372]
    orientation: [-0.251139, -0.920362, -0.299281, 0.017139]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.011868, -0.045614, 0.069993]
    orientation: [-0.251139, -0.920362, -0.299281, 0.017138]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.002698, -0.001593, 0.004938]
    orientation: [0.178494, 0.265361, 0.207181, 0.924554]
  demonstrations:
  - {source: reorient_p1_p8.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006200000000}
- name: reorient_p6_p1
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_59, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_77, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_59, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.070436, 0.036653, 0.014197]
    orientation: [-0.663669, 0.389983, -0.637531, 0.031805]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000754, 0.00025, -0.00061]
    orientation: [-0.663669, 0.389983, -0.637531, 0.031805]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.000754, 0.00025, -0.00061]
    orientation: [-0.663669, 0.389983, -0.637531, 0.031805]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.027775, 0.083031, -0.083175]
    orientation: [-0.663668, 0.389984, -0.63753, 0.031803]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.026694, 0.079719, -0.079876]
    orientation: [-0.335027, -0.178623, 0.857123, 0.348126]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000326, -0.00306, 0.002693]
    orientation: [-0.335027, -0.178624, 0.857122, 0.348126]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.000326, -0.00306, 0.002693]
    orientation: [-0.335027, -0.178624, 0.857122, 0.348126]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.056221, 0.002775, -0.054244]
    orientation: [-0.335027, -0.178623, 0.857122, 0.348126]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.000107, -0.002585, 0.002711]
    orientation: [-0.436878, -0.641873, -0.498241, 0.385867]
  demonstrations:
  - {source: reorient_p6_p1.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000007600000000}
- name: reorient_p1_p3
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_77, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_24, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_77, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.017177, -0.055274, 0.055029]
    orientation: [-0.8991, 0.188354, 0.19597, 0.34313]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000674, -7.0e-06, 1.2e-05]
    orientation: [-0.8991, 0.188354, 0.19597, 0.34313]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.000674, -7.0e-06, 1.2e-05]
    orientation: [-0.8991, 0.188354, 0.19597, 0.34313]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.054051, -0.041303, 0.099235]
    orientation: [-0.899105, 0.188352, 0.195973, 0.343116]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.05628, -0.04302, 0.10337]
    orientation: [-0.774331, 0.375816, -0.497188, 0.109444]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.002898, -0.001728, 0.004146]
    orientation: [-0.774331, 0.375816, -0.497188, 0.109444]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.002898, -0.001728, 0.004146]
    orientation: [-0.774331, 0.375816, -0.497188, 0.109444]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.071077, 0.014609, 0.042678]
    orientation: [-0.774331, 0.375816, -0.497188, 0.109444]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.002873, -0.00175, 0.004464]
    orientation: [-0.332445, -0.489226, -0.386085, 0.707868]
  demonstrations:
  - {source: reorient_p1_p3.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006870000000}
- name: reorient_p3_p0
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_24, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_24, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.066936, -0.015314, -0.038301]
    orientation: [-0.49711, -0.115006, 0.773906, 0.375133]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.001521, 0.000282, 4.4e-05]
    orientation: [-0.49711, -0.115006, 0.773906, 0.375133]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.001521, 0.000282, 4.4e-05]
    orientation: [-0.49711, -0.115006, 0.773906, 0.375133]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.090123, -0.075229, 0.017335]
    orientation: [-0.497116, -0.115017, 0.773905, 0.375125]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.086304, -0.072085, 0.016619]
    orientation: [-0.898744, 0.183938, 0.195725, 0.34658]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.005339, 0.003429, -0.000677]
    orientation: [-0.898744, 0.183937, 0.195725, 0.34658]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.005339, 0.003429, -0.000677]
    orientation: [-0.898744, 0.183937, 0.195725, 0.34658]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.012606, -0.052169, 0.053975]
    orientation: [-0.898744, 0.183937, 0.195725, 0.34658]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.005443, 0.002893, -0.000347]
    orientation: [-0.32971, -0.490272, -0.383704, 0.709715]
  demonstrations:
  - {source: reorient_p3_p0.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000006850000000}
- name: reorient_p0_p4
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_39, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_8, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.05159, 0.059497, -0.017028]
    orientation: [0.215849, -0.589276, 0.372143, 0.683866]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-3.7e-05, 0.000792, -4.2e-05]
    orientation: [0.215848, -0.589275, 0.372143, 0.683867]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-3.7e-05, 0.000792, -4.2e-05]
    orientation: [0.215848, -0.589275, 0.372143, 0.683867]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.052301, 0.041455, -0.100081]
    orientation: [0.215848, -0.589274, 0.372144, 0.683867]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.058842, 0.046537, -0.112584]
    orientation: [-0.110518, 0.066887, 0.415772, 0.900248]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.006506, 0.005876, -0.012546]
    orientation: [-0.110517, 0.066886, 0.415772, 0.900248]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.006506, 0.005876, -0.012546]
    orientation: [-0.110517, 0.066886, 0.415772, 0.900248]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.004223, -0.014487, -0.089872]
    orientation: [-0.110518, 0.066886, 0.415773, 0.900247]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.00634, 0.005562, -0.012322]
    orientation: [-0.547416, 0.445501, -0.100097, 0.701316]
  demonstrations:
  - {source: reorient_p0_p4.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000008890000000}
- name: reorient_p4_p0
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_8, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_8, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.051226, 0.059561, -0.01669]
    orientation: [0.59346, 0.214572, -0.681621, 0.370346]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000785, 0.000994, -0.000405]
    orientation: [0.593461, 0.214571, -0.681621, 0.370346]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.000785, 0.000994, -0.000405]
    orientation: [0.593461, 0.214571, -0.681621, 0.370346]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.056189, 0.084343, 0.064456]
    orientation: [0.59346, 0.214572, -0.681622, 0.370346]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.049069, 0.073925, 0.056347]
    orientation: [0.901619, 0.413599, -0.06234, 0.110148]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.007902, -0.009425, -0.008517]
    orientation: [0.901619, 0.413599, -0.06234, 0.110149]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.007902, -0.009425, -0.008517]
    orientation: [0.901619, 0.413599, -0.06234, 0.110149]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.006197, 0.010591, 0.06892]
    orientation: [0.901619, 0.413599, -0.06234, 0.110148]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.007777, -0.009931, -0.009179]
    orientation: [0.536826, -0.447828, 0.102346, 0.707668]
  demonstrations:
  - {source: reorient_p4_p0.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000005910000000}
- name: reorient_p4_p2
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_8, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_54, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_8, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.019687, 0.066412, -0.039825]
    orientation: [0.213812, 0.452364, -0.85491, 0.13704]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.009476, 0.013262, 0.010944]
    orientation: [0.213812, 0.452364, -0.85491, 0.13704]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.009476, 0.013262, 0.010944]
    orientation: [0.213812, 0.452364, -0.85491, 0.13704]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.056466, 0.082402, 0.066727]
    orientation: [0.213812, 0.452364, -0.85491, 0.13704]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.051791, 0.075523, 0.061176]
    orientation: [-0.84728, -0.344862, 0.242289, 0.323239]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.006203, 0.008447, 0.007058]
    orientation: [-0.84728, -0.344862, 0.242289, 0.323239]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.006203, 0.008447, 0.007058]
    orientation: [-0.84728, -0.344862, 0.242289, 0.323239]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.046365, -0.037483, 0.048459]
    orientation: [-0.84728, -0.344862, 0.242289, 0.323239]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.004094, 0.000382, -0.022324]
    orientation: [0.369257, -0.486439, -0.616798, 0.496575]
  demonstrations:
  - {source: reorient_p4_p2.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000005680000000}
- name: reorient_p0_p7
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_39, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_64, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.017955, 0.003456, -0.077456]
    orientation: [0.110581, -0.022387, -0.898505, 0.424217]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.00054, -0.000839, 0.000503]
    orientation: [0.11058, -0.022387, -0.898505, 0.424217]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.00054, -0.000839, 0.000503]
    orientation: [0.11058, -0.022387, -0.898505, 0.424217]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.052947, 0.040337, -0.099287]
    orientation: [0.11058, -0.022387, -0.898505, 0.424217]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.057514, 0.043925, -0.107981]
    orientation: [0.446004, 0.141658, -0.787793, 0.400494]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.005105, 0.00275, -0.008196]
    orientation: [0.446008, 0.141661, -0.787792, 0.40049]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.005105, 0.00275, -0.008196]
    orientation: [0.446008, 0.141661, -0.787792, 0.40049]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.052247, 0.049183, -0.053154]
    orientation: [0.446005, 0.141657, -0.787793, 0.400493]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.004584, 0.003351, -0.007932]
    orientation: [0.28955, -0.238927, 0.051815, 0.925413]
  demonstrations:
  - {source: reorient_p0_p7.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000004740000000}
- name: reorient_p7_p0
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_64, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_64, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.01839, 0.003119, -0.076922]
    orientation: [-0.029773, -0.116205, 0.431572, 0.894067]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.00029, -0.000645, 0.000776]
    orientation: [-0.029774, -0.116205, 0.431572, 0.894067]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [-0.00029, -0.000645, 0.000776]
    orientation: [-0.029774, -0.116205, 0.431572, 0.894067]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.001979, -0.031183, -0.115261]
    orientation: [-0.029773, -0.116205, 0.431572, 0.894067]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.001832, -0.028523, -0.105151]
    orientation: [-0.192663, 0.234786, 0.387327, 0.87048]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.000142, 0.002016, 0.010886]
    orientation: [-0.192663, 0.234785, 0.387327, 0.87048]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-0.000142, 0.002016, 0.010886]
    orientation: [-0.192663, 0.234785, 0.387327, 0.87048]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.020903, -0.039368, -0.054355]
    orientation: [-0.192663, 0.234786, 0.387327, 0.87048]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.000501, 0.003011, 0.012138]
    orientation: [-0.294987, 0.240177, -0.047145, 0.923621]
  demonstrations:
  - {source: reorient_p7_p0.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000008860000000}
- name: reorient_p7_p5
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_64, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_94, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_64, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.02137, -0.040688, -0.065461]
    orientation: [-0.238112, -0.185972, -0.871899, 0.385368]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.00038, -6.8e-05, -6.6e-05]
    orientation: [-0.238113, -0.185972, -0.871899, 0.385368]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.00038, -6.8e-05, -6.6e-05]
    orientation: [-0.238113, -0.185972, -0.871899, 0.385368]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.002687, -0.029575, -0.116341]
    orientation: [-0.238113, -0.185972, -0.871899, 0.385368]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.002803, -0.030692, -0.120745]
    orientation: [0.113674, -0.024342, -0.896652, 0.427202]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000261, -0.001186, -0.004471]
    orientation: [0.113677, -0.02434, -0.896652, 0.4272]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.000261, -0.001186, -0.004471]
    orientation: [0.113677, -0.02434, -0.896652, 0.4272]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.018236, 0.003092, -0.082307]
    orientation: [0.113674, -0.024342, -0.896652, 0.427202]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [-0.000117, -0.000679, -0.004854]
    orientation: [0.286391, -0.240915, 0.050977, 0.925927]
  demonstrations:
  - {source: reorient_p7_p5.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000004730000000}
- name: reorient_p5_p7
  parameters: ['?n0', '?n1']
  demonstrated_with: [Gripper, Workpiece]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isInRelativeOrientation_94, '?n0', '?n1']
  add:
  - [isInRelativeOrientation_64, '?n0', '?n1']
  delete:
  - [isInRelativeOrientation_94, '?n0', '?n1']
  object: ?n1
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [-0.020477, -0.040591, -0.065823]
    orientation: [-0.187337, 0.237023, 0.388275, 0.870613]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000902, 0.00023, -0.000427]
    orientation: [-0.187337, 0.237024, 0.388275, 0.870613]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.000902, 0.00023, -0.000427]
    orientation: [-0.187337, 0.237024, 0.388275, 0.870613]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [-0.055641, -0.083308, -0.065421]
    orientation: [-0.187337, 0.237023, 0.388275, 0.870613]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-0.053501, -0.080145, -0.06296]
    orientation: [-0.321664, 0.55215, 0.287029, 0.713636]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.003043, 0.003394, 0.002033]
    orientation: [-0.321664, 0.55215, 0.287029, 0.713637]
    gripper: null
  - kind: release
    reference: ?n1
    position: [0.003043, 0.003394, 0.002033]
    orientation: [-0.321664, 0.55215, 0.287029, 0.713637]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [-0.04523, -0.058692, -0.012632]
    orientation: [-0.321664, 0.55215, 0.287029, 0.713636]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.002715, 0.002952, 0.002141]
    orientation: [-0.291485, 0.242271, -0.052971, 0.92387]
  demonstrations:
  - {source: reorient_p5_p7.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000008870000000}
- name: open_door
  parameters: ['?n0']
  demonstrated_with: [MachineDoor]
  precondition:
  - [isAMachineDoor, '?n0']
  - [isInRelativePosition_42, WRF, '?n0']
  add:
  - [isInRelativePosition_46, WRF, '?n0']
  delete:
  - [isInRelativePosition_42, WRF, '?n0']
  object: ?n0
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n0
    position: [-0.115944, -0.150847, -0.041974]
    orientation: [0.650952, 0.654904, 0.268032, 0.274811]
    gripper: null
  - kind: waypoint
    reference: ?n0
    position: [-0.059231, -0.151384, -0.098395]
    orientation: [0.650952, 0.654903, 0.268034, 0.274811]
    gripper: null
  - kind: grasp
    reference: ?n0
    position: [-0.059231, -0.151384, -0.098395]
    orientation: [0.650952, 0.654903, 0.268034, 0.274811]
    gripper: close
  - kind: waypoint
    reference: ?n0
    position: [-0.059825, 0.248592, -0.102796]
    orientation: [0.650952, 0.654904, 0.268031, 0.274811]
    gripper: null
  - kind: release
    reference: ?n0
    position: [-0.059825, 0.248592, -0.102796]
    orientation: [0.650952, 0.654904, 0.268031, 0.274811]
    gripper: open
  - kind: waypoint
    reference: ?n0
    position: [-0.116537, 0.249129, -0.046374]
    orientation: [0.650952, 0.654904, 0.268032, 0.274811]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n0
    position: [-0.00105, 0.399136, -0.00411]
    orientation: [-0.003082, -0.004433, 0.001459, 0.999984]
  demonstrations:
  - {source: open_door.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000009620000000}
- name: close_door
  parameters: ['?n0']
  demonstrated_with: [MachineDoor]
  precondition:
  - [isAMachineDoor, '?n0']
  - [isInRelativePosition_46, WRF, '?n0']
  add:
  - [isInRelativePosition_42, WRF, '?n0']
  delete:
  - [isInRelativePosition_46, WRF, '?n0']
  object: ?n0
  place_target: null
  waypoints:
  - kind: waypoint
    reference: ?n0
    position: [-0.11577, -0.149833, -0.042565]
    orientation: [0.654275, 0.654364, 0.266852, 0.269299]
    gripper: null
  - kind: waypoint
    reference: ?n0
    position: [-0.05964, -0.150085, -0.099568]
    orientation: [0.654275, 0.654364, 0.266852, 0.269299]
    gripper: null
  - kind: grasp
    reference: ?n0
    position: [-0.05964, -0.150085, -0.099568]
    orientation: [0.654275, 0.654364, 0.266852, 0.269299]
    gripper: close
  - kind: waypoint
    reference: ?n0
    position: [-0.060119, -0.550083, -0.098269]
    orientation: [0.654275, 0.654364, 0.266852, 0.269299]
    gripper: null
  - kind: release
    reference: ?n0
    position: [-0.060119, -0.550083, -0.098269]
    orientation: [0.654275, 0.654364, 0.266852, 0.269299]
    gripper: open
  - kind: waypoint
    reference: ?n0
    position: [-0.11625, -0.54983, -0.041266]
    orientation: [0.654276, 0.654364, 0.266853, 0.269298]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n0
    position: [0.000757, -0.399927, 0.000902]
    orientation: [0.001363, 0.001492, 0.001154, 0.999997]
  demonstrations:
  - {source: close_door.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000009620000000}
- name: load
  parameters: ['?n0', '?n1', '?n2', '?n3']
  demonstrated_with: [Gripper, Workpiece, MachineDoor, MachineJaws]
  precondition:
  - [isAGripper, '?n0']
  - [isAWorkpiece, '?n1']
  - [isAMachineDoor, '?n2']
  - [isAMachineJaw, '?n3']
  - [isInRelativeOrientation_39, '?n0', '?n1']
  - [isInRelativePosition_46, WRF, '?n2']
  add:
  - [isInRelativePosition_0, '?n2', '?n1']
  - [isInRelativePosition_0, '?n3', '?n1']
  delete:
  - [isInRelativeOrientation_39, '?n0', '?n1']
  free_places:
  - type: isAWorkpiece
    place: [isInRelativePosition_0, '?n3', '?x']
  object: ?n1
  place_target: ?n3
  waypoints:
  - kind: waypoint
    reference: ?n1
    position: [0.051969, 0.058308, -0.016652]
    orientation: [0.217988, -0.592328, 0.369126, 0.682184]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.00019, -0.000468, -0.000391]
    orientation: [0.217987, -0.592327, 0.369127, 0.682185]
    gripper: null
  - kind: grasp
    reference: ?n1
    position: [0.00019, -0.000468, -0.000391]
    orientation: [0.217987, -0.592327, 0.369127, 0.682185]
    gripper: close
  - kind: waypoint
    reference: ?n1
    position: [0.052922, 0.041052, -0.09987]
    orientation: [0.217987, -0.592326, 0.369128, 0.682185]
    gripper: null
  - kind: waypoint
    reference: ?n3
    position: [-0.176777, -0.0, 0.176777]
    orientation: [-0.0, 0.92388, -0.0, 0.382683]
    gripper: null
  - kind: waypoint
    reference: ?n3
    position: [-0.0, -0.0, -0.0]
    orientation: [0.0, 0.92388, 0.0, 0.382683]
    gripper: null
  - kind: release
    reference: ?n3
    position: [-0.0, -0.0, -0.0]
    orientation: [0.0, 0.92388, 0.0, 0.382683]
    gripper: open
  - kind: waypoint
    reference: ?n3
    position: [-0.176777, -0.0, 0.176776]
    orientation: [-0.0, 0.92388, 0.0, 0.382683]
    gripper: null
  - kind: home
    reference: WRF
    position: [0.399999, -0.3, 0.449999]
    orientation: [1.0, -0.0, 0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n3
    position: [9.7e-05, -0.000729, 0.00023]
    orientation: [0.424087, -0.855516, -0.057476, 0.291444]
  demonstrations:
  - {source: load.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000013640000000}
