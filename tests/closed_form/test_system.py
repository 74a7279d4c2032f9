"""LagrangianSystem: bodies in chosen coordinates, validation, derivation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn.errors import DescriptionError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs, same

cos, sin = sp.cos, sp.sin


def test_lagrangian_system_caches_its_closed_form():
    system = parallelogram()
    assert system.symbolic() is system.symbolic()


def test_string_coordinates_give_the_pendulum():
    q1 = sp.Symbol("q1")  # no assumptions, unlike the coordinate made from "q1"
    system = rs.LagrangianSystem(["q1"], [dict(mass=1, com=(sp.cos(q1), sp.sin(q1)))], gravity=(0, -9.81))
    sym = rs.symbolic(system)
    qq = sym.q[0]
    assert qq.is_real and sym.params == ()
    assert sp.simplify(sym.M[0, 0] - 1) == 0
    assert sp.simplify(sym.g[0] - 9.81 * sp.cos(qq)) == 0
    assert np.allclose(rd.dynamics(system, backend="casadi").gravity(np.array([0.3])), [9.81 * math.cos(0.3)], atol=1e-12)


def test_values_by_name():
    x = sp.Symbol("x", positive=True)
    q1 = sp.Symbol("q1", real=True)
    system = rs.LagrangianSystem([q1], [dict(mass=x, com=(sp.cos(q1), sp.sin(q1)))], values={"x": 2.0})
    assert system.values == {x: 2.0}
    with pytest.raises(DescriptionError) as exc:
        rs.LagrangianSystem([q1], [dict(mass=x, com=(sp.cos(q1), sp.sin(q1)))], values={"y": 2.0})
    assert "unknown parameter 'y'" in str(exc.value)
    with pytest.raises(DescriptionError, match="unknown parameter 'x'"):
        parallelogram().with_values(x=1.0)


q1_, q2_ = sp.symbols("q1 q2", real=True)


qd1_ = sp.Symbol("qd1", real=True)


_ok = dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_)))


@pytest.mark.parametrize("q, bodies, kw, msg", [
    ([q1_], [dict(mass=1, com=q1_)], {}, "system 's' body 1 field 'com': expected a sequence of 2 or 3 expressions, got q1"),
    ([q1_, q2_], [dict(_ok, omega=(0, qd1_))], {},
     "system 's' body 1 field 'omega': a planar body takes a scalar angular velocity, got (0, qd1)"),
    ([q1_], [_ok], dict(gravity=(0, 0, -9.81, 0)), "system 's' field 'gravity': expected 2 or 3 entries, got 4"),
    ([q1_], [dict(_ok, inertia=sp.eye(3))], {},
     "system 's' body 1 field 'inertia': a planar body takes a scalar moment of inertia (about the plane normal)"),
    ([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), inertia=0.5)], {},
     "system 's' body 1 field 'inertia': a spatial body takes a 3x3 inertia tensor, got the scalar 0.5"),
    ([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), inertia=sp.eye(2))], {},
     "system 's' body 1 field 'inertia': expected a 3x3 matrix, got shape 2x2"),
    ([q1_], [dict(_ok, masss=2)], {}, "system 's' body 1: unknown field 'masss' (fields: mass, com, angle,"),
    ([q1_], [dict(mass=1, com=(qd1_, 0))], {},
     "system 's' body 1 field 'com': the CoM position must depend on q only, not on the velocities qd"),
    ([q1_], [dict(_ok, mass=1 + q1_**2)], {},
     "system 's' body 1 field 'mass': the mass must not depend on q or qd, got q1**2 + 1"),
    ([q1_, "q1"], [_ok], {}, "system 's' field 'q': duplicate coordinate q1"),
    ([q1_], [dict(mass=1, com=(0, 0, 0), rotation=sp.Matrix([[2, 0, 0], [0, 1, 0], [0, 0, 1]]))], {},
     "system 's' body 1 field 'rotation': not a rotation matrix (R^T R = I, det R = 1 must hold for all q)"),
    ([q1_], [dict(mass=1, com=(0, 0, 0), rotation=sp.Matrix([[sp.cos(q1_), -sp.sin(q1_), 0],
                                                            [sp.sin(q1_), sp.sin(q1_), 0], [0, 0, 1]]))], {},
     "system 's' body 1 field 'rotation': not a rotation matrix"),
    ([q1_], [dict(_ok, name="arm", mass=0)], {}, "system 's' body arm field 'mass': the mass must be positive, got 0"),
])
def test_lagrangian_system_description_errors(q, bodies, kw, msg):
    with pytest.raises(DescriptionError) as exc:
        rs.LagrangianSystem(q, bodies, name="s", **kw)
    assert msg in str(exc.value)


def test_valid_rotation_accepted():
    R = sp.Matrix([[sp.cos(q1_), -sp.sin(q1_), 0], [sp.sin(q1_), sp.cos(q1_), 0], [0, 0, 1]])
    system = rs.LagrangianSystem([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), rotation=R,
                                             inertia=sp.diag(0, 0, sp.Rational(1, 2)))])
    assert rs.symbolic(system).M[0, 0] == sp.Rational(3, 2)


def test_lagrangian_system_pendulum_spatial_and_planar_agree():
    q1 = sp.Symbol("q1", real=True)
    m, l, g0, I = sp.symbols("m l g0 I", positive=True)
    planar = rs.LagrangianSystem([q1], [dict(mass=m, com=(l * cos(q1), l * sin(q1)), angle=q1, inertia=I)],
                                 gravity=(0, -g0))
    R = sp.Matrix([[cos(q1), -sin(q1), 0], [sin(q1), cos(q1), 0], [0, 0, 1]])
    spatial = rs.LagrangianSystem([q1], [dict(mass=m, com=(l * cos(q1), l * sin(q1), 0), rotation=R,
                                              inertia=sp.diag(0, 0, I))], gravity=(0, -g0, 0))
    a, b = rs.symbolic(planar), rs.symbolic(spatial)
    assert same(a.M[0, 0], I + m * l**2, a.q)
    assert same(b.M[0, 0], I + m * l**2, a.q)
    assert same(a.g[0], m * g0 * l * cos(q1), a.q)
    assert same(b.g[0], a.g[0], a.q)


def test_lagrangian_system_rejects_nonlinear_omega():
    q1 = sp.Symbol("q1", real=True)
    qd1 = sp.Symbol("qd1", real=True)
    from robodyn.errors import DescriptionError

    bad = rs.LagrangianSystem([q1], [dict(mass=1, com=(cos(q1), sin(q1)), omega=qd1**2)])
    with pytest.raises(DescriptionError, match="linear in the velocities"):
        rs.symbolic(bad)



def test_with_values_refuses_non_numbers():
    with pytest.raises(DescriptionError) as exc:
        parallelogram().with_values(m1="heavy")
    assert str(exc.value) == "system 'parallelogram': value of parameter 'm1' must be a number, got 'heavy'"
    with pytest.raises(rd.ArgumentError, match="system 'parallelogram': params must be 'symbolic' or 'numeric', got 'x'"):
        parallelogram().chain(params="x")
