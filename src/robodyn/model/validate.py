"""Checks of a whole :class:`robodyn.Robot`, run on every construction (``replace`` included).

Errors name the robot, link or joint and the field. The checks of single numbers, inertias and
transforms that readers also use live in :mod:`robodyn.description.validate`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robodyn.description.validate import (
    MAX_JOINTS,
    MAX_LENGTH,
    check_finite,
    check_inertia,
    check_rotation,
    check_transform,
    inertia_problem,
    is_quiet,
)
from robodyn.errors import DescriptionError

__all__ = ["validate_robot"]


def _check_length(v: Any, what: str) -> None:
    big = float(np.max(np.abs(np.asarray(v, dtype=float))))
    if big > MAX_LENGTH:
        raise DescriptionError(
            f"{what}: {big:g} m is out of range (more than 1e6 m; wrong units?)"
        )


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
            raise DescriptionError(f"{where}: axis must be a unit vector, got {[float(x) for x in j.axis]}")
        for f in ("q_min", "q_max", "qd_max", "tau_max"):
            if math.isnan(getattr(j, f)):
                raise DescriptionError(f"{where}: limit {f} is NaN")
        if j.q_min > j.q_max:
            raise DescriptionError(f"{where}: q_min {j.q_min:g} is greater than q_max {j.q_max:g}")
        if j.q_max == -math.inf:
            raise DescriptionError(f"{where}: q_max -inf leaves no position (q_min {j.q_min:g})")
        if j.q_min == math.inf:
            raise DescriptionError(f"{where}: q_min inf leaves no position (q_max {j.q_max:g})")
        if j.qd_max <= 0 or j.tau_max <= 0:
            raise DescriptionError(f"{where}: qd_max and tau_max must be positive")
        lname = robot.link_names[i]
        check_finite(b.com, f"robot {rname!r}, link {lname!r}: com")
        _check_length(b.com, f"robot {rname!r}, link {lname!r}: com")
        where = f"robot {rname!r}, link {lname!r}"
        if robot.strict or not is_quiet():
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
        _check_friction(robot.friction, n, f"robot {rname!r}: friction", [j.name for j in robot.joints])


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
    # the condition number, not det(Γ), which scales with Γⁿ (Γ = 1e-5 I was called singular and a
    # Γ of condition 4e13 was not): Γ⁻ᵀ maps joint torques to motor torques
    cond = np.linalg.cond(G)
    if not cond < 1e12:
        raise DescriptionError(f"{where}: motor coupling matrix is singular")
    # the dynamics use Γ alone: ratios that are not its diagonal would be shown, saved and swept
    # as the robot's while every number came from Γ
    diag = np.diag(G)
    if not np.allclose(ratio, diag, rtol=1e-12, atol=0.0):
        i = int(np.argmax(~np.isclose(ratio, diag, rtol=1e-12, atol=0.0)))
        raise DescriptionError(
            f"{where}: motor ratio of joint {i + 1} is {ratio[i]:g} but the coupling Γ (θ_m = Γ q) has "
            f"{diag[i]:g} on its diagonal: the dynamics use Γ, so give ratio = diag(Γ)")
    rotor_fields = ("rotor_mass", "rotor_transverse_inertia", "rotor_frames")
    if m.model == "simplified":
        given = [f for f in rotor_fields if getattr(m, f) is not None]
        if given:
            raise DescriptionError(f"{where}: motors: {', '.join(given)} only enter the complete rotor model")
        return
    if m.model != "complete":
        raise DescriptionError(f"{where}: motors: model must be 'simplified' or 'complete', got {m.model!r}")
    for f in rotor_fields:
        if getattr(m, f) is None:
            raise DescriptionError(f"{where}: motors: the complete rotor model needs {f}")
    for f, unit in (("rotor_mass", "kg"), ("rotor_transverse_inertia", "kg·m²")):
        v = _per_joint_values(getattr(m, f), n, f"{where}: motors {f}")
        if np.any(v < 0):
            i = int(np.argmax(v < 0))
            raise DescriptionError(f"{where}: motors {f} of joint {i + 1}: must not be negative, got {v[i]:g} {unit}")
    if np.any(np.asarray(m.rotor_mass) > 1e9):
        raise DescriptionError(f"{where}: motors rotor_mass: more than 1e9 kg (wrong units?)")
    frames = np.asarray(m.rotor_frames, dtype=float)
    if frames.shape != (n, 4, 4):
        raise DescriptionError(f"{where}: motors rotor_frames: expected shape {(n, 4, 4)}, got {frames.shape}")
    for i, T in enumerate(frames):
        what = f"{where}: motors rotor_frames[{i}] (rotor of joint {i + 1})"
        check_transform(T, what)
        _check_length(T[:3, 3], what)


def _check_friction(fr: Any, n: int, where: str, joints: list[str] | None = None) -> None:
    """Friction coefficients finite and ≥ 0, Stribeck velocities > 0; for the LuGre model
    σ0 > 0, σ1 > 0 and symmetric levels F_S ≥ F_C > 0 (every construction checks)."""
    names = joints if joints is not None else [str(i + 1) for i in range(n)]
    for f in ("viscous", "coulomb", "static", "stribeck_velocity", "sigma0", "sigma1"):
        v = _per_joint_values(getattr(fr, f), n, f"{where} {f}", shape=(n, 2) if f == "coulomb" else None)
        if f == "stribeck_velocity":
            if np.any(v <= 0):
                raise DescriptionError(f"{where} {f}: must be positive, got {v.tolist()}")
        elif np.any(v < 0):
            raise DescriptionError(f"{where} {f}: must not be negative, got {v.tolist()}")
    static, coulomb = np.asarray(fr.static), np.asarray(fr.coulomb)
    model = getattr(fr, "model", "static")
    if model == "lugre":
        _check_lugre(fr, names, where)
        return
    low = (static > 0) & (static < coulomb.max(axis=1))
    if np.any(low):
        i = int(np.flatnonzero(low)[0])
        raise DescriptionError(
            f"{where}: joint {i + 1}: the static level F_S {static[i]:g} is below its Coulomb level "
            f"{coulomb[i].max():g} (the Stribeck curve falls from F_S at rest to F_C)")
    for f in ("sigma0", "sigma1"):
        if np.any(np.asarray(getattr(fr, f))):
            raise DescriptionError(
                f"{where} {f}: is a parameter of the LuGre model, but the friction model is "
                f"{model!r} (it would be ignored); use model='lugre'")


def _check_lugre(fr: Any, names: list[str], where: str) -> None:
    """The LuGre parameters of every joint: σ0 > 0, σ1 > 0, F_C+ = F_C− > 0, F_S ≥ F_C."""
    C = np.asarray(fr.coulomb)
    for i, name in enumerate(names):
        at = f"{where} (LuGre), joint {name!r}"
        for f, what in (("sigma0", "bristle stiffness σ0"), ("sigma1", "bristle damping σ1")):
            v = float(np.asarray(getattr(fr, f))[i])
            if not v > 0:
                raise DescriptionError(f"{at}: {f}, the {what}, must be positive, got {v:g}")
        up, down = float(C[i, 0]), float(C[i, 1])
        if up != down:
            raise DescriptionError(
                f"{at}: coulomb: the LuGre model takes one symmetric level F_C per joint, got "
                f"(F_C+, F_C-) = ({up:g}, {down:g})")
        if not up > 0:
            raise DescriptionError(
                f"{at}: coulomb: F_C must be positive (g(q̇) = F_C + (F_S - F_C) e^(-(q̇/v_s)²) "
                f"divides in ż), got {up:g}")
        fs = float(np.asarray(fr.static)[i])
        if fs < up:
            raise DescriptionError(
                f"{at}: static: F_S {fs:g} is below the Coulomb level F_C {up:g} (need F_S >= F_C)")
