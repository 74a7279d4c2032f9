"""Derivative kernels against central finite differences of the kernels they differentiate.

Step h = 1e-6 (central differences: truncation error O(h²) ≈ 1e-12, rounding ≈ 1e-16 |τ| / h);
tolerance 1e-7 relative to the largest entry of the Jacobian (absolute floor: 1e-7). Graphs are
checked on CasADi's evaluator (the compiled driver is checked on them once, on the 2R, and
generically in test_driver.py); the finite-difference states are evaluated as one batch.
The friction cases lie away from q̇ = 0 (|q̇_i| ≥ 0.3 rad/s, steps 1e-6): the exact sgn has no
derivative at 0; its smooth variant is checked at 0 too.
"""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd

H = 1e-6
TOL = 1e-7


def fd_jacobian(f, args, k, h=H):
    """∂f/∂args[k] ``(m, n)`` by central differences, all 2n perturbed states in one batch."""
    x = args[k]
    n = x.shape[0]
    E = np.eye(n) * h
    batch = [np.broadcast_to(a, (2 * n, a.shape[0])).copy() for a in args]
    batch[k] = np.concatenate([x + E, x - E])
    out = f(*batch)
    return ((out[:n] - out[n:]) / (2 * h)).T


def close(a, b, tol=TOL):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def extended(robot, rng, *, stribeck=True):
    """``robot`` with coupled motors and viscous, Coulomb (and Stribeck) friction."""
    n = robot.n
    G = np.diag(rng.uniform(20, 80, size=n))
    if n > 1:
        G[-1, -2] = 0.4 * G[-1, -1]
    kw = dict(static=rng.uniform(1.0, 2.0, size=n), stribeck_velocity=0.5) if stribeck else {}
    return robot.with_motors(rng.uniform(1e-4, 4e-4, size=n), np.diag(G), coupling=G).with_friction(
        viscous=rng.uniform(0.2, 1.0, size=n), coulomb=rng.uniform(0.1, 0.8, size=n), **kw
    )


def away_from_rest(rng, n):
    return rng.choice([-1.0, 1.0], size=n) * rng.uniform(0.3, 2.0, size=n)


ROBOTS = {
    "planar_2r": lambda rng: rd.models.planar_2r(),
    "stanford_arm": lambda rng: rd.models.stanford_arm(),
    "puma560 + motors + friction": lambda rng: extended(rd.models.puma560(), rng),
    "parallelogram (closed form)": lambda rng: rd.models.parallelogram(),
}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def dyn(request):
    return rd.dynamics(ROBOTS[request.param](np.random.default_rng(7)), backend="casadi")


@pytest.mark.parametrize("kernel, tol", [("inverse_dynamics", TOL), ("forward_dynamics", 1e-6)])
def test_derivative_kernels_are_the_jacobians_of_their_kernel(dyn, kernel, tol, rng):
    """Each output k of ``<kernel>_derivatives`` is ∂<kernel>/∂(input k): (q, q̇, q̈) or (q, q̇, τ)."""
    f = getattr(dyn, kernel)
    for _ in range(2):
        q, x = rng.uniform(-2, 2, size=(2, dyn.n))
        args = [q, away_from_rest(rng, dyn.n), x]
        d = getattr(dyn, kernel + "_derivatives")(*args)
        for k, jac in enumerate(d):
            close(jac, fd_jacobian(f, args, k), tol)
    M = dyn.mass_matrix(q)
    if kernel == "inverse_dynamics":
        np.testing.assert_allclose(d.M, M, rtol=1e-13, atol=1e-13)
    else:
        close(d.M_inv, np.linalg.inv(M), 1e-10)


def test_the_two_derivative_kernels_are_consistent(dyn, rng):
    """At q̈ = FD(q, q̇, τ): ∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇) (the implicit function theorem)."""
    q, tau = rng.uniform(-2, 2, size=(2, 3, dyn.n))
    qd = away_from_rest(rng, dyn.n)
    fd = dyn.forward_dynamics_derivatives(q, qd, tau)
    inv = dyn.inverse_dynamics_derivatives(q, qd, dyn.forward_dynamics(q, qd, tau))
    close(fd.dqdd_dq, -fd.M_inv @ inv.dtau_dq, 1e-9)
    close(fd.dqdd_dqd, -fd.M_inv @ inv.dtau_dqd, 1e-9)
    close(fd.M_inv @ inv.M, np.broadcast_to(np.eye(dyn.n), (3, dyn.n, dyn.n)), 1e-9)


