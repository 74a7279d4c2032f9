"""Review of the optimal motions and the state equations against closed forms.

A 1-joint double integrator (a slider of mass m, no gravity, |u| ≤ U): minimum time
T = 2 sqrt(d m / U) with one switch at T/2; minimum energy with the input held on N equal
intervals: the discrete optimum is 12 m² d² / T³ · N² / (N² − 1) (→ the continuous 12 m² d² / T³).
A pendulum about its lower equilibrium: small motions follow the linear oscillator, whose
held-input minimum energy is a Gramian's quadratic form. The momentum form against the velocity
form through p = M q̇, and their linearizations similar through the change of variables.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.linalg import expm

import robodyn as rd
from robodyn.description.dh import DHLink

pytestmark = pytest.mark.ipopt

M_SLIDE, U_SLIDE, D_SLIDE = 2.0, 4.0, 0.5


@pytest.fixture(scope="module")
def slider():
    link = DHLink(a=0.0, alpha=0.0, joint="P", mass=M_SLIDE, com=(0.0, 0.0, 0.0), inertia=np.zeros((3, 3)),
                  q_min=-10.0, q_max=10.0, name="slide")
    return rd.dynamics(rd.Robot.from_dh([link], gravity=(0.0, 0.0, 0.0), name="slider"))


@pytest.fixture(scope="module")
def pendulum():
    return rd.dynamics(rd.models.pendulum())


# ---------------------------------------------------------------------------- double integrator
def test_minimum_time_of_the_double_integrator_is_bang_bang_with_one_switch_at_half_time(slider):
    r = rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="time", tau_max=U_SLIDE, grid=10)
    T = 2.0 * math.sqrt(D_SLIDE * M_SLIDE / U_SLIDE)
    # the held torques are a feasible motion of the continuous problem: never below the true optimum
    assert T - 1e-9 <= r.T <= T * (1 + 1e-6)
    (i1, a1, b1, s1), (i2, a2, b2, s2) = r.saturation(tol=1e-5)
    assert (i1, s1, i2, s2) == (0, 1, 0, -1)
    assert a1 == 0.0 and b1 == pytest.approx(T / 2, rel=1e-6) and a2 == b1 and b2 == pytest.approx(r.T)
    assert np.all(np.abs(r.tau) <= U_SLIDE)
    np.testing.assert_allclose(r.q[[0, -1], 0], [0.0, D_SLIDE], atol=1e-12)
    np.testing.assert_allclose(r.qd[[0, -1], 0], 0.0, atol=1e-12)
    assert r.qd.max() == pytest.approx(U_SLIDE / M_SLIDE * T / 2, rel=1e-5)  # v_peak = (U/m) T/2
    assert r.energy == pytest.approx(U_SLIDE**2 * r.T, rel=1e-5)


@pytest.mark.parametrize("T", [0.8, 2.0])
def test_minimum_energy_of_the_double_integrator_is_the_held_input_closed_form(slider, T):
    r = rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="energy", T=T, tau_max=100.0, grid=8, refine=False)
    N = r.tau.shape[0]
    exact = 12.0 * M_SLIDE**2 * D_SLIDE**2 / T**3
    assert r.energy == pytest.approx(exact * N**2 / (N**2 - 1), rel=1e-8)
    # u linear in t: the held values are the interval means of the line through ±6 m d / T²
    tm = 0.5 * (r.t[:-1] + r.t[1:])
    np.testing.assert_allclose(r.tau[:, 0], 6 * M_SLIDE * D_SLIDE / T**2 * (1 - 2 * tm / T) * N**2 / (N**2 - 1),
                               rtol=1e-7, atol=1e-9)


def test_a_duration_below_the_minimum_time_is_infeasible_not_a_wrong_motion(slider):
    T_min = 2.0 * math.sqrt(D_SLIDE * M_SLIDE / U_SLIDE)
    with pytest.raises(rd.SolverError, match="Infeasible"):
        rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="energy", T=0.95 * T_min, tau_max=U_SLIDE, grid=10,
                          refine=False)


def test_start_equal_to_goal(slider):
    with pytest.raises(rd.ArgumentError, match="start equals the goal"):
        rd.optimal_motion(slider, [0.3], [0.3], objective="time", tau_max=U_SLIDE, grid=6)
    rest = rd.optimal_motion(slider, [0.3], [0.3], objective="energy", T=1.0, tau_max=U_SLIDE, grid=6, refine=False)
    assert rest.energy == pytest.approx(0.0, abs=1e-12) and np.allclose(rest.q, 0.3, atol=1e-12)


def test_a_tiny_motion_gets_its_own_minimum_time_not_the_search_bound(slider):
    # the search bound on T was 1e-3 of a start floored at 10 ms: 1e-5 s was returned for a 1e-12 m step
    d = 1e-12
    r = rd.optimal_motion(slider, [0.0], [d], objective="time", tau_max=U_SLIDE, grid=6, refine=False)
    assert r.T == pytest.approx(2.0 * math.sqrt(d * M_SLIDE / U_SLIDE), rel=1e-5)


@pytest.mark.parametrize("bound", [np.nan, 0.0, -1.0])
@pytest.mark.parametrize("which", ["tau_max", "qd_max"])
def test_nan_zero_and_negative_bounds_are_refused(slider, which, bound):
    opts = {"tau_max": U_SLIDE, which: bound}
    with pytest.raises(rd.ArgumentError, match=which):
        rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="time", grid=6, **opts)


def test_a_velocity_bound_holds_between_the_nodes_and_costs_the_closed_form_time(slider):
    V = 0.6  # accelerate at U/m to V, cruise, brake: T = 2 m V / U + (d − m V² / U) / V
    exact = 2 * M_SLIDE * V / U_SLIDE + (D_SLIDE - M_SLIDE * V**2 / U_SLIDE) / V
    Ts = [rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="time", tau_max=U_SLIDE, qd_max=V, grid=g,
                            refine=False).T for g in (10, 20)]
    assert exact <= Ts[1] < Ts[0] and Ts[1] - exact < 0.6 * (Ts[0] - exact)
    r = rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="time", tau_max=U_SLIDE, qd_max=V, grid=10, refine=False)
    fine = np.linspace(0.0, r.T, 2001)
    assert np.max(np.abs(r.trajectory().evaluate(fine, 1))) <= V * (1 + 1e-6)


# ---------------------------------------------------------------------------- pendulum, linear
def test_small_pendulum_motion_has_the_linear_oscillators_minimum_energy(pendulum):
    """About the lower equilibrium (q = −π/2) the pendulum is I φ̈ + m g l φ = u; with the input
    held on N intervals the minimum ∫u² is h rᵀ W⁻¹ r (W the held-input Gramian)."""
    m, l, g0 = 1.0, 1.0, 9.81
    I = m * l**2
    d, T, N = 1e-3, 1.0, 8
    A = np.array([[0.0, 1.0], [-m * g0 * l / I, 0.0]])
    B = np.array([[0.0], [1.0 / I]])
    h = T / N
    E = expm(np.block([[A, B], [np.zeros((1, 3))]]) * h)
    Phi, Gam = E[:2, :2], E[:2, 2:]
    cols = np.hstack([np.linalg.matrix_power(Phi, N - 1 - k) @ Gam for k in range(N)])  # x_N = Σ Φ^(N−1−k) Γ u_k
    r = np.array([d, 0.0])
    u = cols.T @ np.linalg.solve(cols @ cols.T, r)
    exact = h * float(u @ u)
    hang = -math.pi / 2
    res = rd.optimal_motion(pendulum, [hang], [hang + d], objective="energy", T=T, tau_max=50.0, grid=N,
                            refine=False, substeps=8)
    assert res.energy == pytest.approx(exact, rel=2e-3)  # nonlinearity ~d, collocation error O(h_s⁴)
    np.testing.assert_allclose(res.tau[:, 0], u, rtol=5e-3, atol=1e-3 * np.abs(u).max())


# ---------------------------------------------------------------------------- the front
def test_the_front_is_monotonic_even_where_holding_against_gravity_costs_energy(pendulum):
    # from the horizontal (holding m g l = 9.81 N·m) a longer motion costs more energy: those
    # durations are dominated and are not on the time-energy front
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        front = rd.time_energy_front(pendulum, [0.0], [0.3], tau_max=15.0, count=3, grid=8, refine=False)
    T = [m.T for m in front]
    E = [m.energy for m in front]
    assert T == sorted(T) and all(e1 > e2 for e1, e2 in zip(E, E[1:])), list(zip(T, E))
    assert any("dominated" in str(w.message) for w in caught)


def test_the_front_sorts_and_checks_its_durations(slider):
    front = rd.time_energy_front(slider, [0.0], [D_SLIDE], tau_max=U_SLIDE, durations=[3.0, 1.5], grid=6,
                                 refine=False)
    assert [m.T for m in front][1:] == [1.5, 3.0]
    for bad in ([0.5], [np.nan], [-1.0], []):
        with pytest.raises(rd.ArgumentError, match="durations"):
            rd.time_energy_front(slider, [0.0], [D_SLIDE], tau_max=U_SLIDE, durations=bad, grid=6, refine=False)
    for count in (0, -3, 2.7, True):
        with pytest.raises(rd.ArgumentError, match="count"):
            rd.time_energy_front(slider, [0.0], [D_SLIDE], tau_max=U_SLIDE, count=count, grid=6, refine=False)


# ---------------------------------------------------------------------------- state equations
@pytest.fixture(scope="module")
def dyn2r():
    return rd.dynamics(rd.models.planar_2r())


def test_the_momentum_form_is_the_velocity_form_through_p_equal_M_qd(dyn2r):
    vel, mom = rd.state_equations(dyn2r), rd.state_equations(dyn2r, form="momentum")
    rng = np.random.default_rng(7)
    q, qd, u = rng.uniform(-2, 2, (5, 2)), rng.uniform(-2, 2, (5, 2)), rng.uniform(-20, 20, (5, 2))
    xv, xm = vel.state(q, qd), mom.state(q, qd)
    qdd = vel(xv, u)[:, 2:]
    eps = 1e-6  # ṗ = d(M q̇)/dt = Ṁ q̇ + M q̈, Ṁ by central differences along q̇
    Mdot = (dyn2r.mass_matrix(q + eps * qd) - dyn2r.mass_matrix(q - eps * qd)) / (2 * eps)
    pdot = np.einsum("kij,kj->ki", Mdot, qd) + np.einsum("kij,kj->ki", dyn2r.mass_matrix(q), qdd)
    xm_dot = mom(xm, u)
    np.testing.assert_allclose(xm_dot[:, :2], qd, atol=1e-12)
    np.testing.assert_allclose(xm_dot[:, 2:], pdot, rtol=1e-7, atol=1e-7)
    qb, qdb = mom.velocities(xm)
    np.testing.assert_allclose(qdb, qd, atol=1e-12)


def test_the_two_linearizations_are_similar_matrices(dyn2r):
    vel, mom = rd.state_equations(dyn2r), rd.state_equations(dyn2r, form="momentum")
    qe = np.array([-math.pi / 2, 0.0])
    ue = dyn2r.gravity(qe)

    def jac(se, x0):
        eps = 1e-6
        cols = [(se(x0 + eps * e, ue) - se(x0 - eps * e, ue)) / (2 * eps) for e in np.eye(4)]
        return np.array(cols).T

    Av = jac(vel, vel.state(qe, np.zeros(2)))
    Am = jac(mom, mom.state(qe, np.zeros(2)))
    Tm = np.block([[np.eye(2), np.zeros((2, 2))], [np.zeros((2, 2)), dyn2r.mass_matrix(qe)]])  # ∂(q, p)/∂(q, q̇) at rest
    np.testing.assert_allclose(Am, Tm @ Av @ np.linalg.inv(Tm), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Am)), np.sort_complex(np.linalg.eigvals(Av)),
                               rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(Av, rd.linearize(dyn2r, qe).A, rtol=1e-6, atol=1e-6)


def test_a_minimum_time_at_the_end_of_its_search_box_is_refused(slider, monkeypatch):
    """T is searched in 1e-3 to 100 times the start's duration: an optimum at an end of that box is
    the box's, not the problem's (a start 2000x too long made the box's lower end, 2 s, the answer)."""
    from robodyn.uses import optimal as mod

    monkeypatch.setattr(mod, "_scaled_duration", lambda *args: 2000.0)
    with pytest.raises(rd.SolverError, match="T_at_its_search_bound"):
        rd.optimal_motion(slider, [0.0], [D_SLIDE], objective="time", tau_max=U_SLIDE, grid=6, substeps=2,
                          refine=False)
