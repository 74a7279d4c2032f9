"""Time-optimal path parameterization: the fastest motion along a given path under torque,
velocity and acceleration limits (non-uniform time scaling, rest to rest).

The path is ``q(s)``, ``s ∈ [0, S]``; a motion along it is a time law ``s(t)``. With ``x = ṡ²``
and ``u = s̈`` the joint velocity is ``q' ṡ``, the acceleration ``q' u + q'' x`` and the torque

    τ = a(s) u + b(s) x + c(s),   a = (M + B_m) q',  b = (M + B_m) q'' + c(q, q'),  c = g(q) (+ F_C sgn q')

(the Coriolis vector is quadratic in the velocity: ``c(q, q' ṡ) = c(q, q') ṡ²``). Every limit is
linear in ``(u, x)`` at each s, and along a grid ``s_0 < … < s_N`` the states obey
``x_{i+1} = x_i + 2 (s_{i+1} − s_i) u_i`` (u constant on each stage). The limits on torque and
acceleration are imposed at both ends of every stage, at ``(u_i, x_i)`` and at ``(u_i, x_{i+1})``
(TOPP-RA's "interpolation" discretization), the velocity limits at every grid point. The algorithm is
reachability analysis (TOPP-RA, Pham & Pham 2018): a backward pass computes the interval
``K_i`` of ``x_i`` from which the end can still be reached at rest, each bound a two-variable
linear program; a forward pass from rest takes the largest admissible ``u_i`` keeping
``x_{i+1}`` in ``K_{i+1}``. Between the grid points the torque can still exceed a limit by an amount that shrinks as the
grid is refined (measured: at most 1e-4 of the limit at 100 stages on the 2R paths of the tests):
check the result with :func:`robodyn.inverse_dynamics_along`. Imposing the limits only at each
stage's first point (collocation, TOPP-RA's default for torques) is not enough where the path
leaves rest with ``q' = 0``: there the torque row does not bound ``s̈`` and the first stage's
motion needed 3× the torque limit on the 2R, at any grid.

Why robodyn has its own: the two-variable programs are solved exactly by Fourier–Motzkin
elimination (no LP library); the torque coefficients ``a, b, c`` of the whole grid come from one
batched kernel call, and the sequential passes and the composition of the result run in C
compiled beside that kernel (one small library per model, built and cached like every kernel;
its C text is fixed, no user input reaches it). Without a compiler (the ``"casadi"`` backend)
the same computations run in Python and NumPy, with the same numbers. The TOPP-RA library
(``toppra``) is the reference in the tests and the benchmark.

Friction: Coulomb friction is a constant torque along the path (ṡ ≥ 0) and is included;
viscous and Stribeck friction make the torque non-linear in ``x`` and are refused.

References
----------
H. Pham, Q.-C. Pham, "A new approach to time-optimal path parameterization based on
reachability analysis", IEEE Trans. Robotics 34(3), 2018.
"""

from __future__ import annotations

import ctypes
import hashlib
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import PPoly

from robodyn.errors import ArgumentError, ShapeError, SolverError
from robodyn.uses.along import _check_model, positive_limits, torque_limits
from robodyn.uses.trajectories import Trajectory, spline

__all__ = ["time_optimal_scaling", "TimeOptimal"]

_BIG = 1e12  # a bound on x = ṡ² and |u| that keeps every program bounded; reaching it is an error
_MAX_PATH_ORDER = 32  # path pieces of more coefficients are composed in NumPy (the C helper's buffers)

