"""STRIPS PDDL skill models: a small typed data model and a deterministic writer.

We write untyped STRIPS (`(:requirements :strips)`): entity types are the unary `isA<Type>`
predicates of the paper's Fig. 8, so nothing beyond STRIPS is needed and every planner reads it.
An action renders exactly in the shape of Fig. 8 (one atom per line, adds before `not` deletes).

Two extensions, each declared in the requirements only by a domain that uses it (`requirements`),
so a domain without them is written exactly as before:

- a free place (`FreePlace`, learnt when a skill puts its object into a place, or for the object it
  moves): a quantified negative precondition, one line per place after the atoms,

      (forall (?x) (imply (isAWorkpiece ?x) (not (isInRelativePosition_0 ?n3 ?x))))

  (`FREE_PLACE_REQUIREMENTS`; `imply` is disjunctive in PDDL's grammar);
- distinct parameters (`Action.distinct`, learnt for parameters of one type): `(not (= ?n0 ?n1))`,
  one line per pair after the atoms (`:equality`).

Fast Downward's translator and unified-planning's PDDL reader both read them (tested).

PDDL identifiers are case-insensitive (Fast Downward lower-cases every token and prints plans in
lower case), so the writer refuses names that only differ in case: a plan read back must map to
exactly one entity, predicate and action.

No parser: symbolctl never reads PDDL back (a library's `domain.pddl` is derived from its
`skills.yaml`, and checked to be). The tests have one (tests/pddl_parser.py) to check that what is
written reads back to the same model.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from symbolctl.errors import ConfigError

Atom = tuple[str, ...]
"""(predicate, *arguments); lifted arguments are variables `?n0`, `?n1`, …"""

REQUIREMENTS = ":strips"
EQUALITY_REQUIREMENT = ":equality"
FREE_PLACE_REQUIREMENTS = ":strips :negative-preconditions :disjunctive-preconditions :universal-preconditions"
FREE_VARIABLE = "?x"
"""The variable a free place quantifies over (the learner's parameters are `?n<i>`)."""

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_\-]*\Z")
_VARIABLE = re.compile(r"\?[A-Za-z][A-Za-z0-9_\-]*\Z")
# Words the PDDL readers treat specially; an entity or predicate with such a name confuses them.
_RESERVED = frozenset({"and", "or", "not", "imply", "either", "exists", "forall", "when",
                       "define", "domain", "problem", "object", "number", "preference"})
_DIGITS = re.compile(r"(\d+)")


def parameter_name(i: int) -> str:
    """The i-th lifted parameter, `?n<i>` (the learner's convention)."""
    return f"?n{i}"


@dataclass(frozen=True)
class FreePlace:
    """A place that must be free: no object of type `type_predicate` is in `place` (an atom in which
    `FREE_VARIABLE` stands for that object), e.g. no workpiece in the slot `?n3`."""

    type_predicate: str
    place: Atom

    def pddl(self) -> str:
        x = FREE_VARIABLE
        return f"(forall ({x}) (imply ({self.type_predicate} {x}) (not {format_atom(self.place)})))"


@dataclass(frozen=True)
class Action:
    """A lifted STRIPS action: preconditions, add and delete effects over `parameters`, the places
    that must be free (quantified negative preconditions), and the pairs of parameters that must be
    bound to different objects (each pair sorted, `natural_key` order)."""

    name: str
    parameters: tuple[str, ...]                          # '?n0', '?n1', ...: the atoms' variables
    precondition: frozenset[Atom]                        # over parameters and constants
    add: frozenset[Atom]
    delete: frozenset[Atom]
    free_places: frozenset[FreePlace] = frozenset()      # (forall (?x) (imply (isA<Type> ?x) (not place)))
    distinct: frozenset[tuple[str, str]] = frozenset()   # (not (= ?a ?b))


@dataclass(frozen=True)
class Domain:
    """A STRIPS domain: predicate arities, constants (e.g. the world frame) and actions."""

    name: str
    predicates: Mapping[str, int]
    constants: tuple[str, ...]
    actions: tuple[Action, ...]
    _by_name: dict[str, Action] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_name", {a.name.lower(): a for a in self.actions})

    def action(self, name: str) -> Action:
        """The action called `name` (case-insensitive, as in PDDL)."""
        try:
            return self._by_name[name.lower()]
        except KeyError:
            raise ConfigError(f"domain {self.name}: no action {name!r}") from None


@dataclass(frozen=True)
class Problem:
    """A STRIPS problem. `objects` excludes the domain's constants."""

    name: str
    domain_name: str
    objects: tuple[str, ...]
    init: frozenset[Atom]
    goal: frozenset[Atom]


def natural_key(text: str) -> tuple:
    """Sort key ordering embedded numbers numerically (`_9` < `_16`, `?n2` < `?n10`)."""
    return tuple(int(part) if part.isdigit() else part for part in _DIGITS.split(text))


