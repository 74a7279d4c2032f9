"""rd.symbolic: the Euler–Lagrange closed forms of the textbook robots against hand-written
expressions (De Luca, Robotics 2), exact numeric parameters, timing, argument errors."""

from __future__ import annotations

import math
import re
import time

import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from robodyn.errors import DescriptionError, RobodynError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs, same, same_matrix, syms


cos, sin = sp.cos, sp.sin


def test_planar_2r_textbook():
    sym = rs.symbolic(models.planar_2r())
    s = syms(sym)
    m1, m2, l1, lc1, lc2, I1, I2, g0 = (s[k] for k in "m1 m2 l1 lc1 lc2 I1 I2 g0".split())
    q1, q2, qd1, qd2 = s["q1"], s["q2"], s["qd1"], s["qd2"]
    M = sp.Matrix([
        [I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * cos(q2)), I2 + m2 * (lc2**2 + l1 * lc2 * cos(q2))],
        [I2 + m2 * (lc2**2 + l1 * lc2 * cos(q2)), I2 + m2 * lc2**2],
    ])
    c = sp.Matrix([-m2 * l1 * lc2 * sin(q2) * (2 * qd1 * qd2 + qd2**2), m2 * l1 * lc2 * sin(q2) * qd1**2])
    g = sp.Matrix([g0 * (m1 * lc1 + m2 * l1) * cos(q1) + g0 * m2 * lc2 * cos(q1 + q2), g0 * m2 * lc2 * cos(q1 + q2)])
    assert same_matrix(sym.M, M, sym.q)
    assert same_matrix(sym.c, c, sym.q)
    assert same_matrix(sym.g, g, sym.q)
    # the sympy.simplify opinion on the same differences
    assert sp.simplify(sym.M[0, 0] - M[0, 0]) == 0
    assert set(sym.params) == {m1, m2, l1, lc1, lc2, I1, I2, g0}
    assert sym.values[lc2] == pytest.approx(0.4)
    # kinetic energy and Christoffel factorization
    assert same(sym.T, (sym.qd.T * M * sym.qd)[0] / 2, sym.q)
    assert same_matrix(sym.S * sym.qd, c, sym.q)
    assert same(sym.christoffel[0, 0, 1], -m2 * l1 * lc2 * sin(q2), sym.q)


def test_planar_2r_numeric_params_are_exact():
    sym = rs.symbolic(models.planar_2r(), params="numeric")
    assert sym.params == ()
    q2 = sym.q[1]
    # m22 = I2 + m2 lc2^2 = 0.08 + 1.5 * 0.16
    assert sym.M[1, 1] == sp.Rational(8, 100) + sp.Rational(3, 2) * sp.Rational(16, 100)
    assert same(sym.M[0, 1], sp.Rational(32, 100) + sp.Rational(6, 10) * cos(q2), sym.q)


