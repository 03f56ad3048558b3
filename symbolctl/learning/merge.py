"""Adding a learnt skill to a library: a new skill, a skill replaced, or a second demonstration merged by role.

Two demonstrations are one skill when a bijection of their parameters preserves the types and maps the
add and delete effects exactly (`role_bijection`); the merged model keeps what both demonstrations
share (docs/learning.md).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import replace

from symbolctl.errors import LearningError
from symbolctl.formats import pddl
from symbolctl.formats.skills import Skill, SkillLibrary
from symbolctl.symbols.predicates import is_type_predicate

# Bijections tried for the closest match that an error shows (the merge itself prunes by effects as it goes).
_CLOSEST_MATCH_LIMIT = 100_000


def add_skill(lib: SkillLibrary, skill: Skill, replace_name: str | None = None) -> str:
    """Add a learnt skill; returns what happened: 'added', 'merged', 'replaced' or 'duplicate of <name>'.

    The same name again is another demonstration of that skill, merged by role
    (`merge_demonstrations`): its effects must agree under a bijection of the parameters. Another
    name with the same model (up to the order of its parameters) is a duplicate and is not added.
    `replace_name` replaces that skill with this one.
    """
    if replace_name is not None:
        old = lib.skill(replace_name)
        lib.skills[lib.skills.index(old)] = replace(skill, name=old.name, action=replace(skill.action, name=old.name))
        return "replaced"
    for i, old in enumerate(lib.skills):
        if old.name.lower() == skill.name.lower():
            lib.skills[i] = merge_demonstrations(old, skill)
            return "merged"
    for old in lib.skills:
        if _same_model(old.action, skill.action):
            return f"duplicate of {old.name}"
    lib.skills.append(skill)
    return "added"


def merge_demonstrations(a: Skill, b: Skill) -> Skill:
    """Two demonstrations of one skill, merged by role: `b`'s parameters mapped onto `a`'s by the
    bijection under which the types and the add and delete effects agree (`role_bijection`); then
    the preconditions are intersected, and every free place and distinct pair kept only if both have
    it. `a`'s parameters, waypoints and entities stay."""
    mapping = role_bijection(a.action, b.action)
    if mapping is None:
        raise LearningError(f"skill {a.name}: the demonstrations disagree on the effects: "
                            f"{_closest_match(a.action, b.action)} (first vs new demonstration)")
    other = rename_action(b.action, mapping)
    action = replace(a.action, precondition=a.action.precondition & other.precondition,
                     free_places=a.action.free_places & other.free_places,
                     distinct=a.action.distinct & other.distinct)
    return replace(a, action=action, demonstrations=a.demonstrations + b.demonstrations)


def _same_model(a: pddl.Action, b: pddl.Action) -> bool:
    """Whether `b` is `a` with its parameters renamed: the same model, whatever order they came in."""
    for mapping in role_bijections(a, b):
        other = rename_action(b, mapping)
        if (other.precondition, other.free_places, other.distinct) == (a.precondition, a.free_places, a.distinct):
            return True
    return False


def parameter_types(action: pddl.Action) -> dict[str, frozenset[str]]:
    """Each parameter's type predicates (`isA<Type>` preconditions over it)."""
    types: dict[str, set[str]] = {p: set() for p in action.parameters}
    for atom in action.precondition:
        if len(atom) == 2 and atom[1] in types and is_type_predicate(atom[0]):
            types[atom[1]].add(atom[0])
    return {p: frozenset(t) for p, t in types.items()}


def rename_action(action: pddl.Action, mapping: Mapping[str, str]) -> pddl.Action:
    """The action with its parameters renamed by `mapping` (constants and `?x` stay)."""
    def atoms(xs: Iterable[pddl.Atom]) -> frozenset[pddl.Atom]:
        return frozenset((x[0], *(mapping.get(v, v) for v in x[1:])) for x in xs)

    return replace(action, parameters=tuple(mapping[p] for p in action.parameters),
                   precondition=atoms(action.precondition), add=atoms(action.add), delete=atoms(action.delete),
                   free_places=frozenset(pddl.FreePlace(f.type_predicate, next(iter(atoms([f.place]))))
                                         for f in action.free_places),
                   distinct=frozenset(pddl.distinct_pair(mapping[x], mapping[y]) for x, y in action.distinct))


