"""The graph of one relation's symbols: symbols as nodes, skills as arcs (the paper's Fig. 7).

A skill is an arc from symbol X to symbol Y of a relation when it deletes X and adds Y of that
relation. One model serves the skill graph `learn-skill --graph` draws (lifted skills bound to the
entities they were demonstrated with) and the graphs the no-plan diagnosis reports (actions
grounded over the problem's objects).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class SymbolGraph:
    """Attributes:
        family: the predicate family, e.g. `isInRelativeOrientation`.
        ref, target: the relation's entities.
        nodes: the symbol predicates, in the order a drawing or a listing shows them.
        arcs: (from symbol, to symbol, skill label), sorted.
    """

    family: str
    ref: str
    target: str
    nodes: tuple[str, ...]
    arcs: tuple[tuple[str, str, str], ...]

    @property
    def relation(self) -> str:
        return f"{self.family}_*({self.ref}, {self.target})"

    def components(self) -> tuple[tuple[str, ...], ...]:
        """Weakly connected groups of nodes (what a drawing shows as separate parts), each in node
        order, the groups in the order of their first node."""
        undirected: dict[str, set[str]] = {}
        for a, b, _ in self.arcs:
            undirected.setdefault(a, set()).add(b)
            undirected.setdefault(b, set()).add(a)
        groups: list[tuple[str, ...]] = []
        seen: set[str] = set()
        for node in self.nodes:
            if node not in seen:
                group = closure([node], undirected)
                seen |= group
                groups.append(tuple(n for n in self.nodes if n in group))
        return tuple(groups)

    def reachable_from(self, starts: Iterable[str]) -> set[str]:
        """The symbols some sequence of skills leads to from `starts` (included)."""
        succ: dict[str, set[str]] = {}
        for a, b, _ in self.arcs:
            succ.setdefault(a, set()).add(b)
        return closure(starts, succ)

    def reaching(self, targets: Iterable[str]) -> set[str]:
        """The symbols from which some sequence of skills leads to one of `targets` (included)."""
        back: dict[str, set[str]] = {}
        for a, b, _ in self.arcs:
            back.setdefault(b, set()).add(a)
        return closure(targets, back)


class OnGraph:
    """Mixin for the views built on a `SymbolGraph` (its attribute `graph`): its nodes and arcs."""

    graph: SymbolGraph

    @property
    def nodes(self) -> tuple[str, ...]:
        return self.graph.nodes

    @property
    def arcs(self) -> tuple[tuple[str, str, str], ...]:
        return self.graph.arcs


def closure(start: Iterable[str], succ: dict[str, set[str]]) -> set[str]:
    """Everything reachable from `start` along `succ` (start included)."""
    seen = set(start)
    stack = list(seen)
    while stack:
        for nxt in succ.get(stack.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    return seen
