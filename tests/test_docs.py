"""The README and docs/ stay true: every command they show runs, every file they name exists, every link resolves.

What is checked, in README.md and every docs/*.md:
- every `symbolctl ...` command in a code block or an inline code span names a real command path
  (`symbolctl sim record`), each of its options is one that command has, and `<path> --help` exits 0
  (run in process, as the `cli` fixture does);
- every repo-relative path (`demos/kitting/cell.yaml`, `configs/*.yaml`, `bench/bench_ik.py`) and every
  package-relative one (`sim/physics.py`, meaning `symbolctl/sim/physics.py`) exists, a `file.py::name`
  names a function or class in that file, a `symbolctl.x.y` name imports, a `make X` is a Makefile target;
- every relative markdown link resolves to a file and, with `#anchor`, to a heading of that file (GitHub's
  anchors);
- the README stays at most 250 lines (the rest belongs in docs/).
"""

from __future__ import annotations

import importlib
import re
import shlex
from pathlib import Path
from typing import Any

import pytest
import typer

from symbolctl.cli import app

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
README_MAX_LINES = 250

# A path is checked when its first segment is one of the repo's own folders or a subpackage of symbolctl;
# anything else in code (`out/demos`, `tf2/src/buffer_core.cpp`, `/demo/events`) is not a repo path.
REPO_DIRS = {"bench", "configs", "demos", "docs", "domains", "symbolctl", "tests", ".ci"}
PACKAGE_DIRS = {p.name for p in (ROOT / "symbolctl").iterdir() if p.is_dir() and not p.name.startswith("__")}
FENCE = re.compile(r"^\s*(```|~~~)")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
SPAN = re.compile(r"(`+)(.+?)\1")
FILE_SUFFIXES = {"py", "yaml", "yml", "json", "jsonl", "md", "pddl", "xml", "png", "dot", "mcap", "toml", "lock",
                 "txt", "cpp"}
PLACEHOLDER = re.compile(r"[<>{}…$~]")


def split_markdown(text: str) -> tuple[list[str], list[str]]:
    """(code blocks, prose lines): each fenced block as one string; the lines outside any block."""
    blocks: list[str] = []
    prose: list[str] = []
    current: list[str] | None = None
    for line in text.splitlines():
        if FENCE.match(line):
            if current is None:
                current = []
            else:
                blocks.append("\n".join(current))
                current = None
        elif current is not None:
            current.append(line)
        else:
            prose.append(line)
    assert current is None, "an unclosed code block"
    return blocks, prose


def inline_code(prose: list[str]) -> list[str]:
    return [m.group(2).strip() for line in prose for m in SPAN.finditer(line)]


def code_of(text: str) -> list[str]:
    """Every piece of code on a page: its blocks, and its inline code spans."""
    blocks, prose = split_markdown(text)
    return blocks + inline_code(prose)


def shown_commands(text: str) -> list[list[str]]:
    """The `symbolctl` command lines of a page, as words (comments and `$ ` prompts dropped)."""
    blocks, prose = split_markdown(text)
    lines = [line for block in blocks for line in block.replace("\\\n", " ").splitlines()]
    lines += [span for span in inline_code(prose) if span.startswith("symbolctl ")]
    commands = []
    for line in lines:
        line = line.strip().removeprefix("$ ")
        if line.startswith("symbolctl ") or line == "symbolctl":
            commands.append(shlex.split(line, comments=True)[1:])
    return commands


def command_path(words: list[str]) -> tuple[list[str], Any, list[str]]:
    """The subcommand path the words name (`["sim", "record"]`), its command, and the options used it lacks.
    Options before the first subcommand are the root's (`--debug`); those after, the subcommand's."""
    command = typer.main.get_command(app)  # typer's public way to the command tree (groups have `.commands`)
    path: list[str] = []
    used: list[tuple[Any, str]] = []
    for word in words:
        if word.startswith("-") and len(word) > 1 and not re.match(r"-\d", word):
            used.append((command, word.split("=", 1)[0]))
        elif getattr(command, "commands", None) is not None:
            sub = command.commands.get(word)
            assert sub is not None, f"`symbolctl {' '.join(words)}`: no command {' '.join([*path, word])!r}"
            command, path = sub, [*path, word]
    unknown = [option for owner, option in used
               if option not in {"-h", "--help"} | {o for p in owner.params for o in (*p.opts, *p.secondary_opts)}]
    return path, command, unknown


