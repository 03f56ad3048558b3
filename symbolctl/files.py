"""Reading YAML with line numbers for error messages, and atomic writes (temp file + rename)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from symbolctl.errors import ConfigError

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


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside `path`; rename it onto `path` only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def write_atomic(path: str | os.PathLike[str], content: str | bytes) -> None:
    """Write `content` to `path` through a temp file and a rename: never a partial file."""
    with atomic_path(path) as tmp:
        if isinstance(content, str):
            tmp.write_text(content, encoding="utf-8")
        else:
            tmp.write_bytes(content)


class _Dumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):  # type: ignore[misc]
    """libyaml's emitter where installed (the same text as PyYAML's, ten times faster); no aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any) -> str:
    """Deterministic YAML (insertion order, no aliases) for the files symbolctl writes."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100)
