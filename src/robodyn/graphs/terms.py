"""The terms a model gives the kernel builders, and those of a rigid-body robot.

Every kernel of the registry (:mod:`robodyn.graphs.registry`) is built from a model's
*terms*: SX graphs of its rigid-body dynamics (``M(q)``, ``M q̈ + c + g``, ``S``, ``T``, ``U``)
and its joint-space extensions (motors, friction: :mod:`robodyn.extensions`). Two sources
provide them, through the :class:`ModelTerms` protocol:

* :class:`RigidBodyTerms` — a :class:`robodyn.Robot`, by the spatial algorithms of this
  package (Newton–Euler, composite rigid body; kinematics too);
* ``robodyn.closed_form.numeric.ClosedFormTerms`` — a ``LagrangianSystem`` or
  ``SymbolicModel``, from its SymPy closed form converted to SX.

Both feed the same builders, so ``rd.dynamics(robot)`` and ``rd.dynamics(system)`` have the
same kernels, computed the same way from their terms.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import casadi as ca
import numpy as np

from robodyn.extensions import JointSpaceTerm, terms_of
from robodyn.graphs.crba import crba
from robodyn.graphs.kinematics import body_poses, link_poses, pose_matrix, tip_jacobian, tip_pose
from robodyn.graphs.newton_euler import body_velocities, rnea
from robodyn.graphs.rotors import RotorTree
from robodyn.graphs.spatial import SX, SpatialInertia, const

__all__ = ["Dims", "ModelTerms", "RigidBodyTerms", "christoffel_factorization"]


class Dims(NamedTuple):
    """The sizes that size rules of the registry refer to (``"n"``, ``"2n"``, ``"n_u"``, ``"n_z"``)."""

    n: int  #: coordinates
    n_u: int  #: inputs
    n_z: int = 0  #: internal states of the extensions (LuGre bristles)


class ModelTerms(Protocol):
    """What a model gives the kernel builders (see the module docstring).

    Every method takes and returns CasADi SX column vectors or matrices; ``None`` for a
    velocity or acceleration means zero (the graph omits the terms).
    """

    name: str
    dims: Dims
    fingerprint: str  #: SHA-256 hex of everything the graphs are computed from
    kinematics: bool  #: whether :meth:`fk`, :meth:`link_poses`, :meth:`jacobian` exist
    extensions: tuple[JointSpaceTerm, ...]

    def mass_matrix(self, q: SX) -> SX:
        """Rigid-body mass matrix ``M(q)`` ``(n, n)``."""

    def rigid_torque(self, q: SX, qd: SX | None, qdd: SX | None, *, gravity: bool = True) -> SX:
        """``M(q) q̈ + c(q, q̇) (+ g(q))`` ``(n, 1)`` of the rigid bodies."""

    def coriolis_matrix(self, q: SX, qd: SX) -> SX:
        """Christoffel factorization ``S(q, q̇)`` ``(n, n)``, ``c = S q̇``."""

    def kinetic_energy(self, q: SX, qd: SX) -> SX:
        """``T = ½ q̇ᵀ M(q) q̇`` of the rigid bodies, ``(1, 1)``."""

    def potential_energy(self, q: SX) -> SX:
        """Gravitational potential energy ``U(q)``, ``(1, 1)``."""


def christoffel_factorization(M: SX, q: SX, qd: SX) -> SX:
    """``S(q, q̇)`` of a mass-matrix graph ``M(q)``: ``c = S q̇`` and ``Ṁ − 2S`` skew.

    ``S_ij = Σ_k Γ_ijk q̇_k``, ``Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)``, assembled as
    ``S = ½ (Ṁ + ∂(M q̇)/∂q − (∂(M q̇)/∂q)ᵀ)`` by forward- and reverse-mode AD.
    """
    Mdot = ca.jtimes(M, q, qd)
    J = ca.jacobian(M @ qd, q)
    return 0.5 * (Mdot + J - J.T)


class RigidBodyTerms:
    """The terms of a :class:`robodyn.Robot`, by the spatial algorithms (numbers folded in).

    With motors of the complete rotor model (``robot.motors.model == "complete"``) the rotors
    are rigid bodies of the model: ``M``, the Newton–Euler torque, ``S``, ``T`` and ``U`` are
    those of the augmented tree of :mod:`robodyn.graphs.rotors` (links plus rotors, reduced by
    ``θ_m = Γ q``), and the motors' joint-space term adds no inertia of its own
    (:func:`robodyn.extensions.terms_of`). Otherwise (no motors, or the simplified model) they
    are the links' alone and the rotor inertia ``B_m`` is a joint-space term. The kinematics
    (:meth:`fk`, :meth:`link_poses`, :meth:`jacobian`) are the links' in both cases.

    Parameters
    ----------
    robot : Robot
    """

    kinematics = True

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        self.name = robot.name
        self.fingerprint = robot.fingerprint()
        self.extensions = terms_of(robot)
        self.dims = Dims(robot.n, len(robot.inputs), sum(t.n_z for t in self.extensions))
        motors = getattr(robot, "motors", None)
        self.rotors = RotorTree(robot) if motors is not None and motors.model == "complete" else None

    def mass_matrix(self, q: SX) -> SX:
        """``M(q)`` by the composite-rigid-body algorithm (on the augmented tree with complete rotors)."""
        if self.rotors is not None:
            return self.rotors.mass_matrix(q)
        return crba(self.robot, q)

    def rigid_torque(self, q: SX, qd: SX | None, qdd: SX | None, *, gravity: bool = True) -> SX:
        """``M q̈ + c (+ g)`` by the recursive Newton–Euler algorithm (rotors included with the
        complete rotor model)."""
        if self.rotors is not None:
            return self.rotors.rigid_torque(q, qd, qdd, gravity=None if gravity else np.zeros(3))
        return rnea(self.robot, q, qd, qdd, gravity=None if gravity else np.zeros(3))

    def coriolis_matrix(self, q: SX, qd: SX) -> SX:
        """``S(q, q̇)`` by AD of the CRBA graph (:func:`christoffel_factorization`)."""
        return christoffel_factorization(self.mass_matrix(q), q, qd)

    def kinetic_energy(self, q: SX, qd: SX) -> SX:
        """``T = ½ Σ v_iᵀ I_i v_i`` over the bodies (spatial velocities and inertias)."""
        if self.rotors is not None:
            return self.rotors.kinetic_energy(q, qd)
        T = SX(1, 1)
        for (w, v), b in zip(body_velocities(self.robot, q, qd), self.robot.bodies):
            n_, f_ = SpatialInertia(b.mass, b.com, b.inertia).apply(w, v)
            T = T + 0.5 * (ca.dot(w, n_) + ca.dot(v, f_))
        return T

    def potential_energy(self, q: SX) -> SX:
        """``U = −Σ m_i gᵀ p_ci`` (zero at the base origin; rotor masses included with the
        complete rotor model)."""
        if self.rotors is not None:
            return self.rotors.potential_energy(q)
        g = const(np.asarray(self.robot.gravity, float))
        U = SX(1, 1)
        for P, b in zip(body_poses(self.robot, q), self.robot.bodies):
            if b.mass != 0.0:
                U = U - b.mass * ca.dot(g, P.p + P.R @ const(b.com))
        return U

    def fk(self, q: SX) -> SX:
        """End-effector pose ``T_base_tool`` ``(4, 4)``."""
        return pose_matrix(tip_pose(self.robot, q))

    def link_poses(self, q: SX) -> list[SX]:
        """Pose of every link frame in the base frame, ``n`` matrices ``(4, 4)``."""
        return [pose_matrix(P) for P in link_poses(self.robot, q)]

    def jacobian(self, q: SX) -> SX:
        """Geometric Jacobian of the end effector ``(6, n)``: linear rows first, base frame."""
        return tip_jacobian(self.robot, q)

    def __repr__(self) -> str:
        return f"RigidBodyTerms({self.robot!r})"
