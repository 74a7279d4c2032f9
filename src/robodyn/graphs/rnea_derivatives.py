"""Analytic derivatives of the recursive Newton–Euler algorithm, as SX graphs.

Carpentier & Mansard, *Analytical Derivatives of Rigid Body Dynamics Algorithms*, RSS 2018
(the algorithm behind Pinocchio's ``computeRNEADerivatives``), written for robodyn's serial
chains in one common frame for all bodies (Pinocchio's "world" frame; here that of body 1, see
*Frame* below), where every body quantity is a spatial vector or inertia:

* forward pass: body poses, joint axes ``S_j`` ``(ω; v)``, velocities ``v_i = v_{i-1} + S_i q̇_i``,
  accelerations ``a_i = a_{i-1} + S_i q̈_i + ψ̇_i q̇_i`` (``a_0 = (0, −g)``), with
  ``ψ̇_j = v_{j-1} ×ₘ S_j`` (``= Ṡ_j``) and ``ψ̈_j = a_{j-1} ×ₘ S_j + v_{j-1} ×ₘ ψ̇_j``; body
  inertias ``Y_i``, momenta ``h_i = Y_i v_i``, forces ``f_i = Y_i a_i + v_i ×𝒻 h_i``, and the
  inertia rates ``Ẏ_i = v_i ×𝒻 Y_i − Y_i v_i ×ₘ`` (a spatial inertia of zero mass: 9 numbers);
* backward pass: composites over the subtree ``Yᶜ_i = Σ_{l≥i} Y_l``, ``Ẏᶜ_i``, ``Hᶜ_i = Σ h_l``,
  ``Fᶜ_i = Σ f_l``, and ``Bᶜ_i x = Ẏᶜ_i x + x ×𝒻 Hᶜ_i`` (the paper's ``B``: ``Σ_{l≥i} (v_l ×𝒻 Y_l −
  Y_l v_l ×ₘ + (Y_l v_l) ×̄)``, here never formed as a 6×6 matrix);
* then, with ``k = max(i, j)``,

      ∂τ_i/∂q_j  = S_iᵀ (Yᶜ_k ψ̈_j + Bᶜ_k ψ̇_j) + [i < j] S_iᵀ (S_j ×𝒻 Fᶜ_j),
      ∂τ_i/∂q̇_j = S_iᵀ (2 Yᶜ_k ψ̇_j + Bᶜ_k S_j),
      M_ij       = S_iᵀ Yᶜ_k S_j.

  The lower triangle (``i ≥ j``) takes the row vectors ``Yᶜ_i S_i`` and ``Bᶜ_iᵀ S_i`` of body i
  against ``ψ̈_j, ψ̇_j, S_j`` of joint j; the upper one the column vectors of joint j against
  ``S_i``: O(n) spatial work plus O(n²) dot products.

Derivation (why ``B`` appears): moving ``q_j`` moves the bodies ``l ≥ j`` rigidly by the twist
``S_j``, so in the base frame ``∂X/∂q_j = S_j × X + D_j X`` with ``D_j`` the change seen from
body j; the scalar ``τ_i = S_iᵀ Fᶜ_i`` is frame-free, ``D_j S_i = 0`` for ``i ≥ j``,
``D_j v_l = ψ̇_j``, ``D_j a_l = ψ̈_j + ψ̇_j ×ₘ v_l`` and ``D_j Y_l = 0``, which gives
``D_j f_l = Y_l ψ̈_j + B_l ψ̇_j``; for ``i < j`` the rotation term ``S_j ×𝒻 Fᶜ_j`` stays. In q̇:
``∂v_l/∂q̇_j = S_j``, ``∂a_l/∂q̇_j = S_j ×ₘ v_l + 2 ψ̇_j``, so ``∂f_l/∂q̇_j = 2 Y_l ψ̇_j + B_l S_j``.
The same identities hold for prismatic joints (a translation twist ``S_j = (0; a)``).

Frame: the relations are coordinate-free (dot products of spatial vectors, cross products, sums
of inertias), so any one frame serves for all of them; the passes use that of body 1 (``anchor``,
the first joint's child frame) rather than the base: the first joint's rotation drops out of every
pose, the first axis is a constant and only gravity, ``a_0 = (0, −R_1ᵀ g)``, turns with ``q_1``
(on the Panda 4 771 operations instead of 5 907 in base coordinates; body 2 gives 4 513, and
:mod:`robodyn.graphs.derivatives` takes the better of bodies 1 and 2 per robot).

Only rigid-body serial chains of :class:`robodyn.graphs.terms.RigidBodyTerms` (no complete rotor
model) take this path; :mod:`robodyn.graphs.derivatives` chooses.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError
from robodyn.graphs.kinematics import joint_transforms
from robodyn.graphs.spatial import SX, Transform, const, cross, cross_force, cross_motion

__all__ = ["RneaPasses", "rnea_passes", "rnea_derivatives"]

Vec6 = tuple  # (angular 3-SX, linear 3-SX)


def _sym3(K: SX) -> SX:
    """``K + Kᵀ`` with its upper triangle computed once (exactly symmetric, half the additions)."""
    out = SX(3, 3)
    for r in range(3):
        for c in range(r, 3):
            out[r, c] = K[r, c] + K[c, r]
            if c != r:
                out[c, r] = out[r, c]
    return out


def _rotate_sym(R: SX, A: np.ndarray) -> SX:
    """``R A Rᵀ`` for a constant symmetric ``A``, upper triangle computed once."""
    RA = R @ const(A)
    out = SX(3, 3)
    for r in range(3):
        for c in range(r, 3):
            out[r, c] = ca.dot(RA[r, :].T, R[c, :].T)
            if c != r:
                out[c, r] = out[r, c]
    return out


def _outer_sym(a: SX, b: SX) -> SX:
    """``a bᵀ + b aᵀ`` (symmetric)."""
    out = SX(3, 3)
    for r in range(3):
        for c in range(r, 3):
            out[r, c] = a[r] * b[c] + b[r] * a[c]
            if c != r:
                out[c, r] = out[r, c]
    return out


def _dot6(a: Vec6, b: Vec6) -> SX:
    return ca.dot(a[0], b[0]) + ca.dot(a[1], b[1])


def _add6(a: Vec6, b: Vec6) -> Vec6:
    return a[0] + b[0], a[1] + b[1]


def _scale6(a: Vec6, s: Any) -> Vec6:
    return a[0] * s, a[1] * s


class _Inertia:
    """A spatial inertia in the base frame about its origin: ``(m, h = m c, I_o)``; with
    ``m = 0`` the rate ``Ẏ`` of one (``(0, ḣ, İ_o)``)."""

    __slots__ = ("m", "h", "I")

    def __init__(self, m: float, h: SX, I: SX) -> None:
        self.m, self.h, self.I = m, h, I

    def apply(self, x: Vec6) -> Vec6:
        """``Y (ξ; η) = (I_o ξ + h × η; m η − h × ξ)``."""
        xi, eta = x
        n_ = self.I @ xi + cross(self.h, eta)
        f_ = -cross(self.h, xi)
        if self.m != 0.0:
            f_ = self.m * eta + f_
        return n_, f_

    def __add__(self, other: "_Inertia") -> "_Inertia":
        return _Inertia(self.m + other.m, self.h + other.h, self.I + other.I)


class RneaPasses(NamedTuple):
    """The quantities of the forward and backward passes, all in the coordinates of one frame (that
    of body ``anchor``, see the module docstring); lists are indexed by joint."""

    S: list  #: joint axes (ω; v)
    psid: list  #: ψ̇_j = v_{j-1} ×ₘ S_j
    psidd: list  #: ψ̈_j = a_{j-1} ×ₘ S_j + v_{j-1} ×ₘ ψ̇_j
    Yc: list  #: composite inertias
    Ydc: list  #: composite inertia rates
    Hc: list  #: composite momenta
    Fc: list  #: composite forces (Fᶜ_i = Σ_{l≥i} f_l; τ_i = S_iᵀ Fᶜ_i)


def _poses(Ts: list, anchor: int) -> list:
    """Pose of every body frame in the frame of body ``anchor`` (identity there)."""
    n = len(Ts)
    poses: list = [None] * n
    poses[anchor] = Transform(SX.eye(3), SX(3, 1))
    for i in range(anchor + 1, n):
        poses[i] = Ts[i] if i == anchor + 1 else poses[i - 1] @ Ts[i]
    for i in range(anchor - 1, -1, -1):
        T = Ts[i + 1]
        inv = Transform(T.R.T, -(T.R.T @ T.p))
        poses[i] = inv if i == anchor - 1 else poses[i + 1] @ inv
    return poses


def rnea_passes(robot: Any, q: SX, qd: SX, qdd: SX, *, gravity: np.ndarray | None = None,
                anchor: int = 0) -> RneaPasses:
    """The forward and backward passes of the analytic RNEA derivatives (module docstring).

    Parameters
    ----------
    robot : Robot
        A serial chain.
    q, qd, qdd : SX (n, 1)
        Joint positions (rad, m), velocities (rad/s, m/s), accelerations (rad/s², m/s²).
    gravity : (3,) array, optional
        Gravity in the base frame, m/s² (default: the robot's).
    anchor : int
        The body (0-based) in whose frame the passes are written (module docstring, *Frame*);
        every choice gives the same values up to rounding, the default 0 (body 1) the fewest
        operations on the arms measured.
    """
    n = robot.n
    if isinstance(anchor, bool) or not isinstance(anchor, (int, np.integer)) or not 0 <= anchor < n:
        raise ArgumentError(f"{robot.name}: anchor must be a body index in 0..{n - 1}, got {anchor!r}")
    g = np.asarray(robot.gravity if gravity is None else gravity, dtype=float)
    zero = SX(3, 1)
    Ts = joint_transforms(robot, q)
    g_anchor = -const(g)
    for T in Ts[:anchor + 1]:
        g_anchor = T.R.T @ g_anchor
    v: Vec6 = (zero, zero)
    a: Vec6 = (zero, g_anchor)
    S, psid, psidd, Y, Yd, h, f = [], [], [], [], [], [], []
    for i, (pose, j, body) in enumerate(zip(_poses(Ts, anchor), robot.joints, robot.bodies)):
        R, p = pose.R, pose.p
        ax = R @ const(j.axis)
        Si: Vec6 = (ax, cross(p, ax)) if j.type == "R" else (zero, ax)
        pd = cross_motion(v[0], v[1], Si[0], Si[1])
        pdd = _add6(cross_motion(a[0], a[1], Si[0], Si[1]), cross_motion(v[0], v[1], pd[0], pd[1]))
        v = _add6(v, _scale6(Si, qd[i]))
        a = _add6(_add6(a, _scale6(Si, qdd[i])), _scale6(pd, qd[i]))
        # body inertia about the base origin: h = m c_w, I_o = R Ic Rᵀ + m (|c_w|² 1 − c_w c_wᵀ)
        m = float(body.mass)
        cw = p + R @ const(body.com)
        hw = m * cw
        Io = _rotate_sym(R, np.asarray(body.inertia, float))
        if m != 0.0:  # + (h·c_w) 1 − h c_wᵀ, symmetric as h = m c_w
            hc = ca.dot(hw, cw)
            for r in range(3):
                for c in range(r, 3):
                    Io[r, c] = Io[r, c] - hw[r] * cw[c] + (hc if r == c else 0.0)
                    Io[c, r] = Io[r, c]
        Yi = _Inertia(m, hw, Io)
        hi = Yi.apply(v)
        fi = _add6(Yi.apply(a), cross_force(v[0], v[1], hi[0], hi[1]))
        # Ẏ = v ×𝒻 Y − Y v ×ₘ: ḣ = m v_lin + ω × h, İ_o = [ω]I_o − I_o[ω] − ([v][h] + [h][v])
        w, vl = v
        hd = m * vl + cross(w, hw) if m != 0.0 else cross(w, hw)
        K = SX(3, 3)
        for c in range(3):
            K[:, c] = cross(w, Io[:, c])  # [ω] I_o; ([ω] I_o)ᵀ = −I_o [ω]
        Iod = _sym3(K) - _outer_sym(vl, hw) + 2 * ca.dot(vl, hw) * SX.eye(3)
        S.append(Si)
        psid.append(pd)
        psidd.append(pdd)
        Y.append(Yi)
        Yd.append(_Inertia(0.0, hd, Iod))
        h.append(hi)
        f.append(fi)
    Yc, Ydc, Hc, Fc = list(Y), list(Yd), list(h), list(f)
    for i in range(n - 2, -1, -1):
        Yc[i] = Yc[i] + Yc[i + 1]
        Ydc[i] = Ydc[i] + Ydc[i + 1]
        Hc[i] = _add6(Hc[i], Hc[i + 1])
        Fc[i] = _add6(Fc[i], Fc[i + 1])
    return RneaPasses(S, psid, psidd, Yc, Ydc, Hc, Fc)


def rnea_derivatives(robot: Any, q: SX, qd: SX, qdd: SX, *,
                     gravity: np.ndarray | None = None, anchor: int = 0) -> tuple[SX, SX, SX, SX]:
    """``(∂τ/∂q, ∂τ/∂q̇, M(q), τ)`` of the rigid-body inverse dynamics, each ``(n, n)`` (τ ``(n, 1)``).

    Parameters
    ----------
    robot : Robot
        A serial chain (revolute and prismatic joints).
    q, qd, qdd : SX (n, 1)
        Joint positions (rad, m), velocities (rad/s, m/s), accelerations (rad/s², m/s²).
    gravity : (3,) array, optional
        Gravity in the base frame, m/s² (default: the robot's).
    anchor : int
        As for :func:`rnea_passes`.

    Returns
    -------
    dtau_dq, dtau_dqd, M, tau : SX
        N·m/rad (R rows, R columns), N/m, ...; N·m·s/rad, N·s/m, ...; kg·m², kg·m, kg; and the
        torques τ = M q̈ + c + g themselves (N·m, N), all from the same passes.
    """
    n = robot.n
    P = rnea_passes(robot, q, qd, qdd, gravity=gravity, anchor=anchor)
    dq, dqd, M = SX(n, n), SX(n, n), SX(n, n)
    tau = SX(n, 1)
    for i in range(n):
        Si = P.S[i]
        u = P.Yc[i].apply(Si)  # Yᶜ_i S_i
        yd = P.Ydc[i].apply(Si)
        sh = cross_force(Si[0], Si[1], P.Hc[i][0], P.Hc[i][1])
        wT = (yd[0] - sh[0], yd[1] - sh[1])  # Bᶜ_iᵀ S_i = Ẏᶜ_i S_i − S_i ×𝒻 Hᶜ_i
        w = (yd[0] + sh[0], yd[1] + sh[1])  # Bᶜ_i S_i
        tau[i] = _dot6(Si, P.Fc[i])
        # lower triangle and diagonal: rows of body i against joint j ≤ i
        for j in range(i + 1):
            dq[i, j] = _dot6(u, P.psidd[j]) + _dot6(wT, P.psid[j])
            dqd[i, j] = 2 * _dot6(u, P.psid[j]) + _dot6(wT, P.S[j])
            M[i, j] = _dot6(u, P.S[j])
            M[j, i] = M[i, j]
        if i == 0:
            continue
        # upper triangle: the column of joint j = i against the axes of the joints before it
        cq = _add6(_add6(P.Yc[i].apply(P.psidd[i]), P.Ydc[i].apply(P.psid[i])),
                   cross_force(P.psid[i][0], P.psid[i][1], P.Hc[i][0], P.Hc[i][1]))
        cq = _add6(cq, cross_force(Si[0], Si[1], P.Fc[i][0], P.Fc[i][1]))
        cqd = _add6(_scale6(P.Yc[i].apply(P.psid[i]), 2.0), w)
        for k in range(i):
            dq[k, i] = _dot6(P.S[k], cq)
            dqd[k, i] = _dot6(P.S[k], cqd)
    return dq, dqd, M, tau
