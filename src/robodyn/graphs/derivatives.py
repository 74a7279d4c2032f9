"""Derivatives of the inverse and forward dynamics of the joint-space graphs.

Inverse dynamics ``τ = ID(q, q̇, q̈)``: ``∂τ/∂q``, ``∂τ/∂q̇`` and ``∂τ/∂q̈ = M(q) + B``.

* Rigid-body serial chains (:class:`robodyn.graphs.terms.RigidBodyTerms` without the complete
  rotor model), with or without the simplified motors (``B``) and friction: the analytic
  recursive derivatives of :mod:`robodyn.graphs.rnea_derivatives` (Carpentier & Mansard 2018),
  which give ``M`` from the same passes; the friction adds its slope ``∂τ_f/∂q̇`` (diagonal,
  by AD of the friction graph alone), the motors ``B`` to ``M``. On the Panda 4 513 operations
  instead of 8 678 for the reverse-mode AD below (UR5: 2 517 instead of 4 253; the forward
  dynamics derivatives 6 673 instead of 11 023, UR5 3 848 instead of 5 670; measured
  2026-12-16, after CSE).
* Every other model (closed-form terms, the complete rotor model's augmented tree): reverse-mode
  AD of the Newton–Euler graph (motor inertia and friction included), ``M + B`` from the
  composite rigid body graph.

Forward dynamics ``q̈ = FD(q, q̇, τ)`` solves ``ID(q, q̇, q̈) = τ``; by the implicit function
theorem (as Pinocchio's ``computeABADerivatives``)

    ∂q̈/∂q = −(M + B)⁻¹ ∂ID/∂q,   ∂q̈/∂q̇ = −(M + B)⁻¹ ∂ID/∂q̇,   ∂q̈/∂τ = (M + B)⁻¹,

with ``∂ID/∂·`` at ``q̈ = FD(q, q̇, τ)``; one LDLᵀ factorization of ``M + B`` serves all three.
Friction enters through ``∂τ_f/∂q̇``; with the exact ``sgn`` its derivative is taken as 0 (the
jump at ``q̇ = 0`` has no derivative), with ``smoothing = ε`` it is that of ``tanh(q̇/ε)``.
"""

from __future__ import annotations

import threading
from typing import Any

import casadi as ca

from robodyn.errors import ArgumentError
from robodyn.graphs.forward import ldlt_factor, ldlt_substitute
from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.rnea_derivatives import rnea_derivatives
from robodyn.graphs.spatial import SX, const
from robodyn.graphs.terms import RigidBodyTerms

__all__ = ["inverse_dynamics_derivatives", "forward_dynamics_derivatives", "analytic", "METHODS"]

#: ``method=`` of the builders: ``"auto"`` (analytic where it applies, else AD), ``"analytic"``,
#: ``"ad"`` (reverse-mode AD of the Newton–Euler graph, every model)
METHODS = ("auto", "analytic", "ad")


def _state_jacobian(tau: SX, q: SX, qd: SX) -> SX:
    """``[∂τ/∂q, ∂τ/∂q̇]`` ``(n, 2n)`` by reverse-mode AD: one adjoint sweep per output ``τ_i``
    yields its gradient in ``q`` and ``q̇`` at once (on the Panda 25 % fewer operations than
    CasADi's default ``jacobian`` of the Newton–Euler graph, measured 2026-12-16)."""
    return ca.jtimes(tau, ca.vertcat(q, qd), SX.eye(tau.shape[0]), True).T


def analytic(model: JointSpaceModel) -> bool:
    """Whether the derivative kernels of ``model`` take the analytic recursive path (a rigid-body
    serial chain without the complete rotor model); else reverse-mode AD."""
    terms = model.terms
    return isinstance(terms, RigidBodyTerms) and terms.rotors is None


def _use_analytic(model: JointSpaceModel, method: str) -> bool:
    """``method`` resolved for ``model`` (see :data:`METHODS`)."""
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
    if method == "analytic" and not analytic(model):
        kind = "the complete rotor model" if isinstance(model.terms, RigidBodyTerms) else type(model.terms).__name__
        raise ArgumentError(
            f"{model.terms.name}: method='analytic' needs a rigid-body serial chain without the complete rotor "
            f"model, this model has {kind}; use method='ad' or 'auto'")
    return method == "analytic" or (method == "auto" and analytic(model))


def _anchor(robot: Any) -> int:
    """The frame of the analytic passes with the fewer operations after CSE, body 1 or body 2
    (:func:`robodyn.graphs.rnea_derivatives.rnea_passes`; on the Panda body 2: 4 513 instead of
    4 771 operations, on the UR5 body 1: 2 517 instead of 3 072; ties to body 1)."""
    if robot.n < 2:
        return 0
    key = robot.fingerprint()
    if key in _ANCHORS:
        return _ANCHORS[key]
    counts = []
    for anchor in (0, 1):
        syms = [SX.sym(s, robot.n) for s in ("q", "qd", "qdd")]
        out = ca.cse([ca.densify(g) for g in rnea_derivatives(robot, *syms, anchor=anchor)[:3]])
        fn = ca.Function("probe", syms, out)
        counts.append(sum(1 for k in range(fn.n_instructions()) if fn.instruction_id(k) not in _IO))
    with _ANCHORS_LOCK:
        _ANCHORS[key] = int(counts[1] < counts[0])
    return _ANCHORS[key]


