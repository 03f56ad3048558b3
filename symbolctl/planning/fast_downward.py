"""Fast Downward as a library call: translate in-process, search with the wheel's `downward` binary.

The driver script (`fast-downward.py`) would start two extra Python interpreters per plan; `replay`
replans after every skill, so here the domain is parsed once, a translator from
`symbolctl.planning.translators` runs inside this process, and the only process started per plan
is the `downward` search binary, in a temporary directory of the planner's. Each writes its plan
into a named pipe there, read as it is written, and its log into files, read only when it fails
(`_Search`): this process sleeps until the plan is complete, not woken for each line logged.

Starting `downward` (a 200 MB binary that registers its plugins before `main`) takes longer than
searching these tasks, and it reads its task only after that start-up. So `Planner.prepare` starts
the next search process ahead, waiting on its standard input: `plan` starts it while it grounds
the scene, and `TaskPlanner` after each plan, for the next replan. Such a process costs no CPU
while it waits and exits when its input closes, so none outlives this one.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import itertools
import math
import os
import re
import resource
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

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
from symbolctl.planning.translators import (
    DEFAULT_INVARIANT_CANDIDATES,
    DEFAULT_TRANSLATOR,
    TRANSLATORS,
    choose_translator,
    unreachable_error,
)

# seq-opt-lmcut's search, logging less: `downward` prefixes each log line with its peak memory, read from
# /proc/self/status, and this process wakes for each line; the plan and its cost line are printed all the same.
DEFAULT_SEARCH = "astar(lmcut(verbosity=silent),verbosity=silent)"
DEFAULT_ALIAS = "seq-opt-lmcut"

# driver/returncodes.py of the wheel, and
# https://www.fast-downward.org/latest/documentation/exit-codes/
_PLAN_FOUND = {0, 1, 2, 3}
# Bytes of a task given to a waiting search process ahead (`Planner._task_start`): within a pipe's buffer (64 KiB
# on Linux, 16 KiB on macOS), so that giving them does not wait for the process to start reading.
_TASK_START_MAX = 16384
_NO_PLAN = {
    10: "the translator proved the task unsolvable",
    11: "the search proved the task unsolvable",
    12: "the search gave up without a plan (incomplete search: not a proof of unsolvability)",
    13: "no plan within the cost bound",
}
_FAILURES = {
    20: "translator out of memory",
    21: "translator out of time",
    22: "search out of memory",
    23: "search out of time",
    24: "search out of memory and time",
    30: "translator critical error",
    31: "translator input error",
    32: "search critical error",
    33: "search input error",
    34: "search unsupported: the configuration does not support this task",
    35: "driver critical error",
    36: "driver input error",
    37: "driver unsupported",
}
# Heuristics that are admissible, so A* with them returns optimal plans.
_ADMISSIBLE = ("lmcut", "blind", "hmax", "ipdb", "cpdbs", "pdb", "zopdbs", "merge_and_shrink",
               "cegar", "cartesian", "operatorcounting", "hm", "landmark_cost_partitioning")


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


# --- locating Fast Downward ----------------------------------------------------------------------


def fast_downward_dir() -> Path:
    """The `downward` directory of the up-fast-downward wheel, found without importing the
    package (its `__init__` imports unified-planning)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlanningError("Fast Downward not found: install the up-fast-downward package")
    return Path(list(spec.submodule_search_locations)[0]) / "downward"


def downward_binary() -> Path:
    """The wheel's prebuilt search binary."""
    return fast_downward_dir() / "builds" / "release" / "bin" / "downward"


def _driver_aliases() -> ModuleType:
    """The wheel's `driver/aliases.py`, loaded under a private package name (loading the driver
    as `up_fast_downward.downward.driver` would run `up_fast_downward/__init__`)."""
    package = "_symbolctl_fd_driver"
    if package + ".aliases" not in sys.modules:
        driver = fast_downward_dir() / "driver"
        spec = importlib.util.spec_from_file_location(
            package, driver / "__init__.py", submodule_search_locations=[str(driver)])
        if spec is None or spec.loader is None:
            raise PlanningError(f"cannot load the Fast Downward driver from {driver}")
        module = importlib.util.module_from_spec(spec)
        sys.modules[package] = module
        spec.loader.exec_module(module)
    return importlib.import_module(package + ".aliases")


def alias_names() -> list[str]:
    """The Fast Downward aliases `Planner(alias=…)` accepts (portfolios need the driver: not
    supported)."""
    return sorted(_driver_aliases().ALIASES)


