"""Delete-relaxed grounding: the actions instantiated over the objects, kept where reachable.

The domain's actions are instantiated over the objects, keeping the instances whose preconditions
are reachable when delete effects are ignored (the relaxation Fast Downward's translator grounds
with). Both the direct SAS translator and the diagnosis work on it.

A free place (a quantified negative precondition) is expanded over the objects of its type into
the instance's `absent` atoms. The relaxation ignores them, as Fast Downward's does (an atom that
must be false can be made false by a delete); the search (breadth-first, the SAS task) checks them.
Distinct parameters (`(not (= ?a ?b))`) are static: an instance binding such a pair to one object
is never made.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from symbolctl.formats.pddl import (
    Action,
    Atom,
    Domain,
    binds_distinct,
    ground_action,
    ground_free_places,
    natural_key,
    sorted_atoms,
)


@dataclass(frozen=True)
class GroundAction:
    """One instance of a domain action over concrete objects, named by its `step`, (name, *arguments), as plan
    steps are; `absent`: the atoms that must not hold (its free places expanded over the objects)."""

    step: tuple[str, ...]
    pre: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]
    absent: frozenset[Atom] = frozenset()

    @classmethod
    def of(cls, action: Action, args: tuple[str, ...], facts: frozenset[Atom]) -> GroundAction:
        """`action` over `args`, its free places expanded over the objects whose type atom is in `facts`."""
        return cls((action.name, *args), *ground_action(action, args), ground_free_places(action, args, facts))

    @property
    def name(self) -> str:
        return self.step[0]

    @property
    def args(self) -> tuple[str, ...]:
        return self.step[1:]

    def applicable(self, state: frozenset[Atom]) -> bool:
        return self.pre <= state and self.absent.isdisjoint(state)

    @property
    def label(self) -> str:
        """`name(arg, …)`, as shown to the user."""
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class GroundTask:
    """The relaxed-reachable atoms and the action instances applicable within that closure."""

    reachable: frozenset[Atom]
    actions: tuple[GroundAction, ...]


def ground_task(domain: Domain, objects: Sequence[str], init: Iterable[Atom]) -> GroundTask:
    """Ground `domain` over `objects` (plus its constants) by delete-relaxed exploration from init.

    Semi-naive: an action is re-matched only against atoms that became reachable since, so a
    library of a thousand skills over a hundred poses grounds in milliseconds.

    Returns:
        The reachable atoms and the applicable instances, in domain order then argument order.
    """
    init = frozenset(init)
    universe = tuple(dict.fromkeys(tuple(domain.constants) + tuple(objects)))
    reachable: set[Atom] = set()
    by_predicate: dict[str, list[Atom]] = {}
    # For each predicate, the (action index, precondition) pairs it can trigger.
    triggers: dict[str, list[tuple[int, Atom]]] = {}
    for i, action in enumerate(domain.actions):
        for pre in action.precondition:
            triggers.setdefault(pre[0], []).append((i, pre))
    found: dict[tuple[int, tuple[str, ...]], GroundAction] = {}
    queue: deque[Atom] = deque()

    def reach(atom: Atom) -> None:
        if atom not in reachable:
            reachable.add(atom)
            by_predicate.setdefault(atom[0], []).append(atom)
            queue.append(atom)

    def instantiate(i: int, binding: dict[str, str]) -> None:
        action = domain.actions[i]
        free = [p for p in action.parameters if p not in binding]
        for values in _product(universe, len(free)):
            full = {**binding, **dict(zip(free, values))}
            args = tuple(full[p] for p in action.parameters)
            if (i, args) in found or not binds_distinct(action, args):
                continue
            instance = GroundAction.of(action, args, init)
            found[(i, args)] = instance
            for atom in sorted_atoms(instance.add):
                reach(atom)

    for atom in sorted_atoms(init):
        reach(atom)
    for i, action in enumerate(domain.actions):
        if not action.precondition:
            instantiate(i, {})
    while queue:
        atom = queue.popleft()
        for i, pre in triggers.get(atom[0], ()):
            binding = _unify(pre, atom, {}, set(domain.actions[i].parameters))
            if binding is None:
                continue
            others = [p for p in domain.actions[i].precondition if p is not pre]
            for full in _match(others, binding, by_predicate, set(domain.actions[i].parameters)):
                instantiate(i, full)
    ordered = sorted(found.items(), key=lambda kv: (kv[0][0], tuple(natural_key(a)
                                                                    for a in kv[0][1])))
    return GroundTask(frozenset(reachable), tuple(g for _, g in ordered))


def _product(universe: tuple[str, ...], n: int) -> Iterable[tuple[str, ...]]:
    if n == 0:
        yield ()
        return
    for head in universe:
        for tail in _product(universe, n - 1):
            yield (head, *tail)


def _unify(pattern: Atom, atom: Atom, binding: dict[str, str],
           variables: set[str]) -> dict[str, str] | None:
    if pattern[0] != atom[0] or len(pattern) != len(atom):
        return None
    out = dict(binding)
    for p, a in zip(pattern[1:], atom[1:]):
        if p in variables:
            if out.setdefault(p, a) != a:
                return None
        elif p != a:
            return None
    return out


def _match(patterns: list[Atom], binding: dict[str, str], by_predicate: dict[str, list[Atom]],
           variables: set[str]) -> Iterable[dict[str, str]]:
    if not patterns:
        yield binding
        return
    first, rest = patterns[0], patterns[1:]
    # Snapshot: atoms reached while matching are handled when they leave the queue.
    for atom in list(by_predicate.get(first[0], ())):
        extended = _unify(first, atom, binding, variables)
        if extended is not None:
            yield from _match(rest, extended, by_predicate, variables)


def ground_library(domain: Domain, objects: Sequence[str],
                   init: Iterable[Atom]) -> tuple[GroundAction, ...]:
    """Every instance whose *static* preconditions (predicates no action changes, e.g. the
    `isA<Type>` ones) hold in init, reachable or not: the whole skill library, as a graph shows it.
    """
    init = frozenset(init)
    changed = {a[0] for action in domain.actions for a in action.add | action.delete}
    universe = tuple(dict.fromkeys(tuple(domain.constants) + tuple(objects)))
    by_predicate: dict[str, list[Atom]] = {}
    for atom in sorted_atoms(init):
        by_predicate.setdefault(atom[0], []).append(atom)
    out = []
    for action in domain.actions:
        variables = set(action.parameters)
        static = sorted_atoms(a for a in action.precondition if a[0] not in changed)
        instances = set()
        for binding in _match(static, {}, by_predicate, variables):
            free = [p for p in action.parameters if p not in binding]
            for values in _product(universe, len(free)):
                full = {**binding, **dict(zip(free, values))}
                args = tuple(full[p] for p in action.parameters)
                if binds_distinct(action, args):
                    instances.add(args)
        for args in sorted(instances, key=lambda xs: tuple(natural_key(x) for x in xs)):
            out.append(GroundAction.of(action, args, init))
    return tuple(out)


def unreachable_goals(domain: Domain, objects: Sequence[str], init: Iterable[Atom],
                      goal: Iterable[Atom]) -> list[Atom]:
    """The goal atoms that no sequence of actions can make true, even ignoring deletes."""
    reachable = ground_task(domain, objects, init).reachable
    return [g for g in sorted_atoms(goal) if g not in reachable]
