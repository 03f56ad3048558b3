"""Fast Downward as a library call: translate in-process, search with the wheel's `downward` binary.

The driver script (`fast-downward.py`) would start two extra Python interpreters per plan; `replay`
replans after every skill, so here the domain is parsed once, a translator from
`symbolctl.planning.translators` runs inside this process, and the only process started per plan
is the `downward` search binary (`symbolctl.planning.search_runner`), with the options of
`symbolctl.planning.search_configs`.

`Planner.prepare` starts the next search process ahead, waiting on its standard input: `plan` starts
it while it grounds the scene, and `TaskPlanner` after each plan, for the next replan.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from symbolctl.errors import ConfigError, NoPlanError, PlanningError
from symbolctl.formats.pddl import (
    Atom,
    Domain,
    Problem,
    check_problem,
    domain_pddl,
    problem_pddl,
)
from symbolctl.planning.relaxed import unreachable_goals
from symbolctl.planning.search_configs import downward_binary, search_config
from symbolctl.planning.search_runner import SearchRunner
from symbolctl.planning.translators import (
    DEFAULT_INVARIANT_CANDIDATES,
    DEFAULT_TRANSLATOR,
    TRANSLATORS,
    choose_translator,
    unreachable_error,
)


@dataclass(frozen=True)
class PlanResult:
    """A plan and how it was found.

    Attributes:
        actions: the steps as (action name, *arguments), with the domain's and the problem's
            spelling (Fast Downward prints lower case).
        cost: the plan cost (= length: our actions have unit cost).
        optimal: whether the planner configuration guarantees a shortest plan.
        translate_ms, search_ms, total_ms: wall-clock times; total includes writing the problem.
        planner: which planner and configuration.
        raw_plan_text: the plan as the planner printed it.
    """

    actions: list[tuple[str, ...]]
    cost: int
    optimal: bool
    translate_ms: float
    search_ms: float
    total_ms: float
    planner: str
    raw_plan_text: str

    @property
    def length(self) -> int:
        return len(self.actions)


class Planner:
    """Fast Downward over one domain, built once and called per initial state.

    Args:
        domain: the domain (its PDDL text is written once, for the translator).
        alias: a Fast Downward driver alias, e.g. `seq-opt-lmcut` (the default), `lama-first`.
        search: a raw `--search` string, e.g. `astar(blind())`; exclusive with `alias`.
        translator: `auto` (the default: `direct` where it supports the domain, else
            `fast-downward`; `translator_fallback` says why), `direct` or `fast-downward` (see
            `symbolctl.planning.translators`).
        translate_time_limit, search_time_limit: seconds of wall-clock time, or None. The
            translate limit applies to the `fast-downward` translator (enforced by SIGALRM, so
            only when planning from the main thread); the direct one takes milliseconds.
        memory_limit_mb: address-space limit of the search process, or None.
        invariant_candidates: the Fast Downward translator's `--invariant-generation-max-candidates`
            (see `DEFAULT_INVARIANT_CANDIDATES`).
        binary: the `downward` binary (default: the up-fast-downward wheel's).

    Attributes:
        searches: its `downward` processes (`SearchRunner`: the one `prepare` started, those that returned
            their plan and are still finishing).
    """

    def __init__(self, domain: Domain, *, alias: str | None = None,
                 search: str | None = None, translator: str = DEFAULT_TRANSLATOR,
                 translate_time_limit: float | None = None,
                 search_time_limit: float | None = None,
                 memory_limit_mb: int | None = None,
                 invariant_candidates: int = DEFAULT_INVARIANT_CANDIDATES,
                 binary: str | os.PathLike[str] | None = None) -> None:
        self.domain = domain
        self.domain_text = domain_pddl(domain)
        if alias is not None and search is not None:
            raise ConfigError("give a Fast Downward alias or a search string, not both")
        for name, limit in (("translate time limit", translate_time_limit),
                            ("search time limit", search_time_limit),
                            ("memory limit", memory_limit_mb)):
            if limit is not None and not limit > 0:
                raise ConfigError(f"{name} must be positive, got {limit}")
        self.search_options, self.optimal, self.name = search_config(alias, search)
        self.translator, self.translator_fallback = choose_translator(translator, domain)
        self.translate_time_limit = translate_time_limit
        self.search_time_limit = search_time_limit
        self.memory_limit_mb = memory_limit_mb
        self.binary = Path(binary) if binary is not None else downward_binary()
        # PDDL → SAS, the translator named `translator` (public: a benchmark replaces it to measure without its cache)
        self.sas_translator = TRANSLATORS[self.translator](self.domain, self.domain_text, invariant_candidates)
        self._names = {n.lower(): n for n in self.domain.constants}
        # The direct translator writes the same start (its variables) for every task of an object set.
        self.searches = SearchRunner(self.binary, self.search_options, search_time_limit, memory_limit_mb,
                                     same_start=self.translator == "direct")

    def problem(self, objects: Sequence[str], init: Iterable[Atom], goal: Iterable[Atom],
                name: str = "task") -> Problem:
        """The problem for this domain; objects that are domain constants are left out."""
        constants = {c.lower() for c in self.domain.constants}
        problem = Problem(name, self.domain.name,
                          tuple(o for o in objects if o.lower() not in constants),
                          frozenset(init), frozenset(goal))
        check_problem(problem, self.domain)
        return problem

    def problem_text(self, objects: Sequence[str], init: Iterable[Atom], goal: Iterable[Atom],
                     name: str = "task") -> str:
        """`problem.pddl` for these objects, initial state and goal."""
        return problem_pddl(self.problem(objects, init, goal, name))

    def plan(self, objects: Sequence[str], init: Iterable[Atom],
             goal: Iterable[Atom]) -> PlanResult:
        """Plan from `init` to `goal`.

        Raises:
            NoPlanError: the goal cannot be reached (the message names unreachable goal atoms
                when the relaxed analysis finds them).
            PlanningError: time or memory limit, crash, missing binary, unsupported input.
        """
        return self.plan_problem(self.problem(objects, init, goal))

    def plan_problem(self, problem: Problem, forbidden: Iterable[Sequence[str]] = ()) -> PlanResult:
        """Plan for an already built `Problem` of this domain.

        Args:
            forbidden: ground actions, (name, *arguments), the plan must not use (steps that failed
                on the arm): their operators are taken out of the translated task, so this works
                the same with every translator.
        """
        start = time.perf_counter()
        check_problem(problem, self.domain)
        if problem.goal <= problem.init:
            # A goal that already holds is a plan of no steps, whatever the translator: `direct` leaves a goal
            # of static atoms (isA<Type>) empty, which the search refuses as a usage error.
            done = time.perf_counter()
            return PlanResult([], 0, True, (done - start) * 1e3, 0.0, (done - start) * 1e3, self.name, "")
        sas = without_operators(self.sas_translator.translate(problem, self.translate_time_limit), forbidden)
        translated = time.perf_counter()
        try:
            raw = self.searches.search(sas)
        except NoPlanError:
            # The search proves it without saying why; the relaxed grounding names what no action reaches.
            missing = unreachable_goals(self.domain, problem.objects, problem.init, problem.goal)
            if missing:
                raise unreachable_error(missing) from None
            raise
        done = time.perf_counter()
        names = {**self._names, **{o.lower(): o for o in problem.objects}}
        actions, cost = self._parse_plan(raw, names)
        return PlanResult(actions, cost, self.optimal, (translated - start) * 1e3,
                          (done - translated) * 1e3, (done - start) * 1e3, self.name, raw)

    def prepare(self) -> None:
        """Start the next search process now, so that the next plan does not wait for its start-up.

        Errors are left to the plan (which starts a process itself when there is none).
        """
        self.searches.prepare()

    def close(self) -> None:
        """Stop the search process `prepare` started, if it is still waiting, and wait for the searches
        that returned their plan to exit."""
        self.searches.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # at interpreter exit the modules may be gone; the child exits on its closed input
            pass

    def _parse_plan(self, text: str, names: dict[str, str]) -> tuple[list[tuple[str, ...]], int]:
        actions: list[tuple[str, ...]] = []
        cost = None
        for line in text.splitlines():
            line = line.strip()
            if line.startswith(";"):
                m = re.search(r"cost\s*=\s*(\d+)", line)
                cost = int(m.group(1)) if m else cost
            elif line:
                parts = line.strip("()").split()
                action = self.domain.action(parts[0])
                try:
                    args = tuple(names[a.lower()] for a in parts[1:])
                except KeyError as exc:
                    raise PlanningError(f"plan step {line}: unknown object {exc}") from None
                actions.append((action.name, *args))
        return actions, cost if cost is not None else len(actions)


def without_operators(sas: str, actions: Iterable[Sequence[str]]) -> str:
    """The SAS task without the operators of these ground actions (names matched without case:
    Fast Downward's translator writes them in lower case)."""
    names = {" ".join(a).lower() for a in actions}
    if not names:
        return sas
    lines = sas.split("\n")
    first = lines.index("begin_operator") if "begin_operator" in lines else len(lines)
    kept, removed, i = lines[:first], 0, first
    while i < len(lines) and lines[i] == "begin_operator":
        end = lines.index("end_operator", i)
        if lines[i + 1].strip().lower() in names:
            removed += 1
        else:
            kept += lines[i:end + 1]
        i = end + 1
    if removed:
        kept[first - 1] = str(int(kept[first - 1]) - removed)  # the operator count, just before the first one
    return "\n".join(kept + lines[i:])