def test_friction_slope_at_rest_exact_and_smooth(rng):
    """At q̇ = 0 the exact sgn counts as slope 0 (∂τ/∂q̇ = F_V + rigid part); the smooth
    variant has the slope F_V + F_C/ε of tanh and matches central differences there."""
    rigid = rd.models.planar_2r()
    robot = rigid.with_friction(viscous=[0.3, 0.5], coulomb=[1.0, 2.0])
    q, qdd, rest = rng.uniform(-1, 1, size=2), rng.uniform(-1, 1, size=2), np.zeros(2)
    exact = rd.dynamics(robot, backend="casadi").inverse_dynamics_derivatives(q, rest, qdd)
    base = rd.dynamics(rigid, backend="casadi").inverse_dynamics_derivatives(q, rest, qdd)
    np.testing.assert_allclose(exact.dtau_dqd, base.dtau_dqd + np.diag([0.3, 0.5]), atol=1e-14)
    eps = 0.05
    smooth = rd.dynamics(robot, backend="casadi", smoothing=eps)
    d = smooth.inverse_dynamics_derivatives(q, rest, qdd)
    np.testing.assert_allclose(d.dtau_dqd, base.dtau_dqd + np.diag([0.3 + 1.0 / eps, 0.5 + 2.0 / eps]), rtol=1e-12)
    close(d.dtau_dqd, fd_jacobian(smooth.inverse_dynamics, [q, rest, qdd], 1, h=1e-7), 1e-6)


def test_compiled_derivative_kernels_equal_in_process(rng):
    from robodyn.kernels.build import compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    robot = extended(rd.models.planar_2r(), rng)
    a, b = rd.dynamics(robot, backend="compiled"), rd.dynamics(robot, backend="casadi")
    q, qd, x = rng.uniform(-2, 2, size=(3, 5, 2))
    for name in ("inverse_dynamics_derivatives", "forward_dynamics_derivatives"):
        for args in ((q, qd, x), (q[0], qd[0], x[0])):
            for u, v in zip(getattr(a, name)(*args), getattr(b, name)(*args)):
                np.testing.assert_allclose(u, v, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(v).max()))


# ---------------------------------------------------------------------------- elastic joints
@pytest.mark.parametrize("name", ["planar_2r_elastic", "flexible_joint"])
def test_elastic_derivative_kernels_are_the_jacobians_of_their_kernel(name, rng):
    """The 2N-coordinate derivative kernels of the elastic built-ins (damped or not): each
    output k is ∂<kernel>/∂(input k), with the N motor torques as τ; ∂τ/∂q̈ = blockdiag(M, B_m)
    and ∂q̈/∂τ = (0; B_m⁻¹)."""
    model = getattr(rd.models, name)()
    dyn = rd.dynamics(model, backend="casadi")
    n, N = dyn.terms.dims.n, dyn.terms.dims.n_u
    q, qd, qdd = rng.uniform(-1.5, 1.5, size=(3, n))
    tau = rng.uniform(-2, 2, size=N)
    d = dyn.inverse_dynamics_derivatives(q, qd, qdd)
    for k, jac in enumerate(d):
        close(jac, fd_jacobian(dyn.inverse_dynamics, [q, qd, qdd], k))
    close(d.M, dyn.mass_matrix(q), 1e-14)
    d = dyn.forward_dynamics_derivatives(q, qd, tau)
    assert d.dqdd_dtau.shape == (n, N)
    for k, jac in enumerate(d):
        close(jac, fd_jacobian(dyn.forward_dynamics, [q, qd, tau], k), 1e-6)
    close(d.dqdd_dtau, np.vstack([np.zeros((N, N)), np.diag(1.0 / np.asarray(model.motor_inertia))]), 1e-14)