def test_planar_3r_textbook():
    sym = rs.symbolic(models.planar_3r())
    s = syms(sym)
    m1, m2, m3, l1, l2, lc1, lc2, lc3, I1, I2, I3, g0 = (
        s[k] for k in "m1 m2 m3 l1 l2 lc1 lc2 lc3 I1 I2 I3 g0".split())
    q1, q2, q3 = s["q1"], s["q2"], s["q3"]
    c2, c3, c23 = cos(q2), cos(q3), cos(q2 + q3)
    c1, c12, c123 = cos(q1), cos(q1 + q2), cos(q1 + q2 + q3)
    m11 = (I1 + I2 + I3 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
           + m3 * (l1**2 + l2**2 + lc3**2 + 2 * l1 * l2 * c2 + 2 * l1 * lc3 * c23 + 2 * l2 * lc3 * c3))
    m12 = (I2 + I3 + m2 * (lc2**2 + l1 * lc2 * c2)
           + m3 * (l2**2 + lc3**2 + l1 * l2 * c2 + l1 * lc3 * c23 + 2 * l2 * lc3 * c3))
    m13 = I3 + m3 * (lc3**2 + l1 * lc3 * c23 + l2 * lc3 * c3)
    m22 = I2 + I3 + m2 * lc2**2 + m3 * (l2**2 + lc3**2 + 2 * l2 * lc3 * c3)
    m23 = I3 + m3 * (lc3**2 + l2 * lc3 * c3)
    m33 = I3 + m3 * lc3**2
    M = sp.Matrix([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])
    g = sp.Matrix([
        g0 * ((m1 * lc1 + (m2 + m3) * l1) * c1 + (m2 * lc2 + m3 * l2) * c12 + m3 * lc3 * c123),
        g0 * ((m2 * lc2 + m3 * l2) * c12 + m3 * lc3 * c123),
        g0 * m3 * lc3 * c123,
    ])
    assert same_matrix(sym.M, M, sym.q)
    assert same_matrix(sym.g, g, sym.q)
    # c from the Christoffel symbols of the hand-written M
    n, q, qd = 3, sym.q, sym.qd
    c = sp.Matrix([sum(sp.Rational(1, 2) * (M[i, j].diff(q[k]) + M[i, k].diff(q[j]) - M[j, k].diff(q[i]))
                       * qd[j] * qd[k] for j in range(n) for k in range(n)) for i in range(n)])
    assert same_matrix(sym.c, c, sym.q)


def test_pr_textbook():
    sym = rs.symbolic(models.pr())
    s = syms(sym)
    m1, m2, lc2, I2, g0, q2, qd2 = (s[k] for k in "m1 m2 lc2 I2 g0 q2 qd2".split())
    M = sp.Matrix([[m1 + m2, m2 * lc2 * cos(q2)], [m2 * lc2 * cos(q2), I2 + m2 * lc2**2]])
    assert same_matrix(sym.M, M, sym.q)
    assert same_matrix(sym.c, [-m2 * lc2 * sin(q2) * qd2**2, 0], sym.q)
    assert same_matrix(sym.g, [g0 * (m1 + m2), g0 * m2 * lc2 * cos(q2)], sym.q)


def test_cartesian_textbook():
    sym = rs.symbolic(models.cartesian_2p())
    s = syms(sym)
    m1, m2, g0 = s["m1"], s["m2"], s["g0"]
    assert sym.M == sp.ImmutableMatrix([[m1 + m2, 0], [0, m2]])
    assert sym.c == sp.ImmutableMatrix([0, 0])
    assert same_matrix(sym.g, [g0 * (m1 + m2), 0], sym.q)


@pytest.mark.parametrize("angle, cosine", [(math.pi / 4, sp.sqrt(2) / 2), (math.pi / 3, sp.Rational(1, 2))])
def test_skew_cartesian_textbook(angle, cosine):
    sym = rs.symbolic(models.skew_cartesian_2p(angle=angle))
    s = syms(sym)
    m1, m2, g0 = s["m1"], s["m2"], s["g0"]
    assert same_matrix(sym.M, [[m1 + m2, m2 * cosine], [m2 * cosine, m2]], sym.q)
    assert same_matrix(sym.c, [0, 0], sym.q)
    assert same_matrix(sym.g, [g0 * (m1 + m2), g0 * m2 * cosine], sym.q)


def test_planar_3r_simplified_under_10_s():
    import time

    t0 = time.perf_counter()
    sym = rs.symbolic(models.planar_3r())
    sym.M, sym.c, sym.g, sym.S
    assert time.perf_counter() - t0 < 10.0
    assert sym.simplified


@pytest.mark.slow
def test_puma560_with_cse_under_60_s():
    import time

    t0 = time.perf_counter()
    sym = rs.symbolic(models.puma560())
    assert not sym.simplified
    repl, (M, c, g) = sym.cse()
    assert time.perf_counter() - t0 < 60.0
    assert M.shape == (6, 6) and c.shape == (6, 1) and g.shape == (6, 1)


