"""State equations ``ẋ = f(x) + G(x) u`` of a model as SX graphs, and their Jacobians.

Two state vectors (``n`` coordinates, ``n_u`` inputs, ``n_z`` extension states):

**Velocity form** ``x = (q, q̇, z)``::

    q̇ = q̇
    q̈ = M⁻¹ (−c − g − τ_f)          +  M⁻¹ u        (rigid robots: u = τ, the joint torques)
    ż = h(q̇, z)                                     (friction states, when the model has them)

so ``f = (q̇, −M⁻¹ (c + g + τ_f), h)`` and ``G = (0; M⁻¹; 0)``. M includes the rotor inertia
B_m. For an elastic-joint robot the coordinates are ``(q, θ)`` (n = 2N), ``x = (q, θ, q̇, θ̇)``
and ``G`` maps the N motor torques to the θ̈ rows only: ``G = (0; 0; 0; B_m⁻¹)``.

**Momentum form** ``x̃ = (q, p, z)`` with the generalized momentum ``p = ∂L/∂q̇ = M(q) q̇``.
Lagrange's equations ``d/dt ∂L/∂q̇ − ∂L/∂q = u − τ_f`` with ``L = T − U``, ``T = ½ q̇ᵀ M(q) q̇``
give::

    q̇ = M(q)⁻¹ p
    ṗ = ½ (∂(q̇ᵀ M(q) q̇)/∂q)ᵀ − g(q) − τ_f(q̇) + u        at q̇ = M⁻¹ p

Since ``½ ∂(q̇ᵀ M q̇)/∂q_i = ½ q̇ᵀ (∂M/∂q_i) q̇`` and, with the Christoffel factorization
``c = S q̇``, ``Ṁ = S + Sᵀ``, this is ``ṗ = Ṁ q̇ − c − g − τ_f + u = Sᵀ q̇ − g − τ_f + u``: the
``(Ṁ − S) q̇`` of ``d(M q̇)/dt = Ṁ q̇ + M q̈`` with ``M q̈ = u − c − g − τ_f``. So ``f̃ = (M⁻¹ p,
∂T/∂q|_q̇ − g − τ_f)`` and ``G̃ = (0; I)`` — constant: the input enters the momentum directly.
For an elastic-joint robot ``g`` is ``(g(q), 0)`` plus the transmission torque ``(e, −e)``
(``e = K (q − θ) + D (q̇ − θ̇)``), ``τ_f`` is ``(0, τ_f(θ̇))`` (the robot's friction on the motor
side) and ``G̃ = (0; 0; 0; I_N)``. With LuGre friction ``τ_f = τ_f(q̇, z)`` and the rows
``ż = h(q̇, z)`` follow in both forms.

``∂T/∂q`` is taken by reverse-mode AD of the kinetic-energy graph at a fixed q̇, then
evaluated at ``q̇ = M⁻¹ p`` (one LDLᵀ solve).

The Jacobians ``A = ∂ẋ/∂x``, ``B = ∂ẋ/∂u`` of the velocity form at ``(x, u)`` come, for rigid
robots, from the forward-dynamics derivatives (:func:`robodyn.graphs.derivatives.forward_dynamics_derivatives`,
the implicit function theorem on the inverse dynamics, whose derivatives are the analytic
recursive ones for rigid-body chains): ``A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]``,
``B = [[0], [M⁻¹]]``; for elastic robots and models with extension states by AD of ``f + G u``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError
from robodyn.graphs.derivatives import METHODS, _ldlt_inverse, forward_dynamics_derivatives
from robodyn.graphs.elastic import ElasticTerms
from robodyn.graphs.forward import ldlt_factor, ldlt_solve, ldlt_substitute
from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.rnea_derivatives import rnea_derivatives
from robodyn.graphs.spatial import SX, const

__all__ = [
    "n_z", "state_size", "velocity_state_equations", "momentum_state_equations", "state_jacobians",
    "input_matrix", "elastic_inverse_dynamics_derivatives", "elastic_forward_dynamics_derivatives",
]


def n_z(model: JointSpaceModel) -> int:
    """The number of extension states of a model (0 until extensions with states exist)."""
    return int(getattr(model, "n_z", 0) or 0)


def state_size(model: JointSpaceModel) -> int:
    """``2n + n_z``."""
    return 2 * model.n + n_z(model)


def _elastic(model: JointSpaceModel) -> bool:
    return isinstance(model.terms, ElasticTerms)


def _check_inputs(model: JointSpaceModel) -> None:
    """The builders know two input maps: the identity (rigid robots, n_u = n) and (0; I_N)."""
    dims = model.terms.dims
    if not _elastic(model) and dims.n_u != dims.n:
        raise ValueError(
            f"{model.terms.name}: state equations need the inputs to be the n = {dims.n} generalized "
            f"forces, but the model has n_u = {dims.n_u} inputs"
        )


def _split(model: JointSpaceModel, x: SX) -> tuple[SX, SX, SX | None]:
    n = model.n
    return x[:n], x[n:2 * n], (x[2 * n:] if n_z(model) else None)


def input_matrix(model: JointSpaceModel) -> SX:
    """``B_u`` ``(n, n_u)``: the generalized forces of the coordinates per unit input.

    The identity for rigid robots (the inputs are the joint torques), ``(0; I_N)`` for an
    elastic-joint robot (the motor torques act on θ).
    """
    if _elastic(model):
        N = model.terms.N
        return ca.vertcat(SX(N, N), SX.eye(N))
    return SX.eye(model.n)


def _forward(model: JointSpaceModel, q: SX, qd: SX, u: SX, z: SX | None) -> SX:
    """``q̈`` under the inputs ``u``."""
    if _elastic(model):
        return model.terms.forward_dynamics(q, qd, u, smoothing=model.smoothing)
    if z is not None:  # friction with internal states: the torque depends on z
        return ldlt_solve(model.mass_matrix(q), model.net_torque(q, qd, u, z=z))
    return model.forward_dynamics(q, qd, u)


def _zdot(model: JointSpaceModel, qd: SX, z: SX | None) -> SX | None:
    return None if z is None else model.friction_state_derivative(qd, z)


def _potential_and_dissipative(model: JointSpaceModel, q: SX, qd: SX, z: SX | None) -> SX:
    """The generalized forces other than inertia and input: ``g + τ_f`` (rigid; ``g + (e, −e) +
    (0, τ_f(θ̇))`` for elastic joints, friction on the motor side), ``(n, 1)``."""
    if _elastic(model):
        t = model.terms
        return t.gravity(q) + t.elastic_torque(q, qd) + t.friction_torque(qd, smoothing=model.smoothing)
    g = model.terms.rigid_torque(q, None, None)
    if z is not None:
        return g + model.friction_torque(qd, z=z)
    return g + model.friction_torque(qd)


def velocity_state_equations(model: JointSpaceModel, x: SX) -> tuple[SX, SX]:
    """``(f, G)`` of the velocity form: ``f`` ``(2n + n_z, 1)``, ``G`` ``(2n + n_z, n_u)``."""
    _check_inputs(model)
    q, qd, z = _split(model, x)
    n_u = model.terms.dims.n_u
    zero_u = SX(n_u, 1)
    qdd0 = _forward(model, q, qd, zero_u, z)
    if _elastic(model):
        # θ̈ = B_m⁻¹ (τ + e): affine in τ, the τ-Jacobian is exact and constant
        u = SX.sym("u", n_u)
        Gq = ca.jacobian(_forward(model, q, qd, u, z), u)
    else:
        Gq = ldlt_solve(model.mass_matrix(q), SX.eye(model.n))
    parts_f = [qd, qdd0]
    parts_G = [SX(model.n, n_u), Gq]
    zd = _zdot(model, qd, z)
    if zd is not None:
        parts_f.append(zd)
        parts_G.append(SX(n_z(model), n_u))
    return ca.vertcat(*parts_f), ca.vertcat(*parts_G)


def momentum_state_equations(model: JointSpaceModel, x: SX) -> tuple[SX, SX]:
    """``(f̃, G̃)`` of the momentum form ``x̃ = (q, p, z)`` (see the module docstring)."""
    _check_inputs(model)
    q, p, z = _split(model, x)
    n = model.n
    M = model.mass_matrix(q)
    qd = ldlt_solve(M, p)
    v = SX.sym("v", n)  # q̇ held fixed while differentiating T in q
    dT_dq = ca.substitute(ca.gradient(model.kinetic_energy(q, v), q), v, qd)
    pdot = dT_dq - _potential_and_dissipative(model, q, qd, z)
    parts_f = [qd, pdot]
    parts_G = [SX(n, model.terms.dims.n_u), input_matrix(model)]
    zd = _zdot(model, qd, z)
    if zd is not None:
        parts_f.append(zd)
        parts_G.append(SX(n_z(model), model.terms.dims.n_u))
    return ca.vertcat(*parts_f), ca.vertcat(*parts_G)


def state_jacobians(model: JointSpaceModel, x: SX, u: SX) -> tuple[SX, SX]:
    """``(A, B) = (∂ẋ/∂x, ∂ẋ/∂u)`` of the velocity form at ``(x, u)``: ``(2n + n_z, 2n + n_z)``
    and ``(2n + n_z, n_u)``."""
    _check_inputs(model)
    q, qd, z = _split(model, x)
    n = model.n
    if not _elastic(model) and z is None:
        dq, dqd, M_inv = forward_dynamics_derivatives(model, q, qd, u)
        A = ca.vertcat(ca.horzcat(SX(n, n), SX.eye(n)), ca.horzcat(dq, dqd))
        return A, ca.vertcat(SX(n, n), M_inv)
    parts = [qd, _forward(model, q, qd, u, z)]
    zd = _zdot(model, qd, z)
    if zd is not None:
        parts.append(zd)
    xdot = ca.vertcat(*parts)
    return ca.jacobian(xdot, x), ca.jacobian(xdot, u)


# ---------------------------------------------------------------------------- elastic derivative kernels
def _jac_x(expr: SX, q: SX, qd: SX) -> tuple[SX, SX]:
    J = ca.jacobian(expr, ca.vertcat(q, qd))
    n = q.shape[0]
    return J[:, :n], J[:, n:]


def _elastic_analytic(model: JointSpaceModel, method: str) -> bool:
    """Whether the elastic derivative kernels take the analytic link derivatives (the links are a
    rigid-body chain without the complete rotor model), by ``method`` as in
    :func:`robodyn.graphs.derivatives.inverse_dynamics_derivatives`."""
    links = model.terms.links
    ok = links.rotors is None
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
    if method == "analytic" and not ok:
        raise ArgumentError(f"{model.terms.name}: method='analytic' needs links without the complete rotor model")
    return ok and method != "ad"


def _link_blocks(dq_l: SX, dqd_l: SX) -> tuple[SX, SX]:
    """The links' ``(N, N)`` derivatives placed in the ``(2N, 2N)`` blocks of ``(q, θ)``."""
    N = dq_l.shape[0]
    Z = SX(N, N)
    return ca.blockcat([[dq_l, Z], [Z, Z]]), ca.blockcat([[dqd_l, Z], [Z, Z]])


