"""The command line as a hostile user: the defects the CLI review found, each a test that failed
before its fix, and a few checks that the CLI's numbers are the Python API's.

Every failure is one line ``ErrorType: message`` of a robodyn error naming the argument or file,
exit status 1 (argparse usage errors: 2), never a traceback and never a silently altered value.
The runs are small (pendulum, planar_2r on the CasADi backend, serial sweeps).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import robodyn as rd
from robodyn.cli.main import main
from robodyn.errors import RobodynError

ROBODYN_ERRORS = {c.__name__ for c in (RobodynError, *RobodynError.__subclasses__())} | {
    "ClosedFormArgumentError", "SimulationError"}


def one_robodyn_line(capsys, status, *, names=()):
    """The command failed with status 1 and one line of a robodyn error naming ``names``."""
    out, err = capsys.readouterr()
    assert status == 1, (status, out, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    kind = err.split(":", 1)[0]
    assert kind in ROBODYN_ERRORS, err
    for name in names:
        assert name in err, (name, err)
    return err


SPEC = "robot: planar_2r\njob: inverse_dynamics_along\nbackend: casadi\nparameters: {{qf: [1, 1], T: 1.0, samples: 21}}\n{grid}\n"


def write_spec(tmp_path, grid="grid: {payload: [0.0, 1.0]}", name="s.yaml"):
    path = tmp_path / name
    path.write_text(SPEC.format(grid=grid))
    return path


# ------------------------------------------------------------------------------ sweep specs
@pytest.mark.parametrize("num", ["2.7", "true", "'3'"])
def test_sweep_linspace_num_must_be_a_whole_number(tmp_path, capsys, num):
    # num: 2.7 ran 2 points and num: true 1 point, silently
    spec = write_spec(tmp_path, f"grid: {{payload: {{start: 0, stop: 1, num: {num}}}}}")
    status = main(["sweep", str(spec), "--scheduler", "serial", "--no-progress"])
    one_robodyn_line(capsys, status, names=("payload", "num"))


def test_sweep_spec_that_is_no_text_is_one_line_naming_it(tmp_path, capsys):
    # was: UnicodeDecodeError: 'utf-8' codec can't decode byte ... (no file named)
    spec = tmp_path / "bin.yaml"
    spec.write_bytes(bytes(range(128, 256)) * 8)
    one_robodyn_line(capsys, main(["sweep", str(spec), "--scheduler", "serial"]), names=(str(spec),))


def test_sweep_spec_from_a_device_is_refused_without_reading_it(capsys):
    # was: read /dev/zero to the end of memory (the process was killed by the OOM killer)
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    one_robodyn_line(capsys, main(["sweep", "/dev/zero", "--scheduler", "serial"]), names=("/dev/zero",))


def test_sweep_out_that_cannot_be_written_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    # was: FileNotFoundError: [Errno 2] No such file or directory: '/proc/x.csv.partial.jsonl',
    # after the first points had been computed
    from robodyn.uses import sweep as sweep_mod

    monkeypatch.setattr(sweep_mod, "run_chunk", lambda *a, **k: pytest.fail("computed before checking --out"))
    spec = write_spec(tmp_path)
    out = tmp_path / "ro" / "table.csv"
    out.parent.mkdir()
    (out.parent / "table.csv.partial.jsonl").mkdir()  # the journal cannot be opened (root too)
    status = main(["sweep", str(spec), "--scheduler", "serial", "--no-progress", "--out", str(out)])
    one_robodyn_line(capsys, status, names=("table.csv",))


def test_sweep_rows_equal_the_api_and_resume_gives_the_same_table(tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    import json

    spec = write_spec(tmp_path)
    out = tmp_path / "t.csv"
    assert main(["sweep", str(spec), "--scheduler", "serial", "--no-progress", "--out", str(out)]) == 0
    first = pd.read_csv(out)
    for payload, (_, row) in zip((0.0, 1.0), first.iterrows()):
        robot = rd.models.planar_2r()
        robot = robot.with_payload(payload) if payload else robot
        dyn = rd.dynamics(robot, backend="casadi")
        tr = rd.trajectories.cubic(np.zeros(2), np.ones(2), 1.0, samples=21)
        peak = np.abs(dyn.inverse_dynamics(tr.q, tr.qd, tr.qdd)).max(axis=0)
        np.testing.assert_allclose([row["peak_tau.1"], row["peak_tau.2"]], peak, rtol=1e-12)
    # an interrupted run leaves no table and a journal with the points done (here the first)
    journal = tmp_path / "t.csv.partial.jsonl"
    out.unlink()
    one = first.iloc[0].to_dict()
    journal.write_text(json.dumps({k: (None if isinstance(v, float) and np.isnan(v) else
                                       (v.item() if hasattr(v, "item") else v)) for k, v in one.items()}) + "\n")
    capsys.readouterr()
    assert main(["sweep", str(spec), "--scheduler", "serial", "--no-progress", "--out", str(out)]) == 0
    resumed = pd.read_csv(out)
    assert not journal.exists()
    assert resumed["wall_time"].iloc[0] == first["wall_time"].iloc[0]  # taken from the journal, not rerun
    pd.testing.assert_frame_equal(resumed.drop(columns="wall_time"), first.drop(columns="wall_time"))


# ------------------------------------------------------------------------------- simulate
@pytest.mark.parametrize("argv, names", [
    (["--t-final", "1e308"], ("--t-final",)),          # was OverflowError: cannot convert float infinity to integer
    (["--t-final", "1", "--dt", "1e-300"], ("dt",)),  # was ValueError: Maximum allowed size exceeded
])
def test_simulate_with_too_many_steps_is_one_line(capsys, argv, names):
    status = main(["simulate", "pendulum", *argv])
    one_robodyn_line(capsys, status, names=names)


def test_empty_out_is_refused_not_the_current_folder(tmp_path, capsys, monkeypatch):
    # --out '' wrote simulation.png/.npz/.csv into the current folder
    monkeypatch.chdir(tmp_path)
    status = main(["simulate", "pendulum", "--t-final", "0.01", "--out", ""])
    one_robodyn_line(capsys, status, names=("--out",))
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------ trajectories
@pytest.mark.parametrize("T", ["1e-300", "1e300"])
def test_scale_with_an_unrepresentable_duration_is_one_line(capsys, T):
    # was LinAlgError: Singular matrix (1e-300) and OverflowError: (34, 'Numerical result out of range') (1e300)
    status = main(["scale", "pendulum", "--to", "1", "--T", T])
    one_robodyn_line(capsys, status, names=("T",))


# ------------------------------------------------------------------------------ Ctrl-C
def test_ctrl_c_in_a_sweep_exits_130_quietly_and_keeps_the_journal(tmp_path):
    spec = tmp_path / "slow.yaml"
    # compiled kernels: CasADi's evaluator may swallow a SIGINT (see the test below and the report)
    spec.write_text("robot: pendulum\njob: simulate\nparameters: {t_final: 0.5, dt: 0.001}\n"
                    "grid: {payload: {start: 0.0, stop: 1.0, num: 4000}}\n")
    out = tmp_path / "slow.csv"
    proc = subprocess.Popen([sys.executable, "-m", "robodyn.cli.main", "sweep", str(spec), "--scheduler", "serial",
                             "--no-progress", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    journal = tmp_path / "slow.csv.partial.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (journal.exists() and journal.stat().st_size > 0):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr.decode()
    assert b"Traceback" not in stderr and stdout == b""
    assert not out.exists()  # no table presented as complete
    assert journal.exists()


def _interrupted_in_c():
    """What CasADi's DM.__array__ raises when SIGINT arrives inside it."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as ki:
        raise SystemError("<function DM.__array__> returned a result with an exception set") from ki


