"""robodyn analyze MODEL (the bounds on CasADi's evaluator: the output is checked, not the compiler)."""

from __future__ import annotations

import pytest

from robodyn.cli.main import main


@pytest.fixture(autouse=True)
def _evaluator(monkeypatch):
    monkeypatch.setenv("ROBODYN_BACKEND", "casadi")


def test_cli_refuses_bad_samples(capsys):
    from robodyn.cli.main import main

    for v in ("0", "-5"):
        with pytest.raises(SystemExit) as exc:
            main(["analyze", "planar_2r", "--samples", v])
        assert exc.value.code == 2
        assert f"argument --samples: must be at least 1, got {v}" in capsys.readouterr().err


def test_analyze_structure_conditions_properties_bounds(capsys):
    assert main(["analyze", "planar_2r", "--samples", "200", "--conditions"]) == 0
    out = capsys.readouterr().out
    assert "m11(q2)" in out and "k0 =" in out and "k6 =" in out and "skew-symmetric" in out
    assert main(["analyze", "parallelogram", "--samples", "100", "--no-properties", "--conditions"]) == 0
    out = capsys.readouterr().out
    assert "always holds" in out


def test_analyze_errors_are_one_line(capsys):
    assert main(["analyze", "pendulum", "--seed", "-1", "--no-properties"]) == 1
    assert capsys.readouterr().err == "ArgumentError: bounds: seed must be a non-negative integer, got -1\n"
    assert main(["analyze", "parallelogram", "--tip", "t"]) == 1
    assert capsys.readouterr().err == "DescriptionError: --tip applies to URDF files only, not to 'parallelogram'\n"


def test_analyze_json_gives_the_structure_and_the_bounds(capsys):
    import json

    assert main(["analyze", "planar_2r", "--json", "--samples", "100"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["M"][1][1] == "m22" and data["M_diagonal"] is False
    assert 0 < data["bounds"]["k0"] < data["bounds"]["k1"]
    assert main(["analyze", "parallelogram", "--json", "--no-bounds"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "bounds" not in data and data["n"] == 2
