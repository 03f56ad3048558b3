"""`symbolctl learn-skill`: traces in, a skill library out, written all or nothing.

The library is `skills.yaml` and `domain.pddl`, with on request a problem file and the skill graph.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.errors import ConfigError, LearningError, OptionError
from symbolctl.files import check_outputs
from symbolctl.formats.config import Config, Relation
from symbolctl.formats.skills import DOMAIN_FILE, SKILLS_FILE, SkillLibrary

if TYPE_CHECKING:
    from symbolctl.planning.skillgraph import SkillGraph

GRAPH_SUFFIXES = (".png", ".dot")


@dataclass(frozen=True)
class LearntSkill:
    """One demonstration learnt: its skill, what became of it in the library (added, merged, replaced,
    duplicate of …), the entities it was demonstrated with, its model's size and where it came from."""

    skill: str
    outcome: str
    parameters: list[str]
    precondition: int
    add: int
    delete: int
    waypoints: int
    source: str


@dataclass
class LearnResult:
    """What `learn` wrote.

    Attributes:
        library: the library as written.
        learnt: one row per demonstration.
        written: the files written.
        graph: the skill graph, when one was asked for (`planning.skillgraph.SkillGraph`).
    """

    library: SkillLibrary
    learnt: list[LearntSkill]
    written: list[str]
    graph: SkillGraph | None = None

    def to_dict(self) -> dict[str, Any]:
        drawn = self.graph
        return {"skills": [dataclasses.asdict(r) for r in self.learnt], "library_size": len(self.library.skills),
                "written": self.written,
                "graph_components": None if drawn is None else drawn.components(),
                "graph_stuck": None if drawn is None else drawn.stuck()}

    def graph_findings(self) -> list[str]:
        """What the skill graph shows that needs a skill taught: its disconnected parts, and the symbols
        from which no skill sequence leads to the ones other skills need (none without a graph)."""
        drawn = self.graph
        if drawn is None:
            return []
        from symbolctl.formats.pddl import natural_key

        def names(nodes: list[str]) -> str:
            return ", ".join(drawn.labels.get(n, n) for n in nodes)

        out = []
        groups = drawn.components()
        if len(groups) > 1:
            out.append(f"the skill graph has {len(groups)} disconnected parts: " + " | ".join(names(g) for g in groups))
        if drawn.stuck():
            out.append(f"no skill sequence leads from {names(drawn.stuck())} to "
                       f"{names(sorted(drawn.highlight, key=natural_key))}: teach a skill that bridges them")
        return out


def example_labels(config: Config, examples_path: Path | None, relation: Relation) -> dict[str, str]:
    """predicate name → example names, for the relation's symbols (to label graph nodes)."""
    if examples_path is None:
        return {}
    from symbolctl.formats.examples import load_examples
    from symbolctl.tuning.report import evaluate_relation

    mine = [e for e in load_examples(examples_path, config) if e.relation == (relation.reference, relation.target)]
    report = evaluate_relation(relation, mine, config.orientation_partition, 0.0, 0.0)
    labels: dict[str, list[str]] = {}
    for ex in report.examples:
        for atom in ex.atoms:
            labels.setdefault(atom.split("(")[0], []).append(ex.name)
    return {k: " / ".join(v) for k, v in labels.items()}


