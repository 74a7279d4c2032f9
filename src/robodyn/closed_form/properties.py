"""Properties of the dynamic model, checked symbolically (and numerically where needed).

* M symmetric; positive definite: leading principal minors (symbolic, for n ≤ 3) and the
  smallest eigenvalue over random configurations at the model's parameter values.
* Ṁ − 2S skew-symmetric for the Christoffel factorization S (exactly zero symmetric part).
* Another valid factorization c = S' q̇ for which Ṁ − 2S' is *not* skew:
  ``S' = Ṁ − ½ (∂(M q̇)/∂q)ᵀ`` (from ``c = Ṁ q̇ − ½ (∂(q̇ᵀ M q̇)/∂q)ᵀ``); when it happens to
  be skew (e.g. M constant) ``S' = S + X`` with ``X q̇ = 0`` and X not skew.
* Linearity in the dynamic parameters: τ = Y π reproduces τ, with the base parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["PropertiesReport", "check_properties", "alternative_factorization"]


@dataclass
class PropertiesReport:
    """Outcome of :func:`check_properties` (``ok`` when every check passed)."""

    name: str
    symmetric: bool
    leading_minors: list
    positive_definite_numeric: bool
    min_eigenvalue: float
    skew_symmetric: bool
    alternative_S: sp.Matrix | None
    alternative_valid: bool
    alternative_skew: bool
    regressor_exact: bool | None
    base_parameters: list = field(default_factory=list)
    rank: int | None = None
    n_samples: int = 0

    @property
    def ok(self) -> bool:
        return (self.symmetric and self.positive_definite_numeric and self.skew_symmetric
                and (self.regressor_exact is not False))

    def __str__(self) -> str:
        yes = {True: "yes", False: "no", None: "not checked"}
        lines = [f"{self.name}: properties of the dynamic model",
                 f"  M symmetric: {yes[self.symmetric]}",
                 f"  M positive definite: {yes[self.positive_definite_numeric]} "
                 f"(min eigenvalue {self.min_eigenvalue:.4g} over {self.n_samples} samples)"]
        if self.leading_minors:
            shown = []
            for m in self.leading_minors[:2]:
                text = sp.sstr(m)
                shown.append(text if len(text) <= 160 else text[:157] + "...")
            lines.append("  leading minors of M: " + "; ".join(shown)
                         + ("; ..." if len(self.leading_minors) > 2 else ""))
        lines.append(f"  Mdot - 2S skew-symmetric (Christoffel S): {yes[self.skew_symmetric]}")
        if self.alternative_S is not None or not self.leading_minors:
            note = " (as expected: skew-symmetry needs the Christoffel S)" if self.alternative_skew is False else ""
            lines.append(f"  another factorization S' (c = S' qd: {yes[self.alternative_valid]}): "
                         f"Mdot - 2S' skew-symmetric: {yes[self.alternative_skew]}{note}")
        lines.append(f"  linear in the dynamic parameters (tau = Y pi): {yes[self.regressor_exact]}")
        if self.rank is not None:
            lines.append(f"  base parameters ({self.rank}): " + ", ".join(sp.sstr(b) for b in self.base_parameters))
        return "\n".join(lines)


def alternative_factorization(sym: Any) -> sp.Matrix:
    """A factorization c = S' q̇ other than the Christoffel one (see the module docstring)."""
    n = sym.n
    Mqd = sym.M * sym.qd
    Sp = sp.Matrix(sym.Mdot) - sp.Rational(1, 2) * Mqd.jacobian(sym.q).T
    Sp = Sp.applyfunc(sym.simp)
    W = sp.Matrix(sym.Mdot) - 2 * Sp
    if n >= 2 and all(sym.is_zero(W[i, j] + W[j, i]) for i in range(n) for j in range(i, n)):
        X = sp.zeros(n, n)
        X[0, 0], X[0, 1] = sym.qd[1], -sym.qd[0]
        Sp = Sp + X
    return Sp


