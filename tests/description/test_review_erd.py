"""Review of the descriptions against Pinocchio: every serial chain of every example-robot-data
URDF, and hostile files.

The sweep takes every URDF of example-robot-data that Pinocchio loads and every leaf link of its
tree as a tip (base: the root), loads the chain with robodyn (the published inertias as they are:
``strict=False``, as Pinocchio reads them; a mimic joint that would move with the chain is
locked as robodyn's error says), and compares inverse dynamics, the mass matrix, forward
dynamics and the tip pose with Pinocchio's reduced model (every joint robodyn does not keep,
locked at robodyn's lock value: tests/_peers.py ``pin_reduced_model``; the lock values are
checked on their own against the XML), 1e-9 relative. A
second pass of each chain locks every joint off the chain at a random value within its limits,
takes the base one joint up the chain (the joint above it locked too, gravity rotated into the
base) and the tip one joint down (the last joint locked, its subtree merged into the new last
body). Chains of the same joints (tips that differ by fixed links) are compared once for the
dynamics and each for its tip pose. The sweep is slow (about 2.5 min on one core); a few chains of robots that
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
#: a mimic joint that follows a joint of the model (off the chain), or a mimic joint of the chain:
#: robodyn's error names the locks that remove it
_LOCK_HINT = re.compile(r"\(lock '([^']+)'")
_CHAIN_MIMIC = re.compile(r"\(it follows joint '([^']+)': lock '([^']+)'(?: and '([^']+)')?, or choose")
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


def _mimic_laws(path):
    """{follower: (leader, multiplier, offset)} and {joint: (lower, upper)} from the XML."""
    laws, limits = {}, {}
    for j in ET.parse(path).getroot().findall("joint"):
        m, lim = j.find("mimic"), j.find("limit")
        if m is not None:
            laws[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
        bounded = lim is not None and j.get("type") in ("revolute", "prismatic")
        limits[j.get("name")] = (float(lim.get("lower", "-inf")) if bounded else -np.inf,
                                 float(lim.get("upper", "inf")) if bounded else np.inf)
    return laws, limits


def check_lock_values(path, robot, lock):
    """Every locked joint at the value the URDF and ``lock`` give it, worked out here from the
    XML: the value asked for, the mimic law of its leader's value, or 0 clipped into its limits
    (Pinocchio's reduced model is built at robodyn's values, so they are checked on their own)."""
    laws, limits = _mimic_laws(path)

    def value(name):
        if name in lock:
            return lock[name]
        if name in laws and laws[name][0] in limits:
            leader, mult, off = laws[name]
            return mult * value(leader) + off
        return float(np.clip(0.0, *limits[name]))

    for lj in robot.locked:
        assert lj.value == pytest.approx(value(lj.name), abs=1e-15), (path, lj.name)


def load_chain(path, tip, **kwargs):
    """robodyn's chain root → ``tip`` (``strict=False``), following the locks that robodyn's
    mimic errors name: a leader of the model at 0 (clipped into its limits), a mimic joint of
    the chain at the value its leader gives it; (robot, lock), or robodyn's error."""
    lock = dict(kwargs.pop("lock", {}))
    laws = limits = None
    for _ in range(20):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DescriptionWarning)
                return rd.Robot.from_urdf(path, tip=tip, lock=lock, strict=False, **kwargs), lock
        except DescriptionError as exc:
            msg = str(exc)
            m = _LOCK_HINT.search(msg)
            if m is not None and m.group(1) not in lock:
                lock[m.group(1)] = 0.0
                continue
            m = _CHAIN_MIMIC.search(msg)
            if m is None or m.group(2) in lock:
                raise
            if laws is None:
                laws, limits = _mimic_laws(path)
            leader, follower = m.group(1), m.group(2)
            if leader not in lock:  # the leader held where robodyn holds a joint by default
                lock[leader] = float(np.clip(0.0, *limits[leader]))
            _, mult, off = laws[follower]
            lock[follower] = mult * lock[leader] + off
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
    if not any(j[0] in _MOVABLE for j in joints.values()):
        pytest.skip("no movable joint (a rigid body)")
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
                re.search(r": lock: joint '[^']+': value \S+ is outside the joint's limits", msg), msg
            refused.append(msg)
            continue
        key = robot.joint_names
        check_lock_values(path, robot, lock)
        compare_with_pinocchio(path, robot, rng, dynamics=key not in seen)
        seen.add(key)
        yaml_round_trip(robot)
        chains += 1
        if not second_pass:
            continue
        # the second pass: random locks off the chain, the base one joint up, the tip one joint
        # down (the joint beyond it locked, its subtree merged into the new last body)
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
        tip2 = tip
        if robot.n >= 4 and not joints[robot.joint_names[-1]][1]:
            _, _, lo, hi, tip2 = joints[robot.joint_names[-1]]
            lock2[robot.joint_names[-1]] = float(rng.uniform(lo, hi))
        r2, lock2 = load_chain(path, tip2, base=base, lock=lock2)
        check_lock_values(path, r2, lock2)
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


