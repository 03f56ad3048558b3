"""Why there is no plan: unreachable goals, symbol graphs and breadth-first search.

Reachability comes from the delete-relaxed grounding (`symbolctl.planning.relaxed`): a goal atom
outside its closure can never hold. A symbol graph (e.g. the workpiece orientations seen from the
gripper, the paper's Fig. 7 and Fig. 10) is drawn over the whole library instead, reachable or
not, and shows which groups of symbols no skill connects, i.e. which skill the user has to teach
(the paper's Test 3).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from symbolctl.errors import PlanningError
from symbolctl.formats.pddl import Atom, Domain, format_fact, natural_key, sorted_atoms
from symbolctl.planning.relaxed import GroundAction, ground_library, ground_task
from symbolctl.planning.symbol_graph import OnGraph, SymbolGraph
from symbolctl.symbols.predicates import symbol_family

# --- symbol graphs -------------------------------------------------------------------------------


@dataclass(frozen=True)
class GraphDiagnosis(OnGraph):
    """One relation's symbol graph, read against the initial state and the goal.

    Attributes:
        graph: the symbols of the relation and the grounded actions that move between them.
        initial: the symbol that holds initially, if any.
        in_goal: the symbols the goal names: all of them must hold at the end.
        enabling: the symbols in preconditions of goal-relevant actions that are not arcs of
            this graph (e.g. the only pose the load skill accepts): one of them must be reached.
        reachable: the symbols reachable from `initial` along the arcs' directions.
    """

    graph: SymbolGraph
    initial: str | None
    in_goal: tuple[str, ...]
    enabling: tuple[str, ...]
    reachable: tuple[str, ...]

    @property
    def relation(self) -> str:
        return self.graph.relation

    @property
    def groups(self) -> tuple[tuple[str, ...], ...]:
        """The weakly connected groups of nodes (what a drawing shows as separate parts)."""
        return self.graph.components()

    @property
    def needed(self) -> tuple[str, ...]:
        """The symbols the goal needs, directly or through a skill's precondition."""
        return tuple(sorted(set(self.in_goal) | set(self.enabling), key=natural_key))

    @property
    def missing(self) -> tuple[str, ...]:
        """What the initial symbol cannot reach: goal symbols, or every enabling symbol."""
        out = [s for s in self.in_goal if s not in self.reachable]
        if self.enabling and not any(s in self.reachable for s in self.enabling):
            out += self.enabling
        return tuple(sorted(set(out), key=natural_key))

    @property
    def connected(self) -> bool:
        """Whether the skills lead from the initial symbol to what the goal needs."""
        return not self.missing

    def group_of(self, symbol: str) -> int | None:
        return next((i for i, g in enumerate(self.groups) if symbol in g), None)

    def describe(self) -> list[str]:
        """Lines for the user: the groups, where the initial state is, what the goal needs."""
        groups = self.groups
        lines = [f"{self.relation}: {len(self.nodes)} symbols, {len(self.arcs)} skill arcs, "
                 f"{len(groups)} group(s)"]
        for i, group in enumerate(groups):
            tags = []
            if self.initial in group:
                tags.append("initial state")
            if any(n in group for n in self.needed):
                tags.append("needed by the goal")
            suffix = f"  <- {', '.join(tags)}" if tags else ""
            lines.append(f"  group {i + 1}: {' '.join(_short(s) for s in group)}{suffix}")
        if not self.connected:
            start = _short(self.initial) if self.initial else "(none)"
            can_reach = sorted(self.graph.reaching(self.missing), key=natural_key)
            lines.append(f"  no skill sequence leads from {start} to "
                         f"{' or '.join(_short(n) for n in self.missing)}: teach a skill from one "
                         f"of {' '.join(_short(s) for s in self.reachable) or start} to one of "
                         f"{' '.join(_short(s) for s in can_reach)}")
        return lines


def _short(symbol: str) -> str:
    fam = symbol_family(symbol)
    return f"_{fam[1]}" if fam else symbol