def _type_preserving(a: pddl.Action, b: pddl.Action,
                     fits: Callable[[dict[str, str]], bool] | None = None) -> Iterator[dict[str, str]]:
    """Every bijection of `b`'s parameters onto `a`'s that keeps each parameter's types, in order:
    `b`'s parameters in turn, each to `a`'s candidates in parameter order (the identity first). With
    `fits`, a partial mapping it refuses is not extended."""
    types_a, types_b = parameter_types(a), parameter_types(b)

    def extend(i: int, mapping: dict[str, str]) -> Iterator[dict[str, str]]:
        if i == len(b.parameters):
            yield dict(mapping)
            return
        p = b.parameters[i]
        for q in a.parameters:
            if q not in mapping.values() and types_a[q] == types_b[p]:
                mapping[p] = q
                if fits is None or fits(mapping):
                    yield from extend(i + 1, mapping)
                del mapping[p]

    if sorted(map(sorted, types_a.values())) == sorted(map(sorted, types_b.values())):
        yield from extend(0, {})


def role_bijections(a: pddl.Action, b: pddl.Action) -> list[dict[str, str]]:
    """Every type-preserving bijection of `b`'s parameters onto `a`'s under which `b`'s add and delete
    effects are exactly `a`'s, in `_type_preserving`'s order. Partial mappings are pruned as soon as
    an effect atom whose arguments are all mapped is not one of `a`'s."""
    if (len(a.parameters), len(a.add), len(a.delete)) != (len(b.parameters), len(b.add), len(b.delete)):
        return []
    params = set(b.parameters)

    def fits(mapping: dict[str, str]) -> bool:
        for mine, theirs in ((b.add, a.add), (b.delete, a.delete)):
            for atom in mine:
                if all(x in mapping or x not in params for x in atom[1:]):
                    if (atom[0], *(mapping.get(x, x) for x in atom[1:])) not in theirs:
                        return False
        return True

    return list(_type_preserving(a, b, fits))


def role_bijection(a: pddl.Action, b: pddl.Action) -> dict[str, str] | None:
    """The bijection `merge_demonstrations` merges under (None: there is none). Of several, the one
    that keeps the most preconditions, free places and distinct pairs (the most specific merge);
    ties: the first in `role_bijections`' order, so the identity when it fits."""
    def kept(mapping: dict[str, str]) -> int:
        other = rename_action(b, mapping)
        return (len(a.precondition & other.precondition) + len(a.free_places & other.free_places)
                + len(a.distinct & other.distinct))

    candidates = role_bijections(a, b)
    return max(candidates, key=kept) if candidates else None  # max keeps the first of equal ones


def _closest_match(a: pddl.Action, b: pddl.Action) -> str:
    """What differs between the two demonstrations' effects under the type-preserving bijection that
    differs least (ties: the first), or how their parameters' types differ when none keeps them."""
    def diff(x: frozenset, y: frozenset) -> str:
        only_a = ", ".join(pddl.format_atom(t) for t in pddl.sorted_atoms(x - y)) or "-"
        only_b = ", ".join(pddl.format_atom(t) for t in pddl.sorted_atoms(y - x)) or "-"
        return f"{only_a} vs {only_b}"

    best = None
    for mapping in itertools.islice(_type_preserving(a, b), _CLOSEST_MATCH_LIMIT):
        other = rename_action(b, mapping)
        cost = len(a.add ^ other.add) + len(a.delete ^ other.delete)
        if best is None or cost < best[0]:
            best = (cost, mapping, other)
    if best is None:
        def typed(action: pddl.Action) -> str:
            types = parameter_types(action)
            return ", ".join(f"{p} {'/'.join(sorted(types[p])) or '(untyped)'}" for p in action.parameters)
        return f"no bijection of the parameters keeps their types: {typed(a)} vs {typed(b)}"
    _, mapping, other = best
    shown = ", ".join(f"{p}->{q}" for p, q in mapping.items() if p != q) or "the identity"
    return (f"no bijection of the parameters makes them agree; the closest ({shown}): "
            f"add {diff(a.add, other.add)}; delete {diff(a.delete, other.delete)}")


