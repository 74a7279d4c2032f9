"""Checks on robot data, with errors that name the robot, link or joint and the field."""

from __future__ import annotations

import contextlib
import contextvars
import math
import warnings
from typing import Any, Iterator

import numpy as np

from robodyn.errors import DescriptionError, DescriptionWarning, user_stacklevel

__all__ = ["is_quiet", "check_inertia", "inertia_problem", "warn_description", "quiet_validation", "check_finite", "check_rotation", "check_transform"]

_TOL = 1e-9
#: the inertia checks' tolerance for tensors below 1e-3 kg·m²: relative to the largest entry,
#: above an absolute floor, kg·m², for round-off residue (published tensors of 1e-20 kg·m²)
_SMALL_REL = 1e-6
_RESIDUE = 1e-15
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
    if mass == 0.0 and not I.any():
        return None  # a massless link without inertia (the common virtual link): always fine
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
    if I[0, 1] == I[0, 2] == I[1, 2] == 0.0 and I[1, 0] == I[2, 0] == I[2, 1] == 0.0:
        eig = np.sort(np.diag(I))  # principal axes already: no eigensolver (large files)
    else:
        eig = np.linalg.eigvalsh(0.5 * (I + I.T) / scale) * scale  # scaled: no overflow
    # 1e-9 kg·m², or for small tensors 1e-6 of their largest entry (6-digit data) above a floor
    # for round-off residue: a 1 g link's impossible 1e-9 kg·m² moments are not within tolerance
    tol = min(_TOL * scale, _SMALL_REL * big + _RESIDUE)
    if eig[0] < -tol:
        return "physical", f"inertia tensor is not positive semi-definite (smallest eigenvalue {eig[0]:.6g})"
    a, b, c = eig
    if a + b < c - tol:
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


_quiet: contextvars.ContextVar[bool] = contextvars.ContextVar("robodyn_quiet_validation", default=False)


def is_quiet() -> bool:
    """Whether warnings about already-checked data are suppressed (see :func:`quiet_validation`)."""
    return _quiet.get()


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
