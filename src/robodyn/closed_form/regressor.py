"""Linearity of the dynamic model in the dynamic parameters: τ = Y(q, q̇, q̈) π.

Two parametrizations:

* :func:`regressor` (any symbolic model, also a LagrangianSystem): π are the *dynamic
  coefficients* as monomials of the symbolic parameters (``m2*l1*lc2``, ``I1``,
  ``g0*lc1*m1``, ...), read off the expanded τ; :func:`base_parameters` then groups them into
  the textbook coefficients (``a1 = I1 + I2 + m1 lc1² + m2 (l1² + lc2²)``, ...).
* :func:`standard_regressor` (serial robots): π_i = (m_i, m_i c_i (3), J_i (6: xx, xy, xz, yy,
  yz, zz, about the link frame origin, link axes)) per link, from the Newton–Euler equations
  that are linear in these (:mod:`robodyn.closed_form.newton_euler`).

Base (identifiable) parameters: Y is evaluated at random (q, q̇, q̈), stacked, and a QR
decomposition with column pivoting gives its rank r, r independent columns π_B, and the
combination β = π_B + K π_D of the others (K = R11⁻¹ R12, rounded to exact rationals).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import sympy as sp

from robodyn.closed_form._errors import ClosedFormArgumentError, check_count, check_flag

__all__ = ["Regressor", "BaseParameters", "regressor", "standard_regressor", "base_parameters"]


class BaseParameters(NamedTuple):
    """The base (identifiable) parameters: ``beta``, r combinations of π, and the rank ``r``
    (unpacks as the pair ``(beta, rank)``)."""

    beta: list
    rank: int


@dataclass(frozen=True)
class Regressor:
    """τ = Y π.

    Attributes
    ----------
    Y : sympy.Matrix (n, p)
    pi : tuple of sympy.Expr (p,)
    variables : tuple of sympy.Symbol
        q, q̇, q̈ (the arguments of Y).
    values : dict
        Numbers of the symbols that remain in Y or π (geometry, for numeric evaluation).
    """

    Y: sp.Matrix
    pi: tuple
    variables: tuple
    values: dict

    @property
    def tau(self) -> sp.Matrix:
        return self.Y * sp.Matrix(self.pi)

    def base_parameters(self, **kwargs: Any) -> BaseParameters:
        """``(β, rank)``; see :func:`base_parameters`."""
        return base_parameters(self, **kwargs)


def regressor(sym: Any) -> Regressor:
    """Regressor in the dynamic coefficients (monomials of the parameters) of a symbolic model.

    Parameters
    ----------
    sym : SymbolicModel or Robot or LagrangianSystem
        A model with symbolic parameters; a robot or system is derived first
        (``rd.symbolic(model)``).

    Returns
    -------
    Regressor

    Raises
    ------
    ModelTypeError
        ``sym`` is not a model.
    """
    from robodyn.closed_form.lagrange import as_symbolic

    sym = as_symbolic(sym, "regressor")
    params = set(sym.params)
    variables = tuple(sym.q) + tuple(sym.qd) + tuple(sym.qdd)
    cols: dict[sp.Expr, list[sp.Expr]] = {}
    n = sym.n
    for i in range(n):
        for term in sp.Add.make_args(sp.expand(sym.tau[i])):
            if term == 0:
                continue
            coeff, factors = term.as_coeff_mul()
            pp = sp.Mul(*[f for f in factors if f.free_symbols and f.free_symbols <= params])
            vp = sp.Mul(*[f for f in factors if not (f.free_symbols and f.free_symbols <= params)])
            col = cols.setdefault(pp, [sp.S.Zero] * n)
            col[i] += coeff * vp
    keys = sorted(cols, key=lambda e: (sp.default_sort_key(e)))
    Y = sp.Matrix(n, len(keys), lambda i, j: sym.simp(cols[keys[j]][i]))
    return Regressor(Y, tuple(keys), variables, dict(sym.values))


def standard_regressor(robot: Any, *, simplify: bool = True) -> Regressor:
    """Regressor of a serial robot in the standard parameters (10 per link, see the module doc).

    Raises
    ------
    ModelTypeError
        ``robot`` is not a serial :class:`robodyn.Robot` (e.g. a LagrangianSystem).
    ClosedFormArgumentError
        ``simplify`` is not a bool.
    """
    from robodyn.closed_form import trig
    from robodyn.closed_form.kinematics import chain_from_robot, joint_symbols
    from robodyn.closed_form.newton_euler import barycentric_inertials, rnea

    chain = chain_from_robot(robot, params="symbolic", who="standard_regressor")
    check_flag(simplify, "simplify", "standard_regressor")
    inert, pi = barycentric_inertials(chain)
    n = len(chain.q)
    q, qd, qdd = joint_symbols(n)
    tau = rnea(chain, inert, qd, qdd)
    Y = tau.jacobian(sp.Matrix(pi))
    if simplify:
        Y = Y.applyfunc(lambda e: trig.canonical(e, q) if e != 0 else e)
    keep = {s: v for s, v in chain.params.items() if not str(s).startswith(("m", "lc", "c", "I", "Bm"))}
    return Regressor(Y, tuple(pi), q + qd + qdd, keep)


def base_parameters(
    reg: Regressor,
    *,
    n_samples: int = 60,
    seed: int = 0,
    tol: float = 1e-8,
) -> BaseParameters:
    """The base (identifiable) parameter combinations β and the rank of the regressor.

    Parameters
    ----------
    reg : Regressor or SymbolicModel or Robot or LagrangianSystem
        A regressor (:func:`regressor`, :func:`standard_regressor`); a model stands for its
        monomial regressor ``regressor(model)``.
    n_samples : int
        Random (q, q̇, q̈) samples stacked, at least 1.
    seed : int
        Seed of ``numpy.random.default_rng``, a non-negative integer.
    tol : float
        Relative tolerance on the diagonal of R for the rank, in (0, 1).

    Returns
    -------
    BaseParameters
        β (r combinations of π) and r; unpacks as ``beta, r = ...``.

    Raises
    ------
    ModelTypeError
        ``reg`` is neither a Regressor nor a model.
    ClosedFormArgumentError
        ``n_samples``, ``seed`` or ``tol`` out of range.
    """
    from scipy.linalg import qr

    n_samples = check_count(n_samples, 1, "n_samples", "base_parameters")
    seed = check_count(seed, 0, "seed", "base_parameters")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1) or math.isnan(tol):
        raise ClosedFormArgumentError(f"base_parameters: tol must be a number in (0, 1), got {tol!r}")
    if not isinstance(reg, Regressor):
        from robodyn.closed_form.lagrange import as_symbolic

        reg = regressor(as_symbolic(reg, "base_parameters"))
    rng = np.random.default_rng(seed)
    extra = [s for s in reg.Y.free_symbols if s not in set(reg.variables)]
    vals = []
    for s in extra:
        vals.append(reg.values.get(s, rng.uniform(0.5, 1.5)))
    f = sp.lambdify(list(reg.variables) + extra, reg.Y, "numpy")
    rows = []
    nv = len(reg.variables)
    for _ in range(n_samples):
        x = rng.uniform(-np.pi, np.pi, nv)
        rows.append(np.asarray(f(*x, *vals), dtype=float).reshape(reg.Y.shape))
    W = np.vstack(rows)
    p = W.shape[1]
    scale = np.linalg.norm(W, axis=0)
    nz = scale > tol * max(scale.max(), 1.0)
    _, R, perm = qr(W, pivoting=True, mode="economic")
    d = np.abs(np.diag(R))
    r = int(np.sum(d > tol * d[0])) if d.size and d[0] > 0 else 0
    ind, dep = perm[:r], perm[r:]
    K = np.linalg.solve(R[:r, :r], R[:r, r:]) if r < p else np.zeros((r, 0))
    beta = []
    for a, idx in enumerate(ind):
        e = reg.pi[idx]
        for b, jdx in enumerate(dep):
            if not nz[jdx]:
                continue
            k = K[a, b]
            if abs(k) > 1e-9:
                e = e + sp.nsimplify(round(k, 9), rational=True) * reg.pi[jdx]
        beta.append(e)
    return BaseParameters(beta, r)
