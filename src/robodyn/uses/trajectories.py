"""Joint trajectories with exact derivatives: polynomials, velocity profiles, splines, samples.

A :class:`Trajectory` is a piecewise polynomial ``q(t)`` on ``[0, T]`` (SciPy's ``PPoly``, one
per joint and batch entry): evaluating it and its derivatives up to the 4th is exact at any t,
never a finite difference (the elastic-joint inverse dynamics needs ``q⃛`` and ``q⁗``). It also
carries a sample grid ``t`` (its attributes ``q``, ``qd``, ``qdd``, ``qddd``, ``qdddd`` are the
values there), which the uses that work sample by sample take (inverse dynamics along the
motion, time scaling, linearization along it).

Builders (module :mod:`robodyn.uses.trajectories`, also ``rd.trajectories``):

* :func:`cubic`, :func:`quintic` — one polynomial between two states (rest to rest by default);
* :func:`trapezoidal`, :func:`double_s` — velocity profiles of minimum time under velocity,
  acceleration (and jerk) limits, all joints on one straight line in joint space;
* :func:`spline` — through via points, continuous up to the derivative asked;
* :func:`from_samples`, :func:`load` — from sampled positions (arrays, NPZ or CSV files).

Shapes are batch-first: ``q0``, ``qf`` of shape ``(..., n)`` give ``q`` of shape
``(..., N, n)`` on a shared time grid ``t`` ``(N,)``.

References
----------
L. Biagiotti, C. Melchiorri, *Trajectory Planning for Automatic Machines and Robots*,
Springer 2008 (§3.2 trapezoidal, §3.4 double S, §4 splines).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from scipy.interpolate import PPoly, make_interp_spline

from robodyn.errors import ArgumentError, DescriptionError, ShapeError, short_repr

__all__ = [
    "Trajectory", "cubic", "quintic", "trapezoidal", "double_s", "spline", "from_samples", "load",
    "time_scale", "DEFAULT_SAMPLES",
]

#: samples of the grid of a trajectory when none is asked for
DEFAULT_SAMPLES = 501
MAX_ORDER = 4  #: the highest derivative the attributes give (q⁗)
_NAMES = ("q", "qd", "qdd", "qddd", "qdddd")
#: evaluation per piece (matrix products) when the sorted times fall on at most this many pieces
_FEW_PIECES = 64
_MAX_DEGREE = 40  # of the falling-factorial table below (a spline's pieces have degree <= 9)
#: _FALLING[d, r] = (r + d)! / r!: the factor of the coefficient of (t − x)^(r+d) in the d-th derivative
_FALLING = np.array([[math.perm(r + d, d) for r in range(_MAX_DEGREE + 1)] for d in range(_MAX_DEGREE + 1)], float)
_POWER_OF_2 = np.frexp(_FALLING)[0] == 0.5  # a product by these is exact in either order


# ---------------------------------------------------------------------------- argument checks
def _real_array(value: Any, what: str) -> np.ndarray:
    if isinstance(value, (str, bytes)) or np.iscomplexobj(value):
        raise ArgumentError(f"{what} must be real numbers, got {short_repr(value)}")
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(f"{what} must be real numbers, got {short_repr(value)}") from None
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{what} must be finite, got {short_repr(a.tolist())}")
    return a


def _positive(value: Any, what: str, unit: str) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ArgumentError(f"{what} must be a positive number of {unit}, got {value!r}")
    a = _real_array(value, what)
    if a.ndim != 0 or not float(a) > 0.0:
        raise ArgumentError(f"{what} must be a positive number of {unit}, got {short_repr(value)}")
    return float(a)


def _endpoints(q0: Any, qf: Any) -> tuple[np.ndarray, np.ndarray]:
    a, b = _real_array(q0, "q0"), _real_array(qf, "qf")
    if a.ndim == 0 or b.ndim == 0:
        raise ShapeError(f"q0 and qf must have shape (..., n), got shapes {a.shape} and {b.shape}")
    try:
        a, b = np.broadcast_arrays(a, b)
    except ValueError:
        raise ShapeError(f"q0 and qf must have the same (or broadcastable) shapes (..., n), got {a.shape} and {b.shape}") from None
    if a.shape[-1] == 0:
        raise ShapeError(f"q0 and qf must have at least one joint (shape (..., n), n >= 1), got {a.shape}")
    return a.copy(), b.copy()


def _like(value: Any, ref: np.ndarray, what: str) -> np.ndarray:
    a = _real_array(value, what)
    try:
        return np.broadcast_to(a, ref.shape).copy()
    except ValueError:
        raise ShapeError(f"{what} must broadcast to the shape {ref.shape} of q0, got shape {a.shape}") from None


def _limit(value: Any, n: int, what: str, unit: str) -> np.ndarray:
    a = _real_array(value, what)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ShapeError(f"{what} must be a scalar or have shape ({n},) (one per joint), got shape {a.shape}")
    if not np.all(a > 0.0):
        raise ArgumentError(f"{what} must be > 0 ({unit}) for every joint, got {short_repr(a.tolist())}")
    return a


# ---------------------------------------------------------------------------- the trajectory
class Trajectory:
    """Joint positions ``q(t)``, ``t ∈ [0, T]``, as exact piecewise polynomials, with a sample grid.

    Build one with the functions of this module (:func:`cubic`, :func:`spline`, ...) or from a
    ``scipy.interpolate.PPoly`` whose values have shape ``(..., n)``.

    Parameters
    ----------
    pp : scipy.interpolate.PPoly
        Breakpoints from 0 to ``T``; coefficients of shape ``(k, m, ..., n)``.
    t : array_like (N,), optional
        Sample grid: increasing times in ``[0, T]`` (default: :data:`DEFAULT_SAMPLES` uniform
        samples including both ends).
    samples : int, optional
        Number of uniform samples (≥ 2) instead of ``t``.

    Attributes
    ----------
    t : ndarray (N,)
        The sample grid, s.
    q, qd, qdd, qddd, qdddd : ndarray (..., N, n)
        Positions and their derivatives up to the 4th on the grid (rad, rad/s, ... for revolute
        joints; m, m/s, ... for prismatic ones).
    duration : float
        ``T``, s.
    n : int
        Joints.
    batch_shape : tuple
        The leading batch axes (``()`` for one trajectory).

    Notes
    -----
    Evaluation outside ``[0, T]`` is an error (a polynomial's extrapolation would be a silently
    wrong motion). Derivatives beyond the degree of the pieces are exactly zero; at a breakpoint
    the piece to the right is taken (the left one at ``T``).
    """

    def __init__(self, pp: PPoly, *, t: Any = None, samples: int | None = None) -> None:
        if not isinstance(pp, PPoly):
            raise ArgumentError(f"Trajectory: pp must be a scipy.interpolate.PPoly, got {type(pp).__name__}")
        x = np.asarray(pp.x, float)
        if x[0] != 0.0 or not np.all(np.diff(x) > 0.0) or not np.isfinite(x[-1]):
            raise ArgumentError("Trajectory: the breakpoints must increase from t = 0 to a finite T")
        if pp.c.ndim < 3:
            raise ShapeError(f"Trajectory: the values must have shape (..., n), got a PPoly of shape {pp.c.shape[2:]}")
        if not np.all(np.isfinite(pp.c)):
            raise ArgumentError("Trajectory: the polynomial coefficients are not finite")
        self._pp = pp
        self.duration = float(x[-1])
        self.n = int(pp.c.shape[-1])
        self.batch_shape = tuple(pp.c.shape[2:-1])
        self.t = self._grid(t, samples)
        self._cache: dict[int, np.ndarray] = {}

    # ------------------------------------------------------------------ grid and evaluation
    def _grid(self, t: Any, samples: int | None) -> np.ndarray:
        if t is not None and samples is not None:
            raise ArgumentError("Trajectory: give the sample grid t or the number of samples, not both")
        if t is None:
            if samples is None:
                samples = DEFAULT_SAMPLES
            if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
                raise ArgumentError(f"samples must be an integer >= 2, got {samples!r}")
            return np.linspace(0.0, self.duration, int(samples))
        grid = _real_array(t, "t")
        if grid.ndim != 1 or grid.size < 1:
            raise ShapeError(f"t must be a 1-d array of times, got shape {grid.shape}")
        if np.any(np.diff(grid) <= 0.0):
            raise ArgumentError("t must be strictly increasing")
        self._check_times(grid)
        grid.setflags(write=False)
        return grid

    def _check_times(self, t: np.ndarray) -> None:
        tol = 1e-12 * max(self.duration, 1.0)
        if t.size and (t.min() < -tol or t.max() > self.duration + tol):
            raise ArgumentError(
                f"t must lie in [0, {self.duration:g}] s (the trajectory's span), got times from "
                f"{t.min():g} to {t.max():g} s"
            )

    def evaluate(self, t: Any, derivative: int = 0) -> np.ndarray:
        """The ``derivative``-th time derivative of q at times ``t``.

        Parameters
        ----------
        t : float or array_like (N,)
            Times in ``[0, T]``, s.
        derivative : int
            0 (positions) … 4 (snaps); higher orders are allowed (exact zeros beyond the degree).

        Returns
        -------
        ndarray
            ``(..., n)`` for a scalar t, ``(..., N, n)`` for an array (batch axes first).
        """
        if isinstance(derivative, bool) or not isinstance(derivative, (int, np.integer)) or derivative < 0:
            raise ArgumentError(f"derivative must be an integer >= 0, got {derivative!r}")
        tt = _real_array(t, "t")
        if tt.ndim > 1:
            raise ShapeError(f"t must be a scalar or a 1-d array of times, got shape {tt.shape}")
        self._check_times(np.atleast_1d(tt))
        tc = np.clip(np.atleast_1d(tt), 0.0, self.duration)
        (values,) = self._values(tc, (int(derivative),))
        return values[..., 0, :] if tt.ndim == 0 else values

    __call__ = evaluate

    def _values(self, t: np.ndarray, orders: Sequence[int]) -> list[np.ndarray]:
        """The derivatives ``orders`` at the times ``t`` (1-d, inside ``[0, T]``), each ``(..., N, n)``
        C-contiguous.

        Sorted times on few pieces (every grid of a polynomial, profile or spline): per piece,
        the powers of ``t − x_j`` once for all orders (a Vandermonde matrix) times each order's
        coefficients, one matrix product per order and piece. Otherwise SciPy's evaluation. The
        piece is the one to the right at a breakpoint (the last one at ``T``), as SciPy's.
        """
        pp = self._pp
        c = pp.c  # (k, m, ..., n), highest power first
        k, m = c.shape[0], c.shape[1]
        N = t.size
        tail = c.shape[2:]
        width = math.prod(tail)
        if k - 1 > _MAX_DEGREE or (N > 1 and not bool(np.all(t[1:] >= t[:-1]))):
            starts = None  # unsorted times (or a huge degree): SciPy's per-point search
        elif m == 1:
            starts = np.array([0, N])
        else:
            starts = np.concatenate([[0], np.searchsorted(t, pp.x[1:m], side="left"), [N]])
            if np.count_nonzero(np.diff(starts)) > _FEW_PIECES:
                starts = None
        if starts is None:
            return [np.ascontiguousarray(np.moveaxis(pp(t, nu=d), 0, -2)) for d in orders]
        outs = [np.empty((N, width)) if d < k else np.zeros((N, width)) for d in orders]  # every row is written
        cr = c.reshape(k, m, width)[::-1]  # lowest power first: cr[p, j] multiplies (t − x_j)^p
        for j in range(m):
            lo, hi = int(starts[j]), int(starts[j + 1])
            if hi <= lo:
                continue
            # SciPy's sums, term by term in its order — the same numbers to the last bit (a
            # rest-to-rest motion keeps the exact zero velocity at its ends that Coulomb
            # friction's sgn(q̇) sees): Σ_p (c_p z_p) f_p from +0.0, z_p = (t − x_j)^p by
            # repeated products, f_p the falling factorial of the derivative (folded into c_p
            # when it is a power of two, which is exact)
            Z = np.empty((k, hi - lo))
            Z[0] = 1.0
            if k > 1:
                np.subtract(t[lo:hi], pp.x[j], out=Z[1])
            for p in range(2, k):
                np.multiply(Z[p - 1], Z[1], out=Z[p])
            acc = np.empty((width, hi - lo))
            term = np.empty((width, hi - lo))
            for out, d in zip(outs, orders):
                if d >= k:
                    continue  # beyond the degree: exact zeros
                first = cr[d, j] * _FALLING[d, 0]  # z_0 = 1: the first term is c_d d! (as (c_d · 1) d!)
                if d + 1 == k:
                    acc[...] = first[:, None]
                for p in range(d + 1, k):
                    f = float(_FALLING[d, p - d])
                    exact = bool(_POWER_OF_2[d, p - d])
                    dest = acc if p == d + 1 else term
                    np.multiply((cr[p, j] * f if exact and f != 1.0 else cr[p, j])[:, None], Z[p - d], out=dest)
                    if not exact:
                        dest *= f
                    if p == d + 1:
                        acc += first[:, None]  # t_0 + t_1 = t_1 + t_0 (exactly)
                    else:
                        acc += term
                if np.any((first == 0.0) & np.signbit(first)):
                    acc += 0.0  # SciPy's sum starts at +0.0: only a −0.0 first term can leave a −0.0
                out[lo:hi] = acc.T
        if not tail[:-1]:
            return outs  # (N, n): one trajectory
        return [np.ascontiguousarray(np.moveaxis(o.reshape(N, *tail), 0, -2)) for o in outs]

    def derivative_on_grid(self, order: int) -> np.ndarray:
        """The ``order``-th derivative on the grid :attr:`t`, ``(..., N, n)`` (cached, read-only)."""
        a = self._cache.get(order)
        if a is None:
            self._fill_cache((order,))
            a = self._cache[order]
        return a

    def _fill_cache(self, orders: Sequence[int]) -> None:
        """Evaluate the missing ``orders`` on the grid in one pass (shared powers of t)."""
        missing = [d for d in orders if d not in self._cache]
        if not missing:
            return
        for d, a in zip(missing, self._values(self.t, missing)):
            a.setflags(write=False)
            self._cache[d] = a

    q = property(lambda self: self.derivative_on_grid(0), doc="Positions on the grid, (..., N, n).")
    qd = property(lambda self: self.derivative_on_grid(1), doc="Velocities on the grid, (..., N, n).")
    qdd = property(lambda self: self.derivative_on_grid(2), doc="Accelerations on the grid, (..., N, n).")
    qddd = property(lambda self: self.derivative_on_grid(3), doc="Jerks on the grid, (..., N, n).")
    qdddd = property(lambda self: self.derivative_on_grid(4), doc="Snaps on the grid, (..., N, n).")

    def jet(self, order: int = MAX_ORDER) -> tuple[np.ndarray, ...]:
        """``(q, q̇, …)`` up to the derivative ``order`` on the grid, each ``(..., N, n)``."""
        self._fill_cache(range(order + 1))
        return tuple(self.derivative_on_grid(k) for k in range(order + 1))

    @property
    def pp(self) -> PPoly:
        """The piecewise polynomial (values ``(..., n)``); do not modify it."""
        return self._pp

    @property
    def breakpoints(self) -> np.ndarray:
        """The times where the pieces meet, from 0 to T."""
        return np.asarray(self._pp.x, float).copy()

    # ------------------------------------------------------------------ new trajectories
    def with_grid(self, t: Any = None, *, samples: int | None = None, dt: float | None = None) -> "Trajectory":
        """The same motion sampled on another grid: times ``t``, a number of ``samples`` or a step ``dt``
        (``0, dt, 2 dt, …`` up to T, T included)."""
        if dt is not None:
            if t is not None or samples is not None:
                raise ArgumentError("with_grid: give one of t, samples and dt")
            step = _positive(dt, "dt", "s")
            m = int(math.floor(self.duration / step + 1e-9))
            grid = np.arange(m + 1) * step
            if self.duration - grid[-1] > 1e-9 * step:
                grid = np.append(grid, self.duration)
            else:
                grid[-1] = self.duration
            return Trajectory(self._pp, t=grid)
        return Trajectory(self._pp, t=t, samples=samples)

    def time_scaled(self, k: float) -> "Trajectory":
        """The same path traversed ``k`` times slower: ``q_k(t) = q(t / k)``, duration ``k T``.

        Derivatives scale exactly: ``d^m q_k/dt^m (k t) = k^{-m} d^m q/dt^m (t)``; the grid is
        scaled too (same number of samples at the same points of the path).
        """
        k = _positive(k, "k (the time-scaling factor)", "(dimensionless)")
        c = self._pp.c.copy()
        deg = c.shape[0] - 1
        for i in range(c.shape[0]):  # row i multiplies (t − x)^(deg − i)
            c[i] /= k ** (deg - i)
        return Trajectory(PPoly(c, self._pp.x * k, extrapolate=False), t=self.t * k)

    def __getitem__(self, index: Any) -> "Trajectory":
        """One trajectory (or a sub-batch) of a batch: ``traj[i]``."""
        if not self.batch_shape:
            raise ArgumentError("this trajectory has no batch axes to index")
        idx = index if isinstance(index, tuple) else (index,)
        c = self._pp.c[(slice(None), slice(None), *idx)]
        if c.ndim < 3:
            raise ArgumentError("index the batch axes only (the joint axis stays)")
        return Trajectory(PPoly(c, self._pp.x, extrapolate=False), t=self.t)

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the samples: ``.npz`` (t, q, qd, qdd, qddd, qdddd arrays) or ``.csv`` (columns
        ``t, q1 … qn``; one trajectory only). Returns the path."""
        p = Path(path)
        if p.suffix == ".npz":
            np.savez(p, t=self.t, **{nm: self.derivative_on_grid(k) for k, nm in enumerate(_NAMES)})
        elif p.suffix == ".csv":
            if self.batch_shape:
                raise ArgumentError("a CSV file holds one trajectory: save a batch as .npz")
            header = ",".join(["t"] + [f"q{i + 1}" for i in range(self.n)])
            np.savetxt(p, np.column_stack([self.t, self.q]), delimiter=",", header=header, comments="")
        else:
            raise ArgumentError(f"save: the file must end in .npz or .csv, got {str(p)!r}")
        return p

    def __repr__(self) -> str:
        batch = f", batch {self.batch_shape}" if self.batch_shape else ""
        return f"Trajectory(n={self.n}, T={self.duration:g} s, {self.t.size} samples{batch})"


