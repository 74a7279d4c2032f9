"""Canonical trigonometric forms and their abbreviations."""

from __future__ import annotations

import sympy as sp


def test_difference_abbreviation_is_parenthesised():
    from robodyn.closed_form.trig import abbreviation

    assert abbreviation((-1, 1), ["1", "2"], "c") == "c(2-1)"
    assert abbreviation((-1, 1), ["1", "2"], "s", latex=True) == "s_{2-1}"
    assert abbreviation((1, 1), ["1", "2"], "c") == "c12"



def test_compact_is_a_named_tuple():
    from robodyn.closed_form.trig import Compact, compact

    q1, q2 = sp.symbols("q1 q2", real=True)
    res = compact(3 * sp.cos(q1 + q2), [q1, q2])
    expr, legend = res
    assert isinstance(res, Compact) and res.expr is expr and res.legend is legend
    c12 = sp.Symbol("c12", real=True)
    assert expr == 3 * c12 and legend == {c12: sp.cos(q1 + q2, evaluate=False)}