# the default run: robots that tests/consistency/test_pinocchio.py does not check: a double
# pendulum of continuous joints (Pinocchio's (cos, sin) configuration), a quadruped leg with the
# other legs locked, the Talos arm with its base one link up (the joint above locked at 0.2 rad,
# gravity rotated), Baxter's left arm with the head and the right arm locked away from 0, and a
# Tiago Pro finger behind two mimic joints (the torso lifted by 0.1 m)
FAST = [
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None, {}, None, 2),
    ("a1_description/urdf/a1.urdf", "FL_foot", {}, None, 3),  # the other calves held at their upper limit
    ("talos_data/robots/talos_left_arm.urdf", "gripper_left_motor_double_link",
     {"arm_left_2_joint": 0.2}, "arm_left_2_link", 6),
    ("baxter_description/urdf/baxter.urdf", "left_hand_camera_link", {"head_pan": 0.4, "right_s0": -0.5}, None, 7),
    # a finger behind two mimic joints: its leader and both followers locked as robodyn's errors say
    ("tiago_pro_description/robots/tiago_pro.urdf", "gripper_left_fingertip_left_link", {"torso_lift_joint": 0.1},
     None, 7),
]


@pytest.mark.parametrize("relative, tip, lock, base, n", FAST, ids=[c[0].split("/")[-1] for c in FAST])
def test_chains_match_pinocchio(relative, tip, lock, base, n, rng):
    path = erd_path(relative)
    robot, lock = load_chain(path, tip, lock=lock, base=base)
    assert robot.n == n
    check_lock_values(path, robot, lock)
    assert compare_with_pinocchio(path, robot, rng) == 2
    yaml_round_trip(robot)


# ---------------------------------------------------------------------------- hostile files
LIM = '<limit lower="-3" upper="3" effort="5" velocity="2"/>'


def _inertial(mass, diag=(0.1, 0.2, 0.25), off=(0.01, 0.02, 0.03), xyz="0.1 0.2 0.3", rpy="0 0 0"):
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/><inertia ixx="{diag[0]}" '
            f'iyy="{diag[1]}" izz="{diag[2]}" ixy="{off[0]}" ixz="{off[1]}" iyz="{off[2]}"/></inertial>')


def _joint(name, jtype, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra=LIM):
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>')


def three_link(*, axis1="0 0 1", rpy1="0 0 0", inertial_rpy="0 0 0", j2="revolute", extra=""):
    """base → j1 → l1 → j2 → l2 → j3 → l3, every joint off the axes, inertias off-diagonal."""
    return (
        '<?xml version="1.0"?>\n<robot name="hostile">'
        '<link name="base"/>'
        f'<link name="l1">{_inertial(1.0, rpy=inertial_rpy)}</link>'
        f'<link name="l2">{_inertial(2.0, diag=(0.3, 0.2, 0.4), xyz="0.3 0 0.1", rpy="0.2 0.1 -0.3")}</link>'
        f'<link name="l3">{_inertial(0.7, diag=(0.02, 0.03, 0.04), off=(0.001, 0, -0.002), xyz="0 0.1 0")}</link>'
        + _joint("j1", "revolute", "base", "l1", rpy=rpy1, axis=axis1)
        + _joint("j2", j2, "l1", "l2", xyz="1 0.2 0", rpy="0.3 -0.2 0.1", axis="1 1 0")
        + _joint("j3", "revolute", "l2", "l3", xyz="0.5 0 0.2", rpy="-1 0.4 2", axis="0 -3 4")
        + extra + "</robot>"
    )


