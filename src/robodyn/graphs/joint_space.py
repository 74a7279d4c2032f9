"""A model's rigid-body terms and its joint-space extensions, composed into the kernel graphs.

    (M(q) + B) q̈ + c(q, q̇) + g(q) + τ_ext(q̇, z) = τ,     B = Σ B_k,  τ_ext = Σ τ_k
    ż = f_ext(q̇, z)

with ``B_k``, ``τ_k`` and the internal states ``z`` (``n_z`` of them: the LuGre bristles, one
block per stateful term, in the order of the terms) from the extension terms
(:mod:`robodyn.extensions`). Every method that involves the friction torque takes ``z``;
it is required when ``n_z > 0`` and must be left out (``None``) otherwise. ``c``, ``g``
and ``S`` stay the rigid-body ones: a constant inertia contributes to neither, and the
extension torques (friction) are a kernel of their own, so that laws that treat them apart
(time scaling: friction does not scale as 1/k²) can.
"""

from __future__ import annotations

import copy

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError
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

    Attributes
    ----------
    n, n_z : int
        Coordinates and extension states (``n_z = n`` with LuGre friction, else 0).
    """

    def __init__(self, terms: ModelTerms, *, smoothing: float | None = None) -> None:
        self.terms = terms
        self.n = terms.dims.n
        self.smoothing = smoothing
        #: internal states of the extensions (LuGre bristles), ``Σ n_z`` of the terms
        self.n_z = sum(t.n_z for t in terms.extensions)
        if self.n_z != terms.dims.n_z:  # pragma: no cover - a terms bug
            raise ArgumentError(f"{terms.name}: dims.n_z {terms.dims.n_z} but the extensions have {self.n_z} states")
        inertias = [B for B in (t.inertia() for t in terms.extensions) if B is not None]
        self.added_inertia = sum(inertias[1:], inertias[0]) if inertias else None
        self._z: SX | None = None  # the states bound by with_state

    def with_state(self, z: SX) -> "JointSpaceModel":
        """This model with the extension states fixed at ``z`` ``(n_z, 1)``: its methods use
        ``z`` when none is passed (for builders, such as the derivative kernels, that take
        ``(q, q̇, ·)`` only: their derivatives are then at fixed ``z``)."""
        bound = copy.copy(self)
        bound._z = self._state(z)
        return bound

    def _state(self, z: SX | None) -> SX | None:
        """``z`` checked against ``n_z`` (the bound state when ``z`` is ``None``)."""
        z = self._z if z is None else z
        if self.n_z == 0:
            if z is not None and z.numel() != 0:
                raise ArgumentError(f"{self.terms.name}: the model has no extension states, but z was given")
            return None
        if z is None:
            raise ArgumentError(
                f"{self.terms.name}: the model has {self.n_z} extension states (LuGre bristles): z is required")
        if z.shape != (self.n_z, 1):
            raise ArgumentError(f"{self.terms.name}: z must be ({self.n_z}, 1), got {z.shape}")
        return z

    def _split(self, z: SX | None) -> list[SX | None]:
        """``z`` cut into the blocks of the terms, ``None`` for terms without states."""
        blocks, k = [], 0
        for t in self.terms.extensions:
            blocks.append(z[k:k + t.n_z] if t.n_z else None)
            k += t.n_z
        return blocks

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

    def extension_torque(self, qd: SX, z: SX | None = None) -> SX | None:
        """``τ_ext(q̇, z) = Σ τ_k`` ``(n, 1)`` of the extensions (friction), or ``None`` when there is none."""
        total = None
        for term, zk in zip(self.terms.extensions, self._split(self._state(z))):
            t = term.torque(qd, zk, smoothing=self.smoothing)
            if t is not None:
                total = t if total is None else total + t
        return total

    def friction_torque(self, qd: SX, z: SX | None = None) -> SX:
        """``τ_ext(q̇, z)`` ``(n, 1)``, structural zeros when the model has no extension torque."""
        t = self.extension_torque(qd, z)
        return SX(self.n, 1) if t is None else t

    def friction_state_derivative(self, qd: SX, z: SX | None = None) -> SX:
        """``ż = f_ext(q̇, z)`` ``(n_z, 1)`` of the extension states (``(0, 1)`` without states)."""
        z = self._state(z)
        parts = [term.state_derivative(qd, zk, smoothing=self.smoothing)
                 for term, zk in zip(self.terms.extensions, self._split(z)) if term.n_z]
        return ca.vertcat(*parts) if parts else SX(0, 1)

    def inverse_dynamics(self, q: SX, qd: SX, qdd: SX, z: SX | None = None) -> SX:
        """``τ = M q̈ + c + g + B q̈ + τ_ext(q̇, z)`` ``(n, 1)``."""
        tau = self.terms.rigid_torque(q, qd, qdd)
        if self.added_inertia is not None:
            tau = tau + const(self.added_inertia) @ qdd
        fr = self.extension_torque(qd, z)
        return tau if fr is None else tau + fr

    def forward_dynamics(self, q: SX, qd: SX, tau: SX, z: SX | None = None) -> SX:
        """``q̈ = (M + B)⁻¹ (τ − τ_ext(q̇, z) − c − g)`` ``(n, 1)`` by an unrolled LDLᵀ solve."""
        return ldlt_solve(self.mass_matrix(q), self.net_torque(q, qd, tau, z))

    def net_torque(self, q: SX, qd: SX, tau: SX, z: SX | None = None) -> SX:
        """``τ − τ_ext(q̇, z) − c − g`` ``(n, 1)``: what accelerates the bodies and the rotors."""
        fr = self.extension_torque(qd, z)
        tau_eff = tau if fr is None else tau - fr
        return tau_eff - self.terms.rigid_torque(q, qd, None)

    def kinetic_energy(self, q: SX, qd: SX) -> SX:
        """``T = ½ q̇ᵀ (M + B) q̇`` ``(1, 1)``."""
        T = self.terms.kinetic_energy(q, qd)
        if self.added_inertia is not None:
            T = T + 0.5 * ca.dot(qd, const(self.added_inertia) @ qd)
        return T
