"""rd.sweep: one job over a grid, serial and on Dask; error rows, journal, resume, the CLI.

The default run keeps to the serial path on the CasADi backend (no kernel compiled); the
cluster tests (a distributed.LocalCluster of 2 worker processes) are marked slow.
"""

from __future__ import annotations

import json
import os
import pickle
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import robodyn as rd
from robodyn.uses import sweep as sweep_mod

pd = pytest.importorskip("pandas")

Q0, QF = [-np.pi / 2, 0.0], [0.0, np.pi / 2]  # the lecture's motion: hanging down to link 1 horizontal
LIM = [50.0, 50.0]
VOLATILE = ["wall_time"]  # the only column that may differ between two runs of the same sweep


def scaling_job(**extra):
    params = dict(q0=Q0, qf=QF, tau_max=LIM, samples=101)
    params.update(extra)
    return rd.SweepJob("min_time_scaling", rd.models.planar_2r(), backend="casadi", **params)


def same_rows(a, b):
    pd.testing.assert_frame_equal(a.drop(columns=VOLATILE), b.drop(columns=VOLATILE), check_exact=True)


# ------------------------------------------------------------------------------------- serial
def test_serial_rows_equal_the_uses_called_directly():
    table = rd.sweep(scaling_job(), {"payload": [0.0, 0.4], "T": [0.5, 1.0]}, client="serial")
    assert list(table.point) == [0, 1, 2, 3]
    assert table[["payload", "T"]].values.tolist() == [[0.0, 0.5], [0.0, 1.0], [0.4, 0.5], [0.4, 1.0]]
    assert table.error.isna().all()
    for row in table.itertuples():
        robot = rd.models.planar_2r()
        robot = robot.with_payload(row.payload) if row.payload else robot
        dyn = rd.dynamics(robot, backend="casadi")
        traj = rd.trajectories.cubic(Q0, QF, row.T, samples=101)
        s = rd.min_time_scaling(dyn, traj, tau_max=LIM)
        prof = rd.inverse_dynamics_along(dyn, traj, tau_max=LIM)
        assert row.k_min == s.k and row.T_min == s.duration and row.feasible == s.feasible
        assert getattr(row, "_4") == np.abs(prof.tau[:, 0]).max()  # peak_tau.1
    # the uniform scaling of one path: the minimal duration k T does not depend on the T planned
    t = table.set_index(["payload", "T"]).T_min
    assert t[0.0, 0.5] == pytest.approx(t[0.0, 1.0], rel=1e-12)
    assert t[0.4, 0.5] == pytest.approx(t[0.4, 1.0], rel=1e-12)
    assert t[0.4, 0.5] > t[0.0, 0.5]  # a payload makes it slower


def test_robot_parameters_build_the_robot_by_hand():
    robot = rd.models.planar_2r()
    job = rd.SweepJob("inverse_dynamics_along", robot, backend="casadi", q0=Q0, qf=QF, T=0.8, samples=51)
    grid = [{"mass.2": 2.5, "viscous": [0.3, 0.1], "coulomb.1": 0.7, "motor_inertia": 1e-4, "ratio": [50, 30]}]
    row = rd.sweep(job, grid, client="serial").iloc[0]
    assert row.error is None
    b = robot.bodies[1]
    import dataclasses

    by_hand = robot.replace(bodies=(robot.bodies[0], dataclasses.replace(b, mass=2.5, inertia=b.inertia * 2.5 / b.mass)))
    by_hand = by_hand.with_friction(viscous=[0.3, 0.1], coulomb=[0.7, 0.0]).with_motors([1e-4, 1e-4], [50, 30])
    prof = rd.inverse_dynamics_along(rd.dynamics(by_hand, backend="casadi"), rd.trajectories.cubic(Q0, QF, 0.8, samples=51))
    assert [row["peak_tau.1"], row["peak_tau.2"]] == np.abs(prof.tau).max(0).tolist()