def pin_of_text(text, tmp_path, robot):
    path = tmp_path / "hostile.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("kwargs", [
    {},  # axes of norms √2 and 5 (j2, j3)
    {"axis1": "0 0 2"},
    {"axis1": "1e-5 2e-5 -3e-5"},  # tiny but normalisable
    {"rpy1": "0.3 1.5707963267948966 0.7"},  # gimbal lock: pitch exactly π/2
    {"rpy1": "0.3 1.5707963257948966 0.7"},  # 1e-9 below it
    {"rpy1": "0.3 -1.5707963267948966 0.7"},
    {"inertial_rpy": "0.5 -0.4 2.0"},  # inertia given in a rotated inertial frame
    {"inertial_rpy": "0.3 1.5707963267948966 0.7"},
    {"j2": "continuous"},  # continuous joints carry limits that are ignored for the position
    {"j2": "prismatic"},
])
def test_hostile_geometry_matches_pinocchio(kwargs, tmp_path, rng):
    text = three_link(**kwargs)
    path = pin_of_text(text, tmp_path, None)
    robot = rd.Robot.from_urdf(path)
    assert robot.n == 3
    for j in robot.joints:
        assert abs(np.linalg.norm(j.axis) - 1.0) < 1e-15
    assert compare_with_pinocchio(path, robot, rng) == 2


def test_continuous_joint_limits_keep_velocity_and_effort_only():
    r = rd.Robot.from_urdf(three_link(j2="continuous"))
    j = r.joints[1]
    assert (j.q_min, j.q_max, j.qd_max, j.tau_max) == (-np.inf, np.inf, 2.0, 5.0)


@pytest.mark.parametrize("jtype", ["floating", "planar"])
def test_floating_and_planar_joints_off_the_chain_are_held_at_their_neutral_pose(jtype, tmp_path, rng):
    side = ('<link name="side">' + _inertial(1.5, xyz="0.2 -0.1 0.4") + "</link>"
            + _joint("js", jtype, "l2", "side", xyz="0.1 0.3 -0.2", rpy="0.4 0.5 0.6", extra=""))
    path = pin_of_text(three_link(extra=side), tmp_path, None)
    robot = rd.Robot.from_urdf(path, tip="l3")
    assert [(lj.name, lj.type, lj.value, lj.merged_into, lj.mass) for lj in robot.locked] == [
        ("js", jtype, 0.0, "l2", 1.5)]
    assert compare_with_pinocchio(path, robot, rng) == 2
    with pytest.raises(DescriptionError, match=rf"^{re.escape(str(path))}: joint 'js': {jtype} joints are not "
                       r"supported$"):
        rd.Robot.from_urdf(path, tip="side")
    with pytest.raises(DescriptionError, match=rf"^{re.escape(str(path))}: lock: joint 'js' is a {jtype} joint: it "
                       r"is locked at its neutral pose and takes no value$"):
        rd.Robot.from_urdf(path, tip="l3", lock={"js": 0.0})


@pytest.mark.parametrize("inertial, message", [
    (_inertial(0.0), "zero mass with a non-zero inertia tensor"),
    (_inertial(-1.0), "mass must not be negative, got -1 kg"),
    (_inertial(1.0, diag=(0.1, 0.1, 0.5), off=(0, 0, 0)), "principal moments 0.1, 0.1, 0.5 violate the triangle "
     "inequality"),
    # the same tensor written in a rotated inertial frame: the check does not depend on the frame
    (_inertial(1.0, diag=(0.1, 0.1, 0.5), off=(0, 0, 0), rpy="0.3 0.2 0.1"), "principal moments 0.1, 0.1, 0.5 "
     "violate the triangle inequality"),
    (_inertial(1.0, diag=(0.1, 0.1, 0.1), off=(0.2, 0, 0)), r"inertia tensor is not positive semi-definite "
     r"(smallest eigenvalue -0.1)"),
    (_inertial(float("nan")), "inertial: mass value: 'nan' is NaN or infinite"),
])
def test_impossible_inertial_data_names_the_file_and_link(inertial, message, tmp_path):
    text = three_link().replace(_inertial(0.7, diag=(0.02, 0.03, 0.04), off=(0.001, 0, -0.002), xyz="0 0.1 0"),
                                inertial)
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(DescriptionError, match=f"^{re.escape(str(path))}: link 'l3': {re.escape(message)}$"):
        rd.Robot.from_urdf(path)


