"""Joint-space terms that any model can carry: motors and friction, added to the rigid bodies.

The dynamic model with its extensions is

    (M(q) + Σ B_k) q̈ + c(q, q̇) + g(q) + Σ τ_k(q̇) = τ,

one :class:`JointSpaceTerm` per extension: a constant inertia ``B_k`` (``n × n``, e.g. the
rotor inertia ``B_m = Γᵀ diag(I_m) Γ``) and a torque ``τ_k`` the actuators must supply on top
of the rigid-body torque (e.g. friction). The graph layer (:mod:`robodyn.graphs.joint_space`)
adds the terms of a model to its rigid-body graphs; the terms never see a rigid body.

The interface has room for what comes next, each a new term class without changes to the
kernels that exist:

* internal states (LuGre bristles ``z``, ``n_z`` of them): :attr:`JointSpaceTerm.n_z`,
  :meth:`JointSpaceTerm.state_derivative` (``ż = f(q̇, z)``) and the state ``z`` passed to
  :meth:`JointSpaceTerm.torque`;
* an input map (the motor-side model ``τ = Γᵀ τ_m``): :meth:`JointSpaceTerm.input_map`.

:class:`LuGreFriction` has one state per joint (``n_z = n``); the other terms have none
(``n_z = 0``, ``z`` is ``None``).

Non-smooth terms (the ``sgn(q̇)`` of Coulomb and Stribeck friction) take an optional
``smoothing`` ε: ``None`` keeps the exact ``sgn``, a positive ε replaces it by
``tanh(q̇/ε)`` (smooth, for AD and IPOPT).
"""

from __future__ import annotations

from typing import Any

from robodyn.extensions.base import JointSpaceTerm
from robodyn.extensions.friction import LuGreFriction, LuGreSteadyState, StaticFriction, lugre_steady_state
from robodyn.extensions.motors import RotorInertia

__all__ = ["JointSpaceTerm", "RotorInertia", "StaticFriction", "LuGreFriction", "LuGreSteadyState",
           "lugre_steady_state", "terms_of"]


def terms_of(robot: Any) -> tuple[JointSpaceTerm, ...]:
    """The joint-space terms of a robot, in the order they are added: motors, then friction.

    Parameters
    ----------
    robot : Robot
        Its ``motors`` (:class:`robodyn.Motors` or ``None``) and ``friction``
        (:class:`robodyn.Friction` or ``None``) records; LuGre friction gives a
        :class:`LuGreFriction`, static friction a :class:`StaticFriction`.

    Returns
    -------
    tuple of JointSpaceTerm
        Empty for a rigid robot. Motors of the complete rotor model give a term without inertia
        (their rotors are bodies of the rigid-body terms, :mod:`robodyn.graphs.rotors`), only
        the input map ``Γᵀ``: the rotor inertia is counted once.
    """
    terms: list[JointSpaceTerm] = []
    if robot.motors is not None:
        terms.append(RotorInertia.from_motors(robot.motors))
    if robot.friction is not None:
        if getattr(robot.friction, "model", "static") == "lugre":
            terms.append(LuGreFriction.from_friction(robot.friction))
        else:
            terms.append(StaticFriction.from_friction(robot.friction))
    return tuple(terms)