def atom_key(atom: Atom) -> tuple:
    """The writer's atom order: by arity, then arguments, then predicate (type atoms first, in
    parameter order, as in Fig. 8)."""
    return (len(atom), tuple(natural_key(a) for a in atom[1:]), natural_key(atom[0]))


def sorted_atoms(atoms: Iterable[Atom]) -> list[Atom]:
    return sorted(atoms, key=atom_key)


def sorted_free_places(places: Iterable[FreePlace]) -> list[FreePlace]:
    """In the writer's order: by place atom, then type."""
    return sorted(places, key=lambda f: (atom_key(f.place), f.type_predicate))


def sorted_pairs(pairs: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """Distinct pairs in the writer's order."""
    return sorted(pairs, key=lambda p: (natural_key(p[0]), natural_key(p[1])))


def distinct_pair(a: str, b: str) -> tuple[str, str]:
    """The pair `(a, b)` in its canonical order (`natural_key`), as `Action.distinct` holds it."""
    return (a, b) if natural_key(a) <= natural_key(b) else (b, a)


def format_distinct(pair: tuple[str, str]) -> str:
    return f"(not (= {pair[0]} {pair[1]}))"


def format_atom(atom: Atom) -> str:
    return "(" + " ".join(atom) + ")"


def format_fact(atom: Atom) -> str:
    """`pred(a, b)`: the notation of goal files and of the paper's semantic states."""
    return f"{atom[0]}({', '.join(atom[1:])})"


def ground_action(action: Action, args: Sequence[str]) -> tuple[frozenset[Atom], frozenset[Atom],
                                                                  frozenset[Atom]]:
    """Substitute `args` for the action's parameters.

    Returns:
        (precondition, add, delete) as ground atoms; constants stay as they are.
    """
    if len(args) != len(action.parameters):
        raise ConfigError(f"action {action.name} takes {len(action.parameters)} arguments, "
                          f"got {len(args)}")
    binding = dict(zip(action.parameters, args))

    def ground(atoms: frozenset[Atom]) -> frozenset[Atom]:
        return frozenset((a[0], *(binding.get(x, x) for x in a[1:])) for a in atoms)

    return ground(action.precondition), ground(action.add), ground(action.delete)


def binds_distinct(action: Action, args: Sequence[str]) -> bool:
    """Whether the instance `args` binds every pair of `action.distinct` to two different objects."""
    if not action.distinct:
        return True
    binding = dict(zip(action.parameters, args))
    return all(binding[a] != binding[b] for a, b in action.distinct)


def ground_free_places(action: Action, args: Sequence[str], facts: Iterable[Atom]) -> frozenset[Atom]:
    """The atoms that must not hold for the instance `args`: each free place expanded over the objects
    whose type atom is in `facts` (type predicates are static, so the initial state tells the types)."""
    if not action.free_places:
        return frozenset()
    binding = dict(zip(action.parameters, args))
    typed: dict[str, list[str]] = {}
    for atom in facts:
        if len(atom) == 2:
            typed.setdefault(atom[0], []).append(atom[1])
    out = set()
    for free in action.free_places:
        for obj in typed.get(free.type_predicate, ()):
            out.add((free.place[0], *(obj if x == FREE_VARIABLE else binding.get(x, x) for x in free.place[1:])))
    return frozenset(out)


# --- checks --------------------------------------------------------------------------------------


def _check_name(name: str, what: str) -> None:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(f"{what} {name!r} is not a PDDL name (a letter, then letters, digits, "
                          "'_' or '-')")
    if name.lower() in _RESERVED:
        raise ConfigError(f"{what} {name!r} is a PDDL keyword")


def _check_atom(atom: Atom, predicates: Mapping[str, int], terms: set[str], where: str) -> None:
    if not atom or atom[0] not in predicates:
        raise ConfigError(f"{where}: undeclared predicate in {format_atom(atom)}")
    if len(atom) - 1 != predicates[atom[0]]:
        raise ConfigError(f"{where}: {atom[0]} takes {predicates[atom[0]]} arguments, "
                          f"got {format_atom(atom)}")
    for arg in atom[1:]:
        if arg not in terms:
            raise ConfigError(f"{where}: unknown argument {arg!r} in {format_atom(atom)}")


def check_domain(domain: Domain) -> None:
    """Raise `ConfigError` if the domain cannot be written as valid, unambiguous PDDL."""
    _check_name(domain.name, "domain name")
    for p, arity in domain.predicates.items():
        _check_name(p, "predicate")
        if not isinstance(arity, int) or arity < 0:
            raise ConfigError(f"predicate {p}: arity must be a non-negative integer, got {arity!r}")
    _check_distinct_list(list(domain.predicates), "predicate")
    for c in domain.constants:
        _check_name(c, "constant")
    _check_distinct_list(domain.constants, "constant")
    for action in domain.actions:
        _check_name(action.name, "action")
        for v in action.parameters:
            if not _VARIABLE.match(v):
                raise ConfigError(f"action {action.name}: parameter {v!r} is not a ?variable")
        _check_distinct_list(action.parameters, f"action {action.name}: parameter")
        terms = set(action.parameters) | set(domain.constants)
        for atom in action.precondition | action.add | action.delete:
            _check_atom(atom, domain.predicates, terms, f"action {action.name}")
        for free in action.free_places:
            if FREE_VARIABLE in action.parameters or FREE_VARIABLE not in free.place[1:]:
                raise ConfigError(f"action {action.name}: a free place must quantify over {FREE_VARIABLE}, "
                                  f"not a parameter: {free.pddl()}")
            _check_atom((free.type_predicate, FREE_VARIABLE), domain.predicates, {FREE_VARIABLE},
                        f"action {action.name}")
            _check_atom(free.place, domain.predicates, terms | {FREE_VARIABLE}, f"action {action.name}")
        for pair in action.distinct:
            if len(pair) != 2 or pair[0] == pair[1] or not set(pair) <= set(action.parameters):
                raise ConfigError(f"action {action.name}: distinct parameters must be two of its parameters, "
                                  f"got {pair!r}")
    _check_distinct_list([a.name for a in domain.actions], "action")


def check_problem(problem: Problem, domain: Domain | None = None) -> None:
    """Raise `ConfigError` if the problem is not valid PDDL (for `domain`, when given)."""
    _check_name(problem.name, "problem name")
    _check_name(problem.domain_name, "domain name")
    for o in problem.objects:
        _check_name(o, "object")
    constants = domain.constants if domain is not None else ()
    _check_distinct_list(list(constants) + list(problem.objects), "object")
    if domain is None:
        return
    if problem.domain_name.lower() != domain.name.lower():
        raise ConfigError(f"problem {problem.name} is for domain {problem.domain_name}, "
                          f"not {domain.name}")
    terms = set(problem.objects) | set(domain.constants)
    for atom in problem.init:
        _check_atom(atom, domain.predicates, terms, "initial state")
    for atom in problem.goal:
        _check_atom(atom, domain.predicates, terms, "goal")


def _check_distinct_list(names: Sequence[str], what: str) -> None:
    seen: dict[str, str] = {}
    for name in names:
        if name.lower() in seen:
            other = seen[name.lower()]
            if other == name:
                raise ConfigError(f"{what} {name!r} is declared twice")
            raise ConfigError(f"{what}s {other!r} and {name!r} differ only in case, "
                              "and PDDL is case-insensitive")
        seen[name.lower()] = name


# --- writer --------------------------------------------------------------------------------------


def action_pddl(action: Action) -> str:
    """One action in the layout of the paper's Fig. 8."""
    params = " ".join(action.parameters)
    lines = [f"(:action {action.name}",
             f":parameters ( {params} )" if params else ":parameters ( )",
             ":precondition (and"]
    lines += [format_atom(a) for a in sorted_atoms(action.precondition)]
    lines += [format_distinct(p) for p in sorted_pairs(action.distinct)]
    lines += [f.pddl() for f in sorted_free_places(action.free_places)]
    lines += [")", ":effect (and"]
    lines += [format_atom(a) for a in sorted_atoms(action.add)]
    lines += [f"(not {format_atom(a)})" for a in sorted_atoms(action.delete)]
    lines += [")", ")"]
    return "\n".join(lines)


def requirements(domain: Domain) -> str:
    """`:strips`, with what the domain's extensions need: `:equality` for distinct parameters, the
    `FREE_PLACE_REQUIREMENTS` for free places."""
    base = FREE_PLACE_REQUIREMENTS if any(a.free_places for a in domain.actions) else REQUIREMENTS
    if any(a.distinct for a in domain.actions):
        first, _, rest = base.partition(" ")
        return " ".join(x for x in (first, EQUALITY_REQUIREMENT, rest) if x)
    return base


def domain_pddl(domain: Domain) -> str:
    """The domain as PDDL text: predicates sorted, actions in the given order; deterministic."""
    check_domain(domain)
    lines = [f"(define (domain {domain.name})", f"(:requirements {requirements(domain)})"]
    if domain.constants:
        lines.append("(:constants " + " ".join(domain.constants) + ")")
    lines.append("(:predicates")
    for p in sorted(domain.predicates, key=natural_key):
        lines.append(format_atom((p, *(f"?a{i}" for i in range(domain.predicates[p])))))
    lines.append(")")
    lines += [action_pddl(a) for a in domain.actions]
    lines.append(")")
    return "\n".join(lines) + "\n"


def problem_pddl(problem: Problem, domain: Domain | None = None) -> str:
    """The problem as PDDL text (init and goal sorted); checked against `domain` when given."""
    check_problem(problem, domain)
    lines = [f"(define (problem {problem.name})", f"(:domain {problem.domain_name})"]
    lines.append("(:objects" + "".join(" " + o for o in problem.objects) + ")")
    lines.append("(:init")
    lines += [format_atom(a) for a in sorted_atoms(problem.init)]
    lines += [")", "(:goal (and"]
    lines += [format_atom(a) for a in sorted_atoms(problem.goal)]
    lines += ["))", ")"]
    return "\n".join(lines) + "\n"
