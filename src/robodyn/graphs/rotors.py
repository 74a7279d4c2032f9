"""The complete rotor model: the links plus one rotor body per motor, as one augmented tree.

The lecture's simplified motor model keeps only the rotors' spin, a constant
``B_m = Γᵀ diag(I_m) Γ``. The complete model treats rotor *i* as a rigid body carried by
link *i − 1* (the base for *i = 1*), spinning about its own axis ``z_r,i`` at ``θ̇_m,i``
relative to its carrier:

    ω_r,i = ω_{i-1} + z_r,i θ̇_m,i,        θ_m = Γ q.

Exact approach (this module): an **augmented tree** of ``2n`` bodies — body *i* (links, parent
*i − 1*) with coordinate ``q_i`` and rotor *i* (a child of link *i − 1*) with coordinate
``θ_m,i`` — under the linear holonomic constraint ``θ_m = Γ q``. With ``G = [I; Γ]``
(``2n × n``, constant), the tree's coordinates are ``G q`` and, by the principle of virtual
work,

    M(q) = Gᵀ M_tree G,        τ = Gᵀ τ_tree(·, G q̇, G q̈),

where ``M_tree`` and ``τ_tree`` come from the composite-rigid-body and Newton–Euler
algorithms on the tree (Featherstone 2008, §6.2 and §5.3, with a parent array). ``c(q, q̇)``
then carries the gyroscopic couplings (a spinning rotor on a turning carrier), ``g(q)`` the
rotor masses; ``S(q, q̇)`` follows by the Christoffel AD of this ``M(q)``.

A rotor is axisymmetric: its centre of mass is on its spin axis (the origin of its frame) and
its inertia about the centre of mass is ``diag(I_t, I_t, I_m)`` in its frame. That inertia is
the same in every frame turned about the spin axis, so each rotor's quantities are written in
the *non-spinning* frame ``rotor_frames[i]`` fixed to the carrier: the spatial-vector relations
are coordinate-free, the body's inertia in that frame is constant, and the spin angle
``θ_m,i`` itself never enters (no ``cos θ_m`` terms that would cancel only up to rounding).
Only ``θ̇_m`` and ``θ̈_m`` appear, through the rotor's motion subspace ``(z, 0)``.

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots — extensions* (the motor terms: "the
kinetic energy of the rotors"), Sapienza University of Rome; R. Featherstone, *Rigid Body
Dynamics Algorithms*, Springer 2008.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.graphs.kinematics import joint_transforms
from robodyn.graphs.spatial import (
    SX,
    SpatialInertia,
    Transform,
    const,
    cross_force,
    cross_motion,
    motion_subspace,
)

__all__ = ["RotorTree"]

_Z = np.array([0.0, 0.0, 1.0])


class RotorTree:
    """The augmented tree of a robot whose motors use the complete rotor model.

    Tree body ``k < n`` is link ``k + 1`` (parent ``k − 1``, ``−1`` the base); tree body
    ``n + k`` is the rotor of joint ``k + 1``, a child of link ``k`` (the base for ``k = 0``),
    at the constant pose ``rotor_frames[k]`` in its carrier's frame, spinning about its z axis.

    Parameters
    ----------
    robot : Robot
        With ``robot.motors.model == "complete"``.
    """

    def __init__(self, robot: Any) -> None:
        m = robot.motors
        if m is None or m.model != "complete":  # pragma: no cover - RigidBodyTerms checks
            raise ValueError("RotorTree needs motors with model='complete'")
        self.robot = robot
        self.n = n = robot.n
        self.coupling = np.asarray(m.coupling, dtype=float)
        self.G = np.vstack([np.eye(n), self.coupling])  #: (2n, n), tree coordinates G q
        self.parent = tuple(range(-1, n - 1)) + tuple(range(-1, n - 1))
        self.frames = [Transform.from_matrix(np.asarray(F)) for F in m.rotor_frames]
        self.inertias = [SpatialInertia(robot.bodies[k].mass, robot.bodies[k].com, robot.bodies[k].inertia)
                         for k in range(n)]
        self.inertias += [
            SpatialInertia(float(m.rotor_mass[k]), np.zeros(3),
                           np.diag([float(m.rotor_transverse_inertia[k])] * 2 + [float(m.inertia[k])]))
            for k in range(n)
        ]
        self.subspaces = [motion_subspace(j.type, j.axis) for j in robot.joints]
        self.subspaces += [motion_subspace("R", _Z)] * n
        self.masses = [float(b.mass) for b in robot.bodies] + [float(v) for v in m.rotor_mass]
        self.coms = [np.asarray(b.com, dtype=float) for b in robot.bodies] + [np.zeros(3)] * n

    # ------------------------------------------------------------------ the tree
    def _transforms(self, q: SX) -> list[Transform]:
        """Pose of every tree body's frame in its parent's frame (rotors: constant)."""
        return joint_transforms(self.robot, q) + self.frames

    def _rotor_rate(self, x: SX | None) -> SX | None:
        """``Γ x`` (rotor rates or accelerations), ``None`` for ``None``."""
        return None if x is None else const(self.coupling) @ x

    def _reduce(self, tau_tree: list[SX]) -> SX:
        """``Gᵀ τ_tree``: the link rows plus ``Γᵀ`` times the rotor rows, ``(n, 1)``."""
        n = self.n
        return ca.vertcat(*tau_tree[:n]) + const(self.coupling.T) @ ca.vertcat(*tau_tree[n:])

    def tree_mass_matrix(self, q: SX) -> SX:
        """``M_tree`` ``(2n, 2n)`` by the composite-rigid-body algorithm on the tree."""
        N = 2 * self.n
        Xs = [T.matrix6() for T in self._transforms(q)]
        Ic = [I.matrix6() for I in self.inertias]
        S = [ca.vertcat(*s) for s in self.subspaces]
        H = SX(N, N)
        for i in range(N - 1, -1, -1):  # children (higher index) before their parents
            p = self.parent[i]
            if p >= 0:
                Ic[p] = Ic[p] + Xs[i].T @ Ic[i] @ Xs[i]
        for i in range(N):
            F = Ic[i] @ S[i]
            H[i, i] = (S[i].T @ F)[0, 0]
            j = i
            while self.parent[j] >= 0:
                F = Xs[j].T @ F
                j = self.parent[j]
                H[i, j] = (F.T @ S[j])[0, 0]
                H[j, i] = H[i, j]
        return H

    def mass_matrix(self, q: SX) -> SX:
        """``M(q) = Gᵀ M_tree G`` ``(n, n)``, symmetric by construction (upper triangle mirrored)."""
        G = const(self.G)
        R = G.T @ self.tree_mass_matrix(q) @ G
        n = self.n
        M = SX(n, n)
        for i in range(n):
            for j in range(i, n):
                M[i, j] = R[i, j]
                M[j, i] = R[i, j]
        return M

    def rigid_torque(self, q: SX, qd: SX | None, qdd: SX | None, *, gravity: np.ndarray | None = None) -> SX:
        """``τ = Gᵀ τ_tree(q, G q̇, G q̈)`` ``(n, 1)``: links and rotors by Newton–Euler on the tree.

        Parameters
        ----------
        q, qd, qdd : SX (n, 1)
            Joint positions (rad, m), velocities (rad/s, m/s), accelerations; ``None`` for zero.
        gravity : (3,) array, optional
            Base-frame gravity (default: the robot's), m/s²; zeros for ``c`` or ``M q̈``.
        """
        n, N = self.n, 2 * self.n
        g = np.asarray(self.robot.gravity if gravity is None else gravity, dtype=float)
        rates = None if qd is None else ca.vertcat(qd, self._rotor_rate(qd))
        accels = None if qdd is None else ca.vertcat(qdd, self._rotor_rate(qdd))
        Ts = self._transforms(q)
        vel: list[tuple[SX, SX]] = [None] * N  # type: ignore[list-item]
        acc: list[tuple[SX, SX]] = [None] * N  # type: ignore[list-item]
        forces: list[list[SX]] = [None] * N  # type: ignore[list-item]
        base_v, base_a = (SX(3, 1), SX(3, 1)), (SX(3, 1), const(-g))
        for i in range(N):  # parents (lower index) before their children
            p = self.parent[i]
            Sw, Sv = self.subspaces[i]
            w, v = Ts[i].motion_to_child(*(base_v if p < 0 else vel[p]))
            aw, av = Ts[i].motion_to_child(*(base_a if p < 0 else acc[p]))
            if rates is not None:
                w, v = w + Sw * rates[i], v + Sv * rates[i]
                cw, cv = cross_motion(w, v, Sw * rates[i], Sv * rates[i])
                aw, av = aw + cw, av + cv
            if accels is not None:
                aw, av = aw + Sw * accels[i], av + Sv * accels[i]
            vel[i], acc[i] = (w, v), (aw, av)
            I = self.inertias[i]
            n_, f_ = I.apply(aw, av)
            if rates is not None:
                bn, bf = cross_force(w, v, *I.apply(w, v))
                n_, f_ = n_ + bn, f_ + bf
            forces[i] = [n_, f_]
        tau: list[SX] = [None] * N  # type: ignore[list-item]
        for i in range(N - 1, -1, -1):
            n_, f_ = forces[i]
            Sw, Sv = self.subspaces[i]
            tau[i] = ca.dot(Sw, n_) + ca.dot(Sv, f_)
            p = self.parent[i]
            if p >= 0:
                pn, pf = Ts[i].force_to_parent(n_, f_)
                forces[p][0] = forces[p][0] + pn
                forces[p][1] = forces[p][1] + pf
        return self._reduce(tau)

    def body_poses(self, q: SX) -> list[Transform]:
        """Pose in the base frame of every tree body's frame (rotors: their non-spinning frames)."""
        Ts = self._transforms(q)
        poses: list[Transform] = [None] * len(Ts)  # type: ignore[list-item]
        for i, T in enumerate(Ts):
            p = self.parent[i]
            poses[i] = T if p < 0 else poses[p] @ T
        return poses

    def kinetic_energy(self, q: SX, qd: SX) -> SX:
        """``T = ½ Σ v_kᵀ I_k v_k`` over links and rotors, ``(1, 1)`` (J)."""
        rates = ca.vertcat(qd, self._rotor_rate(qd))
        Ts = self._transforms(q)
        vel: list[tuple[SX, SX]] = [None] * len(Ts)  # type: ignore[list-item]
        T_kin = SX(1, 1)
        for i, Ti in enumerate(Ts):
            p = self.parent[i]
            w, v = Ti.motion_to_child(*((SX(3, 1), SX(3, 1)) if p < 0 else vel[p]))
            Sw, Sv = self.subspaces[i]
            w, v = w + Sw * rates[i], v + Sv * rates[i]
            vel[i] = (w, v)
            n_, f_ = self.inertias[i].apply(w, v)
            T_kin = T_kin + 0.5 * (ca.dot(w, n_) + ca.dot(v, f_))
        return T_kin

    def potential_energy(self, q: SX) -> SX:
        """``U = −Σ m_k gᵀ p_c,k`` over links and rotors (zero at the base origin), ``(1, 1)`` (J)."""
        g = const(np.asarray(self.robot.gravity, float))
        U = SX(1, 1)
        for P, mass, com in zip(self.body_poses(q), self.masses, self.coms):
            if mass != 0.0:
                U = U - mass * ca.dot(g, P.p + P.R @ const(com))
        return U

    def __repr__(self) -> str:
        return f"RotorTree({self.robot!r})"
