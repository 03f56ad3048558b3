"""Reading inputs: the caps on a file's size, and YAML parsed with the line of each key for error messages
(`YamlDoc.error`), the files symbolctl wrote kept parsed in a cache."""

from __future__ import annotations

import contextlib
import hashlib
import marshal
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from symbolctl.errors import ConfigError, one_line

KeyPath = tuple[Any, ...]


# Caps on what a small YAML text can make the readers do (documented in the README). Aliases may
# add at most MAX_ALIAS_NODES nodes (a "billion laughs" file expands to 10^9 from a few lines), and
# collections nest at most MAX_DEPTH deep (symbolctl's files nest less than 10).
MAX_ALIAS_NODES = 100_000
MAX_DEPTH = 100
# A YAML input is at most 10 MB (checked before it is read): the machine-tending skill library is 40 kB, and
# issue 24's script of 10^6 steps (13 MB) took 1.7 GB and a minute to record. URDFs share the cap.
MAX_FILE_BYTES = 10_000_000
# ...and at most 300,000 values (nodes): read with their lines, 100,000 take 63 MB, and 10 MB of `[0,0,…]` is
# 4.9 million of them (2.4 GB and 141 s). A script of 10^5 bare steps is 100,000; the machine-tending library 4,504.
MAX_NODES = 300_000
# An error message echoes values from the file: longer ones are cut (a name of a megabyte is not read).
MAX_MESSAGE_CHARS = 400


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
            lines: dict[KeyPath, int] = {}
            node = _compose(self.path, self.text or "")
            if node is not None:
                _construct(self.path, node, (), lines, yaml.constructor.SafeConstructor(), check_duplicates=False)
            self.lines = lines
        while key_path not in self.lines and key_path:
            key_path = key_path[:-1]
        return self.lines.get(key_path, 1)

    def error(self, key_path: KeyPath, message: str) -> ConfigError:
        """A `ConfigError` naming the file, the line and the key (one line, cut to a sane length)."""
        where = format_key_path(key_path)
        prefix = f"{self.path}:{self.line(key_path)}"
        return _error(f"{prefix}: {where}: {message}" if where else f"{prefix}: {message}")


