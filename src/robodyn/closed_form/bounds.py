"""Bounds on the dynamic terms of a serial manipulator (induced 2-norms):

    k0 ≤ ‖M(q)‖ ≤ k1 + k2‖q‖ + k3‖q‖²,   ‖S(q, q̇)‖ ≤ (k4 + k5‖q‖)‖q̇‖,   ‖g(q)‖ ≤ k6 + k7‖q‖.

k0 is the smallest eigenvalue of M over the configurations, k1 the largest, k4 the largest
‖S(q, q̇)‖₂ over q and unit q̇ (S is linear in q̇), k6 the largest ‖g(q)‖. With revolute joints
only, or prismatic joints within finite limits, the growth terms k2, k3, k5, k7 are zero.

Method: global sampling (seeded, uniform in the joint box: revolute joints over their limits or
[−π, π], prismatic joints over their limits or ``q_range``), then local refinement
(``scipy.optimize.minimize``, L-BFGS-B within the box) from the best samples. When a prismatic
joint is unbounded, the growth terms are fitted over ``q_range`` as the tightest envelope
``k1 + k2 r + k3 r²`` (resp. ``k4 + k5 r``, ``k6 + k7 r``), ``r = ‖q‖``, above every sample:
a linear program minimizing the envelope's mean over the samples. Sampled maxima are lower
estimates of the true suprema and the sampled minimum an upper estimate of the infimum k0.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["Bounds", "bounds"]

log = logging.getLogger(__name__)

NOTE = ("sampled values: k1, k4, k6 (and the growth terms) are lower estimates of the true "
        "suprema, k0 an upper estimate of the true infimum")


@dataclass(frozen=True)
class Bounds:
    """The constants k0 … k7 and the configurations that attain them.

    Attributes
    ----------
    k0, k1 : float
        min over q of λ_min(M(q)) and max over q of λ_max(M(q)) = ‖M(q)‖₂ (kg·m² / kg).
    k2, k3 : float
        Growth of ‖M‖ with ‖q‖ (0 unless a prismatic joint is unbounded).
    k4, k5 : float
        ‖S(q, q̇)‖₂ ≤ (k4 + k5 ‖q‖) ‖q̇‖.
    k6, k7 : float
        ‖g(q)‖ ≤ k6 + k7 ‖q‖ (N·m / N).
    q_k0, q_k1, q_k4, qd_k4, q_k6 : (n,) arrays
        Configurations (and unit velocity) attaining k0, k1, k4, k6.
    n_samples, n_refined : int
        Global samples and local refinements used.
    q_box : (n, 2) array
        The sampled joint box.
    growth : bool
        Whether growth terms were fitted (an unbounded prismatic joint).
    backend : str
        ``"kernels"`` (compiled Newton–Euler kernels) or ``"symbolic"`` (CasADi from SymPy).
    note : str
    """

    name: str
    k0: float
    k1: float
    k2: float
    k3: float
    k4: float
    k5: float
    k6: float
    k7: float
    q_k0: np.ndarray
    q_k1: np.ndarray
    q_k4: np.ndarray
    qd_k4: np.ndarray
    q_k6: np.ndarray
    n_samples: int
    n_refined: int
    q_box: np.ndarray
    growth: bool
    backend: str
    note: str = NOTE
    seconds: float = field(default=0.0, compare=False)

    def as_dict(self) -> dict[str, float]:
        return {f"k{i}": getattr(self, f"k{i}") for i in range(8)}

    def __str__(self) -> str:
        f = lambda a: "(" + ", ".join(f"{x:.3g}" for x in a) + ")"  # noqa: E731
        lines = [f"{self.name}: bounds on the dynamic terms ({self.n_samples} samples, "
                 f"{self.n_refined} local refinements, {self.backend})",
                 f"  k0 = {self.k0:.6g}   min λ_min(M)        at q = {f(self.q_k0)}",
                 f"  k1 = {self.k1:.6g}   max ‖M‖₂            at q = {f(self.q_k1)}",
                 f"  k4 = {self.k4:.6g}   max ‖S(q, qd)‖₂/‖qd‖ at q = {f(self.q_k4)}, qd = {f(self.qd_k4)}",
                 f"  k6 = {self.k6:.6g}   max ‖g‖             at q = {f(self.q_k6)}"]
        if self.growth:
            lines.append(f"  growth: k2 = {self.k2:.4g}, k3 = {self.k3:.4g}, k5 = {self.k5:.4g}, k7 = {self.k7:.4g}")
        else:
            lines.append("  k2 = k3 = k5 = k7 = 0 (revolute joints, or prismatic joints within limits)")
        lines.append("  note: " + self.note)
        return "\n".join(lines)


def _evaluator(model: Any, dynamics: Any) -> tuple[Any, str, Any]:
    """(dynamics-like object, backend name, robot limits or None)."""
    if dynamics is not None:
        return dynamics, "given", getattr(model, "limits", None)
    if hasattr(model, "joints"):
        try:
            from robodyn.kernels.dynamics import dynamics as kernels

            return kernels(model), "kernels", model.limits
        except ImportError:  # pragma: no cover - kernels are part of robodyn
            from robodyn.closed_form.lagrange import symbolic

            return symbolic(model, params="numeric").numeric(), "symbolic", model.limits
    from robodyn.closed_form.lagrange import SymbolicModel, symbolic

    sym = model if isinstance(model, SymbolicModel) else symbolic(model)
    return sym.numeric(), "symbolic", None


def _envelope(r: np.ndarray, v: np.ndarray, degree: int) -> np.ndarray:
    """Nonnegative coefficients of the tightest polynomial envelope Σ k_p r^p ≥ v (LP)."""
    from scipy.optimize import linprog

    A = np.stack([r ** p for p in range(degree + 1)], axis=1)
    res = linprog(A.mean(axis=0), A_ub=-A, b_ub=-v, bounds=[(0, None)] * (degree + 1), method="highs")
    if not res.success:  # pragma: no cover - the LP is always feasible
        return np.array([v.max()] + [0.0] * degree)
    return res.x


def bounds(
    model: Any,
    *,
    n_samples: int = 2000,
    seed: int = 0,
    q_range: tuple[float, float] | Any = None,
    refine: int = 4,
    dynamics: Any = None,
) -> Bounds:
    """The constants k0 … k7 of the bounds on ‖M‖, ‖S‖, ‖g‖ (see the module docstring).

    Parameters
    ----------
    model : Robot or LagrangianSystem or SymbolicModel
        Robots use the compiled Newton–Euler kernels; systems their CasADi functions.
    n_samples : int
        Global samples of q (and of unit q̇ for k4).
    seed : int
        Seed of ``numpy.random.default_rng``.
    q_range : (lo, hi) or (n, 2) array, optional
        Sampling range of joints without finite limits: prismatic joints (m; default
        ``(-1, 1)``), revolute joints default to ``(-π, π)``. An ``(n, 2)`` array sets every
        joint's range.
    refine : int
        Number of best samples refined locally for each constant (0: sampling only).
    dynamics : object, optional
        Anything with ``mass_matrix``, ``coriolis_matrix``, ``gravity`` (batch-first).

    Returns
    -------
    Bounds
    """
    t0 = time.perf_counter()
    dyn, backend, limits = _evaluator(model, dynamics)
    n = int(getattr(model, "n", None) or dyn.n)
    types = tuple(getattr(model, "joint_types", ("R",) * n))
    if getattr(model, "joint_types", None) is None:
        types = ("R",) * n
    box = np.zeros((n, 2))
    growth = False
    for i in range(n):
        lo = float(limits.q_min[i]) if limits is not None else -math.inf
        hi = float(limits.q_max[i]) if limits is not None else math.inf
        if math.isfinite(lo) and math.isfinite(hi):
            box[i] = (lo, hi)
        elif types[i] == "R":
            box[i] = (-math.pi, math.pi)
        else:
            growth = True
            box[i] = (-1.0, 1.0)
    if q_range is not None:
        qr = np.asarray(q_range, dtype=float)
        if qr.shape == (2,):
            for i in range(n):
                lo = float(limits.q_min[i]) if limits is not None else -math.inf
                hi = float(limits.q_max[i]) if limits is not None else math.inf
                if not (math.isfinite(lo) and math.isfinite(hi)) and types[i] == "P":
                    box[i] = qr
        elif qr.shape == (n, 2):
            box = qr.copy()
        else:
            raise ValueError(f"q_range must be (lo, hi) or shape ({n}, 2), got {qr.shape}")
    rng = np.random.default_rng(seed)
    Q = rng.uniform(box[:, 0], box[:, 1], size=(n_samples, n))
    V = rng.normal(size=(n_samples, n))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    M = np.asarray(dyn.mass_matrix(Q))
    eig = np.linalg.eigvalsh(M)
    lmin, lmax = eig[:, 0], eig[:, -1]
    S = np.asarray(dyn.coriolis_matrix(Q, V))
    snorm = np.linalg.norm(S, ord=2, axis=(1, 2))
    G = np.asarray(dyn.gravity(Q))
    gnorm = np.linalg.norm(G, axis=1)
    log.info("bounds: %d samples evaluated (%.2f s)", n_samples, time.perf_counter() - t0)

    from scipy.optimize import minimize

    qb = [tuple(b) for b in box]

    def best(values: np.ndarray, fun: Callable[[np.ndarray], float], x0s: np.ndarray, bnds: list) -> tuple[float, np.ndarray]:
        """Minimize ``fun`` from the ``refine`` best samples; values are already ``fun`` of samples."""
        order = np.argsort(values)[: max(refine, 1)]
        bv, bx = float(values[order[0]]), x0s[order[0]].copy()
        for idx in order[:refine]:
            try:
                res = minimize(fun, x0s[idx], method="L-BFGS-B", bounds=bnds, options={"maxiter": 100})
            except (ValueError, np.linalg.LinAlgError):  # pragma: no cover
                continue
            if np.isfinite(res.fun) and res.fun < bv:
                bv, bx = float(res.fun), np.asarray(res.x)
        return bv, bx

    def eigs(q: np.ndarray) -> np.ndarray:
        return np.linalg.eigvalsh(np.asarray(dyn.mass_matrix(q)))

    def s_of(x: np.ndarray) -> float:
        q, v = x[:n], x[n:]
        nv = np.linalg.norm(v)
        if nv == 0:
            return 0.0
        return float(np.linalg.norm(np.asarray(dyn.coriolis_matrix(q, v / nv)), 2))

    k0, q0 = best(lmin, lambda q: float(eigs(q)[0]), Q, qb)
    mk1, q1 = best(-lmax, lambda q: -float(eigs(q)[-1]), Q, qb)
    X = np.concatenate([Q, V], axis=1)
    mk4, x4 = best(-snorm, lambda x: -s_of(x), X, qb + [(-1.0, 1.0)] * n)
    mk6, q6 = best(-gnorm, lambda q: -float(np.linalg.norm(np.asarray(dyn.gravity(q)))), Q, qb)
    k1, k4, k6 = -mk1, -mk4, -mk6
    qd4 = x4[n:] / (np.linalg.norm(x4[n:]) or 1.0)
    k2 = k3 = k5 = k7 = 0.0
    if growth:
        r = np.linalg.norm(Q, axis=1)
        c1 = _envelope(r, lmax, 2)
        c4 = _envelope(r, snorm, 1)
        c6 = _envelope(r, gnorm, 1)
        k1, k2, k3 = max(k1, 0.0) if c1[1] == c1[2] == 0 else c1[0], c1[1], c1[2]
        k4, k5 = (k4 if c4[1] == 0 else c4[0]), c4[1]
        k6, k7 = (k6 if c6[1] == 0 else c6[0]), c6[1]
    name = getattr(model, "name", "model")
    out = Bounds(name, k0, k1, k2, k3, k4, k5, k6, k7, q0, q1, x4[:n], qd4, q6, n_samples,
                 refine, box, growth, backend, seconds=time.perf_counter() - t0)
    log.info("bounds: done (%.2f s)", out.seconds)
    return out
