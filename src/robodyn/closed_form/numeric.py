"""Symbolic models → SX terms for the kernel registry (so a LagrangianSystem has the kernels of a robot).

:func:`to_casadi` converts SymPy expressions to CasADi ``SX`` with a small walker of its own
(shared subexpressions stay shared); :func:`to_sx` assembles a SymPy matrix (or list) into one
``SX`` matrix; :func:`casadi_terms` turns a whole model into ``SX`` graphs (M, c, g, S, T, U).
On top of those:

* :class:`ClosedFormTerms` gives the terms of a closed form through the protocol of
  :class:`robodyn.graphs.terms.ModelTerms`, and :func:`numeric_kernels` (``sym.numeric_kernels()``,
  ``system.numeric_kernels()``) makes them: ``rd.dynamics(system)`` builds the kernels of
  :mod:`robodyn.graphs.registry` from them with the same builders as a robot's (forward dynamics
  by the same LDLᵀ solve, derivatives by the same AD);
* :func:`numeric_model` (``sym.numeric()``, ``rd.numeric_model``) gives a :class:`NumericModel`:
  those registry kernels on CasADi's evaluator (no compiler), with the ``casadi.Function`` s of
  M, c, g, S, τ and q̈ in :attr:`NumericModel.functions`. There is no evaluator here: numbers
  cross NumPy ↔ CasADi in :mod:`robodyn.kernels.evaluate` only.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping, Sequence

import casadi as ca
import sympy as sp

from robodyn.errors import RobodynError
from robodyn.graphs.terms import Dims
from robodyn.kernels.dynamics import SystemDynamics

__all__ = ["to_casadi", "to_sx", "casadi_terms", "CasadiTerms", "ClosedFormTerms", "NumericModel",
           "numeric_model", "numeric_kernels", "fingerprint"]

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


def to_sx(exprs: Any, symbols: Mapping[sp.Symbol, Any]) -> ca.SX:
    """One ``SX`` of SymPy expressions: a matrix keeps its shape (row/column order as in SymPy),
    a scalar gives a 1x1, a flat sequence a column. The single SymPy → CasADi assembly used by
    :func:`numeric_model`, :func:`numeric_kernels`, the properties check and the structure probe."""
    if isinstance(exprs, (sp.MatrixBase, sp.NDimArray)):
        shape = tuple(exprs.shape)
        flat = list(exprs)  # row-major
    elif isinstance(exprs, (list, tuple)):
        flat = list(exprs)
        shape = (len(flat), 1)
    else:
        flat, shape = [exprs], (1, 1)
    if len(shape) != 2:
        raise RobodynError(f"to_sx: expected a matrix or a sequence, got shape {shape}")
    r, c = shape
    vals = [ca.SX(x) for x in to_casadi(flat, symbols)]
    if not vals:
        return ca.SX(r, c)
    col = ca.vertcat(*vals)  # row-major flat
    return ca.reshape(col, c, r).T


@dataclass
class CasadiTerms:
    """SX graphs of a symbolic model at fixed parameter values (see :func:`casadi_terms`)."""

    n: int
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    tau: ca.SX
    M: ca.SX
    c: ca.SX
    g: ca.SX
    S: ca.SX
    T: ca.SX
    U: ca.SX


def _values_table(sym: Any, values: Mapping[Any, float] | None) -> dict[sp.Symbol, Any]:
    vals = sym.numeric_values(values)
    missing = [p for p in sym.params if p not in vals]
    if missing:
        raise RobodynError(f"{sym.name}: no values for parameters {', '.join(map(str, missing))}")
    return {p: float(v) for p, v in vals.items()}


def casadi_terms(sym: Any, values: Mapping[Any, float] | None = None, *,
                 table: Mapping[sp.Symbol, Any] | None = None) -> CasadiTerms:
    """M, c, g, S, T, U of a :class:`SymbolicModel` as CasADi ``SX`` in fresh column symbols
    ``q``, ``qd``, ``qdd``, ``tau`` (n, 1).

    ``values`` override ``sym.values``; ``table`` (symbol → number) replaces them altogether.

    Raises
    ------
    RobodynError
        If some parameter has no value.
    """
    n = sym.n
    tab = dict(_values_table(sym, values) if table is None else table)
    q, qd, qdd, tau = (ca.SX.sym(nm, n) for nm in ("q", "qd", "qdd", "tau"))
    for i in range(n):
        tab[sym.q[i]] = q[i]
        tab[sym.qd[i]] = qd[i]
        tab[sym.qdd[i]] = qdd[i]
    M = to_sx(sym.M, tab)
    c = to_sx(sym.c, tab)
    g = to_sx(sym.g, tab)
    S = to_sx(sym.S, tab)
    U = to_sx(sym.U, tab)
    T = 0.5 * ca.dot(qd, ca.mtimes(M, qd))
    return CasadiTerms(n, q, qd, qdd, tau, M, c, g, S, T, U)


def fingerprint(sym: Any, table: Mapping[sp.Symbol, float]) -> str:
    """Hex SHA-256 of everything the kernels are computed from: the coordinate and velocity
    names, M(q) and U(q), the parameter values (exact float ``repr``) and the sources that derive
    c, g, S from them and convert them to SX (:func:`source_hash`). Any change of an expression,
    a value or that code changes it."""
    h = hashlib.sha256()
    h.update(b"robodyn.closed_form.kernels/2\0" + source_hash().encode())
    h.update(repr((sym.n, [str(s) for s in sym.q], [str(s) for s in sym.qd])).encode())
    h.update(b"\0M\0" + sp.srepr(sp.ImmutableMatrix(sym.M)).encode())
    h.update(b"\0U\0" + sp.srepr(sp.sympify(sym.U)).encode())
    items = sorted((sp.srepr(k), repr(float(v))) for k, v in table.items())
    h.update(b"\0values\0" + repr(items).encode())
    return h.hexdigest()


#: the closed-form modules that shape the terms beyond M and U: c, g, S (lagrange) and SX (here)
TERM_SOURCES = ("lagrange.py", "numeric.py")


@lru_cache(maxsize=None)
def source_hash() -> str:
    """SHA-256 of :data:`TERM_SOURCES` (part of every closed-form fingerprint)."""
    folder = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in TERM_SOURCES:
        h.update(name.encode() + b"\0" + (folder / name).read_bytes() + b"\0")
    return h.hexdigest()


class ClosedFormTerms:
    """The terms of a :class:`SymbolicModel` at fixed parameter values, as SX graphs.

    Implements :class:`robodyn.graphs.terms.ModelTerms` (no kinematics, no extensions: a closed
    form has neither end effector nor motors and friction). The SymPy → SX conversion runs once,
    on the first graph asked for.

    Parameters
    ----------
    sym : SymbolicModel
    table : mapping
        Parameter symbol → value (every parameter of ``sym``).
    """

    kinematics = False
    extensions: tuple = ()

    def __init__(self, sym: Any, table: Mapping[sp.Symbol, float]) -> None:
        self.name = sym.name
        self.dims = Dims(sym.n, sym.n)
        self.fingerprint = fingerprint(sym, table)
        self._sym, self._table = sym, dict(table)
        self._fns: dict[str, ca.Function] | None = None

    def _f(self, key: str) -> ca.Function:
        if self._fns is None:
            t = casadi_terms(self._sym, table=self._table)
            q, qd = t.q, t.qd
            self._fns = {
                "M": ca.Function("M", [q], [t.M]), "c": ca.Function("c", [q, qd], [t.c]),
                "g": ca.Function("g", [q], [t.g]), "S": ca.Function("S", [q, qd], [t.S]),
                "U": ca.Function("U", [q], [t.U]),
            }
        return self._fns[key]

    def mass_matrix(self, q: ca.SX) -> ca.SX:
        """``M(q)`` ``(n, n)`` of the closed form."""
        return self._f("M")(q)

    def rigid_torque(self, q: ca.SX, qd: ca.SX | None, qdd: ca.SX | None, *, gravity: bool = True) -> ca.SX:
        """``M(q) q̈ + c(q, q̇) (+ g(q))`` ``(n, 1)``; ``None`` for ``qd``/``qdd`` means zero."""
        tau = ca.SX(self.dims.n, 1)
        if qdd is not None:
            tau = tau + ca.mtimes(self.mass_matrix(q), qdd)
        if qd is not None:
            tau = tau + self._f("c")(q, qd)
        if gravity:
            tau = tau + self._f("g")(q)
        return tau

    def coriolis_matrix(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """``S(q, q̇)`` ``(n, n)`` from the Christoffel symbols of the closed form."""
        return self._f("S")(q, qd)

    def kinetic_energy(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """``T = ½ q̇ᵀ M(q) q̇``."""
        return 0.5 * ca.dot(qd, ca.mtimes(self.mass_matrix(q), qd))

    def potential_energy(self, q: ca.SX) -> ca.SX:
        """``U(q)`` of the closed form."""
        return self._f("U")(q)

    def __repr__(self) -> str:
        return f"ClosedFormTerms(name={self.name!r}, n={self.dims.n})"


def numeric_kernels(sym: Any, values: Mapping[Any, float] | None = None) -> ClosedFormTerms:
    """The terms ``rd.dynamics`` builds a closed form's kernels from (``sym.numeric_kernels()``).

    Parameters
    ----------
    sym : SymbolicModel
    values : mapping, optional
        Numbers of parameters (symbol or name → value), overriding ``sym.values``.

    Returns
    -------
    ClosedFormTerms
        With ``dims``, ``fingerprint`` (the kernel cache key) and the SX graphs of M, c, g, S,
        T, U; every kernel of the registry but the kinematic ones is built from them.

    Raises
    ------
    RobodynError
        If some parameter has no value (checked here, before any graph is built).
    """
    return ClosedFormTerms(sym, _values_table(sym, values))


class NumericModel(SystemDynamics):
    """The registry kernels of a symbolic model on CasADi's evaluator, batch-first.

    The methods of :class:`robodyn.kernels.dynamics.SystemDynamics` (``mass_matrix``,
    ``coriolis``, ``coriolis_matrix``, ``gravity``, ``inverse_dynamics``, ``forward_dynamics``,
    the energies and the derivatives), evaluated by CasADi's in-process evaluator: nothing is
    compiled. ``rd.dynamics(sym)`` gives the same kernels compiled.

    Parameters
    ----------
    sym : SymbolicModel
    values : mapping, optional
        Numbers of parameters (symbol or name → value), overriding ``sym.values``.

    Attributes
    ----------
    name : str
    n : int
    functions : dict of casadi.Function
        ``"M"``, ``"c"``, ``"g"``, ``"S"``, ``"tau"``, ``"qdd"``: the registry kernels
        ``mass_matrix``, ``coriolis``, ``gravity``, ``coriolis_matrix``, ``inverse_dynamics``,
        ``forward_dynamics`` with inputs ``q``, ``qd``, ``qdd``, ``tau`` ``(n, 1)`` and one output
        named like the key, matrices ``(n, n)``.

    Raises
    ------
    RobodynError
        If some parameter has no value.
    """

    #: key of :attr:`functions` → registry kernel
    FUNCTIONS = {"M": "mass_matrix", "c": "coriolis", "g": "gravity", "S": "coriolis_matrix",
                 "tau": "inverse_dynamics", "qdd": "forward_dynamics"}

    def __init__(self, sym: Any, values: Mapping[Any, float] | None = None) -> None:
        super().__init__(sym, backend="casadi", terms=numeric_kernels(sym, values))
        self.name = sym.name
        self._named: dict[str, ca.Function] | None = None

    @property
    def functions(self) -> dict[str, ca.Function]:
        """The ``casadi.Function`` s of M, c, g, S, τ, q̈ (see the class docstring)."""
        if self._named is None:
            named = {}
            for key, kernel in self.FUNCTIONS.items():
                f = self.function(kernel)
                ins = [ca.SX.sym(f.name_in(k), f.size1_in(k)) for k in range(f.n_in())]
                out = f(*ins)  # matrices come in their shape (dyn.function)
                named[key] = ca.Function(key, ins, [out], f.name_in(), [key])
            self._named = named
        return self._named

    def __repr__(self) -> str:
        return f"NumericModel(name={self.name!r}, n={self.n})"


def numeric_model(sym: Any, values: Mapping[Any, float] | None = None) -> NumericModel:
    """``NumericModel(sym, values)``: the registry kernels of a :class:`robodyn.closed_form.SymbolicModel`
    on CasADi's evaluator (``sym.numeric()``); parameters and errors as for :class:`NumericModel`."""
    return NumericModel(sym, values)
