"""Structure tables of M, c, g (the analysis of inertial couplings and of the gravity term)."""

from __future__ import annotations

import pytest

from robodyn import models
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs


def _labels(name, **kw):
    return rs.symbolic(models.get(name, **kw)).structure().matrix_labels()


def test_structure_tables_textbook_models():
    assert _labels("cartesian_2p") == [["m11", "0"], ["0", "m22"]]
    assert _labels("skew_cartesian_2p") == [["m11", "m12"], ["m12", "m22"]]
    assert _labels("pr") == [["m11", "m12(q2)"], ["m12(q2)", "m22"]]
    assert _labels("planar_2r") == [["m11(q2)", "m12(q2)"], ["m12(q2)", "m22"]]
    assert _labels("spatial_3r") == [
        ["m11(q2, q3)", "0", "0"], ["0", "m22(q3)", "m23(q3)"], ["0", "m23(q3)", "m33"]]
    assert _labels("planar_3r")[2][2] == "m33"
    assert _labels("pendulum") == [["m11"]]


def test_structure_flags_and_text():
    st = rs.symbolic(models.cartesian_2p()).structure()
    assert st.M_diagonal and st.M_constant and st.c_zero and not st.g_zero and st.g_decoupled
    st = rs.symbolic(models.planar_2r()).structure()
    assert not st.M_diagonal and not st.M_constant and not st.g_decoupled
    assert st.entry("g2").depends_on == ("q1", "q2")
    assert st.entry("c2").velocities == ("qd1",)
    assert "m11(q2)" in str(st) and "M diagonal: no" in str(st)
    st = rs.symbolic(models.spatial_3r()).structure()
    assert st.entry("g1").kind == "zero"
    st = rs.symbolic(parallelogram()).structure()
    assert st.g_decoupled and not st.M_diagonal and st.entry("m11").kind == "constant"


@pytest.mark.slow
def test_structure_puma_numeric_probe():
    st = rs.symbolic(models.puma560()).structure()
    assert not st.exact
    assert st.entry("g1").kind == "zero"
    assert st.entry("m11").depends_on and "q1" not in st.entry("m11").depends_on


def test_numeric_structure_probe_matches_exact_2r():
    exact = rs.symbolic(models.planar_2r()).structure()
    probe = rs.symbolic(models.planar_2r(), simplify=False).structure()
    assert not probe.exact and exact.exact
    assert probe.matrix_labels() == exact.matrix_labels()
    assert [e.depends_on for e in probe.entries()] == [e.depends_on for e in exact.entries()]



def test_structure_takes_models_and_refuses_others():
    import robodyn as rd
    from robodyn.closed_form.structure import structure

    assert structure(models.planar_2r()).matrix_labels() == _labels("planar_2r")
    with pytest.raises(rd.ArgumentError, match="structure: expected a SymbolicModel, Robot or LagrangianSystem, got list"):
        structure([])