def time_scale(traj: Trajectory, k: float) -> Trajectory:
    """The same path ``k`` times slower (``t → k t``): :meth:`Trajectory.time_scaled`.

    Examples
    --------
    >>> import robodyn as rd
    >>> traj = rd.trajectories.cubic([0.0], [1.0], 0.5)
    >>> slow = rd.time_scale(traj, 2.0)
    >>> slow.duration, float(slow.qd.max() / traj.qd.max())
    (1.0, 0.5)
    """
    if not isinstance(traj, Trajectory):
        raise ArgumentError(f"time_scale: traj must be a robodyn.Trajectory, got {type(traj).__name__}")
    return traj.time_scaled(k)


# ---------------------------------------------------------------------------- polynomials
def _hermite(q0: np.ndarray, qf: np.ndarray, T: float, ends0: list[np.ndarray], endsf: list[np.ndarray]) -> PPoly:
    """The polynomial of degree 2m − 1 on ``[0, T]`` with the m boundary derivatives given."""
    m = len(ends0)
    deg = 2 * m - 1
    # rows: d^j/dt^j of Σ a_i t^i at t = 0 and t = T
    A = np.zeros((2 * m, 2 * m))
    rhs = np.stack([*ends0, *endsf])  # (2m, ..., n)
    try:
        for j in range(m):
            for i in range(j, 2 * m):
                A[j, i] = math.factorial(i) / math.factorial(i - j) * (0.0 ** (i - j) if i > j else 1.0)
                A[m + j, i] = math.factorial(i) / math.factorial(i - j) * T ** (i - j)
        a = np.linalg.solve(A, rhs.reshape(2 * m, -1)).reshape(rhs.shape)  # power-basis coefficients
    except (OverflowError, np.linalg.LinAlgError):
        a = None
    if a is None or not np.all(np.isfinite(a)):  # T**k under- or overflows a float
        raise ArgumentError(f"trajectory: T = {T!r} s is out of the range a degree-{deg} polynomial in t can be "
                            "computed on (its powers of T under- or overflow)")
    c = a[::-1][:, None]  # PPoly: highest power first, one piece
    if c.shape[0] != deg + 1:  # pragma: no cover - by construction
        raise ArgumentError("internal: wrong polynomial degree")
    return PPoly(c, np.array([0.0, T]), extrapolate=False)


