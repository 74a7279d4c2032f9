"""Time-optimal path parameterization: the fastest motion along a given path under torque,
velocity and acceleration limits (non-uniform time scaling, rest to rest).

The path is ``q(s)``, ``s ∈ [0, S]``; a motion along it is a time law ``s(t)``. With ``x = ṡ²``
and ``u = s̈`` the joint velocity is ``q' ṡ``, the acceleration ``q' u + q'' x`` and the torque

    τ = a(s) u + b(s) x + c(s),   a = (M + B_m) q',  b = (M + B_m) q'' + c(q, q'),  c = g(q) (+ F_C sgn q')

(the Coriolis vector is quadratic in the velocity: ``c(q, q' ṡ) = c(q, q') ṡ²``). Every limit is
linear in ``(u, x)`` at each s, and along a grid ``s_0 < … < s_N`` the states obey
``x_{i+1} = x_i + 2 (s_{i+1} − s_i) u_i`` (u constant on each stage). The algorithm is
reachability analysis (TOPP-RA, Pham & Pham 2018): a backward pass computes the interval
``K_i`` of ``x_i`` from which the end can still be reached at rest, each bound a two-variable
linear program; a forward pass from rest takes the largest admissible ``u_i`` keeping
``x_{i+1}`` in ``K_{i+1}``. The limits are imposed at the grid points (collocation, as TOPP-RA
does); between them the torque can exceed a limit by an amount that shrinks as the grid is
refined (O(Δs)): check the result with :func:`robodyn.inverse_dynamics_along`.

Why robodyn has its own: the two-variable programs are solved exactly by enumerating the
vertices of their polygons (vectorised, no LP library), and the torque coefficients come from
the compiled kernels in three batched calls for the whole grid. The TOPP-RA library
(``toppra``) is the reference in the tests and the benchmark.

Friction: Coulomb friction is a constant torque along the path (ṡ ≥ 0) and is included;
viscous and Stribeck friction make the torque non-linear in ``x`` and are refused.

References
----------
H. Pham, Q.-C. Pham, "A new approach to time-optimal path parameterization based on
reachability analysis", IEEE Trans. Robotics 34(3), 2018.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import PPoly

from robodyn.errors import ArgumentError, ShapeError, SolverError
from robodyn.uses.along import _check_model, positive_limits, torque_limits
from robodyn.uses.trajectories import Trajectory, spline

__all__ = ["time_optimal_scaling", "TimeOptimal"]

_BIG = 1e12  # a bound on x = ṡ² and |u| that keeps every program bounded; reaching it is an error


def _limits(value: Any, n: int, what: str, unit: str, default: np.ndarray | None) -> np.ndarray:
    """``value`` checked (:func:`robodyn.uses.along.positive_limits`), or ``default`` (inf: none)."""
    if value is None:
        return np.full(n, np.inf) if default is None else np.asarray(default, float).copy()
    return positive_limits(value, n, what, unit)


@dataclass(frozen=True)
class TimeOptimal:
    """The result of :func:`time_optimal_scaling`.

    Attributes
    ----------
    trajectory : Trajectory
        The motion ``q(s(t))`` in minimum time, rest to rest (exact piecewise polynomials).
    duration : float
        Its duration, s.
    s, sd : ndarray (N+1,)
        The grid of the path parameter and ``ṡ`` on it.
    sdd : ndarray (N,)
        ``s̈`` on each stage.
    t : ndarray (N+1,)
        The times of the grid points, s.
    controllable : ndarray (N+1, 2)
        The intervals ``K_i`` of ``ṡ²`` from which the end is reachable.
    """

    trajectory: Trajectory
    duration: float
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    t: np.ndarray
    controllable: np.ndarray

    def __repr__(self) -> str:
        return f"TimeOptimal(T={self.duration:.6g} s, {self.s.size - 1} stages)"


def _path(path: Any, n: int) -> Trajectory:
    if isinstance(path, Trajectory):
        if path.batch_shape:
            raise ArgumentError("time_optimal_scaling: one path at a time (index the batch: traj[i])")
        return path
    w = np.asarray(path, dtype=float) if not isinstance(path, (str, bytes)) else None
    if w is None or w.ndim != 2 or w.shape[0] < 2:
        raise ArgumentError("time_optimal_scaling: path must be a Trajectory or waypoints of shape (m, n), m ≥ 2")
    if w.shape[1] != n:
        raise ShapeError(f"time_optimal_scaling: waypoints have {w.shape[1]} joints, the model {n}")
    if not np.all(np.isfinite(w)):
        raise ArgumentError("time_optimal_scaling: waypoints must be finite")
    # parameter: cumulative chord length (distinct waypoints needed)
    seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
    if np.any(seg == 0.0):
        raise ArgumentError("time_optimal_scaling: consecutive waypoints must differ")
    s = np.concatenate([[0.0], np.cumsum(seg)])
    return spline(s, w, smooth=4, rest=False)


def _x_interval(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[float, float] | None:
    """The interval of x for which some u satisfies ``a u + b x ≤ c`` (all rows), or ``None``.

    Fourier–Motzkin elimination of u, exact: a row with ``a_p > 0`` bounds u from above by
    ``(c_p − b_p x)/a_p``, one with ``a_q < 0`` from below; every such pair gives
    ``(b_p/a_p − b_q/a_q) x ≤ c_p/a_p − c_q/a_q``, and rows with ``a = 0`` bound x directly.
    The interval is the projection of the feasible polygon on the x axis.
    """
    pos, neg, zero = a > 0.0, a < 0.0, a == 0.0
    rp_b, rp_c = b[pos] / a[pos], c[pos] / a[pos]
    rq_b, rq_c = b[neg] / a[neg], c[neg] / a[neg]
    alpha = np.concatenate([(rp_b[:, None] - rq_b[None, :]).ravel(), b[zero]])
    beta = np.concatenate([(rp_c[:, None] - rq_c[None, :]).ravel(), c[zero]])
    tol = 1e-12 * (1.0 + np.abs(beta))
    up, down, flat = alpha > 0.0, alpha < 0.0, alpha == 0.0
    if np.any(beta[flat] < -tol[flat]):
        return None
    hi = float(np.min(beta[up] / alpha[up])) if up.any() else math.inf
    lo = float(np.max(beta[down] / alpha[down])) if down.any() else -math.inf
    if lo > hi + 1e-12 * (1.0 + abs(hi)):
        return None
    return lo, max(hi, lo)


def time_optimal_scaling(
    dyn: Any, path: Any, *, tau_max: Any = None, qd_max: Any = None, qdd_max: Any = None, grid: int = 200,
    samples: int | None = None,
) -> TimeOptimal:
    """The minimum-time motion along ``path``, from rest to rest, within the limits.

    Parameters
    ----------
    dyn : Dynamics or SystemDynamics
    path : Trajectory or array_like (m, n)
        The geometric path: a trajectory (its time is the path parameter s; only its shape in
        joint space matters) or waypoints (an interpolating quintic spline over the
        cumulative chord length).
    tau_max, qd_max, qdd_max : float or array_like (n,), optional
        Torque (N·m or N), velocity (rad/s or m/s) and acceleration (rad/s², m/s²) limits;
        defaults: the robot's torque and velocity limits, no acceleration limit. At least one
        finite limit must bound the speed.
    grid : int
        Number of stages N (≥ 2); the path's own breakpoints are added to the grid.
    samples : int, optional
        Samples of the returned trajectory's grid.

    Returns
    -------
    TimeOptimal

    Raises
    ------
    SolverError
        The path cannot be followed from rest to rest within the limits (e.g. gravity alone
        exceeds a torque limit somewhere on it); the message says where.
    ArgumentError
        Viscous or Stribeck friction (non-linear in ṡ²), no limit that bounds the speed, or
        malformed arguments.
    """
    traj = _path(path, dyn.n)
    _check_model(dyn, traj, "time_optimal_scaling")
    n = dyn.n
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise ArgumentError(f"grid must be an integer >= 2 (stages), got {grid!r}")
    robot = getattr(dyn, "robot", None)
    fr = robot.friction if robot is not None else None
    if fr is not None and fr.model == "lugre":
        raise ArgumentError(
            f"time_optimal_scaling: robot {robot.name!r} has LuGre friction, whose torque depends on "
            "the motion's history; path parameterization needs a friction law of ṡ at each s"
        )
    if fr is not None and (np.any(fr.viscous > 0.0) or np.any(fr.static > 0.0)):
        raise ArgumentError(
            f"time_optimal_scaling: robot {robot.name!r} has viscous or Stribeck friction, which makes the "
            "torque non-linear in ṡ²; only Coulomb friction is supported here"
        )
    L = torque_limits(dyn, tau_max)
    V = _limits(qd_max, n, "qd_max", "rad/s or m/s", robot.limits.qd_max if robot is not None else None)
    Acc = _limits(qdd_max, n, "qdd_max", "rad/s² or m/s²", None)
    S = traj.duration
    s = np.union1d(np.linspace(0.0, S, int(grid) + 1), traj.breakpoints)
    q = traj.evaluate(s, 0)
    qs = traj.evaluate(s, 1)
    qss = traj.evaluate(s, 2)
    # torque coefficients from the kernels (three batched calls)
    Mt = dyn.mass_matrix(q)
    a = np.einsum("kij,kj->ki", Mt, qs)
    b = np.einsum("kij,kj->ki", Mt, qss) + dyn.coriolis(q, qs)
    c = dyn.gravity(q)
    if fr is not None:
        sg = np.sign(qs)
        c = c + (0.5 * (fr.coulomb[:, 0] + fr.coulomb[:, 1]) + 0.5 * (fr.coulomb[:, 0] - fr.coulomb[:, 1]) * sg) * sg
    # constraint rows A u + B x ≤ C at every grid point: (K, m)
    rows_A, rows_B, rows_C = [], [], []

    def add(Ar: np.ndarray, Br: np.ndarray, Cr: np.ndarray) -> None:
        keep = ~np.isinf(Cr).all(axis=0)  # a joint without this limit: no rows
        Cr = np.where(np.isinf(Cr), 1e30, Cr)[:, keep]  # inf where q' = 0: never binding
        rows_A.append(Ar[:, keep]), rows_B.append(Br[:, keep]), rows_C.append(Cr)

    K = s.size
    tl = np.broadcast_to(L, (K, n))
    add(a, b, tl - c)
    add(-a, -b, tl + c)
    with np.errstate(divide="ignore"):
        vmax2 = np.where(qs != 0.0, (V / np.abs(np.where(qs != 0.0, qs, 1.0))) ** 2, np.inf)
    add(np.zeros((K, n)), np.ones((K, n)), vmax2)
    al = np.broadcast_to(Acc, (K, n))
    add(qs, qss, al)
    add(-qs, -qss, al)
    # bounds that keep the programs bounded: x ≥ 0, x ≤ BIG, |u| ≤ BIG
    add(np.zeros((K, 1)), -np.ones((K, 1)), np.zeros((K, 1)))
    add(np.zeros((K, 1)), np.ones((K, 1)), np.full((K, 1), _BIG))
    add(np.ones((K, 1)), np.zeros((K, 1)), np.full((K, 1), _BIG))
    add(-np.ones((K, 1)), np.zeros((K, 1)), np.full((K, 1), _BIG))
    A = np.concatenate(rows_A, axis=1)
    B = np.concatenate(rows_B, axis=1)
    C = np.concatenate(rows_C, axis=1)

    # stage feasibility at x = 0 (at rest: only c must fit) — a clear message when it does not
    rest_bad = np.any(np.abs(c) > L * (1.0 + 1e-12), axis=1)
    if rest_bad.any():
        i = int(np.argmax(rest_bad))
        j = int(np.argmax(np.abs(c[i]) - L))
        raise SolverError(
            f"time_optimal_scaling: at s = {s[i]:.4g} the static torque of joint {j + 1} is {c[i, j]:.6g}, "
            f"beyond its limit {L[j]:.6g}: no motion along this path stays within the limits"
        )

    delta = np.diff(s)
    lo, hi, x, u = _passes(A[:-1], B[:-1], C[:-1], delta, s)
    sd = np.sqrt(np.maximum(x, 0.0))
    dt = 2 * delta / np.maximum(sd[:-1] + sd[1:], 1e-300)
    if not np.all(np.isfinite(dt)):
        raise SolverError("time_optimal_scaling: a stage with zero speed at both ends (the limits allow no motion)")
    t = np.concatenate([[0.0], np.cumsum(dt)])
    motion = _compose(traj, s, sd, u, t, samples)
    return TimeOptimal(motion, float(t[-1]), s, sd, u, t, np.stack([lo, hi], axis=1))


def _passes(A: np.ndarray, B: np.ndarray, C: np.ndarray, delta: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """The backward (controllable sets) and forward (greedy) passes of reachability analysis.

    Stage i has the rows ``A u + B x ≤ C`` (its limits) and ``lo_{i+1} ≤ x + 2Δ_i u ≤ hi_{i+1}``.
    The part of :func:`_x_interval` that needs only the stage's own rows (their pairs, for every
    stage at once) is computed before the sequential pass, which then adds the pairs with the
    two rows of ``K_{i+1}`` — a few vector operations per stage.
    """
    K1 = A.shape[0]  # stages
    pos, neg, zero = A > 0.0, A < 0.0, A == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        rb = np.where(zero, 0.0, B / np.where(zero, 1.0, A))
        rc = np.where(zero, 0.0, C / np.where(zero, 1.0, A))
    # the stage's own pairs (p upper bound on u, q lower bound): (rb_p − rb_q) x ≤ rc_p − rc_q
    pair = pos[:, :, None] & neg[:, None, :]
    alpha = rb[:, :, None] - rb[:, None, :]
    beta = rc[:, :, None] - rc[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = beta / alpha
    up = pair & (alpha > 0.0)
    down = pair & (alpha < 0.0)
    flat_bad = pair & (alpha == 0.0) & (beta < -1e-12 * (1.0 + np.abs(beta)))
    hi_f = np.where(up, ratio, np.inf).min(axis=(1, 2))
    lo_f = np.where(down, ratio, -np.inf).max(axis=(1, 2))
    zb, zc = np.where(zero, B, 0.0), np.where(zero, C, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        zr = zc / zb
    hi_f = np.minimum(hi_f, np.where(zero & (zb > 0.0), zr, np.inf).min(axis=1))
    lo_f = np.maximum(lo_f, np.where(zero & (zb < 0.0), zr, -np.inf).max(axis=1))
    bad_f = flat_bad.any(axis=(1, 2)) | (zero & (zb == 0.0) & (zc < 0.0)).any(axis=1)
    w = (1.0 / (2.0 * delta)).tolist()
    # the sequential passes run on Python floats: a stage has a handful of rows, for which
    # NumPy's per-call overhead would dominate (measured 6x slower on the 2R)
    rbl, rcl, Al = rb.tolist(), rc.tolist(), A.tolist()
    P = [[(b_, c_) for a_, b_, c_ in zip(ar, br, cr) if a_ > 0.0] for ar, br, cr in zip(Al, rbl, rcl)]
    Q = [[(b_, c_) for a_, b_, c_ in zip(ar, br, cr) if a_ < 0.0] for ar, br, cr in zip(Al, rbl, rcl)]
    hi_l, lo_l, bad_l = hi_f.tolist(), lo_f.tolist(), bad_f.tolist()

    def unreachable(i: int) -> SolverError:
        return SolverError(
            f"time_optimal_scaling: the end cannot be reached at rest from s = {s[i]:.4g} "
            "within the limits (the path is not feasible there)"
        )

    lo = [0.0] * (K1 + 1)
    hi = [0.0] * (K1 + 1)  # K_N = {0}: rest at the end
    for i in range(K1 - 1, -1, -1):
        if bad_l[i]:
            raise unreachable(i)
        h, l_ = hi_l[i], lo_l[i]
        wi, hn, ln = w[i], hi[i + 1], lo[i + 1]
        # u ≥ rc_q − rb_q x and u ≤ (hi − x) w:  (w − rb_q) x ≤ hi w − rc_q
        for qb, qc in Q[i]:
            al, be = wi - qb, hn * wi - qc
            if al > 0.0:
                h = min(h, be / al)
            elif al < 0.0:
                l_ = max(l_, be / al)
            elif be < 0.0:
                raise unreachable(i)
        # u ≤ rc_p − rb_p x and u ≥ (lo − x) w:  (rb_p − w) x ≤ rc_p − lo w
        for pb, pc in P[i]:
            al, be = pb - wi, pc - ln * wi
            if al > 0.0:
                h = min(h, be / al)
            elif al < 0.0:
                l_ = max(l_, be / al)
            elif be < 0.0:
                raise unreachable(i)
        if not l_ <= h + 1e-12 * (1.0 + abs(h)):
            raise unreachable(i)
        if h >= _BIG * 0.999:
            raise ArgumentError("time_optimal_scaling: no limit bounds the speed along the path; give tau_max, qd_max or qdd_max")
        l_ = max(l_, 0.0)
        lo[i], hi[i] = l_, max(h, l_)
    if lo[0] > 1e-12 * max(hi[0], 1.0):
        raise SolverError("time_optimal_scaling: the path cannot be followed from rest within the limits")

    # forward pass: the largest u keeping x_{i+1} in K_{i+1}
    x = [0.0] * (K1 + 1)
    u = [0.0] * K1
    for i in range(K1):
        xi, wi = x[i], w[i]
        ub = (hi[i + 1] - xi) * wi
        for pb, pc in P[i]:
            ub = min(ub, pc - pb * xi)
        lb = (lo[i + 1] - xi) * wi
        for qb, qc in Q[i]:
            lb = max(lb, qc - qb * xi)
        if lb > ub + 1e-9 * (abs(ub) + 1.0):
            raise SolverError(f"time_optimal_scaling: no admissible acceleration at s = {s[i]:.4g} (numerical)")
        ui = max(ub, lb)
        xn = min(max(xi + ui / wi, lo[i + 1]), hi[i + 1])
        x[i + 1] = xn
        u[i] = (xn - xi) * wi
    lo, hi, x, u = (np.asarray(v, float) for v in (lo, hi, x, u))
    return lo, hi, x, u


def _compose(traj: Trajectory, s: np.ndarray, sd: np.ndarray, u: np.ndarray, t: np.ndarray, samples: int | None) -> Trajectory:
    """``q(s(t))`` as exact piecewise polynomials: on each stage ``s(τ) = s_i + ṡ_i τ + ½ u_i τ²``
    and the path is one polynomial piece of ``traj`` (its breakpoints are grid points)."""
    pp = traj.pp
    deg_q = pp.c.shape[0] - 1
    deg = 2 * deg_q
    N = s.size - 1
    n = traj.n
    piece = np.clip(np.searchsorted(pp.x, s[:-1], side="right") - 1, 0, pp.x.size - 2)
    cq = pp.c[:, piece, :]  # (deg_q + 1, N, n), highest power first, in (s − x_b)
    # (s − x_b)(τ) = w0 + w1 τ + w2 τ², per stage
    w = np.stack([s[:-1] - pp.x[piece], sd[:-1], 0.5 * u])[:, :, None]  # (3, N, 1)
    acc = cq[0][None].copy()  # Horner in τ, lowest power first: acc = acc · w + c_m
    for m in range(1, deg_q + 1):
        nxt = np.zeros((acc.shape[0] + 2, N, n))
        for j in range(3):
            nxt[j: j + acc.shape[0]] += acc * w[j]
        nxt[0] += cq[m]
        acc = nxt
    coef = np.zeros((deg + 1, N, n))
    coef[: acc.shape[0]] = acc
    c = coef[::-1]  # PPoly: highest power first
    return Trajectory(PPoly(c, t, extrapolate=False), samples=samples)
