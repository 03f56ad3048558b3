"""The house rules of the package layout, checked on the source: imports run one way, no module reads another
module's private names, and the tests go through public names only."""

from __future__ import annotations

import ast
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "symbolctl"
TESTS = Path(__file__).resolve().parent

# The layers, lowest first: a module may import from its own layer and from lower ones only. Shared
# pieces first; the relations config, which the symbols read and which names their partitions; then the
# logs, the other file formats, the pipeline's stages (tune partitions, ground, learn, plan, the simulated
# cell, replay), the commands, and the command line.
LAYERS = [{"errors"}, {"files", "inputs"}, {"geometry"}, {"values"}, {"formats.config", "symbols"}, {"logs"},
          {"formats"}, {"tuning"}, {"grounding"}, {"learning"}, {"planning"}, {"sim"}, {"execution"}, {"commands"},
          {"cli"}]
STAGES = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = ast.parse(path.read_text(), str(path))
    return out


def _stage(module: str) -> str:
    if module == "symbolctl.formats.config" or module.startswith("symbolctl.formats.config."):
        return "formats.config"
    return module.split(".")[1] if module.count(".") >= 1 else module


def _imports(tree: ast.Module) -> list[tuple[str, list[str]]]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("symbolctl"):
            out.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.startswith("symbolctl")]
    return out


def test_no_module_imports_a_private_name_of_another_module() -> None:
    offences = []
    modules = _modules()
    for module, tree in modules.items():
        for source, names in _imports(tree):
            # a package's own underscored modules (its numba kernels) are private helpers of that package
            own_package = module.rpartition(".")[0] == source
            private = [n for n in names if n.startswith("_") and n != "__version__"
                       and not (own_package and f"{source}.{n}" in modules)]
            if private and source != module:
                offences.append(f"{module} imports {', '.join(private)} from {source}")
    assert offences == []


def test_imports_run_one_way_along_the_pipeline() -> None:
    offences = []
    for module, tree in _modules().items():
        if module in ("symbolctl", "symbolctl.__main__"):
            continue
        mine = STAGES[_stage(module)]
        for source, names in _imports(tree):
            targets = [f"{source}.{n}" for n in names] if source == "symbolctl" else [source]
            for target in targets:
                stage = _stage(target)
                if STAGES.get(stage, -1) > mine:
                    offences.append(f"{module} imports {target}")
    assert offences == []


def test_the_documented_python_api_imports_where_the_readme_says() -> None:
    from symbolctl import symbols
    from symbolctl.planning import TaskPlanner
    from symbolctl.planning.waypoints import TaskPlanner as defined
    from symbolctl.symbols import orientation_symbol, position_symbol, relation_symbols, relations

    assert TaskPlanner is defined
    assert (orientation_symbol, position_symbol, relation_symbols) == (
        relations.orientation_symbol, relations.position_symbol, relations.relation_symbols)
    assert symbols.orientation_symbol is relations.orientation_symbol


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _test_modules() -> dict[str, ast.Module]:
    return {str(path.relative_to(TESTS)): ast.parse(path.read_text(), str(path))
            for path in sorted(TESTS.rglob("*.py"))}


def test_no_test_imports_a_private_name_of_symbolctl() -> None:
    """`from symbolctl.x import _y`, `import symbolctl._x`, `from symbolctl._x import y`: a test that needs a seam
    gets a public one."""
    offences = []
    for name, tree in _test_modules().items():
        for source, names in _imports(tree):
            private = [n for n in (*source.split("."), *names) if _private(n)]
            if private:
                offences.append(f"{name}: {source} {', '.join(private)}")
    assert offences == []


# Underscored attributes that are public by convention of a third-party library: ROS 1 genpy messages' (their type
# name, MD5 sum and field types).
THIRD_PARTY_ATTRIBUTES = {"_type", "_md5sum", "_slot_types"}
# `getattr(obj, "_y")`, `setattr(…)`, `monkeypatch.setattr(obj, "_y", …)`, …: the attribute named by a string.
_BY_NAME = {"getattr", "setattr", "delattr", "hasattr"}
_PRIVATE_PATH = re.compile(r"symbolctl(\.\w+)*\._\w*")


def _private_reads(tree: ast.Module) -> list[tuple[int, str]]:
    """The underscored attributes a test reads or patches (a class's own, through `self`, are its business)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in THIRD_PARTY_ATTRIBUTES:
            if not (isinstance(node.value, ast.Name) and node.value.id == "self"):
                out.append((node.lineno, node.attr))
        elif isinstance(node, ast.Call):
            function = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
            strings = [a.value for a in node.args if isinstance(a, ast.Constant) and isinstance(a.value, str)]
            if function in _BY_NAME:
                out += [(node.lineno, s) for s in strings if _private(s) and s not in THIRD_PARTY_ATTRIBUTES]
            # a private module or name by its path, as in `monkeypatch.setitem(sys.modules, "symbolctl.x._y", …)`
            out += [(node.lineno, s) for s in strings if _PRIVATE_PATH.fullmatch(s)]
    return sorted(set(out))


def test_the_check_of_private_reads_finds_each_spelling() -> None:
    tree = ast.parse("planner._spare\nmonkeypatch.setattr(planner, '_directory', f)\ngetattr(x, '_y')\n"
                     "monkeypatch.setitem(sys.modules, 'symbolctl.symbols._kernel', k)\n"
                     "self._own\nmsg._type\nobj.__class__\nmonkeypatch.setattr(x, 'public', f)\n")
    assert _private_reads(tree) == [(1, "_spare"), (2, "_directory"), (3, "_y"), (4, "symbolctl.symbols._kernel")]


def test_no_test_reads_a_private_attribute() -> None:
    offences = [f"{name}:{line}: {attribute}" for name, tree in _test_modules().items()
                for line, attribute in _private_reads(tree)]
    assert offences == []
