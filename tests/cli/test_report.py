"""robodyn report MODEL: one report folder per robot — HTML (offline: MathML, embedded figures),
Markdown with its figures beside it — and a short summary on the terminal."""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import robodyn as rd
from robodyn.cli.main import main
from tests.cli._browser import browser_check, needs_browser


@pytest.fixture(scope="module")
def pendulum_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "pendulum"
    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf):
        status = main(["report", "pendulum", "--backend", "casadi", "--out", str(out)])
    return status, buf.getvalue(), out, time.perf_counter() - t0


SECTIONS = ["Robot", "The dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ",
            "The model in closed form (SymPy, Euler–Lagrange)", "pendulum: structure of M(q), c(q, qd), g(q)",
            "Inertia over the workspace and the bounds k0 … k7", "A rest-to-rest motion and its torques",
            "Simulation", "Linearization at an equilibrium", "The minimum-time motion", "Timing"]


def test_report_summary_and_files(pendulum_report):
    status, text, out, seconds = pendulum_report
    assert status == 0
    lines = text.splitlines()
    assert lines[0].startswith("pendulum: 1 coordinates; kernels casadi")
    assert "simulation: 2 s of free motion, energy kept to" in text and "; animated" in text
    assert lines[-1].startswith("report written in ") and lines[-1].endswith(
        f"{out / 'report.html'} (open it in a browser) and {out / 'report.md'}")
    assert len(lines) <= 10  # a summary, not the report
    assert seconds < 60


def test_report_html_is_one_offline_page(pendulum_report):
    _, _, out, _ = pendulum_report
    page = (out / "report.html").read_text(encoding="utf-8")
    root = ET.fromstring(page.split("\n", 1)[1])
    assert [s.findtext("h2") for s in root.findall("body/section")] == SECTIONS
    imgs = root.findall(".//img")
    kinds = [img.get("src").split(";", 1)[0] for img in imgs]
    # structure grid, eigenvalues, joint motion, torques, simulated motion, animation
    assert kinds == ["data:image/png"] * 5 + ["data:image/gif"]
    assert len(root.findall(".//math")) == 3 and len(root.findall(".//table")) >= 6
    assert not re.search(r"(src|href)=\"(?!data:|#)", page)  # nothing to fetch
    assert "http" not in page


def test_report_numbers_are_the_models(pendulum_report):
    """The tables hold the computation's numbers: M of the pendulum is m l² + I, constant."""
    _, _, out, _ = pendulum_report
    robot = rd.models.pendulum()
    M = rd.dynamics(robot, backend="casadi").mass_matrix(np.zeros(1))[0, 0]
    md = (out / "report.md").read_text(encoding="utf-8")
    from robodyn.report import format_number

    assert f"M(q) \\[kg·m²\\]*\n\n|  | 1 |\n|---|---:|\n| 1 | {format_number(M, 4)} |" in md
    assert "| m11 | constant | - |" in md
    assert "not computed: no finite torque limits on every joint" in md