@pytest.mark.parametrize("extra, message", [
    ('<link name="l1"/>', "duplicate link name 'l1'"),
    ('<link name="x"/>' + _joint("j1", "fixed", "l3", "x"), "duplicate joint name 'j1'"),
    ('<link name="x"/>' + _joint("jx", "fixed", "l3", "x") + _joint("jy", "fixed", "l2", "x"),
     "link 'x' has two parents (joints 'jx' and 'jy')"),
])
def test_duplicate_names_are_refused(extra, message):
    with pytest.raises(DescriptionError, match=f"^URDF: {re.escape(message)}$"):
        rd.Robot.from_urdf(three_link(extra=extra))


#: names with quotes, braces, newlines, C comment and preprocessor markers, shell syntax; each
#: holds the marker "Zq7" so that its absence from the generated C can be checked
HOSTILE = [f"Zq7{s}" for s in ('a"b', "a'b", "a{b}", "a\nb", "*/ x /*", "/* x", "// x", "a\\b", "$(touch /tmp/rd-x)",
                               "`id`; x", "\n#define N 0", "%s%n", "\u2028", "\t}\n")]


def test_hostile_names_are_data_only_and_never_reach_generated_c(rng):
    from xml.sax.saxutils import quoteattr

    from robodyn.kernels import build

    names = HOSTILE[:3]
    text = three_link()
    for old, new in zip(("j1", "l1", "l2"), names):
        text = text.replace(f'"{old}"', quoteattr(new))
    text = text.replace('"hostile"', quoteattr("\n".join(HOSTILE)))
    r = rd.Robot.from_urdf(text)
    assert r.joint_names == (names[0], "j2", "j3") and r.link_names == (names[1], names[2], "l3")
    assert r.name == "\n".join(HOSTILE)
    for i, s in enumerate(HOSTILE):  # every name, one at a time, as joint and link names
        t = three_link().replace('"j3"', quoteattr(s)).replace('"l3"', quoteattr(s + "_link"))
        r = rd.Robot.from_urdf(t)
        assert r.joint_names[2] == s and r.link_names[2] == s + "_link"
    # the C the kernels compile from holds no name (generated without compiling it)
    r = rd.Robot.from_urdf(text)
    dyn = rd.dynamics(r, backend="casadi")
    if build.compiler() is None:
        pytest.skip("no C compiler: kernel_source needs one")
    src = build.kernel_source("rd_mass_matrix", dyn.fingerprint, lambda: dyn._flat_function("mass_matrix")).src
    assert "Zq7" not in src


# ---------------------------------------------------------------------------- mimic joints
def mimic_text(follower_extra='<mimic joint="j2" multiplier="2" offset="0.1"/>'):
    """base → j1 → l1 → j2 → l2 → j3 (mimics j2) → l3."""
    return three_link().replace(
        _joint("j3", "revolute", "l2", "l3", xyz="0.5 0 0.2", rpy="-1 0.4 2", axis="0 -3 4"),
        _joint("j3", "revolute", "l2", "l3", xyz="0.5 0 0.2", rpy="-1 0.4 2", axis="0 -3 4",
               extra=LIM + follower_extra))


@pytest.mark.parametrize("tip", ["l3", "l2"])
@pytest.mark.parametrize("value", [0.1, 0.5])
def test_a_mimic_joint_cannot_be_held_while_its_leader_moves(tip, value):
    """Locking the follower j3 while its leader j2 stays in the model dropped the coupling
    q3 = 2 q2 + 0.1 without a word (the model held j3 fixed at 0.5 while j2 moved); it must be
    refused like a follower off the chain (test_urdf.py test_mimic_of_a_model_joint_is_refused)."""
    with pytest.raises(DescriptionError, match=r"^URDF: lock: joint 'j3' mimics joint 'j2' of the model \(multiplier "
                       r"2, offset 0\.1\), so it moves with it and cannot be held at " + re.escape(f"{value:g}") +
                       r" \(lock 'j2' too, or choose a chain without 'j3'\)$"):
        rd.Robot.from_urdf(mimic_text(), tip=tip, lock={"j3": value})


