# Labelled tuning examples for configs/machine_tending.yaml, written by
# demos/machine_tending/make_examples.py from demos/machine_tending/cell.yaml.
version: 1
config: machine_tending.yaml
examples:
- name: Pose 0
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.055]
      orientation: [0.424832, -0.8562, -0.058823, 0.288061]
- name: Pose 1
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.055]
      orientation: [-0.288061, -0.058823, 0.8562, 0.424832]
- name: Pose 2
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.06]
      orientation: [-0.504091, 0.563831, 0.647019, 0.096712]
- name: Pose 3
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.06]
      orientation: [0.096712, -0.647019, 0.563831, 0.504091]
- name: Pose 4
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.07]
      orientation: [0.258808, -0.401735, -0.341996, 0.809115]
- name: Pose 5
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.07]
      orientation: [-0.341996, 0.809115, -0.258808, 0.401735]
- name: Pose 6
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.064749]
      orientation: [0.50273, -0.768515, -0.381999, 0.103557]
- name: Pose 7
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.07182]
      orientation: [-0.415004, 0.901262, -0.108231, 0.06152]
- name: Pose 8
  relation: [Gripper, Workpiece]
  scene:
    Gripper:
      position: [0.4, -0.3, 0.45]
      orientation: [1.0, 0.0, 0.0, 0.0]
    Workpiece:
      position: [0.4, -0.3, 0.064749]
      orientation: [-0.42871, 0.273308, 0.813536, 0.282258]
- name: door closed
  relation: [WRF, MachineDoor]
  scene:
    MachineDoor:
      position: [0.35, 0.35, 0.35]
      orientation: [0.0, 0.0, 0.0, 1.0]
- name: door open
  relation: [WRF, MachineDoor]
  scene:
    MachineDoor:
      position: [0.35, 0.75, 0.35]
      orientation: [0.0, 0.0, 0.0, 1.0]
