"""Translators from a PDDL problem to Fast Downward's SAS input, looked up by name in `TRANSLATORS`.

- `direct`: the SAS file written straight from our grounding (`symbolctl.planning.relaxed`) with one
  binary variable per atom. It handles the untyped STRIPS subset `symbolctl.formats.pddl` writes,
  with free places (a condition that each of its expanded atoms is false) and distinct parameters
  (no instance binds such a pair to one object; `direct_unsupported` says what else it refuses),
  and skips invariant synthesis, so heuristics see
  binary rather than multi-valued variables. A task changes only its initial state and goal from
  call to call (`replay` replans from every observed state), so the variables and operators are
  built once per object set and static facts (the `isA<Type>` atoms) and reused; a call writes
  only the initial state and the goal.
- `fast-downward`: Fast Downward's own translator (the fast-downward-translate package), run in
  this process: the reference the tests compare `direct` against, plan length for plan length.
- `auto` (the default, `choose_translator`): `direct` where it supports the library, else
  `fast-downward`, with the reason.

A translator is built once per domain and called once per problem: `translate(problem,
time_limit) -> SAS text`, raising `NoPlanError` when it proves the task unsolvable.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import signal
import threading
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from symbolctl.errors import ConfigError, NoPlanError, PlanningError, one_line
from symbolctl.formats.pddl import Atom, Domain, Problem, format_fact, problem_pddl, sorted_atoms
from symbolctl.planning.relaxed import GroundAction, ground_library, unreachable_goals

# Fast Downward's translator tries up to 100,000 invariant candidates by default: on a library of
# 100 stable poses that is 20 s per plan, all in invariant synthesis, for the same plans. 1,000
# keeps the machine-tending domain's full invariants (its mutex groups are found) and bounds the
# rest; a count, unlike the time limit, keeps the output deterministic.
DEFAULT_INVARIANT_CANDIDATES = 1000

_translate_lock = threading.Lock()
# Translations kept per translator (tasks for `direct`, problems for `fast-downward`), oldest dropped first.
_CACHE_SIZE = 16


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
    prints progress to stdout, so calls are serialised and stdout is captured. Its output depends on
    the initial state (reachability, invariants), so it is kept per problem text, for the same
    problem again."""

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
        self._translated: dict[str, str] = {}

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
        problem_text = problem_pddl(problem)
        if problem_text in self._translated:
            return self._translated[problem_text]
        problem_lisp = self._parse_lisp(problem_text, "problem")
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
        if len(self._translated) >= _CACHE_SIZE:
            self._translated.pop(next(iter(self._translated)))
        self._translated[problem_text] = out.getvalue()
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


# The fields of `Action` the direct translator writes; any other field an action sets (a condition
# beyond STRIPS) makes `auto` fall back to Fast Downward's translator.
_DIRECT_ACTION_FIELDS = frozenset({"name", "parameters", "precondition", "add", "delete", "free_places", "distinct"})


def direct_unsupported(domain: Domain) -> str | None:
    """Why the direct translator cannot write this domain's tasks, or None when it can."""
    for action in domain.actions:
        for f in dataclasses.fields(action):
            if f.name not in _DIRECT_ACTION_FIELDS and getattr(action, f.name):
                return f"action {action.name} has {f.name.replace('_', ' ')} (beyond STRIPS)"
    return None


def choose_translator(name: str, domain: Domain) -> tuple[str, str | None]:
    """The translator to build for `name` (`auto`, `direct` or `fast-downward`), and for `auto` the
    reason it fell back to `fast-downward` (None when it did not)."""
    if name not in (*TRANSLATORS, AUTO_TRANSLATOR):
        raise ConfigError(f"unknown translator {name!r}; known: {', '.join(sorted((*TRANSLATORS, AUTO_TRANSLATOR)))}")
    unsupported = direct_unsupported(domain) if name in ("direct", AUTO_TRANSLATOR) else None
    if name == "direct" and unsupported:
        raise ConfigError(f"the direct translator cannot write this library: {unsupported}; "
                          "use --translator fast-downward")
    if name == AUTO_TRANSLATOR:
        return ("fast-downward", f"direct translator: {unsupported}") if unsupported else ("direct", None)
    return name, None