def cubic(q0: Any, qf: Any, T: float, *, qd0: Any = 0.0, qdf: Any = 0.0, samples: int | None = None) -> Trajectory:
    """The cubic polynomial from ``q0`` to ``qf`` in ``T`` seconds, velocities ``qd0``, ``qdf`` at the ends.

    Rest to rest (the default): ``q(t) = q0 + (qf − q0)(3τ² − 2τ³)``, ``τ = t/T``; its acceleration
    jumps at both ends (from and to 0), its peak velocity is ``1.5 |qf − q0| / T``.

    Parameters
    ----------
    q0, qf : array_like (..., n)
        Start and end positions, rad or m.
    T : float
        Duration, s (> 0).
    qd0, qdf : array_like, broadcast to q0
        End velocities, rad/s or m/s.
    samples : int, optional
        Samples of the grid (default :data:`DEFAULT_SAMPLES`).

    Examples
    --------
    >>> import robodyn as rd
    >>> traj = rd.trajectories.cubic([0.0, 0.0], [1.0, -1.0], 2.0)
    >>> traj.q[-1].tolist(), traj.qd[0].tolist()
    ([1.0, -1.0], [0.0, 0.0])
    """
    a, b = _endpoints(q0, qf)
    T = _positive(T, "T", "s")
    pp = _hermite(a, b, T, [a, _like(qd0, a, "qd0")], [b, _like(qdf, a, "qdf")])
    return Trajectory(pp, samples=samples)


