"""Joint-space terms: rotor inertia and static friction, against their formulas in NumPy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.extensions import JointSpaceTerm, RotorInertia, StaticFriction, terms_of
from robodyn.extensions.base import check_smoothing


def evaluate(term, qd, smoothing=None):
    v = ca.SX.sym("qd", len(qd))
    return np.asarray(ca.Function("f", [v], [term.torque(v, smoothing=smoothing)])(qd)).ravel()


def test_the_base_term_adds_nothing():
    t = JointSpaceTerm()
    qd = ca.SX.sym("qd", 2)
    assert t.n_z == 0 and t.smooth
    assert t.inertia() is None and t.torque(qd) is None and t.input_map() is None
    assert t.state_derivative(qd, ca.SX.sym("z", 0)) is None


def test_rotor_inertia_and_input_map(rng):
    I_m = rng.uniform(1e-4, 5e-4, size=3)
    G = np.diag(rng.uniform(20, 100, size=3))
    G[2, 1] = 15.0
    term = RotorInertia(I_m, G)
    B = term.inertia()
    np.testing.assert_allclose(B, G.T @ np.diag(I_m) @ G, rtol=1e-15)
    np.testing.assert_array_equal(B, B.T)
    # virtual work: motor power τ_mᵀ θ̇_m equals joint power (Γᵀ τ_m)ᵀ q̇, with θ̇_m = Γ q̇
    tau_m, qd = rng.normal(size=3), rng.normal(size=3)
    assert tau_m @ (G @ qd) == pytest.approx((term.input_map() @ tau_m) @ qd, rel=1e-14)
    assert term.torque(ca.SX.sym("qd", 3)) is None and term.smooth
    with pytest.raises(ValueError):  # the term holds read-only numbers
        term.coupling[0, 0] = 1.0


def static_friction_reference(qd, Fv, Fc, Fs, vs, sgn=np.sign):
    level = Fc + np.where(Fs > 0, (Fs - Fc) * np.exp(-((qd / vs) ** 2)), 0.0)
    return Fv * qd + level * sgn(qd)


def test_static_friction_torque(rng):
    Fv, Fc = np.array([0.2, 0.0, 0.5]), np.array([1.0, 0.4, 0.0])
    Fs, vs = np.array([1.5, 0.0, 0.0]), np.array([0.1, 1.0, 1.0])
    term = StaticFriction(Fv, Fc, Fs, vs)
    assert not term.smooth and term.inertia() is None
    for qd in (np.array([-0.5, 0.02, 0.3]), np.zeros(3), np.array([0.05, -2.0, -1e-9])):
        np.testing.assert_allclose(evaluate(term, qd), static_friction_reference(qd, Fv, Fc, Fs, vs), atol=1e-15)
    eps = 0.01
    qd = np.array([-0.5, 0.005, 0.0])
    ref = static_friction_reference(qd, Fv, Fc, Fs, vs, sgn=lambda v: np.tanh(v / eps))
    np.testing.assert_allclose(evaluate(term, qd, eps), ref, atol=1e-15)
    # beyond 11 ε the smooth torque is the exact one to 1e-9 of the level (module docstring)
    qd = np.array([11.5 * eps, -12 * eps, 20 * eps])
    np.testing.assert_allclose(evaluate(term, qd, eps), evaluate(term, qd), rtol=0, atol=1e-9 * 1.5)


def test_terms_of_a_robot_in_order():
    robot = rd.models.planar_2r()
    assert terms_of(robot) == ()
    both = robot.with_friction(viscous=0.1).with_motors([1e-4, 1e-4], [50.0, 50.0])
    kinds = [type(t) for t in terms_of(both)]
    assert kinds == [RotorInertia, StaticFriction]
    assert repr(terms_of(both)[0]) == "RotorInertia(n=2)"


@pytest.mark.parametrize("value", [None, 1e-3, 2, np.float64(0.5)])
def test_good_smoothing(value):
    assert check_smoothing(value) == (None if value is None else float(value))
