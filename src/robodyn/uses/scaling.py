"""Uniform time scaling of a trajectory under torque limits (the lecture's dynamic scaling).

Traversing the same path ``k`` times slower, ``q_k(t) = q(t/k)``, gives ``q̇_k = q̇/k`` and
``q̈_k = q̈/k²`` at the corresponding samples, so the torques at the same points of the path are

    τ_k = (τ_d − g − τ_f(q̇))/k² + g + τ_f(q̇/k)

with no new inverse dynamics: the inertial part ``(M + B_m) q̈ + c`` scales as 1/k² (c is
quadratic in q̇), gravity does not change, and friction follows its own law. Without friction
this is the lecture's ``τ_k = (τ_d − g)/k² + g``.

The smallest admissible k (:func:`min_time_scaling`) is exact, sample by sample, in the
variable ``y = 1/k``: every joint i at every sample needs ``|a y² + b y + c(y)| ≤ τ_max,i``
with ``a`` the inertial part and

* no friction: ``b = 0``, ``c = g`` — each sample bounds y² to an interval ``[0, ȳ²]``
  (the lecture's result), the answer is the smallest ȳ over samples and joints;
* viscous and Coulomb friction: ``b = F_V q̇``, ``c = g + F_C(s) s`` (s = sgn q̇, unchanged by
  k > 0) — a quadratic in y; its feasible set may be two intervals (a faster motion can fit
  where a slightly slower one does not), so the answer is taken from the exact roots of all
  the quadratics: the largest y that every constraint admits;
* LuGre friction: refused (its torque depends on the motion's history; :func:`scaled_torque`
  integrates the bristle states along the scaled motion instead);
* Stribeck friction or smoothed friction (``smoothing=ε``): c(y) is not polynomial; each
  constraint's roots are isolated on a grid of its own and refined by Brent's method (to
  1e-14 relative), and the answer is checked at every sample.

At ``k → ∞`` (y → 0) only gravity and the Coulomb levels remain: when they alone exceed a
limit, no k exists and the result says which joint and when.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

from robodyn.errors import ArgumentError
from robodyn.uses.along import TorqueProfile, inverse_dynamics_along, is_lugre, lugre_states, torque_limits
from robodyn.uses.trajectories import Trajectory

__all__ = ["scaled_torque", "min_time_scaling", "TimeScaling"]

_REL = 1e-12  # relative tolerance of the limit checks (round-off of the torques)


def _check_k(k: Any) -> float:
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, float, np.integer, np.floating)):
        raise ArgumentError(f"k (the time-scaling factor) must be a positive number, got {k!r}")
    if not (math.isfinite(float(k)) and float(k) > 0.0):
        raise ArgumentError(f"k (the time-scaling factor) must be a positive finite number, got {k!r}")
    return float(k)


def _friction_at(profile: TorqueProfile, y: float) -> tuple[np.ndarray, np.ndarray | None]:
    """``τ_f(q̇ y)`` on the profile's samples (zeros without friction), and the LuGre states of
    the scaled motion (integrated anew along it: they depend on its history, not only on q̇)."""
    dyn = profile.dynamics
    if not profile.has_friction:
        return np.zeros_like(profile.tau), None
    qd = profile.trajectory.qd * y
    if profile.z is None:
        return dyn.friction_torque(qd), None
    z = lugre_states(dyn, profile.t / y, qd)
    return dyn.friction_torque(qd, z), z


def scaled_torque(profile: TorqueProfile, k: float) -> TorqueProfile:
    """The torque profile of the trajectory scaled by ``k`` (``t → k t``), without a new inverse dynamics.

    ``τ_k = (τ_d − g − τ_f(q̇))/k² + g + τ_f(q̇/k)`` (see the module docstring); the returned
    profile's trajectory is ``rd.time_scale(profile.trajectory, k)``.

    Examples
    --------
    >>> import robodyn as rd
    >>> dyn = rd.dynamics(rd.models.planar_2r())
    >>> p = rd.inverse_dynamics_along(dyn, rd.trajectories.cubic([0.0, 0.0], [1.0, 0.5], 0.5))
    >>> slow = rd.scaled_torque(p, 2.0)
    >>> bool(abs(slow.tau - (p.tau - p.gravity) / 4 - p.gravity).max() < 1e-12)
    True
    """
    if not isinstance(profile, TorqueProfile):
        raise ArgumentError(f"scaled_torque: profile must be a TorqueProfile, got {type(profile).__name__}")
    k = _check_k(k)
    if profile.theta is not None:  # elastic joints: no scaling law; the exact torques anew
        return inverse_dynamics_along(profile.dynamics, profile.trajectory.time_scaled(k), tau_max=profile.tau_max)
    inertial = profile.inertial / (k * k)
    fr, z = _friction_at(profile, 1.0 / k)
    tau = inertial + profile.gravity + fr
    for a in (inertial, fr, tau):
        a.setflags(write=False)
    return TorqueProfile(
        profile.trajectory.time_scaled(k), profile.t * k, tau, profile.gravity, fr, inertial,
        profile.tau_max, profile.joint_names, profile.dynamics, profile.has_friction, z,
    )


@dataclass(frozen=True)
class TimeScaling:
    """The result of :func:`min_time_scaling`.

    Attributes
    ----------
    k : float
        The smallest admissible factor (``inf`` when none exists; < 1 means the motion can be
        made faster). ``float(result)`` is ``k``.
    feasible : bool
        Whether some k respects every limit.
    joint : int or None
        The joint whose limit binds at k (0-based), or that no k can satisfy.
    time : float or None
        When, on the original time axis, s.
    duration : float
        ``k T``, s.
    reason : str
        One sentence: what binds, or why no k exists.
    law : str
        ``"1/k²"`` (no friction), ``"quadratic in 1/k"`` (viscous and Coulomb) or
        ``"numeric roots"`` (Stribeck or smoothed friction).
    """

    k: float
    feasible: bool
    joint: int | None
    time: float | None
    duration: float
    reason: str
    law: str

    def __float__(self) -> float:
        return self.k


def _quadratic_roots(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Real roots ≥ 0 of ``a y² + b y + c = 0`` elementwise, as an array of candidates (flattened)."""
    out = []
    lin = a == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -c[lin & (b != 0.0)] / b[lin & (b != 0.0)]
        out.append(r)
        aa, bb, cc = a[~lin], b[~lin], c[~lin]
        disc = bb * bb - 4.0 * aa * cc
        ok = disc >= 0.0
        sq = np.sqrt(disc[ok])
        bb, aa, cc = bb[ok], aa[ok], cc[ok]
        # numerically stable pair of roots
        qv = -0.5 * (bb + np.copysign(sq, bb))
        r1 = qv / aa
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = np.where(qv != 0.0, cc / qv, 0.0)
        out += [r1, r2]
    roots = np.concatenate(out) if out else np.zeros(0)
    return roots[np.isfinite(roots) & (roots > 0.0)]


