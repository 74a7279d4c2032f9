"""Bounds on the dynamic terms of a manipulator (induced 2-norms), over any numeric dynamics:

    k0 ≤ ‖M(q)‖ ≤ k1 + k2‖q‖ + k3‖q‖²,   ‖S(q, q̇)‖ ≤ (k4 + k5‖q‖)‖q̇‖,   ‖g(q)‖ ≤ k6 + k7‖q‖.

k0 is the smallest eigenvalue of M over the configurations, k1 the largest, k4 the largest
‖S(q, q̇)‖₂ over q and unit q̇ (S is linear in q̇), k6 the largest ‖g(q)‖. With revolute joints
only, or prismatic joints within finite limits, the growth terms k2, k3, k5, k7 are zero.

The numbers come from ``rd.dynamics(model)`` (compiled kernels, or CasADi's evaluator with
``backend="casadi"``): robots, Lagrangian systems and symbolic models alike, or any object with
batch-first ``mass_matrix``, ``coriolis_matrix`` and ``gravity``.

Method: global sampling (seeded, uniform in the joint box: revolute joints over their limits or
[−π, π], prismatic joints over their limits, a system's coordinates over [−π, π] when M and g
are 2π-periodic in them (angles), else like unbounded prismatic joints), then local
refinement (``scipy.optimize.minimize``, L-BFGS-B within the box) from the best samples.

Unbounded prismatic joints are sampled over ``q_range`` (default ±``PRISMATIC_RANGE`` = ±10 m)
at growing radii (each sample's prismatic part is a uniform point of the box scaled by a
uniform factor in [0, 1], so small and large ‖q‖ are both covered). The growth terms are then
the envelope ``k1 + k2 r + k3 r²`` (resp. ``k4 + k5 r``, ``k6 + k7 r``), ``r = ‖q‖``, with
nonnegative coefficients, that lies above ‖M‖ (‖S‖, ‖g‖) on *every* sample and has the least
area over ``[0, r_max]`` (a linear program); ``refine`` cutting-plane rounds then search
locally for configurations above the envelope and refit with them. In that case k1, k4, k6 are
the envelope intercepts (not sampled maxima), and ``q_k1``, ``q_k4``, ``q_k6`` the samples where
the envelope is tight, nearest the origin. The bounds are claimed on the sampled box only (up to
``‖q‖ = r_max``, reported in the result). Sampled maxima are lower estimates of the true suprema
and the sampled minimum an upper estimate of the infimum k0.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from robodyn.analysis.common import PRISMATIC_RANGE, check_count, check_seed, evaluator, joint_box
from robodyn.errors import ArgumentError

__all__ = ["Bounds", "bounds", "PRISMATIC_RANGE", "MAX_SAMPLE_ENTRIES"]

#: largest ``n_samples * n * n`` (entries of the sampled M and S arrays, 8 bytes each): more is
#: refused instead of running out of memory or for hours
MAX_SAMPLE_ENTRIES = 50_000_000

log = logging.getLogger(__name__)

NOTE = ("sampled values: k1, k4, k6 (and the growth terms) are lower estimates of the true "
        "suprema, k0 an upper estimate of the true infimum")
GROWTH_NOTE = ("; growth terms: envelope above every sample of the box q_box, up to |q| = {r:.4g} "
               "(k1, k4, k6 are then its intercepts), not claimed beyond")


@dataclass(frozen=True)
class Bounds:
    """The constants k0 … k7 and the configurations that attain them.

    Attributes
    ----------
    k0, k1 : float
        min over q of λ_min(M(q)) and max over q of λ_max(M(q)) = ‖M(q)‖₂ (kg·m² / kg);
        with growth terms k1 is the intercept of the envelope ``k1 + k2 r + k3 r²``.
    k2, k3 : float
        Growth of ‖M‖ with ‖q‖ (0 unless a prismatic joint is unbounded).
    k4, k5 : float
        ‖S(q, q̇)‖₂ ≤ (k4 + k5 ‖q‖) ‖q̇‖.
    k6, k7 : float
        ‖g(q)‖ ≤ k6 + k7 ‖q‖ (N·m / N).
    q_k0, q_k1, q_k4, qd_k4, q_k6 : (n,) arrays
        Configurations (and unit velocity) attaining k0, k1, k4, k6; with growth terms, for
        k1, k4, k6: the sample where the envelope is tight (touches the data), nearest q = 0.
    n_samples, n_refined : int
        Global samples, and local optimizations actually run (L-BFGS-B calls, including the
        cutting-plane searches of the growth fit).
    q_box : (n, 2) array
        The sampled joint box.
    growth : bool
        Whether growth terms were fitted (an unbounded prismatic joint).
    r_max : float
        With growth terms: the largest ‖q‖ in ``q_box``, the range the bounds are claimed on
        (0 without growth terms: the constant bounds hold on the whole joint range).
    backend : str
        The evaluator of the numbers: ``"compiled"`` (compiled kernels) or ``"casadi"``
        (CasADi's evaluator) of ``rd.dynamics(model)``, or ``"given"`` for a ``dynamics=``
        object without a ``backend`` attribute.
    note : str
        What the numbers are (sampled estimates) and, with growth terms, where they hold.
    seconds : float
        Wall time of the computation (not compared).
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
    r_max: float = 0.0
    seconds: float = field(default=0.0, compare=False)

    def as_dict(self) -> dict[str, float]:
        """``{"k0": k0, ..., "k7": k7}``."""
        return {f"k{i}": getattr(self, f"k{i}") for i in range(8)}

    def _repr_html_(self) -> str:
        """A notebook shows the text form (escaped)."""
        import html

        return f"<pre>{html.escape(str(self))}</pre>"

    def __str__(self) -> str:
        f = lambda a: "(" + ", ".join(f"{x:.3g}" for x in a) + ")"  # noqa: E731
        if self.growth:
            l1, l4, l6, at = "envelope of ‖M‖₂  ", "envelope of ‖S‖₂  ", "envelope of ‖g‖   ", "tight at"
        else:
            l1, l4, l6, at = "max ‖M‖₂          ", "max ‖S(q, qd)‖₂/‖qd‖", "max ‖g‖           ", "at"
        lines = [f"{self.name}: bounds on the dynamic terms ({self.n_samples} samples, "
                 f"{self.n_refined} local refinements, {self.backend})",
                 f"  k0 = {self.k0:.6g}   min λ_min(M)        at q = {f(self.q_k0)}",
                 f"  k1 = {self.k1:.6g}   {l1}  {at} q = {f(self.q_k1)}",
                 f"  k4 = {self.k4:.6g}   {l4} {at} q = {f(self.q_k4)}, qd = {f(self.qd_k4)}",
                 f"  k6 = {self.k6:.6g}   {l6}  {at} q = {f(self.q_k6)}"]
        if self.growth:
            lines.append(f"  growth: k2 = {self.k2:.4g}, k3 = {self.k3:.4g}, k5 = {self.k5:.4g}, k7 = {self.k7:.4g} "
                         f"(fitted for |q| <= {self.r_max:.4g})")
        else:
            lines.append("  k2 = k3 = k5 = k7 = 0 (revolute joints, or prismatic joints within limits)")
        lines.append("  note: " + self.note)
        return "\n".join(lines)


def _envelope(r: np.ndarray, v: np.ndarray, degree: int, r_max: float) -> np.ndarray:
    """Nonnegative coefficients of the polynomial envelope ``Σ_p k_p r^p ≥ v`` on every sample
    with the least area ``∫_0^r_max Σ_p k_p r^p dr`` (a linear program)."""
    from scipy.optimize import linprog

    A = np.stack([r ** p for p in range(degree + 1)], axis=1)
    area = np.array([r_max ** (p + 1) / (p + 1) for p in range(degree + 1)])
    scale = max(float(np.max(np.abs(v))), 1e-300)
    res = linprog(area, A_ub=-A, b_ub=-v / scale, bounds=[(0, None)] * (degree + 1), method="highs")
    if not res.success:  # pragma: no cover - the LP is always feasible
        return np.array([v.max()] + [0.0] * degree)
    k = res.x * scale
    # LP tolerances: lift the intercept so that the envelope holds on every sample exactly
    gap = float(np.max(v - A @ k))
    if gap > 0:
        k[0] += gap
    return k


def bounds(
    model: Any,
    *,
    n_samples: int = 2000,
    seed: int = 0,
    q_range: tuple[float, float] | Any = None,
    refine: int = 4,
    dynamics: Any = None,
    backend: str | None = None,
) -> Bounds:
    """The constants k0 … k7 of the bounds on ‖M‖, ‖S‖, ‖g‖ (see the module docstring).

    Parameters
    ----------
    model : Robot, LagrangianSystem, SymbolicModel or Dynamics
        The model; its numbers come from ``rd.dynamics(model, backend=backend)`` (for a
        system or symbolic model: the kernels of its closed form). A ``Dynamics`` (the result
        of ``rd.dynamics``) is used as it is. Coordinates of systems in which M and g are
        2π-periodic are sampled as angles, the others (lengths) like unbounded prismatic joints.
    n_samples : int
        Global samples of q (and of unit q̇ for k4), at least 1.
    seed : int
        Seed of ``numpy.random.default_rng``, a non-negative integer.
    q_range : (lo, hi) or (n, 2) array, optional
        Sampling range of prismatic joints without finite limits (and of a system's non-angle
        coordinates; refused when there is none) (m; default
        ``(-PRISMATIC_RANGE, PRISMATIC_RANGE)`` = ±10 m); revolute joints default to
        ``(-π, π)``. An ``(n, 2)`` array sets every joint's range. The growth terms hold on
        the samples of this box (``Bounds.q_box``, up to ``‖q‖ = Bounds.r_max``), not beyond.
    refine : int
        Local refinements per constant (0: sampling only): L-BFGS-B from the ``refine`` best
        samples; with growth terms, up to ``refine`` cutting-plane rounds per envelope (the
        worst violation of the envelope is searched locally and added as a constraint).
    dynamics : object, optional
        Anything with ``mass_matrix``, ``coriolis_matrix``, ``gravity`` (batch-first), used
        instead of ``rd.dynamics(model)``.
    backend : {"auto", "compiled", "casadi"}, optional
        Backend of ``rd.dynamics(model)`` (default: ``$ROBODYN_BACKEND``, else compiled when a
        C compiler is found); not with ``dynamics=``.

    Returns
    -------
    Bounds

    Raises
    ------
    ArgumentError
        ``n_samples`` < 1 or ``n_samples·n²`` > :data:`MAX_SAMPLE_ENTRIES`, ``refine`` < 0, a negative or non-integer ``seed``, a malformed
        ``q_range``, a ``model`` that is not a model, a ``dynamics`` object without the three
        methods, ``backend`` together with ``dynamics``, or a ``backend`` that is not allowed.

    Examples
    --------
    >>> import robodyn as rd
    >>> b = rd.bounds(rd.models.planar_2r(), n_samples=200, backend="casadi")
    >>> round(b.k6, 3)   # max ‖g(q)‖ at q = (π, 0): g0 ‖(m1 lc1 + m2 (l1 + lc2), m2 lc2)‖, N·m
    35.803
    """
    who = "bounds"
    n_samples = check_count(n_samples, 1, "n_samples", who=who)
    refine = check_count(refine, 0, "refine", who=who)
    seed = check_seed(seed, who=who)
    t0 = time.perf_counter()
    ev = evaluator(model, dynamics=dynamics, backend=backend, who=who)
    dyn, n = ev.dyn, ev.n
    if n_samples * n * n > MAX_SAMPLE_ENTRIES:
        raise ArgumentError(f"{who}: n_samples={n_samples:,} for {n} joints is {n_samples * n * n:,} matrix entries, "
                            f"more than {MAX_SAMPLE_ENTRIES:,}; use at most {MAX_SAMPLE_ENTRIES // (n * n):,} samples")
    box, unbounded_p = joint_box(ev, q_range, who=who)
    growth = bool(unbounded_p.any())
    rng = np.random.default_rng(seed)
    Q = rng.uniform(box[:, 0], box[:, 1], size=(n_samples, n))
    if growth:
        # unbounded prismatic joints: growing radii, so that small and large ‖q‖ are both covered
        mid, half = box[unbounded_p].mean(axis=1), np.diff(box[unbounded_p], axis=1)[:, 0] / 2
        rho = rng.uniform(0.0, 1.0, size=(n_samples, 1))
        Q[:, unbounded_p] = mid + rho * half * rng.uniform(-1.0, 1.0, size=(n_samples, int(unbounded_p.sum())))
    V = rng.normal(size=(n_samples, n))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    M = np.asarray(dyn.mass_matrix(Q)).reshape(n_samples, n, n)
    eig = np.linalg.eigvalsh(M)
    lmin, lmax = eig[:, 0], eig[:, -1]
    S = np.asarray(dyn.coriolis_matrix(Q, V)).reshape(n_samples, n, n)
    snorm = np.linalg.norm(S, ord=2, axis=(1, 2))
    G = np.asarray(dyn.gravity(Q)).reshape(n_samples, n)
    gnorm = np.linalg.norm(G, axis=1)
    log.info("bounds: %d samples evaluated (%.2f s)", n_samples, time.perf_counter() - t0)

    from scipy.optimize import minimize

    qb = [tuple(b) for b in box]
    refinements = 0

    def local(fun: Callable[[np.ndarray], float], x0: np.ndarray, bnds: list) -> Any:
        nonlocal refinements
        refinements += 1
        try:
            return minimize(fun, x0, method="L-BFGS-B", bounds=bnds, options={"maxiter": 100})
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover
            return None

    def best(values: np.ndarray, fun: Callable[[np.ndarray], float], x0s: np.ndarray, bnds: list) -> tuple[float, np.ndarray]:
        """Minimize ``fun`` from the ``refine`` best samples; values are already ``fun`` of samples."""
        order = np.argsort(values)[: max(refine, 1)]
        bv, bx = float(values[order[0]]), x0s[order[0]].copy()
        for idx in order[:refine]:
            res = local(fun, x0s[idx], bnds)
            if res is not None and np.isfinite(res.fun) and res.fun < bv:
                bv, bx = float(res.fun), np.asarray(res.x)
        return bv, bx

    def eigs(q: np.ndarray) -> np.ndarray:
        return np.linalg.eigvalsh(np.asarray(dyn.mass_matrix(q)).reshape(n, n))

    def s_of(x: np.ndarray) -> float:
        q, v = x[:n], x[n:]
        nv = np.linalg.norm(v)
        if nv == 0:
            return 0.0
        return float(np.linalg.norm(np.asarray(dyn.coriolis_matrix(q, v / nv)).reshape(n, n), 2))

    def g_of(q: np.ndarray) -> float:
        return float(np.linalg.norm(np.asarray(dyn.gravity(q))))

    k0, q0 = best(lmin, lambda q: float(eigs(q)[0]), Q, qb)
    mk1, q1 = best(-lmax, lambda q: -float(eigs(q)[-1]), Q, qb)
    X = np.concatenate([Q, V], axis=1)
    xb = qb + [(-1.0, 1.0)] * n
    mk4, x4 = best(-snorm, lambda x: -s_of(x), X, xb)
    mk6, q6 = best(-gnorm, lambda q: -g_of(q), Q, qb)
    k1, k4, k6 = -mk1, -mk4, -mk6
    qd4 = x4[n:] / (np.linalg.norm(x4[n:]) or 1.0)
    q4 = x4[:n]
    k2 = k3 = k5 = k7 = 0.0
    r_max = float(np.linalg.norm(np.max(np.abs(box), axis=1)))  # largest ‖q‖ in the box
    if growth:

        def fit(pts: np.ndarray, vals: np.ndarray, f: Callable[[np.ndarray], float], degree: int,
                bnds: list) -> tuple[np.ndarray, np.ndarray]:
            """Envelope over ``‖pts[:, :n]‖`` refined by cutting planes; (coefficients, tight point)."""
            pts, vals = pts.copy(), vals.copy()
            for _ in range(refine + 1):
                r = np.linalg.norm(pts[:, :n], axis=1)
                k = _envelope(r, vals, degree, r_max)
                if _ == refine:
                    break
                env = lambda x: float(np.polyval(k[::-1], np.linalg.norm(x[:n])))  # noqa: E731
                slack = np.polyval(k[::-1], r) - vals
                added = False
                for idx in np.argsort(slack)[: max(1, min(refine, 3))]:
                    res = local(lambda x: env(x) - f(x), pts[idx], bnds)
                    if res is not None and np.isfinite(res.fun) and res.fun < -1e-12 * max(1.0, abs(env(res.x))):
                        pts = np.vstack([pts, res.x])
                        vals = np.append(vals, f(res.x))
                        added = True
                if not added:
                    break
            r = np.linalg.norm(pts[:, :n], axis=1)
            slack = np.polyval(k[::-1], r) - vals
            tight = np.flatnonzero(slack <= 1e-9 * max(1.0, float(np.max(np.abs(vals)))))
            at = tight[np.argmin(r[tight])] if tight.size else int(np.argmin(slack))
            return k, pts[at]

        c1, q1 = fit(Q, lmax, lambda q: float(eigs(q)[-1]), 2, qb)
        c4, x4 = fit(X, snorm, s_of, 1, xb)
        c6, q6 = fit(Q, gnorm, g_of, 1, qb)
        k1, k2, k3 = (float(x) for x in c1)
        k4, k5 = (float(x) for x in c4)
        k6, k7 = (float(x) for x in c6)
        q4 = x4[:n]
        qd4 = x4[n:] / (np.linalg.norm(x4[n:]) or 1.0)
    out = Bounds(ev.name, k0, k1, k2, k3, k4, k5, k6, k7, q0, q1, q4, qd4, q6, n_samples,
                 refinements, box, growth, ev.backend, note=NOTE + (GROWTH_NOTE.format(r=r_max) if growth else ""),
                 r_max=r_max if growth else 0.0, seconds=time.perf_counter() - t0)
    log.info("bounds: done (%.2f s)", out.seconds)
    return out
