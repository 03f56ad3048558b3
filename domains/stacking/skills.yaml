format: symbolctl-skills
version: 1
task: stacking
config: {name: stacking, hash: c15963876beee24f}
constants: [world]
skills:
- name: stack
  parameters: ['?n0', '?n1', '?n2']
  demonstrated_with: [pad_b, blk1, blk2]
  precondition:
  - [isAPad, '?n0']
  - [isABlock, '?n1']
  - [isABlock, '?n2']
  - [isInRelativePosition_0, '?n0', '?n2']
  add:
  - [isInRelativePosition_14, '?n1', '?n2']
  - [isInRelativePosition_12, '?n2', '?n1']
  delete:
  - [isInRelativePosition_0, '?n0', '?n2']
  free_places:
  - type: isABlock
    place: [isInRelativePosition_14, '?n1', '?x']
  - type: isABlock
    place: [isInRelativePosition_14, '?n2', '?x']
  - type: isABlock
    place: [isInRelativePosition_12, '?x', '?n1']
  distinct:
  - ['?n1', '?n2']
  object: ?n2
  place_target: ?n1
  waypoints:
  - kind: waypoint
    reference: ?n2
    position: [0.000173, -0.000305, 0.10049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: waypoint
    reference: ?n2
    position: [0.000167, -4.8e-05, 0.00049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: grasp
    reference: ?n2
    position: [0.000167, -4.8e-05, 0.00049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: close
  - kind: waypoint
    reference: ?n2
    position: [0.000178, -0.00046, 0.16049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [0.000463, 0.000124, 0.161094]
    orientation: [-0.999994, 0.002721, 0.002024, 0.000274]
    gripper: null
  - kind: waypoint
    reference: ?n1
    position: [-1.0e-05, 0.000185, 0.043098]
    orientation: [-0.999994, 0.002721, 0.002025, 0.000274]
    gripper: null
  - kind: release
    reference: ?n1
    position: [-1.0e-05, 0.000185, 0.043098]
    orientation: [-0.999994, 0.002721, 0.002025, 0.000274]
    gripper: open
  - kind: waypoint
    reference: ?n1
    position: [0.000396, 0.000128, 0.143097]
    orientation: [-0.999994, 0.002721, 0.002025, 0.000274]
    gripper: null
  - kind: home
    reference: world
    position: [0.449999, -0.0, 0.449999]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n1
    position: [0.001116, -7.0e-05, 0.04109]
    orientation: [0.001195, 0.001277, -0.004457, 0.999989]
  demonstrations:
  - {source: stack_blk2_on_blk1.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000004240000000}
- name: unstack
  parameters: ['?n0', '?n1', '?n2']
  demonstrated_with: [pad_c, blk1, blk2]
  precondition:
  - [isAPad, '?n0']
  - [isABlock, '?n1']
  - [isABlock, '?n2']
  - [isInRelativePosition_14, '?n1', '?n2']
  - [isInRelativePosition_12, '?n2', '?n1']
  add:
  - [isInRelativePosition_0, '?n0', '?n2']
  delete:
  - [isInRelativePosition_14, '?n1', '?n2']
  - [isInRelativePosition_12, '?n2', '?n1']
  free_places:
  - type: isABlock
    place: [isInRelativePosition_0, '?n0', '?x']
  - type: isABlock
    place: [isInRelativePosition_14, '?n2', '?x']
  distinct:
  - ['?n1', '?n2']
  object: ?n2
  place_target: ?n0
  waypoints:
  - kind: waypoint
    reference: ?n2
    position: [0.000174, -0.000305, 0.10049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: waypoint
    reference: ?n2
    position: [0.000167, -4.8e-05, 0.00049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: grasp
    reference: ?n2
    position: [0.000167, -4.8e-05, 0.00049]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: close
  - kind: waypoint
    reference: ?n2
    position: [0.000174, -0.000357, 0.120489]
    orientation: [-0.999992, -0.003742, 2.9e-05, 0.001286]
    gripper: null
  - kind: waypoint
    reference: ?n0
    position: [-0.0, -0.0, 0.185]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  - kind: waypoint
    reference: ?n0
    position: [-0.0, -0.0, 0.027]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  - kind: release
    reference: ?n0
    position: [-0.0, -0.0, 0.027]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: open
  - kind: waypoint
    reference: ?n0
    position: [-0.0, -0.0, 0.127]
    orientation: [-1.0, 0.0, -0.0, 0.0]
    gripper: null
  - kind: home
    reference: world
    position: [0.449999, -0.0, 0.449999]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n0
    position: [-0.000725, -9.3e-05, 0.024742]
    orientation: [-0.000277, 0.002636, 0.002503, 0.999993]
  demonstrations:
  - {source: unstack_blk2_from_blk1.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000004530000000}