def learn(traces: Sequence[Path], config: Config, *, library: Path | None = None,
          out: Path | None = None, task: str | None = None, segmenter: str | None = None,
          rest_s: float | None = None, scan_pose: Sequence[float] | None = None, name: str | None = None,
          arguments: Sequence[str] | None = None, replace_name: str | None = None,
          problem_scene: Path | None = None, goal: Path | None = None, graph: Path | None = None,
          graph_relation: str | None = None,
          examples: Path | None = None) -> LearnResult:
    """Learn every demonstration of `traces` into a new library, or into `library`, and write it.

    Args:
        out: where to write (default: the `library` directory, or `domains/<task>`).
        task: the PDDL domain name of a new library (default: the config's name).
        segmenter, rest_s, scan_pose: how to cut the traces (`learning.segment`; default: by their
            start/stop events, or by the TCP's motion in a trace without them).
        name: the skill name of demonstrations that have none (default: derived from the effects).
        arguments: the entities that demonstrations without a start event name as the skill's first
            parameters, in that order (`learning.learn`).
        replace_name: replace this skill with the one learnt (one demonstration).
        problem_scene, goal: also write `problem.pddl` from this scene (.yaml, .jsonl or .mcap) and goal.
        graph: also draw the skill graph (`.png` or `.dot`) of `graph_relation` ("REF,TARGET";
            default: the first relation with orientation bins), nodes labelled by `examples`.

    Nothing is written on any error; every output is checked first not to replace an input.

    Raises:
        OptionError: `problem_scene` without `goal`, or `goal` without `problem_scene`.
    """
    if (problem_scene is None) != (goal is None):
        raise OptionError("--problem/--goal", "--problem and --goal go together")
    from symbolctl.formats import pddl
    from symbolctl.formats.skills import load_library, save_library
    from symbolctl.grounding.initial_state import trace_of
    from symbolctl.learning.learn import learn_skill, tool_entity
    from symbolctl.learning.merge import add_skill
    from symbolctl.learning.segment import segment

    if library is not None:
        lib = load_library(library)
        lib.check_config(config)
    else:
        lib = SkillLibrary(task=task or config.name, config_name=config.name, config_hash=config.hash,
                           constants=(config.world.name,))
    out_dir = out or library or Path("domains") / lib.task
    problem_path = out_dir / "problem.pddl" if problem_scene is not None else None
    check_outputs([out_dir / SKILLS_FILE, out_dir / DOMAIN_FILE, problem_path, graph],
                  [*traces, config.path, examples, problem_scene, goal], directories=[out_dir])
    if graph is not None and graph.suffix.lower() not in GRAPH_SUFFIXES:
        raise ConfigError(f"{graph}: the skill graph is drawn as FILE.png or FILE.dot")
    read = [trace_of(path, config) for path in traces]
    options = {"rest_s": rest_s, "scan_pose": scan_pose, "tool": tool_entity(config)}
    learnt = [learn_skill(seg, config, None if seg.name else name, None if seg.name else arguments)
              for tr in read for seg in segment(tr, segmenter, **options)]
    if replace_name is not None and len(learnt) != 1:
        raise LearningError(f"--replace {replace_name} needs exactly one demonstration, got {len(learnt)}")
    rows = []
    for skill in learnt:
        outcome = add_skill(lib, skill, replace_name)
        rows.append(LearntSkill(skill.name, outcome, list(skill.demonstrated_with), len(skill.action.precondition),
                                len(skill.action.add), len(skill.action.delete), len(skill.waypoints),
                                skill.demonstrations[0]["source"]))
    domain = lib.domain()
    pddl.domain_pddl(domain)  # validates before anything is written
    also: dict[Path, Any] = {}  # written with the library, all or nothing
    if problem_path is not None and goal is not None:
        from symbolctl.formats.goal import load_goal
        from symbolctl.grounding.initial_state import initial_scene
        from symbolctl.planning.problem import build_problem

        state, _ = initial_scene(problem_scene, config)
        also[problem_path] = pddl.problem_pddl(build_problem(domain, config, state, load_goal(goal, config)), domain)
    graph_obj = None
    if graph is not None:
        from symbolctl.planning.skillgraph import (
            choose_relation,
            find_relation,
            plot_skill_graph,
            skill_graph,
            to_dot,
        )

        relation = find_relation(config, graph_relation) if graph_relation else choose_relation(lib, config)
        graph_obj = drawn = skill_graph(lib, config, relation, example_labels(config, examples, relation))
        also[graph] = to_dot(drawn) if graph.suffix.lower() == ".dot" else (lambda tmp: plot_skill_graph(drawn, tmp))
    written = [str(p) for p in (*save_library(lib, out_dir, also), *also)]
    return LearnResult(lib, rows, written, graph_obj)