def quintic(
    q0: Any, qf: Any, T: float, *, qd0: Any = 0.0, qdf: Any = 0.0, qdd0: Any = 0.0, qddf: Any = 0.0,
    samples: int | None = None,
) -> Trajectory:
    """The quintic polynomial from ``q0`` to ``qf`` in ``T`` seconds with end velocities and accelerations.

    Rest to rest: ``q0 + (qf − q0)(10τ³ − 15τ⁴ + 6τ⁵)``: continuous acceleration from rest to rest,
    peak velocity ``1.875 |qf − q0| / T``. Arguments as :func:`cubic`, plus ``qdd0``, ``qddf``
    (rad/s² or m/s²).
    """
    a, b = _endpoints(q0, qf)
    T = _positive(T, "T", "s")
    pp = _hermite(
        a, b, T, [a, _like(qd0, a, "qd0"), _like(qdd0, a, "qdd0")], [b, _like(qdf, a, "qdf"), _like(qddf, a, "qddf")]
    )
    return Trajectory(pp, samples=samples)


# ---------------------------------------------------------------------------- velocity profiles
def _from_piecewise_constant(level: np.ndarray, durations: np.ndarray, order: int, h: np.ndarray, q0: np.ndarray) -> PPoly:
    """``q(t) = q0 + h σ(t)`` with the ``order``-th derivative of σ piecewise constant (``level``
    on pieces of ``durations``; zero-length pieces dropped), σ(0) and its derivatives 0."""
    keep = durations > 0.0
    lv, du = level[keep], durations[keep]
    x = np.concatenate([[0.0], np.cumsum(du)])
    sigma = PPoly(lv[None, :], x, extrapolate=False)
    for _ in range(order):
        sigma = sigma.antiderivative()
    c = sigma.c[:, :, None] * h[None, None, :]  # (order + 1, pieces, n)
    c[-1] += q0  # the constant term of every piece: q0 + h σ(x_i)
    return PPoly(c, x, extrapolate=False)


