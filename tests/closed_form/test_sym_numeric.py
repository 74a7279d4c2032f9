"""Symbolic model → CasADi functions, against the Newton–Euler kernels; bounds; CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from robodyn import models
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs


@pytest.mark.parametrize("name", ["planar_2r", "pr", "planar_3r", "spatial_3r"])
def test_numeric_functions_agree_with_kernels(name, rng):
    from robodyn.kernels.dynamics import dynamics

    robot = models.get(name)
    num = rs.symbolic(robot).numeric()
    dyn = dynamics(robot)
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


def test_bounds_planar_2r_against_closed_form():
    robot = models.planar_2r()
    b = rs.bounds(robot, n_samples=500, seed=0)
    # closed forms: eigenvalue extremes at q2 = 0 or pi; max |g| at q = 0
    sym = rs.symbolic(robot, params="numeric")
    f = sp.lambdify(list(sym.q), sym.M, "numpy")
    e0 = np.linalg.eigvalsh(np.asarray(f(0.0, 0.0), float))
    epi = np.linalg.eigvalsh(np.asarray(f(0.0, math.pi), float))
    assert b.k1 == pytest.approx(max(e0[-1], epi[-1]), rel=1e-6)
    assert b.k0 == pytest.approx(min(e0[0], epi[0]), rel=1e-6)
    g0, m1, m2, l1, lc1, lc2 = 9.81, 3.0, 1.5, 1.0, 0.5, 0.4
    gmax = g0 * math.hypot(m1 * lc1 + m2 * l1 + m2 * lc2, m2 * lc2)
    assert b.k6 == pytest.approx(gmax, rel=1e-6)
    assert b.k4 > 0 and b.k2 == b.k3 == b.k5 == b.k7 == 0.0 and not b.growth
    assert b.n_samples == 500 and "lower estimates" in b.note
    assert "k0 =" in str(b)


def test_bounds_unbounded_prismatic_fits_growth():
    from robodyn.model.robot import Robot
    from robodyn.description.dh import DHLink

    # RP arm: a vertical revolute joint, then a horizontal unbounded slide (M22 grows like q2^2)
    links = [DHLink(a=0.0, alpha=math.pi / 2, joint="R", mass=1.0, com=(0, 0, 0), inertia=np.diag([0.1, 0.1, 0.1])),
             DHLink(a=0.0, alpha=math.pi / 2, joint="P", mass=2.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))]
    robot = Robot.from_dh(links, gravity=(0, 0, -9.81), name="rp")
    b = rs.bounds(robot, n_samples=400, q_range=(-2.0, 2.0), refine=0)
    assert b.growth
    assert b.k3 > 0 or b.k2 > 0  # m2 q2^2 grows
    assert np.all(b.q_box[1] == (-2.0, 2.0))


@pytest.mark.slow
def test_bounds_puma():
    b = rs.bounds(models.puma560(), n_samples=1000)
    assert b.k0 > 0 and b.k1 > b.k0 and b.k6 > 0


def test_cli_derive_and_analyze(capsys):
    from robodyn.cli.main import main

    assert main(["derive", "planar_2r"]) == 0
    out = capsys.readouterr().out
    assert "m22 = I2 + lc2**2*m2" in out and "c12 = cos(q1 + q2)" in out
    # vector entries are indexed (c[1]) so that they never read like the abbreviation c1 = cos(q1)
    assert "c[1] = -l1*lc2*m2*qd2*s2*(2*qd1 + qd2)" in out and "g[2] = c12*g0*lc2*m2" in out
    assert main(["derive", "parallelogram", "--latex"]) == 0
    assert "l_{c3}" in capsys.readouterr().out
    assert main(["derive", "planar_2r", "--numeric", "--terms", "M,S"]) == 0
    assert "S[1,2]" in capsys.readouterr().out
    assert main(["analyze", "planar_2r", "--samples", "200", "--conditions"]) == 0
    out = capsys.readouterr().out
    assert "m11(q2)" in out and "k0 =" in out and "k6 =" in out and "skew-symmetric" in out
    assert main(["analyze", "parallelogram", "--samples", "100", "--no-properties", "--conditions"]) == 0
    out = capsys.readouterr().out
    assert "always holds" in out