#: The C helpers appended to the coefficient kernel's library (fixed text, robodyn's own
#: identifiers only). ``rd_topp_passes`` is :func:`_passes_python` and ``rd_topp_compose`` is
#: :func:`_compose_python`, operation for operation (no fused multiply-adds), so that both give
#: the same numbers.
_TOPP_C = r"""
/* ---- robodyn time-optimal path scaling: reachability passes, composed motion (fixed text) ---- */
#include <math.h>
#if defined(__clang__)
#pragma clang fp contract(off)
#define RD_TOPP_EXACT
#elif defined(__GNUC__)
#define RD_TOPP_EXACT __attribute__((optimize("fp-contract=off")))
#else
#define RD_TOPP_EXACT
#endif

/* Stage i (0 <= i < K1) has the m rows A u + B x <= C (row-major, m per stage) and
   w[i] = 1/(2 delta_i). Backward: the interval [lo_i, hi_i] of x_i from which the end is
   reachable at rest (lo_K1 = hi_K1 = 0), each bound the projection of the stage's polygon (its
   own rows and x + 2 delta u in [lo_i+1, hi_i+1]) by Fourier-Motzkin elimination of u. Forward,
   from x_0 = 0: the largest admissible u_i keeping x_i+1 in its interval.
   Returns 0, else *where = the stage and 1 (the end is unreachable from it), 2 (no limit bounds
   the speed), 3 (not reachable from rest at s = 0), 4 (no admissible acceleration, numerical). */
RD_TOPP_EXACT int rd_topp_passes(long long K1, long long m, const double* A, const double* B, const double* C,
                                 const double* w, double big, double* lo, double* hi, double* x, double* u,
                                 long long* where) {
  long long i, p, q;
  lo[K1] = 0.0;
  hi[K1] = 0.0;
  for (i = K1 - 1; i >= 0; --i) {
    const double *a = A + i * m, *b = B + i * m, *c = C + i * m;
    double h = INFINITY, l = -INFINITY, wi = w[i], hn = hi[i + 1], ln = lo[i + 1], r, al, be;
    int bad = 0;
    for (p = 0; p < m; ++p) {
      if (a[p] == 0.0) {            /* b x <= c */
        if (b[p] > 0.0) { r = c[p] / b[p]; if (r < h) h = r; }
        else if (b[p] < 0.0) { r = c[p] / b[p]; if (r > l) l = r; }
        else if (c[p] < 0.0) bad = 1;
        continue;
      }
      if (a[p] > 0.0) {             /* u <= pc - pb x: with every lower bound of u */
        double pb = b[p] / a[p], pc = c[p] / a[p];
        for (q = 0; q < m; ++q) {
          if (!(a[q] < 0.0)) continue;
          al = pb - b[q] / a[q];
          be = pc - c[q] / a[q];
          if (al > 0.0) { r = be / al; if (r < h) h = r; }
          else if (al < 0.0) { r = be / al; if (r > l) l = r; }
          else if (be < -1e-12 * (1.0 + fabs(be))) bad = 1;
        }
        al = pb - wi;               /* and u >= (lo_i+1 - x) w */
        be = pc - ln * wi;
      } else {                      /* u >= qc - qb x and u <= (hi_i+1 - x) w */
        al = wi - b[p] / a[p];
        be = hn * wi - c[p] / a[p];
      }
      if (al > 0.0) { r = be / al; if (r < h) h = r; }
      else if (al < 0.0) { r = be / al; if (r > l) l = r; }
      else if (be < 0.0) bad = 1;
    }
    if (bad || !(l <= h + 1e-12 * (1.0 + fabs(h)))) { *where = i; return 1; }
    if (h >= big * 0.999) { *where = i; return 2; }
    if (0.0 > l) l = 0.0;
    lo[i] = l;
    hi[i] = l > h ? l : h;
  }
  if (lo[0] > 1e-12 * (hi[0] > 1.0 ? hi[0] : 1.0)) { *where = 0; return 3; }
  x[0] = 0.0;
  for (i = 0; i < K1; ++i) {
    const double *a = A + i * m, *b = B + i * m, *c = C + i * m;
    double xi = x[i], wi = w[i], ub = (hi[i + 1] - xi) * wi, lb = (lo[i + 1] - xi) * wi, v, ui, xn;
    for (p = 0; p < m; ++p) {
      if (a[p] > 0.0) { v = c[p] / a[p] - (b[p] / a[p]) * xi; if (v < ub) ub = v; }
      else if (a[p] < 0.0) { v = c[p] / a[p] - (b[p] / a[p]) * xi; if (v > lb) lb = v; }
    }
    if (lb > ub + 1e-9 * (fabs(ub) + 1.0)) { *where = i; return 4; }
    ui = lb > ub ? lb : ub;
    xn = xi + ui / wi;
    if (lo[i + 1] > xn) xn = lo[i + 1];
    if (hi[i + 1] < xn) xn = hi[i + 1];
    x[i + 1] = xn;
    u[i] = (xn - xi) * wi;
  }
  return 0;
}

/* q(s(tau)) on each stage i, joint j: the path's piece (kq coefficients, highest power first, in
   s - x_piece; pc is (kq, P, n)) composed with s - x_piece = w0 + w1 tau + w2 tau^2 by Horner:
   acc <- acc (w0 + w1 tau + w2 tau^2) + c_k, lowest power of tau first. out: (2 kq - 1, N, n),
   highest power first. Returns 1 when kq is beyond the buffers. */
#define RD_TOPP_MAXC 64
RD_TOPP_EXACT int rd_topp_compose(long long kq, long long P, long long n, long long N, const double* pc,
                                  const long long* piece, const double* w0, const double* w1, const double* w2,
                                  double* out) {
  long long i, j, k, r, len, deg = 2 * (kq - 1);
  double acc[RD_TOPP_MAXC], nxt[RD_TOPP_MAXC], v;
  if (kq < 1 || deg + 1 > RD_TOPP_MAXC) return 1;
  for (i = 0; i < N; ++i) {
    for (j = 0; j < n; ++j) {
      const double* cp = pc + piece[i] * n + j;
      acc[0] = cp[0];
      len = 1;
      for (k = 1; k < kq; ++k) {
        for (r = 0; r < len + 2; ++r) {
          v = 0.0;
          if (r < len) v += acc[r] * w0[i];
          if (r >= 1 && r - 1 < len) v += acc[r - 1] * w1[i];
          if (r >= 2) v += acc[r - 2] * w2[i];
          nxt[r] = v;
        }
        nxt[0] += cp[k * P * n];
        len += 2;
        for (r = 0; r < len; ++r) acc[r] = nxt[r];
      }
      for (r = 0; r <= deg; ++r) out[((deg - r) * N + i) * n + j] = r < len ? acc[r] : 0.0;
    }
  }
  return 0;
}
"""
_TOPP_C_HASH = hashlib.sha256(_TOPP_C.encode()).hexdigest()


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
    q, qs, qss = traj._values(s, (0, 1, 2))
    helper = _helper(dyn)
    if helper is not None:  # the torque coefficients from one batched kernel call
        a, b, c = helper.coefficients(q, qs, qss)
    else:  # three (CasADi's evaluator)
        Mt = dyn.mass_matrix(q)
        a = np.einsum("kij,kj->ki", Mt, qs)
        b = np.einsum("kij,kj->ki", Mt, qss) + dyn.coriolis(q, qs)
        c = dyn.gravity(q)
    if fr is not None:
        sg = np.sign(qs)
        c = c + (0.5 * (fr.coulomb[:, 0] + fr.coulomb[:, 1]) + 0.5 * (fr.coulomb[:, 0] - fr.coulomb[:, 1]) * sg) * sg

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
    A, B, C = _rows(a[:-1], b[:-1], c[:-1], qs[:-1], qss[:-1], L, V, Acc)
    if np.any(np.isfinite(L)) or np.any(np.isfinite(Acc)):
        # the same limits at each stage's end s_{i+1}, reached with the stage's s̈ = u_i:
        # x_{i+1} = x_i + 2Δ_i u_i makes them rows in (u_i, x_i) too (TOPP-RA's "interpolation"
        # scheme). Without them a stage whose first point has q' = 0 (a path from rest) has no
        # bound on u_i, and the motion exceeds the limits inside the stage however fine the grid.
        d = delta[:, None]
        A2, B2, C2 = _rows(a[1:] + 2.0 * d * b[1:], b[1:], c[1:], qs[1:] + 2.0 * d * qss[1:], qss[1:], L,
                           np.full(n, np.inf), Acc)
        A, B, C = (np.ascontiguousarray(np.hstack([X, X2[:, :-4]])) for X, X2 in ((A, A2), (B, B2), (C, C2)))
    if helper is not None:
        lo, hi, x, u = helper.passes(A, B, C, delta, s)
    else:
        lo, hi, x, u = _passes_python(A, B, C, delta, s)
    sd = np.sqrt(np.maximum(x, 0.0))
    dt = 2 * delta / np.maximum(sd[:-1] + sd[1:], 1e-300)
    if not np.all(np.isfinite(dt)):
        raise SolverError("time_optimal_scaling: a stage with zero speed at both ends (the limits allow no motion)")
    t = np.concatenate([[0.0], np.cumsum(dt)])
    motion = _compose(traj, s, sd, u, t, samples, helper)
    return TimeOptimal(motion, float(t[-1]), s, sd, u, t, np.stack([lo, hi], axis=1))


