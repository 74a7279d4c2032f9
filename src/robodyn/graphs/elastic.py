"""The terms of a robot with elastic joints as SX graphs of its 2N coordinates ``x = (q, θ)``.

Every graph takes the 2N columns ``q2 = (q, θ)``, ``qd2 = (q̇, θ̇)``, ``qdd2 = (q̈, θ̈)`` (and
the N motor torques ``τ``) and returns the 2N-model quantity:

    mass matrix      M_2N = blockdiag(M(q), B_m)
    Coriolis         c_2N = (c(q, q̇), 0)
    gravity          g_2N = (g(q), 0)                     (gravity only)
    elastic torque   e_2N = (e, −e),  e = K (q − θ) + D (q̇ − θ̇)
    friction         f_2N = (0, τ_f(θ̇))                   (the robot's friction, motor side)
    inverse dyn.     M_2N q̈_2N + c_2N + g_2N + e_2N + f_2N  (= (0, τ) along a physical motion)
    forward dyn.     q̈ = M(q)⁻¹ (−c − g − e),  θ̈ = B_m⁻¹ (τ + e − τ_f(θ̇))
    energies         T = ½ q̇ᵀ M q̇ + ½ θ̇ᵀ B_m θ̇,  U = U_g(q) + ½ (q − θ)ᵀ K (q − θ)

and the inverse dynamics along a smooth link trajectory (without damping, the model is flat
in q): from the jet ``(q, q̇, q̈, q⃛, q⁗)`` of N columns,

    τ_r = M(q) q̈ + c(q, q̇) + g(q),   θ = q + K⁻¹ τ_r,   τ = B_m θ̈ + τ_r + τ_f(θ̇),

with ``τ̇_r`` and ``τ̈_r`` exact by forward-mode AD of the Newton–Euler graph along the jet.

The rigid-body parts come from :class:`robodyn.graphs.terms.RigidBodyTerms` of the links.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError
from robodyn.graphs.forward import ldlt_solve
from robodyn.graphs.spatial import SX, const
from robodyn.graphs.terms import Dims, RigidBodyTerms
from robodyn.model.elastic import ElasticJointRobot

__all__ = ["ElasticTerms", "damped_refusal"]


def damped_refusal(model: ElasticJointRobot) -> str:
    """Why ``link_inverse_dynamics`` is refused for a model with transmission damping."""
    return (
        f"link_inverse_dynamics of {model.name!r}: the model has transmission damping "
        f"D = {model.damping.tolist()} (N·m·s/rad or N·s/m); with D ≠ 0 the motor position is "
        "not algebraic in the link trajectory (K (θ − q) + D (θ̇ − q̇) = M q̈ + c + g is an ODE in "
        "θ, whose solution depends on its initial value), so the undamped formula θ = q + K⁻¹ "
        "(M q̈ + c + g) would be wrong; use the model without damping (with_damping(None))"
    )


class ElasticTerms:
    """The terms of an :class:`robodyn.ElasticJointRobot` (numbers folded in).

    Implements :class:`robodyn.graphs.terms.ModelTerms` for the 2N coordinates (``dims =
    Dims(2N, N)``, no kinematics, no extensions) plus the elastic kernels' own graphs.

    Parameters
    ----------
    model : ElasticJointRobot
    """

    kinematics = False
    extensions = ()

    def __init__(self, model: ElasticJointRobot) -> None:
        self.model = model
        self.name = model.name
        self.N = N = model.n_links
        self.dims = Dims(2 * N, N)
        self.fingerprint = model.fingerprint()
        self.links = RigidBodyTerms(model.robot)
        self._K = np.diag(model.stiffness)
        self._B = np.diag(model.motor_inertia)
        self._D = np.diag(model.damping) if model.has_damping else None
        #: the robot's friction terms (StaticFriction), applied to the motor velocities θ̇
        self._friction = tuple(self.links.extensions)
        if any(t.n_z for t in self._friction):  # pragma: no cover - the robot refuses LuGre for now
            raise ArgumentError(f"{model.name}: friction with internal states on elastic joints has no kernels")

    # ------------------------------------------------------------------ helpers
    def _split(self, x: SX | None) -> tuple[SX | None, SX | None]:
        if x is None:
            return None, None
        return x[: self.N], x[self.N:]

    def _e(self, q2: SX, qd2: SX | None) -> SX:
        """``e = K (q − θ) + D (q̇ − θ̇)`` ``(N, 1)``, the torque the transmission puts on the motors."""
        q, th = self._split(q2)
        e = const(self._K) @ (q - th)
        if self._D is not None and qd2 is not None:
            qd, thd = self._split(qd2)
            e = e + const(self._D) @ (qd - thd)
        return e

    def _tau_f(self, thd: SX, smoothing: float | None) -> SX | None:
        """``τ_f(θ̇)`` ``(N, 1)`` of the robot's friction at the motor velocities, or ``None``."""
        total = None
        for term in self._friction:
            t = term.torque(thd, None, smoothing=smoothing)
            if t is not None:
                total = t if total is None else total + t
        return total

    # ------------------------------------------------------------------ the 2N terms
    def mass_matrix(self, q2: SX) -> SX:
        """``blockdiag(M(q), B_m)`` ``(2N, 2N)``."""
        return ca.diagcat(self.links.mass_matrix(q2[: self.N]), const(self._B))

    def coriolis(self, q2: SX, qd2: SX) -> SX:
        """``(c(q, q̇), 0)`` ``(2N, 1)``."""
        c = self.links.rigid_torque(q2[: self.N], qd2[: self.N], None, gravity=False)
        return ca.vertcat(c, SX(self.N, 1))

    def gravity(self, q2: SX) -> SX:
        """``(g(q), 0)`` ``(2N, 1)``."""
        return ca.vertcat(self.links.rigid_torque(q2[: self.N], None, None), SX(self.N, 1))

    def elastic_torque(self, q2: SX, qd2: SX) -> SX:
        """``(e, −e)`` ``(2N, 1)``, ``e = K (q − θ) + D (q̇ − θ̇)``."""
        e = self._e(q2, qd2)
        return ca.vertcat(e, -e)

    def rigid_torque(self, q2: SX, qd2: SX | None, qdd2: SX | None, *, gravity: bool = True) -> SX:
        """``M_2N q̈_2N + c_2N (+ g_2N)`` ``(2N, 1)``, without the elastic torque."""
        q, _ = self._split(q2)
        qd, _ = self._split(qd2)
        qdd, thdd = self._split(qdd2)
        links = self.links.rigid_torque(q, qd, qdd, gravity=gravity)
        motors = SX(self.N, 1) if thdd is None else const(self._B) @ thdd
        return ca.vertcat(links, motors)

    def friction_torque(self, qd2: SX, *, smoothing: float | None = None) -> SX:
        """``(0, τ_f(θ̇))`` ``(2N, 1)``: the robot's friction at the motor velocities (structural
        zeros without friction); ``smoothing`` ε: ``tanh(θ̇/ε)`` for ``sgn``."""
        _, thd = self._split(qd2)
        t = self._tau_f(thd, smoothing)
        return ca.vertcat(SX(self.N, 1), SX(self.N, 1) if t is None else t)

    def inverse_dynamics(self, q2: SX, qd2: SX, qdd2: SX, *, smoothing: float | None = None) -> SX:
        """``M_2N q̈_2N + c_2N + g_2N + e_2N + f_2N`` ``(2N, 1)``: zero on the link rows, τ on the
        motor rows, along a motion of the model."""
        out = self.rigid_torque(q2, qd2, qdd2) + self.elastic_torque(q2, qd2)
        return out + self.friction_torque(qd2, smoothing=smoothing) if self._friction else out

    def forward_dynamics(self, q2: SX, qd2: SX, tau: SX, *, smoothing: float | None = None) -> SX:
        """``(M(q)⁻¹ (−c − g − e), B_m⁻¹ (τ + e − τ_f(θ̇)))`` ``(2N, 1)`` (unrolled LDLᵀ for M(q))."""
        q, _ = self._split(q2)
        qd, thd = self._split(qd2)
        e = self._e(q2, qd2)
        qdd = ldlt_solve(self.links.mass_matrix(q), -self.links.rigid_torque(q, qd, None) - e)
        rhs = tau + e
        tf = self._tau_f(thd, smoothing)
        if tf is not None:
            rhs = rhs - tf
        thdd = rhs / const(np.diag(self._B).reshape(-1, 1))
        return ca.vertcat(qdd, thdd)

    def link_inverse_dynamics(self, q: SX, qd: SX, qdd: SX, qddd: SX, qdddd: SX, *,
                              smoothing: float | None = None) -> tuple[SX, SX, SX, SX]:
        """The motor motion and torques that make the links follow a smooth trajectory.

        Parameters
        ----------
        q, qd, qdd, qddd, qdddd : SX (N, 1)
            The link trajectory's jet at one instant: positions (rad or m) and their first to
            fourth time derivatives.
        smoothing : float or None
            ε of ``tanh(θ̇/ε)`` in the motor-side friction (``None``: the exact ``sgn``).

        Returns
        -------
        theta, thetad, thetadd, tau : SX (N, 1)
            ``θ = q + K⁻¹ τ_r``, ``θ̇ = q̇ + K⁻¹ τ̇_r``, ``θ̈ = q̈ + K⁻¹ τ̈_r`` and
            ``τ = B_m θ̈ + τ_r + τ_f(θ̇)`` with ``τ_r = M(q) q̈ + c(q, q̇) + g(q)`` (Newton–Euler)
            and ``τ_f`` the robot's friction at the motor velocity (no derivative of it is needed:
            the exact ``sgn`` is fine); the time
            derivatives of ``τ_r`` are directional derivatives of its graph along the jet,
            ``τ̇_r = ∂τ_r/∂(q, q̇, q̈) · (q̇, q̈, q⃛)`` and ``τ̈_r = ∂τ̇_r/∂(q, q̇, q̈, q⃛) · (q̇, q̈, q⃛, q⁗)``
            (``casadi.jtimes``, forward mode: exact, no finite differences).

        Raises
        ------
        ArgumentError
            The model has transmission damping (see :func:`damped_refusal`).
        """
        if self.model.has_damping:
            raise ArgumentError(damped_refusal(self.model))
        tau_r = self.links.rigid_torque(q, qd, qdd)
        jet1 = ca.vertcat(q, qd, qdd)
        dtau_r = ca.jtimes(tau_r, jet1, ca.vertcat(qd, qdd, qddd))
        jet2 = ca.vertcat(q, qd, qdd, qddd)
        ddtau_r = ca.jtimes(dtau_r, jet2, ca.vertcat(qd, qdd, qddd, qdddd))
        k = const(self.model.stiffness.reshape(-1, 1))
        b = const(self.model.motor_inertia.reshape(-1, 1))
        theta = q + tau_r / k
        thetad = qd + dtau_r / k
        thetadd = qdd + ddtau_r / k
        tau = b * thetadd + tau_r
        tf = self._tau_f(thetad, smoothing)
        return theta, thetad, thetadd, tau if tf is None else tau + tf

    def coriolis_matrix(self, q2: SX, qd2: SX) -> SX:
        """``blockdiag(S(q, q̇), 0)`` ``(2N, 2N)`` (B_m is constant)."""
        S = self.links.coriolis_matrix(q2[: self.N], qd2[: self.N])
        return ca.diagcat(S, SX(self.N, self.N))

    def kinetic_energy(self, q2: SX, qd2: SX) -> SX:
        """``½ q̇ᵀ M(q) q̇ + ½ θ̇ᵀ B_m θ̇`` ``(1, 1)``."""
        qd, thd = self._split(qd2)
        return self.links.kinetic_energy(q2[: self.N], qd) + 0.5 * ca.dot(thd, const(self._B) @ thd)

    def potential_energy(self, q2: SX) -> SX:
        """``U_g(q) + ½ (q − θ)ᵀ K (q − θ)`` ``(1, 1)``."""
        q, th = self._split(q2)
        d = q - th
        return self.links.potential_energy(q) + 0.5 * ca.dot(d, const(self._K) @ d)

    def __repr__(self) -> str:
        return f"ElasticTerms({self.model!r})"
