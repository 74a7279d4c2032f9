"""Plain-text summary of a robot (used by ``robodyn show`` and ``robodyn tour``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["summary"]


def _num(x: float, unit: str = "") -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    s = f"{x:.4g}"
    return f"{s} {unit}".rstrip() if unit else s


def _list(values: Any) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in values) + "]"


_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _shown(text: str) -> str:
    """``text`` safe for a terminal: characters that are not printable appear escaped.

    Control characters (ESC, BEL, CR, LF, ...), format characters such as the bidi override
    U+202E, separators other than the space, lone surrogates and unassigned code points are
    written as ``\\n``, ``\\x1b``, ``\\u202e``...; printable characters of any script are kept.
    Names come from files: they are data, never terminal commands or table lines.

    Examples
    --------
    >>> print(_shown("arm\\x1b]0;owned\\x07\\nlink"))
    arm\\x1b]0;owned\\x07\\nlink
    >>> _shown("épaule_关节")
    'épaule_关节'
    """
    if text.isprintable():
        return text
    out = []
    for c in text:
        if c.isprintable():
            out.append(c)
        elif c in _ESCAPES:
            out.append(_ESCAPES[c])
        else:
            o = ord(c)
            out.append(f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}")
    return "".join(out)


def summary(robot: Any) -> str:
    """Name, joints with types and limits, link masses, gravity.

    Names (of the robot, its joints and links) are shown with their non-printable characters
    escaped (see :func:`_shown`), so text read from a file cannot drive the terminal.
    """
    lines = [f"{_shown(str(robot.name))}: {robot.n} joint{'s' if robot.n != 1 else ''} ({''.join(robot.joint_types)}), source {_shown(str(robot.source or 'python'))}"]
    g = np.asarray(robot.gravity)
    lines.append(f"  gravity [{', '.join(f'{v:.4g}' for v in g)}] m/s^2, total mass {robot.masses.sum():.4g} kg")
    # columns as wide as the longest name (up to 48 characters, then cut with an ellipsis)
    def cut(name: str, width: int) -> str:
        name = _shown(str(name))
        return name if len(name) <= width else name[: width - 1] + "…"

    jw = min(max([5] + [len(_shown(str(j.name))) for j in robot.joints]), 48)
    lw = min(max([4] + [len(_shown(str(ln))) for ln in robot.link_names]), 48)
    header = (f"  {'#':>2}  {'joint':<{jw}} {'type':<4} {'q_min':>9} {'q_max':>9} {'qd_max':>9} {'tau_max':>9}  "
              f"{'link':<{lw}} {'mass kg':>8}")
    lines.append(header)
    for i, (j, b, ln) in enumerate(zip(robot.joints, robot.bodies, robot.link_names)):
        qmin, qmax = _num(j.q_min), _num(j.q_max)
        lines.append(
            f"  {i + 1:>2}  {cut(j.name, jw):<{jw}} {j.type:<4} {qmin:>9} {qmax:>9} {_num(j.qd_max):>9} "
            f"{_num(j.tau_max):>9}  {cut(ln, lw):<{lw}} {b.mass:>8.4g}"
        )
    lines.append("  units: R joints rad, rad/s, N·m; P joints m, m/s, N")
    if robot.dh is not None:
        lines.append(f"  DH table ({robot.dh_convention}; lengths m, angles rad; the joint variable is θ or d, plus offset):")
        lines.append(f"  {'#':>2}  {'a':>9} {'alpha':>9} {'d':>9} {'theta':>9} {'offset':>9}")
        for i, L in enumerate(robot.dh):
            d = "q" if L.joint == "P" else f"{L.d:.4g}"
            th = "q" if L.joint == "R" else f"{L.theta:.4g}"
            lines.append(f"  {i + 1:>2}  {L.a:>9.4g} {L.alpha:>9.4g} {d:>9} {th:>9} {L.offset:>9.4g}")
    if robot.locked:
        lines.append("  locked joints (held fixed; their bodies merged into the link shown):")
        for lj in robot.locked:
            unit = "m" if lj.type == "P" else "rad"
            into = lj.merged_into if lj.merged_into is not None else "fixed base (no effect on the dynamics)"
            value = f"{lj.value:.4g} {unit}" if lj.type in ("R", "P") else f"neutral ({lj.type})"
            lines.append(f"    {lj.name:<24} at {value:<12} {lj.mass:>8.4g} kg beyond it, merged into {into}")
    if robot.declared_friction is not None and any(d != (0.0, 0.0) for d in robot.declared_friction):
        state = "applied as friction" if robot.friction is not None else (
            "not applied; from_urdf(friction=True) or --friction applies them")
        damping = ", ".join(f"{d:.4g}" for d, _ in robot.declared_friction)
        friction = ", ".join(f"{f:.4g}" for _, f in robot.declared_friction)
        lines.append(f"  URDF <dynamics> per joint ({state}): damping [{damping}], friction [{friction}]")
    if not robot.strict:
        lines.append("  loaded with strict=False: some inertial data describe no real rigid body")
    if robot.motors is not None:
        mo = robot.motors
        lines.append(f"  motors: rotor inertia {_list(mo.inertia)} kg·m², ratios {_list(mo.ratio)}")
        if not np.array_equal(mo.coupling, np.diag(mo.ratio)):
            lines.append("    coupled transmission Γ (θ_m = Γ q): " + "; ".join(_list(row) for row in mo.coupling))
        if mo.model == "complete":
            lines.append("    complete rotor model: rotor i a rigid body on link i-1 (the base for i = 1), "
                         "gyroscopic terms in M and c")
            lines.append(f"    rotor mass {_list(mo.rotor_mass)} kg, transverse inertia "
                         f"{_list(mo.rotor_transverse_inertia)} kg·m²")
            for i, F in enumerate(np.asarray(mo.rotor_frames)):
                on = "base" if i == 0 else robot.link_names[i - 1]
                lines.append(f"    rotor {i + 1} on {on}: at {_list(F[:3, 3])} m, spin axis {_list(F[:3, 2])}")
        else:
            lines.append("    simplified rotor model: only the rotors' spin, B_m = Γᵀ diag(I_m) Γ added to M")
    if robot.friction is not None:
        fr = robot.friction
        C = np.asarray(fr.coulomb)
        coulomb = _list(C[:, 0]) if np.array_equal(C[:, 0], C[:, 1]) else (
            "[" + ", ".join(f"({a:.4g}, {b:.4g})" for a, b in C) + "] (q̇ > 0, q̇ < 0)")
        if getattr(fr, "model", "static") == "lugre":
            lines.append(f"  friction: LuGre (state z, one bristle deflection per joint, rad or m): "
                         f"sigma0 {_list(fr.sigma0)}, sigma1 {_list(fr.sigma1)}, viscous (sigma2) "
                         f"{_list(fr.viscous)}, coulomb {coulomb}, static {_list(fr.static)}, "
                         f"Stribeck velocity {_list(fr.stribeck_velocity)}")
        else:
            lines.append(f"  friction: viscous {_list(fr.viscous)}, coulomb {coulomb}"
                         + (f", static {_list(fr.static)}, Stribeck velocity {_list(fr.stribeck_velocity)}"
                            if np.any(fr.static) else ""))
    return "\n".join(lines)