_IO = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)
_ANCHORS: dict[str, int] = {}  #: robot fingerprint -> anchor (graph building is deterministic)
_ANCHORS_LOCK = threading.Lock()


def _analytic(model: JointSpaceModel, q: SX, qd: SX, qdd: SX) -> tuple[SX, SX, SX, SX]:
    """``(∂τ/∂q, ∂τ/∂q̇, M + B, τ_rigid)`` by the analytic passes, friction slope and ``B`` added."""
    robot = model.terms.robot
    dq, dqd, M, tau = rnea_derivatives(robot, q, qd, qdd, anchor=_anchor(robot))
    fr = model.extension_torque(qd)
    if fr is not None:
        dqd = dqd + ca.jacobian(fr, qd)
    if model.added_inertia is not None:
        M = M + const(model.added_inertia)
    return dq, dqd, M, tau


def inverse_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, qdd: SX, *,
                                 method: str = "auto") -> tuple[SX, SX, SX]:
    """``(∂τ/∂q, ∂τ/∂q̇, M + B)``, each ``(n, n)``; ``M + B`` symmetric.

    Parameters
    ----------
    model : JointSpaceModel
        With its extension states bound (:meth:`JointSpaceModel.with_state`) when it has any.
    q, qd, qdd : SX (n, 1)
        Joint positions (rad, m), velocities (rad/s, m/s), accelerations (rad/s², m/s²).
    method : {"auto", "analytic", "ad"}
        ``"auto"``: the analytic derivatives where they apply (:func:`analytic`), else AD.
    """
    if _use_analytic(model, method):
        return _analytic(model, q, qd, qdd)[:3]
    n = model.n
    J = _state_jacobian(model.inverse_dynamics(q, qd, qdd), q, qd)
    return J[:, :n], J[:, n:], model.mass_matrix(q)


def _ldlt_inverse(L: list, dinv: list) -> SX:
    """``M⁻¹`` ``(n, n)`` from the factors of :func:`~robodyn.graphs.forward.ldlt_factor`, symmetric by construction: column c solved for rows
    ``i ≥ c`` only (back substitution from the last row needs no others), then mirrored."""
    n = len(dinv)
    Minv = SX(n, n)
    for c in range(n):
        y = [SX(1, 1)] * n
        y[c] = SX(1)
        for i in range(c + 1, n):
            s = SX(1, 1)
            for k in range(c, i):
                s = s - L[i][k] * y[k]
            y[i] = s
        x = [SX(1, 1)] * n
        for i in range(n - 1, c - 1, -1):
            s = y[i] * dinv[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s
        for i in range(c, n):
            Minv[i, c] = x[i]
            Minv[c, i] = x[i]
    return Minv


def forward_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, tau: SX, *,
                                 method: str = "auto") -> tuple[SX, SX, SX]:
    """``(∂q̈/∂q, ∂q̈/∂q̇, (M + B)⁻¹)``, each ``(n, n)``.

    Parameters
    ----------
    model : JointSpaceModel
        With its extension states bound (:meth:`JointSpaceModel.with_state`) when it has any.
    q, qd, tau : SX (n, 1)
        Joint positions (rad, m), velocities (rad/s, m/s), torques (N·m, N).
    method : {"auto", "analytic", "ad"}
        As for :func:`inverse_dynamics_derivatives`.

    Notes
    -----
    On the analytic path one set of passes gives ``M``, the bias ``c + g`` (the passes at
    ``q̈ = 0``) and, at ``q̈ = FD(q, q̇, τ)``, ``∂ID/∂(q, q̇)``. One LDLᵀ factorization gives
    ``q̈`` (a solve) and ``(M + B)⁻¹`` (symmetric, half of it solved); ``∂q̈/∂(q, q̇) = −(M + B)⁻¹
    ∂ID/∂(q, q̇)`` is then a matrix product: as many operations as ``2n`` more solves, but no
    divisions and independent sums instead of substitution chains (on the Panda 6 980 → 6 898
    operations, 145 → 62 divisions: CasADi turns some ``x · (1/d)`` back into ``x / d``).
    """
    n = model.n
    a = SX.sym("a", n)  # the acceleration, substituted by q̈ = FD(q, q̇, τ) after differentiation
    if _use_analytic(model, method):
        dq, dqd, M, tau_a = _analytic(model, q, qd, a)
        bias = ca.substitute(tau_a, a, SX.zeros(n, 1))  # c + g: the passes at q̈ = 0
        fr = model.extension_torque(qd)
        L, dinv = ldlt_factor(M)
        qdd = ldlt_substitute(L, dinv, (tau if fr is None else tau - fr) - bias)
        J = ca.substitute(ca.horzcat(dq, dqd), a, qdd)
    else:
        M = model.mass_matrix(q)
        L, dinv = ldlt_factor(M)
        qdd = ldlt_substitute(L, dinv, model.net_torque(q, qd, tau))
        J = ca.substitute(_state_jacobian(model.inverse_dynamics(q, qd, a), q, qd), a, qdd)
    Minv = _ldlt_inverse(L, dinv)
    X = -(Minv @ J)
    return X[:, :n], X[:, n:], Minv