def alias_search_options(alias: str) -> list[str]:
    """The `downward` command-line options of a driver alias, as the driver builds them."""
    aliases = _driver_aliases()
    if alias not in aliases.ALIASES:
        if alias in aliases.PORTFOLIOS:
            raise ConfigError(f"Fast Downward alias {alias!r} is a portfolio, which needs the "
                              "driver; use one of: " + ", ".join(alias_names()))
        raise ConfigError(f"unknown Fast Downward alias {alias!r}; known: "
                          + ", ".join(alias_names()))
    return [x.replace(" ", "").replace("\n", "") for x in aliases.ALIASES[alias]]


def _is_optimal(search: str) -> bool:
    m = re.fullmatch(r"astar\((\w+)\(.*", search.replace(" ", ""))
    if m and m.group(1) in _ADMISSIBLE:
        return True
    # `let(h, admissible(...), astar(h ...))`, as in seq-opt-bjolp.
    m = re.fullmatch(r"let\(\w+,(\w+)\(.*astar\(.*", search.replace(" ", ""))
    return bool(m and m.group(1) in _ADMISSIBLE)


# --- the planner ---------------------------------------------------------------------------------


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
        if search is not None:
            self.search_options = ["--search", search]
            self.optimal = _is_optimal(search)
            self.name = f"fast-downward --search {search}"
        else:
            alias = alias or DEFAULT_ALIAS
            self.search_options = (["--search", DEFAULT_SEARCH] if alias == DEFAULT_ALIAS
                                   else alias_search_options(alias))
            self.optimal = alias.startswith("seq-opt")
            self.name = f"fast-downward {alias}"
        self.translator, self.translator_fallback = choose_translator(translator, domain)
        self.translate_time_limit = translate_time_limit
        self.search_time_limit = search_time_limit
        self.memory_limit_mb = memory_limit_mb
        self.binary = Path(binary) if binary is not None else downward_binary()
        self._translator = TRANSLATORS[self.translator](self.domain, self.domain_text, invariant_candidates)
        self._names = {n.lower(): n for n in self.domain.constants}
        self._lock = threading.Lock()
        self._spare: _Search | None = None
        # The start of the last task, up to its initial state (its variables and mutex groups), given to the
        # process `prepare` starts to read while it waits: the direct translator writes the same start for
        # every task of an object set. Kept short enough for a pipe's buffer, so that giving it never waits.
        self._task_start = b""
        # Anytime searches (`iterated`) write a better plan after the first: wait for their exit.
        self._one_plan = not any("iterated" in option for option in self.search_options)
        # Searches that returned their plan and may still be running, with their plan files; `_reap` waits for
        # them (a thread per search to wait instead costs more than 1 ms to start, on the plan's path). The
        # searches run in one directory per planner (`_directory`): removing a directory takes milliseconds
        # here, a file a few microseconds. The finaliser cleans up when the planner is dropped unclosed, or at exit.
        self._finishing: list[tuple[subprocess.Popen[bytes], str]] = []
        self._directories: list[str] = []  # the one directory, once made
        self._runs = itertools.count()
        weakref.finalize(self, _clean_up, self._finishing, self._directories)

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
        sas = without_operators(self._translator.translate(problem, self.translate_time_limit), forbidden)
        translated = time.perf_counter()
        try:
            raw = self._search(sas)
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
        with self._lock:
            if self._spare is None:
                try:
                    self._spare = self._start_search()
                except PlanningError:
                    pass

    def close(self) -> None:
        """Stop the search process `prepare` started, if it is still waiting, and wait for the searches
        that returned their plan to exit."""
        with self._lock:
            spare, self._spare = self._spare, None
        if spare is not None:
            spare.kill()
        _clean_up(self._finishing, self._directories)

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # at interpreter exit the modules may be gone; the child exits on its closed input
            pass

    def _directory(self) -> str:
        """The temporary directory this planner's searches run in (made when first needed, removed by `close`).

        Without the lock, which `prepare` holds: two threads may each make one; both are removed by `close`.
        """
        if not self._directories:
            self._directories.append(tempfile.mkdtemp(prefix="symbolctl-fd-"))
        return self._directories[0]

    def _start_search(self) -> _Search:
        """A `downward` process waiting for its task on stdin."""
        _reap(self._finishing, False)  # here, not on the plan's path: every plan follows a process start
        cmd = [str(self.binary), *self.search_options]
        search = _Search(cmd, self._directory(), next(self._runs), self._one_plan)
        self._limit(search.proc.pid)
        search.give(self._task_start)
        return search

    def _search(self, sas: str) -> str:
        """Run `downward` on the SAS text (in the process `prepare` started, if any); the plan file's text.

        A search that writes one plan is done once its plan is written: what follows (statistics, freeing
        the search space, exiting) takes about as long as the search, so it is waited for later (`_reap`),
        off the plan's path.
        """
        with self._lock:
            spare, self._spare = self._spare, None
        if spare is not None and spare.proc.poll() is not None:  # killed while it waited: start another
            spare.kill()
            spare = None
        task = sas.encode()
        if spare is not None and not task.startswith(spare.given):  # it read the start of another task
            spare.kill()
            spare = None
        if self.translator == "direct":
            start = task.find(b"begin_state")
            self._task_start = task[:start] if 0 < start <= _TASK_START_MAX else b""
        search = spare if spare is not None else self._start_search()
        try:
            plan = search.run(task, self.search_time_limit)
        except subprocess.TimeoutExpired:
            search.kill()
            raise PlanningError(f"search out of time (limit {self.search_time_limit:g} s)") from None
        except BaseException:
            search.kill()
            raise
        if plan is not None:
            with self._lock:
                self._finishing.append(search)
            return plan
        try:
            code = search.proc.returncode
            if code in _PLAN_FOUND:
                # A one-plan search's plan file is a named pipe: it exited without writing to it.
                plans = [] if search.one_plan else sorted(_plan_files(search.plan_file),
                                                          key=lambda p: natural_plan_key(p.name))
                if not plans:
                    raise PlanningError("Fast Downward reported success but wrote no plan")
                return plans[-1].read_text(encoding="utf-8")
            stdout_text, stderr_text = search.output()
        finally:
            search.remove()
        if code in _NO_PLAN:
            raise NoPlanError("no plan: " + _NO_PLAN[code])
        if code in (22, 24) and self.memory_limit_mb:
            raise PlanningError(f"{_FAILURES[code]} (limit {self.memory_limit_mb} MB)")
        if code in (23, 24) and self.search_time_limit:
            raise PlanningError(f"{_FAILURES[code]} (limit {self.search_time_limit:g} s)")
        if code in _FAILURES:
            detail = _last_line(stderr_text) or _last_line(stdout_text)
            raise PlanningError(f"Fast Downward: {_FAILURES[code]}" + (f": {detail}" if detail
                                                                        else ""))
        if code < 0:
            raise PlanningError(f"Fast Downward search crashed: killed by "
                                f"{signal.Signals(-code).name}")
        raise PlanningError(f"Fast Downward search failed with exit code {code}: "
                            f"{_last_line(stderr_text) or _last_line(stdout_text)}")

    def _limit(self, pid: int) -> None:
        """Limits on the child, set before it reads its input (so before it allocates much):
        CPU seconds (a backstop: the wall-clock limit is in `_Search.run`) and address space."""
        if self.search_time_limit is not None:
            seconds = math.ceil(self.search_time_limit) + 1
            resource.prlimit(pid, resource.RLIMIT_CPU, (seconds, seconds + 1))
        if self.memory_limit_mb is not None:
            limit = int(self.memory_limit_mb) * 1024 * 1024
            resource.prlimit(pid, resource.RLIMIT_AS, (limit, limit))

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


