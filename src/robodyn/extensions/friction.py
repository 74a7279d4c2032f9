"""Static joint friction as a joint-space term: viscous, Coulomb and Stribeck.

Per joint ``i`` (all coefficients ≥ 0, zero where absent)

    τ_f,i(q̇_i) = F_V,i q̇_i + (F_C,i(s) + (F_S,i − F_C,i(s)) e^{−(q̇_i / v_s,i)²}) s,   s = sgn(q̇_i),

with the Coulomb level ``F_C(s) = ½(F_C+ + F_C−) + ½(F_C+ − F_C−) s``: F_C+ for q̇ > 0 and F_C−
for q̇ < 0 (asymmetric levels, both magnitudes; equal for symmetric friction),

the torque the actuator supplies to overcome friction (it adds to τ, the lecture's
``F_V q̇ + F_C sgn(q̇)`` moved to the left-hand side). The Stribeck part is present only where a
static level F_S > 0 is given. ``sgn(0) = 0``: at rest the Coulomb and Stribeck parts vanish
(no stiction is modelled; a joint at rest accelerates under any net torque).

The smooth variant (``smoothing = ε``, rad/s or m/s) replaces ``sgn(q̇)`` by ``tanh(q̇/ε)``:
differentiable everywhere, and it differs from the exact torque by the level times
``1 − tanh(|q̇|/ε) < 2 e^{−2|q̇|/ε}``: by less than 1e-9 of the level for ``|q̇| > 11 ε``. Use it
for AD and IPOPT.

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots* ("Adding dynamic terms": viscous and Coulomb
friction); B. Armstrong-Hélouvry, P. Dupont, C. Canudas de Wit, "A survey of models, analysis
tools and compensation methods for the control of machines with friction", Automatica 30(7),
1994 (the Stribeck curve).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.extensions.base import JointSpaceTerm, sgn

__all__ = ["StaticFriction"]


class StaticFriction(JointSpaceTerm):
    """Viscous, Coulomb and Stribeck friction of every joint, each coefficient ``(n,)``.

    Parameters
    ----------
    viscous : array_like (n,)
        F_V, N·m·s/rad (R) or N·s/m (P).
    coulomb : array_like (n,) or (n, 2)
        F_C, N·m or N: one level, or ``(F_C+, F_C−)`` for q̇ > 0 and q̇ < 0.
    static : array_like (n,)
        F_S, the level at rest of the Stribeck curve, N·m or N (0: no Stribeck part).
    stribeck_velocity : array_like (n,)
        v_s > 0, rad/s or m/s.
    """

    smooth = False

    def __init__(self, viscous: Any, coulomb: Any, static: Any, stribeck_velocity: Any) -> None:
        self.viscous, self.coulomb, self.static, self.stribeck_velocity = (
            np.array(a, dtype=float) for a in (viscous, coulomb, static, stribeck_velocity)
        )
        self.n = self.viscous.shape[0]
        if self.coulomb.ndim == 1:
            self.coulomb = np.stack([self.coulomb, self.coulomb], axis=1)
        for a in (self.viscous, self.coulomb, self.static, self.stribeck_velocity):
            a.flags.writeable = False

    @classmethod
    def from_friction(cls, friction: Any) -> "StaticFriction":
        """The term of a :class:`robodyn.Friction` record (its static coefficients)."""
        return cls(friction.viscous, friction.coulomb, friction.static, friction.stribeck_velocity)

    def torque(self, qd: ca.SX, z: ca.SX | None = None, *, smoothing: float | None = None) -> ca.SX:
        """``τ_f(q̇)`` ``(n, 1)`` (see the module docstring); ``smoothing`` ε: ``tanh(q̇/ε)`` for ``sgn``."""
        terms = []
        for i in range(self.n):
            t = ca.SX(1, 1)
            if self.viscous[i] != 0.0:
                t = t + float(self.viscous[i]) * qd[i]
            up, down = (float(c) for c in self.coulomb[i])
            if up != 0.0 or down != 0.0 or self.static[i] > 0.0:
                s = sgn(qd[i], smoothing)
                # F_C(s): F_C+ at s = 1, F_C− at s = −1 (a constant when they are equal)
                level = ca.SX(1, 1) + 0.5 * (up + down)
                if up != down:
                    level = level + 0.5 * (up - down) * s
                if self.static[i] > 0.0:
                    vs = float(self.stribeck_velocity[i])
                    level = level + (float(self.static[i]) - level) * ca.exp(-((qd[i] / vs) ** 2))
                t = t + level * s
            terms.append(t)
        return ca.vertcat(*terms)

    def __repr__(self) -> str:
        return f"StaticFriction(n={self.n})"
