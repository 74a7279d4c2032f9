"""The kernel cache key hashes every module that builds graphs, and every option that changes them."""

from __future__ import annotations

from pathlib import Path

import robodyn
import robodyn as rd
from robodyn.kernels import build

PKG = Path(robodyn.__file__).resolve().parent


def test_code_sources_cover_every_graph_building_module():
    sources = set(build.code_sources())
    for folder in ("graphs", "extensions", "model"):
        files = set((PKG / folder).rglob("*.py"))
        assert files and files <= sources, folder
    assert {PKG / "graphs" / "registry.py", PKG / "kernels" / "build.py", PKG / "model" / "robot.py"} <= sources
    assert not any("closed_form" in p.parts for p in sources)  # closed forms hash theirs in their fingerprint


def test_a_change_of_the_sources_changes_every_library_name(monkeypatch):
    before = build.library_name("rd_gravity", "f" * 64)
    monkeypatch.setattr(build, "code_version", lambda: "0" * 64)
    assert build.library_name("rd_gravity", "f" * 64) != before


def test_smoothing_has_its_own_fingerprint():
    robot = rd.models.planar_2r().with_friction(coulomb=1.0)
    exact = rd.dynamics(robot, backend="casadi")
    assert exact.fingerprint == robot.fingerprint()
    a = rd.dynamics(robot, backend="casadi", smoothing=1e-3)
    b = rd.dynamics(robot, backend="casadi", smoothing=2e-3)
    assert len({exact.fingerprint, a.fingerprint, b.fingerprint}) == 3
    assert rd.dynamics(robot, backend="casadi", smoothing=1e-3) is a and a is not exact
