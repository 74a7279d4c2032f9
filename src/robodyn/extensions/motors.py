"""Motors as a joint-space term: the rotor inertia reflected through the transmissions.

With rotor positions ``θ_m = Γ q`` (``Γ = diag(n_r)`` for uncoupled gears) and only the
spinning rotor velocity kept in the kinetic energy, the rotors add

    T_m = ½ θ̇_mᵀ diag(I_m) θ̇_m = ½ q̇ᵀ B_m q̇,    B_m = Γᵀ diag(I_m) Γ,

a constant inertia: ``B_m`` adds to ``M(q)`` and contributes nothing to ``c(q, q̇)`` or ``S``.
Motor torques ``τ_m`` (before the gears) reach the joints as ``τ = Γᵀ τ_m`` (virtual work:
``τ_mᵀ θ̇_m = (Γᵀ τ_m)ᵀ q̇``).

The complete rotor model (``with_motors(..., model="complete")``: each rotor a rigid body on
the preceding link, its carrier's angular velocity included) is not a constant inertia; its
rotors are bodies of the rigid-body terms (:mod:`robodyn.graphs.rotors`), and this term then
contributes only the input map ``Γᵀ``.

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties, extensions, uses*,
Sapienza University of Rome (the "Resulting dynamic model" slide).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robodyn.errors import ArgumentError
from robodyn.extensions.base import JointSpaceTerm

__all__ = ["RotorInertia"]


class RotorInertia(JointSpaceTerm):
    """Rotor inertias ``I_m`` (kg·m², ``(n,)``) behind a transmission ``Γ`` (``θ_m = Γ q``, ``(n, n)``).

    Parameters
    ----------
    inertia : array_like (n,)
        Rotor inertias I_m, kg·m² (≥ 0).
    coupling : array_like (n, n)
        Transmission matrix Γ (``diag(n_r)`` for uncoupled gears), dimensionless (rad/rad) for
        revolute joints, rad/m for prismatic ones.
    in_bodies : bool
        ``True`` for the complete rotor model: the rotors are rigid bodies of the model's
        rigid-body terms (:mod:`robodyn.graphs.rotors`), so this term adds no inertia
        (:meth:`inertia` is ``None``: no double counting) and keeps only the input map ``Γᵀ``.
    """

    def __init__(self, inertia: Any, coupling: Any, *, in_bodies: bool = False) -> None:
        self.rotor_inertia = np.array(inertia, dtype=float)
        self.coupling = np.array(coupling, dtype=float)
        self.n = self.coupling.shape[0] if self.coupling.ndim == 2 else 0
        if self.coupling.shape != (self.n, self.n) or self.n == 0:
            raise ArgumentError(f"RotorInertia: coupling must be a square (n, n) matrix, got shape {self.coupling.shape}")
        if self.rotor_inertia.shape != (self.n,):
            raise ArgumentError(f"RotorInertia: inertia must have shape ({self.n},), one rotor per row of the "
                                f"coupling, got {self.rotor_inertia.shape}")
        self.in_bodies = bool(in_bodies)
        self.rotor_inertia.flags.writeable = False
        self.coupling.flags.writeable = False

    @classmethod
    def from_motors(cls, motors: Any) -> "RotorInertia":
        """The term of a :class:`robodyn.Motors` record (its ``inertia``, ``coupling`` and
        ``model``: ``"complete"`` puts the rotors in the rigid bodies)."""
        return cls(motors.inertia, motors.coupling, in_bodies=getattr(motors, "model", "simplified") == "complete")

    def inertia(self) -> np.ndarray | None:
        """``B_m = Γᵀ diag(I_m) Γ`` ``(n, n)``, symmetric positive semi-definite; ``None`` when the
        rotors are rigid bodies of the model (complete rotor model)."""
        if self.in_bodies:
            return None
        G = self.coupling
        return G.T @ (self.rotor_inertia[:, None] * G)

    def input_map(self) -> np.ndarray:
        """``Γᵀ`` ``(n, n)``: joint torques from motor torques, ``τ = Γᵀ τ_m``."""
        return self.coupling.T.copy()

    def __repr__(self) -> str:
        return f"RotorInertia(n={self.n}{', in_bodies=True' if self.in_bodies else ''})"