def repo_paths(code: str) -> list[str]:
    """The repo-relative and package-relative paths a piece of code names (placeholders skipped)."""
    found = []
    for token in re.split(r"[\s,;()\[\]\"'=|]+", code):
        token = token.rstrip(".:").removeprefix("./")
        if not token or PLACEHOLDER.search(token) or token.startswith(("/", "-", "http")):
            continue
        first = token.split("/", 1)[0]
        if "/" in token and (first in REPO_DIRS or first in PACKAGE_DIRS):
            found.append(token)
        elif "/" not in token and re.fullmatch(r"\w+\.py(::\w+)?", token):
            found.append(token)
    return found


def missing_path(token: str) -> str | None:
    """Why `token` does not name a file of the repo, or None when it does."""
    path, _, name = token.partition("::")
    first = path.split("/", 1)[0]
    if "/" not in path:  # a bare module name: somewhere in the package, the demos, the benches or the tests
        matches = [p for d in ("symbolctl", "demos", "bench", "tests") for p in (ROOT / d).rglob(path)]
    else:
        base = ROOT if first in REPO_DIRS else ROOT / "symbolctl"
        matches = sorted(base.glob(path.rstrip("/"))) if "*" in path else [base / path.rstrip("/")]
    matches = [m for m in matches if m.exists()]
    if not matches:
        return f"{token}: no such file"
    if name and not any(re.search(rf"^\s*(def|class) {re.escape(name)}\b", m.read_text(), re.M)
                        for m in matches if m.is_file()):
        return f"{token}: {path} defines no {name}"
    return None


def dotted_names(code: str) -> list[str]:
    """`symbolctl.x.y` names, and package-relative ones (`sim.ik.MinkArmIk`), as full names; file names
    (`sim.py`) are not names."""
    names = []
    for match in re.finditer(r"(?<![\w./])(\w+)((?:\.\w+)+)", code):
        first, rest = match.groups()
        if rest.rsplit(".", 1)[1] in FILE_SUFFIXES:
            continue
        if first == "symbolctl":
            names.append(first + rest)
        elif first in PACKAGE_DIRS:
            names.append(f"symbolctl.{first}{rest}")
    return names


def missing_name(dotted: str) -> str | None:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            if not hasattr(obj, attribute):
                return f"{dotted}: {'.'.join(parts[:cut])} has no {attribute}"
            obj = getattr(obj, attribute)
        return None
    return f"{dotted}: not importable"


def make_targets() -> set[str]:
    return set(re.findall(r"^([\w.-]+):", (ROOT / "Makefile").read_text(), re.M))


