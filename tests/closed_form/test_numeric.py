"""Symbolic models -> CasADi (robodyn.closed_form.numeric): numeric functions and the kernel
protocol of rd.dynamics, against the Newton–Euler kernels and finite differences. The numbers
are checked on CasADi's evaluator (backend="casadi"): nothing is compiled here."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from robodyn.errors import RobodynError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs


def test_parallelogram_kernels_agree_with_numeric_model(rng):
    system = parallelogram()
    dyn = rd.dynamics(system, backend="casadi")
    num = rs.symbolic(system).numeric()
    q, qd, qdd = (rng.uniform(-2, 2, size=(6, 2)) for _ in range(3))
    M = dyn.mass_matrix(q)
    assert np.allclose(M, num.mass_matrix(q), rtol=0, atol=1e-12)
    # row-major: an off-diagonal test needs M not diagonal -> a system breaking the condition
    c, g, S = dyn.coriolis(q, qd), dyn.gravity(q), dyn.coriolis_matrix(q, qd)
    assert np.allclose(c, num.coriolis(q, qd), rtol=0, atol=1e-12)
    assert np.allclose(g, num.gravity(q), rtol=0, atol=1e-12)
    assert np.allclose(S, num.coriolis_matrix(q, qd), rtol=0, atol=1e-12)
    tau = dyn.inverse_dynamics(q, qd, qdd)
    assert np.allclose(tau, num.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-12)
    assert np.allclose(tau, np.einsum("bij,bj->bi", M, qdd) + c + g, rtol=0, atol=1e-12)
    assert np.allclose(dyn.forward_dynamics(q, qd, tau), qdd, rtol=0, atol=1e-10)
    assert np.allclose(np.einsum("bij,bj->bi", S, qd), c, rtol=0, atol=1e-12)


def test_coupled_system_kernels_row_major_and_energy_balance():
    """With m3 l2 lc3 != m4 l1 lc4 (M not diagonal, c != 0): d(T + U)/dt = qd . tau."""
    system = parallelogram().with_values(lc3=0.1)
    dyn = rd.dynamics(system, backend="casadi")
    num = rs.symbolic(system).numeric()
    q0 = np.array([0.3, -0.7])
    M = dyn.mass_matrix(q0)
    assert abs(M[0, 1]) > 1e-3 and np.allclose(M, num.mass_matrix(q0), rtol=0, atol=1e-12)
    traj = lambda t: np.array([0.5 * math.sin(1.3 * t) + 0.2, math.cos(0.7 * t) - 0.4 * t])  # noqa: E731
    dtraj = lambda t: np.array([0.65 * math.cos(1.3 * t), -0.7 * math.sin(0.7 * t) - 0.4])  # noqa: E731
    ddtraj = lambda t: np.array([-0.845 * math.sin(1.3 * t), -0.49 * math.cos(0.7 * t)])  # noqa: E731
    h = 1e-5
    E = lambda t: float(dyn.kinetic_energy(traj(t), dtraj(t)) + dyn.potential_energy(traj(t)))  # noqa: E731
    for t in (0.0, 0.8, 2.1):
        tau = dyn.inverse_dynamics(traj(t), dtraj(t), ddtraj(t))
        power = float(dtraj(t) @ tau)
        dE = (E(t + h) - E(t - h)) / (2 * h)
        assert dE == pytest.approx(power, rel=1e-7, abs=1e-7)
        assert float(dyn.kinetic_energy(traj(t), dtraj(t))) == pytest.approx(
            0.5 * dtraj(t) @ dyn.mass_matrix(traj(t)) @ dtraj(t), rel=1e-12)


def test_fingerprints_change_with_values_and_expressions():
    a, b = parallelogram(), parallelogram().with_values(m1=2.5)
    fa, fb = rd.dynamics(a, backend="casadi").fingerprint, rd.dynamics(b, backend="casadi").fingerprint
    assert fa != fb
    assert rd.dynamics(parallelogram(), backend="casadi").fingerprint == fa  # same numbers, same key
    c = parallelogram(m1=2.0)  # m1 folded in as a number: same values but other expressions
    assert rd.dynamics(c, backend="casadi").fingerprint != fa
    assert not np.allclose(rd.dynamics(a, backend="casadi").gravity(np.zeros(2)),
                       rd.dynamics(b, backend="casadi").gravity(np.zeros(2)))


def test_symbolic_model_kernels_and_missing_value():
    sym = rs.symbolic(models.planar_2r())
    dyn = rd.dynamics(sym, backend="casadi")
    q = np.array([0.2, 0.9])
    assert np.allclose(dyn.mass_matrix(q), rd.dynamics(models.planar_2r(), backend="casadi").mass_matrix(q), atol=1e-12)
    m9 = sp.Symbol("m9", real=True)
    bad = sym.substitute({sym.params[0]: m9})
    with pytest.raises(RobodynError, match="no values for parameters m9"):
        bad.numeric_kernels()


@pytest.mark.parametrize("name", ["planar_2r", "pr", "planar_3r", "spatial_3r"])
def test_numeric_functions_agree_with_kernels(name, rng):
    from robodyn.kernels.dynamics import dynamics

    robot = models.get(name)
    num = rs.symbolic(robot).numeric()
    dyn = dynamics(robot, backend="casadi")
    n = robot.n
    q, qd, qdd = (rng.normal(size=(4, n)) for _ in range(3))
    assert np.allclose(num.mass_matrix(q), dyn.mass_matrix(q), atol=1e-10)
    assert np.allclose(num.coriolis(q, qd), dyn.coriolis(q, qd), atol=1e-10)
    assert np.allclose(num.coriolis_matrix(q, qd), dyn.coriolis_matrix(q, qd), atol=1e-10)
    assert np.allclose(num.gravity(q), dyn.gravity(q), atol=1e-10)
    assert np.allclose(num.inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd), atol=1e-9)
    assert np.allclose(num.forward_dynamics(q, qd, qdd), dyn.forward_dynamics(q, qd, qdd), atol=1e-9)
    assert num.mass_matrix(q[0]).shape == (n, n)
    assert num.gravity(q[:2][None]).shape == (1, 2, n)


def test_parallelogram_numeric_against_finite_difference_lagrangian(rng):
    """M from the CoM positions by central finite differences (step 1e-6, tol 1e-7)."""
    from robodyn.models.closed_chains import PARALLELOGRAM_DEFAULTS as v

    num = rs.symbolic(parallelogram()).numeric()

    def coms(q):
        c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
        return [np.array([v["lc1"] * c1, v["lc1"] * s1]), np.array([v["lc2"] * c2, v["lc2"] * s2]),
                np.array([v["l2"] * c2 + v["lc3"] * c1, v["l2"] * s2 + v["lc3"] * s1]),
                np.array([v["l1"] * c1 - v["lc4"] * c2, v["l1"] * s1 - v["lc4"] * s2])]

    masses = [v[f"m{i}"] for i in range(1, 5)]
    inert = [v[f"I{i}"] for i in range(1, 5)]
    wJ = [np.array([1, 0]), np.array([0, 1]), np.array([1, 0]), np.array([0, 1])]
    h = 1e-6
    for _ in range(3):
        q = rng.uniform(-math.pi, math.pi, 2)
        M = np.zeros((2, 2))
        J = [np.zeros((2, 2)) for _ in range(4)]
        for j in range(2):
            dq = np.zeros(2)
            dq[j] = h
            for b, (p1, p0) in enumerate(zip(coms(q + dq), coms(q - dq))):
                J[b][:, j] = (p1 - p0) / (2 * h)
        for b in range(4):
            M += masses[b] * J[b].T @ J[b] + inert[b] * np.outer(wJ[b], wJ[b])
        assert np.allclose(num.mass_matrix(q), M, atol=1e-7)
        U = lambda qq: sum(m * v["g0"] * p[1] for m, p in zip(masses, coms(qq)))  # noqa: E731
        g = [(U(q + e * h) - U(q - e * h)) / (2 * h) for e in np.eye(2)]
        assert np.allclose(num.gravity(q), g, atol=1e-6)


def test_to_casadi_unknown_symbol_message():
    from robodyn.errors import RobodynError

    x = sp.Symbol("x")
    with pytest.raises(RobodynError, match="no value for symbol x"):
        rs.to_casadi([x + 1], {})