class _Search:
    """One `downward` process in the planner's directory, and the files it writes there.

    Its task goes to its standard input. Its output goes to files, read only when it fails: from a pipe,
    this process would wake for each line it logs. A search that writes one plan writes it into a named
    pipe, read as it is written (its closing ends the plan; no file is written and read back); an anytime
    search writes numbered plan files beside it. Its exit shows as the end of a pipe whose other end
    only it holds (portable, unlike a pidfd).
    """

    def __init__(self, cmd: list[str], directory: str, run: int, one_plan: bool) -> None:
        self.plan_file = os.path.join(directory, f"sas_plan_{run}")
        self.one_plan = one_plan
        self.proc: subprocess.Popen[bytes] | None = None
        self.plan_fd: int | None = None
        self.exit_fd: int | None = None
        self.given = b""  # the start of its task, given ahead
        try:
            if one_plan:
                os.mkfifo(self.plan_file)
                # Opened before the child opens it to write, so that its open does not wait for a reader.
                self.plan_fd = os.open(self.plan_file, os.O_RDONLY | os.O_NONBLOCK)
            self.exit_fd, exit_w = os.pipe()
        except OSError as exc:
            self.remove()
            raise PlanningError(f"cannot make the search's plan pipe in {directory}: {exc.strerror or exc}") from None
        try:
            with open(self.plan_file + ".out", "wb") as out, open(self.plan_file + ".err", "wb") as err:
                self.proc = subprocess.Popen([*cmd, "--internal-plan-file", self.plan_file], cwd=directory,
                                             stdin=subprocess.PIPE, stdout=out, stderr=err, pass_fds=(exit_w,))
        except OSError as exc:
            self.remove()
            if isinstance(exc, FileNotFoundError) and not os.path.exists(cmd[0]):
                raise PlanningError(f"Fast Downward search binary not found: {cmd[0]}") from None
            raise PlanningError(f"cannot run the Fast Downward search binary {cmd[0]}: "
                                f"{exc.strerror or exc}") from None
        finally:
            os.close(exit_w)

    def give(self, task_start: bytes) -> None:
        """Give the process the start of its task to read while it waits for the rest."""
        assert self.proc is not None and self.proc.stdin is not None
        if task_start:
            with contextlib.suppress(BrokenPipeError):  # it died: the plan starts another
                self.proc.stdin.write(task_start)
                self.proc.stdin.flush()
            self.given = task_start

    def run(self, task: bytes, timeout: float | None) -> str | None:
        """Give the process the rest of its task (it starts with what `give` gave); the plan once it is written,
        or None once the process exited without writing one here (an anytime search, or a failure: its exit
        code says which). `TimeoutExpired` after `timeout` seconds."""
        deadline = None if timeout is None else time.monotonic() + timeout
        stdin = self.proc.stdin
        assert stdin is not None
        with contextlib.suppress(BrokenPipeError):  # `downward` reads all of its task before it writes a plan
            stdin.write(task[len(self.given):])
        with contextlib.suppress(BrokenPipeError):
            stdin.close()
        poller = select.poll()
        if self.plan_fd is not None:
            poller.register(self.plan_fd, select.POLLIN)
        poller.register(self.exit_fd, select.POLLIN)
        plan = bytearray()
        while True:
            left = None if deadline is None else (deadline - time.monotonic()) * 1e3
            if left is not None and left <= 0:
                raise subprocess.TimeoutExpired(self.proc.args, timeout or 0)
            ready = {fd for fd, _ in poller.poll(left)}
            if self.plan_fd in ready:  # before the exit: a plan written just before it is read
                data = os.read(self.plan_fd, 65536)
                if data:
                    plan += data
                    continue
                text = plan.decode("utf-8", errors="replace")
                if text.rstrip().rpartition("\n")[2].startswith("; cost"):
                    return text
                poller.unregister(self.plan_fd)  # cut short (the process died writing it): its exit code tells
                self.plan_fd = _close(self.plan_fd)
            elif self.exit_fd in ready:
                self.proc.wait()
                return None

    def output(self) -> tuple[str, str]:
        """What the process printed to its standard output and error."""
        return tuple(Path(self.plan_file + suffix).read_text(errors="replace") for suffix in (".out", ".err"))

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        self.remove()

    def exited(self) -> bool:
        return self.proc.poll() is not None

    def remove(self) -> None:
        """Close this side's ends of the pipes, and remove the files (the process has exited)."""
        if self.proc is not None and self.proc.stdin is not None:
            self.proc.stdin.close()
        self.plan_fd = _close(self.plan_fd)
        self.exit_fd = _close(self.exit_fd)
        for path in (*_plan_files(self.plan_file), Path(self.plan_file + ".out"), Path(self.plan_file + ".err")):
            with contextlib.suppress(OSError):
                path.unlink()


