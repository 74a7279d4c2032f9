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



def test_newton_euler_needs_a_serial_robot():
    import robodyn as rd
    from robodyn.models.closed_chains import parallelogram

    with pytest.raises(rd.ArgumentError) as exc:
        rd.newton_euler(parallelogram())
    assert str(exc.value) == ("newton_euler: needs a serial Robot (a chain of joints), got the LagrangianSystem "
                              "'parallelogram'; its closed form comes from rd.symbolic(system)")
    assert isinstance(exc.value, TypeError)
    with pytest.raises(rd.ArgumentError, match="newton_euler: expected a serial Robot, got SymbolicModel"):
        rd.newton_euler(rs.symbolic(models.planar_2r()))
    with pytest.raises(rd.ArgumentError, match="newton_euler: expected a serial Robot, got int"):
        rd.newton_euler(3)
    with pytest.raises(rd.ArgumentError, match="newton_euler: params must be 'symbolic' or 'numeric', got 'x'"):
        rd.newton_euler(models.pendulum(), params="x")
    with pytest.raises(rd.ArgumentError, match="newton_euler: simplify must be True or False, got 'auto'"):
        rd.newton_euler(models.pendulum(), simplify="auto")


def test_rnea_of_a_system_chain_is_refused():
    import robodyn as rd
    from robodyn.closed_form.newton_euler import rnea
    from robodyn.models.closed_chains import parallelogram

    with pytest.raises(rd.ArgumentError, match="rnea: 'parallelogram' is not a serial chain"):
        rnea(parallelogram().chain(), [])