def elastic_inverse_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, qdd: SX, *,
                                         method: str = "auto") -> tuple[SX, SX, SX]:
    """``(∂τ/∂q, ∂τ/∂q̇, M_2N)`` of the 2N-coordinate inverse dynamics of an elastic-joint robot.

    The links' Newton–Euler rows by the analytic recursive derivatives
    (:mod:`robodyn.graphs.rnea_derivatives`; ``method="ad"``: forward-mode AD of the whole graph),
    the transmission ``(e, −e)`` and the motor-side friction ``(0, τ_f(θ̇))`` by AD (linear and
    diagonal terms).
    """
    t = model.terms
    if not _elastic_analytic(model, method):
        dq, dqd = _jac_x(t.inverse_dynamics(q, qd, qdd, smoothing=model.smoothing), q, qd)
        return dq, dqd, t.mass_matrix(q)
    N = t.N
    dq_l, dqd_l, M_l, _ = rnea_derivatives(t.links.robot, q[:N], qd[:N], qdd[:N])
    dq, dqd = _link_blocks(dq_l, dqd_l)
    rq, rqd = _jac_x(t.elastic_torque(q, qd) + t.friction_torque(qd, smoothing=model.smoothing), q, qd)
    return dq + rq, dqd + rqd, ca.diagcat(M_l, const(np.diag(t.model.motor_inertia)))