def test_a_mimic_joint_locked_with_its_leader_follows_the_law(tmp_path, rng):
    path = tmp_path / "mimic.urdf"
    path.write_text(mimic_text())
    r = rd.Robot.from_urdf(path, lock={"j2": 0.2, "j3": 0.5})
    assert r.joint_names == ("j1",) and [(lj.name, lj.value) for lj in r.locked] == [("j2", 0.2), ("j3", 0.5)]
    assert compare_with_pinocchio(path, r, rng) == 2
    with pytest.raises(DescriptionError, match=r"so its value is 0\.5, not 0\.4$"):
        rd.Robot.from_urdf(path, lock={"j2": 0.2, "j3": 0.4})


def test_a_mimic_joint_of_the_chain_names_its_leader_and_the_way_out():
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'j3': mimic joints are not supported \(it follows "
                       r"joint 'j2': lock 'j3' and 'j2', or choose a chain without 'j3'\)$"):
        rd.Robot.from_urdf(mimic_text())
    # a leader off the chain: locking the follower alone, at the value its leader gives it, is enough
    text = mimic_text('<mimic joint="jx" multiplier="-1" offset="0.25"/>').replace(
        "</robot>", '<link name="x"/>' + _joint("jx", "prismatic", "l1", "x") + "</robot>")
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'j3': mimic joints are not supported \(it follows "
                       r"joint 'jx': lock 'j3', or choose a chain without 'j3'\)$"):
        rd.Robot.from_urdf(text, tip="l3")
    r = rd.Robot.from_urdf(text, tip="l3", lock={"j3": 0.25})
    assert r.joint_names == ("j1", "j2")


def test_a_mimic_of_a_missing_joint_on_the_chain(tmp_path, rng):
    """As off the chain: an error naming the missing leader, or with strict=False a warning and
    an ordinary joint (as Pinocchio reads it; example-robot-data's alex_psyonic_hands.urdf has
    such mimics in its fingers)."""
    path = tmp_path / "mimic.urdf"
    path.write_text(mimic_text('<mimic joint="nope"/>'))
    with pytest.raises(DescriptionError, match=rf"^{re.escape(str(path))}: joint 'j3': mimics joint 'nope', which "
                       r"does not exist$"):
        rd.Robot.from_urdf(path)
    with pytest.warns(DescriptionWarning, match=r"joint 'j3': mimics joint 'nope', which does not exist \(the mimic "
                      r"is ignored: strict=False\)$"):
        r = rd.Robot.from_urdf(path, strict=False)
    assert r.joint_names == ("j1", "j2", "j3")
    assert compare_with_pinocchio(path, r, rng) == 2


def test_alex_fingers_with_missing_mimic_leaders_load_leniently(rng):
    path = erd_path("alex_description/urdf/alex_psyonic_hands.urdf")
    with pytest.raises(DescriptionError, match=r": joint 'Left_index_q2': mimics joint 'index_q1', which does not "
                       r"exist$"):
        rd.Robot.from_urdf(path, tip="Left_index_anchor", lock={"Left_index_q1": 0.0})
    robot, _ = load_chain(path, "Left_index_anchor")
    assert robot.joint_names[-2:] == ("Left_index_q1", "Left_index_q2")
    assert compare_with_pinocchio(path, robot, rng) == 2


# ---------------------------------------------------------------------------- numbers
@pytest.mark.parametrize("value", ["1_0", "1_000.5", "\u0661", "\uff11", "\u0b67.5", "1e1_0"])
def test_urdf_numbers_are_ascii_decimals(value):
    """Python's float() reads "1_0" as 10 and Unicode digits ("١", "１") as numbers; urdfdom reads
    none of them (Pinocchio loaded "1_0" as a mass of 0 kg): robodyn accepted a number that no other
    URDF reader sees. Now refused, naming the link and the field."""
    text = three_link().replace('<mass value="2.0"/>', f'<mass value="{value}"/>')
    advice = r" is not a number \(write ASCII decimal digits, e\.g\. 1\.5e-3\)$"
    with pytest.raises(DescriptionError, match=r"^URDF: link 'l2': inertial: mass value: .*" + advice):
        rd.Robot.from_urdf(text)
    text = three_link().replace('xyz="1 0.2 0"', f'xyz="1 {value} 0"')
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'j2': origin xyz: .*" + advice):
        rd.Robot.from_urdf(text)


