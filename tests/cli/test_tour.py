"""robodyn tour: the main job — the lecture from start to end on the built-in robots, written as a
report folder, with a short summary on the terminal. The whole tour takes about 10–20 s (slow
mark); the default run checks its building blocks and its error paths."""

from __future__ import annotations

import contextlib
import io
import re
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import robodyn as rd
from robodyn.cli.main import main
from tests.cli._browser import browser_check, needs_browser

TITLES = [
    "The built-in robots",
    "Planar 2R dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ   (Newton–Euler kernels)",
    "The same model in closed form (SymPy, Euler–Lagrange)",
    "planar_2r: structure of M(q), c(q, qd), g(q)",
    "The parallelogram arm (closed chain, minimal coordinates)",
    "Bounds on M, S, g and the eigenvalues of M (planar 2R)",
    "Adding dynamic terms to the 2R: motors, friction, elastic joints",
    "Simulation: the 2R released from rest, horizontal",
    "Linearization at an equilibrium (planar 2R)",
    "Time scaling: the lecture's 0.5 s cubic motion scaled into the torque limits",
    "Minimum-time and minimum-energy motions (planar 2R)",
    "Appendix: the built-in robots' summaries",
    "Timing",
]


@pytest.fixture(scope="module")
def tour_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("tour") / "report"
    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf):
        status = main(["tour", "--backend", "casadi", "--out", str(out)])
    return status, buf.getvalue(), out, time.perf_counter() - t0


@pytest.mark.slow
def test_tour_summary(tour_out):
    status, text, out, seconds = tour_out
    assert status == 0
    lines = text.splitlines()
    assert lines[0] == "robodyn tour — the dynamic model of robot manipulators, computed"
    expected = [
        "  built-in robots: " + ", ".join(rd.models.available()),
        "  planar 2R at q = [0.3 0.6] rad: τ = [37.2965  5.1987] N·m",
        "  2R closed form: M diagonal: no; M constant: no; c = 0: no; g = 0: no",
        "  parallelogram: M diagonal when l1*lc4*m4 = l2*lc3*m3; with its numbers M = diag[0.72   0.4975] kg·m², c = [0. 0.] N·m",
        "  2R bounds: λ(M) in [0.1039, 4.236] kg·m²",
        "  motors add B_m = I_m n_r² = [1.   0.32] kg·m²",
        "  simulation: 3 s of free motion (RK4, 1 ms), T + U kept to",
        "  linearization: hanging down marginally stable (ω = [2.9143 6.8083] rad/s), upright unstable",
        "  time scaling: in T = 0.5 s joint 1 exceeds its limit, k = 2 fits, smallest k = 1.93 (T = 0.965 s)",
        "  optimal motions with |τ| ≤ [60. 25.] N·m: minimum time T = 0.5",
    ]
    for line, start in zip(lines[1:], expected):
        assert line.startswith(start), (line, start)
    assert float(re.search(r"kept to (\S+);", text).group(1)) < 1e-8  # free motion keeps T + U
    assert lines[-3].startswith("done in ")
    assert lines[-2] == f"  {out / 'report.html'}   (open it in a browser; works offline)"
    assert len(lines) == 14  # a summary, not the report
    assert seconds < 90


