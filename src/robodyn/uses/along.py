"""Inverse dynamics along a trajectory, its parts, and the check against the torque limits.

``rd.inverse_dynamics_along(dyn, traj)`` evaluates the model's inverse dynamics at every sample
of a :class:`robodyn.Trajectory` in one batched kernel call and keeps the parts that time
scaling treats differently (the lecture's "dynamic scaling of trajectories"):

    τ_d(t) = [M(q) q̈ + c(q, q̇)]  +  g(q)  +  τ_f(q̇)
             inertial part          gravity   friction (viscous, Coulomb, Stribeck; LuGre)

With LuGre friction the bristle states ``z(t)`` are integrated along the motion from their
steady state at its start (:func:`robodyn.friction_states_along`) and the kernels take them.

Under a uniform time scaling ``t → k t`` the inertial part scales as 1/k² (q̈ and the
quadratic c), gravity not at all, and friction as its law says (viscous 1/k, Coulomb not at all):
:mod:`robodyn.uses.scaling`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robodyn.errors import ArgumentError, ShapeError, short_repr
from robodyn.uses.trajectories import Trajectory

__all__ = ["TorqueProfile", "Violation", "inverse_dynamics_along", "torque_limits"]


@dataclass(frozen=True)
class Violation:
    """One stretch of time where a joint's torque is beyond its limit.

    Attributes
    ----------
    joint : int
        Joint index (0-based).
    name : str
        Joint name.
    start, stop : float
        First and last sample times of the stretch, s.
    worst_time : float
        When the excess is largest, s.
    worst_torque : float
        The torque then, N·m or N.
    excess : float
        ``|τ| − τ_max`` then (> 0), N·m or N.
    batch_index : tuple
        Which trajectory of a batch (``()`` for one).
    """

    joint: int
    name: str
    start: float
    stop: float
    worst_time: float
    worst_torque: float
    excess: float
    batch_index: tuple = ()

    def __str__(self) -> str:
        where = f"run {self.batch_index}: " if self.batch_index else ""
        span = f"t = {self.start:.4g} s" if self.start == self.stop else f"t = {self.start:.4g}–{self.stop:.4g} s"
        return (f"{where}joint {self.joint + 1} ({self.name}) beyond its limit for {span}; worst at "
                f"t = {self.worst_time:.4g} s: τ = {self.worst_torque:.6g}, {self.excess:.4g} over")


@dataclass(frozen=True, eq=False)
class TorqueProfile:
    """The torques along a trajectory, with their parts kept apart (see the module docstring).

    Attributes
    ----------
    trajectory : Trajectory
    t : ndarray (N,)
        Sample times, s.
    tau : ndarray (..., N, n)
        The total ``τ_d``, N·m or N.
    gravity : ndarray (..., N, n)
        ``g(q_d(t))``.
    friction : ndarray (..., N, n)
        ``τ_f(q̇_d(t))`` (zeros without friction).
    inertial : ndarray (..., N, n)
        ``τ_d − g − τ_f = (M + B_m) q̈ + c``: the part that scales as 1/k².
    tau_max : ndarray (n,)
        The limits the profile is checked against (``inf`` where none).
    joint_names : tuple of str
    dynamics : Dynamics
        The kernels it came from (scaling recomputes the friction with them).
    """

    trajectory: Trajectory
    t: np.ndarray
    tau: np.ndarray
    gravity: np.ndarray
    friction: np.ndarray
    inertial: np.ndarray
    tau_max: np.ndarray
    joint_names: tuple[str, ...]
    dynamics: Any = field(repr=False)
    has_friction: bool = False
    #: LuGre bristle deflections along the motion ``(..., N, n)`` (``None`` without LuGre friction)
    z: np.ndarray | None = None
    #: elastic joints: the motor positions θ(t) after the reduction ``(..., N, N)`` (else ``None``)
    theta: np.ndarray | None = None

    def peak(self) -> np.ndarray:
        """``max_t |τ_i(t)|`` per joint, ``(..., n)``."""
        return np.abs(self.tau).max(axis=-2)

    def violations(self) -> list[Violation]:
        """Every stretch of samples where ``|τ_i| > τ_max,i``, in time order per joint."""
        out: list[Violation] = []
        over = np.abs(self.tau) - self.tau_max
        for idx in np.ndindex(*self.tau.shape[:-2]):
            for j in range(self.tau.shape[-1]):
                e = over[idx][:, j]
                bad = e > 0.0
                if not bad.any():
                    continue
                edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(np.int8), [0]])))
                for s, stop in zip(edges[::2], edges[1::2]):
                    k = s + int(np.argmax(e[s:stop]))
                    out.append(Violation(
                        j, self.joint_names[j], float(self.t[s]), float(self.t[stop - 1]), float(self.t[k]),
                        float(self.tau[idx][k, j]), float(e[k]), tuple(int(i) for i in idx),
                    ))
        return out

    def within_limits(self) -> bool:
        """Whether no sample exceeds a limit."""
        return not bool(np.any(np.abs(self.tau) > self.tau_max))

    def __repr__(self) -> str:
        v = len(self.violations())
        return (f"TorqueProfile(n={self.tau.shape[-1]}, {self.t.size} samples, T={self.trajectory.duration:g} s, "
                f"{'within the limits' if v == 0 else f'{v} limit violation(s)'})")


def torque_limits(dyn: Any, tau_max: Any = None) -> np.ndarray:
    """The torque limits ``(n,)``: ``tau_max`` (a scalar or one per joint, > 0, ``inf`` for none)
    or the robot's ``limits.tau_max`` (``inf`` where the description has none)."""
    n = dyn.n
    if tau_max is None:
        robot = getattr(dyn, "robot", None)
        limits = getattr(robot, "limits", None) if robot is not None else None
        if limits is None:
            return np.full(n, np.inf)
        return np.asarray(limits.tau_max, float).copy()
    return positive_limits(tau_max, n, "tau_max", "N·m or N")


