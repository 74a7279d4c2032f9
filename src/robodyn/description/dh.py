"""Denavit–Hartenberg tables (standard and modified conventions) → :class:`robodyn.Robot`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from robodyn.description.validate import check_finite, check_inertia, check_transform
from robodyn.errors import DescriptionError

__all__ = ["DHLink", "robot_from_dh", "rot_x", "rot_z", "trans"]


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _exact_trig_zero(T: np.ndarray) -> np.ndarray:
    """Snap round-off of cos(pi/2)-like values to exact zeros/ones (keeps SX graphs sparse)."""
    T = T.copy()
    T[np.abs(T) < 1e-15] = 0.0
    return T


@dataclass(frozen=True, eq=False)
class DHLink:
    """One DH row with the dynamics of its link.

    Parameters
    ----------
    a, alpha : float
        Link length (m) and twist (rad). In the modified convention these are ``a_{i-1}``,
        ``α_{i-1}`` of Craig's table row *i*.
    d, theta : float
        Offset along z (m) and angle about z (rad): the constant one of the two. The joint
        variable is θ for a revolute joint (θ = q + offset, ``theta`` must then be 0) and d for a
        prismatic joint (d = q + offset, ``d`` must then be 0).
    joint : {"R", "P"}
        Joint type.
    offset : float
        Constant added to the joint variable (rad or m).
    mass : float
        Link mass, kg (> 0).
    com : (3,) array
        Centre of mass in the link's DH frame, m.
    inertia : (3, 3) array
        Inertia about the centre of mass, axes of the link's DH frame, kg·m².
    q_min, q_max, qd_max, tau_max : float
        Joint limits (rad or m, rad/s or m/s, N·m or N); ``inf`` where unbounded.
    name : str, optional
        Joint name (``"joint<i>"`` by default).
    """

    a: float
    alpha: float
    d: float = 0.0
    theta: float = 0.0
    joint: str = "R"
    offset: float = 0.0
    mass: float = 1.0
    com: Any = (0.0, 0.0, 0.0)
    inertia: Any = field(default_factory=lambda: np.zeros((3, 3)))
    q_min: float = -math.inf
    q_max: float = math.inf
    qd_max: float = math.inf
    tau_max: float = math.inf
    name: str | None = None

    def __init__(
        self,
        *,
        a: float,
        alpha: float,
        d: float = 0.0,
        theta: float = 0.0,
        joint: str = "R",
        offset: float = 0.0,
        mass: float,
        com: Any,
        inertia: Any,
        q_min: float = -math.inf,
        q_max: float = math.inf,
        qd_max: float = math.inf,
        tau_max: float = math.inf,
        name: str | None = None,
    ) -> None:
        where = f"DH link {name!r}" if name else "DH link"
        vals = dict(a=a, alpha=alpha, d=d, theta=theta, offset=offset, mass=mass)
        for k, v in vals.items():
            try:
                fv = float(v)
            except (TypeError, ValueError, OverflowError):
                raise DescriptionError(f"{where}: field {k!r} must be a number, got {v!r}") from None
            if not math.isfinite(fv):
                raise DescriptionError(f"{where}: field {k!r} is NaN or infinite")
            object.__setattr__(self, k, fv)
        if joint not in ("R", "P"):
            raise DescriptionError(f"{where}: unknown joint type {joint!r} (expected 'R' or 'P')")
        if joint == "R" and self.theta != 0.0:
            raise DescriptionError(f"{where}: revolute joint: theta is the joint variable; use offset")
        if joint == "P" and self.d != 0.0:
            raise DescriptionError(f"{where}: prismatic joint: d is the joint variable; use offset")
        object.__setattr__(self, "joint", joint)
        try:
            c = np.array(com, dtype=float).reshape(3)
            I = np.array(inertia, dtype=float)
            if I.shape == (3,):
                I = np.diag(I)
            I = I.reshape(3, 3)
        except (TypeError, ValueError, OverflowError):
            raise DescriptionError(f"{where}: com must have 3 numbers and inertia 3x3 (or 3 diagonal)") from None
        check_finite(c, f"{where}: com")
        check_inertia(self.mass, I, where)
        c.setflags(write=False)
        I.setflags(write=False)
        object.__setattr__(self, "com", c)
        object.__setattr__(self, "inertia", I)
        for k, v in dict(q_min=q_min, q_max=q_max, qd_max=qd_max, tau_max=tau_max).items():
            try:
                object.__setattr__(self, k, float(v))
            except (TypeError, ValueError, OverflowError):
                raise DescriptionError(f"{where}: limit {k!r} must be a number, got {v!r}") from None
        object.__setattr__(self, "name", name)

    def as_dict(self) -> dict[str, Any]:
        """Plain-data form (used by the YAML writer)."""
        return {
            "a": self.a, "alpha": self.alpha, "d": self.d, "theta": self.theta,
            "joint": self.joint, "offset": self.offset, "mass": self.mass,
            "com": [float(x) for x in self.com],
            "inertia": [[float(x) for x in row] for row in self.inertia],
            "q_min": self.q_min, "q_max": self.q_max, "qd_max": self.qd_max,
            "tau_max": self.tau_max, "name": self.name,
        }


def robot_from_dh(
    links: Sequence[DHLink],
    *,
    convention: str = "standard",
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "dh_robot",
    T_tip: np.ndarray | None = None,
) -> Any:
    """Convert a DH table to a :class:`robodyn.Robot` (see :meth:`robodyn.Robot.from_dh`)."""
    from robodyn.model.robot import Body, Joint, Robot

    if convention not in ("standard", "modified"):
        raise DescriptionError(
            f"robot {name!r}: unknown DH convention {convention!r} (expected 'standard' or 'modified')"
        )
    links = list(links)
    if not links:
        raise DescriptionError(f"robot {name!r}: empty DH table")
    for i, L in enumerate(links):
        if not isinstance(L, DHLink):
            raise DescriptionError(f"robot {name!r}: DH row {i + 1} is not a DHLink")
    T_tool = np.eye(4) if T_tip is None else check_transform(T_tip, f"robot {name!r}: T_tip")
    g = gravity
    if isinstance(g, (str, bytes)):
        raise DescriptionError(f"robot {name!r}: gravity must be 3 numbers, got {g!r}")
    try:
        g = np.array(g, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise DescriptionError(f"robot {name!r}: gravity must be 3 numbers, got {gravity!r}") from None
    if g.shape != (3,):
        raise DescriptionError(f"robot {name!r}: gravity must be 3 numbers, got {gravity!r}")
    z = np.array([0.0, 0.0, 1.0])
    joints, bodies, frames = [], [], []
    carry = np.eye(4)  # transform from the previous body frame to the next joint's frame
    for i, L in enumerate(links):
        jname = L.name or f"joint{i + 1}"
        if convention == "standard":
            # A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha) = motion(q) @ post
            if L.joint == "R":
                post = rot_z(L.offset) @ trans(z=L.d) @ trans(x=L.a) @ rot_x(L.alpha)
            else:
                post = rot_z(L.theta) @ trans(z=L.offset) @ trans(x=L.a) @ rot_x(L.alpha)
            pre = np.eye(4)
        else:
            # A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta) Tz(d) = pre @ motion(q)
            if L.joint == "R":
                pre = rot_x(L.alpha) @ trans(x=L.a) @ rot_z(L.offset) @ trans(z=L.d)
            else:
                pre = rot_x(L.alpha) @ trans(x=L.a) @ rot_z(L.theta) @ trans(z=L.offset)
            post = np.eye(4)
        post = _exact_trig_zero(post)
        placement = _exact_trig_zero(carry @ pre)
        joints.append(
            Joint(jname, L.joint, z, placement, L.q_min, L.q_max, L.qd_max, L.tau_max)
        )
        bodies.append(Body(L.mass, L.com, L.inertia).transformed(post))
        frames.append(post)
        carry = post
    return Robot(
        name=name,
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=g,
        link_names=tuple(f"link{i + 1}" for i in range(len(links))),
        link_frames=tuple(frames),
        T_tip=_exact_trig_zero(carry @ T_tool),
        dh=tuple(links),
        dh_convention=convention,
        source="dh",
    )
