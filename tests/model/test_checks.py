"""The construction-time check of joints that move no mass (NumPy CRBA) against the kernels."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import robodyn as rd
from robodyn.model.checks import mass_matrix_numpy, singular_mass_joints


@pytest.mark.parametrize("name", ["puma560", "stanford_arm", "pr", "planar_3r"])
def test_numpy_crba_equals_the_kernel(name, rng):
    robot = rd.models.get(name).with_motors(np.full(rd.models.get(name).n, 1e-4), np.full(rd.models.get(name).n, 30.0))
    dyn = rd.dynamics(robot, backend="casadi")
    for _ in range(3):
        q = rng.uniform(-2, 2, robot.n)
        M = mass_matrix_numpy(robot, q)
        np.testing.assert_allclose(M, dyn.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(mass_matrix_numpy(robot, q, full=False), np.diag(M), rtol=1e-12, atol=1e-12)


def test_coaxial_joints_are_named():
    """Two revolute joints about the same axis moving one body alike: M singular, diagonal not zero."""
    row = dict(alpha=0.0, mass=1.0, com=(0.5, 0, 0), inertia=np.diag([0.1, 0.1, 0.1]))
    massless = dict(alpha=0.0, mass=0.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))
    robot_rows = [rd.DHLink(a=0.0, **massless), rd.DHLink(a=1.0, **row)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = rd.Robot.from_dh(robot_rows, name="coax")
    assert singular_mass_joints(robot) == ("joints 'joint1', 'joint2' do not move independent masses "
                                           "(their motions move the bodies alike)")


def test_regular_robots_are_not_flagged():
    for name in rd.models.available():
        model = rd.models.get(name)
        if isinstance(model, rd.Robot):
            assert singular_mass_joints(model) is None, name