def min_time_scaling(dyn: Any, traj: Trajectory | TorqueProfile, tau_max: Any = None) -> TimeScaling:
    """The smallest ``k`` for which the trajectory scaled by k (``t → k t``) keeps every joint's
    torque within ``τ_max`` at every sample — exact (see the module docstring).

    Parameters
    ----------
    dyn : Dynamics or SystemDynamics
    traj : Trajectory or TorqueProfile
        The motion (a profile from :func:`robodyn.inverse_dynamics_along` saves the inverse
        dynamics); one trajectory, not a batch.
    tau_max : float or array_like (n,), optional
        Limits (default: the robot's), N·m or N; at least one finite.

    Returns
    -------
    TimeScaling
        ``k = inf`` with ``feasible = False`` when gravity (and Coulomb friction) alone exceed a
        limit at some sample.

    Examples
    --------
    >>> import robodyn as rd
    >>> dyn = rd.dynamics(rd.models.planar_2r())
    >>> traj = rd.trajectories.cubic([0.0, 0.0], [1.0, 0.5], 0.5)
    >>> s = rd.min_time_scaling(dyn, traj, tau_max=[60.0, 30.0])
    >>> s.feasible, s.law
    (True, '1/k²')
    """
    if (isinstance(traj, TorqueProfile) and traj.theta is not None) or type(dyn).__name__ == "ElasticDynamics":
        raise ArgumentError(
            "min_time_scaling: the motor torques of elastic joints depend on q⁗ (terms in 1/k² and 1/k⁴), "
            "not on a 1/k² law; scale with rd.scaled_torque(profile, k) (computed anew) and check within_limits()"
        )
    if isinstance(traj, TorqueProfile):
        profile = traj
        if tau_max is not None:
            profile = TorqueProfile(profile.trajectory, profile.t, profile.tau, profile.gravity, profile.friction,
                                    profile.inertial, torque_limits(dyn, tau_max), profile.joint_names,
                                    profile.dynamics, profile.has_friction, profile.z, profile.theta)
    else:
        profile = inverse_dynamics_along(dyn, traj, tau_max=tau_max)
    if profile.tau.ndim != 2:
        raise ArgumentError("min_time_scaling: one trajectory at a time (index the batch: traj[i])")
    if is_lugre(dyn):
        raise ArgumentError(
            "min_time_scaling: LuGre friction depends on the history of the motion, not on the "
            "velocity of each sample, so no per-sample law in k exists; scale with "
            "rd.scaled_torque(profile, k) (it integrates the bristle states anew) and check "
            "within_limits(), or use static friction"
        )
    lim = profile.tau_max
    if not np.any(np.isfinite(lim)):
        raise ArgumentError("min_time_scaling: no joint has a torque limit; give tau_max")
    T = profile.trajectory.duration
    cols = np.isfinite(lim)
    A = profile.inertial[:, cols]
    L = lim[cols]
    joints = np.flatnonzero(cols)
    robot = getattr(dyn, "robot", None)
    fr = robot.friction if (profile.has_friction and robot is not None) else None
    polynomial = fr is None or (not np.any(fr.static > 0.0) and profile.dynamics.smoothing is None)
    qd = profile.trajectory.qd[:, cols]
    if fr is None:
        B = np.zeros_like(A)
        C = profile.gravity[:, cols]
        law = "1/k²"
    else:
        s = np.sign(qd)
        up, down = fr.coulomb[cols, 0], fr.coulomb[cols, 1]
        level = 0.5 * (up + down) + 0.5 * (up - down) * s
        B = fr.viscous[cols] * qd
        C = profile.gravity[:, cols] + level * s
        law = "quadratic in 1/k" if polynomial else "numeric roots"

    # y → 0 (k → ∞): what remains must fit
    rest = C if polynomial else profile.gravity[:, cols] + _friction_at(profile, 1e-300)[0][:, cols]
    over = np.abs(rest) - L * (1.0 + _REL)
    if np.any(over > 0.0):
        i, j = np.unravel_index(int(np.argmax(over)), over.shape)
        what = "gravity" if fr is None else "gravity and Coulomb friction"
        return TimeScaling(
            math.inf, False, int(joints[j]), float(profile.t[i]), math.inf,
            f"no time scaling fits: {what} alone need {rest[i, j]:.6g} at joint {joints[j] + 1} "
            f"({profile.joint_names[joints[j]]}) at t = {profile.t[i]:.4g} s, beyond its limit {L[j]:.6g}",
            law,
        )

    def torque(y: float) -> np.ndarray:
        if polynomial:
            return A * y * y + B * y + C
        return A * y * y + profile.gravity[:, cols] + _friction_at(profile, y)[0][:, cols]

    def feasible(y: float) -> bool:
        return bool(np.all(np.abs(torque(y)) <= L * (1.0 + _REL)))

    if not np.any(A) and not np.any(B) and (polynomial or not np.any(qd)):
        return TimeScaling(0.0, True, None, None, 0.0, "the torques do not depend on the speed: any k fits", law)

    if polynomial:
        cand = np.concatenate([_quadratic_roots(A, B, C - L), _quadratic_roots(A, B, C + L)])
    else:
        cand = _numeric_roots(torque, A, _viscous_bound(profile, cols, fr), L)
    cand = np.unique(cand)
    # the largest y that every constraint admits: a boundary of the feasible set is a root
    for y in cand[::-1]:
        if feasible(y):
            break
    else:  # pragma: no cover - y → 0 is feasible and the set is closed: some root bounds it
        raise ArgumentError("min_time_scaling: no admissible scaling found (internal)")
    tau = torque(y)
    slack = L - np.abs(tau)
    i, j = np.unravel_index(int(np.argmin(slack)), slack.shape)
    k = _rounded_up(profile, 1.0 / y)
    return TimeScaling(
        k, True, int(joints[j]), float(profile.t[i]), k * T,
        f"joint {joints[j] + 1} ({profile.joint_names[joints[j]]}) reaches its limit {L[j]:.6g} at "
        f"t = {profile.t[i]:.4g} s of the original motion (t = {k * profile.t[i]:.4g} s scaled)",
        law,
    )


