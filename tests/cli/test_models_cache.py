"""robodyn models, robodyn cache, and the example-robot-data arms by name."""

from __future__ import annotations

import json

import pytest

import robodyn as rd
from robodyn.cli.main import main
from robodyn.kernels import cache


def test_models_lists_every_built_in_and_the_example_arms(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in out if line and not line.startswith("(")]
    assert names[: len(rd.models.available())] == list(rd.models.available())
    assert "panda" in names and "ur5" in names
    assert any(line.startswith("parallelogram") and "LagrangianSystem (closed chain in minimal coordinates)" in line
               for line in out)
    assert main(["models", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"name", "kind", "about"} <= set(rows[0])


def test_example_robots_load_by_name():
    try:
        rd.models.example_robot_data_folder()
    except rd.DescriptionError:
        pytest.skip("example-robot-data is not installed")
    panda = rd.load("panda")
    assert panda.n == 7 and panda.locked  # the fingers
    assert rd.models.example_robot("ur5", tip="forearm_link").n == 3
    with pytest.raises(rd.DescriptionError, match="unknown example robot 'nao'"):
        rd.models.example_robot("nao")
    with pytest.raises(rd.DescriptionError, match="from example-robot-data: panda"):
        rd.load("nao")


def test_cache_info_and_clear(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    folder = tmp_path / "kernels"
    folder.mkdir()
    for k in ("a", "b"):
        (folder / f"rd_gravity_{k * 32}.so").write_bytes(b"x" * 100)
        (folder / f"rd_gravity_{k * 32}.json").write_text("{}")
    (folder / "notes.txt").write_text("keep me")
    i = cache.info()
    assert i.libraries == 2 and i.by_kernel == {"rd_gravity": 2} and i.bytes == 2 * 102
    assert main(["cache", "info", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["libraries"] == 2
    assert main(["cache", "clear", "--older-than", "1"]) == 0  # just used: kept
    assert "removed 0" in capsys.readouterr().out
    assert main(["cache", "clear"]) == 0
    assert "removed 2" in capsys.readouterr().out
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt"]
    assert main(["cache", "info"]) == 0
    assert "empty" in capsys.readouterr().out


def test_bench_times_the_kernels(capsys):
    assert main(["bench", "pendulum", "--batch", "100", "--repeats", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["kernel"] for r in data["rows"]][:3] == ["inverse_dynamics", "mass_matrix", "forward_dynamics"]
    assert all(r["single_call_s"] > 0 for r in data["rows"])
    with pytest.raises(SystemExit):
        main(["bench", "pendulum", "--batch", "0"])
    assert "must be at least 1" in capsys.readouterr().err


def test_show_json_gives_the_models_data(capsys):
    assert main(["show", "puma560", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n"] == 6 and len(data["joints"]) == 6 and data["joints"][0]["type"] == "R"
    robot = rd.models.puma560()
    assert data["joints"][1]["mass"] == pytest.approx(robot.bodies[1].mass)
    assert main(["show", "flexible_joint", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "elastic" and len(data["stiffness"]) == 1


def test_bench_refuses_a_batch_beyond_the_memory(capsys):
    assert main(["bench", "planar_2r", "--batch", str(10**12)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("ArgumentError: bench: --batch 1000000000000: the samples and results take ") and "use at most" in err
