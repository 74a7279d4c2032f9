"""URDF reader: conventions, fixed-joint merging, chain selection, errors, Pinocchio agreement."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from robodyn.description.dh import DHLink, rot_x, rot_z, trans
from robodyn.description.urdf import rpy_to_matrix
from robodyn.errors import DescriptionError, DescriptionWarning
from robodyn.model.robot import Robot
from tests.description.conftest import erd_path


# ---------------------------------------------------------------------------- helpers
def inertial(mass, diag=(0.1, 0.1, 0.1), xyz="0 0 0", rpy="0 0 0", off=(0.0, 0.0, 0.0)):
    ixy, ixz, iyz = off
    return (
        f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
        f'<inertia ixx="{diag[0]}" iyy="{diag[1]}" izz="{diag[2]}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'
        "</inertial>"
    )


def link(name, body=""):
    return f'<link name="{name}">{body}</link>'


def joint(name, jtype, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra=""):
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>'
    )


def urdf(*parts, name="test"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(parts) + "\n</robot>\n"


def two_link(**over):
    """base -> j1 (R) -> l1 -> j2 (R) -> l2."""
    parts = dict(
        base=link("base"),
        l1=link("l1", inertial(1.0)),
        l2=link("l2", inertial(2.0)),
        j1=joint("j1", "revolute", "base", "l1", extra='<limit lower="-1" upper="1" velocity="2" effort="3"/>'),
        j2=joint("j2", "revolute", "l1", "l2", xyz="1 0 0"),
    )
    parts.update(over)
    return urdf(*[p for p in parts.values() if p])


def Rx(a):
    return rot_x(a)[:3, :3]


def Rz(a):
    return rot_z(a)[:3, :3]


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


# ---------------------------------------------------------------------------- conventions
def test_rpy_is_fixed_axis_roll_pitch_yaw():
    r, p, y = 0.3, -0.7, 1.9
    np.testing.assert_allclose(rpy_to_matrix((r, p, y)), Rz(y) @ Ry(p) @ Rx(r), atol=1e-15)
    # roll first about x, then yaw about the fixed z: z -> -y -> x
    np.testing.assert_array_equal(rpy_to_matrix((math.pi / 2, 0, math.pi / 2)) @ [0, 0, 1], [1, 0, 0])


def test_rpy_matches_pinocchio():
    pin = pytest.importorskip("pinocchio")
    rng = np.random.default_rng(3)
    for rpy in rng.uniform(-3, 3, size=(5, 3)):
        np.testing.assert_allclose(rpy_to_matrix(rpy), pin.rpy.rpyToMatrix(*rpy), atol=1e-14)


def test_basic_chain_fields():
    r = Robot.from_urdf(two_link())
    assert isinstance(r, Robot)
    assert r.name == "test" and r.source == "urdf"
    assert r.joint_names == ("j1", "j2") and r.joint_types == ("R", "R")
    assert r.link_names == ("l1", "l2")
    assert (r.base_name, r.tip_name) == ("base", "l2")
    np.testing.assert_array_equal(r.gravity, [0, 0, -9.81])
    np.testing.assert_array_equal(r.joints[1].placement, trans(1, 0, 0))
    np.testing.assert_array_equal(r.T_tip, np.eye(4))
    for F in r.link_frames:
        np.testing.assert_array_equal(F, np.eye(4))
    lim = r.limits
    np.testing.assert_array_equal(lim.q_min, [-1, -np.inf])
    np.testing.assert_array_equal(lim.q_max, [1, np.inf])
    np.testing.assert_array_equal(lim.qd_max, [2, np.inf])
    np.testing.assert_array_equal(lim.tau_max, [3, np.inf])


def test_path_and_pathlike(tmp_path):
    p = tmp_path / "two.urdf"
    p.write_text(two_link())
    assert Robot.from_urdf(p).n == 2
    assert Robot.from_urdf(str(p)).n == 2
    assert Robot.from_urdf("  \n" + two_link()).n == 2


def test_joint_types_axis_and_limits():
    text = two_link(
        j1=joint("j1", "continuous", "base", "l1", axis="0 0 2",
                 extra='<limit lower="-1" upper="1" velocity="0" effort="0"/>'),
        j2=joint("j2", "prismatic", "l1", "l2", axis="1 1 0",
                 extra='<limit lower="-0.5" upper="0.25" velocity="0.1"/>'),
    )
    r = Robot.from_urdf(text)
    assert r.joint_types == ("R", "P")
    np.testing.assert_array_equal(r.joints[0].axis, [0, 0, 1])
    np.testing.assert_allclose(r.joints[1].axis, np.array([1, 1, 0]) / math.sqrt(2), rtol=0, atol=1e-16)
    lim = r.limits
    np.testing.assert_array_equal(lim.q_min, [-np.inf, -0.5])
    np.testing.assert_array_equal(lim.q_max, [np.inf, 0.25])
    np.testing.assert_array_equal(lim.qd_max, [np.inf, 0.1])
    np.testing.assert_array_equal(lim.tau_max, [np.inf, np.inf])


def test_default_axis_is_x():
    j = '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/></joint>'
    r = Robot.from_urdf(two_link(j1=j))
    np.testing.assert_array_equal(r.joints[0].axis, [1, 0, 0])
    np.testing.assert_array_equal(r.joints[0].placement, np.eye(4))


def test_inertial_origin_rotates_inertia():
    # roll = 90 deg maps y -> z, z -> -y, so diag(1, 2, 3) becomes diag(1, 3, 2)
    body = inertial(2.0, diag=(1, 2, 3), xyz="0.1 0.2 0.3", rpy=f"{math.pi / 2} 0 0")
    r = Robot.from_urdf(two_link(l1=link("l1", body)))
    b = r.bodies[0]
    assert b.mass == 2.0
    np.testing.assert_array_equal(b.com, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(b.inertia, np.diag([1, 3, 2]), atol=1e-15)
    # a general rotation: I_link = R I R^T
    rpy = (0.2, -0.4, 0.9)
    I = np.array([[1.0, 0.1, -0.05], [0.1, 1.5, 0.02], [-0.05, 0.02, 2.0]])
    body = inertial(1.0, diag=np.diag(I), rpy=" ".join(map(repr, rpy)), off=(I[0, 1], I[0, 2], I[1, 2]))
    R = Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0])
    np.testing.assert_allclose(Robot.from_urdf(two_link(l1=link("l1", body))).bodies[0].inertia,
                               R @ I @ R.T, atol=1e-15)


def test_link_without_inertial_is_massless():
    r = Robot.from_urdf(two_link(l1=link("l1")))
    assert r.bodies[0].mass == 0.0
    np.testing.assert_array_equal(r.bodies[0].inertia, np.zeros((3, 3)))


# ---------------------------------------------------------------------------- fixed joints
def test_fixed_joint_merging_conserves_mass_and_inertia():
    # l1: m=2 at its origin, diag(1, 2, 3); l1b fixed at x=1, yaw 90 deg: m=1, diag(0.1, 0.2, 0.3)
    text = urdf(
        link("base"),
        link("l1", inertial(2.0, diag=(1, 2, 3))),
        link("l1b", inertial(1.0, diag=(0.1, 0.2, 0.3))),
        link("l2", inertial(1.0)),
        joint("j1", "revolute", "base", "l1"),
        joint("f1", "fixed", "l1", "l1b", xyz="1 0 0", rpy=f"0 0 {math.pi / 2}"),
        joint("j2", "revolute", "l1b", "l2", xyz="0 0.5 0"),
    )
    r = Robot.from_urdf(text)
    assert r.n == 2
    b = r.bodies[0]
    assert b.mass == 3.0
    np.testing.assert_allclose(b.com, [1 / 3, 0, 0], atol=1e-15)
    # by hand: rotated l1b inertia diag(0.2, 0.1, 0.3); parallel-axis terms 2/9 + 4/9 on y and z
    np.testing.assert_allclose(b.inertia, np.diag([1.2, 2.1 + 2 / 3, 3.3 + 2 / 3]), atol=1e-14)
    # the placement of j2 in F_1 is the fixed origin times j2's origin
    np.testing.assert_allclose(r.joints[1].placement, trans(1, 0, 0) @ rot_z(math.pi / 2) @ trans(0, 0.5, 0),
                               atol=1e-15)


def test_fixed_joints_before_first_moving_joint_go_into_placement_and_are_ignored():
    text = urdf(
        link("world"),
        link("base", inertial(50.0)),
        link("l1", inertial(1.0)),
        joint("mount", "fixed", "world", "base", xyz="0 0 1", rpy="0 0 0.5"),
        joint("j1", "revolute", "base", "l1", xyz="0.1 0 0"),
    )
    r = Robot.from_urdf(text)
    assert r.base_name == "world" and r.n == 1
    np.testing.assert_allclose(r.joints[0].placement, trans(0, 0, 1) @ rot_z(0.5) @ trans(0.1, 0, 0), atol=1e-15)
    assert r.bodies[0].mass == 1.0


def test_side_branches_fixed_and_movable_are_merged():
    text = urdf(
        link("base"),
        link("l1", inertial(1.0)),
        link("sensor", inertial(0.5)),
        link("sensor_cap", inertial(0.25)),
        link("finger", inertial(10.0)),
        link("finger_pad", inertial(10.0)),
        link("l2", inertial(2.0)),
        link("tool", inertial(0.5)),
        joint("j1", "revolute", "base", "l1"),
        joint("fs", "fixed", "l1", "sensor", xyz="0 0 1"),
        joint("fc", "fixed", "sensor", "sensor_cap", xyz="0 0 1"),
        joint("jf", "prismatic", "sensor", "finger"),
        joint("fp", "fixed", "finger", "finger_pad"),
        joint("j2", "revolute", "l1", "l2", xyz="1 0 0"),
        joint("ft", "fixed", "l2", "tool", xyz="0 0 2"),
    )
    r = Robot.from_urdf(text, tip="l2")
    assert r.joint_names == ("j1", "j2")
    assert r.bodies[0].mass == 21.75  # l1 + sensor + cap + the finger and its pad, locked at 0
    np.testing.assert_allclose(r.bodies[0].com, [0, 0, (0.5 * 1 + 0.25 * 2 + 20 * 1) / 21.75], atol=1e-15)
    (lj,) = r.locked
    assert (lj.name, lj.type, lj.value, lj.merged_into, lj.mass) == ("jf", "P", 0.0, "l1", 20.0)
    # locked elsewhere: the finger and its pad slide 0.1 m along the joint axis (z)
    r3 = Robot.from_urdf(text, tip="l2", lock={"jf": 0.1})
    np.testing.assert_allclose(r3.bodies[0].com, [0, 0, (0.5 * 1 + 0.25 * 2 + 20 * 1.1) / 21.75], atol=1e-15)
    assert r.bodies[1].mass == 2.5  # the tool below the tip is rigidly attached
    np.testing.assert_array_equal(r.T_tip, np.eye(4))
    # tip reached through a fixed joint: T_tip is the tool pose in the last body frame
    r2 = Robot.from_urdf(text, tip="tool")
    np.testing.assert_array_equal(r2.T_tip, trans(0, 0, 2))
    assert r2.tip_name == "tool" and r2.bodies[1].mass == 2.5
    # default tip: the finger branch has a moving joint, so there are two candidates
    with pytest.raises(DescriptionError, match=r"^URDF: the tree below base 'base' has several tip "
                       r"candidates \('finger', 'l2'\); pass tip= \(--tip on the command line\)$"):
        Robot.from_urdf(text)


def test_default_tip_ignores_fixed_only_branches():
    text = two_link(extra=link("cam", inertial(1.0)), fj=joint("fcam", "fixed", "l2", "cam"))
    r = Robot.from_urdf(text)
    assert r.tip_name == "l2" and r.bodies[1].mass == 3.0


def test_base_not_root_and_tip_in_the_middle():
    text = urdf(
        link("base", inertial(5.0)),
        link("l1", inertial(1.0)),
        link("l2", inertial(2.0)),
        link("l3", inertial(3.0)),
        joint("j1", "revolute", "base", "l1"),
        joint("j2", "revolute", "l1", "l2", xyz="1 0 0"),
        joint("j3", "revolute", "l2", "l3", xyz="1 0 0"),
    )
    r = Robot.from_urdf(text, base="l1")
    assert r.joint_names == ("j2", "j3") and r.base_name == "l1"
    np.testing.assert_array_equal(r.masses, [2.0, 3.0])
    r = Robot.from_urdf(text, tip="l2")
    assert r.joint_names == ("j1", "j2")
    np.testing.assert_array_equal(r.masses, [1.0, 5.0])  # l3 hangs on j3, locked into l2
    assert [(lj.name, lj.merged_into, lj.mass) for lj in r.locked] == [("j3", "l2", 3.0)]
    # above the base: j1 is locked (fixed base), and gravity is seen from the tilted base l1
    text = text.replace('<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>', 1)  # j1 turns about x
    r = Robot.from_urdf(text, base="l1", lock={"j1": 0.5})
    assert [(lj.name, lj.value, lj.merged_into) for lj in r.locked] == [("j1", 0.5, None)]
    np.testing.assert_allclose(r.gravity, [0.0, -9.81 * math.sin(0.5), -9.81 * math.cos(0.5)], atol=1e-15)


def test_dh_and_urdf_twin_agree():
    """A planar 2R as a modified-DH table and as a hand-written URDF give the same model."""
    a1, a2, m1, m2 = 1.0, 0.8, 2.0, 1.5
    I1, I2 = np.diag([0.01, 0.2, 0.2]), np.diag([0.01, 0.1, 0.1])
    dh = Robot.from_dh(
        [
            DHLink(a=0.0, alpha=0.0, mass=m1, com=(a1 / 2, 0, 0), inertia=I1),
            DHLink(a=a1, alpha=0.0, mass=m2, com=(a2 / 2, 0, 0), inertia=I2),
        ],
        convention="modified",
        T_tip=trans(a2, 0, 0),
    )
    text = urdf(
        link("base"),
        link("l1", inertial(m1, diag=np.diag(I1), xyz=f"{a1 / 2} 0 0")),
        link("l2", inertial(m2, diag=np.diag(I2), xyz=f"{a2 / 2} 0 0")),
        link("tool"),
        joint("j1", "continuous", "base", "l1"),
        joint("j2", "continuous", "l1", "l2", xyz=f"{a1} 0 0"),
        joint("ft", "fixed", "l2", "tool", xyz=f"{a2} 0 0"),
    )
    ur = Robot.from_urdf(text, tip="tool")
    for jd, ju, bd, bu in zip(dh.joints, ur.joints, dh.bodies, ur.bodies):
        np.testing.assert_array_equal(jd.placement, ju.placement)
        np.testing.assert_array_equal(jd.axis, ju.axis)
        assert bd.mass == bu.mass
        np.testing.assert_array_equal(bd.com, bu.com)
        np.testing.assert_array_equal(bd.inertia, bu.inertia)
    np.testing.assert_array_equal(dh.T_tip, ur.T_tip)


# ---------------------------------------------------------------------------- errors
BAD = [
    # (document, expected message without the "URDF: " prefix)
    ("<robot name='x'><link name='a'></robot>", r"malformed XML at line 1, column \d+: mismatched tag"),
    ('<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY e "x">]><robot name="x"/>',
     r"document type declarations and entities are not allowed \(found '<!DOCTYPE'\)"),
    ('<robot name="x"><!ENTITY e "x"></robot>',
     r"document type declarations and entities are not allowed \(found '<!ENTITY'\)"),
    ("<model name='x'/>", r"root element is <model>, expected <robot>"),
    (two_link(base="<link/>"), r"<link> is missing attribute 'name'"),
    (two_link(j1='<joint name="j1"><parent link="base"/><child link="l1"/></joint>'),
     r"joint 'j1': <joint> is missing attribute 'type'"),
    (two_link(j1='<joint name="j1" type="revolute"><child link="l1"/></joint>'), r"joint 'j1': missing <parent>"),
    (two_link(j1='<joint name="j1" type="revolute"><parent/><child link="l1"/></joint>'),
     r"joint 'j1': <parent> is missing attribute 'link'"),
    (two_link(l1=link("l1", '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0"/></inertial>')),
     r"link 'l1': inertial: <inertia> is missing attribute 'iyz'"),
    (two_link(l1=link("l1", '<inertial><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>')),
     r"link 'l1': <inertial> has no <mass>"),
    (two_link(l1=link("l1", '<inertial><mass value="1"/></inertial>')), r"link 'l1': <inertial> has no <inertia>"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", xyz="1 a 0")), r"joint 'j2': origin xyz: 'a' is not a number"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", rpy="1 0")), r"joint 'j2': origin rpy: expected 3 numbers, got '1 0'"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", xyz="nan 0 0")), r"joint 'j2': origin xyz: 'nan' is NaN or infinite"),
    (two_link(l1=link("l1", inertial("inf"))), r"link 'l1': inertial: mass value: 'inf' is NaN or infinite"),
    (two_link(l1=link("l1", inertial("heavy"))), r"link 'l1': inertial: mass value: 'heavy' is not a number"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", extra='<limit effort="x" velocity="1"/>')),
     r"joint 'j2': limit effort: 'x' is not a number"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", extra='<limit lower="1" upper="0"/>')),
     r"joint 'j2': limit lower 1 is greater than upper 0"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", extra='<limit velocity="-1"/>')),
     r"joint 'j2': limit velocity must not be negative, got -1"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", axis="0 0 0")), r"joint 'j2': axis xyz is the zero vector"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", axis="1e-170 0 0")),
     r"joint 'j2': axis xyz is too small to normalise \(norm 1e-170\)"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", xyz="1e308 0 0")),
     r"joint 'j2': origin xyz: '1e308' is out of range \(more than 1e6 m; URDF lengths are in metres\)"),
    (two_link(l1=link("l1", inertial(1.0, xyz="0 -2e6 0"))),
     r"link 'l1': inertial: origin xyz: '-2e6' is out of range \(more than 1e6 m; URDF lengths are in metres\)"),
    (two_link(j2=joint("j2", "screw", "l1", "l2")),
     r"joint 'j2': unknown joint type 'screw' \(expected one of revolute, continuous, prismatic, fixed, floating, planar\)"),
    (two_link(j2=joint("j2", "revolute", "l1", "nowhere")), r"joint 'j2': child link 'nowhere' does not exist"),
    (two_link(j2=joint("j2", "revolute", "ghost", "l2")), r"joint 'j2': parent link 'ghost' does not exist"),
    (two_link(extra=link("l1")), r"duplicate link name 'l1'"),
    (two_link(extra=link("l3"), j3=joint("j2", "revolute", "l2", "l3")), r"duplicate joint name 'j2'"),
    (two_link(j3=joint("j3", "revolute", "base", "l2")), r"link 'l2' has two parents \(joints 'j2' and 'j3'\)"),
    (two_link(j1=joint("j1", "revolute", "l2", "l1"), base=""),
     r"the joints form a cycle through link '(l1|l2)'"),
    (two_link(extra=link("other")), r"several root links \('base', 'other'\); pass base= \(--base on the command line\)"),
    (two_link(l1=link("l1", inertial(-1.0))), r"link 'l1': mass must not be negative, got -1 kg"),
    (two_link(l1=link("l1", inertial(1.0, diag=(-1, 1, 1)))),
     r"link 'l1': inertia tensor is not positive semi-definite \(smallest eigenvalue -1\)"),
    (two_link(l1=link("l1", inertial(1.0, diag=(1, 1, 3)))),
     r"link 'l1': principal moments 1, 1, 3 violate the triangle inequality"),
    (two_link(l1=link("l1", inertial(0.0, diag=(1, 1, 1)))), r"link 'l1': zero mass with a non-zero inertia tensor"),
    (two_link(j1=joint("j1", "fixed", "base", "l1"), j2=joint("j2", "fixed", "l1", "l2")),
     r"no moving joint between base 'base' and tip 'base'"),
    (two_link(j2=joint("j2", "revolute", "l1", "l2", extra='<mimic joint="j1"/>')),
     r"joint 'j2': mimic joints are not supported \(it follows joint 'j1': lock 'j2' and 'j1', or choose a chain "
     r"without 'j2'\)"),
    (two_link(j1=joint("j1", "floating", "base", "l1")), r"joint 'j1': floating joints are not supported"),
    (two_link(j1=joint("j1", "planar", "base", "l1")), r"joint 'j1': planar joints are not supported"),
]


@pytest.mark.parametrize("text, message", BAD, ids=range(len(BAD)))
def test_errors(text, message):
    with pytest.raises(DescriptionError, match="^URDF: " + message + "$"):
        Robot.from_urdf(text)


def test_errors_name_the_file(tmp_path):
    p = tmp_path / "bad.urdf"
    p.write_text('<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n')
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": malformed XML at line 4, column 2"):
        Robot.from_urdf(p)
    p.write_text(two_link(j2=joint("j2", "revolute", "l1", "l2", xyz="1 a 0")))
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": joint 'j2': origin xyz: 'a' is not a number$"):
        Robot.from_urdf(p)


def test_base_and_tip_errors():
    text = two_link()
    with pytest.raises(DescriptionError, match=r"^URDF: base link 'nope' not found$"):
        Robot.from_urdf(text, base="nope")
    with pytest.raises(DescriptionError, match=r"^URDF: tip link 'nope' not found$"):
        Robot.from_urdf(text, tip="nope")
    with pytest.raises(DescriptionError, match=r"^URDF: no chain connects base 'l2' to tip 'l1'$"):
        Robot.from_urdf(text, base="l2", tip="l1")
    with pytest.raises(DescriptionError, match=r"^URDF: no moving joint between base 'l1' and tip 'l1'$"):
        Robot.from_urdf(text, base="l1", tip="l1")


def test_missing_file_and_bad_type(tmp_path):
    missing = tmp_path / "none.urdf"
    with pytest.raises(DescriptionError, match="^file not found: " + re.escape(repr(str(missing))) + "$"):
        Robot.from_urdf(missing)
    with pytest.raises(DescriptionError, match=r"^URDF: expected a file path or an XML string, got int$"):
        Robot.from_urdf(3)


def test_nameless_robot_takes_the_file_stem(tmp_path):
    text = two_link().replace('<robot name="test">', "<robot>")
    assert Robot.from_urdf(text).name == "robot"
    p = tmp_path / "arm.urdf"
    p.write_text(text)
    assert Robot.from_urdf(p).name == "arm"


def test_empty_path_and_directory(tmp_path):
    with pytest.raises(DescriptionError, match=r"^URDF: empty path$"):
        Robot.from_urdf("")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(tmp_path)) + r": is a directory \(a URDF file expected\)$"):
        Robot.from_urdf(tmp_path)
    with pytest.raises(DescriptionError, match="^" + re.escape(str(tmp_path)) + r": is a directory \(a URDF file expected\)$"):
        Robot.from_urdf(str(tmp_path))


BAD_INERTIA = inertial(1.0, diag=(1, 1, 3))  # violates the triangle inequality


def test_physical_checks_on_links_in_the_model_warnings_outside():
    """A physically impossible link in the fixed base gives a warning naming it; merged into a
    chain body (rigidly or through a locked joint) it is an error, or a warning with strict=False."""
    base_parts = dict(
        base=link("base", BAD_INERTIA),  # fixed base: not part of the model
        world=link("world", BAD_INERTIA),
        jw=joint("jw", "fixed", "world", "base"),
        side=link("side", inertial(1.0)),
        js=joint("js", "revolute", "l1", "side"),
        l3=link("l3", inertial(1.0)),
        j3=joint("j3", "revolute", "l2", "l3"),
    )
    with pytest.warns(DescriptionWarning) as record:
        r = Robot.from_urdf(two_link(**base_parts), base="world", tip="l2")
    assert sorted(str(w.message) for w in record) == [
        "URDF: link 'base' (fixed base, not part of the model): principal moments 1, 1, 3 violate the "
        "triangle inequality",
        "URDF: link 'world' (fixed base, not part of the model): principal moments 1, 1, 3 violate the "
        "triangle inequality",
    ]
    assert r.joint_names == ("j1", "j2") and r.masses.tolist() == [2.0, 3.0]
    for key, lname in (("side", "side"), ("l3", "l3")):
        text = two_link(**{**base_parts, key: link(lname, BAD_INERTIA)})
        with pytest.raises(DescriptionError, match=rf"^URDF: link '{lname}': principal moments 1, 1, 3 violate "
                           r"the triangle inequality$"):
            Robot.from_urdf(text, base="world", tip="l2")
        with pytest.warns(DescriptionWarning, match=rf"^URDF: link '{lname}': principal moments 1, 1, 3 violate "
                          r"the triangle inequality \(accepted: strict=False\)$"):
            assert Robot.from_urdf(text, base="world", tip="l2", strict=False).n == 2
    # a negative mass is an error inside the model, even with strict=False, and a warning outside
    text = two_link(**{**base_parts, "side": link("side", inertial(-1.0))})
    with pytest.raises(DescriptionError, match=r"^URDF: link 'side': mass must not be negative, got -1 kg$"):
        Robot.from_urdf(text, base="world", tip="l2", strict=False)
    text = two_link(**{**base_parts, "base": link("base", inertial(-1.0))})
    with pytest.warns(DescriptionWarning, match=r"^URDF: link 'base' \(fixed base, not part of the model\): "
                      r"mass must not be negative, got -1 kg$"):
        Robot.from_urdf(text, base="world", tip="l2")
    # malformed numbers are errors anywhere
    text = two_link(**{**base_parts, "side": link("side", inertial("heavy"))})
    with pytest.raises(DescriptionError, match=r"^URDF: link 'side': inertial: mass value: 'heavy' is not a number$"):
        Robot.from_urdf(text, base="world", tip="l2")
    text = two_link(**{**base_parts, "js": joint("js", "revolute", "l1", "side", xyz="0 x 0")})
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'js': origin xyz: 'x' is not a number$"):
        Robot.from_urdf(text, base="world", tip="l2")


def test_names_are_data_only():
    odd = "j'); import os #"
    r = Robot.from_urdf(two_link(j1=joint(odd.replace("'", "&apos;"), "revolute", "base", "l1")))
    assert r.joint_names[0] == odd


# ---------------------------------------------------------------------------- example-robot-data vs Pinocchio
ERD_CASES = [
    # (file, kwargs, joints locked in Pinocchio, compare the total mass and every body)
    ("ur_description/urdf/ur5_robot.urdf", {}, (), True),
    ("kinova_description/robots/kinova.urdf", {}, (), True),
    ("z1_description/urdf/z1.urdf", {}, (), True),
    ("xarm_description/urdf/xarm7.urdf", {}, (), True),
    ("so_arm_description/urdf/so100.urdf", {}, (), True),
    ("double_pendulum_description/urdf/double_pendulum.urdf", {}, (), True),
    ("panda_description/urdf/panda.urdf", {"tip": "panda_link8"}, ("panda_finger_joint1", "panda_finger_joint2"), True),
    ("panda_description/urdf/panda.urdf", {"tip": "panda_hand"}, ("panda_finger_joint1", "panda_finger_joint2"), True),
]


def _pin_model(pin, path, lock):
    model = pin.buildModelFromUrdf(str(path))
    if lock:
        model = pin.buildReducedModel(model, [model.getJointId(n) for n in lock], pin.neutral(model))
    return model


@pytest.mark.parametrize("relative, kwargs, lock, all_bodies", ERD_CASES,
                         ids=[f"{c[0].split('/')[-1]}-{c[1].get('tip', 'default')}" for c in ERD_CASES])
def test_example_robot_data_matches_pinocchio(relative, kwargs, lock, all_bodies):
    pin = pytest.importorskip("pinocchio")
    path = erd_path(relative)
    r = Robot.from_urdf(path, **kwargs)
    model = _pin_model(pin, path, lock)
    assert r.n == model.njoints - 1
    assert r.joint_names == tuple(model.names)[1:]
    n_check = r.n if all_bodies else r.n - 1
    for i in range(r.n):
        np.testing.assert_allclose(r.joints[i].placement, model.jointPlacements[i + 1].homogeneous, rtol=0, atol=1e-12)
    for i in range(n_check):
        I, b = model.inertias[i + 1], r.bodies[i]
        assert abs(I.mass - b.mass) <= 1e-12
        np.testing.assert_allclose(b.com, I.lever, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.inertia, I.inertia, rtol=0, atol=1e-12)
    if all_bodies:
        total = sum(model.inertias[i].mass for i in range(1, model.njoints))
        assert abs(r.masses.sum() - total) <= 1e-12
    if "tip" in kwargs:  # T_tip is Pinocchio's frame placement of the tip link
        f = model.frames[model.getFrameId(kwargs["tip"])]
        assert f.parentJoint == r.n
        np.testing.assert_allclose(r.T_tip, f.placement.homogeneous, rtol=0, atol=1e-12)


def test_panda_hand_holds_the_locked_fingers():
    """Pinocchio locks the fingers into the hand, and so does robodyn: the same last body."""
    pin = pytest.importorskip("pinocchio")
    path = erd_path("panda_description/urdf/panda.urdf")
    with pytest.raises(DescriptionError, match=r"several tip candidates \('panda_leftfinger', 'panda_rightfinger'\)"):
        Robot.from_urdf(path)
    arm = Robot.from_urdf(path, tip="panda_hand")
    body = arm.bodies[-1]
    assert [(lj.name, lj.value, lj.merged_into) for lj in arm.locked] == [
        ("panda_finger_joint1", 0.0, "panda_link7"), ("panda_finger_joint2", 0.0, "panda_link7")]
    I = _pin_model(pin, path, ("panda_finger_joint1", "panda_finger_joint2")).inertias[7]
    assert abs(I.mass - body.mass) <= 1e-12
    np.testing.assert_allclose(body.com, I.lever, rtol=0, atol=1e-12)
    np.testing.assert_allclose(body.inertia, I.inertia, rtol=0, atol=1e-12)
    # the right finger mimics the left: its lock value follows, and may not contradict it
    open_arm = Robot.from_urdf(path, tip="panda_hand", lock={"panda_finger_joint1": 0.04})
    assert [lj.value for lj in open_arm.locked] == [0.04, 0.04]
    with pytest.raises(DescriptionError, match=r"lock: joint 'panda_finger_joint2' mimics 'panda_finger_joint1' "
                       r"\(multiplier 1, offset 0\), so its value is 0.04, not 0.02$"):
        Robot.from_urdf(path, tip="panda_hand", lock={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.02})


# ---------------------------------------------------------------------------- locks
LOCK_TEXT = urdf(
    link("base"),
    link("l1", inertial(1.0)),
    link("l2", inertial(2.0)),
    link("finger", inertial(0.5)),
    link("finger2", inertial(0.5)),
    joint("j1", "revolute", "base", "l1"),
    joint("j2", "revolute", "l1", "l2", xyz="1 0 0"),
    joint("jf", "prismatic", "l2", "finger", extra='<limit lower="0.01" upper="0.04"/>'),
    joint("jf2", "prismatic", "l2", "finger2", extra='<limit lower="-1" upper="1"/><mimic joint="jf" multiplier="-1"/>'),
)


def test_default_lock_is_zero_clipped_into_the_limits_and_mimics_follow():
    r = Robot.from_urdf(LOCK_TEXT, tip="l2")
    assert [(lj.name, lj.value) for lj in r.locked] == [("jf", 0.01), ("jf2", -0.01)]
    assert r.bodies[1].mass == 3.0


@pytest.mark.parametrize("lock, message", [
    ({"nope": 0.0}, "lock: no joint named 'nope'"),
    ({"jf": 0.5}, "lock: joint 'jf': value 0.5 is outside the joint's limits [0.01, 0.04]"),
    ({"jf": float("nan")}, "lock: joint 'jf': the value must be finite, got nan"),
    ({"jf": "open"}, "lock: joint 'jf': the value must be a real number, got 'open'"),
    ({"jf": 1j}, "lock: joint 'jf': the value must be a real number, got 1j"),
    ({"jf2": 0.3}, "lock: joint 'jf2' mimics 'jf' (multiplier -1, offset 0), so its value is -0.01, not 0.3"),
    ({"j1": 0.1, "j2": 0.2}, "no moving joint between base 'base' and tip 'l2'"),
])
def test_bad_locks_are_refused(lock, message):
    with pytest.raises(DescriptionError, match="^URDF: " + re.escape(message) + "$"):
        Robot.from_urdf(LOCK_TEXT, tip="l2", lock=lock)


def test_lock_must_be_a_dict():
    with pytest.raises(DescriptionError, match=r"^lock: expected a dict of joint names to positions, got list$"):
        Robot.from_urdf(LOCK_TEXT, tip="l2", lock=["jf"])


def test_a_chain_joint_can_be_locked():
    r = Robot.from_urdf(LOCK_TEXT, tip="l2", lock={"j2": 0.3})
    assert r.joint_names == ("j1",) and r.bodies[0].mass == 4.0
    assert [(lj.name, lj.merged_into) for lj in r.locked][0] == ("j2", "l1")


def test_mimic_of_a_model_joint_is_refused():
    text = two_link(extra=link("f", inertial(1.0)),
                    fj=joint("jf", "revolute", "l1", "f", extra='<mimic joint="j1"/>'))
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'jf': mimics joint 'j1' of the model, so it moves "
                       r"with it; mimic joints are not supported \(lock 'j1', or choose a chain without 'jf'\)$"):
        Robot.from_urdf(text, tip="l2")


def test_joint_dynamics_are_read_and_applied_on_request():
    text = two_link(j1=joint("j1", "revolute", "base", "l1", extra='<dynamics damping="0.5" friction="1.5"/>'))
    r = Robot.from_urdf(text)
    assert r.friction is None and r.declared_friction == ((0.5, 1.5), (0.0, 0.0))
    assert "not applied" in r.summary()
    f = Robot.from_urdf(text, friction=True)
    np.testing.assert_array_equal(f.friction.viscous, [0.5, 0.0])
    np.testing.assert_array_equal(f.friction.coulomb, [[1.5, 1.5], [0.0, 0.0]])  # (q̇ > 0, q̇ < 0)
    with pytest.raises(DescriptionError, match=r"^URDF: joint 'j1': dynamics damping must not be negative, got -1$"):
        Robot.from_urdf(two_link(j1=joint("j1", "revolute", "base", "l1", extra='<dynamics damping="-1"/>')))


def test_long_fixed_chains_do_not_recurse():
    parts = [link("base"), link("l1", inertial(1.0)), joint("j1", "revolute", "base", "l1")]
    prev = "l1"
    for k in range(3000):
        parts += [link(f"f{k}", inertial(0.001)), joint(f"fj{k}", "fixed", prev, f"f{k}", xyz="0 0 0.001")]
        prev = f"f{k}"
    r = Robot.from_urdf(urdf(*parts), tip="f2999")
    assert r.n == 1 and abs(r.masses[0] - 4.0) < 1e-9
    np.testing.assert_allclose(r.T_tip[:3, 3], [0, 0, 3.0], atol=1e-12)


def test_too_many_moving_joints_are_refused_quickly():
    import time

    parts = [link("l0")]
    for k in range(1, 1202):
        parts += [link(f"l{k}", inertial(1.0)), joint(f"j{k}", "revolute", f"l{k - 1}", f"l{k}", xyz="0.1 0 0")]
    t0 = time.perf_counter()
    with pytest.raises(DescriptionError, match=r"^URDF: robot 'test': 1201 moving joints; robodyn models chains of at "
                       r"most 1000 \(lock joints or choose a shorter chain\)$"):
        Robot.from_urdf(urdf(*parts))
    assert time.perf_counter() - t0 < 2.0


def test_huge_inertia_is_out_of_range_not_a_linalg_error():
    text = two_link(l2=link("l2", inertial(1.0, diag=(1e308, 1e308, 1e308))))
    with pytest.raises(DescriptionError, match=r"^URDF: link 'l2': inertia entry 1e\+308 kg·m² is out of range"):
        Robot.from_urdf(text)
    text = two_link(l2=link("l2", inertial(1e300)))
    with pytest.raises(DescriptionError, match=r"^URDF: link 'l2': mass 1e\+300 kg is out of range"):
        Robot.from_urdf(text)