def test_report_markdown_figures_beside_it(pendulum_report):
    _, _, out, _ = pendulum_report
    md = (out / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert links == [f"report-figures/{k:02d}.png" for k in range(1, 6)] + ["report-figures/06.gif"]
    for link in links:
        data = (out / link).read_bytes()
        assert data[:4] == b"\x89PNG" or data[:6] == b"GIF89a"
    assert "data:image" not in md


@needs_browser
def test_report_renders_in_chromium(pendulum_report, tmp_path):
    """Formulas are laid out as math (MathML elements with size, subscripts lowered), every image
    (PNG and the GIF) decodes, from the page alone."""
    _, _, out, _ = pendulum_report
    r = browser_check(out / "report.html", tmp_path)
    assert r["math"] == 3 and r["mathml"] == r["math"] and r["laid_out"] == r["math"]
    assert r["msub"] > 0 and r["sub_lowered"] == r["msub"]
    assert r["img"] == 6 and r["loaded"] == 6 and r["gif"] == 1
    assert r["tables"] >= 6


def test_default_folder():
    from robodyn.cli.report import default_folder

    assert default_folder("panda") == "robodyn-report-panda"
    assert default_folder("robots/my arm.v2.yaml") == "robodyn-report-my_arm_v2"


@pytest.mark.slow
def test_report_default_folder_and_quiet_progress(tmp_path):
    """Through a subprocess: the default folder from MODEL; no progress bar when stderr is not a
    terminal; a YAML model like any other."""
    path = tmp_path / "arm.yaml"
    rd.save_yaml(rd.models.pendulum().replace(name="arm"), path)
    proc = subprocess.run([sys.executable, "-m", "robodyn.cli.main", "report", str(path), "--backend", "casadi"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.startswith("arm: 1 coordinates")
    assert (tmp_path / "robodyn-report-arm" / "report.html").is_file()
    assert (tmp_path / "robodyn-report-arm" / "report-figures" / "06.gif").is_file()


@pytest.mark.parametrize("argv, message", [
    (["report", "no_such_robot"], "DescriptionError: "),
    (["report", "missing.urdf"], "DescriptionError: "),
])
def test_report_bad_model_is_one_line(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(message) and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []  # no report folder for a model that does not load


def test_report_out_errors_before_computing(tmp_path, monkeypatch, capsys):
    import robodyn.cli.report as report

    monkeypatch.setattr(report, "model_report", lambda *a, **k: pytest.fail("computed before checking --out"))
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["report", "pendulum", "--out", str(blocker)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"ArgumentError: report: cannot create the folder '{blocker}': File exists")


def test_numeric_structure_matches_the_closed_form():
    """The numeric test of M's structure (used for large models) agrees with the exact one."""
    from robodyn.cli.report import exact_structure_grid, numeric_structure

    for name in ("planar_3r", "spatial_3r", "pr", "skew_cartesian_2p"):
        robot = rd.models.get(name)
        kinds, labels = numeric_structure(rd.dynamics(robot, backend="casadi"))
        assert (kinds, labels) == exact_structure_grid(rd.symbolic(robot).structure()), name


def test_sample_motion_stays_within_the_limits():
    from robodyn.cli.report import sample_motion

    robot = rd.models.puma560()
    q0, qf = sample_motion(robot)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    assert np.all((lo <= q0) & (q0 <= hi) & (lo <= qf) & (qf <= hi)) and np.all(qf > q0)
    q0, qf = sample_motion(rd.models.planar_2r())  # no limits: from 0, 0.6 rad further
    np.testing.assert_array_equal(q0, [0, 0])
    np.testing.assert_array_equal(qf, [0.6, 0.6])


def test_steps_show_progress_on_request_and_time_each_step(capsys):
    from robodyn.cli.report import Steps

    steps = Steps(2, desc="demo", show=True)
    with steps("first"):
        time.sleep(0.01)
    with steps("second"):
        pass
    steps.close()
    err = capsys.readouterr().err
    assert "demo: first [0/2 steps, 00:00]" in err and "demo: second [1/2 steps, 00:00]" in err
    assert [w for w, _ in steps.times] == ["first", "second"] and steps.times[0][1] >= 0.01
    quiet = Steps(1, show=False)
    with quiet("x"):
        pass
    quiet.close()
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_report_of_a_urdf_and_of_the_panda(tmp_path):
    """A URDF file and an example-robot-data arm; the 7-joint arm gets the numeric structure and
    no closed form, in reasonable time (about 30 s on 2 cores)."""
    import robodyn as rd

    try:
        rd.models.example_robot_data_folder()
    except rd.DescriptionError:  # the optional extra robodyn[robots] is not installed
        pytest.skip("example-robot-data is not installed")
    urdf = tmp_path / "one.urdf"
    urdf.write_text("""<robot name="one"><link name="base"/>
      <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
        <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
        <limit lower="-2" upper="2" effort="30" velocity="3"/></joint></robot>""")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["report", str(urdf), "--out", str(tmp_path / "one")]) == 0
    md = (tmp_path / "one" / "report.md").read_text(encoding="utf-8")
    assert "## The minimum-time motion" in md and "minimum time" in md  # finite limits: computed
    t0 = time.perf_counter()
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["report", "panda", "--out", str(tmp_path / "panda")]) == 0
    seconds = time.perf_counter() - t0
    md = (tmp_path / "panda" / "report.md").read_text(encoding="utf-8")
    assert "## panda: structure of M(q) (numeric test)" in md and "closed form" not in md.split("## Timing")[0].split("(numeric test)")[0]
    assert "not computed: 7 coordinates" in md
    assert seconds < 120, seconds
