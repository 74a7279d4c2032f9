"""Maps of M over the joint space (robodyn.analysis.workspace)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import robodyn as rd
from robodyn import models
from robodyn.analysis import bounds, inertia_map
from robodyn.errors import ArgumentError


def _eig_2r(q2):
    """Eigenvalues of the planar 2R's M (its default numbers), from the closed form."""
    m1, m2, l1, lc1, lc2, I1, I2 = 3.0, 1.5, 1.0, 0.5, 0.4, 0.25, 0.08
    c2 = math.cos(q2)
    M = np.array([[I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2), I2 + m2 * (lc2**2 + l1 * lc2 * c2)],
                  [I2 + m2 * (lc2**2 + l1 * lc2 * c2), I2 + m2 * lc2**2]])
    return np.linalg.eigvalsh(M)


def test_planar_2r_map_against_the_closed_form():
    m = inertia_map(models.planar_2r(), points=37, backend="casadi")
    assert m.joints == (1,) and m.eigenvalues.shape == (37, 2) and m.q.shape == (37, 2)
    assert np.allclose(m.axes[0], np.linspace(-math.pi, math.pi, 37)) and np.all(m.q[:, 0] == 0.0)
    for k in (0, 5, 18, 36):
        assert np.allclose(m.eigenvalues[k], _eig_2r(m.axes[0][k]), rtol=0, atol=1e-12)
    r = m.range  # extremes at q2 = 0 (both are on the grid)
    assert r.lambda_min == pytest.approx(_eig_2r(0.0)[0], rel=1e-12)
    assert r.lambda_max == pytest.approx(_eig_2r(0.0)[1], rel=1e-12)
    assert np.allclose(r.q_max, [0.0, 0.0]) and np.allclose(m.condition, m.lambda_max / m.lambda_min)
    b = bounds(models.planar_2r(), n_samples=300, backend="casadi")
    assert r.lambda_min == pytest.approx(b.k0, rel=1e-6) and r.lambda_max == pytest.approx(b.k1, rel=1e-6)
    text = str(m)
    assert text.startswith("planar_2r: eigenvalues of M(q) on a grid (q2: 37 points in [-3.142, 3.142]; casadi)")
    assert "min λ_min(M) = 0.103868" in text and "max λ_max(M) = 4.23613" in text


def test_two_joint_grid_held_joints_and_systems():
    robot = models.planar_3r()
    m = inertia_map(robot, points=5, q0=[0.0, 0.0, 0.7], backend="casadi")
    assert m.joints == (1, 2) and m.eigenvalues.shape == (5, 5, 3)
    dyn = rd.dynamics(robot, backend="casadi")
    i, j = 1, 3
    q = np.array([0.0, m.axes[0][i], m.axes[1][j]])
    assert np.array_equal(m.q[i, j], q)
    assert np.allclose(m.eigenvalues[i, j], np.linalg.eigvalsh(dyn.mass_matrix(q)), rtol=0, atol=1e-12)
    one = inertia_map(robot, joints=2, points=3, q0=[0.0, 0.4, 0.0], backend="casadi")
    assert one.joints == (2,) and np.all(one.q[:, 1] == 0.4)
    from robodyn.models.closed_chains import parallelogram

    par = inertia_map(parallelogram(), points=4, backend="casadi")  # M may depend on every coordinate
    assert par.joints == (0, 1) and np.allclose(par.eigenvalues, [0.4975, 0.72], rtol=1e-12)


@pytest.mark.parametrize("kw, msg", [
    (dict(points=1), "inertia_map: points must be an integer >= 2, got 1"),
    (dict(joints=(2,)), "inertia_map: joints must be 0-based indices in 0..1, got 2"),
    (dict(joints=(1, 1)), "inertia_map: joint 1 is named twice in joints"),
    (dict(joints=()), "inertia_map: joints must name at least one joint"),
    (dict(joints="q2"), "inertia_map: joints must be a sequence of 0-based joint indices, got 'q2'"),
    (dict(q0=[0.0]), "inertia_map: q0 must be 2 finite numbers, got [0.0]"),
    (dict(q0=[0.0, math.inf]), "inertia_map: q0 must be 2 finite numbers, got [0.0, inf]"),
    (dict(joints=(0, 1), points=1001), "inertia_map: 1001^2 grid points is more than 1,000,000"),
])
def test_inertia_map_option_errors(kw, msg):
    with pytest.raises(ArgumentError, match=re.escape(msg)):
        inertia_map(models.planar_2r(), backend="casadi", **kw)
