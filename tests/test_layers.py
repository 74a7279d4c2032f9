"""The package's layers: every import goes up the data flow, function-level imports included.

errors → description → model → extensions → models → graphs → kernels → closed_form → catalog →
analysis → uses → report → plots → cli. A module may import its own layer and the layers before
it, never a later one; there are no exemptions. Two placements are by file, not by folder:

* ``models/closed_chains.py`` builds ``LagrangianSystem`` models (SymPy): closed_form layer;
* the catalog of built-in models (``models/__init__.py``, which lists rigid robots and closed
  chains alike) and ``rd.load`` (``models/_load.py``, which resolves its names) sit above
  closed_form, because they reach both; the rigid built-ins (textbook, PUMA 560, Stanford arm)
  stay low, beside the model they build.

SymPy is imported at module level only by the closed-form layer, so ``import robodyn`` (and
``robodyn show``) stay light.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "robodyn"

ORDER = ("errors", "description", "model", "extensions", "models", "graphs", "kernels", "closed_form",
         "catalog", "analysis", "uses", "report", "plots", "cli")
# files whose layer is not their folder's (see the module docstring)
FILE_LAYERS = {"models/closed_chains.py": "closed_form", "models/__init__.py": "catalog",
               "models/_load.py": "catalog"}
NO_SYMPY = set(ORDER) - {"closed_form"}


def layer_of_file(rel: str) -> str:
    if rel in FILE_LAYERS:
        return FILE_LAYERS[rel]
    parts = rel.split("/")
    return parts[0] if len(parts) > 1 else parts[0].removesuffix(".py")


def layer_of_module(module: str) -> str | None:
    """The layer of ``robodyn.<...>`` (None for the top-level package itself)."""
    parts = module.split(".")[1:]
    if not parts:
        return None
    for rel in ("/".join(parts) + ".py", "/".join(parts) + "/__init__.py"):
        if rel in FILE_LAYERS:
            return FILE_LAYERS[rel]
    return layer_of_file("/".join(parts) + (".py" if len(parts) == 1 else ""))


def imports(path: Path) -> list[tuple[int, str, bool]]:
    """Every ``(line, module, at module level)`` that a file imports, function bodies included."""
    tree = ast.parse(path.read_text())
    top = {id(node) for node in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module, id(node) in top))
            if node.module == "robodyn":  # from robodyn import models
                out += [(node.lineno, f"robodyn.{a.name}", id(node) in top) for a in node.names]
    return out


FILES = sorted(p for p in SRC.rglob("*.py") if p.relative_to(SRC).as_posix() != "__init__.py")


def test_every_package_file_has_a_layer():
    for p in SRC.rglob("*.py"):
        rel = p.relative_to(SRC).as_posix()
        assert rel == "__init__.py" or layer_of_file(rel) in ORDER, f"{rel}: no layer (add it to ORDER)"


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(SRC)) for p in FILES])
def test_imports_follow_the_layers(path):
    rel = path.relative_to(SRC).as_posix()
    layer = layer_of_file(rel)
    for line, module, at_top in imports(path):
        if module.startswith("robodyn."):
            target = layer_of_module(module)
            if target in ORDER:
                assert ORDER.index(target) <= ORDER.index(layer), (
                    f"{rel}:{line} ({layer}) imports {module} ({target}), a later layer")
        if layer in NO_SYMPY and at_top:
            assert module.split(".")[0] != "sympy", f"{rel}:{line} imports SymPy at module level"


def test_the_checker_sees_function_level_imports(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import os\n\ndef f():\n    from robodyn.kernels.dynamics import dynamics\n")
    assert (4, "robodyn.kernels.dynamics", False) in imports(p)
    assert layer_of_module("robodyn.kernels.dynamics") == "kernels"
    assert layer_of_module("robodyn.models.closed_chains") == "closed_form"
    assert layer_of_module("robodyn.models") == "catalog"
