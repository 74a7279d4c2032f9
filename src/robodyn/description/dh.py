"""Denavit–Hartenberg tables (standard and modified conventions) → :class:`robodyn.Robot`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from robodyn.description.records import Body, Joint, RobotRecord
from robodyn.description.validate import MAX_LENGTH, check_inertia, check_transform
from robodyn.errors import DescriptionError, short_repr

__all__ = ["DHLink", "check_dh_row", "read_dh", "rot_x", "rot_z", "trans"]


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

    The constructor only stores its arguments; :meth:`robodyn.Robot.from_dh` checks every row
    and names the row in its errors (``"link 3: field 'a' is NaN"``).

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
        Link mass, kg (≥ 0; a massless virtual link has mass 0 and zero inertia).
    com : (3,) array
        Centre of mass in the link's DH frame, m.
    inertia : (3, 3) array or (3,) array
        Inertia about the centre of mass, axes of the link's DH frame, kg·m² (3 numbers: the
        diagonal).
    q_min, q_max, qd_max, tau_max : float
        Joint limits (rad or m, rad/s or m/s, N·m or N); ``inf`` where unbounded.
    name : str, optional
        Joint name (``"joint<i>"`` by default).
    """

    a: Any
    alpha: Any
    d: Any = 0.0
    theta: Any = 0.0
    joint: Any = "R"
    offset: Any = 0.0
    mass: Any = 1.0
    com: Any = (0.0, 0.0, 0.0)
    inertia: Any = field(default_factory=lambda: np.zeros((3, 3)))
    q_min: Any = -math.inf
    q_max: Any = math.inf
    qd_max: Any = math.inf
    tau_max: Any = math.inf
    name: Any = None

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
        for k, v in dict(a=a, alpha=alpha, d=d, theta=theta, joint=joint, offset=offset, mass=mass,
                         com=com, inertia=inertia, q_min=q_min, q_max=q_max, qd_max=qd_max,
                         tau_max=tau_max, name=name).items():
            object.__setattr__(self, k, v)

    def as_dict(self) -> dict[str, Any]:
        """Plain-data form (used by the YAML writer; the row must have been checked)."""
        return {
            "a": self.a, "alpha": self.alpha, "d": self.d, "theta": self.theta,
            "joint": self.joint, "offset": self.offset, "mass": self.mass,
            "com": [float(x) for x in self.com],
            "inertia": [[float(x) for x in row] for row in self.inertia],
            "q_min": self.q_min, "q_max": self.q_max, "qd_max": self.qd_max,
            "tau_max": self.tau_max, "name": self.name,
        }


def _real(v: Any, what: str, where: str) -> float:
    """``v`` as a float: a real number (not a bool, a complex number or a string)."""
    if isinstance(v, (bool, np.bool_, str, bytes)) or np.iscomplexobj(v):
        raise DescriptionError(f"{where}: {what} must be a real number, got {short_repr(v)}")
    try:
        fv = float(v)
    except (TypeError, ValueError, OverflowError):
        raise DescriptionError(f"{where}: {what} must be a real number, got {short_repr(v)}") from None
    if math.isnan(fv):
        raise DescriptionError(f"{where}: {what} is NaN")
    return fv


