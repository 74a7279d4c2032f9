"""Physics identities of the numeric kernels, on built-in and URDF robots, both backends."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from tests._peers import pin_model, robot_from_pin


def _robots():
    return {
        "planar_2r": lambda: rd.models.planar_2r(),
        "puma560": lambda: rd.models.puma560(),
        "stanford_arm": lambda: rd.models.stanford_arm(),
        "ur5": lambda: robot_from_pin(pin_model("ur_description/urdf/ur5_robot.urdf"), "ur5"),
    }


@pytest.fixture(params=sorted(_robots()))
def robot(request):
    return _robots()[request.param]()


def states(rng, n, k=5):
    return rng.uniform(-1.5, 1.5, size=(k, n)), rng.uniform(-2, 2, size=(k, n)), rng.uniform(-3, 3, size=(k, n))


def test_tau_is_M_qdd_plus_c_plus_g(robot, rng, backend):
    dyn = rd.dynamics(robot, backend=backend)
    q, qd, qdd = states(rng, robot.n)
    lhs = dyn.inverse_dynamics(q, qd, qdd)
    rhs = np.einsum("...ij,...j->...i", dyn.mass_matrix(q), qdd) + dyn.coriolis(q, qd) + dyn.gravity(q)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)


def test_forward_of_inverse_is_identity(robot, rng, backend):
    dyn = rd.dynamics(robot, backend=backend)
    q, qd, qdd = states(rng, robot.n)
    np.testing.assert_allclose(dyn.forward_dynamics(q, qd, dyn.inverse_dynamics(q, qd, qdd)), qdd, rtol=1e-8, atol=1e-8)


def test_mass_matrix_symmetric_positive_definite(robot, rng):
    M = rd.dynamics(robot).mass_matrix(rng.uniform(-3, 3, size=(50, robot.n)))
    np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_Mdot_minus_2S_is_skew(robot, rng):
    """Ṁ by central differences along q̇ (h = 1e-6, tolerance 1e-8 relative to max |Ṁ|)."""
    dyn = rd.dynamics(robot)
    q, qd, _ = states(rng, robot.n)
    h = 1e-6
    Mdot = (dyn.mass_matrix(q + h * qd) - dyn.mass_matrix(q - h * qd)) / (2 * h)
    N = Mdot - 2 * dyn.coriolis_matrix(q, qd)
    np.testing.assert_allclose(N, -np.swapaxes(N, -1, -2), atol=1e-8 * max(1.0, np.abs(Mdot).max()))
    # and S factorizes c
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", dyn.coriolis_matrix(q, qd), qd), dyn.coriolis(q, qd), atol=1e-10)


def test_coriolis_vanishes_at_rest(robot, rng):
    dyn = rd.dynamics(robot)
    q = rng.uniform(-3, 3, size=(10, robot.n))
    np.testing.assert_array_equal(dyn.coriolis(q, np.zeros(robot.n)), 0.0)


def test_kinetic_energy_is_half_qd_M_qd(robot, rng):
    dyn = rd.dynamics(robot)
    q, qd, _ = states(rng, robot.n)
    T = 0.5 * np.einsum("...i,...ij,...j->...", qd, dyn.mass_matrix(q), qd)
    np.testing.assert_allclose(dyn.kinetic_energy(q, qd), T, rtol=1e-12)


def test_gravity_is_gradient_of_potential(robot, rng):
    """g = ∂U/∂q by central differences (h = 1e-6, tolerance 1e-6)."""
    dyn = rd.dynamics(robot)
    q = rng.uniform(-2, 2, size=robot.n)
    h = 1e-6
    grad = [(dyn.potential_energy(q + h * e) - dyn.potential_energy(q - h * e)) / (2 * h) for e in np.eye(robot.n)]
    np.testing.assert_allclose(dyn.gravity(q), grad, atol=1e-8 * max(1.0, np.abs(grad).max()))


def test_power_balance_along_a_motion(robot, rng):
    """d(T + U)/dt = q̇ᵀ τ along q(t) = a + b t + c t² + d sin(3t) (central differences, h = 1e-5)."""
    dyn = rd.dynamics(robot)
    a, b, c, d = (rng.uniform(-1, 1, size=robot.n) for _ in range(4))
    t = np.linspace(0.0, 1.0, 21)[:, None]
    h = 1e-5

    def state(t):
        return a + b * t + c * t**2 + d * np.sin(3 * t), b + 2 * c * t + 3 * d * np.cos(3 * t), 2 * c - 9 * d * np.sin(3 * t)

    def energy(t):
        q, qd, _ = state(t)
        return dyn.kinetic_energy(q, qd) + dyn.potential_energy(q)

    dE = (energy(t + h) - energy(t - h)) / (2 * h)
    q, qd, qdd = state(t)
    power = np.einsum("ti,ti->t", qd, dyn.inverse_dynamics(q, qd, qdd))
    np.testing.assert_allclose(dE, power, rtol=1e-6, atol=1e-6 * np.abs(power).max())


def test_compiled_equals_in_process(robot, rng):
    from robodyn.kernels.build import compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    a, b = rd.dynamics(robot, backend="compiled"), rd.dynamics(robot, backend="casadi")
    q, qd, qdd = states(rng, robot.n)
    for name, args in [
        ("inverse_dynamics", (q, qd, qdd)), ("mass_matrix", (q,)), ("coriolis_matrix", (q, qd)),
        ("forward_dynamics", (q, qd, qdd)), ("jacobian", (q,)), ("kinetic_energy", (q, qd)),
    ]:
        x, y = getattr(a, name)(*args), getattr(b, name)(*args)
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(y).max()))


def test_planar_2r_closed_form(rng):
    p = dict(l1=0.9, l2=0.7, lc1=0.4, lc2=0.3, m1=2.0, m2=1.5, I1=0.1, I2=0.07)
    robot = rd.models.planar_2r(**p)
    dyn = rd.dynamics(robot)
    g0 = 9.81
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, size=2), rng.uniform(-2, 2, size=2)
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        m11 = p["I1"] + p["I2"] + p["m1"] * p["lc1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2 + 2 * p["l1"] * p["lc2"] * c2)
        m12 = p["I2"] + p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2)
        m22 = p["I2"] + p["m2"] * p["lc2"] ** 2
        np.testing.assert_allclose(dyn.mass_matrix(q), [[m11, m12], [m12, m22]], rtol=1e-12)
        h = p["m2"] * p["l1"] * p["lc2"] * s2
        np.testing.assert_allclose(dyn.coriolis(q, qd), [-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2], atol=1e-12)
        g1 = (p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * g0 * np.cos(q[0]) + p["m2"] * p["lc2"] * g0 * np.cos(q.sum())
        g2 = p["m2"] * p["lc2"] * g0 * np.cos(q.sum())
        np.testing.assert_allclose(dyn.gravity(q), [g1, g2], atol=1e-12)


def test_aba_graph_agrees_with_ldlt_kernel(robot, rng):
    """The two forward-dynamics algorithms (ABA, CRBA + LDLᵀ) give the same q̈."""
    import casadi as ca

    from robodyn.graphs.forward import aba

    n = robot.n
    q, qd, tau = (ca.SX.sym(s, n) for s in ("q", "qd", "tau"))
    f = ca.Function("f", [q, qd, tau], [aba(robot, q, qd, tau)])
    dyn = rd.dynamics(robot)
    Q, V, T = states(rng, n, k=3)
    for k in range(3):
        ref = dyn.forward_dynamics(Q[k], V[k], T[k])
        np.testing.assert_allclose(np.asarray(f(Q[k], V[k], T[k])).ravel(), ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