def _rows(a: np.ndarray, b: np.ndarray, c: np.ndarray, qs: np.ndarray, qss: np.ndarray, L: np.ndarray,
          V: np.ndarray, Acc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The limits at the stages' grid points as rows ``A u + B x ≤ C``, each ``(K − 1, m)``.

    Per joint with a finite limit: ``±(a u + b x + c) ≤ τ_max`` (two rows), ``x ≤ (q̇_max/|q'|)²``
    (one; ``1e30`` where ``q' = 0``: never binding), ``±(q' u + q'' x) ≤ q̈_max`` (two); then
    ``x ≥ 0``, ``x ≤ BIG``, ``|u| ≤ BIG``, which keep every program bounded.
    """
    K1 = a.shape[0]
    fL, fA = np.isfinite(L), np.isfinite(Acc)
    with np.errstate(divide="ignore"):
        vmax2 = np.where(qs != 0.0, (V / np.abs(np.where(qs != 0.0, qs, 1.0))) ** 2, np.inf)
    inf_v = np.isinf(vmax2)
    fV = ~inf_v.all(axis=0)
    nT, nV, nA = int(fL.sum()), int(fV.sum()), int(fA.sum())
    m = 2 * nT + nV + 2 * nA + 4
    A, B, C = np.empty((K1, m)), np.empty((K1, m)), np.empty((K1, m))
    o = 0
    if nT:
        aT, bT, cT, LT = (a, b, c, L) if nT == a.shape[1] else (a[:, fL], b[:, fL], c[:, fL], L[fL])
        A[:, o:o + nT], B[:, o:o + nT], C[:, o:o + nT] = aT, bT, LT - cT
        o += nT
        np.negative(aT, out=A[:, o:o + nT]), np.negative(bT, out=B[:, o:o + nT])
        C[:, o:o + nT] = LT + cT
        o += nT
    if nV:
        A[:, o:o + nV], B[:, o:o + nV] = 0.0, 1.0
        C[:, o:o + nV] = np.where(inf_v[:, fV], 1e30, vmax2[:, fV])
        o += nV
    if nA:
        sA, ssA, AA = (qs, qss, Acc) if nA == qs.shape[1] else (qs[:, fA], qss[:, fA], Acc[fA])
        A[:, o:o + nA], B[:, o:o + nA], C[:, o:o + nA] = sA, ssA, AA
        o += nA
        np.negative(sA, out=A[:, o:o + nA]), np.negative(ssA, out=B[:, o:o + nA])
        C[:, o:o + nA] = AA
        o += nA
    # x ≥ 0, x ≤ BIG, u ≤ BIG, −u ≤ BIG
    A[:, o:], B[:, o:], C[:, o:] = (0.0, 0.0, 1.0, -1.0), (-1.0, 1.0, 0.0, 0.0), (0.0, _BIG, _BIG, _BIG)
    return A, B, C


def _unreachable(s: np.ndarray, i: int) -> SolverError:
    return SolverError(
        f"time_optimal_scaling: the end cannot be reached at rest from s = {s[i]:.4g} "
        "within the limits (the path is not feasible there)"
    )


def _unbounded() -> ArgumentError:
    return ArgumentError("time_optimal_scaling: no limit bounds the speed along the path; give tau_max, qd_max or qdd_max")


def _not_from_rest() -> SolverError:
    return SolverError("time_optimal_scaling: the path cannot be followed from rest within the limits")


def _no_acceleration(s: np.ndarray, i: int) -> SolverError:
    return SolverError(f"time_optimal_scaling: no admissible acceleration at s = {s[i]:.4g} (numerical)")


# ---------------------------------------------------------------------------- the compiled helper
class _Helper:
    """The compiled pieces of one model: the coefficient kernel ``(q, q', q'') -> (a, b, c)``
    and, in its library, ``rd_topp_passes`` and ``rd_topp_compose`` (:data:`_TOPP_C`)."""

    def __init__(self, kernel: Any, lib: ctypes.CDLL) -> None:
        self.kernel = kernel
        ll, vp, dbl = ctypes.c_longlong, ctypes.c_void_p, ctypes.c_double
        self._passes = lib.rd_topp_passes
        self._passes.argtypes = [ll, ll, vp, vp, vp, vp, dbl, vp, vp, vp, vp, vp]
        self._passes.restype = ctypes.c_int
        self._compose = lib.rd_topp_compose
        self._compose.argtypes = [ll, ll, ll, ll, vp, vp, vp, vp, vp, vp]
        self._compose.restype = ctypes.c_int

    def coefficients(self, q: np.ndarray, qs: np.ndarray, qss: np.ndarray) -> tuple[np.ndarray, ...]:
        return tuple(self.kernel(q, qs, qss))

    def passes(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, delta: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
        """:func:`_passes_python` in C."""
        K1, m = A.shape
        w = 1.0 / (2.0 * delta)
        lo, hi, x = np.empty(K1 + 1), np.empty(K1 + 1), np.empty(K1 + 1)
        u = np.empty(K1)
        where = ctypes.c_longlong(-1)
        status = self._passes(K1, m, A.ctypes.data, B.ctypes.data, C.ctypes.data, w.ctypes.data, _BIG,
                              lo.ctypes.data, hi.ctypes.data, x.ctypes.data, u.ctypes.data, ctypes.byref(where))
        if status == 1:
            raise _unreachable(s, where.value)
        if status == 2:
            raise _unbounded()
        if status == 3:
            raise _not_from_rest()
        if status == 4:
            raise _no_acceleration(s, where.value)
        return lo, hi, x, u

    def compose(self, pc: np.ndarray, piece: np.ndarray, w0: np.ndarray, w1: np.ndarray, w2: np.ndarray) -> np.ndarray | None:
        """:func:`_compose_python`'s coefficients in C (``None`` when the path's pieces are too long)."""
        kq, P, n = pc.shape
        N = piece.size
        if kq > _MAX_PATH_ORDER:
            return None
        out = np.empty((2 * kq - 1, N, n))
        status = self._compose(kq, P, n, N, pc.ctypes.data, piece.ctypes.data, w0.ctypes.data, w1.ctypes.data,
                               w2.ctypes.data, out.ctypes.data)
        return out if status == 0 else None


_helpers: dict[str, _Helper | None] = {}
_helpers_lock = threading.Lock()


def _coefficient_spec() -> Any:
    from robodyn.graphs.registry import KernelSpec, Output

    unit = "N·m (R) or N (P)"
    return KernelSpec(
        "topp_coefficients", ("q", "qd", "qdd"),
        (Output("a", ("n",), unit + " per unit of s̈", "(M + B_m) q'"),
         Output("b", ("n",), unit + " per unit of ṡ²", "(M + B_m) q'' + c(q, q')"),
         Output("c", ("n",), unit, "g(q)")),
        _coefficient_graph,
        "The torque ``τ = a s̈ + b ṡ² + c`` along a path ``q(s)`` at ``(q, q', q'')``: ``a = (M + B_m) q'``, "
        "``b = (M + B_m) q'' + c(q, q')``, ``c = g(q)``.",
        "CRBA (+ B_m) and Newton–Euler",
    )


def _coefficient_graph(m: Any, q: Any, qs: Any, qss: Any) -> tuple[Any, Any, Any]:
    import casadi as ca

    M = m.mass_matrix(q)
    return (ca.mtimes(M, qs), ca.mtimes(M, qss) + m.terms.rigid_torque(q, qs, None, gravity=False),
            m.terms.rigid_torque(q, None, None))


def _helper(dyn: Any) -> _Helper | None:
    """The compiled helper of ``dyn``'s model, built (or loaded from the kernel cache) on first
    use; ``None`` on CasADi's evaluator or when no folder can hold the library."""
    if dyn.backend != "compiled":
        return None
    key = dyn.fingerprint
    with _helpers_lock:
        if key in _helpers:
            return _helpers[key]
        from robodyn.graphs.registry import build_function
        from robodyn.kernels import build as _build
        from robodyn.kernels.dynamics import make_kernel

        spec = _coefficient_spec()
        fp = hashlib.sha256("\0".join([dyn.fingerprint, "topp", _TOPP_C_HASH, repr(spec.outputs)]).encode()).hexdigest()
        try:
            libs = _build.kernel_library(f"rd_{spec.name}", fp, lambda: build_function(dyn.terms, spec),
                                         extra_driver=_TOPP_C)
        except _build._NoWritableFolder:
            helper = None  # rd.dynamics has warned about the folder; the NumPy passes run instead
        else:
            helper = _Helper(make_kernel(spec, dyn.terms.dims, libs=libs, threads=dyn.threads), libs[0])
        _helpers[key] = helper
        return helper


def _passes_python(A: np.ndarray, B: np.ndarray, C: np.ndarray, delta: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """The backward (controllable sets) and forward (greedy) passes of reachability analysis.

    Stage i has the rows ``A u + B x ≤ C`` (its limits) and ``lo_{i+1} ≤ x + 2Δ_i u ≤ hi_{i+1}``.
    The interval of x_i is the projection of that polygon by Fourier–Motzkin elimination of u
    (exact): a row with ``a_p > 0`` bounds u from above by ``(c_p − b_p x)/a_p``, one with
    ``a_q < 0`` from below; every such pair gives ``(b_p/a_p − b_q/a_q) x ≤ c_p/a_p − c_q/a_q``,
    and rows with ``a = 0`` bound x directly. The part that needs only the stage's own rows
    (their pairs, for every stage at once) is computed before the sequential pass, which then
    adds the pairs with the two rows of ``K_{i+1}``. The compiled helper (``rd_topp_passes``)
    is the same computation in C; this one runs on CasADi's evaluator (no compiler).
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
        return _unreachable(s, i)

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
            raise _unbounded()
        l_ = max(l_, 0.0)
        lo[i], hi[i] = l_, max(h, l_)
    if lo[0] > 1e-12 * max(hi[0], 1.0):
        raise _not_from_rest()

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
            raise _no_acceleration(s, i)
        ui = max(ub, lb)
        xn = min(max(xi + ui / wi, lo[i + 1]), hi[i + 1])
        x[i + 1] = xn
        u[i] = (xn - xi) * wi
    lo, hi, x, u = (np.asarray(v, float) for v in (lo, hi, x, u))
    return lo, hi, x, u


def _compose(traj: Trajectory, s: np.ndarray, sd: np.ndarray, u: np.ndarray, t: np.ndarray, samples: int | None,
             helper: _Helper | None = None) -> Trajectory:
    """``q(s(t))`` as exact piecewise polynomials: on each stage ``s(τ) = s_i + ṡ_i τ + ½ u_i τ²``
    and the path is one polynomial piece of ``traj`` (its breakpoints are grid points)."""
    pp = traj.pp
    piece = np.clip(np.searchsorted(pp.x, s[:-1], side="right") - 1, 0, pp.x.size - 2)
    # (s − x_b)(τ) = w0 + w1 τ + w2 τ², per stage
    w0, w1, w2 = s[:-1] - pp.x[piece], sd[:-1], 0.5 * u
    c = None
    if helper is not None:
        c = helper.compose(np.ascontiguousarray(pp.c, dtype=float), piece.astype(np.int64), w0,
                           np.ascontiguousarray(w1), w2)
    if c is None:
        c = _compose_python(pp.c, piece, w0, w1, w2)
    return Trajectory(PPoly(c, t, extrapolate=False), samples=samples)


def _compose_python(pc: np.ndarray, piece: np.ndarray, w0: np.ndarray, w1: np.ndarray, w2: np.ndarray) -> np.ndarray:
    """The coefficients ``(2 deg_q + 1, N, n)`` (highest power first) of the path's pieces
    ``pc[:, piece]`` composed with ``w0 + w1 τ + w2 τ²``: Horner in τ, lowest power first,
    ``acc ← acc · (w0 + w1 τ + w2 τ²) + c_m`` (``rd_topp_compose`` in C)."""
    deg_q = pc.shape[0] - 1
    N, n = piece.size, pc.shape[2]
    cq = pc[:, piece, :]  # (deg_q + 1, N, n), highest power first, in (s − x_b)
    w = np.stack([w0, w1, w2])[:, :, None]  # (3, N, 1)
    acc = cq[0][None].copy()
    for m in range(1, deg_q + 1):
        nxt = np.zeros((acc.shape[0] + 2, N, n))
        for j in range(3):
            nxt[j: j + acc.shape[0]] += acc * w[j]
        nxt[0] += cq[m]
        acc = nxt
    coef = np.zeros((2 * deg_q + 1, N, n))
    coef[: acc.shape[0]] = acc
    return coef[::-1]  # PPoly: highest power first
