"""Bounds k0 ... k7 (robodyn.analysis.bounds) against closed forms and fresh samples; options."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from robodyn.analysis import bounds
from robodyn.errors import ArgumentError, RobodynError
from tests.closed_form._helpers import rs


def _rp_arm():
    from robodyn.description.dh import DHLink
    from robodyn.model.robot import Robot

    links = [DHLink(a=0.0, alpha=math.pi / 2, joint="R", mass=1.0, com=(0, 0, 0), inertia=np.diag([0.1, 0.1, 0.1])),
             DHLink(a=0.0, alpha=math.pi / 2, joint="P", mass=2.0, com=(0, 0, 0.3), inertia=np.zeros((3, 3)))]
    return Robot.from_dh(links, gravity=(0, -9.81, 0), name="rp")


def test_bounds_planar_2r_against_closed_form():
    robot = models.planar_2r()
    b = bounds(robot, n_samples=500, seed=0, backend="casadi")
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
    b = bounds(robot, n_samples=400, q_range=(-2.0, 2.0), refine=0, backend="casadi")
    assert b.growth
    assert b.k3 > 0 or b.k2 > 0  # m2 q2^2 grows
    assert np.all(b.q_box[1] == (-2.0, 2.0))


@pytest.mark.slow
def test_bounds_puma():
    b = bounds(models.puma560(), n_samples=1000, backend="casadi")
    assert b.k0 > 0 and b.k1 > b.k0 and b.k6 > 0


def test_bounds_growth_terms_hold_on_fresh_samples():
    robot = _rp_arm()
    b = bounds(robot, n_samples=2000, seed=0, backend="casadi")
    assert b.growth and b.k3 == pytest.approx(2.0, rel=0.05)  # ~ m2 q2^2
    assert b.k7 > 0 and b.k5 > 0
    assert np.allclose(b.q_box[1], (-10.0, 10.0)) and b.r_max == pytest.approx(math.hypot(math.pi, 10.0))
    assert "|q| = 10.48" in b.note and "fitted for |q| <= 10.48" in str(b)
    assert 0 < b.n_refined and b.n_refined != 4
    dyn = rd.dynamics(robot, backend="casadi")
    rng = np.random.default_rng(12345)
    for R in (1.0, 3.0, 10.0):  # fresh samples, small and large radii, within the documented box
        Q = rng.uniform([-math.pi, -R], [math.pi, R], size=(20000, 2))
        V = rng.normal(size=Q.shape)
        V /= np.linalg.norm(V, axis=1, keepdims=True)
        r = np.linalg.norm(Q, axis=1)
        nM = np.linalg.norm(dyn.mass_matrix(Q), 2, axis=(1, 2))
        nS = np.linalg.norm(dyn.coriolis_matrix(Q, V), 2, axis=(1, 2))
        nG = np.linalg.norm(dyn.gravity(Q), axis=1)
        assert np.all(nM <= b.k1 + b.k2 * r + b.k3 * r**2 + 1e-9)
        assert np.all(nS <= b.k4 + b.k5 * r + 1e-9)
        assert np.all(nG <= b.k6 + b.k7 * r + 1e-9)
    # the attaining configuration of k1 is where the envelope touches the data
    qk1 = b.q_k1
    env = b.k1 + b.k2 * np.linalg.norm(qk1) + b.k3 * np.linalg.norm(qk1) ** 2
    assert np.linalg.norm(dyn.mass_matrix(qk1), 2) == pytest.approx(env, rel=1e-6)


def test_bounds_n_refined_counts_local_optimizations():
    robot = models.planar_2r()
    assert bounds(robot, n_samples=50, refine=0, backend="casadi").n_refined == 0
    assert bounds(robot, n_samples=50, refine=2, backend="casadi").n_refined == 8  # 2 per constant, 4 constants


@pytest.mark.parametrize("bad", [0, -5, 2.5, True])
def test_bounds_refuses_bad_n_samples(bad):
    with pytest.raises(RobodynError, match=re.escape(f"bounds: n_samples must be a positive integer, got {bad!r}")):
        bounds(models.planar_2r(), n_samples=bad, backend="casadi")



@pytest.mark.parametrize("kw, msg", [
    (dict(refine=-1), "bounds: refine must be a non-negative integer, got -1"),
    (dict(seed=-1), "bounds: seed must be a non-negative integer, got -1"),
    (dict(seed=1.5), "bounds: seed must be a non-negative integer, got 1.5"),
    (dict(q_range=(1.0,)), "bounds: q_range must be (lo, hi) or shape (2, 2), got shape (1,)"),
    (dict(q_range="wide"), "bounds: q_range must be (lo, hi) or shape (2, 2), got 'wide'"),
    (dict(q_range=[[0, 1], [2, 1]]), "bounds: q_range must be finite with lo <= hi, got [[0.0, 1.0], [2.0, 1.0]]"),
    (dict(backend="gpu"), "backend must be 'auto', 'compiled' or 'casadi' (or None), got 'gpu'"),
])
def test_bounds_option_errors(kw, msg):
    with pytest.raises(ArgumentError) as exc:
        bounds(models.planar_2r(), n_samples=10, **kw)
    assert msg in str(exc.value) and isinstance(exc.value, ValueError)


def test_bounds_model_and_dynamics_errors():
    with pytest.raises(ArgumentError) as exc:
        bounds("planar_2r")
    assert str(exc.value) == ("bounds: model must be a Robot, LagrangianSystem, SymbolicModel or the result of "
                              "rd.dynamics, got str 'planar_2r'")
    with pytest.raises(ArgumentError, match="bounds: dynamics must have batch-first mass_matrix, coriolis_matrix, "
                                            "gravity; object has no mass_matrix, coriolis_matrix, gravity"):
        bounds(models.planar_2r(), dynamics=object())
    dyn = rd.dynamics(models.planar_2r(), backend="casadi")
    with pytest.raises(ArgumentError, match=re.escape("bounds: backend= applies when robodyn builds the kernels, "
                                                      "not to a given dynamics object (its backend is 'casadi')")):
        bounds(models.planar_2r(), dynamics=dyn, backend="casadi")


def test_bounds_on_a_dynamics_object_a_system_and_a_symbolic_model():
    robot = models.planar_2r()
    dyn = rd.dynamics(robot, backend="casadi")
    ref = bounds(robot, n_samples=100, refine=1, backend="casadi")
    on_dyn = bounds(dyn, n_samples=100, refine=1)
    assert on_dyn.as_dict() == ref.as_dict() and np.array_equal(on_dyn.q_k4, ref.q_k4)
    assert on_dyn.backend == "casadi" and on_dyn.name == "planar_2r"
    sym = rs.symbolic(robot)  # the closed form's kernels, the robot's joint box
    on_sym = bounds(sym, n_samples=100, refine=1, backend="casadi")
    assert on_sym.k0 == pytest.approx(ref.k0, rel=1e-10) and on_sym.k6 == pytest.approx(ref.k6, rel=1e-10)

    class Plain:  # any object with the three methods; no backend attribute
        mass_matrix, coriolis_matrix, gravity, n = dyn.mass_matrix, dyn.coriolis_matrix, dyn.gravity, 2

    assert bounds(robot, n_samples=100, refine=1, dynamics=Plain()).backend == "given"
    from robodyn.models.closed_chains import parallelogram

    par = bounds(parallelogram(), n_samples=200, backend="casadi")
    # the default numbers satisfy the decoupling condition: M = diag(0.72, 0.4975), S = 0
    assert par.k0 == pytest.approx(0.4975, rel=1e-12) and par.k1 == pytest.approx(0.72, rel=1e-12)
    assert par.k4 == pytest.approx(0.0, abs=1e-12) and not par.growth and par.name == "parallelogram"


def test_rd_bounds_is_the_analysis_function_and_needs_no_sympy():
    import subprocess
    import sys

    assert rd.bounds is bounds and rd.Bounds is bounds.__globals__["Bounds"]
    code = ("import sys, robodyn as rd; b = rd.bounds(rd.models.pendulum(), n_samples=20, backend='casadi'); "
            "print(type(b).__module__, 'sympy' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.split() == ["robodyn.analysis.bounds", "False"], proc.stderr