def test_failed_points_are_rows_with_their_error():
    job = rd.SweepJob("optimal_motion", rd.models.planar_2r(), backend="casadi", q0=Q0, qf=QF, grid=8, refine=False)
    # 25 N·m cannot hold link 1 horizontal at the goal (29.43 N·m of gravity); a negative payload is no robot
    table = rd.sweep(job, [{"tau_max": 25.0}, {"tau_max": 50.0, "payload": -1.0}], client="serial")
    assert table.error[0].startswith("SolverError: optimal_motion: the robot cannot rest at the goal")
    assert table.error[1] == "DescriptionError: payload mass: must be a positive finite number, got -1.0"
    assert table.T_opt.isna().all() and table.status.isna().all()


def test_simulate_and_bounds_figures():
    robot = rd.models.planar_2r()
    job = rd.SweepJob("simulate", robot, backend="casadi", t_final=0.2, dt=1e-3)
    row = rd.sweep(job, {"q0.1": [0.3]}, client="serial").iloc[0]
    res = rd.simulate(rd.dynamics(robot, backend="casadi"), [0.3, 0.0], [0.0, 0.0], 0.2, dt=1e-3, progress=False)
    assert [row["q_final.1"], row["q_final.2"]] == res.q[-1].tolist()
    assert abs(row.energy_change) < 1e-6  # free motion without friction: RK4 keeps the energy
    job = rd.SweepJob("bounds", robot, backend="casadi", n_samples=50, refine=0)
    row = rd.sweep(job, {"seed": [3]}, client="serial").iloc[0]
    b = rd.bounds(robot, n_samples=50, refine=0, seed=3, backend="casadi")
    assert [row[f"k{i}"] for i in range(8)] == list(b.as_dict().values())


def test_job_travels_by_its_description():
    job = scaling_job(T=0.5)
    back = pickle.loads(pickle.dumps(job))
    assert back.fingerprint() == job.fingerprint() and back.model.fingerprint() == job.model.fingerprint()
    points = sweep_mod._prepare(job, {"payload": [0.0, 0.3]})
    a, b = sweep_mod.run_chunk(job, points), sweep_mod.run_chunk(back, points)
    for ra, rb in zip(a, b):
        ra.pop("wall_time"), rb.pop("wall_time")
        assert ra == rb
    with pytest.raises(rd.ArgumentError, match="model must be a robodyn.Robot"):
        rd.SweepJob("bounds", rd.dynamics(rd.models.planar_2r()))


@pytest.mark.parametrize("job_kw, grid, error, message", [
    ({}, {"paylod": [1.0]}, rd.ArgumentError, "grid point 0: unknown parameter 'paylod'"),
    ({}, {"q0": [[0.0, 0.0, 0.0]]}, rd.ShapeError, "grid point 0: 'q0' must have shape (2,), got (3,)"),
    ({}, {"tau_max.3": [1.0]}, rd.ArgumentError, "'tau_max.3': the joint index must be an integer 1 … 2"),
    ({}, {"T": [0.5], "qf": [[1.0, 1.0]]}, rd.ArgumentError, "grid point 0: qf.1, qf.2 also fixed in the job; give it in one place"),
    ({}, [{"T": 0.5}, {"T": 0.5}], rd.ArgumentError, "grid point 1 repeats point 0"),
    ({}, {"payload": [1.0]}, rd.ArgumentError, "job 'min_time_scaling' needs T (in the job or the grid)"),
    ({}, {"T": ["fast"]}, rd.ArgumentError, "grid point 0: T: expected a number, got 'fast'"),
    ({}, {"T": []}, rd.ArgumentError, "grid: 'T' lists no values"),
])
def test_malformed_grids_are_refused_before_anything_runs(job_kw, grid, error, message):
    with pytest.raises(error) as info:
        rd.sweep(scaling_job(**job_kw), grid, client="serial")
    assert message in str(info.value)