def _real_array(v: Any, shapes: tuple[tuple[int, ...], ...], what: str, where: str) -> np.ndarray:
    expect = " or ".join("x".join(map(str, s)) if len(s) > 1 else f"{s[0]} numbers" for s in shapes)
    if isinstance(v, (str, bytes)) or v is None:
        raise DescriptionError(f"{where}: {what} must be {expect}, got {short_repr(v)}")
    try:
        raw = np.asarray(v)
    except (TypeError, ValueError):
        raise DescriptionError(f"{where}: {what} must be {expect}, got {short_repr(v)}") from None
    if raw.dtype.kind not in "fiu":
        raise DescriptionError(f"{where}: {what} must be {expect} (real numbers), got {short_repr(v)}")
    arr = raw.astype(float)
    if arr.shape not in shapes:
        raise DescriptionError(f"{where}: {what} must be {expect}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DescriptionError(f"{where}: {what} contains NaN or an infinite number")
    return arr


def check_dh_row(L: Any, where: str, *, strict: bool = True) -> DHLink:
    """A checked, normalised copy of DH row ``L`` (floats, read-only arrays).

    ``where`` prefixes every message (e.g. ``"robot 'arm': link 3 ('elbow')"``). Non-physical
    inertias raise when ``strict`` and otherwise give one :class:`robodyn.DescriptionWarning`.
    """
    if not isinstance(L, DHLink):
        raise DescriptionError(f"{where}: not a rd.DHLink (got {type(L).__name__})")
    vals: dict[str, Any] = {}
    for k in ("a", "alpha", "d", "theta", "offset", "mass"):
        vals[k] = _real(getattr(L, k), f"field {k!r}", where)
        if math.isinf(vals[k]):
            raise DescriptionError(f"{where}: field {k!r} is infinite")
    joint = L.joint
    if not isinstance(joint, str) or joint not in ("R", "P"):
        raise DescriptionError(f"{where}: unknown joint type {short_repr(joint)} (expected 'R' or 'P')")
    if joint == "R" and vals["theta"] != 0.0:
        raise DescriptionError(f"{where}: revolute joint: theta is the joint variable; use offset")
    if joint == "P" and vals["d"] != 0.0:
        raise DescriptionError(f"{where}: prismatic joint: d is the joint variable; use offset")
    if L.name is not None and not isinstance(L.name, str):
        raise DescriptionError(f"{where}: field 'name' must be a string, got {short_repr(L.name)}")
    c = _real_array(L.com, ((3,),), "field 'com'", where)
    I = _real_array(L.inertia, ((3, 3), (3,)), "field 'inertia'", where)
    if I.shape == (3,):
        I = np.diag(I)
    if np.max(np.abs(c), initial=0.0) > MAX_LENGTH:
        raise DescriptionError(f"{where}: field 'com' is out of range (more than 1e6 m; wrong units?)")
    for k in ("a", "d", "offset" if joint == "P" else "a"):
        if abs(vals[k]) > MAX_LENGTH:
            raise DescriptionError(f"{where}: field {k!r} {vals[k]:g} m is out of range (more than 1e6 m; wrong units?)")
    check_inertia(vals["mass"], I, where, strict=strict)
    lim: dict[str, float] = {}
    for k in ("q_min", "q_max", "qd_max", "tau_max"):
        lim[k] = _real(getattr(L, k), f"limit {k!r}", where)
    if lim["q_min"] > lim["q_max"]:
        raise DescriptionError(f"{where}: limit q_min {lim['q_min']:g} is greater than q_max {lim['q_max']:g}")
    for k in ("qd_max", "tau_max"):
        if lim[k] <= 0.0:
            raise DescriptionError(f"{where}: limit {k!r} must be positive, got {lim[k]:g}")
    c.setflags(write=False)
    I.setflags(write=False)
    return DHLink(a=vals["a"], alpha=vals["alpha"], d=vals["d"], theta=vals["theta"], joint=joint,
                  offset=vals["offset"], mass=vals["mass"], com=c, inertia=I, name=L.name, **lim)


def read_dh(
    links: Sequence[DHLink],
    *,
    convention: str = "standard",
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "dh_robot",
    T_tip: np.ndarray | None = None,
    strict: bool = True,
) -> Any:
    """The record of a DH table (see :meth:`robodyn.Robot.from_dh`): rows checked, frames placed."""

    if not isinstance(name, str):
        raise DescriptionError(f"robot name must be a string, got {short_repr(name)}")
    if not isinstance(convention, str) or convention not in ("standard", "modified"):
        raise DescriptionError(
            f"robot {name!r}: unknown DH convention {short_repr(convention)} (expected 'standard' or 'modified')"
        )
    if isinstance(links, (str, bytes, dict)) or not hasattr(links, "__iter__"):
        raise DescriptionError(
            f"robot {name!r}: the DH table must be a sequence of rd.DHLink rows, got {type(links).__name__}"
        )
    rows = list(links)
    if not rows:
        raise DescriptionError(f"robot {name!r}: empty DH table")
    links = []
    for i, L in enumerate(rows):
        label = f"link {i + 1}" + (f" ({L.name!r})" if isinstance(L, DHLink) and isinstance(L.name, str) else "")
        links.append(check_dh_row(L, f"robot {name!r}: {label}", strict=strict))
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
    return RobotRecord(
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
        strict=strict,
    )