def _numeric_properties(sym: Any, n_samples: int, seed: int) -> PropertiesReport:
    """The same checks on CasADi functions of a raw (unsimplified, large) model."""
    import casadi as ca

    from robodyn.closed_form.numeric import casadi_terms

    n = sym.n
    t = casadi_terms(sym)
    q, qd, M, S, c = t.q, t.qd, t.M, t.S, t.c
    Mdot = ca.reshape(ca.jtimes(ca.vec(M), q, qd), n, n)
    Sp = Mdot - 0.5 * ca.jacobian(ca.mtimes(M, qd), q).T
    f = ca.Function("props", [q, qd], [M, Mdot, Mdot - 2 * S, Mdot - 2 * Sp, ca.mtimes(S, qd) - c,
                                       ca.mtimes(Sp, qd) - c, c])
    rng = np.random.default_rng(seed)
    sym_err = skew_err = alt_skew = valid = alt_valid = 0.0
    mins = []

    def rel(err: np.ndarray, scale: float) -> float:
        # residuals relative to the size of the terms: absolute tolerances passed every check of
        # a small (cm, mg) robot, calling Mdot - 2S' skew-symmetric
        e = float(np.abs(err).max())
        return e / scale if scale > 0 else (0.0 if e == 0 else np.inf)

    for _ in range(n_samples):
        A, D, W, W2, r1, r2, cv = (np.asarray(x, float) for x in f(rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)))
        sym_err = max(sym_err, rel(A - A.T, float(np.abs(A).max())))
        mins.append(np.linalg.eigvalsh(0.5 * (A + A.T))[0])
        skew_err = max(skew_err, rel(W + W.T, float(np.abs(D).max())))
        alt_skew = max(alt_skew, rel(W2 + W2.T, float(np.abs(D).max())))
        valid = max(valid, rel(r1, float(np.abs(cv).max())))
        alt_valid = max(alt_valid, rel(r2, float(np.abs(cv).max())))
    tol = 1e-8
    return PropertiesReport(sym.name, sym_err < tol, [], min(mins) > 0, float(min(mins)), skew_err < tol,
                            None, alt_valid < tol, alt_skew < tol, None, [], None, n_samples)


def check_properties(sym: Any, *, n_samples: int = 200, seed: int = 0, regressor: bool = True,
                     base: bool = True) -> PropertiesReport:
    """Check the properties of a symbolic model (see the module doc).

    Simplified models are checked symbolically (exact zero tests); raw ones (large robots)
    numerically on CasADi functions at ``n_samples`` random (q, q̇) (at most 50).

    Parameters
    ----------
    sym : SymbolicModel or Robot or LagrangianSystem
        A robot or system is derived first (``rd.symbolic(model)``).
    n_samples : int
        Random configurations for the numeric positive-definiteness test, at least 1.
    seed : int
        Seed of ``numpy.random.default_rng``, a non-negative integer.
    regressor, base : bool
        Also check τ = Y π, and compute the base parameters.

    Returns
    -------
    PropertiesReport

    Raises
    ------
    ClosedFormArgumentError
        ``n_samples`` < 1, a negative or non-integer ``seed``, non-bool flags.
    ModelTypeError
        ``sym`` is not a model.
    """
    from robodyn.closed_form._errors import check_count, check_flag
    from robodyn.closed_form.lagrange import as_symbolic

    who = "check_properties"
    sym = as_symbolic(sym, who)
    n_samples = check_count(n_samples, 1, "n_samples", who)
    seed = check_count(seed, 0, "seed", who)
    check_flag(regressor, "regressor", who)
    check_flag(base, "base", who)
    n = sym.n
    if not sym.simplified:
        return _numeric_properties(sym, min(n_samples, 50), seed)
    M = sp.Matrix(sym.M)
    symmetric = all(sym.is_zero(M[i, j] - M[j, i]) for i in range(n) for j in range(i + 1, n))
    minors = []
    if n <= 3 and sym.simplified:
        minors = [sym.simp(M[:k, :k].det(method="berkowitz")) for k in range(1, n + 1)]
    # numeric positive definiteness
    rng = np.random.default_rng(seed)
    vals = sym.numeric_values()
    f = sp.lambdify(list(sym.q) + list(vals), M, "numpy")
    mins = []
    for _ in range(n_samples):
        x = rng.uniform(-np.pi, np.pi, n)
        A = np.asarray(f(*x, *vals.values()), dtype=float)
        mins.append(np.linalg.eigvalsh(0.5 * (A + A.T))[0])
    min_eig = float(min(mins)) if mins else float("nan")
    W = sp.Matrix(sym.Mdot) - 2 * sp.Matrix(sym.S)
    skew = all(sym.is_zero(W[i, j] + W[j, i]) for i in range(n) for j in range(i, n))
    alt = alt_valid = alt_skew = None
    if n >= 2:
        alt = alternative_factorization(sym)
        r = alt * sym.qd - sp.Matrix(sym.c)
        alt_valid = all(sym.is_zero(e) for e in r)
        W2 = sp.Matrix(sym.Mdot) - 2 * alt
        alt_skew = all(sym.is_zero(W2[i, j] + W2[j, i]) for i in range(n) for j in range(i, n))
    reg_ok, beta, rank = None, [], None
    if regressor and sym.params:
        from robodyn.closed_form.regressor import base_parameters, regressor as make_regressor

        reg = make_regressor(sym)
        diff = reg.tau - sp.Matrix(sym.tau)
        reg_ok = all(sym.is_zero(e) for e in diff)
        if base:
            beta, rank = base_parameters(reg, seed=seed)
    return PropertiesReport(sym.name, symmetric, minors, min_eig > 0, min_eig, skew, alt,
                            bool(alt_valid) if alt is not None else False,
                            bool(alt_skew) if alt is not None else False, reg_ok, beta, rank, n_samples)