def positive_limits(value: Any, n: int, what: str, unit: str) -> np.ndarray:
    """A limit given by a user, ``(n,)``: a scalar for every joint or one value per joint, each
    > 0 (``inf`` for none); :class:`robodyn.ArgumentError` / :class:`robodyn.ShapeError` otherwise."""
    if isinstance(value, (str, bytes)) or np.iscomplexobj(value):
        raise ArgumentError(f"{what} must be positive numbers ({unit}), got {short_repr(value)}")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{what} must be positive numbers ({unit}), got {short_repr(value)}") from None
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ShapeError(f"{what} must be a scalar or have shape ({n},) (one per joint), got shape {a.shape}")
    if np.any(np.isnan(a)) or not np.all(a > 0.0):
        raise ArgumentError(f"{what} must be > 0 for every joint (inf for none), got {short_repr(a.tolist())}")
    return a


def _check_model(dyn: Any, traj: Any, what: str, *, elastic: bool = False) -> None:
    from robodyn.kernels.dynamics import Dynamics, ElasticDynamics, SystemDynamics

    kinds = (Dynamics, SystemDynamics, ElasticDynamics) if elastic else (Dynamics, SystemDynamics)
    if not isinstance(dyn, kinds):
        kind = type(dyn).__name__
        hint = (" (an elastic-joint robot's torques do not follow the rigid laws this use relies on)"
                if isinstance(dyn, ElasticDynamics) else " (make one with rd.dynamics(robot))")
        allowed = "a rigid robot, a Lagrangian system or an elastic-joint robot" if elastic else (
            "a rigid robot or a Lagrangian system")
        raise ArgumentError(f"{what}: dyn must be the Dynamics of {allowed}, got {kind}{hint}")
    if not isinstance(traj, Trajectory):
        raise ArgumentError(f"{what}: traj must be a robodyn.Trajectory, got {type(traj).__name__}")
    n = dyn.n // 2 if isinstance(dyn, ElasticDynamics) else dyn.n
    if traj.n != n:
        raise ShapeError(f"{what}: the trajectory has {traj.n} joints, the model {n}")


def coordinate_names(dyn: Any) -> tuple[str, ...]:
    """The model's coordinate names (a robot's joint names), ``q1 … qn`` when it has none."""
    names = getattr(dyn.model, "coordinates", None)
    return tuple(names) if names else tuple(f"q{i + 1}" for i in range(dyn.n))


