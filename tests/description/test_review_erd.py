"""Review of the descriptions against Pinocchio: every serial chain of every example-robot-data
URDF, and hostile files.

The sweep takes every URDF of example-robot-data that Pinocchio loads and every leaf link of its
tree as a tip (base: the root), loads the chain with robodyn (the published inertias as they are:
``strict=False``, as Pinocchio reads them; a mimic joint that would move with the chain is
followed by the lock robodyn's error offers), and compares inverse dynamics, the mass matrix,
forward dynamics and the tip pose with Pinocchio's reduced model (every joint robodyn does not
keep, locked at robodyn's lock value: tests/_peers.py ``pin_reduced_model``), 1e-9 relative. A
second pass of each chain locks every joint off the chain at a random value within its limits
and takes the base one joint up the chain (the joint above it locked too, gravity rotated into
the base). Chains of the same joints (tips that differ by fixed links) are compared once for the
dynamics and each for its tip pose. The sweep is slow (about 2 min); a few chains of robots that
tests/consistency/test_pinocchio.py does not check run by default. Every chain also goes through
robodyn's YAML and back, bit for bit.

tests/consistency/test_pinocchio.py covers ur5, panda, z1 and xarm7 through Pinocchio's own
parser; test_urdf_erd.py compares the structure (placements, bodies) of one chain per file.
"""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import robodyn as rd
from robodyn.description.yamlfile import _same, robot_to_yaml
from robodyn.errors import DescriptionError, DescriptionWarning
from tests._peers import pin_reduced_model, set_joint
from tests.description.conftest import _erd_root, erd_path

pin = pytest.importorskip("pinocchio")

_ROOT = _erd_root()
_FILES = sorted(str(p.relative_to(_ROOT)) for p in _ROOT.rglob("*.urdf")) if _ROOT is not None else []
_MOVABLE = ("revolute", "continuous", "prismatic")
#: a chain whose mimic joint follows a joint of the model: robodyn's error names the lock to add
_LOCK_HINT = re.compile(r"\(lock '([^']+)'")
TOL = 1e-9


# ---------------------------------------------------------------------------- helpers
def close(a, b, tol=TOL, what=""):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())), err_msg=what)


def _tree(path):
    """(the joints by name: type, is a mimic, lower, upper, parent link; the leaf links)."""
    root = ET.parse(path).getroot()
    joints, parents = {}, set()
    for j in root.findall("joint"):
        lim, jtype = j.find("limit"), j.get("type")
        bounded = lim is not None and jtype != "continuous"
        lo = float(lim.get("lower", "-inf")) if bounded else -np.inf
        hi = float(lim.get("upper", "inf")) if bounded else np.inf
        joints[j.get("name")] = (jtype, j.find("mimic") is not None, max(lo, -3.0), min(hi, 3.0),
                                 j.find("parent").get("link"))
        parents.add(j.find("parent").get("link"))
    leaves = [L.get("name") for L in root.findall("link") if L.get("name") not in parents]
    return joints, leaves


def load_chain(path, tip, **kwargs):
    """robodyn's chain root → ``tip`` (``strict=False``), following the lock hints of mimic
    errors; None when robodyn refuses the chain (the reason is checked by the caller)."""
    lock = dict(kwargs.pop("lock", {}))
    for _ in range(10):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DescriptionWarning)
                return rd.Robot.from_urdf(path, tip=tip, lock=lock, strict=False, **kwargs), lock
        except DescriptionError as exc:
            m = _LOCK_HINT.search(str(exc))
            if m is None or m.group(1) in lock:
                raise
            lock[m.group(1)] = 0.0
    raise AssertionError("lock hints do not converge")


def _pin_config(model, q):
    Q = pin.neutral(model)
    for k in range(model.njoints - 1):
        set_joint(model, Q, k + 1, q[k])
    return Q


def compare_with_pinocchio(path, robot, rng, *, dynamics=True, states=2):
    """τ, M, q̈ (when M is regular) and the tip pose of ``robot`` against Pinocchio's reduced
    model of ``path``; returns the number of states whose forward dynamics were compared."""
    model = pin_reduced_model(path, robot)
    data = model.createData()
    fid = model.getFrameId(robot.tip_name, pin.FrameType.BODY)
    dyn = rd.dynamics(robot, backend="casadi") if dynamics else rd.kinematics(robot, backend="casadi")
    where = f"{path}: tip {robot.tip_name}"
    n_fd = 0
    for _ in range(states):
        q, qd, qdd, tau = (rng.uniform(-2.0, 2.0, robot.n) for _ in range(4))
        Q = _pin_config(model, q)
        pin.forwardKinematics(model, data, Q)
        pin.updateFramePlacements(model, data)
        # Pinocchio's world is the root link; robodyn's F_0 is the base link
        T0 = data.oMf[model.getFrameId(robot.base_name, pin.FrameType.BODY)].homogeneous
        close(np.linalg.solve(T0, data.oMf[fid].homogeneous), dyn.fk(q), 1e-10, where + " fk")
        if not dynamics:
            continue
        close(dyn.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, Q, qd, qdd), what=where + " tau")
        M = pin.crba(model, data, Q)
        M = np.triu(M) + np.triu(M, 1).T
        close(dyn.mass_matrix(q), M, what=where + " M")
        if np.linalg.cond(M) < 1e10:  # a joint that moves no mass: M singular in both
            close(dyn.forward_dynamics(q, qd, tau), pin.aba(model, data, Q, qd, tau), what=where + " qdd")
            n_fd += 1
    return n_fd


