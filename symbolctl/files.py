"""Reading YAML with line numbers for error messages, and atomic writes (temp file + rename)."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from symbolctl.errors import ConfigError, OutputError

KeyPath = tuple[Any, ...]


@dataclass
class YamlDoc:
    """A parsed YAML document and the line (1-based) where each key path starts."""

    path: Path
    data: Any
    lines: dict[KeyPath, int] | None = field(default_factory=dict)
    text: str | None = field(default=None, repr=False)

    def line(self, key_path: KeyPath) -> int:
        """The line of `key_path`, or of its closest located ancestor."""
        if self.lines is None:  # a fast load: find the lines now that an error needs one
            self.lines = {}
            node = yaml.compose(self.text or "", Loader=_LOADER)
            if node is not None:
                _construct(node, (), self.lines, yaml.constructor.SafeConstructor(), check_duplicates=False)
        while key_path not in self.lines and key_path:
            key_path = key_path[:-1]
        return self.lines.get(key_path, 1)

    def error(self, key_path: KeyPath, message: str) -> ConfigError:
        """A `ConfigError` naming the file, the line and the key."""
        where = format_key_path(key_path)
        prefix = f"{self.path}:{self.line(key_path)}"
        return ConfigError(f"{prefix}: {where}: {message}" if where else f"{prefix}: {message}")


def format_key_path(key_path: KeyPath) -> str:
    out = ""
    for part in key_path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def load_yaml(path: str | os.PathLike[str], strict: bool = True) -> YamlDoc:
    """Parse a YAML file; a syntax error is a `ConfigError` with its line.

    Args:
        strict: also refuse duplicate keys, and record every key's line up front (for files
            people write). False, for the files symbolctl writes, parses with libyaml alone and
            finds lines only when an error needs one (about five times faster).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read: {exc}") from None
    try:
        if not strict:
            return YamlDoc(path=path, data=yaml.load(text, Loader=_LOADER), lines=None, text=text)
        node = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 1
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{path}:{line}: invalid YAML: {problem}") from None
    doc = YamlDoc(path=path, data=None)
    if node is not None:
        doc.data = _construct(node, (), doc.lines, yaml.constructor.SafeConstructor())
    return doc


def load_written(path: str | os.PathLike[str], fmt: str, version: int, what: str) -> YamlDoc:
    """A YAML file symbolctl wrote (fast parse), checked to be `fmt` at `version`."""
    doc = load_yaml(path, strict=False)
    data = doc.data
    if not isinstance(data, dict) or data.get("format") != fmt:
        raise doc.error((), f"not a {what} (expected format: {fmt})")
    if data.get("version") != version:
        raise doc.error(("version",), f"unsupported version {data.get('version')!r} (this symbolctl reads {version})")
    return doc


# libyaml's parser where it is installed (ten times faster on a skill library), marks included.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _construct(node: yaml.Node, key_path: KeyPath, lines: dict[KeyPath, int],
               constructor: yaml.constructor.SafeConstructor, check_duplicates: bool = True) -> Any:
    lines.setdefault(key_path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise ConfigError(f"line {key_node.start_mark.line + 1}: keys must be plain scalars")
            key = constructor.construct_object(key_node, deep=True)
            lines[key_path + (key,)] = key_node.start_mark.line + 1
            if key in out and check_duplicates:
                raise ConfigError(
                    f"line {key_node.start_mark.line + 1}: {format_key_path(key_path + (key,))}: "
                    "duplicate key")
            out[key] = _construct(value_node, key_path + (key,), lines, constructor, check_duplicates)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_construct(item, key_path + (i,), lines, constructor, check_duplicates)
                for i, item in enumerate(node.value)]
    return constructor.construct_object(node, deep=True)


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


def _create_temp(path: Path) -> Path:
    """An empty temporary file beside `path`, created with the user's umask (as `open` would create `path`).

    `tempfile.mkstemp` creates 0600 files, which the rename would publish as 0600 outputs.
    """
    try:
        if path.is_dir():
            raise OutputError(f"{path}: is a directory; give a file path")
        path.parent.mkdir(parents=True, exist_ok=True)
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
    any exception (also `KeyboardInterrupt` or the CLI's SIGTERM) every temp file is removed.
    """
    targets = [Path(p) for p in paths]
    temps: list[Path] = []
    try:
        for target in targets:
            temps.append(_create_temp(target))
        yield temps
        for target in targets:
            if target.is_dir():  # checked for all before the first rename
                raise OutputError(f"{target}: is a directory; give a file path")
        for tmp, target in zip(temps, targets):
            try:
                os.replace(tmp, target)
            except OSError as exc:
                raise _output_error(target, exc) from None
    finally:
        for tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()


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
