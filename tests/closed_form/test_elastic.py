"""The symbolic 2N model of elastic-joint robots (``rd.symbolic(elastic)``) against the numeric
kernels, its parameters and input map, and ``robodyn derive`` on an elastic built-in."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn.cli.main import main
from robodyn.closed_form import SymbolicModel


@pytest.fixture(scope="module")
def model():
    # (the planar 2R moves in the vertical plane: g(q) and the spring both appear in g)
    return rd.models.planar_2r_elastic(stiffness=(700.0, 350.0), motor_inertia=(0.3, 0.1))


@pytest.fixture(scope="module")
def sym(model):
    return rd.symbolic(model)


def _numbers(sym, expr):
    """``expr`` (a matrix of the model) as a NumPy function of (q2, qd2), parameters at their values."""
    f = sp.lambdify([tuple(sym.q), tuple(sym.qd)], sp.Matrix(expr).xreplace(sym.values), "numpy")
    return lambda q2, qd2: np.array(f(tuple(q2), tuple(qd2)), dtype=float)


def test_the_2n_model_has_the_elastic_parameters_as_symbols(sym, model):
    assert isinstance(sym, SymbolicModel)
    assert sym.n == 4
    assert [str(s) for s in sym.q] == ["q1", "q2", "theta1", "theta2"]
    assert [str(s) for s in sym.qd] == ["qd1", "qd2", "thetad1", "thetad2"]
    assert [str(s) for s in sym.qdd] == ["qdd1", "qdd2", "thetadd1", "thetadd2"]
    names = {str(p): p for p in sym.params}
    for i in range(2):
        assert sym.values[names[f"K{i + 1}"]] == model.stiffness[i]
        assert sym.values[names[f"Bm{i + 1}"]] == model.motor_inertia[i]
    K1, K2, B1, B2 = (names[k] for k in ("K1", "K2", "Bm1", "Bm2"))
    th1, th2 = sym.q[2], sym.q[3]
    # the blocks of the lecture: blockdiag(M(q), B_m), (c, 0), (g + K (q − θ), K (θ − q))
    assert sym.M[2:, 2:] == sp.diag(B1, B2)
    assert sym.M[:2, 2:] == sp.zeros(2, 2)
    assert list(sym.c[2:]) == [0, 0]
    assert sp.expand(sym.g[2] - K1 * (th1 - sym.q[0])) == 0
    assert sp.expand(sym.g[3] - K2 * (th2 - sym.q[1])) == 0
    links = rd.symbolic(model.robot)
    assert sp.simplify(sym.M[:2, :2] - links.M) == sp.zeros(2, 2)
    assert sp.simplify(sym.g[0] - links.g[0] - K1 * (sym.q[0] - th1)) == 0
    # τ acts on θ only
    assert sym.input_matrix == sp.Matrix([[0, 0], [0, 0], [1, 0], [0, 1]])
    assert rd.symbolic(model.robot).input_matrix == sp.eye(2)


def test_numeric_params_fold_the_numbers_in(model):
    num = rd.symbolic(model, params="numeric")
    assert num.params == ()
    assert num.M[2, 2] == sp.Rational(3, 10)
    assert sp.expand(num.g[2] - 700 * (num.q[2] - num.q[0])) == 0
    assert num.input_matrix == sp.Matrix([[0, 0], [0, 0], [1, 0], [0, 1]])
    # substitution keeps the coordinates' accelerations and the input map
    sub = rd.symbolic(model).substitute({"K1": 5})
    assert [str(s) for s in sub.qdd][2:] == ["thetadd1", "thetadd2"]
    assert sub.input_matrix == num.input_matrix


def test_the_symbolic_terms_equal_the_numeric_kernels(sym, model, rng):
    dyn = rd.dynamics(model, backend="casadi")
    M, c, g = _numbers(sym, sym.M), _numbers(sym, sym.c), _numbers(sym, sym.g)
    for _ in range(5):
        q2, qd2 = rng.uniform(-2.0, 2.0, 4), rng.uniform(-2.0, 2.0, 4)
        np.testing.assert_allclose(M(q2, qd2), dyn.mass_matrix(q2), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(c(q2, qd2).ravel(), dyn.coriolis(q2, qd2), rtol=1e-12, atol=1e-12)
        g_num = dyn.gravity(q2) + dyn.elastic_torque(q2, np.zeros(4))
        assert np.max(np.abs(dyn.elastic_torque(q2, np.zeros(4)))) > 1.0  # the spring is in the check
        np.testing.assert_allclose(g(q2, qd2).ravel(), g_num, rtol=1e-12, atol=1e-10)


def test_the_closed_form_kernels_simulate_like_the_elastic_kernels(sym, model, rng):
    # rd.dynamics(sym) takes the generalized forces of the 2N coordinates: input_matrix · τ
    closed = rd.dynamics(sym, backend="casadi")
    dyn = rd.dynamics(model, backend="casadi")
    Bu = np.array(sym.input_matrix, dtype=float)
    q2, qd2, tau = rng.uniform(-1, 1, (3, 4)), rng.uniform(-1, 1, (3, 4)), rng.uniform(-5, 5, (3, 2))
    np.testing.assert_allclose(closed.forward_dynamics(q2, qd2, tau @ Bu.T), dyn.forward_dynamics(q2, qd2, tau),
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(closed.potential_energy(q2), dyn.potential_energy(q2), rtol=1e-12, atol=1e-12)


def test_a_damped_model_is_refused_not_dropped():
    with pytest.raises(rd.ArgumentError, match=r"planar_2r_elastic.*damping D = \[0.1, 0.2\].*with_damping"):
        rd.symbolic(rd.models.planar_2r_elastic(damping=[0.1, 0.2]))


def test_the_one_link_flexible_joint():
    sym = rd.symbolic(rd.models.flexible_joint(), params="numeric")
    q, th = sym.q
    m = rd.models.flexible_joint()
    Jl = m.robot.bodies[0].inertia[2, 2] + m.robot.bodies[0].mass * 0.15 ** 2
    assert float(sym.M[0, 0]) == pytest.approx(Jl, rel=1e-12)
    # the link turns in the horizontal plane: only the spring, K = 3/2 N·m/rad
    assert sp.expand(sym.g[0] - sp.Rational(3, 2) * (q - th)) == 0
    assert sp.expand(sym.g[1] + sym.g[0]) == 0


def test_robodyn_derive_an_elastic_builtin(capsys):
    assert main(["derive", "planar_2r_elastic"]) == 0
    out = capsys.readouterr().out
    assert "m33 = Bm1" in out and "K1*(q1 - theta1)" in out and "g[4]" in out
    assert main(["derive", "flexible_joint", "--numeric"]) == 0
    assert "theta1" in capsys.readouterr().out


def test_friction_is_left_out_of_the_closed_form_with_a_warning():
    e = rd.ElasticJointRobot(rd.models.planar_2r().with_friction(viscous=0.2), [700.0, 350.0], [0.3, 0.1])
    with pytest.warns(RuntimeWarning, match="friction.*leaves it out"):
        sym = rd.symbolic(e)
    assert sym.n == 4
