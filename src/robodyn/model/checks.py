"""Checks of a whole robot that need its kinematics: joints whose motion moves no mass.

A joint that moves no mass (every body beyond it massless, or a point mass on its axis) makes
``M(q)`` singular: forward dynamics has no answer. The check runs when a :class:`Robot` is
built, before any kernel exists, so it evaluates ``M(q)`` (+ the rotor inertia ``B_m``) by the
composite rigid-body algorithm in NumPy at a few configurations. It is written here in NumPy
and not taken from the CasADi graphs because the model layer must not build or compile graphs
(a robot is made many times — every ``with_*`` call — and this costs well under a millisecond
for arms).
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


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def mass_matrix_numpy(robot: Any, q: np.ndarray, *, full: bool = True) -> np.ndarray:
    """``M(q)`` (+ ``B_m``) of ``robot`` at one configuration ``q`` ``(n,)`` by the composite
    rigid-body algorithm (spatial vectors angular first), ``(n, n)``; ``full=False`` gives its
    diagonal only, ``(n,)``, in O(n) time and memory — the check of large robots."""
    n = robot.n
    Xs, Ic, S = [], [], []
    for k, (j, b) in enumerate(zip(robot.joints, robot.bodies)):
        T = np.asarray(j.placement) @ _motion(j.type, np.asarray(j.axis), float(q[k]))
        Rt, p = T[:3, :3].T, T[:3, 3]
        X = np.zeros((6, 6))  # parent motion coordinates -> body k
        X[:3, :3] = X[3:, 3:] = Rt
        X[3:, :3] = -Rt @ _skew(p)
        Xs.append(X)
        C = _skew(np.asarray(b.com))
        I6 = np.zeros((6, 6))
        I6[:3, :3] = np.asarray(b.inertia) + b.mass * (C @ C.T)
        I6[:3, 3:] = b.mass * C
        I6[3:, :3] = b.mass * C.T
        I6[3:, 3:] = b.mass * np.eye(3)
        Ic.append(I6)
        s6 = np.zeros(6)
        s6[:3 if j.type == "R" else 6][-3:] = np.asarray(j.axis)
        S.append(s6)
    M = np.zeros((n, n)) if full else np.zeros(n)
    for i in range(n - 1, -1, -1):
        if i > 0:
            Ic[i - 1] = Ic[i - 1] + Xs[i].T @ Ic[i] @ Xs[i]
        F = Ic[i] @ S[i]
        if not full:
            M[i] = S[i] @ F
            continue
        M[i, i] = S[i] @ F
        for k in range(i, 0, -1):
            F = Xs[k].T @ F
            M[i, k - 1] = M[k - 1, i] = F @ S[k - 1]
    if robot.motors is not None:
        B = np.asarray(robot.motors.reflected_inertia)
        M += B if full else np.diag(B)
    return M


#: above this many joints only the diagonal of M is checked (O(n) instead of O(n³))
FULL_CHECK_MAX_JOINTS = 40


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
    full = robot.n <= FULL_CHECK_MAX_JOINTS
    for q in _samples(robot):
        M = mass_matrix_numpy(robot, q, full=full)
        if not full:
            d = M
            zero_diag &= set(np.flatnonzero(d <= SINGULAR_RATIO * max(float(d.max()), 0.0)).tolist())
            found.append(set(zero_diag))
            continue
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
    if not full and not zero_diag:
        return None
    if zero_diag:
        names = [repr(robot.joints[i].name) for i in sorted(zero_diag)]
        one = len(names) == 1
        return (f"joint{'' if one else 's'} {', '.join(names)} move{'s' if one else ''} no mass "
                "(every body beyond is massless or lies on the joint axis)")
    joints = sorted(set.intersection(*found) or found[0])
    names = [repr(robot.joints[i].name) for i in joints]
    return f"joints {', '.join(names)} do not move independent masses (their motions move the bodies alike)"
