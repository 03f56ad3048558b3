"""Learning a skill's PDDL action model and waypoints from one demonstration (paper section 3.2).

From the initial and final states of a segment: activated A = S1∖S0, deactivated D = S0∖S1,
held H = S0∩S1. The parameters are the entities the demonstration names as its arguments (`start
<skill> <entity> …`, in that order), then the other entities in A ∪ D (in config order), lifted to
`?n0 ?n1 …`; the world frame stays a constant. Preconditions: the parameters' type predicates, D,
and the held atoms whose arguments are all parameters or the constant. Effects: A, and `not` D.
Parameters of one type were bound to different entities, so they must stay different: `(not (=
?a ?b))` for each such pair (`pddl.Action.distinct`).

Waypoints: each `waypoint`, `grasp` and `release` event of the demonstration stores the TCP pose
(the pose of the entity of type `Gripper`) in the frame of a reference entity, taken at the
skill's start, chosen by this decision tree (after Zanchettin 2023). It is decided by what moves,
as the events' recorded poses show it, never by a waypoint's index:

1. The *object* is the non-world, non-gripper entity in the most atoms of A ∪ D (ties: config
   order); none → every waypoint is in the world frame (a free motion).
2. The *place target* is another non-world, non-gripper entity that an activated atom relates to
   the object (several: the relation with the smallest threshold, i.e. the tightest fit). The
   *source* likewise, from the deactivated atoms: where the object was.
3. The approach, the grasp and the lift are relative to the object's pose at the start. The lift
   is the `waypoint` events after the grasp up to and including the one at which the object first
   clears its source: it leaves the source relation's threshold box (with no source: it is more
   than `LIFT_CLEARANCE_M` from its start position). A waypoint at which the object is already
   nearer its final position than its start is the carry, not the lift.
4. From the first waypoint after the lift (the carry, the approach to the place, the release and
   the retreat), relative to the place target. With no place target (a reorientation, a door
   moved along its rail), still relative to the object's pose at the start; with no grasp, every
   waypoint is.
5. The demonstration's last pose (back at the scan pose) is a `home` waypoint in the world frame.

At plan time each reference resolves to the grounded entity, whose pose in the scene observed
before the step maps the waypoints back to the world, so a skill taught on one object, source and
target replays on another object of the same type, from another source, to another target.

Places must be free (beyond the paper): when the effect activates a place atom for the object
(an atom relating the place target to the object), the action also requires that no entity of
the object's type is in that place symbol at the start, `(forall (?x) (imply (isA<Type> ?x) (not
(place ?x))))`, written as a `pddl.FreePlace`; it is learnt only when it held in the demonstration,
and switched off by `learning: {places_must_be_free: false}` in the config.

The moved object must be free (beyond the paper), when the skill puts its object into a place: the
object may itself be a place of the kind it leaves or enters. For each atom `p(E, object)` of A ∪ D
(E its place target or its source, neither the world nor the gripper) and each type T whose every
entity x (but the object) the config relates to the object, `(object, x)`, with the partition of
`(E, object)` (the same threshold and bins, so `p` means the same there), the action requires that
no entity of type T is in `p` of the object, `(forall (?x) (imply (isA<T> ?x) (not (p object
?x))))`: nothing stands on the block being moved. Learnt only when it held at the start, switched
off by `learning: {objects_must_be_free: false}`.
"""

from __future__ import annotations

import itertools
import re
from collections import Counter
from collections.abc import Sequence

import numpy as np

from symbolctl.errors import LearningError
from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.formats.skills import Skill, Waypoint
from symbolctl.formats.trace import Event, PoseRecord, State
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.grounding import motion
from symbolctl.learning.segment import Segment
from symbolctl.symbols import relations as symbols

GRIPPER_TYPE = motion.TCP_TYPE
# How far the object must move from its start position to clear a source no relation names: beyond
# grasp jitter and camera noise (~1 mm), well under any deliberate lift.
LIFT_CLEARANCE_M = 0.02
_GRIPPER_COMMAND = {"grasp": "close", "release": "open", "waypoint": None}


def tool_entity(config: Config) -> str:
    """The entity whose pose is the TCP: the one of type `Gripper`."""
    tools = motion.tcp_entities(config)
    if len(tools) != 1:
        raise LearningError(f"config {config.name}: the learner needs exactly one entity of type {GRIPPER_TYPE} "
                            f"(the TCP), found {len(tools)}")
    return tools[0]


def check_entities(config: Config, state: State, where: str) -> None:
    names = {e.name for e in config.entities}
    for atom in state:
        for arg in atom[1:]:
            if arg not in names:
                raise LearningError(f"{where}: entity {arg!r} in {pddl.format_atom(atom)} is not in config "
                                    f"{config.name}")


