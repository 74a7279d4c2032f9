"""The package's layers: module-level imports only go up the data flow.

descriptions → model → graphs → kernels → closed_form → analysis → report → cli. Imports inside
functions (lazy, e.g. ``Robot.dynamics()``) are allowed; module-level ones are checked here.
SymPy is imported only by the closed-form layer, so ``import robodyn`` stays light.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "robodyn"

# layer -> robodyn layers its modules must not import at module level
FORBIDDEN = {
    "errors": {"description", "model", "models", "graphs", "kernels", "closed_form", "analysis", "report", "cli"},
    "description": {"graphs", "kernels", "closed_form", "analysis", "report", "cli"},
    "model": {"graphs", "kernels", "closed_form", "analysis", "report", "cli"},
    "models": {"graphs", "kernels", "closed_form", "analysis", "report", "cli"},
    "graphs": {"kernels", "closed_form", "analysis", "report", "cli"},
    "kernels": {"closed_form", "analysis", "report", "cli"},
    "closed_form": {"analysis", "report", "cli"},
    "analysis": {"report", "cli"},
    "report": {"cli"},
}
NO_SYMPY = {"errors", "description", "model", "models", "graphs", "kernels", "analysis", "report"}


def module_level_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in tree.body:  # module level only
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


# modules that belong to another layer than their folder (imported lazily by their package)
LAYER_OVERRIDES = {"models/closed_chains.py": "closed_form"}  # a LagrangianSystem model


def layer_of(path: Path) -> str:
    rel = path.relative_to(SRC)
    if rel.as_posix() in LAYER_OVERRIDES:
        return LAYER_OVERRIDES[rel.as_posix()]
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


FILES = sorted(p for p in SRC.rglob("*.py") if layer_of(p) in FORBIDDEN)


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(SRC)) for p in FILES])
def test_module_level_imports_follow_the_layers(path):
    layer = layer_of(path)
    for name in module_level_imports(path):
        parts = name.split(".")
        if parts[0] == "robodyn" and len(parts) > 1:
            assert parts[1] not in FORBIDDEN[layer], f"{path.relative_to(SRC)} imports {name}"
        if layer in NO_SYMPY:
            assert parts[0] != "sympy", f"{path.relative_to(SRC)} imports SymPy at module level"
