"""Forward kinematics and the geometric Jacobian as CasADi SX graphs.

Everything in robodyn that needs link poses (kinematics kernels, potential energy,
operational-space dynamics) builds on :func:`body_poses`.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.graphs.spatial import SX, Transform, cross, joint_transform

__all__ = ["joint_transforms", "body_poses", "link_poses", "tip_pose", "tip_jacobian", "pose_matrix"]


def joint_transforms(robot: Any, q: SX) -> list[Transform]:
    """``T_i(q_i)``: pose of body frame ``F_i`` in ``F_{i-1}`` for every joint."""
    return [joint_transform(j.placement, j.type, j.axis, q[i]) for i, j in enumerate(robot.joints)]


def body_poses(robot: Any, q: SX) -> list[Transform]:
    """Pose of every body frame ``F_i`` in the base frame."""
    poses: list[Transform] = []
    T = None
    for Ti in joint_transforms(robot, q):
        T = Ti if T is None else T @ Ti
        poses.append(T)
    return poses


def pose_matrix(T: Transform) -> SX:
    """The 4x4 homogeneous matrix of a transform."""
    return ca.blockcat([[T.R, T.p], [SX(1, 3), SX.ones(1, 1)]])


def link_poses(robot: Any, q: SX) -> list[Transform]:
    """Pose of every user-visible link frame (DH frame *i*, URDF child link) in the base frame."""
    return [P @ Transform.from_matrix(np.asarray(L)) for P, L in zip(body_poses(robot, q), robot.link_frames)]


def tip_pose(robot: Any, q: SX) -> Transform:
    """Pose of the end effector in the base frame."""
    return body_poses(robot, q)[-1] @ Transform.from_matrix(np.asarray(robot.T_tip))


def tip_jacobian(robot: Any, q: SX) -> SX:
    """Geometric Jacobian ``(6, n)`` of the end effector: linear rows first, base frame."""
    poses = body_poses(robot, q)
    p_tip = (poses[-1] @ Transform.from_matrix(np.asarray(robot.T_tip))).p
    cols = []
    for P, j in zip(poses, robot.joints):
        z = P.R @ ca.DM(np.asarray(j.axis).reshape(3, 1))
        if j.type == "R":
            cols.append(ca.vertcat(cross(z, p_tip - P.p), z))
        else:
            cols.append(ca.vertcat(z, SX(3, 1)))
    return ca.horzcat(*cols)