def _straight_line(q0: Any, qf: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, b = _endpoints(q0, qf)
    if a.ndim != 1:
        raise ShapeError(f"q0 and qf must have shape (n,) for a velocity profile (one motion), got {a.shape}")
    return a, b, b - a


def _path_limit(h: np.ndarray, limit: np.ndarray) -> float:
    """The largest rate of σ for which every joint stays within ``limit``: min_i limit_i / |h_i|."""
    moving = h != 0.0
    return float(np.min(limit[moving] / np.abs(h[moving])))


def trapezoidal(
    q0: Any, qf: Any, *, qd_max: Any, qdd_max: Any, T: float | None = None, samples: int | None = None
) -> Trajectory:
    """Trapezoidal velocity profile from rest to rest, all joints on the line from ``q0`` to ``qf``.

    ``q(t) = q0 + (qf − q0) σ(t)``, σ from 0 to 1 with constant acceleration, cruise, constant
    deceleration; σ's limits are the tightest of the joints (``min_i qd_max_i / |h_i|``, ...), so
    every joint stays within its own limits and the motion is the fastest such straight line.
    Without the cruise phase (short moves) the profile is triangular.

    Parameters
    ----------
    q0, qf : array_like (n,)
        rad or m.
    qd_max, qdd_max : float or array_like (n,)
        Velocity and acceleration limits (> 0), rad/s and rad/s² (m/s, m/s²).
    T : float, optional
        A duration to meet instead of the minimum: the cruise velocity is lowered so that the
        motion takes ``T`` at the acceleration limit (an ArgumentError when ``T`` is below the
        minimum, which the message gives).
    samples : int, optional
    """
    a, b, h = _straight_line(q0, qf)
    n = a.size
    vmax = _limit(qd_max, n, "qd_max", "rad/s or m/s")
    amax = _limit(qdd_max, n, "qdd_max", "rad/s² or m/s²")
    if not np.any(h):
        raise ArgumentError("trapezoidal: q0 and qf are equal; there is no motion to time")
    v, A = _path_limit(h, vmax), _path_limit(h, amax)
    if v * v >= A:  # the cruise velocity is not reached: triangle
        Ta, Tv = math.sqrt(1.0 / A), 0.0
    else:
        Ta, Tv = v / A, 1.0 / v - v / A
    T_min = 2.0 * Ta + Tv
    if T is not None:
        T = _positive(T, "T", "s")
        if T < T_min * (1.0 - 1e-12):
            raise ArgumentError(f"trapezoidal: T = {T:g} s is shorter than the minimum time {T_min:.6g} s under these limits")
        # cruise velocity v_c with v_c T − v_c²/A = 1 (distance 1 at acceleration A)
        disc = max(A * A * T * T - 4.0 * A, 0.0)
        vc = (A * T - math.sqrt(disc)) / 2.0
        Ta = vc / A
        Tv = T - 2.0 * Ta
    pp = _from_piecewise_constant(np.array([A, 0.0, -A]), np.array([Ta, max(Tv, 0.0), Ta]), 2, h, a)
    return Trajectory(pp, samples=samples)


def double_s(
    q0: Any, qf: Any, *, qd_max: Any, qdd_max: Any, qddd_max: Any, samples: int | None = None
) -> Trajectory:
    """Double-S (jerk-limited, seven-phase) profile from rest to rest, in minimum time, all joints
    on the line from ``q0`` to ``qf``.

    σ's jerk is ``+J, 0, −J, 0, −J, 0, +J`` on the seven phases (Biagiotti–Melchiorri §3.4 with
    zero end velocities); the velocity or acceleration plateaus vanish for short moves. Limits
    as :func:`trapezoidal`, plus ``qddd_max`` (rad/s³ or m/s³, > 0). Acceleration is continuous;
    jerk is piecewise constant.
    """
    a, b, h = _straight_line(q0, qf)
    n = a.size
    vmax = _limit(qd_max, n, "qd_max", "rad/s or m/s")
    amax = _limit(qdd_max, n, "qdd_max", "rad/s² or m/s²")
    jmax = _limit(qddd_max, n, "qddd_max", "rad/s³ or m/s³")
    if not np.any(h):
        raise ArgumentError("double_s: q0 and qf are equal; there is no motion to time")
    v, A, J = (_path_limit(h, x) for x in (vmax, amax, jmax))
    # acceleration phase reaching v (with or without the acceleration plateau)
    if v * J >= A * A:
        Tj, Ta = A / J, A / J + v / A
    else:
        Tj = math.sqrt(v / J)
        Ta = 2.0 * Tj
    Tv = 1.0 / v - Ta
    if Tv < 0.0:  # v is not reached
        Tv = 0.0
        Tj = A / J
        Ta = (A * A / J + math.sqrt((A * A / J) ** 2 + 4.0 * A)) / (2.0 * A)
        if Ta < 2.0 * Tj:  # nor is A
            Tj = (1.0 / (2.0 * J)) ** (1.0 / 3.0)
            Ta = 2.0 * Tj
    Tc = Ta - 2.0 * Tj  # the acceleration plateau
    jerk = np.array([J, 0.0, -J, 0.0, -J, 0.0, J])
    dur = np.array([Tj, Tc, Tj, Tv, Tj, Tc, Tj])
    pp = _from_piecewise_constant(jerk, dur, 3, h, a)
    return Trajectory(pp, samples=samples)


# ---------------------------------------------------------------------------- splines and samples
def _spline_degree(smooth: Any) -> int:
    if isinstance(smooth, bool) or not isinstance(smooth, (int, np.integer)) or not 1 <= smooth <= 8:
        raise ArgumentError(f"smooth must be an integer from 1 to 8 (the highest continuous derivative), got {smooth!r}")
    return int(smooth) + 1 if smooth % 2 == 0 else int(smooth) + 2  # odd degree k, C^(k−1)


def spline(
    t: Any, q: Any, *, smooth: int = 4, rest: bool = True, samples: int | None = None
) -> Trajectory:
    """The interpolating spline through via points ``q`` at times ``t``, continuous up to the
    ``smooth``-th derivative.

    Parameters
    ----------
    t : array_like (m,)
        Strictly increasing times from 0, s (m ≥ 2).
    q : array_like (..., m, n)
        Via points, rad or m.
    smooth : int
        The highest derivative that is continuous (1 … 8): the pieces have the smallest odd
        degree ``k ≥ smooth + 1`` (2 → cubic, 4 → quintic, the default: q⁗ continuous, as the
        elastic-joint inverse dynamics wants).
    rest : bool
        ``True``: the derivatives 1 … (k − 1)/2 are zero at both ends (starts and stops at rest);
        ``False``: the spline's natural end conditions (those derivatives (k+1)/2 … k − 1 zero;
        through m ≤ (k − 1)/2 points these are dependent, and the natural spline is the
        polynomial of degree m − 1 through the points: the straight line through two).
    samples : int, optional
    """
    tt = _real_array(t, "t")
    qq = _real_array(q, "q")
    if tt.ndim != 1 or tt.size < 2:
        raise ShapeError(f"t must be a 1-d array of at least 2 times, got shape {tt.shape}")
    if tt[0] != 0.0 or np.any(np.diff(tt) <= 0.0):
        raise ArgumentError("t must start at 0 and increase strictly")
    if qq.ndim < 2 or qq.shape[-2] != tt.size:
        raise ShapeError(f"q must have shape (..., {tt.size}, n) (one row per time), got {qq.shape}")
    k = _spline_degree(smooth)
    m_end = (k - 1) // 2
    y = np.moveaxis(qq, -2, 0)  # (m, ..., n)
    zero = np.zeros(y.shape[1:])
    if not rest and tt.size <= m_end:
        # natural ends through m ≤ (k − 1)/2 points: the end conditions are dependent (the
        # collocation system is singular) and the natural spline — the interpolant of least
        # ∫ (q^{(m_end+1)})² dt — is the polynomial of degree m − 1 through the points
        return Trajectory(_interpolating_polynomial(tt, y, k), samples=samples)
    orders = range(1, m_end + 1) if rest else range(m_end + 1, k)
    bc = ([(d, zero) for d in orders],) * 2
    bspl = make_interp_spline(tt, y, k=k, bc_type=bc)
    # the power-basis pieces between the distinct knots (Taylor coefficients at each left end;
    # PPoly.from_spline takes scalar splines only)
    x = np.unique(bspl.t[k:-k])
    c = np.stack([bspl(x[:-1], nu=k - i) / math.factorial(k - i) for i in range(k + 1)])
    return Trajectory(PPoly(c, x, extrapolate=False), samples=samples)


def _interpolating_polynomial(t: np.ndarray, y: np.ndarray, k: int) -> PPoly:
    """The polynomial of degree ``m − 1`` through ``y`` ``(m, ..., n)`` at the ``m`` times ``t``, as
    a PPoly of order ``k + 1`` with pieces between the times (Taylor coefficients at each left end)."""
    m = t.size
    # Newton's divided differences, then the Taylor coefficients at each piece's left end
    coef = [np.array(y[i], dtype=float) for i in range(m)]
    for j in range(1, m):
        for i in range(m - 1, j - 1, -1):
            coef[i] = (coef[i] - coef[i - 1]) / (t[i] - t[i - j])
    c = np.zeros((k + 1, m - 1) + y.shape[1:])
    for p, x0 in enumerate(t[:-1]):
        # p(x0 + h) by Horner in h: start from the highest Newton coefficient
        poly = [coef[m - 1]]  # coefficients in h, lowest power first
        for i in range(m - 2, -1, -1):
            shift = x0 - t[i]  # (x − t_i) = h + shift
            new = [np.zeros_like(coef[0]) for _ in range(len(poly) + 1)]
            for d, v in enumerate(poly):
                new[d + 1] = new[d + 1] + v
                new[d] = new[d] + shift * v
            new[0] = new[0] + coef[i]
            poly = new
        for d, v in enumerate(poly):
            c[k - d, p] = v
    return PPoly(c, t.astype(float), extrapolate=False)


def from_samples(t: Any, q: Any, *, smooth: int = 4, rest: bool = False) -> Trajectory:
    """A trajectory through sampled positions (measured or planned elsewhere), keeping their grid.

    The samples are interpolated by :func:`spline` (``smooth`` continuous derivatives, natural
    ends unless ``rest``); the grid :attr:`Trajectory.t` is the given times (shifted to start
    at 0). Derivatives are those of the interpolant: exact for it, as good as the sampling for
    the underlying motion.
    """
    tt = _real_array(t, "t")
    if tt.ndim != 1 or tt.size < 2:
        raise ShapeError(f"t must be a 1-d array of at least 2 times, got shape {tt.shape}")
    t0 = tt - tt[0]
    traj = spline(t0, q, smooth=smooth, rest=rest)
    return traj.with_grid(t0)


def load(path: str | os.PathLike[str], *, smooth: int = 4, rest: bool = False) -> Trajectory:
    """A trajectory from a file of samples: ``.npz`` with arrays ``t`` (N,) and ``q`` (..., N, n),
    or ``.csv`` with a header row and columns ``t, q1 … qn`` (see :meth:`Trajectory.save`)."""
    p = Path(path)
    try:
        if p.suffix == ".npz":
            with np.load(p, allow_pickle=False) as data:
                if "t" not in data or "q" not in data:
                    raise DescriptionError(f"{p}: an NPZ trajectory needs arrays 't' and 'q', found {sorted(data.files)}")
                t, q = data["t"], data["q"]
        elif p.suffix == ".csv":
            table = np.genfromtxt(p, delimiter=",", names=True)
            names = table.dtype.names or ()
            if not names or names[0] != "t" or len(names) < 2:
                raise DescriptionError(f"{p}: a CSV trajectory needs a header 't, q1, …, qn', found {names}")
            t = np.asarray(table["t"], float)
            q = np.column_stack([np.asarray(table[nm], float) for nm in names[1:]])
        else:
            raise DescriptionError(f"{p}: a trajectory file must end in .npz or .csv")
    except (OSError, ValueError) as exc:
        raise DescriptionError(f"{p}: cannot read the trajectory ({exc})") from None
    try:
        return from_samples(t, q, smooth=smooth, rest=rest)
    except (ArgumentError, ShapeError) as exc:
        raise DescriptionError(f"{p}: {exc}") from None