def inverse_dynamics_along(dyn: Any, traj: Trajectory, *, tau_max: Any = None) -> TorqueProfile:
    """The torques that make the model follow ``traj``, sample by sample, with their parts.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        ``rd.dynamics(model)`` (motors and friction included when the robot has them). For an
        elastic-joint robot the torques are the motor torques of the link motion, from the
        trajectory's jet up to q⁗ (``link_inverse_dynamics``, exact by AD), and the profile
        holds the motor positions ``theta``; its gravity part is ``g(q)`` (the motor torque that
        holds the links at rest) and its "inertial" part the rest — which does not scale as
        1/k² (θ̈ holds q⁗), so the scaling functions refuse it.
    traj : Trajectory
        ``(..., N, n)`` samples of q, q̇, q̈ on its grid (the N link positions for elastic joints).
    tau_max : float or array_like (n,), optional
        Limits to check against (default: the robot's, ``inf`` where unknown), N·m or N.

    Returns
    -------
    TorqueProfile

    Examples
    --------
    >>> import robodyn as rd
    >>> dyn = rd.dynamics(rd.models.planar_2r())
    >>> traj = rd.trajectories.cubic([0.0, 0.0], [1.0, 0.5], 1.0)
    >>> profile = rd.inverse_dynamics_along(dyn, traj)
    >>> profile.tau.shape, bool((profile.tau - profile.gravity - profile.inertial == 0).all())
    ((501, 2), True)
    """
    from robodyn.kernels.dynamics import ElasticDynamics

    _check_model(dyn, traj, "inverse_dynamics_along", elastic=True)
    if isinstance(dyn, ElasticDynamics):
        return _elastic_along(dyn, traj, tau_max)
    limits = torque_limits(dyn, tau_max)
    q, qd, qdd = traj.jet(2)  # one pass over the trajectory's pieces for the three
    robot = getattr(dyn, "robot", None)
    has_friction = robot is not None and robot.friction is not None
    z = lugre_states(dyn, traj.t, qd) if is_lugre(dyn) else None
    if z is None:
        tau = dyn.inverse_dynamics(q, qd, qdd)
        fr = dyn.friction_torque(qd) if has_friction else None
    else:
        tau = dyn.inverse_dynamics(q, qd, qdd, z)
        fr = dyn.friction_torque(qd, z)
    g = dyn.gravity(q)
    inertial = np.subtract(tau, g)
    if fr is None:
        fr = np.zeros(tau.shape)  # (τ − g − 0 is τ − g to the last bit)
    else:
        inertial -= fr
    for a in (tau, g, fr, inertial):
        a.setflags(write=False)
    return TorqueProfile(traj, traj.t, tau, g, fr, inertial, limits, coordinate_names(dyn), dyn, has_friction, z)


def _elastic_along(dyn: Any, traj: Trajectory, tau_max: Any) -> TorqueProfile:
    """Elastic joints: the motor torques of the link motion from its jet (q … q⁗), exact by AD."""
    model = dyn.model
    N = model.n_links
    if tau_max is None:
        limits = np.asarray(model.robot.limits.tau_max, float).copy()
    else:
        limits = positive_limits(tau_max, N, "tau_max", "N·m or N")
    res = dyn.link_inverse_dynamics(*traj.jet(4))
    g = dyn.gravity(np.concatenate([traj.q, res.theta], axis=-1))[..., :N]
    has_friction = model.robot.friction is not None
    fr = dyn.friction_torque(np.concatenate([traj.qd, res.thetad], axis=-1))[..., N:] if has_friction else np.zeros_like(g)
    tau = res.tau
    inertial = tau - g - fr
    for a in (tau, g, fr, inertial, res.theta):
        a.setflags(write=False)
    names = tuple(model.robot.joint_names)
    return TorqueProfile(traj, traj.t, tau, g, fr, inertial, limits, names, dyn, has_friction, None, res.theta)


def is_lugre(dyn: Any) -> bool:
    """Whether the model has LuGre friction (the friction torque has a state, integrated along)."""
    robot = getattr(dyn, "robot", None)
    return robot is not None and robot.friction is not None and robot.friction.model == "lugre"


def lugre_states(dyn: Any, t: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The bristle states along sampled velocities ``(..., N, n)``, each motion from its steady
    state at ``t[0]`` (:func:`robodyn.uses.lugre.friction_states_along`)."""
    from robodyn.uses.lugre import friction_states_along

    z = np.empty_like(qd)
    for idx in np.ndindex(*qd.shape[:-2]):
        z[idx] = friction_states_along(dyn, t, qd[idx]).z
    return z
