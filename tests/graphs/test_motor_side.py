"""The motor-side model: kernels in motor coordinates θ_m = Γ q, torques before the gears."""

from __future__ import annotations

import numpy as np

import robodyn as rd


def _dominance(M):
    """Per row: the sum of the off-diagonal magnitudes over the diagonal entry."""
    return (np.abs(M).sum(axis=1) - np.abs(np.diag(M))) / np.diag(M)


def test_motor_side_equals_the_lecture_form_on_the_puma560(rng):
    drives = rd.models.puma560(drives=True)
    n_r = np.asarray(drives.motors.ratio)
    I_m = np.asarray(drives.motors.inertia)
    dyn = rd.dynamics(drives, backend="casadi")
    rigid = rd.dynamics(rd.models.puma560(), backend="casadi")
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, 6) for _ in range(3))
        M_m = dyn.motor_mass_matrix(q)
        m = rigid.mass_matrix(q)
        # (I_m + diag(m_ii / n_ri²)) on the diagonal, m_ij / (n_ri n_rj) off it
        np.testing.assert_allclose(np.diag(M_m), I_m + np.diag(m) / n_r**2, rtol=1e-12)
        np.testing.assert_allclose(M_m - np.diag(np.diag(M_m)), (m - np.diag(np.diag(m))) / np.outer(n_r, n_r),
                                   rtol=1e-12, atol=1e-15)
        # link side = motor side: τ = Γᵀ τ_m
        np.testing.assert_allclose(n_r * dyn.motor_inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd),
                                   rtol=1e-12)

    # large ratios make the motor-side inertia diagonally dominant everywhere, which the rigid
    # link-side M(q) is not (its wrist rows are dominated by the coupling terms)
    qs = rng.uniform(-np.pi, np.pi, (100, 6))
    motor = np.max([_dominance(M) for M in dyn.motor_mass_matrix(qs)], axis=0)
    link = np.max([_dominance(M) for M in rigid.mass_matrix(qs)], axis=0)
    assert np.all(motor < 1.0) and np.all(motor[3:] < 0.1)  # measured 0.28, 0.56, 0.52, 0.03, 0.03, 0.001
    assert np.any(link > 1.0)  # measured up to 8.6 (joint 5)


def test_coupled_transmission(rng):
    robot = rd.models.planar_3r()
    G = np.array([[50.0, 0.0, 0.0], [0.0, 40.0, 0.0], [0.0, 10.0, 30.0]])  # joint 3's motor sees joint 2
    robot = robot.with_motors([1e-4, 1e-4, 5e-5], [50.0, 40.0, 30.0], coupling=G)
    dyn = rd.dynamics(robot, backend="casadi")
    q, qd, qdd = (rng.uniform(-1, 1, 3) for _ in range(3))
    Gi = np.linalg.inv(G)
    np.testing.assert_allclose(dyn.motor_mass_matrix(q), Gi.T @ dyn.mass_matrix(q) @ Gi, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(G.T @ dyn.motor_inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd),
                               rtol=1e-12)


def test_without_motors_the_motor_side_is_the_link_side(rng):
    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, backend="casadi")
    q, qd, qdd = (rng.uniform(-1, 1, 2) for _ in range(3))
    np.testing.assert_array_equal(dyn.motor_mass_matrix(q), dyn.mass_matrix(q))
    np.testing.assert_array_equal(dyn.motor_inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd))
