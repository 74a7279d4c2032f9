"""Symbolic models → numeric CasADi functions (so a LagrangianSystem can be simulated/optimized).

:func:`to_casadi` converts SymPy expressions to CasADi ``SX`` with a small walker of its own
(shared subexpressions stay shared); :func:`numeric_model` builds the functions

* ``M(q)``, ``c(q, qd)``, ``g(q)``, ``S(q, qd)``, ``tau(q, qd, qdd)``,
* ``qdd(q, qd, tau)`` — forward dynamics ``M⁻¹ (τ − c − g)``,

and :class:`NumericModel` evaluates them batch-first on NumPy arrays, like the compiled kernels.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from robodyn.errors import RobodynError, ShapeError

__all__ = ["to_casadi", "NumericModel", "numeric_model"]

_UNARY = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
    sp.asin: ca.asin, sp.acos: ca.acos, sp.atan: ca.atan, sp.sinh: ca.sinh, sp.cosh: ca.cosh,
    sp.tanh: ca.tanh, sp.Abs: ca.fabs, sp.sign: ca.sign,
}


def to_casadi(exprs: Sequence[sp.Expr], symbols: Mapping[sp.Symbol, Any]) -> list[Any]:
    """Convert SymPy expressions to CasADi (``SX``/``MX``) given a map symbol → CasADi value.

    Raises
    ------
    RobodynError
        For a free symbol without a value, or an unsupported function.
    """
    cache: dict[sp.Basic, Any] = {}

    def walk(e: sp.Basic) -> Any:
        hit = cache.get(e)
        if hit is not None:
            return hit
        if e.is_Symbol:
            if e not in symbols:
                raise RobodynError(f"to_casadi: no value for symbol {e}")
            out = symbols[e]
        elif e.is_Number or e is sp.pi or e is sp.E:
            out = float(e)
        elif e.is_Add:
            out = 0
            for a in e.args:
                out = out + walk(a)
        elif e.is_Mul:
            out = 1
            for a in e.args:
                out = out * walk(a)
        elif e.is_Pow:
            b, x = e.args
            if x.is_Integer:
                xi = int(x)
                bb = walk(b)
                if xi == 2:
                    out = bb * bb
                elif xi == -1:
                    out = 1 / bb
                else:
                    out = bb ** xi
            elif x == sp.Rational(1, 2):
                out = ca.sqrt(walk(b))
            else:
                out = walk(b) ** walk(x)
        elif type(e) in _UNARY:
            out = _UNARY[type(e)](walk(e.args[0]))
        elif isinstance(e, sp.atan2):
            out = ca.atan2(walk(e.args[0]), walk(e.args[1]))
        else:
            raise RobodynError(f"to_casadi: unsupported expression {type(e).__name__}: {e}")
        cache[e] = out
        return out

    return [walk(sp.sympify(e)) for e in exprs]


class NumericModel:
    """CasADi functions of a symbolic model, evaluated batch-first.

    Attributes
    ----------
    functions : dict of casadi.Function
        ``"M"``, ``"c"``, ``"g"``, ``"S"``, ``"tau"``, ``"qdd"`` (inputs ``q``, ``qd``, ``qdd``,
        ``tau`` column vectors; matrix outputs ``(n, n)``).
    n : int
    """

    def __init__(self, name: str, n: int, functions: dict[str, ca.Function]):
        self.name = name
        self.n = n
        self.functions = functions

    def _call(self, fname: str, *args: Any) -> np.ndarray:
        f = self.functions[fname]
        arrs = [np.asarray(a, dtype=float) for a in args]
        for a in arrs:
            if a.ndim == 0 or a.shape[-1] != self.n:
                raise ShapeError(f"{self.name}.{fname}: expected arrays of shape (..., {self.n}), got {a.shape}")
        batch = np.broadcast_shapes(*[a.shape[:-1] for a in arrs])
        flat = [np.broadcast_to(a, batch + (self.n,)).reshape(-1, self.n) for a in arrs]
        N = flat[0].shape[0]
        out_shape = f.size_out(0)
        if N == 0:
            res = np.zeros((0,) + out_shape)
        elif N == 1:
            res = np.asarray(f(*[x[0] for x in flat]), dtype=float)[None]
        else:
            fm = f.map(N)
            res = np.asarray(fm(*[x.T for x in flat]), dtype=float)  # (rows, cols * N)
            r, c = out_shape
            res = res.reshape(r, N, c).transpose(1, 0, 2)
        if out_shape[1] == 1:
            return res[..., 0].reshape(batch + (out_shape[0],))
        return res.reshape(batch + out_shape)

    def mass_matrix(self, q: Any) -> np.ndarray:
        """M(q), ``(..., n, n)``."""
        return self._call("M", q)

    def coriolis(self, q: Any, qd: Any) -> np.ndarray:
        """c(q, q̇), ``(..., n)``."""
        return self._call("c", q, qd)

    def coriolis_matrix(self, q: Any, qd: Any) -> np.ndarray:
        """S(q, q̇) (Christoffel), ``(..., n, n)``."""
        return self._call("S", q, qd)

    def gravity(self, q: Any) -> np.ndarray:
        """g(q), ``(..., n)``."""
        return self._call("g", q)

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """τ = M q̈ + c + g, ``(..., n)``."""
        return self._call("tau", q, qd, qdd)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> np.ndarray:
        """q̈ = M⁻¹ (τ − c − g), ``(..., n)``."""
        return self._call("qdd", q, qd, tau)

    def __repr__(self) -> str:
        return f"NumericModel(name={self.name!r}, n={self.n})"


def numeric_model(sym: Any, values: Mapping[Any, float] | None = None) -> NumericModel:
    """CasADi functions of a :class:`robodyn.closed_form.SymbolicModel`.

    Parameters
    ----------
    sym : SymbolicModel
    values : mapping, optional
        Numbers of parameters (symbol or name → value), overriding ``sym.values``.

    Raises
    ------
    RobodynError
        If some parameter has no value.
    """
    n = sym.n
    vals = sym.numeric_values(values)
    missing = [p for p in sym.params if p not in vals]
    if missing:
        raise RobodynError(f"{sym.name}: no values for parameters {', '.join(map(str, missing))}")
    q, qd, qdd, tau = (ca.SX.sym(nm, n) for nm in ("q", "qd", "qdd", "tau"))
    table: dict[sp.Symbol, Any] = {p: float(v) for p, v in vals.items()}
    for i in range(n):
        table[sym.q[i]] = q[i]
        table[sym.qd[i]] = qd[i]
        table[sym.qdd[i]] = qdd[i]
    Ml = to_casadi(list(sym.M), table)
    cl = to_casadi(list(sym.c), table)
    gl = to_casadi(list(sym.g), table)
    Sl = to_casadi(list(sym.S), table)
    S = ca.reshape(ca.vertcat(*[ca.SX(x) for x in Sl]), n, n).T
    M = ca.reshape(ca.vertcat(*[ca.SX(x) for x in Ml]), n, n).T
    c = ca.vertcat(*[ca.SX(x) for x in cl])
    g = ca.vertcat(*[ca.SX(x) for x in gl])
    fs = {
        "M": ca.Function("M", [q], [M], ["q"], ["M"]),
        "c": ca.Function("c", [q, qd], [c], ["q", "qd"], ["c"]),
        "g": ca.Function("g", [q], [g], ["q"], ["g"]),
        "S": ca.Function("S", [q, qd], [S], ["q", "qd"], ["S"]),
        "tau": ca.Function("tau", [q, qd, qdd], [ca.mtimes(M, qdd) + c + g], ["q", "qd", "qdd"], ["tau"]),
        "qdd": ca.Function("qdd", [q, qd, tau], [ca.solve(M, tau - c - g)], ["q", "qd", "tau"], ["qdd"]),
    }
    return NumericModel(sym.name, n, fs)