@pytest.mark.slow
def test_tour_report_has_every_step(tour_out):
    _, _, out, _ = tour_out
    page = (out / "report.html").read_text(encoding="utf-8")
    root = ET.fromstring(page.split("\n", 1)[1])
    assert [s.findtext("h2") for s in root.findall("body/section")] == TITLES
    assert [a.text for a in root.findall("body/nav/ol/li/a")] == TITLES
    srcs = [img.get("src").split(";", 1)[0] for img in root.findall(".//img")]
    # 2R and parallelogram structure, eigenvalues, simulated motion, animation, cubic motion,
    # scaling, minimum-time, minimum-energy
    assert srcs == ["data:image/png"] * 4 + ["data:image/gif"] + ["data:image/png"] * 4
    assert len(root.findall(".//math")) == 7 + 3  # the 2R's M, c, g; the parallelogram's m12 and condition
    assert "http" not in page
    md = (out / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# robodyn tour — the dynamic model of robot manipulators, computed\n")
    assert "$$\nm_{11} = I_{1} + I_{2} + l_{c1}^{2} m_{1}" in md
    assert "| 1 | 0.3 | 0.5 | 1 | 0.0813 | 31.7743 | 37.2965 | 1 |" in md
    assert "| k = 2 | 1 | 46.5584 | 11.6867 | yes |" in md
    for k in range(1, 10):
        assert (out / "report-figures" / f"{k:02d}.{'gif' if k == 5 else 'png'}").is_file()


@pytest.mark.slow
@needs_browser
def test_tour_report_renders_in_chromium(tour_out, tmp_path):
    _, _, out, _ = tour_out
    r = browser_check(out / "report.html", tmp_path)
    assert r["math"] == 10 and r["mathml"] == 10 and r["laid_out"] == 10
    assert r["sub_lowered"] == r["msub"] > 10
    assert r["mfrac"] >= 1 and r["stacked"] == r["mfrac"]  # the solved condition lc3 = l1 lc4 m4 / (l2 m3)
    assert r["img"] == 9 and r["loaded"] == 9 and r["gif"] == 1


# ------------------------------------------------------------------ fast: errors and building blocks
def test_tour_out_errors_before_computing(tmp_path, monkeypatch, capsys):
    import robodyn.cli.tour as tour

    monkeypatch.setattr(tour, "tour_report", lambda *a, **k: pytest.fail("computed before checking --out"))
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["tour", "--out", str(blocker)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"ArgumentError: report: cannot create the folder '{blocker}': File exists")


def test_tour_prints_and_writes_nothing_when_a_step_fails(tmp_path, monkeypatch, capsys):
    def fail(*args, **kwargs):
        raise rd.SolverError("stopped on purpose")

    monkeypatch.setattr(rd, "structural_conditions", fail)  # the parallelogram's step, the third
    out_dir = tmp_path / "tour"
    assert main(["tour", "--backend", "casadi", "--out", str(out_dir)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err == "SolverError: stopped on purpose\n"
    assert list(out_dir.iterdir()) == []  # the folder was checked, nothing written


def test_tour_default_folder():
    from robodyn.cli.main import build_parser

    args = build_parser().parse_args(["tour"])
    assert args.out == "robodyn-tour" and args.backend == "auto"


def test_adding_terms_and_linearization_blocks():
    """Two of the tour's sections on the 2R: the motors' B_m on M's diagonal, the elastic rest
    state; the hanging 2R's linearization (marginally stable, the pendulum frequencies)."""
    from robodyn.cli.report import add_linearization_section
    from robodyn.cli.tour import _TOUR_RATIO, _TOUR_ROTOR_INERTIA, _adding_terms
    from robodyn.report import Report

    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, backend="casadi")
    q, qd, qdd = np.array([0.3, 0.6]), np.array([0.5, -0.4]), np.array([1.0, 2.0])
    r = Report("blocks")
    _adding_terms(r.section("terms"), robot, dyn.inverse_dynamics(q, qd, qdd), q, qd, qdd, "casadi")
    rows = r.sections[0].blocks[0].rows
    Bm = np.asarray(_TOUR_ROTOR_INERTIA) * np.asarray(_TOUR_RATIO) ** 2
    M = dyn.mass_matrix(q)
    np.testing.assert_allclose([rows[0][1], rows[0][2]], np.diag(M))
    np.testing.assert_allclose([rows[1][1], rows[1][2]], np.diag(M) + Bm)
    assert "(link rows, motor rows) = [ 0.      0.     31.7743  3.6588] N·m" in r.sections[0].blocks[-1].text
    (lin,) = add_linearization_section(r, robot, dyn, [("hanging down", np.array([-np.pi / 2, 0.0]))], title="lin")
    assert lin.stability == "marginally stable"
    # small oscillations: ω² are the eigenvalues of M⁻¹ ∂g/∂q at the bottom
    h = 1e-6
    qe = np.array([-np.pi / 2, 0.0])
    K = np.column_stack([(dyn.gravity(qe + h * e) - dyn.gravity(qe - h * e)) / (2 * h) for e in np.eye(2)])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(dyn.mass_matrix(qe), K)).real)
    np.testing.assert_allclose(np.unique(np.round(lin.natural_frequencies, 6)), np.sqrt(w2), rtol=1e-6)
    table = r.sections[1].blocks[1]
    assert table.header == ("eigenvalue", "Re λ", "Im λ", "|λ|") and len(table.rows) == 4
