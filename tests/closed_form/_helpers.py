"""Helpers for the symbolic tests."""

from __future__ import annotations

import importlib

import sympy as sp

from robodyn.closed_form import trig

#: the ``robodyn.closed_form`` package itself (``robodyn.closed_form`` as an attribute may be the
#: function ``rd.symbolic`` once it is exported from ``robodyn``)
rs = importlib.import_module("robodyn.closed_form")


def syms(sym):
    """Name → symbol of a model's parameters, joint variables and velocities."""
    out = {str(s): s for s in sym.params}
    out.update({str(s): s for s in list(sym.q) + list(sym.qd) + list(sym.qdd)})
    return out


def same(a, b, q) -> bool:
    """Exact equality of two expressions (canonical trigonometric form), with sympy.simplify as a
    second opinion on small expressions."""
    d = sp.sympify(a) - sp.sympify(b)
    return trig.is_zero(d, tuple(q))


def same_matrix(A, B, q) -> bool:
    A, B = sp.Matrix(A), sp.Matrix(B)
    return A.shape == B.shape and all(same(x, y, q) for x, y in zip(A, B))
