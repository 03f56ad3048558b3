"""The skill graph of one relation (the paper's Fig. 7): its symbols as nodes, skills as arcs.

A skill is an arc from symbol X to symbol Y of a relation when, bound to the entities it was
demonstrated with, it deletes X and adds Y of that relation. Nodes are labelled with the names
of the tuning examples that activate them (e.g. the stable poses); nodes that other skills need
as a precondition (e.g. the only pose that can be loaded) are highlighted in yellow; nodes from
which no sequence of skills reaches them are drawn grey with a red rim, and each weakly connected
part gets its own colour, so a library that cannot get from one part to another is visible at a
glance (the paper's Fig. 7 and 10).

A position relation (kitting's slots and parts, stacking's pads and blocks) mostly has one bin:
its one symbol holds or no symbol does (the target is beyond the threshold). Its graph therefore
has one more node, `AWAY` ("not within the threshold"): a skill that deletes the symbol without
adding another is an arc to it, one that adds it without deleting another an arc from it. Without
that node a one-bin relation would show "0 skills" however many skills change it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from symbolctl.errors import ConfigError
from symbolctl.formats import pddl
from symbolctl.formats.config import Config, Relation
from symbolctl.formats.skills import SkillLibrary
from symbolctl.planning.symbol_graph import OnGraph, SymbolGraph
from symbolctl.symbols.predicates import FAMILIES, symbol_family

AWAY = "away"  # the node of a position relation where none of its symbols holds


@dataclass
class SkillGraph(OnGraph):
    """The relation's symbol graph over the library, with what a drawing shows on top of it.

    Attributes:
        graph: the symbols and the skills between them.
        kind: "orientation" or "position" (which family of the relation is drawn).
        labels: predicate → the tuning examples that activate it (e.g. "Pose 0").
        highlight: the symbols other skills need as a precondition (e.g. the loadable pose).
    """

    graph: SymbolGraph
    kind: str
    labels: dict[str, str]
    highlight: set[str] = field(default_factory=set)

    @property
    def relation(self) -> tuple[str, str]:
        return self.graph.ref, self.graph.target

    def components(self) -> list[list[str]]:
        """Weakly connected groups of nodes, each in node order, the groups by their first node."""
        return [list(group) for group in self.graph.components()]

    def stuck(self) -> list[str]:
        """Nodes from which no sequence of skills reaches a highlighted node (e.g. the loadable pose)."""
        if not self.highlight:
            return []
        reach = self.graph.reaching(self.highlight)
        return [n for n in self.nodes if n not in reach]


def default_relation(config: Config) -> Relation:
    """The first relation with more than one orientation bin, else more than one position bin."""
    for r in config.relations:
        if r.orientation_bins > 1:
            return r
    for r in config.relations:
        if r.position_bins > 1:
            return r
    return config.relations[0]


def choose_relation(library: SkillLibrary, config: Config) -> Relation:
    """The relation whose graph has the most skill arcs; ties (and a library without arcs) go to the
    relation `default_relation` prefers, then to config order."""
    first = default_relation(config)
    ordered = sorted(config.relations, key=lambda r: (r != first, r.orientation_bins == 1, r.position_bins == 1))
    counts = [len(skill_graph(library, config, r).arcs) for r in ordered]
    return ordered[counts.index(max(counts))]


def find_relation(config: Config, spec: str) -> Relation:
    """`REF,TARGET` → the config's relation."""
    parts = [p.strip() for p in spec.split(",")]
    for r in config.relations:
        if [r.reference, r.target] == parts:
            return r
    raise ConfigError(f"no relation ({spec}) in config {config.name}; relations are: "
                      + ", ".join(f"{r.reference},{r.target}" for r in config.relations))


def skill_graph(library: SkillLibrary, config: Config, relation: Relation | None = None,
                labels: dict[str, str] | None = None) -> SkillGraph:
    """The graph of `relation` (default: `choose_relation`); `labels` maps predicate → example name."""
    relation = relation or choose_relation(library, config)
    kind = "orientation" if relation.emits_orientation else "position"
    family = FAMILIES[kind]
    pair = (relation.reference, relation.target)
    nodes: set[str] = set()
    arcs = []
    highlight: set[str] = set()
    for skill in library.skills:
        a = skill.action
        binding = dict(zip(a.parameters, skill.demonstrated_with))

        def mine(atoms: frozenset[pddl.Atom], binding: dict[str, str] = binding) -> list[str]:
            out = []
            for atom in atoms:
                args = tuple(binding.get(x, x) for x in atom[1:])
                parsed = symbol_family(atom[0])
                if parsed is not None and parsed[0] == family and args == pair:
                    out.append(atom[0])
            return sorted(out, key=pddl.natural_key)

        deleted, added, needed = mine(a.delete), mine(a.add), mine(a.precondition)
        if kind == "position" and bool(deleted) != bool(added):
            (deleted if not deleted else added).append(AWAY)  # out of the threshold, or into it
        nodes.update(deleted + added + needed)
        for x in deleted:
            for y in added:
                arcs.append((x, y, skill.name))
        if needed and not (deleted and added):
            highlight.update(needed)
    ordered = sorted(nodes, key=lambda n: (n == AWAY, pddl.natural_key((labels or {}).get(n, "~")),
                                           pddl.natural_key(n)))
    graph = SymbolGraph(family, *pair, tuple(ordered),
                        tuple(sorted(arcs, key=lambda t: tuple(pddl.natural_key(x) for x in t))))
    return SkillGraph(graph, kind, labels=dict(labels or {}), highlight=highlight)