def split_arguments(text: str, config: Config, where: str) -> tuple[str, tuple[str, ...]]:
    """A demonstrated skill name and the arguments it names: `stack blk2 blk1` → (`stack`, (blk2, blk1))
    when every word after the first is an entity of the config; a name without such words is all name.

    Raises:
        LearningError: some words after the first name entities and others do not (a misspelt entity).
    """
    first, *rest = text.split()
    names = {e.name for e in config.entities}
    known = [w for w in rest if w in names]
    if not known:
        return text, ()
    unknown = [w for w in rest if w not in names]
    if unknown:
        raise LearningError(f"{where}: 'start {text}' names the arguments {', '.join(known)}, but "
                            f"{', '.join(repr(w) for w in unknown)} is no entity of config {config.name}")
    return first, tuple(rest)


def check_arguments(arguments: Sequence[str], config: Config, where: str) -> tuple[str, ...]:
    """Named arguments: entities of the config, not the world frame (a constant), each once."""
    names = {e.name for e in config.entities}
    for arg in arguments:
        if arg not in names:
            raise LearningError(f"{where}: argument {arg!r} is not an entity of config {config.name} "
                                f"(entities: {', '.join(sorted(names))})")
        if arg == config.world.name:
            raise LearningError(f"{where}: argument {arg!r} is the world frame, a PDDL constant, not a parameter")
    twice = next((a for a, n in Counter(arguments).items() if n > 1), None)
    if twice is not None:
        raise LearningError(f"{where}: argument {twice!r} is named twice")
    return tuple(arguments)


def learn_skill(segment: Segment, config: Config, name: str | None = None,
                arguments: Sequence[str] | None = None) -> Skill:
    """The action model and waypoints of one demonstration.

    Args:
        name: the skill name (default: the segment's, from its `start <name>` event).
        arguments: the entities the demonstration names as the skill's first parameters, when its
            start event names none.
    """
    where = segment.describe()
    check_entities(config, segment.initial | segment.final, where)
    demonstrated, named = split_arguments(segment.name, config, where) if segment.name else (None, ())
    given = name or demonstrated
    named = check_arguments(named or arguments or (), config, where)
    s0, s1 = segment.initial, segment.final
    activated, deactivated, held = s1 - s0, s0 - s1, s0 & s1
    if not activated and not deactivated:
        raise LearningError(f"{where}: no symbolic change between start and stop, nothing learnt; "
                            f"{_coarsest_relation_hint(segment, config)}")
    world = config.world.name
    order = {e.name: i for i, e in enumerate(config.entities)}
    involved = {arg for atom in activated | deactivated for arg in atom[1:] if arg != world}
    entities = [*named, *sorted(involved - set(named), key=order.__getitem__)]
    lift = {entity: pddl.parameter_name(i) for i, entity in enumerate(entities)}
    lift[world] = world

    def lifted(atoms: State) -> frozenset[pddl.Atom]:
        return frozenset((a[0], *(lift[x] for x in a[1:])) for a in atoms)

    types = frozenset((symbols.type_predicate(config.entity(e).type), lift[e]) for e in entities)
    held_here = frozenset(a for a in held if all(x in lift for x in a[1:]))
    skill_name = pddl_name(given) if given else generated_name(lifted(activated), lifted(deactivated))
    tool = tool_entity(config)
    obj, target = _object_and_target(config, activated, deactivated, tool)
    source = _object_and_target(config, activated, deactivated, tool, toward=deactivated)[1]
    free = _free_places(config, s0, activated, obj, target, lift) if config.places_must_be_free else frozenset()
    if config.objects_must_be_free:
        free |= _free_object(config, s0, activated | deactivated, obj, target, tool, lift)
    distinct = frozenset(pddl.distinct_pair(lift[a], lift[b]) for a, b in itertools.combinations(entities, 2)
                         if config.entity(a).type == config.entity(b).type)
    action = pddl.Action(name=skill_name, parameters=tuple(lift[e] for e in entities),
                         precondition=types | lifted(deactivated) | lifted(held_here),
                         add=lifted(activated), delete=lifted(deactivated), free_places=free, distinct=distinct)
    waypoints = _waypoints(segment, config, tool, obj, target, source, lift, where)
    final = None
    if obj is not None and obj in segment.final_poses:
        ref = target if target is not None else obj
        final = _relative_waypoint("final", lift[ref], segment.initial_poses, ref, segment.final_poses[obj], None,
                                   where)
    return Skill(name=skill_name, action=action, demonstrated_with=tuple(entities),
                 object=None if obj is None else lift[obj], place_target=None if target is None else lift[target],
                 waypoints=waypoints, object_final=final,
                 demonstrations=({"source": segment.source, "t0_ns": segment.t0_ns, "t1_ns": segment.t1_ns},))