def test_symbolic_argument_errors():
    with pytest.raises(DescriptionError) as exc:
        rs.symbolic(3)
    assert str(exc.value) == "symbolic: expected a Robot, LagrangianSystem or SymbolicModel, got int"
    assert isinstance(exc.value, TypeError)
    for model in (models.planar_2r(), parallelogram()):
        with pytest.raises(RobodynError, match=re.escape("params must be 'symbolic' or 'numeric', got 'num'")):
            rs.symbolic(model, params="num")



# ---------------------------------------------------------------- options
def test_symbolic_rejects_bad_simplify_and_non_models():
    robot = models.planar_2r()
    with pytest.raises(rd.ArgumentError, match=re.escape("symbolic: simplify must be True, False or 'auto', got 'yes'")):
        rs.symbolic(robot, simplify="yes")
    with pytest.raises(rd.ArgumentError, match=re.escape("symbolic: expected a Robot, LagrangianSystem or SymbolicModel, got str")):
        rs.symbolic("planar_2r")
    from robodyn.closed_form._errors import ClosedFormArgumentError

    assert issubclass(ClosedFormArgumentError, rd.ArgumentError) and issubclass(ClosedFormArgumentError, ValueError)


def test_symbolic_of_a_symbolic_model_applies_the_options():
    sym = rs.symbolic(models.planar_2r())
    assert rs.symbolic(sym) is sym
    raw = rs.symbolic(sym, simplify=False)
    assert not raw.simplified and raw.params == sym.params
    assert rs.symbolic(raw, simplify=True).simplified
    num = rs.symbolic(sym, params="numeric")
    assert num.params == () and num.M[1, 1] == sp.Rational(8, 100) + sp.Rational(3, 2) * sp.Rational(16, 100)


def test_substitute_and_values_refuse_unknown_parameters():
    sym = rs.symbolic(models.planar_2r())
    msg = "unknown parameter 'x' (parameters: m1, m2, l1, lc1, lc2, I1, I2, g0)"
    with pytest.raises(rd.ArgumentError, match=re.escape("substitute: " + msg)):
        sym.substitute({"x": 1})
    with pytest.raises(rd.ArgumentError, match=re.escape("substitute: unknown parameter 'q1'")):
        sym.substitute({sym.q[0]: 0})  # a coordinate is not a parameter
    with pytest.raises(rd.ArgumentError, match=re.escape("values: " + msg)):
        sym.numeric_values({"x": 1.0})
    with pytest.raises(rd.ArgumentError, match=re.escape("values: value of m1 must be a real number, got 'heavy'")):
        sym.numeric_values({"m1": "heavy"})
    with pytest.raises(rd.ArgumentError, match=re.escape("substitute: simplify must be True or False, got 'no'")):
        sym.substitute({"m1": 2}, simplify="no")
    assert sym.substitute({"m1": 2}).M[0, 0].has(sp.Symbol("m1", real=True)) is False
    assert sym.numeric_values({"m1": 2.0})[syms(sym)["m1"]] == 2.0


def test_cse_is_a_named_tuple_and_checks_its_terms():
    sym = rs.symbolic(models.planar_2r(), simplify=False)
    form = sym.cse(terms=("M", "g"))
    repl, (M, g) = form
    assert form.replacements is repl and M.shape == (2, 2) and g.shape == (2, 1)
    with pytest.raises(rd.ArgumentError, match=re.escape("cse: unknown term(s) 'T' (expected some of M, c, g, S)")):
        sym.cse(terms=("T",))
    with pytest.raises(rd.ArgumentError, match=re.escape("cse: no terms (expected some of M, c, g, S)")):
        sym.cse(terms=())


def test_numeric_params_of_a_symbolic_model_need_every_value():
    sym = rs.symbolic(models.planar_2r())
    m9 = sp.Symbol("m9", real=True)
    partial = sym.substitute({"m1": m9})  # m9 has no value
    with pytest.raises(rd.ArgumentError, match=re.escape("symbolic: params='numeric' needs a value for every "
                                                         "parameter of 'planar_2r'; none for m9")):
        rs.symbolic(partial, params="numeric")
