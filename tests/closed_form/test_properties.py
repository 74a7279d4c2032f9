"""Properties of the model: M symmetric positive definite, Mdot - 2S skew, other factorizations."""

from __future__ import annotations

import pytest
import sympy as sp

from robodyn import models
from tests.closed_form._helpers import rs, same


@pytest.mark.parametrize("name", ["planar_2r", "pr", "cartesian_2p", "planar_3r"])
def test_properties(name):
    sym = rs.symbolic(models.get(name))
    rep = sym.check_properties(n_samples=50)
    assert rep.symmetric and rep.positive_definite_numeric and rep.skew_symmetric
    assert rep.alternative_valid and not rep.alternative_skew
    assert rep.regressor_exact and rep.rank == len(rep.base_parameters) > 0
    assert rep.ok


def test_mdot_minus_2s_skew_and_alternative_not_skew_2r():
    sym = rs.symbolic(models.planar_2r())
    W = sp.Matrix(sym.Mdot) - 2 * sp.Matrix(sym.S)
    assert all(same(W[i, j] + W[j, i], 0, sym.q) for i in range(2) for j in range(2))
    from robodyn.closed_form.properties import alternative_factorization

    Sp = alternative_factorization(sym)
    assert all(same(e, 0, sym.q) for e in (Sp * sym.qd - sp.Matrix(sym.c)))
    W2 = sp.Matrix(sym.Mdot) - 2 * Sp
    assert not same(W2[0, 1] + W2[1, 0], 0, sym.q)



def test_properties_of_a_raw_model_are_checked_numerically():
    """Unsimplified models (the large robots) take the numeric path: same verdicts."""
    rep = rs.symbolic(models.planar_2r(), simplify=False).check_properties(n_samples=10)
    assert rep.symmetric and rep.positive_definite_numeric and rep.skew_symmetric
    assert rep.alternative_valid and not rep.alternative_skew and rep.n_samples == 10
    assert rep.min_eigenvalue == pytest.approx(rs.symbolic(models.planar_2r()).check_properties(
        n_samples=10, regressor=False).min_eigenvalue, rel=1e-12)


@pytest.mark.parametrize("kw, msg", [
    (dict(n_samples=0), "check_properties: n_samples must be a positive integer, got 0"),
    (dict(n_samples=2.0), "check_properties: n_samples must be a positive integer, got 2.0"),
    (dict(seed=-3), "check_properties: seed must be a non-negative integer, got -3"),
    (dict(regressor="no"), "check_properties: regressor must be True or False, got 'no'"),
])
def test_properties_option_errors(kw, msg):
    import robodyn as rd

    with pytest.raises(rd.ArgumentError) as exc:
        rs.symbolic(models.pendulum()).check_properties(**kw)
    assert str(exc.value) == msg
