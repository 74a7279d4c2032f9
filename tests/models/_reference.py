"""Small independent NumPy references for robot kinematics and dynamics (tests only).

They read only the internal representation of a :class:`robodyn.Robot` (joints, bodies,
``T_tip``; see the module docstring of ``robodyn.model.robot``) and nothing of robodyn's own
algorithms, so they can check the built-in models before (and against) the compiled kernels.

* :func:`link_poses` — ``T_0i = Π_k placement_k @ motion(axis_k, q_k)``, ``(n, 4, 4)``.
* :func:`fk` — ``T_0n @ T_tip``.
* :func:`mass_matrix` — ``M = Σ_i m_i J_viᵀ J_vi + J_ωiᵀ R_i I_i R_iᵀ J_ωi``, with the linear
  CoM Jacobians ``J_vi`` by central finite differences of the CoM positions (step ``h``,
  truncation error ``O(h²)``, about 1e-10 for ``h = 1e-6``; use a tolerance of 1e-6) and the
  angular Jacobians ``J_ωi`` exact (world axes of the revolute joints up to *i*).
* :func:`gravity` — ``g(q) = -Σ_i m_i J_viᵀ g0_vec``, the torque that holds the robot still.
* :func:`rtb_from_dh` — a Robotics Toolbox ``DHRobot`` built from the robot's DH rows.
"""

from __future__ import annotations

import numpy as np


def motion(joint_type: str, axis: np.ndarray, q: float) -> np.ndarray:
    """4x4 rotation by ``q`` about the unit ``axis`` (Rodrigues) or translation by ``q`` along it."""
    T = np.eye(4)
    if joint_type == "P":
        T[:3, 3] = q * np.asarray(axis)
        return T
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    T[:3, :3] = np.eye(3) + np.sin(q) * K + (1.0 - np.cos(q)) * (K @ K)
    return T


def link_poses(robot, q) -> np.ndarray:
    """Poses of the body frames ``F_1 … F_n`` in the base frame, ``(n, 4, 4)``."""
    T = np.eye(4)
    out = []
    for joint, qi in zip(robot.joints, np.asarray(q, dtype=float)):
        T = T @ joint.placement @ motion(joint.type, joint.axis, qi)
        out.append(T)
    return np.array(out)


def fk(robot, q) -> np.ndarray:
    """End-effector pose in the base frame, ``(4, 4)``."""
    return link_poses(robot, q)[-1] @ robot.T_tip


def dh_frames(robot, q) -> np.ndarray:
    """Poses of the user's link frames (DH frames 1 … n) in the base frame, ``(n, 4, 4)``."""
    return np.array([T @ F for T, F in zip(link_poses(robot, q), robot.link_frames)])


def com_positions(robot, q) -> np.ndarray:
    """Centres of mass of the bodies in the base frame, ``(n, 3)``."""
    Ts = link_poses(robot, q)
    return np.array([T[:3, :3] @ b.com + T[:3, 3] for T, b in zip(Ts, robot.bodies)])


def com_jacobians(robot, q, h: float = 1e-6) -> np.ndarray:
    """Linear Jacobians of the CoMs, ``(n_bodies, 3, n)``, by central differences (step ``h``)."""
    q = np.asarray(q, dtype=float)
    n = robot.n
    J = np.zeros((n, 3, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        J[:, :, k] = (com_positions(robot, q + dq) - com_positions(robot, q - dq)) / (2.0 * h)
    return J


def angular_jacobians(robot, q) -> np.ndarray:
    """Angular-velocity Jacobians of the bodies, ``(n_bodies, 3, n)`` (exact)."""
    Ts = link_poses(robot, q)
    n = robot.n
    J = np.zeros((n, 3, n))
    for k, joint in enumerate(robot.joints):
        if joint.type == "R":
            J[k:, :, k] = Ts[k][:3, :3] @ joint.axis
    return J


def mass_matrix(robot, q, h: float = 1e-6) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)``, ``(n, n)`` (no motors)."""
    Ts = link_poses(robot, q)
    Jv = com_jacobians(robot, q, h)
    Jw = angular_jacobians(robot, q)
    M = np.zeros((robot.n, robot.n))
    for i, b in enumerate(robot.bodies):
        R = Ts[i][:3, :3]
        M += b.mass * Jv[i].T @ Jv[i] + Jw[i].T @ (R @ b.inertia @ R.T) @ Jw[i]
    return M


def gravity(robot, q, h: float = 1e-6) -> np.ndarray:
    """Gravity torques ``g(q) = ∂U/∂q``, ``(n,)``."""
    Jv = com_jacobians(robot, q, h)
    return -sum(b.mass * Jv[i].T @ robot.gravity for i, b in enumerate(robot.bodies))


def rtb_from_dh(robot):
    """A Robotics Toolbox ``DHRobot`` with the robot's DH rows, masses, CoMs and inertias."""
    import roboticstoolbox as rtb

    if robot.dh_convention != "standard":
        raise ValueError("only standard DH")
    links = []
    for L in robot.dh:
        common = dict(a=L.a, alpha=L.alpha, offset=L.offset, m=L.mass, r=np.array(L.com),
                      I=np.array(L.inertia), Jm=0.0, G=1.0)
        if L.joint == "R":
            links.append(rtb.RevoluteDH(d=L.d, **common))
        else:
            links.append(rtb.PrismaticDH(theta=L.theta, **common))
    r = rtb.DHRobot(links, name=robot.name)
    r.gravity = np.array(robot.gravity)
    return r