def elastic_forward_dynamics_derivatives(model: JointSpaceModel, q: SX, qd: SX, tau: SX, *,
                                         method: str = "auto") -> tuple[SX, SX, SX]:
    """``(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)`` of an elastic-joint robot: ``(2N, 2N)``, ``(2N, 2N)``, ``(2N, N)``.

    Link rows ``q̈ = M⁻¹ (−c − g − e)``: ``−M⁻¹ (∂(c + g)/∂x + ∂e/∂x)`` with the analytic link
    derivatives at ``q̈`` (the implicit function theorem, as for rigid robots); motor rows
    ``θ̈ = B_m⁻¹ (τ + e − τ_f(θ̇))`` and ``∂q̈/∂τ = (0; B_m⁻¹)`` by AD. ``method="ad"``: forward-mode
    AD of the whole forward-dynamics graph.
    """
    t = model.terms
    if not _elastic_analytic(model, method):
        qdd = t.forward_dynamics(q, qd, tau, smoothing=model.smoothing)
        dq, dqd = _jac_x(qdd, q, qd)
        return dq, dqd, ca.jacobian(qdd, tau)
    N = t.N
    a = SX.sym("a", N)  # the link accelerations, substituted after differentiation
    dq_l, dqd_l, M_l, tau_a = rnea_derivatives(t.links.robot, q[:N], qd[:N], a)
    bias = ca.substitute(tau_a, a, SX.zeros(N, 1))  # c + g of the links
    e = t.elastic_torque(q, qd)[:N]
    L, dinv = ldlt_factor(M_l)
    qdd_l = ldlt_substitute(L, dinv, -bias - e)
    dq, dqd = _link_blocks(ca.substitute(dq_l, a, qdd_l), dqd_l)
    eq, eqd = _jac_x(e, q, qd)
    Minv = _ldlt_inverse(L, dinv)
    link_q, link_qd = -(Minv @ (dq[:N, :] + eq)), -(Minv @ (dqd[:N, :] + eqd))
    thdd = t.forward_dynamics(q, qd, tau, smoothing=model.smoothing)[N:]  # affine in τ: cheap
    mq, mqd = _jac_x(thdd, q, qd)
    return (ca.vertcat(link_q, mq), ca.vertcat(link_qd, mqd),
            ca.vertcat(SX(N, tau.shape[0]), ca.jacobian(thdd, tau)))
