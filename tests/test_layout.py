"""The house rules of the package layout, checked on the source: imports run one way, and no module
reads another module's private names."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "symbolctl"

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