def test_bad_options_are_refused():
    job = scaling_job(T=0.5)
    with pytest.raises(rd.ArgumentError, match="chunk must be an integer >= 1, got 0"):
        rd.sweep(job, {"payload": [0.0]}, client="serial", chunk=0)
    with pytest.raises(rd.ArgumentError, match="workers sets the size of the local cluster"):
        rd.sweep(job, {"payload": [0.0]}, client="serial", workers=2)
    with pytest.raises(rd.ArgumentError, match="out must end in .parquet or .csv"):
        rd.sweep(job, {"payload": [0.0]}, client="serial", out="x.txt")
    with pytest.raises(rd.ArgumentError, match="unknown job 'optimal'"):
        rd.SweepJob("optimal", rd.models.planar_2r())


# ------------------------------------------------------------------------------------- resume
@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_resume_skips_the_points_done(tmp_path, monkeypatch, suffix):
    out = tmp_path / f"table{suffix}"
    job = scaling_job(T=0.5)
    first = rd.sweep(job, {"payload": [0.0, 0.2]}, client="serial", out=out)
    assert out.exists() and not Path(str(out) + ".partial.jsonl").exists()
    calls = []
    real = sweep_mod.run_point
    monkeypatch.setattr(sweep_mod, "run_point", lambda j, p: calls.append(dict(p)) or real(j, p))
    grown = rd.sweep(job, {"payload": [0.0, 0.2, 0.4]}, client="serial", out=out)
    assert calls == [{"payload": 0.4}]  # only the new point ran
    same_rows(grown.iloc[:2], first)
    full = rd.sweep(job, {"payload": [0.0, 0.2, 0.4]}, client="serial")
    same_rows(grown, full)
    reread = pd.read_parquet(out) if suffix == ".parquet" else None
    if reread is not None:
        same_rows(reread, full)


def test_resume_from_the_journal_of_an_interrupted_sweep(tmp_path, monkeypatch):
    out = tmp_path / "t.parquet"
    job = scaling_job(T=0.5)
    real = sweep_mod.run_point

    def dies_at_third(j, p):
        if p["payload"] == 0.4:
            raise KeyboardInterrupt  # the user stops the sweep: rows done so far are in the journal
        return real(j, p)

    monkeypatch.setattr(sweep_mod, "run_point", dies_at_third)
    with pytest.raises(KeyboardInterrupt):
        rd.sweep(job, {"payload": [0.0, 0.2, 0.4]}, client="serial", out=out)
    journal = Path(str(out) + ".partial.jsonl")
    assert not out.exists() and len(journal.read_text().splitlines()) == 2
    with open(journal, "a") as f:
        f.write('{"point": 2, "payl')  # a line cut short by a crash: that point runs again
    calls = []
    monkeypatch.setattr(sweep_mod, "run_point", lambda j, p: calls.append(p["payload"]) or real(j, p))
    table = rd.sweep(job, {"payload": [0.0, 0.2, 0.4]}, client="serial", out=out)
    assert calls == [0.4] and out.exists() and not journal.exists()
    same_rows(table, rd.sweep(job, {"payload": [0.0, 0.2, 0.4]}, client="serial"))


def test_a_file_of_another_job_is_refused(tmp_path):
    out = tmp_path / "t.csv"
    rd.sweep(scaling_job(T=0.5), {"payload": [0.0]}, client="serial", out=out)
    with pytest.raises(rd.ArgumentError, match="holds results of another job"):
        rd.sweep(scaling_job(T=0.6), {"payload": [0.0]}, client="serial", out=out)


