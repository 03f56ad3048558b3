"""A parser for the PDDL subset `symbolctl.formats.pddl` writes: the tests read written files back with it.

It keeps the case as written, so a file written by symbolctl reads back to the same model and
writes back byte-identically.
"""

from __future__ import annotations

from symbolctl.errors import ConfigError
from symbolctl.formats.pddl import (
    EQUALITY_REQUIREMENT,
    FREE_PLACE_REQUIREMENTS,
    REQUIREMENTS,
    Action,
    Atom,
    Domain,
    FreePlace,
    Problem,
    check_domain,
    check_problem,
)


class _Tokens:
    """Tokens of PDDL text with their line numbers, case preserved, `;` comments dropped."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.items: list[tuple[str, int]] = []
        for number, line in enumerate(text.splitlines(), start=1):
            line = line.split(";", 1)[0].replace("(", " ( ").replace(")", " ) ")
            self.items += [(tok, number) for tok in line.split()]
        self.pos = 0

    def error(self, message: str, at: int | None = None) -> ConfigError:
        """An error at token `at` (default: the current one), naming the source and line."""
        at = self.pos if at is None else at
        line = self.items[min(at, len(self.items) - 1)][1] if self.items else 1
        return ConfigError(f"{self.source}:{line}: {message}")

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def next(self) -> str:
        if self.pos >= len(self.items):
            raise self.error("unexpected end of file")
        tok = self.items[self.pos][0]
        self.pos += 1
        return tok

    def expect(self, word: str) -> None:
        tok = self.next()
        if tok.lower() != word:
            self.pos -= 1
            raise self.error(f"expected {word!r}, got {tok!r}")

    def name(self, what: str) -> str:
        tok = self.next()
        if tok in ("(", ")"):
            self.pos -= 1
            raise self.error(f"expected {what}, got {tok!r}")
        return tok

    def names_until_close(self, what: str) -> list[str]:
        out = []
        while self.peek() != ")":
            out.append(self.name(what))
        self.next()
        return out

    def atom(self) -> Atom:
        self.expect("(")
        parts = self.names_until_close("a predicate or argument")
        if not parts:
            raise self.error("empty atom")
        return tuple(parts)

    def end(self) -> None:
        if self.peek() is not None:
            raise self.error(f"unexpected {self.peek()!r} after the end")


def _conjunction(tokens: _Tokens, allow_not: bool, free_places: list[FreePlace] | None = None,
                 distinct: list[tuple[str, str]] | None = None) -> tuple[list[Atom], list[Atom]]:
    """`(and atom… (not atom)…)` or a single atom: (positive, negated); with `free_places`, also
    `(forall (?x) (imply (type ?x) (not atom)))`, appended to it; with `distinct`, also `(not (= ?a ?b))`."""
    positive: list[Atom] = []
    negated: list[Atom] = []
    tokens.expect("(")
    if (tokens.peek() or "").lower() != "and":
        tokens.pos -= 1
        positive.append(tokens.atom())
        return positive, negated
    tokens.next()
    while tokens.peek() == "(":
        tokens.next()
        if (tokens.peek() or "").lower() == "not" and distinct is not None:
            tokens.next()
            tokens.expect("(")
            tokens.expect("=")
            pair = tokens.names_until_close("two parameters")
            if len(pair) != 2:
                raise tokens.error(f"(= ...) takes two parameters, got {pair}")
            distinct.append((pair[0], pair[1]))
            tokens.expect(")")
        elif (tokens.peek() or "").lower() == "not" and allow_not:
            tokens.next()
            negated.append(tokens.atom())
            tokens.expect(")")
        elif (tokens.peek() or "").lower() == "forall" and free_places is not None:
            free_places.append(_free_place(tokens))
        else:
            tokens.pos -= 1
            positive.append(tokens.atom())
    tokens.expect(")")
    return positive, negated


def _free_place(tokens: _Tokens) -> FreePlace:
    """The rest of `(forall (?x) (imply (type ?x) (not atom)))` after its opening parenthesis."""
    tokens.expect("forall")
    tokens.expect("(")
    (variable,) = tokens.names_until_close("the quantified variable")
    tokens.expect("(")
    tokens.expect("imply")
    type_atom = tokens.atom()
    if len(type_atom) != 2 or type_atom[1] != variable:
        raise tokens.error(f"expected ({type_atom[0]} {variable})")
    tokens.expect("(")
    tokens.expect("not")
    place = tokens.atom()
    for _ in range(3):
        tokens.expect(")")
    return FreePlace(type_atom[0], place)


def parse_domain(text: str, source: str = "domain.pddl") -> Domain:
    """Parse a domain in the subset `domain_pddl` writes (untyped STRIPS).

    Raises:
        ConfigError: naming `source` and the line, on anything outside that subset.
    """
    t = _Tokens(text, source)
    t.expect("(")
    t.expect("define")
    t.expect("(")
    t.expect("domain")
    name = t.name("the domain name")
    t.expect(")")
    predicates: dict[str, int] = {}
    constants: list[str] = []
    actions: list[Action] = []
    while t.peek() == "(":
        t.next()
        section = t.next().lower()
        if section == ":requirements":
            at = t.pos
            reqs = " ".join(t.names_until_close("a requirement")).lower()
            allowed = {REQUIREMENTS, FREE_PLACE_REQUIREMENTS, f"{REQUIREMENTS} {EQUALITY_REQUIREMENT}",
                       FREE_PLACE_REQUIREMENTS.replace(REQUIREMENTS, f"{REQUIREMENTS} {EQUALITY_REQUIREMENT}", 1)}
            if reqs not in allowed:
                raise t.error(f"only {' or '.join(sorted(allowed))} is supported, got {reqs}", at)
        elif section == ":constants":
            constants += t.names_until_close("a constant")
        elif section == ":predicates":
            while t.peek() == "(":
                atom = t.atom()
                if atom[0] in predicates:
                    raise t.error(f"predicate {atom[0]} declared twice")
                predicates[atom[0]] = len(atom) - 1
            t.expect(")")
        elif section == ":action":
            actions.append(_parse_action(t))
        else:
            t.pos -= 1
            raise t.error(f"unsupported section {section!r}")
    t.expect(")")
    t.end()
    domain = Domain(name, predicates, tuple(constants), tuple(actions))
    check_domain(domain)
    return domain


def _parse_action(t: _Tokens) -> Action:
    name = t.name("the action name")
    parameters: tuple[str, ...] = ()
    pre: list[Atom] = []
    add: list[Atom] = []
    delete: list[Atom] = []
    free_places: list[FreePlace] = []
    distinct: list[tuple[str, str]] = []
    while t.peek() != ")":
        key = t.next().lower()
        if key == ":parameters":
            t.expect("(")
            parameters = tuple(t.names_until_close("a parameter"))
        elif key == ":precondition":
            pre, _ = _conjunction(t, allow_not=False, free_places=free_places, distinct=distinct)
        elif key == ":effect":
            add, delete = _conjunction(t, allow_not=True)
        else:
            t.pos -= 1
            raise t.error(f"action {name}: unsupported key {key!r}")
    t.next()
    return Action(name, parameters, frozenset(pre), frozenset(add), frozenset(delete), frozenset(free_places),
                  frozenset(distinct))


def parse_problem(text: str, source: str = "problem.pddl",
                  domain: Domain | None = None) -> Problem:
    """Parse a problem in the subset `problem_pddl` writes; checked against `domain` when given."""
    t = _Tokens(text, source)
    t.expect("(")
    t.expect("define")
    t.expect("(")
    t.expect("problem")
    name = t.name("the problem name")
    t.expect(")")
    domain_name = ""
    objects: list[str] = []
    init: list[Atom] = []
    goal: list[Atom] = []
    while t.peek() == "(":
        t.next()
        section = t.next().lower()
        if section == ":domain":
            domain_name = t.name("the domain name")
            t.expect(")")
        elif section == ":objects":
            objects += t.names_until_close("an object")
        elif section == ":init":
            while t.peek() == "(":
                init.append(t.atom())
            t.expect(")")
        elif section == ":goal":
            goal, _ = _conjunction(t, allow_not=False)
            t.expect(")")
        else:
            t.pos -= 1
            raise t.error(f"unsupported section {section!r}")
    t.expect(")")
    t.end()
    if not domain_name:
        raise ConfigError(f"{source}: no (:domain …)")
    problem = Problem(name, domain_name, tuple(objects), frozenset(init), frozenset(goal))
    check_problem(problem, domain)
    return problem