@dataclasses.dataclass(frozen=True)
class _GroundedSas:
    """The parts of a SAS task that do not depend on the initial state: variables and operators."""

    atoms: tuple[Atom, ...]  # variable i is atom i: value 0 true, 1 false
    index: dict[Atom, int]
    variables: str
    operators: str

    @classmethod
    def of(cls, actions: Sequence[GroundAction], static: frozenset[str], static_init: frozenset[Atom]
           ) -> _GroundedSas:
        """One variable per atom of a non-static predicate that an action mentions."""
        atoms = tuple(sorted_atoms({a for g in actions for a in g.pre | g.add | g.delete | g.absent
                                    if a[0] not in static}))
        index = {a: i for i, a in enumerate(atoms)}
        variables = []
        for i, a in enumerate(atoms):
            text = f"{a[0]}({', '.join(a[1:])})"
            variables += ["begin_variable", f"var{i}", "-1", "2", f"Atom {text}", f"NegatedAtom {text}",
                          "end_variable"]
        operators = []
        for g in actions:
            # An atom that must not hold (a free place) without a variable never changes: it is true for
            # good when in the static init (the action never applies), else false for good (no condition).
            if any(a not in index and a in static_init for a in g.absent) or any(a in g.absent for a in g.pre):
                continue
            # Static preconditions held when the action was grounded, and hold in every state.
            pre = {index[a]: 0 for a in g.pre if a in index}
            pre.update({index[a]: 1 for a in g.absent if a in index})
            # PDDL semantics: when an atom is both added and deleted, the add wins.
            post = {index[a]: 1 for a in g.delete if a in index and a not in g.add}
            post.update({index[a]: 0 for a in g.add if a in index})
            post = {v: val for v, val in post.items() if pre.get(v) != val}
            if not post:
                continue
            prevail = sorted((v, val) for v, val in pre.items() if v not in post)
            op = ["begin_operator", " ".join(g.step), str(len(prevail))]
            op += [f"{v} {val}" for v, val in prevail]
            op.append(str(len(post)))
            op += [f"0 {v} {pre.get(v, -1)} {val}" for v, val in sorted(post.items())]
            op += ["1", "end_operator"]
            operators.append("\n".join(op))
        return cls(atoms, index, "\n".join(variables), "\n".join([str(len(operators)), *operators]))


class DirectTranslator:
    """SAS straight from our grounding: every action instance whose static preconditions (on
    predicates no action changes) hold, one binary variable per other atom they mention. Built once
    per object set and static facts; each call sets the initial state and the goal."""

    def __init__(self, domain: Domain, domain_text: str = "", invariant_candidates: int = 0) -> None:
        unsupported = direct_unsupported(domain)
        if unsupported:
            raise ConfigError(f"the direct translator cannot write this library: {unsupported}")
        self._domain = domain  # the text and the invariant synthesis are the real translator's
        changed = {a[0] for action in domain.actions for a in action.add | action.delete}
        self._static = frozenset(p for p in domain.predicates if p not in changed)
        self._grounded: dict[tuple, _GroundedSas] = {}

    def _task(self, problem: Problem) -> _GroundedSas:
        static_init = frozenset(a for a in problem.init if a[0] in self._static)
        key = (problem.objects, static_init)
        task = self._grounded.get(key)
        if task is None:
            task = _GroundedSas.of(ground_library(self._domain, problem.objects, static_init), self._static,
                                   static_init)
            if len(self._grounded) >= _CACHE_SIZE:
                self._grounded.pop(next(iter(self._grounded)))
            self._grounded[key] = task
        return task

    def translate(self, problem: Problem, time_limit: float | None = None) -> str:
        init, goal = problem.init, problem.goal
        task = self._task(problem)
        # A goal atom without a variable never changes: it holds from the start, or never.
        if any(g not in task.index and g not in init for g in goal):
            raise unreachable_error(unreachable_goals(self._domain, problem.objects, init, goal))
        goal_vars = sorted(task.index[g] for g in goal if g in task.index)
        out = ["begin_version", "3", "end_version", "begin_metric", "0", "end_metric", str(len(task.atoms))]
        if task.atoms:
            out.append(task.variables)
        out += ["0", "begin_state"]
        out += ["0" if a in init else "1" for a in task.atoms]
        out += ["end_state", "begin_goal", str(len(goal_vars))]
        out += [f"{v} 0" for v in goal_vars]
        out += ["end_goal", task.operators, "0"]
        return "\n".join(out) + "\n"


def unreachable_error(missing: Sequence[Atom]) -> NoPlanError:
    return NoPlanError("no plan: unreachable goal predicates: "
                       + " ".join(format_fact(a) for a in missing))


# name → factory(domain, domain_text, invariant_candidates)
TRANSLATORS: dict[str, Callable[..., Translator]] = {
    "fast-downward": FastDownwardTranslator,
    "direct": DirectTranslator,
}
AUTO_TRANSLATOR = "auto"
DEFAULT_TRANSLATOR = AUTO_TRANSLATOR