def symbol_graph(domain: Domain, objects: Sequence[str], init: Iterable[Atom],
                 goal: Iterable[Atom], family: str, ref: str, target: str,
                 library: Sequence[GroundAction] | None = None) -> GraphDiagnosis:
    """The symbol graph of relation (`family`, `ref`, `target`) over the whole skill library.

    Args:
        library: `ground_library(domain, objects, init)`, when the caller already has it.
    """
    init = frozenset(init)
    goal = frozenset(goal)
    library = ground_library(domain, objects, init) if library is None else library

    def member(atom: Atom) -> bool:
        fam = symbol_family(atom[0])
        return fam is not None and fam[0] == family and atom[1:] == (ref, target)

    nodes: set[str] = {a[0] for a in init | goal if member(a)}
    arcs: set[tuple[str, str, str]] = set()
    arc_actions: set[GroundAction] = set()
    for g in library:
        dels = [a[0] for a in g.delete if member(a)]
        adds = [a[0] for a in g.add if member(a)]
        nodes.update(dels + adds + [a[0] for a in g.pre if member(a)])
        for d in dels:
            for a in adds:
                arcs.add((d, a, g.label))
                arc_actions.add(g)
    in_goal = {a[0] for a in goal if member(a)}
    enabling = {a[0] for g in _relevant(library, goal, arc_actions) for a in g.pre if member(a)}
    graph = SymbolGraph(family, ref, target, tuple(sorted(nodes, key=natural_key)),
                        tuple(sorted(arcs, key=lambda t: (natural_key(t[0]), natural_key(t[1]), t[2]))))
    initial = next((a[0] for a in sorted_atoms(init) if member(a)), None)
    reachable = graph.reachable_from([initial]) if initial else set()
    return GraphDiagnosis(graph, initial, tuple(sorted(in_goal, key=natural_key)),
                          tuple(sorted(enabling, key=natural_key)), tuple(sorted(reachable, key=natural_key)))


def _relevant(actions: Sequence[GroundAction], goal: frozenset[Atom],
              excluded: set[GroundAction]) -> list[GroundAction]:
    """Actions (outside `excluded`) that add a goal atom or a precondition of a relevant one."""
    wanted = set(goal)
    relevant: list[GroundAction] = []
    pending = [g for g in actions if g not in excluded]
    changed = True
    while changed:
        changed = False
        for g in list(pending):
            if g.add & wanted:
                relevant.append(g)
                pending.remove(g)
                wanted |= g.pre
                changed = True
    return relevant


def relations_in(library: Iterable[GroundAction]) -> list[tuple[str, str, str]]:
    """The (family, ref, target) relations some action moves between symbols, sorted."""
    out: set[tuple[str, str, str]] = set()
    for g in library:
        for d in g.delete:
            fam = symbol_family(d[0])
            if fam and len(d) == 3 and any(symbol_family(a[0]) and symbol_family(a[0])[0] == fam[0]
                                           and a[1:] == d[1:] for a in g.add):
                out.add((fam[0], d[1], d[2]))
    return sorted(out)


@dataclass(frozen=True)
class Diagnosis:
    """Why a goal cannot be reached: the unreachable goal atoms and the disconnected graphs."""

    unreachable: tuple[Atom, ...]
    graphs: tuple[GraphDiagnosis, ...]

    def describe(self) -> list[str]:
        """Lines for the user (the library never prints)."""
        lines = []
        if self.unreachable:
            lines.append("unreachable goal predicates: "
                         + " ".join(format_fact(a) for a in self.unreachable))
        else:
            lines.append("every goal predicate is reachable on its own (ignoring deletes); "
                         "they cannot all hold together")
        for graph in self.graphs:
            lines += graph.describe()
        return lines


def diagnose(domain: Domain, objects: Sequence[str], init: Iterable[Atom],
             goal: Iterable[Atom], relations: Sequence[tuple[str, str, str]] | None = None
             ) -> Diagnosis:
    """Diagnose an unsolvable task.

    Args:
        relations: the (family, ref, target) graphs to report; by default every relation some
            skill moves whose initial symbol does not reach a symbol the goal needs.
    """
    init = frozenset(init)
    goal = frozenset(goal)
    reachable = ground_task(domain, objects, init).reachable
    unreachable = tuple(g for g in sorted_atoms(goal) if g not in reachable)
    library = ground_library(domain, objects, init)
    graphs = [symbol_graph(domain, objects, init, goal, *rel, library=library)
              for rel in (relations if relations is not None else relations_in(library))]
    if relations is None:
        graphs = [g for g in graphs if not g.connected]
    return Diagnosis(unreachable, tuple(graphs))


# --- breadth-first search ------------------------------------------------------------------------


def shortest_plan_length_bfs(domain: Domain, objects: Sequence[str], init: Iterable[Atom],
                             goal: Iterable[Atom], max_states: int = 1_000_000) -> int | None:
    """Length of a shortest plan by breadth-first search over the explicit state space.

    The reference the planner's optimality is checked against in tests (and the demo).

    Returns:
        The number of actions, or None if no state reached from init satisfies the goal.

    Raises:
        PlanningError: if more than `max_states` states are reachable.
    """
    init = frozenset(init)
    goal = frozenset(goal)
    actions = ground_task(domain, objects, init).actions
    if goal <= init:
        return 0
    seen = {init}
    frontier = [init]
    depth = 0
    while frontier:
        depth += 1
        nxt = []
        for state in frontier:
            for g in actions:
                if g.applicable(state):
                    succ = (state - g.delete) | g.add
                    if succ not in seen:
                        if goal <= succ:
                            return depth
                        seen.add(succ)
                        nxt.append(succ)
                        if len(seen) > max_states:
                            raise PlanningError(f"breadth-first search: more than {max_states} "
                                                "states")
        frontier = nxt
    return None

