format: symbolctl-skills
version: 1
task: kitting
config: {name: kitting, hash: d0b70407d958a6d3}
constants: [world]
skills:
- name: move
  parameters: ['?n0', '?n1', '?n2', '?n3', '?n4']
  demonstrated_with: [tray_a, tray_b, slot_a1, slot_b1, wp1]
  precondition:
  - [isATray, '?n0']
  - [isATray, '?n1']
  - [isASlot, '?n2']
  - [isASlot, '?n3']
  - [isAWorkpiece, '?n4']
  - [isInRelativePosition_0, '?n0', '?n2']
  - [isInRelativePosition_0, '?n0', '?n4']
  - [isInRelativePosition_0, '?n1', '?n3']
  - [isInRelativePosition_0, '?n2', '?n4']
  add:
  - [isInRelativePosition_0, '?n1', '?n4']
  - [isInRelativePosition_0, '?n3', '?n4']
  delete:
  - [isInRelativePosition_0, '?n0', '?n4']
  - [isInRelativePosition_0, '?n2', '?n4']
  free_places:
  - type: isAWorkpiece
    place: [isInRelativePosition_0, '?n3', '?x']
  distinct:
  - ['?n0', '?n1']
  - ['?n2', '?n3']
  object: ?n4
  place_target: ?n3
  waypoints:
  - kind: waypoint
    reference: ?n4
    position: [-0.000352, -0.00037, 0.100773]
    orientation: [-0.99999, 0.002493, -0.001267, 0.003531]
    gripper: null
  - kind: waypoint
    reference: ?n4
    position: [-9.4e-05, 0.000333, 0.000776]
    orientation: [-0.99999, 0.002493, -0.001266, 0.003531]
    gripper: null
  - kind: grasp
    reference: ?n4
    position: [-9.4e-05, 0.000333, 0.000776]
    orientation: [-0.99999, 0.002493, -0.001266, 0.003531]
    gripper: close
  - kind: waypoint
    reference: ?n4
    position: [-0.0004, -0.000513, 0.120772]
    orientation: [-0.99999, 0.002493, -0.001266, 0.003531]
    gripper: null
  - kind: waypoint
    reference: ?n3
    position: [-0.0, -0.2, 0.165]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  - kind: waypoint
    reference: ?n3
    position: [-0.0, -0.0, 0.135]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  - kind: waypoint
    reference: ?n3
    position: [-2.0e-06, -1.0e-06, 0.017]
    orientation: [-1.0, 0.0, -0.0, 0.0]
    gripper: null
  - kind: release
    reference: ?n3
    position: [-2.0e-06, -1.0e-06, 0.017]
    orientation: [-1.0, 0.0, -0.0, 0.0]
    gripper: open
  - kind: waypoint
    reference: ?n3
    position: [-0.0, -0.0, 0.117]
    orientation: [-1.0, 0.0, -0.0, 0.0]
    gripper: null
  - kind: home
    reference: world
    position: [0.449999, -0.0, 0.449999]
    orientation: [-1.0, -0.0, -0.0, 0.0]
    gripper: null
  object_final:
    reference: ?n3
    position: [0.000259, 0.000147, 0.015]
    orientation: [-0.005372, 0.003947, 0.002263, 0.999975]
  demonstrations:
  - {source: move_wp1_a1_b1.mcap, t0_ns: 1700000000300000000, t1_ns: 1700000004880000000}
