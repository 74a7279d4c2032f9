"""The symbolic Newton–Euler derivation against Lagrange."""

from __future__ import annotations

import pytest

from robodyn import models
from tests.closed_form._helpers import rs, same


@pytest.mark.parametrize("name", ["planar_2r", "pr", "cartesian_2p", "skew_cartesian_2p", "planar_3r", "pendulum"])
def test_lagrange_equals_newton_euler(name):
    robot = models.get(name)
    L = rs.symbolic(robot)
    ne = rs.newton_euler(robot)
    for A, B in ((L.M, ne.M), (L.c, ne.c), (L.g, ne.g)):
        assert all(same(a, b, L.q) for a, b in zip(A, B))


@pytest.mark.slow
def test_lagrange_equals_newton_euler_spatial_3r():
    robot = models.spatial_3r()
    L = rs.symbolic(robot)
    ne = rs.newton_euler(robot)
    for A, B in ((L.M, ne.M), (L.c, ne.c), (L.g, ne.g)):
        assert all(same(a, b, L.q) for a, b in zip(A, B))

