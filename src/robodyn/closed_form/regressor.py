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

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["Regressor", "regressor", "standard_regressor", "base_parameters"]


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

    def base_parameters(self, **kwargs: Any) -> tuple[list[sp.Expr], int]:
        """``(β, rank)``; see :func:`base_parameters`."""
        return base_parameters(self, **kwargs)


def regressor(sym: Any) -> Regressor:
    """Regressor in the dynamic coefficients (monomials of the parameters) of a symbolic model."""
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
    """Regressor of a serial robot in the standard parameters (10 per link, see the module doc)."""
    from robodyn.closed_form import trig
    from robodyn.closed_form.kinematics import chain_from_robot, joint_symbols
    from robodyn.closed_form.newton_euler import barycentric_inertials, rnea

    chain = chain_from_robot(robot, params="symbolic")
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
) -> tuple[list[sp.Expr], int]:
    """The base (identifiable) parameter combinations β and the rank of the regressor.

    Parameters
    ----------
    reg : Regressor or SymbolicModel
        A regressor (:func:`regressor`, :func:`standard_regressor`); a symbolic model stands for
        its monomial regressor ``regressor(sym)``.
    n_samples : int
        Random (q, q̇, q̈) samples stacked.
    seed : int
    tol : float
        Relative tolerance on the diagonal of R for the rank.

    Returns
    -------
    (list of sympy.Expr, int)
        β (r combinations of π) and r.
    """
    from scipy.linalg import qr

    if not isinstance(reg, Regressor):
        if not hasattr(reg, "tau"):
            raise TypeError(f"base_parameters: expected a Regressor or SymbolicModel, got {type(reg).__name__}")
        reg = regressor(reg)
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
    return beta, r