@pytest.mark.parametrize("value, number", [("2", 2.0), ("+2", 2.0), ("2.", 2.0), (".5", 0.5), ("5E-1", 0.5),
                                           ("-2e-0", None), ("  2.0  ", 2.0), ("2e+0", 2.0), ("0002", 2.0)])
def test_urdf_numbers_in_every_decimal_form(value, number):
    text = three_link().replace('<mass value="2.0"/>', f'<mass value="{value}"/>')
    if number is None:  # read, and refused for what it is
        with pytest.raises(DescriptionError, match=r"^URDF: link 'l2': mass must not be negative, got -2 kg$"):
            rd.Robot.from_urdf(text)
    else:
        assert rd.Robot.from_urdf(text).bodies[1].mass == number


# ---------------------------------------------------------------------------- YAML round trips
YAML_NAMES = ["yes", "null", "~", "1e3", "- x", "a: b", "#c", "\n", '"q"', "'", "{x}", "[x]", "*a", "&a", "!t",
              "%x", "@x", "`x", "|", ">", " lead", "trail ", "\t", "\r\n", "\u2028", "\u2029", "\x85", "a\x85b",
              "é\x85", "\ufeff", "Gelenk ä", "関節"]


@pytest.mark.parametrize("name", YAML_NAMES)
def test_yaml_keeps_every_name(name):
    """PyYAML writes U+0085 (NEL) unescaped in a single-quoted scalar, where YAML reads it as a
    line break folded into a space: a joint named "a\\x85b" came back as "a b"."""
    r = rd.Robot(name=name, joints=(rd.Joint(name, "R", np.array([0.0, 0.0, 1.0]), np.eye(4)),),
                 bodies=(rd.Body(1.0, np.array([1.0, 0.0, 0.0]), np.eye(3) * 0.1),), link_names=(name + "L",),
                 tip_name=name + "T", base_name=name + "B")
    back = rd.robot_from_yaml(robot_to_yaml(r))
    assert (back.name, back.joint_names, back.link_names, back.tip_name, back.base_name) == (
        name, (name,), (name + "L",), name + "T", name + "B")
    assert _same(back, r)


def test_yaml_keeps_readable_unicode():
    """Names that YAML can hold as they are stay readable (not escaped) in the file."""
    name = "Gelenkarm ä 関節"
    r = rd.Robot(name=name, joints=(rd.Joint(name, "R", np.array([0.0, 0.0, 1.0]), np.eye(4)),),
                 bodies=(rd.Body(1.0, np.array([1.0, 0.0, 0.0]), np.eye(3) * 0.1),))
    text = robot_to_yaml(r)
    assert text.count(name) == 2 and rd.robot_from_yaml(text).joint_names == (name,)


# ---------------------------------------------------------------------------- small bodies
@pytest.mark.parametrize("diag, message", [
    ((-5e-10, 1e-9, 1e-9), "inertia tensor is not positive semi-definite (smallest eigenvalue -5e-10)"),
    ((1e-10, 1e-10, 9e-10), "principal moments 1e-10, 1e-10, 9e-10 violate the triangle inequality"),
    ((2e-7, 3e-7, 6e-7), "principal moments 2e-07, 3e-07, 6e-07 violate the triangle inequality"),
])
def test_impossible_inertias_of_small_bodies_are_refused(diag, message):
    """The tolerance of the inertia checks was 1e-9 kg·m² for every tensor below 1 kg·m²: a 1 g
    link with a principal moment of -5e-10 kg·m² passed strict=True. It is now relative below
    1e-3 kg·m² (1e-6 of the largest entry, above a 1e-15 kg·m² floor for round-off residue as in
    icub.urdf's 1e-20 tensors)."""
    text = three_link().replace(_inertial(0.7, diag=(0.02, 0.03, 0.04), off=(0.001, 0, -0.002), xyz="0 0.1 0"),
                                _inertial(0.001, diag=diag, off=(0, 0, 0), xyz="0.1 0.1 0"))
    with pytest.raises(DescriptionError, match=f"^URDF: link 'l3': {re.escape(message)}$"):
        rd.Robot.from_urdf(text)
    with pytest.warns(DescriptionWarning, match=re.escape(message) + r" \(accepted: strict=False\)$"):
        rd.Robot.from_urdf(text, strict=False)


