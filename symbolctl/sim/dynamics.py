"""What MuJoCo's dynamics need beyond the kinematic cell model (`build_model(dynamics=add_dynamics)`).

Settings and parameters of `replay --physics` (`sim.physics`): MuJoCo's options, the arm's contacts
and actuators, the fingers' contacts and coupling, the holders' compliant contacts, the objects'
density and the articulations' damping.
"""

from __future__ import annotations

import mujoco
import numpy as np

from symbolctl.formats.cell import Cell
from symbolctl.geometry.blocks import mass_properties
from symbolctl.sim.model import ARM_CONTACT

TIMESTEP = 0.002            # s: MuJoCo's step (5 per tick of the simulator's clock)
NOSLIP_ITERATIONS = 2       # MuJoCo's noslip solver: no creep of a held part under its weight
ARMATURE = 0.1              # kg·m²: an arm joint's rotor inertia where the MJCF gives none (the Panda's)
FINGER_FRICTION = (1.5, 0.02, 0.0001)  # sliding, torsional (m), rolling (m)
COUPLING_SOLREF = (0.02, 1.0)           # the fingers' coupling: MuJoCo's default softness
FINGER_SOLREF = (0.005, 1.0)           # stiff finger contacts (time constant s, damping ratio), as the Panda's fingers
FINGER_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
HOLDER_SOLREF = (0.05, 1.0)            # a holder's contacts: soft (MuJoCo's default is 0.02) ...
HOLDER_SOLIMP = (0.3, 0.9, 0.005, 0.5, 2.0)  # ... and yielding over 5 mm
PART_DENSITY = 2700.0       # kg/m³: the objects, aluminium
JOINT_DAMPING = 20.0        # N·s/m (or N·m·s/rad): an articulation's joint


def add_dynamics(spec: mujoco.MjSpec, cell: Cell, tcp_site: str) -> None:
    """What MuJoCo's dynamics need beyond the cell (`build_model(dynamics=...)`): the options, the
    arm's contacts, gravity compensation, armature and actuators (gains set by `PhysicsSimulator`),
    the fingers' contacts and coupling, the objects' density and the articulations' damping."""
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.noslip_iterations = NOSLIP_ITERATIONS
    cell_bodies = {o.name for o in cell.objects} | {a.name for a in cell.articulations}
    robot = [b for top in spec.worldbody.bodies if top.name not in cell_bodies
             for b in [top, *top.find_all(mujoco.mjtObj.mjOBJ_BODY)]]
    geoms = [g for b in robot for g in b.geoms]
    # the arm's collision geoms collide with the cell; an arm with none (the kinematic built-in arm) all of its geoms
    colliding = [g for g in geoms if g.contype or g.conaffinity] or geoms
    for g in geoms:
        g.contype, g.conaffinity = (ARM_CONTACT["contype"], ARM_CONTACT["conaffinity"]) if g in colliding else (0, 0)
    for actuator in list(spec.actuators):
        spec.delete(actuator)  # the arm is driven by the actuators below only
    site = spec.site(tcp_site)
    chain = set()
    body = site.parent if site is not None else None
    while body is not None and body.name != "world":
        chain.add(body.name)
        body = body.parent
    fingers = []
    for b in robot:
        b.gravcomp = 1.0
        for joint in b.joints:
            if b.name not in chain:
                fingers.append(joint)
            elif joint.type == mujoco.mjtJoint.mjJNT_HINGE and joint.armature == 0:
                joint.armature = ARMATURE
            spec.add_actuator(name=f"{joint.name}_position", target=joint.name,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT).set_to_position(kp=1.0, kv=0.0)
        if b.name not in chain:
            for g in b.geoms:
                g.friction, g.condim = FINGER_FRICTION, 4
                g.solref, g.solimp = FINGER_SOLREF, FINGER_SOLIMP
                g.priority = 1  # a finger's contact takes the finger's parameters, not a mix with the part's
    if len(fingers) == 2 and not spec.equalities:
        # A parallel gripper's fingers move together (the Panda's equality, the 2F-85's linkage): independent
        # force-limited fingers would let a held part float sideways between them. The coupling is soft
        # (`COUPLING_SOLREF`), so that the fingers still close on both sides of a handle the TCP is a
        # millimetre off (the handle cannot move; a rigid pair would touch it with one finger only).
        spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=fingers[0].name, name2=fingers[1].name,
                          solref=COUPLING_SOLREF, solimp=FINGER_SOLIMP)
    for obj in cell.objects:
        spec.geom(f"{obj.name}_shape").density = PART_DENSITY
        if obj.com_given:
            # a part not uniformly dense (cell.yaml's `centre_of_mass`): its mass and inertia are the uniform
            # solid's, its weight acts at the given centre of mass (what decides whether a pose tips)
            volume, _, inertia = mass_properties(obj.vertices)
            body = spec.body(obj.name)
            body.explicitinertial = True
            body.mass = PART_DENSITY * volume
            body.ipos = obj.centre_of_mass
            body.fullinertia = PART_DENSITY * inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]
    reach = max((float(np.linalg.norm(o.size)) / 2 for o in cell.objects), default=0.0)
    for frame in cell.frames:
        if frame.capture is None:
            continue
        # A holder (the machine's jaws) is a clamp: it opens for the part, then closes on it. Its boxes near the
        # frame are given compliant contacts (`HOLDER_SOLREF`), so that a part put down a few millimetres off
        # in a slot exactly its width is pressed in, as an open vice would take it.
        for box in (b for f in cell.fixtures for b in f.boxes):
            local = frame.pose.position_relative_to(box.pose)
            outside = np.maximum(np.abs(local) - box.size / 2, 0.0)
            if np.linalg.norm(outside) <= frame.capture.radius + reach:
                geom = spec.geom(box.name)
                geom.solref, geom.solimp, geom.priority = HOLDER_SOLREF, HOLDER_SOLIMP, 1
    for art in cell.articulations:
        spec.joint(art.name).damping = [JOINT_DAMPING, 0.0, 0.0]  # (linear, and two reserved)
