"""A model's rigid-body terms and its joint-space extensions, composed into the kernel graphs.

    (M(q) + B) q̈ + c(q, q̇) + g(q) + τ_ext(q̇) = τ,     B = Σ B_k,  τ_ext = Σ τ_k

with ``B_k`` and ``τ_k`` from the extension terms (:mod:`robodyn.extensions`). ``c``, ``g``
and ``S`` stay the rigid-body ones: a constant inertia contributes to neither, and the
extension torques (friction) are a kernel of their own, so that laws that treat them apart
(time scaling: friction does not scale as 1/k²) can.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from robodyn.errors import RobodynError
from robodyn.graphs.forward import ldlt_solve
from robodyn.graphs.spatial import SX, const
from robodyn.graphs.terms import ModelTerms

__all__ = ["JointSpaceModel"]


class JointSpaceModel:
    """The joint-space model of a model's terms, as SX graphs.

    Parameters
    ----------
    terms : ModelTerms
        Rigid-body terms and extensions (:class:`robodyn.graphs.terms.RigidBodyTerms`, or the
        closed form's).
    smoothing : float or None
        ``None``: non-smooth extension terms take the exact ``sgn(q̇)``; ε > 0 (rad/s or m/s):
        ``tanh(q̇/ε)``.
    """

    def __init__(self, terms: ModelTerms, *, smoothing: float | None = None) -> None:
        self.terms = terms
        self.n = terms.dims.n
        self.smoothing = smoothing
        if any(t.n_z for t in terms.extensions):  # pragma: no cover - no such term exists yet
            raise RobodynError(f"{terms.name}: extension terms with internal states have no kernels yet")
        inertias = [B for B in (t.inertia() for t in terms.extensions) if B is not None]
        self.added_inertia = sum(inertias[1:], inertias[0]) if inertias else None

    def transmission(self) -> np.ndarray:
        """``Γ`` ``(n, n)`` of the motors (``θ_m = Γ q``), the identity without motors (direct drive)."""
        maps = [t.input_map() for t in self.terms.extensions if t.input_map() is not None]
        return np.asarray(maps[0]).T if maps else np.eye(self.n)

    def motor_side(self, X: SX, *, matrix: bool) -> SX:
        """Link-side ``X`` in motor coordinates: ``Γ⁻ᵀ X Γ⁻¹`` for a matrix, ``Γ⁻ᵀ X`` for torques."""
        G = self.transmission()
        if np.array_equal(G, np.eye(self.n)):
            return X
        Ginv_T = const(np.linalg.inv(G).T)
        return Ginv_T @ X @ Ginv_T.T if matrix else Ginv_T @ X

    def mass_matrix(self, q: SX) -> SX:
        """``M(q) + B`` ``(n, n)``."""
        M = self.terms.mass_matrix(q)
        return M if self.added_inertia is None else M + const(self.added_inertia)

    def extension_torque(self, qd: SX) -> SX | None:
        """``τ_ext(q̇) = Σ τ_k`` ``(n, 1)`` of the extensions (friction), or ``None`` when there is none."""
        total = None
        for term in self.terms.extensions:
            t = term.torque(qd, None, smoothing=self.smoothing)
            if t is not None:
                total = t if total is None else total + t
        return total

    def friction_torque(self, qd: SX) -> SX:
        """``τ_ext(q̇)`` ``(n, 1)``, structural zeros when the model has no extension torque."""
        t = self.extension_torque(qd)
        return SX(self.n, 1) if t is None else t

    def inverse_dynamics(self, q: SX, qd: SX, qdd: SX) -> SX:
        """``τ = M q̈ + c + g + B q̈ + τ_ext(q̇)`` ``(n, 1)``."""
        tau = self.terms.rigid_torque(q, qd, qdd)
        if self.added_inertia is not None:
            tau = tau + const(self.added_inertia) @ qdd
        fr = self.extension_torque(qd)
        return tau if fr is None else tau + fr

    def forward_dynamics(self, q: SX, qd: SX, tau: SX) -> SX:
        """``q̈ = (M + B)⁻¹ (τ − τ_ext − c − g)`` ``(n, 1)`` by an unrolled LDLᵀ solve."""
        return ldlt_solve(self.mass_matrix(q), self.net_torque(q, qd, tau))

    def net_torque(self, q: SX, qd: SX, tau: SX) -> SX:
        """``τ − τ_ext(q̇) − c − g`` ``(n, 1)``: what accelerates the bodies and the rotors."""
        fr = self.extension_torque(qd)
        tau_eff = tau if fr is None else tau - fr
        return tau_eff - self.terms.rigid_torque(q, qd, None)

    def kinetic_energy(self, q: SX, qd: SX) -> SX:
        """``T = ½ q̇ᵀ (M + B) q̇`` ``(1, 1)``."""
        T = self.terms.kinetic_energy(q, qd)
        if self.added_inertia is not None:
            T = T + 0.5 * ca.dot(qd, const(self.added_inertia) @ qd)
        return T
