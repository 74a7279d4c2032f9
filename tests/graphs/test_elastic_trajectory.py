"""Inverse dynamics of elastic-joint robots along a smooth link trajectory (``link_inverse_dynamics``):
the jet derivatives against central differences in time, an open-loop simulation of the computed
torques that reproduces the link trajectory, the stiff limit, and the refusal with damping."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robodyn as rd

# q_i(t) = c_i + Σ_k a_ik sin(w_ik t + p_ik): smooth, with exact derivatives of every order
_A = np.array([[0.4, 0.15], [0.3, -0.2]])
_W = np.array([[1.3, 3.1], [2.2, 4.0]])
_P = np.array([[0.2, -0.7], [1.1, 0.4]])
_C = np.array([0.3, -0.5])


def jet(t, N=2):
    """``(q, q̇, q̈, q⃛, q⁗)`` at the times ``t`` ``(T,)``, each ``(T, N)``."""
    t = np.atleast_1d(np.asarray(t, float))[:, None, None]
    A, W, P = _A[:N], _W[:N], _P[:N]
    arg = W * t + P
    out = []
    for k in range(5):  # d^k/dt^k sin(x) = sin(x + k π/2)
        out.append(np.sum(A * W ** k * np.sin(arg + k * np.pi / 2), axis=-1) + (_C[:N] if k == 0 else 0.0))
    return tuple(out)


@pytest.fixture(scope="module", params=["planar_2r_elastic", "flexible_joint"])
def model(request):
    return rd.models.get(request.param)


@pytest.fixture(scope="module")
def dyn(model):
    return rd.dynamics(model)


def test_the_kernel_is_listed_and_takes_n_sized_jets(dyn, model):
    assert "link_inverse_dynamics" in dyn.kernel_names
    N = model.n_links
    r = dyn.link_inverse_dynamics(*[np.zeros(N)] * 5)
    assert r._fields == ("theta", "thetad", "thetadd", "tau")
    assert all(a.shape == (N,) for a in r)
    with pytest.raises(rd.ShapeError):
        dyn.link_inverse_dynamics(*[np.zeros(2 * N)] * 5)


def test_at_rest_the_motors_hold_the_links_against_gravity(model):
    # q̇ = q̈ = ... = 0: θ = q + K⁻¹ g(q), τ = g(q) (the static deflection); with gravity in the plane
    m = model.with_gravity([0.0, -9.81, 0.0])
    d = rd.dynamics(m, backend="casadi")
    N = m.n_links
    q = np.linspace(0.3, -0.4, N)
    g = rd.dynamics(m.robot, backend="casadi").gravity(q)
    assert np.max(np.abs(g)) > 0.05
    r = d.link_inverse_dynamics(q, *[np.zeros(N)] * 4)
    np.testing.assert_allclose(r.theta, q + g / m.stiffness, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(r.tau, g, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(r.thetad, 0.0)
    np.testing.assert_array_equal(r.thetadd, 0.0)


def test_jet_derivatives_equal_central_differences_in_time(dyn, model):
    # central differences of θ(t) and θ̇(t) with step h: truncation error h²/6 |θ⁽³⁾|, |θ⁽⁴⁾|
    # (θ⁽⁴⁾ ≈ q⁽⁴⁾ ≲ 60 rad/s⁴ here: ≲ 4e-9 with h = 2e-5) plus rounding ≈ eps |θ̇| / h (≈ 1e-10):
    # tolerance 2e-8 (measured at h = 1e-4: 2e-8 and 8e-8, falling as h²)
    N = model.n_links
    t = np.linspace(0.0, 3.0, 7)
    h = 2e-5
    r = dyn.link_inverse_dynamics(*jet(t, N))
    rp = dyn.link_inverse_dynamics(*jet(t + h, N))
    rm = dyn.link_inverse_dynamics(*jet(t - h, N))
    np.testing.assert_allclose((rp.theta - rm.theta) / (2 * h), r.thetad, rtol=0, atol=2e-8)
    np.testing.assert_allclose((rp.thetad - rm.thetad) / (2 * h), r.thetadd, rtol=0, atol=2e-8)
    # and the formula's pieces: τ_r = K (θ − q), τ = B_m θ̈ + τ_r, τ_r the rigid inverse dynamics
    q, qd, qdd, _, _ = jet(t, N)
    tau_r = rd.dynamics(model.robot, backend="casadi").inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(model.stiffness * (r.theta - q), tau_r, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(r.tau, model.motor_inertia * r.thetadd + tau_r, rtol=1e-12, atol=1e-10)
    # the 2N inverse dynamics along (q, θ) is (0, τ): the links need no input
    tau2 = dyn.inverse_dynamics(np.hstack([q, r.theta]), np.hstack([qd, r.thetad]), np.hstack([qdd, r.thetadd]))
    np.testing.assert_allclose(tau2[:, :N], 0.0, atol=1e-9)
    np.testing.assert_allclose(tau2[:, N:], r.tau, rtol=1e-12, atol=1e-10)


def test_open_loop_simulation_of_the_computed_torques_tracks_the_link_trajectory(dyn, model):
    # from the computed initial state (q, θ, q̇, θ̇), τ(t) applied open loop; DOP853 at rtol 1e-10:
    # q(t) and θ(t) stay within 1e-8 rad, q̇(t) within 1e-7 rad/s of the trajectory over 2 s
    # (measured: 3e-10 rad and 1e-8 rad/s; the undamped elastic modes are excited only by the
    # integration error)
    N = model.n_links

    def tau_of(t):
        return dyn.link_inverse_dynamics(*[a[0] for a in jet(t, N)]).tau

    def f(t, x):
        return np.concatenate([x[2 * N:], dyn.forward_dynamics(x[:2 * N], x[2 * N:], tau_of(t))])

    r0 = dyn.link_inverse_dynamics(*[a[0] for a in jet(0.0, N)])
    q0, qd0 = jet(0.0, N)[0][0], jet(0.0, N)[1][0]
    x0 = np.concatenate([q0, r0.theta, qd0, r0.thetad])
    ts = np.linspace(0.0, 2.0, 41)
    sol = solve_ivp(f, (0.0, 2.0), x0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=ts)
    assert sol.success
    q_ref, qd_ref = jet(ts, N)[:2]
    theta_ref = dyn.link_inverse_dynamics(*jet(ts, N)).theta
    assert np.max(np.abs(sol.y[:N].T - q_ref)) < 1e-8
    assert np.max(np.abs(sol.y[2 * N:3 * N].T - qd_ref)) < 1e-7
    assert np.max(np.abs(sol.y[N:2 * N].T - theta_ref)) < 1e-8
    # the motors really move differently from the links (the check is not trivially q = θ)
    assert np.max(np.abs(theta_ref - q_ref)) > 1e-4


def test_stiff_joints_give_the_rigid_torque_with_motor_inertia(model):
    # θ − q = K⁻¹ τ_r and τ − τ_rigid = B_m K⁻¹ τ̈_r: both fall as 1/K
    N = model.n_links
    t = np.linspace(0.0, 2.0, 5)
    j = jet(t, N)
    rigid = rd.dynamics(model.rigid_limit(), backend="casadi").inverse_dynamics(*j[:3])
    errors = []
    for scale in (1e4, 1e6):
        r = rd.dynamics(model.with_stiffness(model.stiffness * scale), backend="casadi").link_inverse_dynamics(*j)
        errors.append((np.max(np.abs(r.theta - j[0])), np.max(np.abs(r.tau - rigid))))
    (dth1, dtau1), (dth2, dtau2) = errors
    assert dth2 < 1e-5 and dtau2 < 1e-5 * np.max(np.abs(rigid))
    np.testing.assert_allclose(dth1 / dth2, 100.0, rtol=1e-6)  # exactly 1/K
    np.testing.assert_allclose(dtau1 / dtau2, 100.0, rtol=1e-3)


def test_with_damping_the_kernel_is_refused_by_name():
    m = rd.models.planar_2r_elastic(damping=[0.5, 0.0])
    d = rd.dynamics(m, backend="casadi")
    assert "link_inverse_dynamics" not in d.kernel_names  # so d.build() builds the others
    with pytest.raises(rd.ArgumentError, match=r"planar_2r_elastic.*damping D = \[0.5, 0.0\].*not algebraic"):
        d.link_inverse_dynamics(*[np.zeros(2)] * 5)
    with pytest.raises(rd.ArgumentError, match="with_damping"):
        d.function("link_inverse_dynamics")
    # without damping it is there again
    assert "link_inverse_dynamics" in rd.dynamics(m.with_damping(None), backend="casadi").kernel_names
