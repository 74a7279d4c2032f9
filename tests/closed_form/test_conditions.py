"""Structural conditions: parameter relations for a desired structure, physical constraints,
argument errors."""

from __future__ import annotations

import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from robodyn.errors import RobodynError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs, syms


def test_parallelogram_conditions_found_and_verified():
    sym = rs.symbolic(parallelogram())
    s = syms(sym)
    m3, m4, l1, l2, lc3, lc4 = (s[k] for k in "m3 m4 l1 l2 lc3 lc4".split())
    res = rs.structural_conditions(sym, "M_diagonal")
    assert len(res.relations) == 1
    rel = res.relations[0]
    assert sp.expand((rel.lhs - rel.rhs) ** 2 - (m3 * l2 * lc3 - m4 * l1 * lc4) ** 2) == 0
    assert res.check()
    balanced = res.apply()
    st = balanced.structure()
    assert st.M_diagonal and st.M_constant and st.c_zero and st.g_decoupled
    assert rs.structural_conditions(sym, "M_constant").check()
    # g is always decoupled
    dec = rs.structural_conditions(sym, "gravity_decoupled")
    assert dec.always and dec.relations == [] and dec.check()
    # g = 0: the two static-balancing conditions
    m1, m2, lc1, lc2 = s["m1"], s["m2"], s["lc1"], s["lc2"]
    free = rs.structural_conditions(sym, "gravity_free")
    exprs = {sp.expand(r.lhs - r.rhs) for r in free.relations}
    want = [m1 * lc1 + m3 * lc3 + m4 * l1, m2 * lc2 + m3 * l2 - m4 * lc4]
    assert len(exprs) == 2
    for w in want:
        assert any(sp.expand(e - w) == 0 or sp.expand(e + w) == 0 for e in exprs)
    assert free.check()
    assert free.apply().structure().g_zero


def test_conditions_planar_2r_and_errors():
    sym = rs.symbolic(models.planar_2r())
    s = syms(sym)
    res = rs.structural_conditions(sym, "M_constant")
    assert [sp.expand(r.lhs - r.rhs) for r in res.relations] in ([s["lc2"]], [-s["lc2"]])
    assert res.check()
    res = rs.structural_conditions(sym, "gravity_component_zero", component=1)
    assert res.check() and "lc2" in str(res)
    res = rs.structural_conditions(sym, "M_entry_zero", entry=(0, 1))
    assert res.relations
    with pytest.raises(ValueError, match="unknown goal 'M_round'"):
        rs.structural_conditions(sym, "M_round")
    with pytest.raises(ValueError, match="needs entry"):
        rs.structural_conditions(sym, "M_entry_zero")


@pytest.mark.parametrize("name, goal, kw, reason", [
    ("cartesian_2p", "gravity_free", {}, "m1 + m2 is always positive, so it cannot vanish"),
    ("planar_2r", "M_entry_zero", {"entry": (0, 0)},
     "I1 + I2 + l1**2*m2 + lc1**2*m1 + lc2**2*m2 is always positive, so it cannot vanish"),
    ("planar_3r", "M_diagonal", {}, "I2 + I3 + l2**2*m3 + lc2**2*m2 + lc3**2*m3 is always positive"),
    ("planar_2r", "M_diagonal", {}, "every solution is unphysical: makes M singular (m22 = 0)"),
])
def test_unphysical_conditions_are_impossible(name, goal, kw, reason):
    res = rd.structural_conditions(rs.symbolic(models.get(name)), goal, **kw)
    assert res.possible is False and reason in res.reason
    assert res.solutions == [] and res.check() is False
    assert "impossible (" in str(res)


def test_negative_moment_solution_is_rejected():
    """A solution forcing I2 < 0 is kept aside with its reason."""
    from robodyn.closed_form.conditions import _Physical

    sym = rs.symbolic(models.planar_3r())
    s = {str(p): p for p in sym.params}
    why = _Physical(sym).solution({s["I2"]: -s["l2"] ** 2 * s["m3"] * (s["m2"] + s["m3"]) / s["m2"]})
    assert why == "forces the moment of inertia I2 = -l2**2*m3*(m2 + m3)/m2 < 0"
    assert _Physical(sym).solution({s["m1"]: -s["m2"]}) == "forces m1 = -m2 <= 0"
    assert _Physical(sym).solution({s["lc2"]: -s["l2"] * s["m3"] / s["m2"]}) == ""  # lc of any sign


def test_parallelogram_conditions_kept():
    sym = rs.symbolic(parallelogram())
    d = rd.structural_conditions(sym, "M_diagonal")
    assert d.possible and d.check() and not d.rejected
    lhs = d.relations[0].lhs - d.relations[0].rhs
    s = {str(p): p for p in sym.params}
    assert sp.expand(lhs - (s["l1"] * s["lc4"] * s["m4"] - s["l2"] * s["lc3"] * s["m3"])) == 0
    g = rd.structural_conditions(sym, "gravity_free")
    assert g.possible and g.check() and len(g.relations) == 2 and not g.rejected
    assert rd.structural_conditions(sym, "gravity_decoupled").always
    assert rd.structural_conditions(rs.symbolic(models.planar_2r()), "gravity_free").possible  # counterweight


@pytest.mark.parametrize("kw, msg", [
    (dict(goal="diag"), "unknown goal 'diag' (expected one of M_diagonal, M_constant"),
    (dict(goal="M_entry_zero", entry=(2, 2)), "structural_conditions: entry[0] must be in 0..1 (0-based), got 2"),
    (dict(goal="M_entry_zero", entry=(-1, 0)), "structural_conditions: entry[0] must be in 0..1 (0-based), got -1"),
    (dict(goal="M_entry_zero", entry=(0,)), "structural_conditions: entry must be a pair (i, j) of 0-based indices, got (0,)"),
    (dict(goal="M_entry_zero"), "goal 'M_entry_zero' needs entry=(i, j) (0-based)"),
    (dict(goal="gravity_component_zero", component=5), "structural_conditions: component must be in 0..1 (0-based), got 5"),
    (dict(goal="gravity_component_zero", component="x"),
     "structural_conditions: component must be an integer in 0..1, got 'x'"),
    (dict(goal="M_diagonal", entry=(0, 1)), "structural_conditions: entry= applies to goal 'M_entry_zero' only, not 'M_diagonal'"),
    (dict(goal="gravity_free", component=0),
     "structural_conditions: component= applies to goal 'gravity_component_zero' only, not 'gravity_free'"),
])
def test_condition_argument_errors(kw, msg):
    sym = rs.symbolic(models.planar_2r())
    goal = kw.pop("goal")
    with pytest.raises(RobodynError) as exc:
        rd.structural_conditions(sym, goal, **kw)
    assert isinstance(exc.value, ValueError) and msg in str(exc.value)



def test_conditions_take_models_and_check_solve():
    res = rd.structural_conditions(parallelogram(), "M_diagonal")  # a system stands for its closed form
    assert res.possible and res.check()
    with pytest.raises(rd.ArgumentError, match="structural_conditions: solve must be True or False, got 'yes'"):
        rd.structural_conditions(parallelogram(), "M_diagonal", solve="yes")
    with pytest.raises(rd.ArgumentError, match=r"unknown goal \['M_diagonal'\]"):
        rd.structural_conditions(parallelogram(), ["M_diagonal"])
    with pytest.raises(rd.ArgumentError,
                       match="structural_conditions: expected a SymbolicModel, Robot or LagrangianSystem, got NoneType"):
        rd.structural_conditions(None, "M_diagonal")
