"""Derivatives of the inverse and forward dynamics, by CasADi AD of the joint-space graphs.

Inverse dynamics ``τ = ID(q, q̇, q̈)``: ``∂τ/∂q`` and ``∂τ/∂q̇`` by reverse/forward AD of the
Newton–Euler graph (motor inertia and friction included), ``∂τ/∂q̈ = M(q) + B`` from the
composite rigid body graph.

Forward dynamics ``q̈ = FD(q, q̇, τ)`` solves ``ID(q, q̇, q̈) = τ``; by the implicit function
theorem (as Pinocchio's ``computeABADerivatives``)

    ∂q̈/∂q = −(M + B)⁻¹ ∂ID/∂q,   ∂q̈/∂q̇ = −(M + B)⁻¹ ∂ID/∂q̇,   ∂q̈/∂τ = (M + B)⁻¹,

with ``∂ID/∂·`` at ``q̈ = FD(q, q̇, τ)``; one LDLᵀ factorization of ``M + B`` serves all three.
Friction enters through ``∂τ_f/∂q̇``; with the exact ``sgn`` its derivative is taken as 0 (the
jump at ``q̇ = 0`` has no derivative), with ``smoothing = ε`` it is that of ``tanh(q̇/ε)``.
"""

from __future__ import annotations

import casadi as ca

from robodyn.graphs.forward import ldlt_solve
from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.spatial import SX

__all__ = ["inverse_dynamics_derivatives", "forward_dynamics_derivatives"]


def inverse_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, qdd: SX) -> tuple[SX, SX, SX]:
    """``(∂τ/∂q, ∂τ/∂q̇, M + B)``, each ``(n, n)``."""
    tau = model.inverse_dynamics(q, qd, qdd)
    return ca.jacobian(tau, q), ca.jacobian(tau, qd), model.mass_matrix(q)


def forward_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, tau: SX) -> tuple[SX, SX, SX]:
    """``(∂q̈/∂q, ∂q̈/∂q̇, (M + B)⁻¹)``, each ``(n, n)``."""
    n = model.n
    M = model.mass_matrix(q)
    qdd = ldlt_solve(M, model.net_torque(q, qd, tau))
    a = SX.sym("a", n)  # the acceleration, substituted by q̈ = FD(q, q̇, τ) after differentiation
    tau_a = model.inverse_dynamics(q, qd, a)
    dq, dqd = ca.substitute([ca.jacobian(tau_a, q), ca.jacobian(tau_a, qd)], [a], [qdd])
    X = ldlt_solve(M, ca.horzcat(-dq, -dqd, SX.eye(n)))
    return X[:, :n], X[:, n:2 * n], X[:, 2 * n:]
