"""Linearity in the dynamic parameters: τ = Y π, base parameters, the standard regressor."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

from robodyn import models
from tests.closed_form._helpers import rs, same, syms


def test_regressor_reproduces_tau_and_base_parameters_2r():
    sym = rs.symbolic(models.planar_2r())
    reg = rs.regressor(sym)
    assert all(same(e, 0, sym.q) for e in reg.tau - sp.Matrix(sym.tau))
    beta, r = rs.base_parameters(reg)
    assert r == 5  # the textbook's a1..a3 and the two gravity coefficients
    s = syms(sym)
    assert any(sp.expand(b - s["l1"] * s["lc2"] * s["m2"]) == 0 for b in beta)


def test_standard_regressor_numeric_tau_matches_kernels(rng):
    robot = models.planar_2r()
    reg = rs.standard_regressor(robot)
    chain_vals = reg.values
    # standard parameters from the robot: m, m c, J about the DH frame origin
    pi_vals = []
    for L in robot.dh:
        m, c, Ic = L.mass, np.asarray(L.com), np.asarray(L.inertia)
        J = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        pi_vals += [m, *(m * c), J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]]
    extra = sorted((s for s in reg.Y.free_symbols if s not in set(reg.variables)), key=str)
    f = sp.lambdify(list(reg.variables) + extra, reg.Y * sp.Matrix(pi_vals), "numpy")
    from robodyn.kernels.dynamics import dynamics

    dyn = dynamics(robot, backend="casadi")
    for _ in range(3):
        x = rng.normal(size=6)
        tau = np.asarray(f(*x, *[chain_vals[s] for s in extra]), dtype=float).ravel()
        assert np.allclose(tau, dyn.inverse_dynamics(x[:2], x[2:4], x[4:]), atol=1e-10)



def test_regressor_functions_check_their_arguments():
    import robodyn as rd
    from robodyn.models.closed_chains import parallelogram

    sym = rs.symbolic(models.planar_2r())
    with pytest.raises(rd.ArgumentError, match="regressor: expected a SymbolicModel, Robot or LagrangianSystem, got int"):
        rs.regressor(3)
    with pytest.raises(rd.ArgumentError, match="base_parameters: expected a SymbolicModel, Robot or LagrangianSystem, got str"):
        rs.base_parameters("2r")
    with pytest.raises(rd.ArgumentError, match="standard_regressor: needs a serial Robot"):
        rs.standard_regressor(parallelogram())
    with pytest.raises(rd.ArgumentError, match="standard_regressor: simplify must be True or False, got 1"):
        rs.standard_regressor(models.pendulum(), simplify=1)
    for kw, msg in ((dict(n_samples=0), "n_samples must be a positive integer, got 0"),
                    (dict(seed=-1), "seed must be a non-negative integer, got -1"),
                    (dict(tol=0.0), "tol must be a number in (0, 1), got 0.0"),
                    (dict(tol=float("nan")), "tol must be a number in (0, 1), got nan")):
        with pytest.raises(rd.ArgumentError, match=re.escape("base_parameters: " + msg)):
            rs.base_parameters(sym, **kw)


def test_base_parameters_is_a_named_tuple_and_takes_models():
    sym = rs.symbolic(models.planar_2r())
    res = rs.base_parameters(sym)
    beta, r = res
    assert res.rank == r == 5 and res.beta == beta
    assert rs.base_parameters(models.planar_2r()).rank == 5  # a robot stands for its closed form
    assert rs.regressor(models.planar_2r()).pi == rs.regressor(sym).pi
