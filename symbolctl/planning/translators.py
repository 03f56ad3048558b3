"""Translators from a PDDL problem to Fast Downward's SAS input, looked up by name in `TRANSLATORS`.

- `fast-downward`: Fast Downward's own translator (the fast-downward-translate package), run in
  this process: the reference, and the default.
- `direct`: the SAS file written straight from our delete-relaxed grounding
  (`symbolctl.planning.relaxed`) with one binary variable per atom. It only handles the untyped
  STRIPS subset `symbolctl.formats.pddl` writes (a free place becomes a condition that each of its
  expanded atoms is false), skips invariant synthesis (so heuristics see
  binary rather than multi-valued variables) and is compared against the real translator in the
  tests.

A translator is built once per domain and called once per problem: `translate(problem,
time_limit) -> SAS text`, raising `NoPlanError` when it proves the task unsolvable.
"""

from __future__ import annotations

import contextlib
import io
import signal
import threading
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from symbolctl.errors import NoPlanError, PlanningError, one_line
from symbolctl.formats.pddl import Atom, Domain, Problem, format_fact, problem_pddl, sorted_atoms
from symbolctl.planning.relaxed import ground_task, unreachable_goals

# Fast Downward's translator tries up to 100,000 invariant candidates by default: on a library of
# 100 stable poses that is 20 s per plan, all in invariant synthesis, for the same plans. 1,000
# keeps the machine-tending domain's full invariants (its mutex groups are found) and bounds the
# rest; a count, unlike the time limit, keeps the output deterministic.
DEFAULT_INVARIANT_CANDIDATES = 1000

_translate_lock = threading.Lock()