def test_ctrl_c_inside_casadi_is_no_error_row_of_the_sweep(monkeypatch):
    # a SystemError from a pending KeyboardInterrupt became the row's error, journaled as done,
    # and the sweep went on (a resumed sweep never ran that point again)
    from robodyn.uses import sweep as sweep_mod

    monkeypatch.setattr(sweep_mod, "run_point", lambda job, point: _interrupted_in_c())
    job = rd.SweepJob("inverse_dynamics_along", rd.models.pendulum(), backend="casadi", qf=[1.0], T=1.0)
    with pytest.raises(KeyboardInterrupt):
        sweep_mod.run_chunk(job, [(0, "p0", {"payload": 0.0})])
    monkeypatch.setattr(sweep_mod, "run_point", lambda job, point: 1 / 0)  # a real failure stays a row
    assert sweep_mod.run_chunk(job, [(0, "p0", {"payload": 0.0})])[0]["error"].startswith("ZeroDivisionError")


def test_ctrl_c_inside_casadi_exits_130_without_a_message(monkeypatch, capsys):
    # was: "SystemError: <function DM.__array__ ...> returned a result with an exception set", status 1
    import robodyn.cli.show as show

    monkeypatch.setattr(show, "run", lambda args: _interrupted_in_c())
    monkeypatch.setattr(show, "register", lambda sub: sub.add_parser("show").set_defaults(func=show.run))
    assert main(["show"]) == 130
    assert capsys.readouterr().err == ""
