"""Review of the analysis: claims of rd.bounds, inertia_map and the structure report checked
against fresh numbers (each test was a failing repro of a silently wrong claim before its fix)."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn.analysis import PRISMATIC_RANGE, bounds, inertia_map
from robodyn.errors import ArgumentError


def _polar():
    """A point mass in polar coordinates (r, θ): M = diag(m, m r²) grows without bound in r."""
    r, th = sp.symbols("q1 q2", real=True)
    return rd.LagrangianSystem([r, th], [dict(mass=2.0, com=(r * sp.cos(th), r * sp.sin(th)))],
                               gravity=(0, -9.81), name="polar")


def test_bounds_of_a_system_with_a_length_coordinate_are_not_claimed_constant():
    # before: r sampled as an angle over [-pi, pi], k1 = 2 pi^2 = 19.7 claimed as a constant bound
    # ("k2 = k3 = k5 = k7 = 0") while ||M(r = 5)|| = 50
    sysm = _polar()
    b = bounds(sysm, n_samples=500, backend="casadi")
    dyn = rd.dynamics(sysm, backend="casadi")
    assert b.growth and b.r_max > 0
    assert np.all(b.q_box[0] == (-PRISMATIC_RANGE, PRISMATIC_RANGE))   # r: a length
    assert np.all(b.q_box[1] == (-np.pi, np.pi))                            # θ: an angle
    rng = np.random.default_rng(5)
    Q = rng.uniform(b.q_box[:, 0], b.q_box[:, 1], (2000, 2))
    Q = np.vstack([Q, [[5.0, 0.3], [-10.0, 0.0], [10.0, 0.0], [10.0, -np.pi]]])
    r = np.linalg.norm(Q, axis=1)
    lmax = np.linalg.eigvalsh(np.asarray(dyn.mass_matrix(Q)))[:, -1]
    assert np.all(lmax <= b.k1 + b.k2 * r + b.k3 * r ** 2 + 1e-9 * lmax)
    assert "envelope" in str(b) and "revolute joints" not in str(b)


def test_bounds_of_a_periodic_system_stay_constant():
    # the pendulum-like system: its coordinate is an angle (M, g 2π-periodic), constant bounds
    q1 = sp.Symbol("q1", real=True)
    pend = rd.LagrangianSystem([q1], [dict(mass=1.0, com=(0.5 * sp.cos(q1), 0.5 * sp.sin(q1)), angle=q1)],
                               gravity=(0, -9.81))
    b = bounds(pend, n_samples=50, refine=1, backend="casadi")
    assert not b.growth and b.k6 == pytest.approx(9.81 * 0.5, rel=1e-9)


@pytest.mark.parametrize("fn", [bounds, inertia_map])
def test_q_range_pair_without_unbounded_prismatic_joint_is_refused(fn):
    # before: q_range=(lo, hi) on an all-revolute robot was accepted and ignored
    with pytest.raises(ArgumentError, match=re.escape(
            f"{fn.__name__}: q_range=(lo, hi) sets the range of unbounded prismatic joints, and planar_2r has none; "
            "give an (n, 2) array (here (2, 2)) to set every joint's range")):
        fn(rd.models.planar_2r(), q_range=(-0.1, 0.1), backend="casadi")


def test_structure_of_a_small_robot_is_not_reported_diagonal():
    # before: the numeric structure test of a raw model used absolute tolerances (1e-10, 1e-9), so a
    # 1 cm / mg-scale arm (M ~ 3e-10 kg m^2) came out "M diagonal, M constant"
    small = rd.models.planar_2r(m1=3e-6, m2=1.5e-6, l1=1e-2, l2=8e-3, lc1=5e-3, lc2=4e-3, I1=2.5e-11, I2=8e-12)
    st = rd.symbolic(small, simplify=False, params="numeric").structure()
    ref = rd.symbolic(rd.models.planar_2r(), simplify=False, params="numeric").structure()
    assert not st.exact
    assert st.summary() == ref.summary()
    assert [e.label for e in st.entries()] == [e.label for e in ref.entries()]
    assert not st.M_diagonal and not st.M_constant and st.entry("m12").depends_on == ("q2",)


def test_bounds_refuses_a_sample_count_it_cannot_hold():
    # before: n_samples=10**9 died in numpy with a raw MemoryError (and 10**8 ran for many minutes)
    from robodyn.analysis.bounds import MAX_SAMPLE_ENTRIES

    with pytest.raises(ArgumentError, match=re.escape(
            f"bounds: n_samples=1,000,000,000 for 2 joints is 4,000,000,000 matrix entries, more than "
            f"{MAX_SAMPLE_ENTRIES:,}; use at most {MAX_SAMPLE_ENTRIES // 4:,} samples")):
        bounds(rd.models.planar_2r(), n_samples=10 ** 9, backend="casadi")


def test_parallelogram_condition_holds_off_the_default_numbers_and_fails_when_broken():
    # right before the review, kept: l1 lc4 m4 = l2 lc3 m3 makes M diagonal and constant and c = 0 at
    # random parameter values (not only the built-in ones, which satisfy it), and breaking it breaks them
    par = rd.symbolic(rd.models.parallelogram())
    res = rd.structural_conditions(par, "M_diagonal")
    applied = res.apply()
    rng = np.random.default_rng(3)
    vals = {p: float(rng.uniform(0.5, 2.0)) for p in applied.params}
    Q, QD = rng.uniform(-4, 4, (40, 2)), rng.normal(size=(40, 2))
    num = applied.numeric(vals)
    M = np.asarray(num.mass_matrix(Q))
    assert np.abs(M[:, 0, 1]).max() < 1e-12 and np.abs(M - M[0]).max() < 1e-12
    assert np.abs(np.asarray(num.coriolis(Q, QD))).max() < 1e-12
    (lc3,) = res.substitution()
    broken = dict(vals)
    broken[lc3] = 1.1 * float(sp.sympify(res.substitution()[lc3]).subs(vals))
    M2 = np.asarray(par.numeric(broken).mass_matrix(Q))
    assert np.abs(M2[:, 0, 1]).max() > 1e-2 and np.abs(M2 - M2[0]).max() > 1e-2


def test_numeric_properties_of_a_small_robot_do_not_call_the_other_factorization_skew():
    # before: the numeric checks of a raw model used an absolute 1e-8, so on a 1 cm, mg arm every
    # residual passed and Mdot - 2S' (S' not Christoffel) was reported skew-symmetric
    small = rd.models.planar_2r(m1=3e-6, m2=1.5e-6, l1=1e-2, l2=8e-3, lc1=5e-3, lc2=4e-3, I1=2.5e-11, I2=8e-12)
    for robot in (small, rd.models.planar_2r()):
        r = rd.symbolic(robot, simplify=False, params="numeric").check_properties(n_samples=20)
        assert r.symmetric and r.positive_definite_numeric and r.skew_symmetric and r.alternative_valid
        assert r.alternative_skew is False


@pytest.mark.parametrize("lo, hi, box", [(0.0, np.inf, (0.0, 10.0)), (-np.inf, 2.0, (-10.0, 2.0)),
                                         (20.0, np.inf, (20.0, 40.0)), (-np.inf, -15.0, (-35.0, -15.0))])
def test_half_bounded_prismatic_joint_is_sampled_within_its_limit(lo, hi, box):
    # before: q >= 0 was sampled over [-10, 10], and attaining configurations reported at q < 0
    robot = rd.models.pr(q_min=(lo, -np.inf), q_max=(hi, np.inf))
    b = bounds(robot, n_samples=50, refine=1, backend="casadi")
    assert b.growth and tuple(b.q_box[0]) == box
    for q in (b.q_k0, b.q_k1, b.q_k4, b.q_k6):
        assert lo <= q[0] <= hi
