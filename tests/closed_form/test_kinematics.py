"""Symbolic kinematics of serial robots: parameter names, the DH geometry, dropped terms."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from tests.closed_form._helpers import rs


def test_friction_warns():
    robot = models.planar_2r().with_friction(viscous=[0.1, 0.2])
    with pytest.warns(RuntimeWarning, match="has joint friction: the closed-form"):
        rs.symbolic(robot)


def test_pr_planar_inertia_name():
    sym = rs.symbolic(models.pr())
    assert "I2" in {str(p) for p in sym.params} and "I2zz" not in {str(p) for p in sym.params}



# ---------------------------------------------------------------- geometry from robot.dh, inertials from robot.bodies
def _payload_robot(robot, *args, **kwargs):
    """``robot`` with the bodies of ``robot.with_payload(...)`` and its DH table kept (what
    ``with_payload`` itself will do once the model keeps ``robot.dh`` as provenance)."""
    return robot.replace(bodies=robot.with_payload(*args, **kwargs).bodies)


def _numeric_terms(sym, q):
    f = sp.lambdify(list(sym.q), [sym.M, sym.g], "numpy")
    M, g = f(*q)
    return np.asarray(M, dtype=float), np.asarray(g, dtype=float).ravel()


def test_unchanged_bodies_keep_the_rows_numbers_exactly():
    robot = models.planar_2r()
    s = {str(p): v for p, v in rs.symbolic(robot).values.items()}
    assert s == {"m1": 3.0, "m2": 1.5, "l1": 1.0, "lc1": 0.5, "lc2": 0.4, "I1": 0.25, "I2": 0.08, "g0": 9.81}
    num = rs.symbolic(robot, params="numeric")
    assert num.M[1, 1] == sp.Rational(8, 100) + sp.Rational(3, 2) * sp.Rational(16, 100)  # no round-off


def test_payload_keeps_the_dh_names_with_the_models_numbers():
    robot = models.planar_2r()
    loaded = _payload_robot(robot, 1.0)  # 1 kg at the tip, 0.8 m beyond joint 2
    sym = rs.symbolic(loaded)
    names = {str(p) for p in sym.params}
    assert names == {"m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g0"}
    v = {str(p): x for p, x in sym.values.items()}
    assert v["m2"] == 2.5
    assert v["lc2"] == pytest.approx((1.5 * 0.4 + 1.0 * 0.8) / 2.5, rel=1e-15)
    # I2 about the new CoM: parallel-axis theorem on link 2 and the point mass
    assert v["I2"] == pytest.approx(0.08 + 1.5 * (0.4 - 0.56) ** 2 + 1.0 * (0.8 - 0.56) ** 2, rel=1e-14)
    dyn = rd.dynamics(robot.with_payload(1.0), backend="casadi")
    for q in (np.array([0.3, 0.6]), np.array([-1.2, 2.5])):
        M, g = _numeric_terms(rs.symbolic(loaded, params="numeric"), q)
        assert np.allclose(M, dyn.mass_matrix(q), rtol=0, atol=1e-12)
        assert np.allclose(g, dyn.gravity(q), rtol=0, atol=1e-12)


def test_payload_with_offset_and_inertia_on_a_twisted_chain():
    """spatial_3r (alpha = pi/2): the payload's CoM offset and inertia, expressed back in the DH
    frame, give the kernels' M and g (to 1e-12)."""
    robot = models.spatial_3r()
    args = dict(mass=2.0, com=(0.1, 0.05, 0.02), inertia=np.diag([0.01, 0.02, 0.03]))
    sym = rs.symbolic(_payload_robot(robot, **args), params="numeric")
    dyn = rd.dynamics(robot.with_payload(**args), backend="casadi")
    for q in (np.array([0.3, -0.5, 0.9]), np.array([2.0, 1.1, -0.4])):
        M, g = _numeric_terms(sym, q)
        assert np.allclose(M, dyn.mass_matrix(q), rtol=0, atol=1e-12)
        assert np.allclose(g, dyn.gravity(q), rtol=0, atol=1e-12)
    names = {str(p) for p in rs.symbolic(_payload_robot(robot, **args)).params}
    assert {"l2", "lc2", "lc3", "d1"} <= names and not any(nm.startswith("c3x") for nm in names)


def test_with_payload_keeps_the_dh_names():
    loaded = models.planar_2r().with_payload(1.0)
    assert loaded.dh is not None
    assert {str(p) for p in rs.symbolic(loaded).params} == {"m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g0"}
    assert {str(p): v for p, v in rs.symbolic(loaded).values.items()}["m2"] == 2.5


def test_symbolic_dh_matrices_equal_the_descriptions():
    """One symbolic implementation of the DH matrices, the same as the numeric one."""
    from robodyn.closed_form.kinematics import rot_x, rot_z, trans
    from robodyn.description import dh

    t = sp.Symbol("t", real=True)
    for sym_f, num_f in ((rot_x, dh.rot_x), (rot_z, dh.rot_z)):
        assert np.allclose(np.asarray(sym_f(t).subs(t, 0.7), dtype=float), num_f(0.7), rtol=0, atol=1e-15)
    assert np.array_equal(np.asarray(trans(1.0, -2.0, 0.5), dtype=float), dh.trans(1.0, -2.0, 0.5))