def anchors(text: str) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation but `-` and `_` dropped, spaces to
    hyphens, a repeated one suffixed -1, -2, ..."""
    _, prose = split_markdown(text)
    seen: dict[str, int] = {}
    result = set()
    for line in prose:
        heading = re.match(r"#{1,6} (.+)", line)
        if heading:
            slug = re.sub(r"[^\w\- ]", "", heading.group(1).strip().lower()).replace(" ", "-")
            count = seen.get(slug, 0)
            seen[slug] = count + 1
            result.add(slug if count == 0 else f"{slug}-{count}")
    return result


def broken_links(page: Path, text: str) -> list[str]:
    _, prose = split_markdown(text)
    problems = []
    for line in prose:
        for target in LINK.findall(SPAN.sub("", line)):
            if re.match(r"[a-z]+:", target):  # https:, mailto:
                continue
            file, _, anchor = target.partition("#")
            linked = (page.parent / file).resolve() if file else page
            if not linked.exists():
                problems.append(f"{page.name}: ({target}): no file {file}")
            elif anchor and linked.suffix == ".md" and anchor not in anchors(linked.read_text()):
                problems.append(f"{page.name}: ({target}): no heading #{anchor} in {linked.name}")
    return problems


def page_texts() -> dict[Path, str]:
    return {page: page.read_text(encoding="utf-8") for page in PAGES}


def test_the_docs_pages_exist_and_the_readme_links_each() -> None:
    assert len(PAGES) > 1
    readme = (ROOT / "README.md").read_text()
    unlinked = [p.name for p in PAGES[1:] if f"(docs/{p.name}" not in readme]
    assert not unlinked, f"docs pages the README does not link: {unlinked}"


def test_the_readme_reads_in_ten_minutes() -> None:
    lines = len((ROOT / "README.md").read_text().splitlines())
    assert lines <= README_MAX_LINES, f"README.md: {lines} lines (at most {README_MAX_LINES}: move the rest to docs/)"


def test_every_command_shown_exists_with_its_options_and_its_help_runs(cli) -> None:
    paths: dict[tuple[str, ...], str] = {}
    problems = []
    for page, text in page_texts().items():
        for words in shown_commands(text):
            path, _, unknown = command_path(words)
            paths.setdefault(tuple(path), f"{page.name}: symbolctl {' '.join(words)}")
            problems += [f"{page.name}: `symbolctl {' '.join(words)}`: {path} has no option {o}" for o in unknown]
    assert not problems, "\n".join(problems)
    # The worked example's six commands, and both `sim` subcommands, are among them.
    for expected in (("evaluate-partition",), ("sim", "record"), ("ground",), ("learn-skill",), ("plan",),
                     ("replay",), ("sim", "check")):
        assert expected in paths, f"no `symbolctl {' '.join(expected)}` shown"
    for path, where in paths.items():
        code, out, err = cli([*path, "--help"])
        assert code == 0, f"{where}: `symbolctl {' '.join(path)} --help` exit {code}: {err}"
        assert "Usage:" in out


def test_every_file_shown_exists() -> None:
    problems, checked = [], 0
    for page, text in page_texts().items():
        for code in code_of(text):
            for token in repo_paths(code):
                checked += 1
                why = missing_path(token)
                if why:
                    problems.append(f"{page.name}: {why}")
    assert not problems, "\n".join(problems)
    assert checked > 50


def test_every_python_name_and_make_target_shown_exists() -> None:
    targets = make_targets()
    problems, names = [], 0
    for page, text in page_texts().items():
        for code in code_of(text):
            for dotted in dotted_names(code):
                names += 1
                why = missing_name(dotted)
                if why:
                    problems.append(f"{page.name}: {why}")
            for name in re.findall(r"(?:^|&&|;)\s*(?:time\s+)?make ([\w-]+)", code, re.M):
                if name not in targets:
                    problems.append(f"{page.name}: make {name}: no such target")
    assert not problems, "\n".join(problems)
    assert names > 0


def test_every_link_resolves() -> None:
    problems = [p for page, text in page_texts().items() for p in broken_links(page, text)]
    assert not problems, "\n".join(problems)


# The checkers themselves: each finds what it is there to find.

def test_the_checkers_flag_a_missing_file_option_command_anchor_and_name(tmp_path) -> None:
    assert missing_path("demos/kitting/cell.yaml") is None
    assert missing_path("configs/*.yaml") is None and missing_path("sim/physics.py") is None
    assert missing_path("demos/kitting/nothing.yaml") == "demos/kitting/nothing.yaml: no such file"
    assert "defines no" in missing_path("tests/test_docs.py::test_nothing_of_that_name")
    assert repo_paths("symbolctl ground out/run.mcap -c demos/kitting/kitting.yaml /demo/events domains/<task>/") \
        == ["demos/kitting/kitting.yaml"]
    assert command_path(["sim", "record", "a.yaml", "--cell", "c.yaml"])[0] == ["sim", "record"]
    assert command_path(["plan", "s.yaml", "--no-such-option", "1"])[2] == ["--no-such-option"]
    assert command_path(["--debug", "plan", "s.yaml"])[2] == []
    with pytest.raises(AssertionError, match="no command"):
        command_path(["sim", "nonesuch"])
    assert dotted_names("sim.py sim.ik.MinkArmIk") == ["symbolctl.sim.ik.MinkArmIk"]
    assert missing_name("symbolctl.planning.TaskPlanner") is None
    assert missing_name("symbolctl.planning.NoSuchPlanner") is not None
    page = tmp_path / "page.md"
    page.write_text("# A `code` heading: here\n\n[ok](#a-code-heading-here) [bad](#nowhere) [gone](missing.md)\n")
    assert broken_links(page, page.read_text()) == [
        "page.md: (#nowhere): no heading #nowhere in page.md", "page.md: (missing.md): no file missing.md"]
