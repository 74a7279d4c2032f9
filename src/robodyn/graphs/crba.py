"""Joint-space mass matrix by the composite-rigid-body algorithm (CRBA) as an SX graph."""

from __future__ import annotations

from typing import Any


from robodyn.graphs.kinematics import joint_transforms
from robodyn.graphs.spatial import SX, SpatialInertia, motion_subspace6

__all__ = ["crba"]


def crba(robot: Any, q: SX) -> SX:
    """Rigid-body mass matrix ``M(q)`` ``(n, n)``, symmetric by construction.

    Notes
    -----
    Composite inertias ``I^c_{i-1} += X_iᵀ I^c_i X_i`` from the tip; then
    ``M_ii = S_iᵀ I^c_i S_i`` and ``M_ij = S_jᵀ (X…ᵀ I^c_i S_i)`` up the chain
    (Featherstone 2008, §6.2).
    """
    n = robot.n
    Xs = [T.matrix6() for T in joint_transforms(robot, q)]
    Ic = [SpatialInertia(b.mass, b.com, b.inertia).matrix6() for b in robot.bodies]
    S = [motion_subspace6(j.type, j.axis) for j in robot.joints]
    M = SX(n, n)
    for i in range(n - 1, -1, -1):
        if i > 0:
            Ic[i - 1] = Ic[i - 1] + Xs[i].T @ Ic[i] @ Xs[i]
        F = Ic[i] @ S[i]
        M[i, i] = (S[i].T @ F)[0, 0]
        k = i
        while k > 0:
            F = Xs[k].T @ F
            k -= 1
            M[i, k] = (F.T @ S[k])[0, 0]
            M[k, i] = M[i, k]
    return M
