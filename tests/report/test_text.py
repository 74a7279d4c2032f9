"""The plain-text renderer."""

from __future__ import annotations

from tests.report._sample import sample_report


def test_text_layout():
    lines = sample_report().text().split("\n")
    assert lines[:4] == ["Pendulum & friends <test>", "", "An untitled section: no heading, no indent.", ""]
    assert lines[4] == "Model of a_pendulum | one link"
    body = lines[5:]
    assert body == [
        "  Energy T = ½ m lc² q̇² (SI units).",
        "  Second line with *stars* and [brackets].",
        "",
        "    aligned  text",
        "      <kept> & verbatim",
        "",
        "  State | torque",
        "  joint  q [rad]  tau [N·m]",
        "  1          0.3      -12.5",
        "  2            1",
        "    T = lc1**2*m1*qd1**2/2",
        "    solved: g1 = 9.81*lc1*m1*cos(q1)",
        "    M = [[m1, 0], [0, lc1]]",
        r"    \tau = M(q)\,\ddot{q} + c + g",
        "",
        "  [figure: a one-pixel figure]",
    ]


def test_columns_align_on_the_terminal_with_combining_marks():
    from robodyn.report import Report
    from robodyn.report.text import width

    assert width("q̇ [rad/s]") == 9 and len("q̇ [rad/s]") == 10
    r = Report("t")
    r.section().table(("q̇", "x"), [(1.0, 2.0), (10.0, 20.0)])
    assert r.text().split("\n")[2:] == [" q̇   x", " 1   2", "10  20"]
