"""robodyn derive MODEL."""

from __future__ import annotations

import pytest

from robodyn.cli.main import main


def test_derive_text_latex_numeric(capsys):
    assert main(["derive", "planar_2r"]) == 0
    out = capsys.readouterr().out
    assert "m22 = I2 + lc2**2*m2" in out and "c12 = cos(q1 + q2)" in out
    # vector entries are indexed (c[1]) so that they never read like the abbreviation c1 = cos(q1)
    assert "c[1] = -l1*lc2*m2*qd2*s2*(2*qd1 + qd2)" in out and "g[2] = c12*g0*lc2*m2" in out
    assert main(["derive", "parallelogram", "--latex"]) == 0
    assert "l_{c3}" in capsys.readouterr().out
    assert main(["derive", "planar_2r", "--numeric", "--terms", "M,S"]) == 0
    assert "S[1,2]" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["derive", "planar_2r", "--terms", "M,Q"],
     "ClosedFormArgumentError: derive --terms: unknown term(s) 'Q' (expected some of M, c, g, S, christoffel, T, U)\n"),
    (["derive", "planar_2r", "--terms", ","], "ClosedFormArgumentError: derive --terms: no terms (expected some of M, c, g, S, christoffel, T, U)\n"),
    # a Lagrangian system is loaded like any model: URDF options are refused, not ignored
    (["derive", "parallelogram", "--base", "b"], "DescriptionError: --base applies to URDF files only, not to 'parallelogram'\n"),
])
def test_derive_errors_are_one_line(argv, message, capsys):
    assert main(argv) == 1
    assert capsys.readouterr().err == message


def test_a_long_listing_prints_a_summary_unless_full(capsys, tmp_path, monkeypatch):
    from robodyn.cli import derive

    monkeypatch.setattr(derive, "LONG", 5)
    assert main(["derive", "planar_2r", "--out", str(tmp_path / "2r.txt")]) == 0
    out = capsys.readouterr().out
    assert "M: 2×2, 4 non-zero entries" in out and "written to" in out
    assert "m11" in (tmp_path / "2r.txt").read_text()
    assert main(["derive", "planar_2r", "--full"]) == 0
    assert "(derived in" in capsys.readouterr().out