# ---------------------------------------------------------------------------------------- CLI
def test_cli_runs_a_spec(tmp_path, capsys):
    from robodyn.cli.main import main

    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "robot: planar_2r\njob: min_time_scaling\nbackend: casadi\n"
        f"parameters: {{q0: {Q0}, qf: {QF}, tau_max: [50, 50], samples: 101}}\n"
        "grid:\n  payload: {start: 0.0, stop: 0.4, num: 3}\n  T: [0.5]\n")
    assert main(["sweep", str(spec), "--scheduler", "serial", "--out", str(tmp_path / "r.csv"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["points"] == 3 and data["failed"] == 0 and [r["payload"] for r in data["rows"]] == [0.0, 0.2, 0.4]
    table = pd.read_csv(tmp_path / "r.csv")
    assert table.k_min.tolist() == [r["k_min"] for r in data["rows"]]
    assert main(["sweep", str(spec), "--scheduler", "serial", "--workers", "2"]) == 1
    assert "ArgumentError: --workers sets the size of the local cluster" in capsys.readouterr().err
    spec.write_text("robot: planar_2r\njob: bounds\n")
    assert main(["sweep", str(spec)]) == 1
    assert "give either 'grid' (every combination) or 'points' (a list)" in capsys.readouterr().err


def test_shipped_specs_load():
    folder = Path(__file__).resolve().parents[2] / "examples"
    for path in sorted(folder.glob("sweep*.yaml")):
        spec = rd.load_sweep_spec(path)
        assert sweep_mod._prepare(spec.job, spec.grid)


# ------------------------------------------------------------------------------------ cluster
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c, \
            distributed.Client(c) as client:
        yield client


OPTIMAL_GRID = {"tau_max": [25.0, 50.0, 80.0], "qf.2": [0.0, np.pi / 2]}


def optimal_job():
    return rd.SweepJob("optimal_motion", rd.models.planar_2r(), backend="casadi", q0=Q0, **{"qf.1": 0.0},
                       grid=12, refine=False)


@pytest.mark.slow
def test_cluster_equals_serial_row_by_row(cluster):
    job = optimal_job()
    serial = rd.sweep(job, OPTIMAL_GRID, client="serial")
    parallel = rd.sweep(job, OPTIMAL_GRID, client=cluster, chunk=1)
    same_rows(parallel, serial)
    assert serial.error.notna().sum() == 2  # 25 N·m cannot hold link 1 horizontal
    assert (serial.status.dropna() == "Solve_Succeeded").all()


@pytest.mark.slow
def test_embedded_local_cluster_and_address(cluster, tmp_path):
    job = scaling_job(T=0.5)
    grid = {"payload": [0.0, 0.3, 0.6]}
    serial = rd.sweep(job, grid, client="serial")
    same_rows(rd.sweep(job, grid, workers=2), serial)  # the default: its own LocalCluster
    same_rows(rd.sweep(job, grid, client=cluster.scheduler.address), serial)


@pytest.mark.slow
def test_killing_a_worker_loses_no_finished_row(cluster, tmp_path):
    job = rd.SweepJob("simulate", rd.models.planar_2r(), backend="casadi", t_final=1.5, dt=1e-3,
                      controller="pd_gravity", kp=100.0, kd=20.0, qf=[0.5, 0.5])
    grid = {"q0.1": list(np.linspace(-1.0, 1.0, 12))}
    out = tmp_path / "kill.parquet"
    journal = Path(str(out) + ".partial.jsonl")
    pids = cluster.run(os.getpid)
    killed = []

    def kill_when_rows_arrive():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if journal.exists() and len(journal.read_text().splitlines()) >= 3:
                pid = sorted(pids.values())[0]
                os.kill(pid, 9)
                killed.append((pid, journal.read_text().splitlines()))
                return
            time.sleep(0.02)

    thread = threading.Thread(target=kill_when_rows_arrive)
    thread.start()
    table = rd.sweep(job, grid, client=cluster, chunk=1, out=out)
    thread.join()
    assert killed, "the worker was not killed during the sweep"
    assert killed[0][0] not in cluster.run(os.getpid).values()  # the nanny started a new worker
    assert len(table) == 12 and table.error.isna().all()
    before = {json.loads(line)["point_id"]: json.loads(line) for line in killed[0][1]}
    for pid, row in before.items():  # every row finished before the kill is in the table, unchanged
        got = table.set_index("point_id").loc[pid]
        assert got["q_final.1"] == row["q_final.1"] and got["peak_tau.2"] == row["peak_tau.2"]
    same_rows(table, rd.sweep(job, grid, client="serial"))