@pytest.mark.parametrize("diag", [
    (1e-9, 2e-9, 3e-9),  # a thin plate: a + b = c
    (1.23457e-7, 2.34568e-7, 3.58025e-7),  # the plate written with 6 digits: a + b < c by 1e-12
    (-1e-21, 2e-21, 3e-21),  # round-off residue far below any body
    (0.1, 0.2, 0.3 + 5e-10),  # large tensors keep the 1e-9 kg·m² tolerance
])
def test_small_and_rounded_inertias_are_accepted(diag):
    text = three_link().replace(_inertial(0.7, diag=(0.02, 0.03, 0.04), off=(0.001, 0, -0.002), xyz="0 0.1 0"),
                                _inertial(0.001, diag=diag, off=(0, 0, 0), xyz="0.1 0.1 0"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)
        assert rd.Robot.from_urdf(text).bodies[2].mass == 0.001


def test_yaml_keeps_the_base_and_tip_names_of_a_dh_robot():
    """A DH robot is written as its DH table, which had no place for the base and tip names:
    ``replace(tip_name="flange")`` came back as "tool" (and base "floor" as "base")."""
    r = rd.models.planar_2r().replace(tip_name="flange", base_name="floor")
    text = robot_to_yaml(r)
    back = rd.robot_from_yaml(text)
    assert back.dh is not None and (back.tip_name, back.base_name) == ("flange", "floor")
    assert _same(back, r) and robot_to_yaml(back) == text
    assert "tip_name" not in robot_to_yaml(rd.models.planar_2r())  # the defaults are not written
    with pytest.raises(DescriptionError, match=r"^YAML: dh: field 'tip_name' must be a string, got 3$"):
        rd.robot_from_yaml(text.replace("tip_name: flange", "tip_name: 3"))


# ---------------------------------------------------------------------------- limits and axes of models
YAML_ONE = """name: x
joints:
  - name: a
    type: R
    link: {mass: 1.0, com: [0.3, 0.1, 0], inertia: [0.1, 0.2, 0.25]}
    limits: LIMITS
"""


@pytest.mark.parametrize("limits, message", [
    ("{q_max: -.inf}", "q_max -inf leaves no position (q_min -inf)"),
    ("{q_min: .inf}", "q_min inf leaves no position (q_max inf)"),
])
def test_an_empty_position_range_is_a_description_error(limits, message):
    """``q_max: -.inf`` passed the limit checks (-inf > -inf is false) and broke the model's
    mass check with a bare OverflowError ("Range exceeds valid bounds")."""
    with pytest.raises(DescriptionError, match=r"^YAML: robot 'x', joint 'a': " + re.escape(message) + "$"):
        rd.robot_from_yaml(YAML_ONE.replace("LIMITS", limits))
    with pytest.raises(DescriptionError, match=r"^robot 'dh_robot', joint 'joint1': " + re.escape(message) + "$"):
        kw = {"q_max": -np.inf} if "q_max: -" in limits else {"q_min": np.inf}
        rd.Robot.from_dh([rd.DHLink(a=1.0, alpha=0.0, mass=1.0, com=[0.5, 0, 0], inertia=[0.1, 0.1, 0.1], **kw)])


def test_a_non_unit_axis_error_shows_plain_numbers():
    with pytest.raises(DescriptionError, match=r"^robot 'x', joint 'j': axis must be a unit vector, got "
                       r"\[0\.0, 0\.0, 2\.0\]$"):
        rd.Robot(name="x", joints=(rd.Joint("j", "R", np.array([0.0, 0.0, 2.0]), np.eye(4)),),
                 bodies=(rd.Body(1.0, np.array([1.0, 0.0, 0.0]), np.eye(3) * 0.1),))