def _close(fd: int | None) -> None:
    """Close `fd` if it is open; None, for the attribute that held it."""
    if fd is not None:
        os.close(fd)


def _reap(finishing: list[_Search], wait: bool) -> None:
    """Of the search processes that returned their plan, those that have exited (all, if `wait`): wait for
    their exit, remove their files, and drop them from the list."""
    for search in list(finishing):
        if wait or search.exited():
            try:
                finishing.remove(search)
            except ValueError:  # another thread reaps it
                continue
            search.proc.wait()
            search.remove()


def _clean_up(finishing: list[_Search], directories: list[str]) -> None:
    """Wait for the searches that returned their plan, and remove the planner's directory."""
    _reap(finishing, True)
    while directories:
        shutil.rmtree(directories.pop(), ignore_errors=True)


def _plan_files(plan_file: str) -> list[Path]:
    """The plan file and the numbered ones an anytime search writes beside it (`sas_plan_3.1`, …)."""
    path = Path(plan_file)
    return [p for p in (path, *path.parent.glob(path.name + ".[0-9]*")) if p.exists()]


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


def natural_plan_key(name: str) -> tuple[int, str]:
    """`sas_plan` < `sas_plan.1` < `sas_plan.2` < `sas_plan.10` (anytime searches number them)."""
    suffix = name.rpartition(".")[2]
    return (int(suffix) if suffix.isdigit() else 0, name)


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else ""
