"""Writing outputs: refusing, before any work, outputs that would replace an input; atomic writes (temp file
+ rename, all or nothing); deterministic YAML for the files symbolctl writes."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from symbolctl.errors import OutputError

# What a writer of an output is given: the text or bytes, or a function that writes the file at a path.
Content = str | bytes | Callable[[Path], object]


def check_outputs(outputs: Iterable[str | os.PathLike[str] | None], inputs: Iterable[str | os.PathLike[str] | None],
                  directories: Iterable[str | os.PathLike[str] | None] = ()) -> None:
    """Refuse, before any work, outputs that would replace an input or cannot be files (or directories).

    Args:
        outputs: the files a command will write (None: not written).
        inputs: the files and directories it reads; an output that is one of them (the same path,
            a symbolic or a hard link to it) is an `OutputError`.
        directories: the directories it will write files into (e.g. `--snapshots DIR`).
    """
    sources = [Path(p) for p in inputs if p is not None]
    files = [Path(p) for p in outputs if p is not None]
    folders = [Path(p) for p in directories if p is not None]
    for i, out in enumerate(files):
        for source in sources:
            if _same_file(out, source):
                raise OutputError(f"{out}: the output would replace the input {source}; choose another path")
        for other in files[:i]:
            if _same_file(out, other):
                raise OutputError(f"{out}: given twice as an output (also as {other})")
        if out.is_dir():
            raise OutputError(f"{out}: is a directory; give a file path")
        _check_parent(out, out.parent)
    for folder in folders:
        for source in sources:
            if _same_file(folder, source):
                raise OutputError(f"{folder}: the output directory is the input {source}; choose another path")
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"{folder}: is not a directory")
        _check_parent(folder, folder.parent)


def _same_file(a: Path, b: Path) -> bool:
    with contextlib.suppress(OSError, ValueError):
        if os.path.samefile(a, b):  # hard links, and paths that differ only in spelling
            return True
    with contextlib.suppress(OSError, RuntimeError, ValueError):
        return a.resolve() == b.resolve()  # neither need exist yet
    return False


def _check_parent(path: Path, directory: Path) -> None:
    """The nearest existing ancestor of `directory` must be a directory (it is created later)."""
    for ancestor in (directory, *directory.parents):
        if ancestor.exists():
            if not ancestor.is_dir():
                raise OutputError(f"{path}: cannot create it: {ancestor} is not a directory")
            return


def _output_error(path: Path, exc: OSError) -> OutputError:
    """Named after the output (the temp file beside it is an implementation detail)."""
    return OutputError(f"{path}: cannot write: {exc.strerror or type(exc).__name__}")


def _create_temp(path: Path, created: list[Path]) -> Path:
    """An empty temporary file beside `path`, created with the user's umask (as `open` would create `path`).

    `tempfile.mkstemp` creates 0600 files, which the rename would publish as 0600 outputs. The
    directories made for it are appended to `created`, so that a failed run can remove them.
    """
    try:
        if path.is_dir():
            raise OutputError(f"{path}: is a directory; give a file path")
        missing = [d for d in (path.parent, *path.parent.parents) if not d.exists()]
        path.parent.mkdir(parents=True, exist_ok=True)
        created += missing
    except FileExistsError as exc:  # an ancestor is a file
        raise OutputError(f"{path}: cannot create it: {exc.filename} is not a directory") from None
    except NotADirectoryError as exc:
        raise OutputError(f"{path}: cannot create it: {exc.filename} is not a directory") from None
    except OSError as exc:
        raise _output_error(path, exc) from None
    stem = path.name[:200]  # room for the random part within a file name's 255 bytes
    for _ in range(100):
        tmp = path.parent / f".{stem}.{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        except OSError as exc:
            raise _output_error(path, exc) from None
        return tmp
    raise OutputError(f"{path}: cannot create a temporary file beside it")


@contextlib.contextmanager
def atomic_paths(paths: Sequence[str | os.PathLike[str]]) -> Iterator[list[Path]]:
    """Yield a temporary path beside each of `paths`; rename them all onto `paths` only if the block succeeds.

    All or nothing: every output is complete in its temp file before the first is renamed, and on
    any exception (also `KeyboardInterrupt` or the CLI's SIGTERM) every temp file is removed, and
    so is every directory made for them that is still empty. (The renames themselves are one
    `os.replace` each: should the second of them fail, on a full or read-only file system, the
    first output is already in place.)
    """
    targets = [Path(p) for p in paths]
    temps: list[Path] = []
    created: list[Path] = []
    done = False
    try:
        for target in targets:
            temps.append(_create_temp(target, created))
        yield temps
        for target in targets:
            if target.is_dir():  # checked for all before the first rename
                raise OutputError(f"{target}: is a directory; give a file path")
        for tmp, target in zip(temps, targets):
            try:
                os.replace(tmp, target)
            except OSError as exc:
                raise _output_error(target, exc) from None
        done = True
    finally:
        for tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        if not done:
            for directory in sorted(created, key=lambda d: len(d.parts), reverse=True):
                with contextlib.suppress(OSError):  # not empty (another output is there), or gone
                    directory.rmdir()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside `path`; rename it onto `path` only if the block succeeds."""
    with atomic_paths([path]) as (tmp,):
        yield tmp


def write_all_atomic(contents: Mapping[Path, Content]) -> None:
    """Write every file of `contents` (path → content) through temp files: all of them, or none."""
    paths = list(contents)
    with atomic_paths(paths) as temps:
        for tmp, path in zip(temps, paths):
            content = contents[path]
            try:
                if isinstance(content, str):
                    tmp.write_text(content, encoding="utf-8")
                elif isinstance(content, bytes):
                    tmp.write_bytes(content)
                else:
                    content(tmp)
            except OSError as exc:  # a full disk, a quota: named after the output, not its temp file
                raise _output_error(Path(path), exc) from None


def write_atomic(path: str | os.PathLike[str], content: str | bytes) -> None:
    """Write `content` to `path` through a temp file and a rename: never a partial file."""
    write_all_atomic({Path(path): content})


class _Dumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):  # type: ignore[misc]
    """libyaml's emitter where installed (the same text as PyYAML's, ten times faster); no aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any) -> str:
    """Deterministic YAML (insertion order, no aliases) for the files symbolctl writes."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100)
