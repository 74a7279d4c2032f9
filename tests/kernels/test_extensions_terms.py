"""Motor inertia and static friction inside the kernels (the lecture's extended model)."""

from __future__ import annotations

import numpy as np

import robodyn as rd


def test_motors_and_friction_enter_inverse_and_forward_dynamics(rng):
    rigid = rd.models.puma560()
    n = rigid.n
    I_m = rng.uniform(1e-4, 5e-4, size=n)
    n_r = rng.uniform(20, 100, size=n)
    Gamma = np.diag(n_r)
    Gamma[5, 4] = 0.3 * n_r[5]  # a coupled wrist transmission
    Fv, Fc = rng.uniform(0.5, 2.0, size=n), rng.uniform(0.1, 1.0, size=n)
    robot = rigid.with_motors(I_m, n_r, coupling=Gamma).with_friction(viscous=Fv, coulomb=Fc)
    B_m = Gamma.T @ np.diag(I_m) @ Gamma
    d0, d1 = rd.dynamics(rigid), rd.dynamics(robot)
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-1, 1, size=n) for _ in range(3))
        expected = d0.inverse_dynamics(q, qd, qdd) + B_m @ qdd + Fv * qd + Fc * np.sign(qd)
        np.testing.assert_allclose(d1.inverse_dynamics(q, qd, qdd), expected, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(d1.mass_matrix(q), d0.mass_matrix(q) + B_m, rtol=1e-12)
        np.testing.assert_allclose(d1.forward_dynamics(q, qd, d1.inverse_dynamics(q, qd, qdd)), qdd, atol=1e-8)
        # the constant motor inertia does not contribute to c or S
        np.testing.assert_allclose(d1.coriolis_matrix(q, qd), d0.coriolis_matrix(q, qd), atol=1e-12)
        T = 0.5 * qd @ (d0.mass_matrix(q) + B_m) @ qd
        np.testing.assert_allclose(d1.kinetic_energy(q, qd), T, rtol=1e-12)


def test_stribeck_friction_level(rng):
    robot = rd.models.pendulum().with_friction(viscous=0.2, coulomb=1.0, static=1.5, stribeck_velocity=0.1)
    dyn = rd.dynamics(robot)
    rigid = rd.dynamics(rd.models.pendulum())
    for v in (-0.5, -0.05, 0.0, 0.01, 0.3):
        q, qd, qdd = np.array([0.2]), np.array([v]), np.array([0.0])
        fr = 0.2 * v + (1.0 + 0.5 * np.exp(-((v / 0.1) ** 2))) * np.sign(v)
        np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd) - rigid.inverse_dynamics(q, qd, qdd), [fr], atol=1e-12)
