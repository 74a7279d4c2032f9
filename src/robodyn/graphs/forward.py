"""Forward dynamics by the articulated-body algorithm (ABA) as an SX graph."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.graphs.kinematics import joint_transforms
from robodyn.graphs.spatial import SX, SpatialInertia, const, cross_force, cross_motion, motion_subspace6

__all__ = ["aba", "ldlt_solve"]


def aba(robot: Any, q: SX, qd: SX, tau: SX, *, armature: np.ndarray | None = None) -> SX:
    """Joint accelerations ``q̈ = M⁻¹ (τ − c − g)`` by the ABA, O(n).

    Parameters
    ----------
    armature : (n,) array, optional
        Diagonal joint-space inertia added to ``M`` (reflected rotor inertia of uncoupled motors).

    Notes
    -----
    Featherstone 2008, Table 7.1: velocity pass, articulated inertias ``I^A`` and bias forces
    ``p^A`` from the tip (``U = I^A S``, ``D = Sᵀ U``, ``u = τ − Sᵀ p^A``), then accelerations
    from the base with ``a_0 = (0, −g)``.
    """
    n = robot.n
    Ts = joint_transforms(robot, q)
    X6 = [T.matrix6() for T in Ts]
    S = [motion_subspace6(j.type, j.axis) for j in robot.joints]
    IA, pA, cb = [], [], []
    w, v = SX(3, 1), SX(3, 1)
    for i, (T, body) in enumerate(zip(Ts, robot.bodies)):
        w, v = T.motion_to_child(w, v)
        sw, sv = S[i][:3] * qd[i], S[i][3:] * qd[i]
        w, v = w + sw, v + sv
        cw, cv = cross_motion(w, v, sw, sv)
        cb.append(ca.vertcat(cw, cv))
        I = SpatialInertia(body.mass, body.com, body.inertia)
        hn, hf = I.apply(w, v)
        bn, bf = cross_force(w, v, hn, hf)
        IA.append(I.matrix6())
        pA.append(ca.vertcat(bn, bf))
    U, D, u = [None] * n, [None] * n, [None] * n
    for i in range(n - 1, -1, -1):
        U[i] = IA[i] @ S[i]
        D[i] = (S[i].T @ U[i])[0, 0]
        if armature is not None and armature[i] != 0.0:
            D[i] = D[i] + float(armature[i])
        u[i] = tau[i] - (S[i].T @ pA[i])[0, 0]
        if i > 0:
            Ia = IA[i] - (U[i] @ U[i].T) / D[i]
            pa = pA[i] + Ia @ cb[i] + U[i] * (u[i] / D[i])
            IA[i - 1] = IA[i - 1] + X6[i].T @ Ia @ X6[i]
            pA[i - 1] = pA[i - 1] + X6[i].T @ pa
    a = ca.vertcat(SX(3, 1), const(-np.asarray(robot.gravity, float)))
    qdd = [None] * n
    for i in range(n):
        a = X6[i] @ a + cb[i]
        qdd[i] = (u[i] - (U[i].T @ a)[0, 0]) / D[i]
        a = a + S[i] * qdd[i]
    return ca.vertcat(*qdd)


def ldlt_factor(M: SX) -> tuple[list, list]:
    """``M = L D Lᵀ`` unrolled for a symmetric positive definite ``M`` (no pivoting; structural
    zeros of ``M`` kept out of the graph): the strictly lower ``L`` as rows of SX scalars
    (``L[i][j]``, ``j < i``) and ``1/D``.

    One division per pivot: ``L[i][j] = u_ij · (1/D_j)`` with ``u_ij = L[i][j] D_j`` kept for the
    inner products (``L[i][k] D_k L[j][k] = L[i][k] u_jk``). Against a division per entry and a
    product ``L L D`` per term, this takes the n(n-1)/2 divisions of ``L`` off the critical path
    (a division's latency is several multiply-adds') and one multiply off each inner term; the
    result differs from the divided one in the last bits only.
    """
    n = M.shape[0]
    L = [[SX(1, 1)] * n for _ in range(n)]
    U = [[SX(1, 1)] * n for _ in range(n)]
    dinv = [SX(1, 1)] * n
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d = d - L[j][k] * U[j][k]
        dinv[j] = 1 / d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s = s - L[i][k] * U[j][k]
            U[i][j] = s
            L[i][j] = s * dinv[j]
    return L, dinv


def ldlt_substitute(L: list, dinv: list, b: SX) -> SX:
    """``M⁻¹ b`` from the factors of :func:`ldlt_factor` by forward and back substitution;
    ``b`` is ``(n, 1)`` or ``(n, k)``."""
    n = len(dinv)
    columns = []
    for c in range(b.shape[1]):
        y = [SX(1, 1)] * n
        for i in range(n):
            s = b[i, c]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s
        x = [SX(1, 1)] * n
        for i in range(n - 1, -1, -1):
            s = y[i] * dinv[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s
        columns.append(ca.vertcat(*x))
    return ca.horzcat(*columns)


def ldlt_solve(M: SX, b: SX) -> SX:
    """``M⁻¹ b`` for a symmetric positive definite ``M`` by an unrolled LDLᵀ factorization.

    ``b`` is ``(n, 1)`` or ``(n, k)``: the factorization is built once for all ``k`` columns
    (``ldlt_solve(M, I)`` is ``M⁻¹``). No pivoting is needed (M is SPD). Structural zeros of
    ``M`` (e.g. a block-diagonal mass matrix) are kept out of the graph.
    """
    L, dinv = ldlt_factor(M)
    return ldlt_substitute(L, dinv, b)
