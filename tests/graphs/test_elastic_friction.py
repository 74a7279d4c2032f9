"""Friction on elastic joints: the robot's friction acts on the motor side, τ_f(θ̇) on the θ rows,
in every kernel (forward and inverse dynamics, along a link trajectory), with its energy loss,
the stiff limit (the rigid robot with the same friction), smoothing, and the YAML round trip."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robodyn as rd

K = np.array([800.0, 500.0])
B = np.array([0.3, 0.1])
FV, FC = np.array([0.4, 0.25]), np.array([[0.6, 0.5], [0.3, 0.35]])  # (F_C+, F_C−) per joint


@pytest.fixture(scope="module")
def arm():
    return rd.models.planar_2r().with_friction(viscous=FV, coulomb=FC)


@pytest.fixture(scope="module")
def model(arm):
    return rd.ElasticJointRobot(arm, K, B)


@pytest.fixture(scope="module")
def dyn(model):
    return rd.dynamics(model, backend="casadi")


def test_the_friction_kernel_is_the_robots_at_the_motor_velocities(dyn, arm, rng):
    rigid = rd.dynamics(arm, backend="casadi")
    qd2 = rng.uniform(-2.0, 2.0, (6, 4))
    f = dyn.friction_torque(qd2)
    np.testing.assert_array_equal(f[:, :2], 0.0)
    np.testing.assert_allclose(f[:, 2:], rigid.friction_torque(qd2[:, 2:]), rtol=1e-14, atol=1e-15)
    # by hand for one sample: F_V θ̇ + F_C± sgn(θ̇)
    th = np.array([0.7, -0.2])
    np.testing.assert_allclose(dyn.friction_torque(np.r_[5.0, -5.0, th])[2:],
                               FV * th + np.array([FC[0, 0], -FC[1, 1]]), rtol=1e-14)


def test_forward_and_inverse_dynamics_carry_it_on_the_motor_rows(dyn, model, rng):
    frictionless = rd.dynamics(rd.ElasticJointRobot(model.robot.with_friction(viscous=0.0), K, B), backend="casadi")
    q2, qd2 = rng.uniform(-1.0, 1.0, (5, 4)), rng.uniform(-2.0, 2.0, (5, 4))
    tau = rng.uniform(-10.0, 10.0, (5, 2))
    qdd = dyn.forward_dynamics(q2, qd2, tau)
    np.testing.assert_allclose(dyn.inverse_dynamics(q2, qd2, qdd), np.hstack([np.zeros((5, 2)), tau]),
                               rtol=1e-12, atol=1e-11)
    ref = frictionless.forward_dynamics(q2, qd2, tau)
    np.testing.assert_allclose(qdd[:, :2], ref[:, :2], rtol=1e-13, atol=1e-12)  # the links do not feel it
    np.testing.assert_allclose(qdd[:, 2:], ref[:, 2:] - dyn.friction_torque(qd2)[:, 2:] / B, rtol=1e-12, atol=1e-11)


def test_the_power_balance_holds_with_friction(dyn, rng):
    """dE/dt = θ̇ᵀ τ − θ̇ᵀ τ_f(θ̇) along the forward dynamics (no damping), E = T + U: dE/dt by
    central differences along ẋ (x ± h ẋ, h = 1e-6: error ≈ h² |d³E/ds³| / 6 + eps |E| / h, measured
    ≤ 1e-6 W for powers of 1-20 W, the cubic terms of T in q̇ and s being large here)."""
    h = 1e-6
    q2, qd2 = rng.uniform(-1.0, 1.0, (8, 4)), rng.uniform(-2.0, 2.0, (8, 4))
    tau = rng.uniform(-10.0, 10.0, (8, 2))
    qdd2 = dyn.forward_dynamics(q2, qd2, tau)

    def energy(s):
        return dyn.kinetic_energy(q2 + s * qd2, qd2 + s * qdd2) + dyn.potential_energy(q2 + s * qd2)

    dE = (energy(h) - energy(-h)) / (2 * h)
    thd = qd2[:, 2:]
    loss = np.sum(thd * dyn.friction_torque(qd2)[:, 2:], axis=1)
    assert np.min(loss) > 0.1  # friction only takes energy out
    np.testing.assert_allclose(dE, np.sum(thd * tau, axis=1) - loss, rtol=1e-6, atol=1e-6)


def _jet(t):
    a, w, p = np.array([0.3, 0.25]), np.array([2.0, 3.0]), np.array([0.1, 0.5])
    t = np.asarray(t, float)[..., None]
    return tuple(a * w ** k * np.sin(w * t + p + k * np.pi / 2) + (0.2 if k == 0 else 0.0) for k in range(5))


def test_link_inverse_dynamics_adds_the_friction_at_the_motor_velocity(dyn, model):
    t = np.linspace(0.0, 2.0, 9)
    r = dyn.link_inverse_dynamics(*_jet(t))
    plain = rd.dynamics(rd.ElasticJointRobot(rd.models.planar_2r(), K, B), backend="casadi").link_inverse_dynamics(*_jet(t))
    np.testing.assert_array_equal(r.theta, plain.theta)  # the link side is untouched
    rigid = rd.dynamics(model.robot, backend="casadi")
    np.testing.assert_allclose(r.tau - plain.tau, rigid.friction_torque(r.thetad), rtol=1e-13, atol=1e-13)
    assert np.min(r.thetad[:, 0]) < 0.0 < np.max(r.thetad[:, 0])  # the Coulomb level changes sign


def test_open_loop_simulation_with_friction_tracks_the_link_trajectory(dyn):
    # the computed τ(t) holds the same sgn(θ̇) jumps as the forward dynamics, so they cancel along
    # the trajectory: q(t) is tracked to 1e-8 rad over 2 s (DOP853, rtol 1e-10; measured 4e-12)
    def f(t, x):
        tau = dyn.link_inverse_dynamics(*[a for a in _jet(t)]).tau
        return np.concatenate([x[4:], dyn.forward_dynamics(x[:4], x[4:], tau)])

    r0 = dyn.link_inverse_dynamics(*_jet(0.0))
    j0 = _jet(0.0)
    x0 = np.concatenate([j0[0], r0.theta, j0[1], r0.thetad])
    ts = np.linspace(0.0, 2.0, 21)
    sol = solve_ivp(f, (0.0, 2.0), x0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=ts)
    assert sol.success
    assert np.max(np.abs(sol.y[:2].T - _jet(ts)[0])) < 1e-8


def test_stiff_joints_give_the_rigid_robot_with_its_friction(model):
    j = _jet(np.linspace(0.0, 2.0, 5))
    rigid = rd.dynamics(model.rigid_limit(), backend="casadi").inverse_dynamics(*j[:3])  # friction at q̇
    stiff = rd.dynamics(model.with_stiffness(K * 1e7), backend="casadi").link_inverse_dynamics(*j)
    # (away from q̇_i = 0, where θ̇ and q̇ could lie on both sides: not in these samples)
    assert np.min(np.abs(j[1])) > 1e-2
    np.testing.assert_allclose(stiff.tau, rigid, rtol=1e-6, atol=1e-6)


def test_smoothing_reaches_the_elastic_friction(model):
    eps = 0.05
    d = rd.dynamics(model, backend="casadi", smoothing=eps)
    th = np.array([0.01, -0.02])
    f = d.friction_torque(np.r_[0.0, 0.0, th])[2:]
    up, down = FC[:, 0], FC[:, 1]
    s = np.tanh(th / eps)
    np.testing.assert_allclose(f, FV * th + (0.5 * (up + down) + 0.5 * (up - down) * s) * s, rtol=1e-13)


def test_an_elastic_robot_with_friction_round_trips_through_yaml(model):
    back = rd.robot_from_yaml(rd.robot_to_yaml(model))
    assert isinstance(back, rd.ElasticJointRobot) and back.fingerprint() == model.fingerprint()
    np.testing.assert_array_equal(back.robot.friction.coulomb, model.robot.friction.coulomb)
