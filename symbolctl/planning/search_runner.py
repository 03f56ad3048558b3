"""The `downward` search processes of a planner: one started ahead, the task given, the plan read, the exit waited
for later, and what an exit code means.

Starting `downward` (a 200 MB binary that registers its plugins before `main`) takes longer than
searching these tasks, and it reads its task only after that start-up. So `SearchRunner.prepare`
starts the next search process ahead, waiting on its standard input. Such a process costs no CPU
while it waits and exits when its input closes, so none outlives this one.

Each process writes its plan into a named pipe in the runner's temporary directory, read as it is
written, and its log into files, read only when it fails (`SearchProcess`): this process sleeps until
the plan is complete, not woken for each line logged.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import resource
import select
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import weakref
from collections.abc import Sequence
from pathlib import Path

from symbolctl.errors import NoPlanError, PlanningError

# driver/returncodes.py of the wheel, and
# https://www.fast-downward.org/latest/documentation/exit-codes/
_PLAN_FOUND = {0, 1, 2, 3}
# Bytes of a task given to a waiting search process ahead (`SearchRunner.search`): within a pipe's buffer (64 KiB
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


class SearchRunner:
    """Runs `downward` with one planner's options, each search in a process of its own.

    Args:
        binary: the `downward` binary.
        search_options: its command-line options (`symbolctl.planning.search_configs.search_config`).
        time_limit: seconds of wall-clock time per search, or None.
        memory_limit_mb: address-space limit of a search process, or None.
        same_start: whether tasks of one object set start alike, up to their initial state (the direct
            translator writes the same variables for each): the start of the last task is given to the
            process started ahead, to read while it waits.

    Attributes:
        spare: the process `prepare` started, waiting for its task (None when there is none).
        finishing: the processes that returned their plan and may still be running, waited for when the next
            process starts, by `close`, or when the runner is dropped (a thread per search to wait instead
            costs more than 1 ms to start, on the plan's path).
    """

    def __init__(self, binary: Path, search_options: Sequence[str], time_limit: float | None,
                 memory_limit_mb: int | None, same_start: bool) -> None:
        self.binary = binary
        self.search_options = list(search_options)
        self.time_limit = time_limit
        self.memory_limit_mb = memory_limit_mb
        self.same_start = same_start
        self.spare: SearchProcess | None = None
        self.finishing: list[SearchProcess] = []
        self._lock = threading.Lock()
        # The start of the last task, up to its initial state (its variables and mutex groups), given to the
        # process `prepare` starts to read while it waits. Kept short enough for a pipe's buffer, so that
        # giving it never waits.
        self._task_start = b""
        # Anytime searches (`iterated`) write a better plan after the first: wait for their exit.
        self._one_plan = not any("iterated" in option for option in self.search_options)
        # The searches run in one directory per runner (`directory`): removing a directory takes milliseconds
        # here, a file a few microseconds. The finaliser cleans up when the runner is dropped unclosed, or at exit.
        self._directories: list[str] = []  # the one directory, once made
        self._runs = itertools.count()
        weakref.finalize(self, _clean_up, self.finishing, self._directories)

    def prepare(self) -> None:
        """Start the next search process now, so that the next search does not wait for its start-up.

        Errors are left to the search (which starts a process itself when there is none).
        """
        with self._lock:
            if self.spare is None:
                try:
                    self.spare = self._start()
                except PlanningError:
                    pass

    def close(self) -> None:
        """Stop the process `prepare` started, if it is still waiting, and wait for the searches that
        returned their plan to exit."""
        with self._lock:
            spare, self.spare = self.spare, None
        if spare is not None:
            spare.kill()
        _clean_up(self.finishing, self._directories)

    def directory(self) -> str:
        """The temporary directory the searches run in (made when first needed, removed by `close`).

        Without the lock, which `prepare` holds: two threads may each make one; both are removed by `close`.
        """
        if not self._directories:
            self._directories.append(tempfile.mkdtemp(prefix="symbolctl-fd-"))
        return self._directories[0]

    def search(self, sas: str) -> str:
        """Run `downward` on the SAS text (in the process `prepare` started, if any); the plan file's text.

        A search that writes one plan is done once its plan is written: what follows (statistics, freeing
        the search space, exiting) takes about as long as the search, so it is waited for later (`finishing`),
        off the plan's path.

        Raises:
            NoPlanError: the search proved there is none (or gave up), as its exit code says.
            PlanningError: time or memory limit, crash, missing binary, unsupported input.
        """
        with self._lock:
            spare, self.spare = self.spare, None
        if spare is not None and spare.proc.poll() is not None:  # killed while it waited: start another
            spare.kill()
            spare = None
        task = sas.encode()
        if spare is not None and not task.startswith(spare.given):  # it read the start of another task
            spare.kill()
            spare = None
        if self.same_start:
            start = task.find(b"begin_state")
            self._task_start = task[:start] if 0 < start <= _TASK_START_MAX else b""
        search = spare if spare is not None else self._start()
        try:
            plan = search.run(task, self.time_limit)
        except subprocess.TimeoutExpired:
            search.kill()
            raise PlanningError(f"search out of time (limit {self.time_limit:g} s)") from None
        except BaseException:
            search.kill()
            raise
        if plan is not None:
            with self._lock:
                self.finishing.append(search)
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
        raise self._failure(code, stdout_text, stderr_text)

    def _failure(self, code: int, stdout_text: str, stderr_text: str) -> Exception:
        """The error a search that exited with `code` and no plan is reported as."""
        if code in _NO_PLAN:
            return NoPlanError("no plan: " + _NO_PLAN[code])
        if code in (22, 24) and self.memory_limit_mb:
            return PlanningError(f"{_FAILURES[code]} (limit {self.memory_limit_mb} MB)")
        if code in (23, 24) and self.time_limit:
            return PlanningError(f"{_FAILURES[code]} (limit {self.time_limit:g} s)")
        if code in _FAILURES:
            detail = _last_line(stderr_text) or _last_line(stdout_text)
            return PlanningError(f"Fast Downward: {_FAILURES[code]}" + (f": {detail}" if detail
                                                                         else ""))
        if code < 0:
            return PlanningError(f"Fast Downward search crashed: killed by "
                                 f"{signal.Signals(-code).name}")
        return PlanningError(f"Fast Downward search failed with exit code {code}: "
                             f"{_last_line(stderr_text) or _last_line(stdout_text)}")

    def _start(self) -> SearchProcess:
        """A `downward` process waiting for its task on stdin."""
        _reap(self.finishing, False)  # here, not on the plan's path: every plan follows a process start
        cmd = [str(self.binary), *self.search_options]
        search = SearchProcess(cmd, self.directory(), next(self._runs), self._one_plan)
        self._limit(search.proc.pid)
        search.give(self._task_start)
        return search

    def _limit(self, pid: int) -> None:
        """Limits on the child, set before it reads its input (so before it allocates much):
        CPU seconds (a backstop: the wall-clock limit is in `SearchProcess.run`) and address space."""
        if self.time_limit is not None:
            seconds = math.ceil(self.time_limit) + 1
            resource.prlimit(pid, resource.RLIMIT_CPU, (seconds, seconds + 1))
        if self.memory_limit_mb is not None:
            limit = int(self.memory_limit_mb) * 1024 * 1024
            resource.prlimit(pid, resource.RLIMIT_AS, (limit, limit))


class SearchProcess:
    """One `downward` process in the runner's directory, and the files it writes there.

    Its task goes to its standard input. Its output goes to files, read only when it fails: from a pipe,
    this process would wake for each line it logs. A search that writes one plan writes it into a named
    pipe, read as it is written (its closing ends the plan; no file is written and read back); an anytime
    search writes numbered plan files beside it. Its exit shows as the end of a pipe whose other end
    only it holds (portable, unlike a pidfd).

    Attributes:
        proc: the process.
        plan_file: where it writes its plan (a named pipe, for a search that writes one plan).
        one_plan: whether it writes one plan (not an anytime search).
        given: the start of its task, given ahead (`give`).
    """

    def __init__(self, cmd: list[str], directory: str, run: int, one_plan: bool) -> None:
        self.plan_file = os.path.join(directory, f"sas_plan_{run}")
        self.one_plan = one_plan
        self.proc: subprocess.Popen[bytes] | None = None
        self.plan_fd: int | None = None
        self.exit_fd: int | None = None
        self.given = b""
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


def natural_plan_key(name: str) -> tuple[int, str]:
    """`sas_plan` < `sas_plan.1` < `sas_plan.2` < `sas_plan.10` (anytime searches number them)."""
    suffix = name.rpartition(".")[2]
    return (int(suffix) if suffix.isdigit() else 0, name)


def _close(fd: int | None) -> None:
    """Close `fd` if it is open; None, for the attribute that held it."""
    if fd is not None:
        os.close(fd)


def _reap(finishing: list[SearchProcess], wait: bool) -> None:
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


def _clean_up(finishing: list[SearchProcess], directories: list[str]) -> None:
    """Wait for the searches that returned their plan, and remove the runner's directory."""
    _reap(finishing, True)
    while directories:
        shutil.rmtree(directories.pop(), ignore_errors=True)


def _plan_files(plan_file: str) -> list[Path]:
    """The plan file and the numbered ones an anytime search writes beside it (`sas_plan_3.1`, …)."""
    path = Path(plan_file)
    return [p for p in (path, *path.parent.glob(path.name + ".[0-9]*")) if p.exists()]


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else ""
