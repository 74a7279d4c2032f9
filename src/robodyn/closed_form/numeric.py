"""Symbolic models → numeric CasADi functions (so a LagrangianSystem can be simulated/optimized).

:func:`to_casadi` converts SymPy expressions to CasADi ``SX`` with a small walker of its own
(shared subexpressions stay shared); :func:`to_sx` assembles a SymPy matrix (or list) into one
``SX`` matrix; :func:`casadi_terms` turns a whole model into ``SX`` graphs (M, c, g, S, T, U).
On top of those:

* :func:`numeric_model` builds the functions ``M(q)``, ``c(q, qd)``, ``g(q)``, ``S(q, qd)``,
  ``tau(q, qd, qdd)``, ``qdd(q, qd, tau)`` (forward dynamics ``M⁻¹ (τ − c − g)``), and
  :class:`NumericModel` evaluates them batch-first on NumPy arrays;
* :func:`numeric_kernels` gives the kernel protocol of ``rd.dynamics``:
  ``(n, fingerprint, {kernel name: factory})``, the factories building ``casadi.Function``
  objects of the same form as the compiled Newton–Euler kernels (``rd_<kernel>``, inputs
  ``q``, ``qd``, ``qdd``, ``tau``, one dense output ``out``, matrices row-major).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from robodyn.errors import RobodynError, ShapeError

__all__ = ["to_casadi", "to_sx", "casadi_terms", "CasadiTerms", "NumericModel", "numeric_model",
           "numeric_kernels", "fingerprint"]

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
    t = casadi_terms(sym, values)
    q, qd, qdd, tau, M, c, g, S = t.q, t.qd, t.qdd, t.tau, t.M, t.c, t.g, t.S
    fs = {
        "M": ca.Function("M", [q], [M], ["q"], ["M"]),
        "c": ca.Function("c", [q, qd], [c], ["q", "qd"], ["c"]),
        "g": ca.Function("g", [q], [g], ["q"], ["g"]),
        "S": ca.Function("S", [q, qd], [S], ["q", "qd"], ["S"]),
        "tau": ca.Function("tau", [q, qd, qdd], [ca.mtimes(M, qdd) + c + g], ["q", "qd", "qdd"], ["tau"]),
        "qdd": ca.Function("qdd", [q, qd, tau], [ca.solve(M, tau - c - g)], ["q", "qd", "tau"], ["qdd"]),
    }
    return NumericModel(sym.name, sym.n, fs)


#: kernel name → inputs, as in :data:`robodyn.graphs.functions.KERNELS`
KERNEL_INPUTS: dict[str, tuple[str, ...]] = {
    "inverse_dynamics": ("q", "qd", "qdd"),
    "mass_matrix": ("q",),
    "coriolis": ("q", "qd"),
    "gravity": ("q",),
    "coriolis_matrix": ("q", "qd"),
    "forward_dynamics": ("q", "qd", "tau"),
    "kinetic_energy": ("q", "qd"),
    "potential_energy": ("q",),
}


def _rowmajor(X: ca.SX) -> ca.SX:
    return ca.reshape(X.T, X.numel(), 1)


def _kernel_out(t: CasadiTerms, name: str) -> ca.SX:
    from robodyn.graphs.forward import ldlt_solve

    if name == "inverse_dynamics":
        return ca.mtimes(t.M, t.qdd) + t.c + t.g
    if name == "mass_matrix":
        return _rowmajor(t.M)
    if name == "coriolis":
        return t.c
    if name == "gravity":
        return t.g
    if name == "coriolis_matrix":
        return _rowmajor(t.S)
    if name == "forward_dynamics":
        return ldlt_solve(t.M, t.tau - t.c - t.g)
    if name == "kinetic_energy":
        return t.T
    if name == "potential_energy":
        return t.U
    raise RobodynError(f"unknown kernel {name!r}")  # pragma: no cover - names are fixed


def fingerprint(sym: Any, table: Mapping[sp.Symbol, float]) -> str:
    """Hex SHA-256 of everything the kernels are computed from: the coordinate and velocity
    names, M(q) and U(q) (c, g, S, T follow from them) and the parameter values (exact float
    ``repr``). Any change of an expression or of a value changes it."""
    h = hashlib.sha256()
    h.update(b"robodyn.closed_form.kernels/1\0")
    h.update(repr((sym.n, [str(s) for s in sym.q], [str(s) for s in sym.qd])).encode())
    h.update(b"\0M\0" + sp.srepr(sp.ImmutableMatrix(sym.M)).encode())
    h.update(b"\0U\0" + sp.srepr(sp.sympify(sym.U)).encode())
    items = sorted((sp.srepr(k), repr(float(v))) for k, v in table.items())
    h.update(b"\0values\0" + repr(items).encode())
    return h.hexdigest()


def numeric_kernels(sym: Any, values: Mapping[Any, float] | None = None) -> tuple[int, str, dict]:
    """The kernel protocol of ``rd.dynamics``: ``(n, fingerprint, {name: factory})``.

    Each factory (zero arguments) returns the ``casadi.Function`` ``rd_<name>`` with the inputs
    of :data:`KERNEL_INPUTS` (``(n, 1)`` SX columns named ``q``, ``qd``, ``qdd``, ``tau``) and
    one dense column output ``out`` (matrices flattened row-major; forward dynamics by an
    unrolled LDLᵀ solve). The SX graphs are built once, on the first factory call.

    Raises
    ------
    RobodynError
        If some parameter has no value (checked here, before any factory is called).
    """
    table = _values_table(sym, values)
    fp = fingerprint(sym, table)
    built: dict[str, CasadiTerms] = {}

    def terms() -> CasadiTerms:
        if "t" not in built:
            built["t"] = casadi_terms(sym, table=table)
        return built["t"]

    def factory(name: str) -> Any:
        def make() -> ca.Function:
            t = terms()
            out = ca.densify(ca.reshape(_kernel_out(t, name), -1, 1))
            if hasattr(ca, "cse"):
                out = ca.cse(out)
            ins = KERNEL_INPUTS[name]
            return ca.Function(f"rd_{name}", [getattr(t, k) for k in ins], [out], list(ins), ["out"])

        return make

    return sym.n, fp, {name: factory(name) for name in KERNEL_INPUTS}