def _node_text(graph: SkillGraph, node: str) -> str:
    if node == AWAY:
        return "away\\n(none)"  # no symbol of the relation holds: the target is beyond the threshold
    k = node.rsplit("_", 1)[1]
    return f"{graph.labels[node]}\\n({k})" if node in graph.labels else k


def to_dot(graph: SkillGraph) -> str:
    """Graphviz text (no dependency to write it; `dot -Tpng` renders it)."""
    ref, target = graph.relation
    lines = [f'digraph "{ref}_{target}" {{', f'  label="{graph.kind} symbols of ({ref}, {target}) and the skills '
             'between them";', "  node [shape=ellipse, style=filled];"]
    palette = ["#cfe2f3", "#d9ead3", "#f4cccc", "#d9d2e9", "#fce5cd", "#d0e0e3"]
    stuck = set(graph.stuck())
    for i, group in enumerate(graph.components()):
        for node in group:
            color = ("#ffe066" if node in graph.highlight
                     else "#d9d9d9" if node in stuck else palette[i % len(palette)])
            rim = ', color="#cc0000", penwidth=2' if node in stuck else ""
            lines.append(f'  "{node}" [label="{_node_text(graph, node)}", fillcolor="{color}"{rim}];')
    for a, b, name in graph.arcs:
        lines.append(f'  "{a}" -> "{b}" [label="{name}"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def plot_skill_graph(graph: SkillGraph, path: str | os.PathLike[str]) -> None:
    """A PNG of the graph: nodes on a circle, coloured by connected part, arcs labelled by skill."""
    import math

    from symbolctl.tuning.plots import pyplot, save_figure

    plt = pyplot()
    n = max(len(graph.nodes), 1)
    pos = {node: (math.cos(math.pi / 2 - 2 * math.pi * i / n), math.sin(math.pi / 2 - 2 * math.pi * i / n))
           for i, node in enumerate(graph.nodes)}
    fig, ax = plt.subplots(figsize=(9, 9))
    palette = plt.get_cmap("Pastel1")
    color = {}
    groups = graph.components()
    stuck = graph.stuck()
    for i, group in enumerate(groups):
        for node in group:
            color[node] = "#ffe066" if node in graph.highlight else ("#d9d9d9" if node in stuck else palette(i % 9))
    for a, b, name in graph.arcs:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                    arrowprops=dict(arrowstyle="-|>", color="0.3", lw=1.2, shrinkA=24, shrinkB=24,
                                    connectionstyle="arc3,rad=0.12"))
        # On the arc's bulge (arc3, rad 0.12 curves to the right of the direction of travel).
        ax.text(x0 + 0.5 * (x1 - x0) + 0.06 * (y1 - y0), y0 + 0.5 * (y1 - y0) - 0.06 * (x1 - x0), name,
                fontsize=7, color="0.25", ha="center", va="center",
                bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))
    for node, (x, y) in pos.items():
        ax.scatter([x], [y], s=2300, color=color[node], edgecolors="#cc0000" if node in stuck else "0.2",
                   linewidths=2.5 if node in stuck else 1.0, zorder=3)
        ax.text(x, y, _node_text(graph, node).replace("\\n", "\n"), ha="center", va="center", fontsize=9, zorder=4)
    ref, target = graph.relation
    parts = f"{len(groups)} disconnected parts" if len(groups) > 1 else "one part"
    title = f"Skill graph: {graph.kind} symbols of ({ref}, {target}); {len(graph.arcs)} skills, {parts}"
    if graph.highlight:
        target_names = ", ".join(graph.labels.get(n, n) for n in sorted(graph.highlight, key=pddl.natural_key))
        title += (f"\n{len(stuck)} cannot reach {target_names}: " + ", ".join(graph.labels.get(n, n) for n in stuck)
                  if stuck else f"\nevery symbol reaches {target_names}")
    ax.set_title(title)
    ax.set_xlim(-1.35, 1.35)
    ax.set_ylim(-1.35, 1.35)
    ax.set_aspect("equal")
    ax.axis("off")
    save_figure(fig, path)
    plt.close(fig)