class Translator(Protocol):
    def translate(self, problem: Problem, time_limit: float | None = None) -> str: ...


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def _wall_clock_limit(seconds: float | None):
    """Raise `_Timeout` in this thread after `seconds` (main thread only: signals need it)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_alarm(signum: int, frame: Any) -> None:
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class FastDownwardTranslator:
    """The real translator, in-process. It keeps its options and counters in module globals and
    prints progress to stdout, so calls are serialised and stdout is captured."""

    def __init__(self, domain: Domain, domain_text: str,
                 invariant_candidates: int = DEFAULT_INVARIANT_CANDIDATES) -> None:
        from fast_downward.translate import main as translate_main
        from fast_downward.translate import normalize, options
        from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

        self._main = translate_main
        self._normalize = normalize
        self._lisp = lisp_parser
        self._parsing = parsing_functions
        self._options_module = options
        # The translator's defaults, as its command line would set them; never read from sys.argv.
        self._options = options.parse_args(["domain.pddl", "problem.pddl", "--invariant-generation-max-candidates",
                                            str(invariant_candidates)])
        self._domain = domain
        self._domain_lisp = self._parse_lisp(domain_text, "domain")

    def _parse_lisp(self, text: str, what: str) -> list:
        from fast_downward.translate.pddl_parser import ParseError
        try:
            return self._lisp.parse_nested_list(io.StringIO(text))
        except ParseError as exc:
            raise PlanningError(f"translator cannot parse the {what}: {exc}") from None

    def translate(self, problem: Problem, time_limit: float | None = None) -> str:
        """SAS text of the task, or raise NoPlanError if the translator proves it unsolvable (naming
        the goal atoms the relaxed grounding cannot reach, when there are any)."""
        from fast_downward.translate.pddl_parser import ParseError
        problem_lisp = self._parse_lisp(problem_pddl(problem), "problem")
        log = io.StringIO()
        with _translate_lock:
            saved = self._options_module.options
            self._options_module.options = self._options
            try:
                with _wall_clock_limit(time_limit), contextlib.redirect_stdout(log):
                    task = self._parsing.parse_task(self._domain_lisp, problem_lisp)
                    expand_free_places(task)
                    self._normalize.normalize(task)
                    sas_task = self._main.pddl_to_sas(task)
                    out = io.StringIO()
                    sas_task.output(out)
            except _Timeout:
                raise PlanningError(f"translator out of time (limit {time_limit:g} s)") from None
            except MemoryError:
                raise PlanningError("translator out of memory") from None
            except ParseError as exc:
                raise PlanningError(f"translator input error: {one_line(str(exc))}") from None
            except SystemExit as exc:
                raise PlanningError(f"translator failed: {one_line(str(exc))}") from None
            finally:
                self._options_module.options = saved
        if "Generating unsolvable task" in log.getvalue():
            missing = unreachable_goals(self._domain, problem.objects, problem.init, problem.goal)
            if missing:
                raise unreachable_error(missing)
            raise NoPlanError("no plan: the translator proved the task unsolvable")
        return out.getvalue()


def expand_free_places(task: Any) -> None:
    """Expand each free place of a parsed Fast Downward task over the objects of its type, in place.

    Fast Downward's translator compiles a universally quantified precondition into axioms, and its
    optimal heuristics (LM-cut, the default) refuse axioms. The type predicate is static, so the
    initial state tells which objects the `forall` ranges over: `(forall (?x) (imply (isAWorkpiece ?x)
    (not (p ?n3 ?x))))` becomes `(not (p ?n3 wp1)) (not (p ?n3 wp2))`, plain negative preconditions
    (as the direct translator's grounding expands it).
    """
    from fast_downward.translate import pddl as fd

    typed: dict[str, list[str]] = {}
    for fact in task.init:
        if isinstance(fact, fd.Atom) and len(fact.args) == 1:
            typed.setdefault(fact.predicate, []).append(fact.args[0])
    for action in task.actions:
        pre = action.precondition
        parts = pre.parts if isinstance(pre, fd.Conjunction) else (pre,)
        if not any(isinstance(p, fd.UniversalCondition) for p in parts):
            continue
        expanded = []
        for part in parts:
            if not isinstance(part, fd.UniversalCondition):
                expanded.append(part)
                continue
            (variable,) = (v.name for v in part.parameters)
            type_literal, place = part.parts[0].parts  # (or (not (isA<Type> ?x)) (not place))
            expanded += [place.rename_variables({variable: obj}) for obj in typed.get(type_literal.predicate, ())]
        action.precondition = fd.Conjunction(expanded)


class DirectTranslator:
    """SAS straight from our relaxed grounding: one binary variable per reachable atom that some
    action adds or deletes, or that the goal names; the other reachable atoms are in init and
    never change, so they are dropped (and with them the preconditions on them)."""

    def __init__(self, domain: Domain, domain_text: str = "", invariant_candidates: int = 0) -> None:
        self._domain = domain  # the text and the invariant synthesis are the real translator's

    def translate(self, problem: Problem, time_limit: float | None = None) -> str:
        init, goal = problem.init, problem.goal
        task = ground_task(self._domain, problem.objects, init)
        missing = [g for g in sorted_atoms(goal) if g not in task.reachable]
        if missing:
            raise unreachable_error(missing)
        changing = {a for g in task.actions for a in g.add | g.delete}
        atoms = sorted_atoms(a for a in task.reachable if a in changing or a in goal)
        index = {a: i for i, a in enumerate(atoms)}
        out = ["begin_version", "3", "end_version", "begin_metric", "0", "end_metric",
               str(len(atoms))]
        for i, a in enumerate(atoms):
            text = f"{a[0]}({', '.join(a[1:])})"
            out += ["begin_variable", f"var{i}", "-1", "2", f"Atom {text}",
                    f"NegatedAtom {text}", "end_variable"]
        out += ["0", "begin_state"]
        out += ["0" if a in init else "1" for a in atoms]
        out += ["end_state", "begin_goal", str(len(goal))]
        out += [f"{index[g]} 0" for g in sorted(goal, key=index.__getitem__)]
        out += ["end_goal"]
        operators = []
        for g in task.actions:
            # An atom that must not hold (a free place) without a variable never changes: it is true for
            # good when in init (the action never applies), else false for good (no condition).
            if any(a not in index and a in init for a in g.absent) or any(a in g.absent for a in g.pre):
                continue
            # A precondition without a variable never changes and was reachable: always true.
            pre = {index[a]: 0 for a in g.pre if a in index}
            pre.update({index[a]: 1 for a in g.absent if a in index})
            # PDDL semantics: when an atom is both added and deleted, the add wins.
            post = {index[a]: 1 for a in g.delete if a in index and a not in g.add}
            post.update({index[a]: 0 for a in g.add if a in index})
            post = {v: val for v, val in post.items() if pre.get(v) != val}
            if not post:
                continue
            prevail = sorted((v, val) for v, val in pre.items() if v not in post)
            op = ["begin_operator", " ".join((g.name, *g.args)), str(len(prevail))]
            op += [f"{v} {val}" for v, val in prevail]
            op.append(str(len(post)))
            op += [f"0 {v} {pre.get(v, -1)} {val}" for v, val in sorted(post.items())]
            op += ["1", "end_operator"]
            operators.append("\n".join(op))
        out.append(str(len(operators)))
        out += operators
        out.append("0")
        return "\n".join(out) + "\n"


def unreachable_error(missing: Sequence[Atom]) -> NoPlanError:
    return NoPlanError("no plan: unreachable goal predicates: "
                       + " ".join(format_fact(a) for a in missing))


# name → factory(domain, domain_text, invariant_candidates)
TRANSLATORS: dict[str, Callable[..., Translator]] = {
    "fast-downward": FastDownwardTranslator,
    "direct": DirectTranslator,
}
DEFAULT_TRANSLATOR = "fast-downward"
