"""The interface of a joint-space term (see :mod:`robodyn.extensions`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError

__all__ = ["JointSpaceTerm", "check_smoothing", "sgn"]


class JointSpaceTerm:
    """One extension of the joint-space model, ``(M + B) q̈ + c + g + τ_term(q̇, z) = τ``.

    Subclasses override what they contribute; every default contributes nothing. Terms are
    immutable and hold numbers only (no SymPy, no user strings).

    Attributes
    ----------
    n : int
        Joint-space size of the model the term belongs to.
    n_z : int
        Number of internal states (0: none; LuGre friction has one per joint).
    smooth : bool
        ``False`` when :meth:`torque` has a non-smooth part (``sgn``) that ``smoothing``
        replaces; ``True`` otherwise.
    """

    n: int
    n_z: int = 0
    smooth: bool = True

    def inertia(self) -> np.ndarray | None:
        """Constant joint-space inertia ``B`` ``(n, n)`` added to ``M(q)`` (kg·m², kg), or ``None``."""
        return None

    def torque(self, qd: ca.SX, z: ca.SX | None = None, *, smoothing: float | None = None) -> ca.SX | None:
        """Torque ``(n, 1)`` the actuators supply for this term at ``q̇`` (N·m or N), or ``None``.

        Parameters
        ----------
        qd : SX (n, 1)
            Joint velocities, rad/s or m/s.
        z : SX (n_z, 1) or None
            Internal states (``None`` for terms without states).
        smoothing : float or None
            ``None``: exact ``sgn``; ε > 0: ``tanh(q̇/ε)`` in place of ``sgn(q̇)``.
        """
        return None

    def state_derivative(self, qd: ca.SX, z: ca.SX, *, smoothing: float | None = None) -> ca.SX | None:
        """``ż`` ``(n_z, 1)`` of the internal states, or ``None`` for a term without states."""
        return None

    def input_map(self) -> np.ndarray | None:
        """The map from this term's inputs to joint torques, ``τ = A u`` ``(n, n_u)``, or ``None``
        when the term adds no input (only the motor-side model does)."""
        return None


def check_smoothing(smoothing: object) -> float | None:
    """``smoothing`` as ``None`` or a positive finite float, else :class:`robodyn.ArgumentError`."""
    if smoothing is None:
        return None
    real = not isinstance(smoothing, (bool, np.bool_)) and isinstance(smoothing, (int, float, np.integer, np.floating))
    if not real or not (np.isfinite(float(smoothing)) and float(smoothing) > 0.0):
        raise ArgumentError(
            f"smoothing must be None (exact sgn) or a positive finite velocity ε in rad/s or m/s, got {smoothing!r}"
        )
    return float(smoothing)


def sgn(v: ca.SX, smoothing: float | None) -> ca.SX:
    """``sgn(v)`` (exact, ``sgn(0) = 0``) or its smooth variant ``tanh(v/ε)`` for ``smoothing = ε``."""
    return ca.sign(v) if smoothing is None else ca.tanh(v / smoothing)