def _rounded_up(profile: TorqueProfile, k: float) -> float:
    """``k`` raised by as few ulps as it takes for :func:`scaled_torque` (computed another way,
    rounded differently) to pass the strict limit check: the answer never violates a limit."""
    for _ in range(64):
        if scaled_torque(profile, k).within_limits():
            return k
        k = float(np.nextafter(k, np.inf)) * (1.0 + 4e-16)
    raise ArgumentError(  # pragma: no cover - a root is exact to a few ulps
        "min_time_scaling: the root found does not satisfy the limits (internal)"
    )


def _viscous_bound(profile: TorqueProfile, cols: np.ndarray, fr: Any) -> np.ndarray:
    """``|F_V q̇|`` per sample and joint (a bound on the viscous part's coefficient of y)."""
    return np.abs(fr.viscous[cols] * profile.trajectory.qd[:, cols])


def _numeric_roots(torque: Any, A: np.ndarray, Bv: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Roots of ``|τ(y)| = L`` for the non-polynomial laws, isolated on a grid and refined.

    The grid runs from 0 to a bound past which no y is feasible: for every sample with an
    inertial part, ``|a| y² − |b| y − (|c|_max + L) > 0`` beyond it; it is geometric in y (fine
    near 0, where the Stribeck terms change fastest) with 4000 points, and every sign change of
    ``|τ| − L`` of any constraint is refined by Brent's method.
    """
    absA = np.abs(A)
    c0 = np.abs(torque(0.0)).max() + L.max() + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ub = np.where(absA > 0.0, (Bv + np.sqrt(Bv * Bv + 4.0 * absA * c0)) / (2.0 * absA), np.inf)
    y_max = float(np.min(ub))
    if not math.isfinite(y_max):
        y_max = 1e6
    grid = np.concatenate([[0.0], np.geomspace(y_max * 1e-9, y_max, 4000)])
    vals = np.stack([np.abs(torque(y)) - L for y in grid])  # (G, N, m)
    sign = vals > 0.0
    change = sign[1:] != sign[:-1]
    roots = []
    for g, i, j in zip(*np.nonzero(change)):
        def f(y: float, i: int = i, j: int = j) -> float:
            return float(np.abs(torque(y)[i, j]) - L[j])
        roots.append(brentq(f, grid[g], grid[g + 1], xtol=1e-300, rtol=1e-14))
    roots.append(y_max)
    return np.asarray(roots)