def _error(message: str) -> ConfigError:
    return ConfigError(one_line(message, MAX_MESSAGE_CHARS))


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
        check_size(path)
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise _error(f"{path}: no such file") from None
    except UnicodeDecodeError as exc:
        raise _error(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise _error(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not strict:
        cached = cached_path(text)
        data = read_cached(cached)
        if data is NOT_CACHED:
            # symbolctl writes no anchors; only a file with one ("&") can expand, so only then is it measured.
            if "&" in text:
                _compose(path, text)
            else:
                _check_nodes(path, text)
            try:
                data = yaml.load(text, Loader=_LOADER)
            except yaml.YAMLError as exc:
                raise _yaml_error(path, text, exc) from None
            except _CONSTRUCTOR_ERRORS as exc:
                raise _error(f"{path}: invalid YAML value: {exc}") from None
            _write_parsed(cached, data)
        return YamlDoc(path=path, data=data, lines=None, text=text)
    node = _compose(path, text)
    doc = YamlDoc(path=path, data=None)
    if node is not None:
        doc.data = _construct(path, node, (), doc.lines, yaml.constructor.SafeConstructor())
    return doc


def check_size(path: Path, limit: int = MAX_FILE_BYTES) -> None:
    """Refuse a file over `limit` bytes before reading it (`OSError` as `stat` raises it)."""
    size = path.stat().st_size
    if size > limit:
        raise _error(f"{path}:1: {size:,} bytes, more than the {limit:,} bytes an input may have")


# Parsed files symbolctl wrote, by the hash of their text: PyYAML builds a skill library's values in Python
# (25 ms of a 200 ms `plan` process for the machine-tending library), marshal reads them back in 0.3 ms.
# Like Python's byte-code cache: keyed by content, written atomically, skipped when it cannot be read or written.
NOT_CACHED = object()  # what `read_cached` returns for a file not in the cache


def cached_path(text: str) -> Path:
    """Where the parsed values of a written file of this text are cached (`$XDG_CACHE_HOME/symbolctl/yaml`)."""
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root, "symbolctl", "yaml", f"{hashlib.sha256(text.encode()).hexdigest()[:40]}.marshal")


def read_cached(cached: Path) -> Any:
    """The values cached at `cached`, or `NOT_CACHED` when there are none (or they cannot be read)."""
    try:
        return marshal.loads(cached.read_bytes())
    except (OSError, EOFError, ValueError, TypeError):
        return NOT_CACHED


def _write_parsed(cached: Path, data: Any) -> None:
    tmp = cached.with_name(f".{cached.name}.{secrets.token_hex(4)}.tmp")
    try:
        blob = marshal.dumps(data)  # ValueError for a value marshal cannot hold (a YAML timestamp): not cached
        cached.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(blob)
        os.replace(tmp, cached)
    except (OSError, ValueError):
        with contextlib.suppress(OSError):
            tmp.unlink()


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
# What PyYAML's constructors raise besides YAMLError on a bad tagged scalar (`!!float x`, `!!timestamp x`).
_CONSTRUCTOR_ERRORS = (ValueError, TypeError, AttributeError, OverflowError)


def _yaml_error(path: Path, text: str, exc: yaml.YAMLError) -> ConfigError:
    """One line naming the file and line of a YAML syntax error."""
    if isinstance(exc, yaml.reader.ReaderError):  # a character YAML refuses, e.g. NUL
        line = text.count("\n", 0, exc.position) + 1
        character = exc.character if isinstance(exc.character, str) else chr(exc.character)
        return _error(f"{path}:{line}: invalid YAML: character U+{ord(character):04X} is not allowed in YAML")
    mark = getattr(exc, "problem_mark", None)
    line = mark.line + 1 if mark is not None else 1
    problem = getattr(exc, "problem", None) or str(exc)
    return _error(f"{path}:{line}: invalid YAML: {problem}")


def _check_nodes(path: Path, text: str) -> None:
    """Refuse a text of more than MAX_NODES values, counted on the parser's events (no nodes are built)."""
    if len(text) <= MAX_NODES:  # every value takes a character or more
        return
    count = 0
    try:
        for event in yaml.parse(text, Loader=_LOADER):
            if isinstance(event, (yaml.ScalarEvent, yaml.CollectionStartEvent, yaml.AliasEvent)):
                count += 1
                if count > MAX_NODES:
                    raise _error(f"{path}:{event.start_mark.line + 1}: more than {MAX_NODES:,} values in the file "
                                 "(the limit)")
    except yaml.YAMLError as exc:
        raise _yaml_error(path, text, exc) from None


def _compose(path: Path, text: str) -> yaml.Node | None:
    """The node graph of `text`, checked against the caps on values, aliases and nesting."""
    _check_nodes(path, text)
    try:
        node = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError as exc:
        raise _yaml_error(path, text, exc) from None
    if node is not None:
        if "&" in text:
            _check_size(path, node)
        else:  # no anchor, so no alias: only the nesting can be too deep (a walk 3x cheaper than `_check_size`'s)
            _check_depth(path, node)
    return node


def _check_depth(path: Path, root: yaml.Node) -> None:
    stack = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise _error(f"{path}:{node.start_mark.line + 1}: nested more than {MAX_DEPTH} levels deep")
        if isinstance(node, yaml.MappingNode):
            stack.extend((n, depth + 1) for pair in node.value for n in pair)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((n, depth + 1) for n in node.value)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _check_size(path: Path, root: yaml.Node) -> None:
    """Refuse recursive aliases, nesting deeper than MAX_DEPTH, and aliases adding over MAX_ALIAS_NODES nodes.

    Walks each distinct node once (aliases share nodes), without recursion, counting the nodes of
    the tree the aliases expand to: its size minus the distinct nodes is what the aliases add.
    """
    expanded: dict[int, int] = {}  # id(node) → its expanded size, once its subtree is done
    depth: dict[int, int] = {}
    open_nodes: set[int] = set()  # the current path from the root: an alias to one of them is a cycle
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            kids = _children(node)
            open_nodes.discard(key)
            depth[key] = 1 + max((depth[id(k)] for k in kids), default=0)
            expanded[key] = 1 + sum(expanded[id(k)] for k in kids)
            line = node.start_mark.line + 1
            if depth[key] > MAX_DEPTH:
                raise _error(f"{path}:{line}: nested more than {MAX_DEPTH} levels deep")
            # Distinct nodes so far bound the subtree's: a cheap early exit for a bomb.
            if expanded[key] - len(expanded) > MAX_ALIAS_NODES:
                raise _error(f"{path}:{line}: aliases expand to more than {MAX_ALIAS_NODES:,} nodes "
                             "(an alias bomb?): write the values out")
            continue
        if key in expanded:
            continue
        if key in open_nodes:
            raise _error(f"{path}:{node.start_mark.line + 1}: a recursive alias (a value that contains itself)")
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend((kid, False) for kid in _children(node) if id(kid) not in expanded)


def _construct(path: Path, node: yaml.Node, key_path: KeyPath, lines: dict[KeyPath, int],
               constructor: yaml.constructor.SafeConstructor, check_duplicates: bool = True) -> Any:
    """The value of a checked node graph (`_compose`), recording each key path's line in `lines`."""
    lines.setdefault(key_path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise _error(f"{path}:{line}: merge keys (<<) are not supported: write the keys out")
            if not isinstance(key_node, yaml.ScalarNode):
                raise _error(f"{path}:{line}: {format_key_path(key_path) or 'a mapping'}: "
                             "keys must be plain scalars, not a list or mapping")
            key = _scalar(path, key_node, constructor)
            lines[key_path + (key,)] = line
            if key in out and check_duplicates:
                raise _error(f"{path}:{line}: {format_key_path(key_path + (key,))}: duplicate key")
            out[key] = _construct(path, value_node, key_path + (key,), lines, constructor, check_duplicates)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_construct(path, item, key_path + (i,), lines, constructor, check_duplicates)
                for i, item in enumerate(node.value)]
    return _scalar(path, node, constructor)


def _scalar(path: Path, node: yaml.Node, constructor: yaml.constructor.SafeConstructor) -> Any:
    try:
        return constructor.construct_object(node, deep=True)
    except (yaml.YAMLError, *_CONSTRUCTOR_ERRORS) as exc:
        problem = getattr(exc, "problem", None) or f"not a valid !!{node.tag.rsplit(':', 1)[-1]}"
        raise _error(f"{path}:{node.start_mark.line + 1}: invalid YAML value {node.value!r}: {problem}") from None
