"""robodyn simulate: text, JSON and files; the elastic models start at their static equilibrium."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robodyn.cli.main import main


def test_simulate_free_motion_conserves_energy(capsys):
    assert main(["simulate", "planar_2r", "--q0", "pi/6,0", "--t-final", "2"]) == 0
    out = capsys.readouterr().out
    assert "2000 steps" in out and "compiled loop" in out
    assert main(["simulate", "planar_2r", "--q0", "pi/6,0", "--t-final", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["energy_drift_relative"] < 1e-8


def test_simulate_pd_gravity_reaches_the_set_point_and_writes_files(capsys, tmp_path):
    assert main(["simulate", "planar_2r", "--controller", "pd-gravity", "--to", "0.5,-0.5", "--kp", "100",
                 "--kd", "20", "--t-final", "4", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["q_final"], [0.5, -0.5], atol=1e-4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["simulation.csv", "simulation.npz", "simulation.png"]
    assert np.load(tmp_path / "simulation.npz")["q"].shape == (4001, 2)


def test_an_elastic_model_starts_at_rest_when_given_link_positions(capsys):
    assert main(["simulate", "flexible_joint", "--q0", "0.3", "--t-final", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["q_final"], data["q0"], atol=1e-9)  # at rest: stays


def test_simulate_errors_are_one_line(capsys):
    assert main(["simulate", "planar_2r", "--t-final", "0.0015"]) == 1
    assert "whole multiple of --dt" in capsys.readouterr().err
    assert main(["simulate", "planar_2r", "--q0", "1,2,3"]) == 1
    assert "--q0: expected 2 values" in capsys.readouterr().err
    assert main(["simulate", "flexible_joint", "--controller", "pd"]) == 1
    assert "one input per coordinate" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["simulate", "planar_2r", "--dt", "0"])
    assert "must be > 0" in capsys.readouterr().err


def test_linearize_the_pendulum_hanging_and_upright(capsys, tmp_path):
    assert main(["linearize", "pendulum", "--q=-pi/2", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stability"] == "marginally stable" and data["controllable"] is True
    A = np.array(data["A"])
    assert A[0, 1] == 1.0 and A[1, 0] < 0.0
    assert (tmp_path / "A.csv").exists() and (tmp_path / "linearization.npz").exists()
    assert main(["linearize", "pendulum", "--q=pi/2"]) == 0
    assert "unstable" in capsys.readouterr().out
    assert main(["linearize", "planar_2r", "--q", "0.3,0.2", "--u", "0,0"]) == 1
    assert "u_e does not hold q_e at rest" in capsys.readouterr().err
    assert main(["linearize", "planar_2r", "--find", "--q=-1.4,0.1"]) == 1
    assert "--find needs the input --u" in capsys.readouterr().err
