"""Static joint friction as a joint-space term: viscous, Coulomb and Stribeck.

Per joint ``i`` (all coefficients ≥ 0, zero where absent)

    τ_f,i(q̇_i) = F_V,i q̇_i + (F_C,i(s) + (F_S,i − F_C,i(s)) e^{−(q̇_i / v_s,i)²}) s,   s = sgn(q̇_i),

with the Coulomb level ``F_C(s) = ½(F_C+ + F_C−) + ½(F_C+ − F_C−) s``: F_C+ for q̇ > 0 and F_C−
for q̇ < 0 (asymmetric levels, both magnitudes; equal for symmetric friction),

the torque the actuator supplies to overcome friction (it adds to τ, the lecture's
``F_V q̇ + F_C sgn(q̇)`` moved to the left-hand side). The Stribeck part is present only where a
static level F_S > 0 is given. ``sgn(0) = 0``: at rest the Coulomb and Stribeck parts vanish
(no stiction is modelled; a joint at rest accelerates under any net torque).

The LuGre model (:class:`LuGreFriction`, Canudas de Wit et al. 1995) is dynamic: one bristle
deflection ``z_i`` per joint (rad for R joints, m for P joints) with

    ż = q̇ − σ0 |q̇| z / g(q̇),   g(q̇) = F_C + (F_S − F_C) e^{−(q̇/v_s)²},
    τ_f = σ0 z + σ1 ż + σ2 q̇,

whose steady state (ż = 0) is ``z_ss = sgn(q̇) g(q̇)/σ0`` and ``τ_f,ss = g(q̇) sgn(q̇) + σ2 q̇``,
exactly the Stribeck curve above (:func:`lugre_steady_state`).

The smooth variant (``smoothing = ε``, rad/s or m/s) replaces ``sgn(q̇)`` by ``tanh(q̇/ε)``:
differentiable everywhere, and it differs from the exact torque by the level times
``1 − tanh(|q̇|/ε) < 2 e^{−2|q̇|/ε}``: by less than 1e-9 of the level for ``|q̇| > 11 ε``. Use it
for AD and IPOPT.

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots* ("Adding dynamic terms": viscous and Coulomb
friction); B. Armstrong-Hélouvry, P. Dupont, C. Canudas de Wit, "A survey of models, analysis
tools and compensation methods for the control of machines with friction", Automatica 30(7),
1994 (the Stribeck curve); C. Canudas de Wit, H. Olsson, K. J. Åström, P. Lischinsky, "A new
model for control of systems with friction", IEEE TAC 40(3), 1995 (the LuGre model).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError
from robodyn.extensions.base import JointSpaceTerm, sgn

__all__ = ["StaticFriction", "LuGreFriction", "LuGreSteadyState", "lugre_steady_state"]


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
        if self.viscous.ndim != 1:
            raise ArgumentError(f"StaticFriction: viscous must have shape (n,), got {self.viscous.shape}")
        self.n = self.viscous.shape[0]
        if self.coulomb.ndim == 1:
            self.coulomb = np.stack([self.coulomb, self.coulomb], axis=1)
        # every coefficient per joint: joint i of each array is read up to n, so a longer array
        # would be cut silently and a shorter one fail only when the graph is built
        for name, a, shape in (("coulomb", self.coulomb, (self.n, 2)), ("static", self.static, (self.n,)),
                               ("stribeck_velocity", self.stribeck_velocity, (self.n,))):
            if a.shape != shape:
                raise ArgumentError(f"StaticFriction: {name} must have shape {shape} (n = {self.n} joints), "
                                    f"got {a.shape}")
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


class LuGreFriction(JointSpaceTerm):
    """The LuGre dynamic friction of every joint, one bristle state each (``n_z = n``).

    ``ż = q̇ − σ0 |q̇| z / g(q̇)``, ``g(q̇) = F_C + (F_S − F_C) e^{−(q̇/v_s)²}`` and the torque
    ``σ0 z + σ1 ż + σ2 q̇`` (see the module docstring). Each parameter is ``(n,)``.

    Parameters
    ----------
    sigma0 : array_like (n,)
        Bristle stiffness σ0 > 0, N·m/rad (R) or N/m (P).
    sigma1 : array_like (n,)
        Bristle damping σ1 > 0, N·m·s/rad or N·s/m.
    viscous : array_like (n,)
        σ2 ≥ 0, N·m·s/rad or N·s/m.
    coulomb : array_like (n,)
        F_C > 0, N·m or N (one symmetric level per joint).
    static : array_like (n,)
        F_S ≥ F_C, N·m or N.
    stribeck_velocity : array_like (n,)
        v_s > 0, rad/s or m/s.

    Notes
    -----
    The graphs are smooth in ``z`` and in ``q̇`` except for ``|q̇|`` at ``q̇ = 0``, a kink that
    is Lipschitz (fine for integrators; AD takes its slope as ``sgn(0) = 0`` there). The
    ``smoothing`` option of the kernels leaves it exact: the smooth replacements of ``|q̇|``
    change the physics at rest (``√(q̇² + ε²)`` makes the bristles creep back at rest, i.e. no
    stiction; ``q̇ tanh(q̇/ε)`` sends the steady state to infinity as q̇ → 0), so a LuGre term is
    the same with and without ``smoothing``. ``z`` is in rad (R) or m (P).
    """

    smooth = True  # nothing for ``smoothing`` to replace (see the Notes)

    def __init__(self, sigma0: Any, sigma1: Any, viscous: Any, coulomb: Any, static: Any,
                 stribeck_velocity: Any) -> None:
        self.sigma0, self.sigma1, self.viscous, self.coulomb, self.static, self.stribeck_velocity = (
            np.array(a, dtype=float) for a in (sigma0, sigma1, viscous, coulomb, static, stribeck_velocity)
        )
        self.n = self.n_z = self.sigma0.shape[0]
        for a in (self.sigma0, self.sigma1, self.viscous, self.coulomb, self.static, self.stribeck_velocity):
            if a.shape != (self.n,):
                raise ValueError(f"LuGreFriction: every parameter needs shape ({self.n},), got {a.shape}")
            a.flags.writeable = False

    @classmethod
    def from_friction(cls, friction: Any) -> "LuGreFriction":
        """The term of a :class:`robodyn.Friction` record of ``model="lugre"`` (symmetric levels)."""
        C = np.asarray(friction.coulomb)
        coulomb = C[:, 0] if C.ndim == 2 else C
        return cls(friction.sigma0, friction.sigma1, friction.viscous, coulomb, friction.static,
                   friction.stribeck_velocity)

    def _g(self, i: int, v: Any) -> Any:
        """``g(q̇_i)`` of joint ``i`` (SX), N·m or N."""
        fc, fs = float(self.coulomb[i]), float(self.static[i])
        if fs == fc:
            return ca.SX(fc)
        return fc + (fs - fc) * ca.exp(-((v / float(self.stribeck_velocity[i])) ** 2))

    def state_derivative(self, qd: ca.SX, z: ca.SX, *, smoothing: float | None = None) -> ca.SX:
        """``ż = q̇ − σ0 |q̇| z / g(q̇)`` ``(n, 1)``, rad/s or m/s (``smoothing`` has no effect)."""
        if z is None:
            raise ValueError("LuGreFriction: the bristle states z are required")
        return ca.vertcat(*[
            qd[i] - float(self.sigma0[i]) * ca.fabs(qd[i]) * z[i] / self._g(i, qd[i]) for i in range(self.n)
        ])

    def torque(self, qd: ca.SX, z: ca.SX | None = None, *, smoothing: float | None = None) -> ca.SX:
        """``τ_f = σ0 z + σ1 ż + σ2 q̇`` ``(n, 1)``, N·m or N (``smoothing`` has no effect)."""
        zd = self.state_derivative(qd, z)
        out = []
        for i in range(self.n):
            t = float(self.sigma0[i]) * z[i] + float(self.sigma1[i]) * zd[i]
            if self.viscous[i] != 0.0:
                t = t + float(self.viscous[i]) * qd[i]
            out.append(t)
        return ca.vertcat(*out)

    def stribeck_level(self, qd: Any) -> np.ndarray:
        """``g(q̇)`` ``(..., n)`` in NumPy, N·m or N."""
        qd = np.asarray(qd, dtype=float)
        return self.coulomb + (self.static - self.coulomb) * np.exp(-((qd / self.stribeck_velocity) ** 2))

    def steady_state(self, qd: Any) -> "LuGreSteadyState":
        """The steady state at constant velocities ``qd`` ``(..., n)`` (see :func:`lugre_steady_state`)."""
        qd = np.asarray(qd, dtype=float)
        g = self.stribeck_level(qd)
        s = np.sign(qd)
        return LuGreSteadyState(s * g / self.sigma0, g * s + self.viscous * qd)

    def __repr__(self) -> str:
        return f"LuGreFriction(n={self.n})"


class LuGreSteadyState(NamedTuple):
    """The LuGre steady state at constant joint velocities, each ``(..., n)``."""

    z: np.ndarray  #: bristle deflections ``sgn(q̇) g(q̇)/σ0``, rad (R) or m (P)
    tau_f: np.ndarray  #: friction torque ``g(q̇) sgn(q̇) + σ2 q̇``, N·m (R) or N (P): the Stribeck curve


def lugre_steady_state(model: Any, qd: Any) -> LuGreSteadyState:
    """The steady state of LuGre friction at constant joint velocities.

    With ``ż = 0``: ``z_ss = sgn(q̇) g(q̇)/σ0`` and ``τ_f,ss = σ0 z_ss + σ2 q̇ = g(q̇) sgn(q̇) +
    σ2 q̇``, ``g(q̇) = F_C + (F_S − F_C) e^{−(q̇/v_s)²}`` — the static Stribeck curve with the same
    coefficients (``sgn(0) = 0``: zero at rest).

    Parameters
    ----------
    model : Robot, Friction or LuGreFriction
        A robot with LuGre friction, its :class:`robodyn.Friction` record or the term.
    qd : array_like, shape (n,) or (..., n)
        Joint velocities, rad/s (R) or m/s (P).

    Returns
    -------
    LuGreSteadyState
        ``z`` (rad or m) and ``tau_f`` (N·m or N), each of the shape of ``qd``.

    Raises
    ------
    ArgumentError
        ``model`` has no LuGre friction, or ``qd`` is not real numbers of shape ``(..., n)``.
    """
    term = _lugre_term(model)
    try:
        v = np.asarray(qd, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"lugre_steady_state: qd must be real numbers of shape (..., {term.n})") from None
    if np.iscomplexobj(qd) or v.ndim == 0 or v.shape[-1] != term.n:
        raise ArgumentError(f"lugre_steady_state: qd must have shape (..., {term.n}), got {np.shape(qd)}")
    return term.steady_state(v)


def _lugre_term(model: Any) -> LuGreFriction:
    if isinstance(model, LuGreFriction):
        return model
    fr = getattr(model, "friction", model)
    if getattr(fr, "model", None) != "lugre":
        raise ArgumentError(
            f"lugre_steady_state: {type(model).__name__} {getattr(model, 'name', '')!r} has no LuGre friction "
            "(with_friction(model='lugre', ...))")
    return LuGreFriction.from_friction(fr)
