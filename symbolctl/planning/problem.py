"""Planning problems: a grounded initial state and a goal (`symbolctl.formats.goal`) as the PDDL problem."""

from __future__ import annotations

from collections.abc import Iterable

from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.symbols import relations as symbols


def objects(config: Config) -> tuple[str, ...]:
    """The problem's objects: every entity but the world frame (a domain constant)."""
    return tuple(e.name for e in config.entities if not e.is_world)


def build_problem(domain: pddl.Domain, config: Config, state: Iterable[pddl.Atom], goal: Iterable[pddl.Atom],
                  name: str = "task") -> pddl.Problem:
    """The problem for `domain`: the config's entities, the state plus type atoms, and the goal.

    Atoms whose predicate no skill mentions can never change, so they are left out of the
    initial state (the domain does not declare them); a goal atom no skill mentions either holds
    already (it is dropped) or can never be reached (kept, so the planner and the diagnosis say so).
    """
    known = set(domain.predicates)
    init = frozenset(a for a in frozenset(state) | symbols.type_atoms(config) if a[0] in known)
    full_state = frozenset(state) | symbols.type_atoms(config)
    goal = frozenset(a for a in goal if a[0] in known or a not in full_state)
    unknown = sorted(a[0] for a in goal if a[0] not in known)
    if unknown:
        from symbolctl.errors import NoPlanError

        raise NoPlanError(f"no skill in the library can make {', '.join(unknown)} true: teach one that does")
    return pddl.Problem(name=name, domain_name=domain.name, objects=objects(config), init=init, goal=goal)
