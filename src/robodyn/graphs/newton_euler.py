"""Recursive Newton–Euler inverse dynamics (RNEA) as an SX graph."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.graphs.kinematics import joint_transforms
from robodyn.graphs.spatial import SX, SpatialInertia, const, cross_force, cross_motion, motion_subspace

__all__ = ["rnea", "body_velocities"]


def body_velocities(robot: Any, q: SX, qd: SX) -> list[tuple[SX, SX]]:
    """Spatial velocity ``(ω_i, v_i)`` of every body, in its own frame."""
    out = []
    w, v = SX(3, 1), SX(3, 1)
    for i, (T, j) in enumerate(zip(joint_transforms(robot, q), robot.joints)):
        w, v = T.motion_to_child(w, v)
        Sw, Sv = motion_subspace(j.type, j.axis)
        w, v = w + Sw * qd[i], v + Sv * qd[i]
        out.append((w, v))
    return out


def rnea(robot: Any, q: SX, qd: SX | None, qdd: SX | None, *, gravity: np.ndarray | None = None) -> SX:
    """Rigid-body joint forces ``τ = M(q) q̈ + c(q, q̇) + g(q)`` by the RNEA.

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : SX (n, 1)
        Joint positions, velocities, accelerations; ``None`` for zero (the graph then
        omits the terms, e.g. ``rnea(q, None, None)`` is the gravity vector).
    gravity : (3,) array, optional
        Gravity in the base frame (default: the robot's). Pass zeros for ``c`` or ``M q̈``.

    Notes
    -----
    Forward pass: ``v_i = X_i v_{i-1} + S_i q̇_i``, ``a_i = X_i a_{i-1} + S_i q̈_i + v_i ×ₘ S_i q̇_i``
    with ``a_0 = (0, −g)``; ``f_i = I_i a_i + v_i ×𝒻 I_i v_i``. Backward pass:
    ``τ_i = S_iᵀ f_i``, ``f_{i-1} += X_iᵀ f_i`` (Featherstone, Rigid Body Dynamics Algorithms, 2008, §5.3).
    """
    n = robot.n
    g = np.asarray(robot.gravity if gravity is None else gravity, dtype=float)
    Ts = joint_transforms(robot, q)
    w, v = SX(3, 1), SX(3, 1)
    aw, av = SX(3, 1), const(-g)
    forces = []
    for i, (T, j, body) in enumerate(zip(Ts, robot.joints, robot.bodies)):
        Sw, Sv = motion_subspace(j.type, j.axis)
        w, v = T.motion_to_child(w, v)
        aw, av = T.motion_to_child(aw, av)
        if qd is not None:
            w, v = w + Sw * qd[i], v + Sv * qd[i]
            cw, cv = cross_motion(w, v, Sw * qd[i], Sv * qd[i])
            aw, av = aw + cw, av + cv
        if qdd is not None:
            aw, av = aw + Sw * qdd[i], av + Sv * qdd[i]
        I = SpatialInertia(body.mass, body.com, body.inertia)
        n_, f_ = I.apply(aw, av)
        if qd is not None:
            hn, hf = I.apply(w, v)
            bn, bf = cross_force(w, v, hn, hf)
            n_, f_ = n_ + bn, f_ + bf
        forces.append([n_, f_])
    tau = [None] * n
    for i in range(n - 1, -1, -1):
        j = robot.joints[i]
        n_, f_ = forces[i]
        axis = const(j.axis)
        tau[i] = ca.dot(axis, n_) if j.type == "R" else ca.dot(axis, f_)
        if i > 0:
            pn, pf = Ts[i].force_to_parent(n_, f_)
            forces[i - 1][0] = forces[i - 1][0] + pn
            forces[i - 1][1] = forces[i - 1][1] + pf
    return ca.vertcat(*tau)
