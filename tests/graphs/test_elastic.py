"""Kernels of the elastic-joint robot (2N coordinates, N inputs): structure, identities, energy
balance, the stiff limit, and the compiled backend against CasADi's evaluator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robodyn as rd
from robodyn.graphs.registry import ELASTIC_REGISTRY, REGISTRY

K = np.array([300.0, 150.0])
B = np.array([0.05, 0.04])
D = np.array([0.2, 0.1])


@pytest.fixture(scope="module")
def arm():
    return rd.models.planar_2r()


@pytest.fixture(scope="module")
def elastic(arm):
    return rd.ElasticJointRobot(arm, K, B, damping=D)


@pytest.fixture(scope="module")
def dyn(elastic):
    return rd.dynamics(elastic, backend="casadi")


@pytest.fixture(scope="module")
def rigid(arm):
    return rd.dynamics(arm, backend="casadi")


def states(rng, n_samples=5):
    return rng.uniform(-1.5, 1.5, (n_samples, 4)), rng.uniform(-2.0, 2.0, (n_samples, 4))


# --------------------------------------------------------------------------- the registry
def test_the_elastic_kernels_and_their_sizes(dyn):
    assert dyn.kernel_names == ("mass_matrix", "coriolis", "gravity", "elastic_torque", "friction_torque",
                                "coriolis_matrix", "inverse_dynamics", "forward_dynamics", "kinetic_energy",
                                "potential_energy",  # (link_inverse_dynamics: not with damping)
                                "velocity_state_equations", "momentum_state_equations", "state_jacobians",
                                "inverse_dynamics_derivatives", "forward_dynamics_derivatives")
    dims = dyn.terms.dims
    assert (dims.n, dims.n_u) == (4, 2)
    assert ELASTIC_REGISTRY["forward_dynamics"].input_sizes_for(dims) == (4, 4, 2)
    assert REGISTRY["forward_dynamics"].input_sizes_for(dims) == (4, 4, 4)  # the rigid entry is untouched
    with pytest.raises(rd.ShapeError):
        dyn.forward_dynamics(np.zeros(4), np.zeros(4), np.zeros(4))  # τ has N = 2 entries
    with pytest.raises(rd.ArgumentError):
        dyn.kernel("fk")


def test_the_method_docstrings_come_from_the_elastic_specs(dyn):
    assert "tau : array_like, shape (..., n_u)" in type(dyn).forward_dynamics.__doc__
    assert "zero on the link rows" not in type(dyn).gravity.__doc__
    assert "the elastic torque is NOT included" in type(dyn).gravity.__doc__


# --------------------------------------------------------------------------- block structure
def test_mass_matrix_is_blockdiag_of_m_and_bm(dyn, rigid, rng):
    q2, _ = states(rng)
    M2 = dyn.mass_matrix(q2)
    np.testing.assert_allclose(M2[:, :2, :2], rigid.mass_matrix(q2[:, :2]), rtol=1e-14, atol=1e-14)
    assert np.all(M2[:, :2, 2:] == 0.0) and np.all(M2[:, 2:, :2] == 0.0)
    assert np.all(M2[:, 2:, 2:] == np.diag(B))


def test_coriolis_gravity_and_elastic_torque(dyn, rigid, rng):
    q2, qd2 = states(rng)
    q, th, qd, thd = q2[:, :2], q2[:, 2:], qd2[:, :2], qd2[:, 2:]
    c, g = dyn.coriolis(q2, qd2), dyn.gravity(q2)
    np.testing.assert_allclose(c[:, :2], rigid.coriolis(q, qd), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(g[:, :2], rigid.gravity(q), rtol=1e-13, atol=1e-13)
    assert np.all(c[:, 2:] == 0.0) and np.all(g[:, 2:] == 0.0)
    e = K * (q - th) + D * (qd - thd)
    np.testing.assert_allclose(dyn.elastic_torque(q2, qd2), np.hstack([e, -e]), rtol=1e-14, atol=1e-13)
    S = dyn.coriolis_matrix(q2, qd2)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", S, qd2), c, rtol=1e-12, atol=1e-12)
    assert np.all(S[:, 2:, :] == 0.0) and np.all(S[:, :, 2:] == 0.0)


def test_inverse_dynamics_is_the_sum_of_the_terms(dyn, rng):
    q2, qd2 = states(rng)
    qdd2 = rng.uniform(-3.0, 3.0, (5, 4))
    expected = (np.einsum("bij,bj->bi", dyn.mass_matrix(q2), qdd2) + dyn.coriolis(q2, qd2) + dyn.gravity(q2)
                + dyn.elastic_torque(q2, qd2))
    np.testing.assert_allclose(dyn.inverse_dynamics(q2, qd2, qdd2), expected, rtol=1e-12, atol=1e-11)


def test_forward_dynamics_is_a_motion_with_zero_link_forces(dyn, rng):
    q2, qd2 = states(rng)
    tau = rng.uniform(-5.0, 5.0, (5, 2))
    qdd2 = dyn.forward_dynamics(q2, qd2, tau)
    f = dyn.inverse_dynamics(q2, qd2, qdd2)
    np.testing.assert_allclose(f[:, :2], 0.0, atol=1e-10)  # no input acts on the links
    np.testing.assert_allclose(f[:, 2:], tau, rtol=1e-12, atol=1e-11)  # the motor torques on θ


def test_gravity_plus_elastic_torque_is_the_gradient_of_u(dyn, rng):
    q2, _ = states(rng, 3)
    h = 1e-6  # central differences: error O(h²) ≈ 1e-12 relative, rounding ≈ 1e-10
    for x in q2:
        grad = np.array([(dyn.potential_energy(x + h * e) - dyn.potential_energy(x - h * e)) / (2 * h)
                         for e in np.eye(4)])
        np.testing.assert_allclose(grad, dyn.gravity(x) + dyn.elastic_torque(x, np.zeros(4)), rtol=1e-7, atol=1e-7)


def test_energies(dyn, rigid, rng):
    q2, qd2 = states(rng)
    T = dyn.kinetic_energy(q2, qd2)
    np.testing.assert_allclose(T, 0.5 * np.einsum("bi,bij,bj->b", qd2, dyn.mass_matrix(q2), qd2), rtol=1e-12)
    np.testing.assert_allclose(T - 0.5 * np.sum(B * qd2[:, 2:] ** 2, axis=1),
                               rigid.kinetic_energy(q2[:, :2], qd2[:, :2]), rtol=1e-12)
    d = q2[:, :2] - q2[:, 2:]
    np.testing.assert_allclose(dyn.potential_energy(q2) - 0.5 * np.sum(K * d**2, axis=1),
                               rigid.potential_energy(q2[:, :2]), rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------- simulation
def _rhs(dyn, tau):
    def f(t, x):
        return np.concatenate([x[4:], dyn.forward_dynamics(x[:4], x[4:], tau(t))])
    return f


def test_energy_is_conserved_without_input_and_damping(elastic):
    dyn = rd.dynamics(elastic.with_damping(None), backend="casadi")
    x0 = np.array([0.4, -0.7, 0.2, -0.3, 1.0, -0.5, 0.0, 2.0])
    sol = solve_ivp(_rhs(dyn, lambda t: np.zeros(2)), (0.0, 3.0), x0, method="DOP853", rtol=1e-12, atol=1e-12,
                    dense_output=False, t_eval=np.linspace(0.0, 3.0, 61))
    assert sol.success
    q2, qd2 = sol.y[:4].T, sol.y[4:].T
    E = dyn.kinetic_energy(q2, qd2) + dyn.potential_energy(q2)
    assert abs(E[0]) > 1.0  # a scale for the relative error
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-8
    assert np.ptp(q2[:, 0] - q2[:, 2]) > 0.01  # the springs did work: energy moved between the terms


def test_damping_dissipates_exactly_its_power(dyn):
    """E(0) − E(t) = ∫ (q̇ − θ̇)ᵀ D (q̇ − θ̇) dt, the dissipated energy integrated alongside."""
    def f(t, x):
        dx = x[4:6] - x[6:8]
        return np.concatenate([_rhs(dyn, lambda t: np.zeros(2))(t, x[:8]), [dx @ (D * dx)]])

    x0 = np.array([0.4, -0.7, 0.2, -0.3, 1.0, -0.5, 0.0, 2.0, 0.0])
    sol = solve_ivp(f, (0.0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, 2, 21))
    assert sol.success
    q2, qd2, W = sol.y[:4].T, sol.y[4:8].T, sol.y[8]
    E = dyn.kinetic_energy(q2, qd2) + dyn.potential_energy(q2)
    assert W[-1] > 0.1 * abs(E[0])  # a real loss
    np.testing.assert_allclose(E[0] - E, W, rtol=0, atol=1e-8 * abs(E[0]))


@pytest.mark.slow
def test_stiff_joints_track_the_rigid_robot_with_motor_inertia(arm):
    """K → ∞: the links of the elastic model follow the rigid ``(M + B_m) q̈ + c + g = τ``; the
    difference shrinks like 1/K (started at the static deflection θ = q + K⁻¹ g(q), at rest)."""
    rigid = rd.dynamics(rd.ElasticJointRobot(arm, 1.0, B).rigid_limit(), backend="casadi")
    q0 = np.array([0.3, 0.5])
    g0 = rigid.gravity(q0)

    def tau(t):
        return g0 + np.array([2.0, 1.0]) * np.sin(3.0 * t)

    t_eval = np.linspace(0.0, 1.0, 11)
    ref = solve_ivp(lambda t, x: np.concatenate([x[2:], rigid.forward_dynamics(x[:2], x[2:], tau(t))]),
                    (0.0, 1.0), np.concatenate([q0, np.zeros(2)]), method="DOP853", rtol=1e-11, atol=1e-11,
                    t_eval=t_eval)
    assert np.ptp(ref.y[0]) > 0.05  # the arm moves
    errors = []
    for k in (1e3, 1e4, 1e5):
        e = rd.ElasticJointRobot(arm, k, B)
        dyn = rd.dynamics(e, backend="casadi")
        x0 = np.concatenate([q0, q0 + g0 / k, np.zeros(4)])
        sol = solve_ivp(_rhs(dyn, tau), (0.0, 1.0), x0, method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t_eval)
        assert sol.success
        errors.append(np.max(np.abs(sol.y[:2] - ref.y[:2])))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3
    assert 8.0 < errors[0] / errors[1] < 12.0 and 8.0 < errors[1] / errors[2] < 12.0  # first order in 1/K


# --------------------------------------------------------------------------- backends
@pytest.mark.compiler
def test_compiled_kernels_equal_casadi_evaluator(elastic, backend, rng, tmp_path, monkeypatch):
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    ref = rd.dynamics(elastic, backend="casadi")
    dyn = rd.dynamics(elastic, backend=backend)
    assert dyn.backend == backend
    q2, qd2 = states(rng)
    qdd2, tau = rng.uniform(-3, 3, (5, 4)), rng.uniform(-5, 5, (5, 2))
    args = {"mass_matrix": (q2,), "coriolis": (q2, qd2), "gravity": (q2,), "elastic_torque": (q2, qd2),
            "friction_torque": (qd2,), "coriolis_matrix": (q2, qd2), "inverse_dynamics": (q2, qd2, qdd2),
            "forward_dynamics": (q2, qd2, tau), "kinetic_energy": (q2, qd2), "potential_energy": (q2,)}
    state_space = {"velocity_state_equations", "momentum_state_equations", "state_jacobians",
                   "inverse_dynamics_derivatives", "forward_dynamics_derivatives"}  # tests/uses/test_state_space.py
    assert set(args) == set(dyn.kernel_names) - state_space
    for name, a in args.items():
        np.testing.assert_allclose(getattr(dyn, name)(*a), getattr(ref, name)(*a), rtol=1e-12, atol=1e-12,
                                   err_msg=name)
        np.testing.assert_allclose(getattr(dyn, name)(*(x[0] for x in a)), getattr(ref, name)(*a)[0],
                                   rtol=1e-12, atol=1e-12, err_msg=name)  # single samples (fast path)
