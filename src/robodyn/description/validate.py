"""Checks on robot data, with errors that name the robot, link or joint and the field."""

from __future__ import annotations

import contextlib
import contextvars
import math
import warnings
from typing import Any, Iterator

import numpy as np

from robodyn.errors import DescriptionError, DescriptionWarning, user_stacklevel

__all__ = ["validate_robot", "check_inertia", "inertia_problem", "warn_description", "quiet_validation", "check_finite", "check_rotation", "check_transform"]

_TOL = 1e-9
#: largest accepted magnitude of a translation or centre-of-mass coordinate, m
MAX_LENGTH = 1e6
#: most moving joints of one model (a serial chain's kernels grow with n²: beyond this, graphs
#: and compilation take hours)
MAX_JOINTS = 1000


def check_finite(value: Any, where: str) -> None:
    """Raise if ``value`` holds NaN or an infinite number."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise DescriptionError(f"{where}: contains NaN or an infinite number")


#: largest accepted mass, kg, and inertia-tensor entry, kg·m² (beyond: a units error or garbage,
#: and products of such numbers overflow)
MAX_MASS = 1e9
MAX_INERTIA = 1e12


def inertia_problem(mass: float, inertia: Any) -> tuple[str, str] | None:
    """What is wrong with a body's mass and inertia about its CoM, if anything.

    Returns
    -------
    (kind, message) or None
        ``kind`` is ``"invalid"`` for data that is never accepted (NaN or infinite numbers, a
        negative mass, a non-symmetric tensor, magnitudes beyond :data:`MAX_MASS` /
        :data:`MAX_INERTIA`) and ``"physical"`` for numbers that describe no real rigid body
        (not positive semi-definite, triangle inequality violated, zero mass with a non-zero
        inertia) — published data that ``strict=False`` accepts.
    """
    if not math.isfinite(mass):
        return "invalid", "mass is NaN or infinite"
    if mass < 0.0:
        return "invalid", f"mass must not be negative, got {mass:g} kg"
    if mass > MAX_MASS:
        return "invalid", f"mass {mass:g} kg is out of range (more than {MAX_MASS:g} kg; wrong units?)"
    I = np.asarray(inertia, dtype=float)
    if not np.all(np.isfinite(I)):
        return "invalid", "inertia contains NaN or an infinite number"
    big = float(np.max(np.abs(I)))
    if big > MAX_INERTIA:
        return "invalid", (f"inertia entry {big:g} kg·m² is out of range (more than {MAX_INERTIA:g} kg·m²; "
                           "wrong units?)")
    scale = max(1.0, big)
    if np.max(np.abs(I - I.T)) > _TOL * scale:
        return "invalid", "inertia tensor is not symmetric"
    if mass == 0.0 and np.any(I != 0.0):
        return "physical", "zero mass with a non-zero inertia tensor"
    eig = np.linalg.eigvalsh(0.5 * (I + I.T) / scale) * scale  # scaled: no overflow
    if eig[0] < -_TOL * scale:
        return "physical", f"inertia tensor is not positive semi-definite (smallest eigenvalue {eig[0]:.6g})"
    a, b, c = eig
    if a + b < c - _TOL * scale:
        return "physical", f"principal moments {a:.6g}, {b:.6g}, {c:.6g} violate the triangle inequality"
    return None


def check_inertia(mass: float, inertia: np.ndarray, where: str, *, allow_massless: bool = True,
                  strict: bool = True) -> None:
    """Check a body's mass and inertia about its CoM (see :func:`inertia_problem`).

    Invalid data always raises :class:`DescriptionError` (``"<where>: <what is wrong>"``);
    physically impossible data raises when ``strict`` and otherwise gives one
    :class:`robodyn.DescriptionWarning` with the same text. ``allow_massless=False`` refuses a
    zero mass too.
    """
    if not allow_massless and mass == 0.0:
        raise DescriptionError(f"{where}: mass must be positive, got 0 kg")
    problem = inertia_problem(mass, inertia)
    if problem is None:
        return
    kind, msg = problem
    if kind == "invalid" or strict:
        raise DescriptionError(f"{where}: {msg}")
    warn_description(f"{where}: {msg} (accepted: strict=False)")


def warn_description(message: str) -> None:
    """One :class:`robodyn.DescriptionWarning` with ``message``, attributed to the user's line
    (none inside :func:`quiet_validation`: the data were checked and warned about before)."""
    if _quiet.get():
        return
    warnings.warn(message, DescriptionWarning, stacklevel=user_stacklevel())


def check_rotation(R: np.ndarray, where: str) -> None:
    """Raise unless ``R`` is a proper rotation matrix."""
    if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-6 or np.linalg.det(R) < 0:
        raise DescriptionError(f"{where}: not a rotation matrix")


def _fmt_row(row: np.ndarray) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in row) + "]"


def check_transform(T: Any, what: str) -> np.ndarray:
    """``T`` as a float (4, 4) proper homogeneous transform, else a DescriptionError.

    Every message starts with ``"<what> must be a 4x4 homogeneous transform"`` and says what is
    wrong: the shape, NaN/inf, the last row (must be ``[0, 0, 0, 1]``) or the rotation part.
    """
    head = f"{what} must be a 4x4 homogeneous transform"
    try:
        A = np.array(T, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise DescriptionError(f"{head}, got {T!r}") from None
    if A.shape != (4, 4):
        raise DescriptionError(f"{head}, got an array of shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise DescriptionError(f"{head}: it contains NaN or an infinite number")
    if np.max(np.abs(A[3] - (0.0, 0.0, 0.0, 1.0))) > _TOL:
        raise DescriptionError(f"{head}: last row is {_fmt_row(A[3])}, not [0, 0, 0, 1]")
    R = A[:3, :3]
    if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-6 or np.linalg.det(R) < 0:
        raise DescriptionError(f"{head}: its rotation part (top-left 3x3) is not a rotation matrix")
    return A


def _check_length(v: Any, what: str) -> None:
    big = float(np.max(np.abs(np.asarray(v, dtype=float))))
    if big > MAX_LENGTH:
        raise DescriptionError(
            f"{what}: {big:g} m is out of range (more than 1e6 m; wrong units?)"
        )


_quiet: contextvars.ContextVar[bool] = contextvars.ContextVar("robodyn_quiet_validation", default=False)


@contextlib.contextmanager
def quiet_validation() -> Iterator[None]:
    """Within this block, lenient robots (``strict=False``) are validated without warnings:
    readers warn once per file link themselves, and derived robots (``replace``) were warned
    about when their source was built."""
    token = _quiet.set(True)
    try:
        yield
    finally:
        _quiet.reset(token)


def validate_robot(robot: Any) -> None:
    """Validate a :class:`robodyn.Robot` on construction.

    Physically impossible bodies are errors unless ``robot.strict`` is false; then each gives
    one :class:`robodyn.DescriptionWarning` (none inside :func:`quiet_validation`).
    """
    rname = robot.name
    n = len(robot.joints)
    if n == 0:
        raise DescriptionError(f"robot {rname!r}: has no moving joint")
    if n > MAX_JOINTS:
        raise DescriptionError(
            f"robot {rname!r}: {n} moving joints; robodyn models chains of at most {MAX_JOINTS} "
            "(lock joints or choose a shorter chain)"
        )
    if len(robot.bodies) != n:
        raise DescriptionError(f"robot {rname!r}: {n} joints but {len(robot.bodies)} bodies")
    if len(robot.link_names) != n or len(robot.link_frames) != n:
        raise DescriptionError(f"robot {rname!r}: need one link name and frame per joint")
    seen: set[str] = set()
    for j in robot.joints:
        if j.name in seen:
            raise DescriptionError(f"robot {rname!r}: duplicate joint name {j.name!r}")
        seen.add(j.name)
    seen = set()
    for name in robot.link_names:
        if name in seen:
            raise DescriptionError(f"robot {rname!r}: duplicate link name {name!r}")
        seen.add(name)
    check_finite(robot.gravity, f"robot {rname!r}: gravity")
    check_transform(robot.T_tip, f"robot {rname!r}: the tip frame T_tip")
    _check_length(robot.T_tip[:3, 3], f"robot {rname!r}: tip frame T_tip translation")
    for lname, F in zip(robot.link_names, robot.link_frames):
        check_transform(F, f"robot {rname!r}, link {lname!r}: the link frame")
        _check_length(F[:3, 3], f"robot {rname!r}, link {lname!r}: link frame translation")
    for i, (j, b) in enumerate(zip(robot.joints, robot.bodies)):
        where = f"robot {rname!r}, joint {j.name!r}"
        if j.type not in ("R", "P"):
            raise DescriptionError(f"{where}: unknown joint type {j.type!r} (expected 'R' or 'P')")
        check_finite(j.axis, f"{where}: axis")
        check_finite(j.placement, f"{where}: placement")
        check_rotation(j.placement[:3, :3], f"{where}: placement")
        check_transform(j.placement, f"{where}: the placement")
        _check_length(j.placement[:3, 3], f"{where}: placement translation")
        if abs(float(np.linalg.norm(j.axis)) - 1.0) > 1e-9:
            raise DescriptionError(f"{where}: axis must be a unit vector, got {list(j.axis)}")
        for f in ("q_min", "q_max", "qd_max", "tau_max"):
            if math.isnan(getattr(j, f)):
                raise DescriptionError(f"{where}: limit {f} is NaN")
        if j.q_min > j.q_max:
            raise DescriptionError(f"{where}: q_min {j.q_min:g} is greater than q_max {j.q_max:g}")
        if j.qd_max <= 0 or j.tau_max <= 0:
            raise DescriptionError(f"{where}: qd_max and tau_max must be positive")
        lname = robot.link_names[i]
        check_finite(b.com, f"robot {rname!r}, link {lname!r}: com")
        _check_length(b.com, f"robot {rname!r}, link {lname!r}: com")
        where = f"robot {rname!r}, link {lname!r}"
        if robot.strict or not _quiet.get():
            check_inertia(b.mass, b.inertia, where, strict=robot.strict)
        else:
            problem = inertia_problem(b.mass, b.inertia)
            if problem is not None and problem[0] == "invalid":
                raise DescriptionError(f"{where}: {problem[1]}")
    if all(b.mass == 0.0 and not np.any(b.inertia) for b in robot.bodies):
        raise DescriptionError(f"robot {rname!r}: all links are massless")
    if robot.motors is not None:
        _check_motors(robot.motors, n, f"robot {rname!r}")
    if robot.friction is not None:
        _check_friction(robot.friction, n, f"robot {rname!r}: friction")


def _per_joint_values(value: Any, n: int, what: str, *, shape: tuple[int, ...] | None = None) -> np.ndarray:
    shape = (n,) if shape is None else shape
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DescriptionError(f"{what}: not a number array") from None
    if arr.shape != shape:
        raise DescriptionError(f"{what}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DescriptionError(f"{what}: contains NaN or an infinite number")
    return arr


def _check_motors(m: Any, n: int, where: str) -> None:
    """Rotor inertias ≥ 0, ratios ≠ 0, a non-singular coupling Γ (every construction checks)."""
    I_m = _per_joint_values(m.inertia, n, f"{where}: motor inertia")
    if np.any(I_m < 0):
        raise DescriptionError(f"{where}: motor inertia: must not be negative, got {I_m.tolist()}")
    ratio = _per_joint_values(m.ratio, n, f"{where}: motor ratio")
    if np.any(ratio == 0):
        raise DescriptionError(f"{where}: motor ratio: must not be zero, got {ratio.tolist()}")
    G = _per_joint_values(m.coupling, n, f"{where}: motor coupling", shape=(n, n))
    if abs(np.linalg.det(G)) < 1e-12 * max(1.0, float(np.abs(G).max())) ** n:
        raise DescriptionError(f"{where}: motor coupling matrix is singular")


def _check_friction(fr: Any, n: int, where: str) -> None:
    """Friction coefficients finite and ≥ 0, Stribeck velocities > 0 (every construction checks)."""
    for f in ("viscous", "coulomb", "static", "stribeck_velocity", "sigma0", "sigma1"):
        v = _per_joint_values(getattr(fr, f), n, f"{where} {f}")
        if f == "stribeck_velocity":
            if np.any(v <= 0):
                raise DescriptionError(f"{where} {f}: must be positive, got {v.tolist()}")
        elif np.any(v < 0):
            raise DescriptionError(f"{where} {f}: must not be negative, got {v.tolist()}")
    if np.any(np.asarray(fr.sigma0)) or np.any(np.asarray(fr.sigma1)):
        raise DescriptionError(f"{where}: the LuGre model (sigma0, sigma1) is not implemented yet")
