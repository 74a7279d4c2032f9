"""Spatial-algebra building blocks on CasADi SX, with numeric constants folded in.

Motion vectors are ``(ω, v)`` and force vectors ``(n, f)`` (angular part first), both
expressed in a body frame, ``v`` and ``n`` referred to the frame's origin (Featherstone's
convention). A transform is kept as the pair ``(R, p)``: the pose of a child frame in its
parent frame. Functions here never see a robot; they take arrays and SX expressions.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

SX = ca.SX


def const(a: np.ndarray) -> SX:
    """A numeric array as a dense SX constant (exact zeros stay structural zeros)."""
    a = np.atleast_2d(np.asarray(a, dtype=float)) if np.ndim(a) == 2 else np.asarray(a, float).reshape(-1, 1)
    out = SX(a.shape[0], a.shape[1])
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if a[i, j] != 0.0:
                out[i, j] = float(a[i, j])
    return out


def skew(w: SX) -> SX:
    """The 3x3 cross-product matrix ``[w]×``."""
    m = SX(3, 3)
    m[0, 1] = -w[2]
    m[0, 2] = w[1]
    m[1, 0] = w[2]
    m[1, 2] = -w[0]
    m[2, 0] = -w[1]
    m[2, 1] = w[0]
    return m


def cross(a: SX, b: SX) -> SX:
    """``a × b`` for 3-vectors, written out (keeps the graph small)."""
    return ca.vertcat(
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def axis_rotation(axis: np.ndarray, q: SX) -> SX:
    """Rotation by angle ``q`` about the constant unit ``axis`` (Rodrigues), as SX."""
    x, y, z = (float(v) for v in axis)
    c, s = ca.cos(q), ca.sin(q)
    # fast paths for the frame axes keep generated code minimal
    if (x, y, z) == (0.0, 0.0, 1.0):
        return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
    if (x, y, z) == (0.0, 0.0, -1.0):
        return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))
    if (x, y, z) == (1.0, 0.0, 0.0):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if (x, y, z) == (-1.0, 0.0, 0.0):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))
    if (x, y, z) == (0.0, 1.0, 0.0):
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    if (x, y, z) == (0.0, -1.0, 0.0):
        return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))
    K = const(np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]))
    K2 = const(np.outer(axis, axis) - np.eye(3))
    return SX.eye(3) + s * K + (1 - c) * K2


class Transform:
    """A rigid transform ``(R, p)``: the pose of a child frame in its parent frame."""

    __slots__ = ("R", "p")

    def __init__(self, R: Any, p: Any) -> None:
        self.R = R
        self.p = p

    @staticmethod
    def from_matrix(T: np.ndarray) -> "Transform":
        return Transform(const(T[:3, :3]), const(T[:3, 3]))

    def __matmul__(self, other: "Transform") -> "Transform":
        return Transform(self.R @ other.R, self.p + self.R @ other.p)

    def motion_to_child(self, w: SX, v: SX) -> tuple[SX, SX]:
        """A motion vector of the parent frame, expressed in the child frame."""
        Rt = self.R.T
        return Rt @ w, Rt @ (v + cross(w, self.p))

    def force_to_parent(self, n: SX, f: SX) -> tuple[SX, SX]:
        """A force vector of the child frame, expressed in the parent frame."""
        Rf = self.R @ f
        return self.R @ n + cross(self.p, Rf), Rf

    def matrix6(self) -> SX:
        """The 6x6 motion transform parent → child, ``[[Rᵀ, 0], [−Rᵀ[p]×, Rᵀ]]``."""
        Rt = self.R.T
        return ca.blockcat([[Rt, SX(3, 3)], [-Rt @ skew(self.p), Rt]])


def joint_transform(placement: np.ndarray, joint_type: str, axis: np.ndarray, q: SX) -> Transform:
    """Pose of body frame ``F_i`` in ``F_{i-1}``: ``placement @ motion(axis, q)``."""
    pl = Transform.from_matrix(placement)
    if joint_type == "R":
        return Transform(pl.R @ axis_rotation(axis, q), pl.p)
    return Transform(pl.R, pl.p + pl.R @ (const(axis) * q))


def motion_subspace(joint_type: str, axis: np.ndarray) -> tuple[SX, SX]:
    """The joint's motion subspace ``S`` as ``(angular, linear)`` constant 3-vectors."""
    a = const(axis)
    zero = SX(3, 1)
    return (a, zero) if joint_type == "R" else (zero, a)


def motion_subspace6(joint_type: str, axis: np.ndarray) -> SX:
    """The joint's motion subspace ``S`` as one 6-vector ``(angular; linear)``."""
    return ca.vertcat(*motion_subspace(joint_type, axis))


class SpatialInertia:
    """Spatial inertia of a rigid body from mass, CoM ``c`` and inertia ``Ic`` about the CoM."""

    __slots__ = ("m", "c", "Ic")

    def __init__(self, mass: float, com: np.ndarray, inertia_com: np.ndarray) -> None:
        self.m = float(mass)
        self.c = const(com)
        self.Ic = const(inertia_com)

    def apply(self, w: SX, v: SX) -> tuple[SX, SX]:
        """Momentum ``I (ω, v)`` as ``(n, f)``: ``f = m (v + ω × c)``, ``n = Ic ω + c × f``."""
        f = self.m * (v + cross(w, self.c))
        return self.Ic @ w + cross(self.c, f), f

    def matrix6(self) -> SX:
        """The 6x6 matrix ``[[Ic − m[c]×², m[c]×], [−m[c]×, m 1]]``."""
        cx = skew(self.c)
        return ca.blockcat(
            [[self.Ic - self.m * (cx @ cx), self.m * cx], [-self.m * cx, self.m * SX.eye(3)]]
        )


def cross_motion(w: SX, v: SX, w2: SX, v2: SX) -> tuple[SX, SX]:
    """``(ω, v) ×ₘ (ω₂, v₂) = (ω × ω₂, ω × v₂ + v × ω₂)``."""
    return cross(w, w2), cross(w, v2) + cross(v, w2)


def cross_force(w: SX, v: SX, n: SX, f: SX) -> tuple[SX, SX]:
    """``(ω, v) ×𝒻 (n, f) = (ω × n + v × f, ω × f)``."""
    return cross(w, n) + cross(v, f), cross(w, f)
