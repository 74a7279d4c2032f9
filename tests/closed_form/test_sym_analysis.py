"""Structure tables, structural conditions, properties, regressor, Newton–Euler check."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from robodyn import models
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs, same, syms


def _labels(name, **kw):
    return rs.symbolic(models.get(name, **kw)).structure().matrix_labels()


# ---------------------------------------------------------------- structure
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


# ---------------------------------------------------------------- conditions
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


# ---------------------------------------------------------------- properties
@pytest.mark.parametrize("name", ["planar_2r", "pr", "cartesian_2p", "planar_3r"])
def test_properties(name):
    sym = rs.symbolic(models.get(name))
    rep = sym.check_properties(n_samples=50)
    assert rep.symmetric and rep.positive_definite_numeric and rep.skew_symmetric
    assert rep.alternative_valid and not rep.alternative_skew
    assert rep.regressor_exact and rep.rank == len(rep.base_parameters) > 0
    assert rep.ok


def test_mdot_minus_2s_skew_and_alternative_not_skew_2r():
    sym = rs.symbolic(models.planar_2r())
    W = sp.Matrix(sym.Mdot) - 2 * sp.Matrix(sym.S)
    assert all(same(W[i, j] + W[j, i], 0, sym.q) for i in range(2) for j in range(2))
    from robodyn.closed_form.properties import alternative_factorization

    Sp = alternative_factorization(sym)
    assert all(same(e, 0, sym.q) for e in (Sp * sym.qd - sp.Matrix(sym.c)))
    W2 = sp.Matrix(sym.Mdot) - 2 * Sp
    assert not same(W2[0, 1] + W2[1, 0], 0, sym.q)


def test_regressor_reproduces_tau_and_base_parameters_2r():
    sym = rs.symbolic(models.planar_2r())
    reg = rs.regressor(sym)
    assert all(same(e, 0, sym.q) for e in reg.tau - sp.Matrix(sym.tau))
    beta, r = rs.base_parameters(reg)
    assert r == 5  # the textbook's a1..a3 and the two gravity coefficients
    s = syms(sym)
    assert any(sp.expand(b - s["l1"] * s["lc2"] * s["m2"]) == 0 for b in beta)


def test_standard_regressor_numeric_tau_matches_kernels(rng):
    robot = models.planar_2r()
    reg = rs.standard_regressor(robot)
    chain_vals = reg.values
    # standard parameters from the robot: m, m c, J about the DH frame origin
    pi_vals = []
    for L in robot.dh:
        m, c, Ic = L.mass, np.asarray(L.com), np.asarray(L.inertia)
        J = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        pi_vals += [m, *(m * c), J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]]
    extra = sorted((s for s in reg.Y.free_symbols if s not in set(reg.variables)), key=str)
    f = sp.lambdify(list(reg.variables) + extra, reg.Y * sp.Matrix(pi_vals), "numpy")
    from robodyn.kernels.dynamics import dynamics

    dyn = dynamics(robot)
    for _ in range(3):
        x = rng.normal(size=6)
        tau = np.asarray(f(*x, *[chain_vals[s] for s in extra]), dtype=float).ravel()
        assert np.allclose(tau, dyn.inverse_dynamics(x[:2], x[2:4], x[4:]), atol=1e-10)


# ---------------------------------------------------------------- Newton–Euler
@pytest.mark.parametrize("name", ["planar_2r", "pr", "cartesian_2p", "skew_cartesian_2p", "planar_3r", "pendulum"])
def test_lagrange_equals_newton_euler(name):
    robot = models.get(name)
    L = rs.symbolic(robot)
    ne = rs.newton_euler(robot)
    for A, B in ((L.M, ne.M), (L.c, ne.c), (L.g, ne.g)):
        assert all(same(a, b, L.q) for a, b in zip(A, B))


@pytest.mark.slow
def test_lagrange_equals_newton_euler_spatial_3r():
    robot = models.spatial_3r()
    L = rs.symbolic(robot)
    ne = rs.newton_euler(robot)
    for A, B in ((L.M, ne.M), (L.c, ne.c), (L.g, ne.g)):
        assert all(same(a, b, L.q) for a, b in zip(A, B))


def test_numeric_structure_probe_matches_exact_2r():
    exact = rs.symbolic(models.planar_2r()).structure()
    probe = rs.symbolic(models.planar_2r(), simplify=False).structure()
    assert not probe.exact and exact.exact
    assert probe.matrix_labels() == exact.matrix_labels()
    assert [e.depends_on for e in probe.entries()] == [e.depends_on for e in exact.entries()]
