"""Plain records that descriptions produce and models are built from.

A reader (DH table, URDF, YAML) checks its input and returns a :class:`RobotRecord`: the
joints, bodies and frames of one serial chain in robodyn's internal convention (see
:mod:`robodyn.model.robot`), plus provenance (the DH table, locked joints, declared friction).
:meth:`robodyn.Robot.from_record` builds the immutable model from it. Nothing here imports the
model layer: data flows one way, description → model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robodyn.errors import DescriptionError

__all__ = ["Body", "Joint", "LockedJoint", "RobotData", "RobotRecord", "frozen_array"]

_INF = math.inf


def frozen_array(a: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """Return a read-only float64 copy of ``a`` with the given shape (DescriptionError if not)."""
    try:
        arr = np.array(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DescriptionError(f"{what}: not a number array ({exc})") from None
    if arr.shape != shape:
        raise DescriptionError(f"{what}: expected shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Body:
    """Inertial data of one rigid body, in its body frame.

    Parameters
    ----------
    mass : float
        Mass in kg (> 0, or 0 for a massless body of a merged chain, see ``allow_massless``).
    com : (3,) array
        Centre of mass in the body frame, m.
    inertia : (3, 3) array
        Inertia tensor about the centre of mass, axes of the body frame, kg·m².
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", frozen_array(self.com, (3,), "com"))
        object.__setattr__(self, "inertia", frozen_array(self.inertia, (3, 3), "inertia"))

    def transformed(self, T: np.ndarray) -> "Body":
        """The same body expressed in a frame ``A`` where ``T`` is the pose of the old frame in ``A``."""
        R, p = T[:3, :3], T[:3, 3]
        return Body(self.mass, R @ self.com + p, R @ self.inertia @ R.T)

    def combined(self, other: "Body") -> "Body":
        """The rigid union of two bodies given in the same frame (parallel-axis theorem)."""
        m = self.mass + other.mass
        if m <= 0.0:
            # massless parts (published data accepted with strict=False) may still carry a
            # rotational inertia; without mass it does not depend on the reference point
            return Body(0.0, np.zeros(3), self.inertia + other.inertia)
        c = (self.mass * self.com + other.mass * other.com) / m
        inertia = np.zeros((3, 3))
        for b in (self, other):
            d = b.com - c
            inertia += b.inertia + b.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
        return Body(m, c, 0.5 * (inertia + inertia.T))


@dataclass(frozen=True, eq=False)
class Joint:
    """One 1-DoF joint and its placement.

    Parameters
    ----------
    name : str
        Name (data only; never enters generated code).
    type : {"R", "P"}
        Revolute or prismatic.
    axis : (3,) array
        Unit joint axis in the body frame.
    placement : (4, 4) array
        Pose of the joint frame (before motion) in the parent body frame.
    q_min, q_max, qd_max, tau_max : float
        Limits in rad or m, rad/s or m/s, N·m or N; ``inf`` where unbounded.
    """

    name: str
    type: str
    axis: np.ndarray
    placement: np.ndarray
    q_min: float = -_INF
    q_max: float = _INF
    qd_max: float = _INF
    tau_max: float = _INF

    def __post_init__(self) -> None:
        object.__setattr__(self, "axis", frozen_array(self.axis, (3,), f"joint {self.name!r} axis"))
        object.__setattr__(
            self, "placement", frozen_array(self.placement, (4, 4), f"joint {self.name!r} placement")
        )
        for f in ("q_min", "q_max", "qd_max", "tau_max"):
            object.__setattr__(self, f, float(getattr(self, f)))


@dataclass(frozen=True, eq=False)
class LockedJoint:
    """A movable joint of a description that the model holds fixed (URDF side branches, joints
    beyond the tip or above the base, joints the user locked).

    Parameters
    ----------
    name : str
        Joint name in the description.
    type : str
        ``"R"``, ``"P"`` (or ``"floating"``/``"planar"``, locked at their neutral pose).
    value : float
        Position it is locked at, rad or m.
    merged_into : str or None
        The model link its bodies were merged into; ``None`` for the fixed base (no effect on
        the dynamics).
    mass : float
        Mass beyond this joint that was merged, kg.
    """

    name: str
    type: str
    value: float
    merged_into: str | None
    mass: float


@dataclass(frozen=True, eq=False)
class RobotData:
    """The fields a description and a model of one serial robot share (see :class:`robodyn.Robot`
    for their meaning): the chain, its frames and its provenance."""

    name: str
    joints: tuple[Joint, ...]
    bodies: tuple[Body, ...]
    gravity: Any = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    link_names: tuple[str, ...] | None = None
    link_frames: tuple[Any, ...] | None = None
    T_tip: Any = field(default_factory=lambda: np.eye(4))
    base_name: str = "base"
    tip_name: str = "tool"
    dh: tuple[Any, ...] | None = None
    dh_convention: str | None = None
    source: str | None = None
    strict: bool = True
    locked: tuple[LockedJoint, ...] = ()
    declared_friction: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True, eq=False)
class RobotRecord(RobotData):
    """Everything a description says about one robot, checked, in the model's convention.

    The fields of :class:`RobotData`, plus ``motors`` and ``friction``: the keyword arguments
    of :meth:`robodyn.Robot.with_motors` and :meth:`robodyn.Robot.with_friction` (or None),
    which the model checks and applies. ``checked`` is true when the reader has already checked
    the data and given its warnings (the model then validates again without repeating them).
    ``origin`` names the file (or ``"URDF"``/``"YAML"`` for text) that errors found when the
    model is built are prefixed with. ``elastic`` (YAML ``elastic:``) holds the keyword
    arguments of :class:`robodyn.ElasticJointRobot` besides the robot (``stiffness``,
    ``motor_inertia``, optional ``damping`` and ``name``): such a record describes an
    elastic-joint robot, which :func:`robodyn.model.io.model_from_record` builds.
    """

    motors: dict[str, Any] | None = None
    friction: dict[str, Any] | None = None
    elastic: dict[str, Any] | None = None
    checked: bool = True
    origin: str | None = None
