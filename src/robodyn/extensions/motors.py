"""Motors as a joint-space term: the rotor inertia reflected through the transmissions.

With rotor positions ``θ_m = Γ q`` (``Γ = diag(n_r)`` for uncoupled gears) and only the
spinning rotor velocity kept in the kinetic energy, the rotors add

    T_m = ½ θ̇_mᵀ diag(I_m) θ̇_m = ½ q̇ᵀ B_m q̇,    B_m = Γᵀ diag(I_m) Γ,

a constant inertia: ``B_m`` adds to ``M(q)`` and contributes nothing to ``c(q, q̇)`` or ``S``.
Motor torques ``τ_m`` (before the gears) reach the joints as ``τ = Γᵀ τ_m`` (virtual work:
``τ_mᵀ θ̇_m = (Γᵀ τ_m)ᵀ q̇``).

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties, extensions, uses*,
Sapienza University of Rome (the "Resulting dynamic model" slide).
"""

from __future__ import annotations

from typing import Any

import numpy as np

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
    """

    def __init__(self, inertia: Any, coupling: Any) -> None:
        self.rotor_inertia = np.array(inertia, dtype=float)
        self.coupling = np.array(coupling, dtype=float)
        self.n = self.coupling.shape[0]
        self.rotor_inertia.flags.writeable = False
        self.coupling.flags.writeable = False

    @classmethod
    def from_motors(cls, motors: Any) -> "RotorInertia":
        """The term of a :class:`robodyn.Motors` record (its ``inertia`` and ``coupling``)."""
        return cls(motors.inertia, motors.coupling)

    def inertia(self) -> np.ndarray:
        """``B_m = Γᵀ diag(I_m) Γ`` ``(n, n)``, symmetric positive semi-definite."""
        G = self.coupling
        return G.T @ (self.rotor_inertia[:, None] * G)

    def input_map(self) -> np.ndarray:
        """``Γᵀ`` ``(n, n)``: joint torques from motor torques, ``τ = Γᵀ τ_m``."""
        return self.coupling.T.copy()

    def __repr__(self) -> str:
        return f"RotorInertia(n={self.n})"
