"""Bridges to the peer libraries used as test oracles (Pinocchio, example-robot-data).

Nothing here is imported by robodyn itself.
"""

from __future__ import annotations

import importlib.util
import site
import sys
from pathlib import Path

import numpy as np
import pytest

ERD_SUFFIX = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def erd_root() -> Path:
    """The ``robots/`` folder shipped by the example-robot-data wheel (skip if absent)."""
    candidates = list(site.getsitepackages()) + [site.getusersitepackages()] + sys.path
    for base in candidates:
        p = Path(base) / ERD_SUFFIX
        if p.is_dir():
            return p
    pytest.skip("example-robot-data is not installed")


def erd(relative: str) -> Path:
    path = erd_root() / relative
    if not path.exists():
        pytest.skip(f"{relative} is not shipped by this example-robot-data version")
    return path


def pinocchio():
    if importlib.util.find_spec("pinocchio") is None:
        pytest.skip("pinocchio is not installed")
    import pinocchio as pin

    return pin


def pin_model(relative: str, *, lock: tuple[str, ...] = ()):
    """A Pinocchio model of an example-robot-data URDF, with the named joints locked at 0."""
    pin = pinocchio()
    model = pin.buildModelFromUrdf(str(erd(relative)))
    if lock:
        ids = [model.getJointId(name) for name in lock]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def _axis(jm) -> tuple[str, np.ndarray]:
    name = jm.shortname()
    table = {
        "JointModelRX": ("R", (1, 0, 0)), "JointModelRY": ("R", (0, 1, 0)), "JointModelRZ": ("R", (0, 0, 1)),
        "JointModelPX": ("P", (1, 0, 0)), "JointModelPY": ("P", (0, 1, 0)), "JointModelPZ": ("P", (0, 0, 1)),
    }
    if name in table:
        t, a = table[name]
        return t, np.array(a, float)
    if name == "JointModelRevoluteUnaligned":
        return "R", np.array(jm.extract().axis, float)
    if name == "JointModelPrismaticUnaligned":
        return "P", np.array(jm.extract().axis, float)
    pytest.skip(f"joint model {name} has no robodyn twin")


def robot_from_pin(model, name: str = "pin_robot"):
    """A robodyn Robot with exactly the kinematic tree of a serial Pinocchio model."""
    from robodyn.model.robot import Body, Joint, Robot

    joints, bodies = [], []
    for i in range(1, model.njoints):
        assert model.parents[i] == i - 1, "serial chains only"
        t, axis = _axis(model.joints[i])
        joints.append(Joint(model.names[i], t, axis, model.jointPlacements[i].homogeneous))
        Y = model.inertias[i]
        bodies.append(Body(Y.mass, np.array(Y.lever), np.array(Y.inertia)))
    return Robot(name=name, joints=tuple(joints), bodies=tuple(bodies), gravity=np.array(model.gravity.linear))


def pin_from_robot(robot):
    """A Pinocchio model built from a robodyn Robot (for chains that have no URDF)."""
    pin = pinocchio()
    model = pin.Model()
    model.gravity = pin.Motion(np.array(robot.gravity), np.zeros(3))
    parent = 0
    for j, b in zip(robot.joints, robot.bodies):
        jm = pin.JointModelRevoluteUnaligned(*j.axis) if j.type == "R" else pin.JointModelPrismaticUnaligned(*j.axis)
        P = np.asarray(j.placement)
        parent = model.addJoint(parent, jm, pin.SE3(P[:3, :3].copy(), P[:3, 3].copy()), j.name)
        model.appendBodyToJoint(parent, pin.Inertia(b.mass, np.array(b.com), np.array(b.inertia)), pin.SE3.Identity())
    return model


def pin_terms(model, q, qd, qdd, tau):
    """Pinocchio's τ, M (symmetrised), c, g, q̈ from τ, S (computeCoriolisMatrix), fk, J."""
    pin = pinocchio()
    data = model.createData()
    out = {}
    out["tau"] = pin.rnea(model, data, q, qd, qdd).copy()
    M = pin.crba(model, data, q).copy()
    out["M"] = np.triu(M) + np.triu(M, 1).T
    out["g"] = pin.computeGeneralizedGravity(model, data, q).copy()
    out["c"] = pin.nonLinearEffects(model, data, q, qd).copy() - out["g"]
    out["qdd"] = pin.aba(model, data, q, qd, tau).copy()
    out["S"] = pin.computeCoriolisMatrix(model, data, q, qd).copy()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    out["fk"] = data.oMi[model.njoints - 1].homogeneous.copy()
    out["links"] = np.array([data.oMi[i].homogeneous for i in range(1, model.njoints)])
    pin.computeJointJacobians(model, data, q)
    out["J"] = pin.getJointJacobian(model, data, model.njoints - 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()
    return out


def pin_reduced_model(path, robot):
    """Pinocchio's model of URDF ``path`` with every joint that ``robot`` does not keep locked at
    the value robodyn locked it at (``robot.locked``): Pinocchio's twin of a robodyn URDF chain.

    Joint names are prefixed for Pinocchio's parser (a joint named like a link, as so100's
    ``gripper``, would give two frames of one name, which ``buildReducedModel`` refuses); the
    reduced model's joints are checked to be robodyn's, in order.
    """
    import re

    pin = pinocchio()
    text = re.sub(r'(<joint\b[^>]*\bname=")', r"\1J:", Path(path).read_text())
    text = re.sub(r'(<mimic\b[^>]*\bjoint=")', r"\1J:", text)
    full = pin.buildModelFromXML(text)
    q_lock = pin.neutral(full)
    values = {lj.name: lj.value for lj in robot.locked}
    ids = []
    for jid in range(1, full.njoints):
        name = full.names[jid][2:]
        if name in robot.joint_names:
            continue
        ids.append(jid)
        set_joint(full, q_lock, jid, values[name])
    reduced = pin.buildReducedModel(full, ids, q_lock)
    assert tuple(name[2:] for name in reduced.names[1:]) == robot.joint_names
    return reduced


def set_joint(model, q, jid, value):
    """Write joint position ``value`` of Pinocchio joint ``jid`` into configuration ``q``."""
    jm = model.joints[jid]
    if jm.nq == 2:  # continuous joint: (cos, sin)
        q[jm.idx_q], q[jm.idx_q + 1] = np.cos(value), np.sin(value)
    elif jm.nq == 1:
        q[jm.idx_q] = value


def pin_q(model, q):
    """Pinocchio's configuration vector of a serial model for joint positions ``q``."""
    out = pinocchio().neutral(model)
    for k in range(len(q)):
        set_joint(model, out, k + 1, q[k])
    return out
