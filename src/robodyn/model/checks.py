"""Checks of a whole robot that need its kinematics: joints whose motion moves no mass.

A joint that moves no mass (every body beyond it massless, or a point mass on its axis) makes
``M(q)`` singular: forward dynamics has no answer. The check runs when a :class:`Robot` is
built, before any kernel exists, so it evaluates ``M(q) = Σ_k m_k J_vkᵀ J_vk + J_ωkᵀ I_k J_ωk``
(+ the rotor inertia ``B_m``) in NumPy at a few configurations. It is written here in NumPy and
not taken from the CasADi graphs because the model layer must not build or compile graphs (a
robot is made many times — every ``with_*`` call — and this costs ~0.1 ms).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["mass_matrix_numpy", "singular_mass_joints"]

#: a configuration whose smallest eigenvalue of M is below this fraction of the largest counts
#: as singular
SINGULAR_RATIO = 1e-12


def _motion(jtype: str, axis: np.ndarray, q: float) -> np.ndarray:
    T = np.eye(4)
    if jtype == "P":
        T[:3, 3] = axis * q
        return T
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    T[:3, :3] = np.eye(3) + math.sin(q) * K + (1.0 - math.cos(q)) * (K @ K)
    return T


def mass_matrix_numpy(robot: Any, q: np.ndarray) -> np.ndarray:
    """``M(q)`` (+ ``B_m``) of ``robot`` at one configuration ``q`` ``(n,)``, from Jacobians."""
    n = robot.n
    T = np.eye(4)
    z = np.zeros((n, 3))
    p = np.zeros((n, 3))
    M = np.zeros((n, n))
    Jv = np.zeros((3, n))
    Jw = np.zeros((3, n))
    for k, (j, b) in enumerate(zip(robot.joints, robot.bodies)):
        T = T @ np.asarray(j.placement) @ _motion(j.type, np.asarray(j.axis), float(q[k]))
        R = T[:3, :3]
        z[k], p[k] = R @ np.asarray(j.axis), T[:3, 3]
        c = R @ np.asarray(b.com) + p[k]
        Jv[:] = 0.0
        Jw[:] = 0.0
        for i in range(k + 1):
            if robot.joints[i].type == "R":
                Jv[:, i] = np.cross(z[i], c - p[i])
                Jw[:, i] = z[i]
            else:
                Jv[:, i] = z[i]
        M += b.mass * (Jv.T @ Jv) + Jw.T @ (R @ np.asarray(b.inertia) @ R.T) @ Jw
    if robot.motors is not None:
        M += np.asarray(robot.motors.reflected_inertia)
    return 0.5 * (M + M.T)


def _samples(robot: Any, count: int = 3) -> list[np.ndarray]:
    """``q = 0`` clipped into the limits, then seeded random configurations inside them
    (revolute joints within ±π, prismatic within ±1 m where the limits are wider)."""
    lim = robot.limits
    lo = np.asarray(lim.q_min, dtype=float).copy()
    hi = np.asarray(lim.q_max, dtype=float).copy()
    span = np.array([math.pi if t == "R" else 1.0 for t in robot.joint_types])
    lo, hi = np.maximum(lo, -span), np.minimum(hi, span)
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)  # limits entirely outside the span
    rng = np.random.default_rng(0)
    out = [np.clip(np.zeros(robot.n), lim.q_min, lim.q_max)]
    out += [rng.uniform(lo, hi) for _ in range(count - 1)]
    return out


def singular_mass_joints(robot: Any) -> str | None:
    """A sentence naming the joints that make ``M(q)`` singular everywhere sampled, or ``None``.

    ``M(q)`` is checked at ``q = 0`` (clipped into the limits) and two seeded random
    configurations; only a singularity present at all of them is reported (a mass that crosses
    an axis at one configuration is not).
    """
    found: list[set[int]] = []
    zero_diag: set[int] = set(range(robot.n))
    for q in _samples(robot):
        M = mass_matrix_numpy(robot, q)
        w, V = np.linalg.eigh(M)
        top = max(float(w[-1]), 0.0)
        small = np.flatnonzero(w <= SINGULAR_RATIO * top)
        if small.size == 0:
            return None
        joints: set[int] = set()
        for k in small:
            v = np.abs(V[:, k])
            joints |= set(np.flatnonzero(v >= 0.5 * v.max()).tolist())
        found.append(joints)
        zero_diag &= set(np.flatnonzero(np.diag(M) <= SINGULAR_RATIO * top).tolist())
    if zero_diag:
        names = [repr(robot.joints[i].name) for i in sorted(zero_diag)]
        one = len(names) == 1
        return (f"joint{'' if one else 's'} {', '.join(names)} move{'s' if one else ''} no mass "
                "(every body beyond is massless or lies on the joint axis)")
    joints = sorted(set.intersection(*found) or found[0])
    names = [repr(robot.joints[i].name) for i in joints]
    return f"joints {', '.join(names)} do not move independent masses (their motions move the bodies alike)"