def pddl_name(text: str) -> str:
    """A demonstrated skill name as a PDDL name: `pick up box` → `pick_up_box`, `2nd` → `s_2nd`."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "_", text.strip()).strip("_") or "skill"
    return name if name[0].isalpha() else f"s_{name}"


def generated_name(add: frozenset[pddl.Atom], delete: frozenset[pddl.Atom]) -> str:
    """A stable name from the effects, for demonstrations without a `start <name>` event."""
    import hashlib

    text = repr((pddl.sorted_atoms(add), pddl.sorted_atoms(delete)))
    return "s_" + hashlib.sha256(text.encode()).hexdigest()[:8]


def _object_and_target(config: Config, activated: State, deactivated: State, tool: str,
                       toward: State | None = None) -> tuple[str | None, str | None]:
    """The object and the place target: the tightest entity an atom of `toward` (default: the
    activated atoms) relates to the object; with `toward` the deactivated atoms, the source."""
    world = config.world.name
    order = {e.name: i for i, e in enumerate(config.entities)}
    counts: Counter[str] = Counter(arg for atom in activated | deactivated for arg in atom[1:]
                                   if arg not in (world, tool))
    if not counts:
        return None, None
    obj = min(counts, key=lambda e: (-counts[e], order[e]))
    thresholds = {(r.reference, r.target): r.threshold for r in config.relations}
    candidates = []
    for atom in activated if toward is None else toward:
        ends = atom[1:]
        if obj in ends:
            other = [x for x in ends if x != obj]
            if other and other[0] not in (world, tool):
                pair = tuple(ends)
                candidates.append((thresholds.get(pair, np.inf), order[other[0]], other[0]))
    target = min(candidates)[2] if candidates else None
    return obj, target


def _free_places(config: Config, s0: State, activated: State, obj: str | None, target: str | None,
                 lift: dict[str, str]) -> frozenset[pddl.FreePlace]:
    """The places the skill puts its object into, that must be free: each activated atom relating the
    place target to the object, with the object lifted to `?x` over the object's type. Kept only
    when it held in the demonstration (no other entity of that type was in that place at the start)."""
    if obj is None or target is None:
        return frozenset()
    obj_type = config.entity(obj).type
    others = [e.name for e in config.entities if e.type == obj_type and e.name != obj]
    out = set()
    for atom in activated:
        if set(atom[1:]) != {obj, target}:
            continue
        if any((atom[0], *(e if x == obj else x for x in atom[1:])) in s0 for e in others):
            continue  # another one was there: this place holds more than one
        place = (atom[0], *(pddl.FREE_VARIABLE if x == obj else lift[x] for x in atom[1:]))
        out.add(pddl.FreePlace(symbols.type_predicate(obj_type), place))
    return frozenset(out)


def _free_object(config: Config, s0: State, changed: State, obj: str | None, target: str | None, tool: str,
                 lift: dict[str, str]) -> frozenset[pddl.FreePlace]:
    """Nothing may be in the moved object's place: for each changed atom `p(E, object)` (E a place
    target or source, not the world or the gripper), and each type all of whose entities the config
    relates to the object with the partition of `(E, object)`, none of them in `p` of the object.
    Only for a skill that puts its object into a place; kept when it held at the start."""
    if obj is None or target is None:
        return frozenset()
    world = config.world.name
    partition = {(r.reference, r.target): (r.threshold, r.position_bins, r.orientation_bins)
                 for r in config.relations}
    out = set()
    for atom in changed:
        if len(atom) != 3 or atom[2] != obj or atom[1] in (world, tool) or (atom[1], obj) not in partition:
            continue
        kind = partition[(atom[1], obj)]
        for obj_type in sorted({e.type for e in config.entities if not e.is_world and e.name not in (obj, tool)}):
            members = [e.name for e in config.entities if e.type == obj_type and e.name not in (obj, tool)]
            if not members or not all(partition.get((obj, x)) == kind for x in members):
                continue  # `p` of the object means something else for some entity of this type
            if any((atom[0], obj, x) in s0 for x in members):
                continue  # one was there: the object was not free
            out.add(pddl.FreePlace(symbols.type_predicate(obj_type), (atom[0], lift[obj], pddl.FREE_VARIABLE)))
    return frozenset(out)


def _relative_waypoint(kind: str, reference: str, ref_poses: dict[str, PoseRecord], ref_entity: str | None,
                       pose: PoseRecord, gripper: str | None, where: str) -> Waypoint:
    local = Pose.of(*pose)
    if ref_entity is not None:
        if ref_entity not in ref_poses:
            raise LearningError(f"{where}: no pose of {ref_entity} at the start of the demonstration")
        local = local.relative_to(Pose.of(*ref_poses[ref_entity]))
    p, q = local.canonical()
    return Waypoint(kind=kind, reference=reference, position=tuple(round(float(v), 6) for v in p),
                    orientation=tuple(round(float(v), 6) for v in q), gripper=gripper)


def _waypoints(segment: Segment, config: Config, tool: str, obj: str | None, target: str | None,
               source: str | None, lift: dict[str, str], where: str) -> tuple[Waypoint, ...]:
    world = config.world.name
    out = []
    phase = "approach"  # then "lift" after the grasp, then "place" once the object has cleared its source
    cleared = False  # whether the object had cleared its source at the previous waypoint
    for event in segment.waypoints:
        # the object's pose too: without it the lift cannot be followed (the waypoints' frames would be guessed)
        for entity in (tool, obj):
            if entity is not None and entity not in event.poses:
                raise LearningError(f"{where}: the {event.kind} event at {event.t_ns / 1e9:.3f} s has no pose of "
                                    f"{entity}")
        if phase == "lift" and (cleared or event.kind != "waypoint" or _nearer_the_end(segment, obj, event)):
            phase = "place"
        if obj is None:
            ref = None
        elif phase == "place" and target is not None:
            ref = target
        else:
            ref = obj
        out.append(_relative_waypoint(event.kind, lift[ref] if ref else world, segment.initial_poses, ref,
                                      event.poses[tool], _GRIPPER_COMMAND[event.kind], where))
        if event.kind == "grasp" and phase == "approach":
            phase = "lift"
        if phase == "lift" and obj is not None:
            cleared = _cleared(config, segment, obj, source, event)
    if tool in segment.final_poses:
        out.append(_relative_waypoint("home", world, segment.initial_poses, None, segment.final_poses[tool], None,
                                      where))
    return tuple(out)


def _cleared(config: Config, segment: Segment, obj: str, source: str | None, event: Event) -> bool:
    """Whether the object has cleared its source at `event`: outside the source relation's threshold
    box, or with no source more than `LIFT_CLEARANCE_M` from its start position."""
    if obj not in event.poses or obj not in segment.initial_poses:
        return True  # nothing tells where the object is: the lift cannot be followed further
    now = {**segment.initial_poses, **event.poses}
    relation = next((r for r in config.relations if {r.reference, r.target} == {obj, source}), None)
    if relation is None or not all(e in now for e in (relation.reference, relation.target)):
        moved = Pose.of(*now[obj]).position - Pose.of(*segment.initial_poses[obj]).position
        return float(np.linalg.norm(moved)) > LIFT_CLEARANCE_M
    relative = Pose.of(*now[relation.target]).relative_to(Pose.of(*now[relation.reference]))
    return float(np.max(np.abs(relative.position))) > relation.threshold


def _nearer_the_end(segment: Segment, obj: str | None, event: Event) -> bool:
    """Whether the object is nearer its final position than its start at `event` (then it is carried)."""
    if obj is None or not all(obj in poses for poses in (event.poses, segment.initial_poses, segment.final_poses)):
        return False
    now, start, end = (Pose.of(*poses[obj]).position for poses in (event.poses, segment.initial_poses,
                                                                    segment.final_poses))
    return bool(np.linalg.norm(now - end) < np.linalg.norm(now - start))


def _coarsest_relation_hint(segment: Segment, config: Config) -> str:
    """Which relation's relative pose changed most, relative to its bin size, between start and stop."""
    a, b = segment.initial_poses, segment.final_poses
    best = None
    for r in config.relations:
        if not all(e in a and e in b for e in (r.reference, r.target)):
            continue
        before, after = (Pose.of(*poses[r.target]).relative_to(Pose.of(*poses[r.reference])) for poses in (a, b))
        moved = float(np.linalg.norm(after.position - before.position))
        turned = float(np.rad2deg(so3.angle_between(before.orientation, after.orientation)[0]))
        score = max(moved / (2 * r.threshold / r.position_bins), turned / (360.0 / r.orientation_bins))
        if best is None or score > best[0]:
            best = (score, r, moved, turned)
    if best is None or best[0] < 1e-3:
        return "no relative pose changed either: was anything demonstrated?"
    _, r, moved, turned = best
    return (f"the relative pose that changed most is ({r.reference}, {r.target}): moved {moved * 1000:.0f} mm, "
            f"turned {turned:.1f} deg, with {r.position_bins} position and {r.orientation_bins} orientation "
            "bins/axis: that relation may be too coarse")
