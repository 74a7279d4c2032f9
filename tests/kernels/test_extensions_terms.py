"""Motor inertia and static friction inside the kernels (the lecture's extended model): the
total inverse dynamics is the rigid one plus B_m q̈ plus the friction torque, each a kernel.
Graphs are checked on CasADi's evaluator (the compiled driver: test_driver.py, test_identities.py),
but for the Stribeck level, compiled as before."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd


@pytest.fixture(scope="module", autouse=True)
def module_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROBODYN_CACHE_DIR", str(tmp_path_factory.mktemp("extensions_cache")))
        yield


@pytest.fixture(scope="module")
def puma():
    """The PUMA 560 without and with coupled motors and viscous + Coulomb friction."""
    rng = np.random.default_rng(5)
    rigid = rd.models.puma560()
    n = rigid.n
    I_m = rng.uniform(1e-4, 5e-4, size=n)
    n_r = rng.uniform(20, 100, size=n)
    Gamma = np.diag(n_r)
    Gamma[5, 4] = 0.3 * n_r[5]  # a coupled wrist transmission
    Fv, Fc = rng.uniform(0.5, 2.0, size=n), rng.uniform(0.1, 1.0, size=n)
    robot = rigid.with_motors(I_m, n_r, coupling=Gamma).with_friction(viscous=Fv, coulomb=Fc)
    return rigid, robot, Gamma.T @ np.diag(I_m) @ Gamma, Fv, Fc


def test_motors_and_friction_enter_inverse_and_forward_dynamics(puma, rng):
    rigid, robot, B_m, Fv, Fc = puma
    n = rigid.n
    d0, d1 = rd.dynamics(rigid, backend="casadi"), rd.dynamics(robot, backend="casadi")
    q, qd, qdd = (rng.uniform(-1, 1, size=(3, n)) for _ in range(3))
    friction = Fv * qd + Fc * np.sign(qd)
    expected = d0.inverse_dynamics(q, qd, qdd) + qdd @ B_m.T + friction
    np.testing.assert_allclose(d1.inverse_dynamics(q, qd, qdd), expected, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(d1.friction_torque(qd), friction, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(d1.rigid_inverse_dynamics(q, qd, qdd), d0.inverse_dynamics(q, qd, qdd), rtol=1e-14)
    np.testing.assert_allclose(
        d1.inverse_dynamics(q, qd, qdd),
        d1.rigid_inverse_dynamics(q, qd, qdd) + qdd @ B_m.T + d1.friction_torque(qd), rtol=1e-13, atol=1e-12,
    )
    np.testing.assert_allclose(d1.mass_matrix(q), d0.mass_matrix(q) + B_m, rtol=1e-12)
    np.testing.assert_allclose(d1.forward_dynamics(q, qd, d1.inverse_dynamics(q, qd, qdd)), qdd, atol=1e-8)
    # the constant motor inertia does not contribute to c, g or S; friction neither
    np.testing.assert_allclose(d1.coriolis_matrix(q, qd), d0.coriolis_matrix(q, qd), atol=1e-12)
    np.testing.assert_allclose(d1.coriolis(q, qd), d0.coriolis(q, qd), atol=1e-12)
    np.testing.assert_allclose(d1.gravity(q), d0.gravity(q), atol=1e-12)
    T = 0.5 * np.einsum("bi,bij,bj->b", qd, d0.mass_matrix(q) + B_m, qd)
    np.testing.assert_allclose(d1.kinetic_energy(q, qd), T, rtol=1e-12)


def test_no_friction_gives_exact_zeros(rng):
    dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    np.testing.assert_array_equal(dyn.friction_torque(rng.normal(size=(4, 2))), 0.0)
    q, qd, qdd = rng.normal(size=(3, 2))
    np.testing.assert_array_equal(dyn.rigid_inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd))


def test_stribeck_friction_level():
    robot = rd.models.pendulum().with_friction(viscous=0.2, coulomb=1.0, static=1.5, stribeck_velocity=0.1)
    dyn = rd.dynamics(robot)
    rigid = rd.dynamics(rd.models.pendulum())
    for v in (-0.5, -0.05, 0.0, 0.01, 0.3):
        q, qd, qdd = np.array([0.2]), np.array([v]), np.array([0.0])
        fr = 0.2 * v + (1.0 + 0.5 * np.exp(-((v / 0.1) ** 2))) * np.sign(v)
        np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd) - rigid.inverse_dynamics(q, qd, qdd), [fr], atol=1e-12)
        np.testing.assert_allclose(dyn.friction_torque(qd), [fr], atol=1e-15)


def test_time_scaling_law_with_friction_apart(puma, rng):
    """τ at q̇/k, q̈/k² = (τ − g − τ_f(q̇))/k² + g + τ_f(q̇/k): friction does not scale as 1/k²,
    so it must be taken out with its own kernel (the law without it is wrong here)."""
    _, robot, *_ = puma
    dyn = rd.dynamics(robot, backend="casadi")
    q, qd, qdd = (rng.uniform(-1, 1, size=(5, 6)) for _ in range(3))
    tau = dyn.inverse_dynamics(q, qd, qdd)
    g, f = dyn.gravity(q), dyn.friction_torque(qd)
    for k in (0.5, 2.0, 3.0):
        scaled = dyn.inverse_dynamics(q, qd / k, qdd / k**2)
        law = (tau - g - f) / k**2 + g + dyn.friction_torque(qd / k)
        np.testing.assert_allclose(scaled, law, rtol=1e-11, atol=1e-11)
        assert np.abs(scaled - ((tau - g) / k**2 + g)).max() > 0.1  # the rigid law alone misses friction


def test_smooth_variant_for_ad(rng):
    """smoothing=ε: tanh(q̇/ε) for sgn(q̇) in every kernel; the exact kernels are unchanged."""
    Fc, eps = np.array([1.0, 0.6]), 0.02
    robot = rd.models.planar_2r().with_friction(viscous=[0.1, 0.2], coulomb=Fc)
    exact = rd.dynamics(robot, backend="casadi")
    smooth = rd.dynamics(robot, backend="casadi", smoothing=eps)
    assert smooth.smoothing == eps and exact.smoothing is None
    q, qdd = rng.normal(size=(2, 2))
    qd = np.array([0.01, -0.03])
    ref = np.array([0.1, 0.2]) * qd + Fc * np.tanh(qd / eps)
    np.testing.assert_allclose(smooth.friction_torque(qd), ref, rtol=1e-14)
    np.testing.assert_allclose(
        smooth.inverse_dynamics(q, qd, qdd), exact.rigid_inverse_dynamics(q, qd, qdd) + ref, rtol=1e-13
    )
    tau = smooth.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(smooth.forward_dynamics(q, qd, tau), qdd, rtol=1e-9, atol=1e-10)
    far = np.array([0.5, -0.4])  # |q̇| > 11 ε: the two variants agree to 1e-9 of the level
    np.testing.assert_allclose(smooth.friction_torque(far), exact.friction_torque(far), rtol=0, atol=1e-9)
    import casadi as ca

    graph = str(smooth.function("inverse_dynamics")(ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("qdd", 2)))
    assert "tanh" in graph and "sign" not in graph  # the smooth graph for IPOPT: no sgn left in it
    assert "sign" in str(exact.function("friction_torque")(ca.SX.sym("qd", 2)))


def test_forward_dynamics_at_rest_applies_no_coulomb_torque(rng):
    """sgn(0) = 0 (documented): at q̇ = 0 forward dynamics is that of the robot without
    Coulomb friction, for the exact and the smooth variant; no stiction."""
    robot = rd.models.planar_2r().with_friction(coulomb=[5.0, 5.0], static=[8.0, 8.0], stribeck_velocity=0.1)
    rigid = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    q, tau, rest = rng.normal(size=2), np.array([0.5, -0.5]), np.zeros(2)  # |τ − g| may be < F_C
    for dyn in (rd.dynamics(robot, backend="casadi"), rd.dynamics(robot, backend="casadi", smoothing=1e-3)):
        np.testing.assert_array_equal(dyn.friction_torque(rest), 0.0)
        np.testing.assert_allclose(dyn.forward_dynamics(q, rest, tau), rigid.forward_dynamics(q, rest, tau), rtol=1e-13)