def yaml_round_trip(robot):
    back = rd.robot_from_yaml(robot_to_yaml(robot), strict=robot.strict)
    assert _same(back, robot), robot.name
    assert (back.name, back.base_name, back.tip_name, back.link_names) == (
        robot.name, robot.base_name, robot.tip_name, robot.link_names)


def sweep_file(relative, *, second_pass=True):
    """Every chain of one file, as the module docstring says; returns (chains, refusals)."""
    path = _ROOT / relative
    try:
        pin.buildModelFromUrdf(str(path))
    except Exception:  # noqa: BLE001 - Pinocchio refuses the file: nothing to compare with
        pytest.skip("Pinocchio does not load this file")
    joints, leaves = _tree(path)
    rng = np.random.default_rng(0)
    seen: set[tuple[str, ...]] = set()
    chains, refused = 0, []
    for tip in leaves:
        try:
            robot, lock = load_chain(path, tip)
        except DescriptionError as exc:
            msg = str(exc)
            # the refusals robodyn may give on a valid file: a chain of fixed joints only, or a
            # mimic joint of the chain itself (with a leader that is another joint of the file)
            assert msg.startswith(f"{path}: "), msg
            assert re.search(rf"no moving joint between base '[^']+' and tip '{re.escape(tip)}'$", msg) or \
                re.search(r": joint '[^']+': mimic joints are not supported \(it follows joint '[^']+'", msg), msg
            refused.append(msg)
            continue
        key = robot.joint_names
        compare_with_pinocchio(path, robot, rng, dynamics=key not in seen)
        seen.add(key)
        yaml_round_trip(robot)
        chains += 1
        if not second_pass:
            continue
        # the second pass: random locks off the chain, the base one joint up
        lock2 = dict(lock)
        for lj in robot.locked:
            jtype, mimic, lo, hi, _ = joints[lj.name]
            if jtype in _MOVABLE and not mimic and lj.name not in lock2:
                lock2[lj.name] = float(rng.uniform(lo, hi))
        base = None
        if robot.n >= 3 and not joints[robot.joint_names[0]][1]:
            _, _, lo, hi, _ = joints[robot.joint_names[0]]
            lock2[robot.joint_names[0]] = float(rng.uniform(lo, hi))
            base = joints[robot.joint_names[1]][4]
        r2, _ = load_chain(path, tip, base=base, lock=lock2)
        compare_with_pinocchio(path, r2, rng, states=1)
        yaml_round_trip(r2)
    assert chains, refused[:5]
    return chains, refused


# ---------------------------------------------------------------------------- the sweep
@pytest.mark.slow
@pytest.mark.skipif(_ROOT is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("relative", _FILES)
def test_every_chain_of_every_erd_urdf_matches_pinocchio(relative):
    sweep_file(relative)


# the default run: robots that tests/consistency/test_pinocchio.py does not check (a continuous
# double pendulum, a quadruped leg below a locked hip, a gripper chain whose mimic joints follow
# a locked joint, an arm of a humanoid with its base in the torso)
FAST = [
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None, {}, None, 2),
    ("solo_description/robots/solo12.urdf", "FL_FOOT", {}, None, 3),
    ("talos_data/robots/talos_left_arm.urdf", "gripper_left_motor_double_link",
     {"arm_left_2_joint": 0.2}, "arm_left_2_link", 6),
    ("baxter_description/urdf/baxter.urdf", "left_hand_camera_link", {"head_pan": 0.4, "right_s0": -0.5}, None, 7),
]


@pytest.mark.parametrize("relative, tip, lock, base, n", FAST, ids=[c[0].split("/")[-1] for c in FAST])
def test_chains_match_pinocchio(relative, tip, lock, base, n, rng):
    path = erd_path(relative)
    robot, _ = load_chain(path, tip, lock=lock, base=base)
    assert robot.n == n
    assert compare_with_pinocchio(path, robot, rng) == 2
    yaml_round_trip(robot)
