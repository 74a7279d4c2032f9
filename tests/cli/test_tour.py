"""robodyn tour: the main job. It builds a report while it computes, prints it at the end and,
with --out DIR, writes DIR/report.html and DIR/report.md. Run on CasADi's evaluator (nothing to
compile); tests/test_cli.py runs it on the compiled kernels."""

from __future__ import annotations

import contextlib
import io
import time
import xml.etree.ElementTree as ET

import pytest

import robodyn as rd
from robodyn.cli.main import main


@pytest.fixture(scope="module")
def tour_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("tour") / "report"
    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf):
        status = main(["tour", "--backend", "casadi", "--out", str(out)])
    seconds = time.perf_counter() - t0
    return status, buf.getvalue(), out, seconds


# what the terminal shows, in this order (the old tour's content: its numbers are now tables)
EXPECTED_IN_ORDER = [
    "robodyn tour — the built-in robots\n\ncartesian_2p: 2 joints (PP), source dh",
    *[f"\n{name}: " for name in rd.models.available()[1:]],
    "\n\nPlanar 2R dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ   (Newton–Euler kernels)\n",
    "  at a sample state: τ = M q̈ + c + g; forward dynamics q̈(q, q̇, τ) recovers q̈\n"
    "  joint  q [rad]  q̇ [rad/s]  q̈ [rad/s²]  c(q, q̇) [N·m]  g(q) [N·m]  τ [N·m]  q̈ from τ [rad/s²]\n"
    "  1          0.3        0.5           1         0.0813     31.7743  37.2965                  1\n"
    "  2          0.6       -0.4           2         0.0847      3.6588   5.1987                  2\n",
    "  M(q) [kg·m²]\n          1       2\n  1  3.8104  0.8152\n  2  0.8152    0.32\n",
    "  S(q, q̇) (Christoffel, c = S q̇) [kg·m²/s]\n          1        2\n  1  0.1355  -0.0339\n  2  0.1694        0\n",
    "  M symmetric positive definite: eigenvalues [0.139  3.9914]\n  kernels: casadi\n",
    "\nAdding dynamic terms to the 2R: motors, friction, elastic joints\n",
    "  + motors (B_m = I_m n_r²)       4.8104         0.64   38.2965    5.8387\n"
    "  + friction                      4.8104         0.64   39.5465    5.2187\n",
    "a deflection of [0.0159 0.0037] rad, with τ = g(q) = [31.7743  3.6588] N·m\n",
    "\nThe same model in closed form (SymPy, Euler–Lagrange)\n  planar_2r: M(q) qdd + c(q, qd) + g(q) = u   (n = 2)\n",
    "    m11 = I1 + I2 + lc1**2*m1 + m2*(2*c2*l1*lc2 + l1**2 + lc2**2)\n",
    "    c[1] = -l1*lc2*m2*qd2*s2*(2*qd1 + qd2)\n",
    "  where c1 = cos(q1), c2 = cos(q2), s2 = sin(q2), c12 = cos(q1 + q2)\n",
    "\nplanar_2r: structure of M(q), c(q, qd), g(q)\n  M =\n    [ m11(q2)  m12(q2) ]\n",
    "  c1     variable  q2; qd1, qd2\n",
    "  M diagonal: no; M constant: no; c = 0: no; g = 0: no; g decoupled (g_i = g_i(q_i)): no\n",
    "\nThe parallelogram arm (closed chain, minimal coordinates)\n    m12 = (-l1*lc4*m4 + l2*lc3*m3)*cos(q1 - q2)\n",
    "  parallelogram: conditions for M_diagonal:\n    l1*lc4*m4 = l2*lc3*m3\n    solved: lc3 = l1*lc4*m4/(l2*m3)\n"
    "  with it (checked by substitution: yes): M diagonal yes, M constant yes, c = 0 yes, g = 0 no, g decoupled yes\n",
    "  its default numbers satisfy it: at q = [0.4 1.9] rad, q̇ = [ 1. -1.] rad/s (kernels compiled from the closed form)\n"
    "  M(q) [kg·m²]\n        1       2\n  1  0.72       0\n  2     0  0.4975\n",
    "  coordinate  c(q, q̇) [N·m]  g(q) [N·m]\n  1                       0     13.5534\n  2                       0     -2.3786\n",
]


def test_tour_text_content_and_order(tour_out):
    status, text, out, seconds = tour_out
    assert status == 0
    at = 0
    for fragment in EXPECTED_IN_ORDER:
        k = text.find(fragment, at)
        assert k >= 0, f"missing or out of order: {fragment!r}"
        at = k + len(fragment)
    assert text.endswith(f"\nreport written: {out / 'report.html'}, {out / 'report.md'}\n")
    assert seconds < 60  # about 1 s on this machine (2 s from an empty kernel cache)


def test_tour_writes_html_and_markdown(tour_out):
    _, text, out, _ = tour_out
    page = (out / "report.html").read_text(encoding="utf-8")
    root = ET.fromstring(page.split("\n", 1)[1])
    assert root.findtext("body/h1") == "robodyn tour — the built-in robots"
    titles = [s.findtext("h2") for s in root.findall("body/section")]
    assert titles == [None, "Planar 2R dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ   (Newton–Euler kernels)",
                      "Adding dynamic terms to the 2R: motors, friction, elastic joints",
                      "The same model in closed form (SymPy, Euler–Lagrange)",
                      "planar_2r: structure of M(q), c(q, qd), g(q)",
                      "The parallelogram arm (closed chain, minimal coordinates)"]
    assert len(root.findall(".//math")) == 7 + 3 and len(root.findall(".//table")) == 3 + 1 + 1 + 2
    assert len(root.findall("body/section")[0].findall("pre")) == len(rd.models.available())
    assert "http" not in page.replace("http-equiv", "")
    md = (out / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# robodyn tour — the built-in robots\n\n```text\ncartesian_2p: 2 joints (PP)")
    assert "$$\nm_{11} = I_{1} + I_{2} + l_{c1}^{2} m_{1}" in md
    assert "| 1 | 0.3 | 0.5 | 1 | 0.0813 | 31.7743 | 37.2965 | 1 |" in md


def test_tour_without_out_writes_nothing(tour_out, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["tour", "--backend", "casadi"]) == 0
    text = capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []
    assert text == tour_out[1].rsplit("\nreport written:", 1)[0]  # the same text, no files


def test_tour_prints_nothing_before_it_is_done(monkeypatch, capsys):
    def fail(*args, **kwargs):
        raise rd.SolverError("stopped on purpose")

    monkeypatch.setattr(rd, "structural_conditions", fail)  # the last computation of the tour
    assert main(["tour", "--backend", "casadi"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err == "SolverError: stopped on purpose\n"


def test_tour_out_errors_before_computing(tmp_path, monkeypatch, capsys):
    import robodyn.cli.tour as tour

    monkeypatch.setattr(tour, "tour_report", lambda *a: pytest.fail("computed before checking --out"))
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["tour", "--out", str(blocker)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"ArgumentError: report: cannot create the folder '{blocker}': File exists")


def test_tour_imports_no_plotting_library(tmp_path):
    import subprocess
    import sys

    code = ("import sys; from robodyn.cli.main import main; "
            f"main(['tour', '--backend', 'casadi', '--out', {str(tmp_path)!r}]); "
            "print('matplotlib' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.rstrip().endswith("False")
