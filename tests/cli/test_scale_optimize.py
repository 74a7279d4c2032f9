"""robodyn scale and robodyn optimize: numbers, JSON, files, and one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robodyn.cli.main import main


def test_scale_on_the_lecture_example(capsys, tmp_path):
    assert main(["scale", "planar_2r", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "joint 1 (joint1) beyond its limit" in out
    assert "scaled by k = 2 (T = 1 s)" in out and "within the limits" in out
    assert "smallest k = 1.92994" in out and "time-optimal motion along the same path" in out
    assert (tmp_path / "scale_torques.png").read_bytes()[:4] == b"\x89PNG"
    data = np.load(tmp_path / "scale.npz")
    assert data["tau"].shape == (501, 2)


def test_scale_json_and_a_motion_of_ones_own(capsys):
    assert main(["scale", "planar_2r", "--from", "0,0", "--to", "pi/2,-pi/4", "--T", "1", "--tau-max", "80",
                 "--profile", "quintic", "--json", "--no-topp"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["profile"] == "quintic" and data["tau_max"] == [80.0, 80.0]
    assert data["qf"] == pytest.approx([np.pi / 2, -np.pi / 4])
    assert data["feasible"] is True and data["k_min"] > 0 and "T_time_optimal" not in data


def test_scale_errors_are_one_line(capsys):
    assert main(["scale", "puma560"]) == 1
    assert capsys.readouterr().err == "ArgumentError: scale: give the goal --to (comma-separated, one value per joint)\n"
    assert main(["scale", "planar_2r", "--to", "1,2,3"]) == 1
    assert "--to: expected 2 values (one per joint) or one for all, got 3" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["scale", "planar_2r", "--to", "1,__import__('os')"])
    assert exc.value.code == 2
    assert "is not a number" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["scale", "planar_2r", "--k", "-1"])
    assert "must be > 0" in capsys.readouterr().err


@pytest.mark.ipopt
@pytest.mark.slow
def test_optimize_minimum_time_and_energy(capsys, tmp_path):
    assert main(["optimize", "planar_2r", "--grid", "12", "--no-refine", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "minimum time" in out and "open-loop check" in out and "at its upper bound" in out
    assert (tmp_path / "optimal_time.png").exists()
    assert main(["optimize", "planar_2r", "--objective", "energy", "--T", "1", "--grid", "12", "--no-refine",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["objective"] == "energy" and data["T"] == 1.0 and data["status"] == "Solve_Succeeded"
    assert data["open_loop_error"] < 1e-3


def test_optimize_errors_are_one_line(capsys):
    assert main(["optimize", "planar_2r", "--objective", "energy"]) == 1
    assert capsys.readouterr().err == "ArgumentError: optimize: --objective energy needs the duration --T\n"
    assert main(["optimize", "planar_2r", "--T", "1"]) == 1
    assert "--T is the result of --objective time" in capsys.readouterr().err
    assert main(["optimize", "planar_2r", "--to", "0,0"]) == 1  # no torque bounds on the model
    assert "minimum time needs a finite torque bound" in capsys.readouterr().err


@pytest.mark.ipopt
def test_optimize_a_small_energy_problem_quickly(capsys):
    assert main(["optimize", "planar_2r", "--objective", "energy", "--T", "1", "--grid", "6", "--no-refine",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "Solve_Succeeded" and data["grid"] == 6 and data["T"] == 1.0
