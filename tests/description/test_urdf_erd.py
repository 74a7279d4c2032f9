"""Every example-robot-data URDF that Pinocchio loads: one chain each, compared with Pinocchio.

For each file the chain is picked automatically: root link → the child link of the joint deepest
in Pinocchio's joint tree (then the next deepest, and so on, up to the first joint). A chain may legitimately be refused by
robodyn (a mimic joint on it, or a link merged into one of its bodies whose inertial data are
physically impossible); the refusal is then checked to name such a joint or link of that very
chain, and the next leaf is tried.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from robodyn.description.urdf import robot_from_urdf
from robodyn.errors import DescriptionError
from tests.description.conftest import _erd_root, erd_path

pin = pytest.importorskip("pinocchio")

_ROOT = _erd_root()
_FILES = sorted(str(p.relative_to(_ROOT)) for p in _ROOT.rglob("*.urdf")) if _ROOT is not None else []
_PHYSICAL = re.compile(
    r": link '([^']+)': (mass must be positive|zero mass with a non-zero inertia tensor|inertia tensor is not "
    r"symmetric|inertia tensor is not positive semi-definite|principal moments .* violate the triangle inequality)"
)
_MIMIC = re.compile(r": joint '([^']+)': mimic joints are not supported$")


def _tree(path: Path):
    """(parent joint of each link, child joints of each link) straight from the XML."""
    root = ET.parse(path).getroot()
    parent, children = {}, {}
    for j in root.findall("joint"):
        rec = (j.get("name"), j.get("type"), j.find("parent").get("link"), j.find("child").get("link"),
               j.find("mimic") is not None)
        parent[rec[3]] = rec
        children.setdefault(rec[2], []).append(rec)
    return parent, children


def _chain_facts(parent, children, tip):
    """Joints on the chain root → tip, and the links merged into its bodies (robodyn's rule)."""
    chain = []
    cur = tip
    while cur in parent:
        chain.append(parent[cur])
        cur = parent[cur][2]
    chain.reverse()
    on_chain = {j[0] for j in chain}
    merged: set[str] = set()

    def attach(link):
        merged.add(link)
        for j in children.get(link, []):
            if j[0] not in on_chain and j[1] == "fixed":
                attach(j[3])

    moving_seen = False
    for j in chain:
        if j[1] != "fixed":
            moving_seen = True
        if moving_seen:
            attach(j[3])
    return chain, merged


def _motion(jtype, axis, q):
    T = np.eye(4)
    if jtype == "P":
        T[:3, 3] = axis * q
        return T
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    return T


def _compare(path, model, jid, r, rng):
    supports = list(model.supports[jid])[1:]  # pinocchio joints root → leaf (universe dropped)
    assert r.n == len(supports)
    assert r.joint_names == tuple(model.names[j] for j in supports)
    q = pin.neutral(model)
    qs = rng.uniform(-1.0, 1.0, size=r.n)
    for k, j in enumerate(supports):
        jm = model.joints[j]
        if jm.nq == 2:  # continuous joint: (cos, sin)
            q[jm.idx_q], q[jm.idx_q + 1] = np.cos(qs[k]), np.sin(qs[k])
        else:
            q[jm.idx_q] = qs[k]
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    T = np.eye(4)
    for k, (jnt, body, j) in enumerate(zip(r.joints, r.bodies, supports)):
        np.testing.assert_allclose(jnt.placement, model.jointPlacements[j].homogeneous, rtol=0, atol=1e-12)
        T = T @ np.asarray(jnt.placement) @ _motion(jnt.type, np.asarray(jnt.axis), qs[k])
        np.testing.assert_allclose(T, data.oMi[j].homogeneous, rtol=0, atol=1e-9, err_msg=f"{path}: {jnt.name}")
        I = model.inertias[j]  # the joint's own body with its fixed attachments: robodyn's body
        scale = max(1.0, I.mass)
        assert abs(I.mass - body.mass) <= 1e-12 * scale
        np.testing.assert_allclose(body.com, I.lever, rtol=0, atol=1e-10)
        np.testing.assert_allclose(body.inertia, I.inertia, rtol=0, atol=1e-10 * scale)
    f = model.frames[model.getFrameId(r.tip_name)]
    assert f.parentJoint == supports[-1]
    np.testing.assert_allclose(r.T_tip, f.placement.homogeneous, rtol=0, atol=1e-12)


@pytest.mark.skipif(_ROOT is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("relative", _FILES)
def test_a_chain_of_every_erd_urdf_matches_pinocchio(relative):
    path = _ROOT / relative
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception:  # noqa: BLE001 - Pinocchio refuses the file: nothing to compare with
        pytest.skip("Pinocchio does not load this file")
    if model.njoints <= 1:
        pytest.skip("no joint")
    parent, children = _tree(path)
    child_of = {rec[0]: rec[3] for rec in parent.values()}
    # the deepest joints first (leaves before their ancestors at equal depth)
    candidates = sorted(range(1, model.njoints), key=lambda j: (-len(model.supports[j]), j))
    rng = np.random.default_rng(0)
    refused = []
    for jid in candidates:
        tip = child_of[model.names[jid]]
        chain, merged = _chain_facts(parent, children, tip)
        try:
            r = robot_from_urdf(path, tip=tip)
        except DescriptionError as exc:
            msg = str(exc)
            m_phys, m_mimic = _PHYSICAL.search(msg), _MIMIC.search(msg)
            if m_phys:
                assert m_phys.group(1) in merged, msg  # only links that enter the model are checked
            elif m_mimic:
                assert m_mimic.group(1) in {j[0] for j in chain if j[4]}, msg
            else:
                raise
            refused.append(msg)
            continue
        _compare(path, model, jid, r, rng)
        return
    pytest.fail(f"no chain of {relative} loads: {refused}")


# ---------------------------------------------------------------------------- the reviewed files
@pytest.mark.parametrize(
    "relative, base, tip, n",
    [
        ("go1_description/urdf/go1.urdf", "trunk", "FL_calf", 3),
        ("tiago_description/robots/tiago.urdf", "torso_lift_link", "arm_7_link", 7),
        ("pr2_description/urdf/pr2.urdf", "base_footprint", "r_forearm_link", 6),
        ("b1_description/urdf/b1.urdf", "trunk", "FL_calf", 3),
        ("anymal_b_simple_description/robots/anymal.urdf", "base", "LF_SHANK", 3),
        ("anymal_c_simple_description/urdf/anymal.urdf", "base", "LF_SHANK", 3),
        ("bolt_description/robots/bolt.urdf", "base_link", "FL_UPPER_LEG", 2),
        ("hyq_description/robots/hyq_no_sensors.urdf", "base_link", "lf_upperleg", 2),
    ],
)
def test_bad_links_off_the_chain_do_not_block(relative, base, tip, n):
    """These files hold physically impossible links off the chain or in the ignored fixed base
    (go1, b1, anymal-b, hyq: ``base``/``base_link``; tiago: ``base_antenna_left_link``; pr2:
    ``sensor_mount_link``; anymal-c: ``depth_camera_front_camera``; bolt: ``FL_FOOT``)."""
    r = robot_from_urdf(erd_path(relative), base=base, tip=tip)
    assert r.n == n and r.base_name == base and r.tip_name == tip


def test_bad_link_merged_into_the_chain_is_still_an_error():
    path = erd_path("hyq_description/robots/hyq_no_sensors.urdf")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(path)) + r": link 'lf_foot': principal moments "
                       r"\S+, \S+, 3e-06 violate the triangle inequality$"):
        robot_from_urdf(path, tip="lf_lowerleg")
    path = erd_path("bolt_description/robots/bolt.urdf")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(path)) +
                       r": link 'FL_FOOT': zero mass with a non-zero inertia tensor$"):
        robot_from_urdf(path, tip="FL_LOWER_LEG")
    # the hips alone do not merge the feet
    assert robot_from_urdf(path, tip="FL_UPPER_LEG").n == 2


def test_nameless_robot_ur3(tmp_path):
    """A ``<robot>`` without ``name``: the file stem (or ``"robot"`` for XML text) is used.

    (example-robot-data's ur3.urdf has no name and also no link at all, so it is still refused, for
    the right reason; Pinocchio 4 refuses it for the missing name.)
    """
    path = erd_path("ur_description/urdf/ur3.urdf")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(path)) + r": no <link> elements$"):
        robot_from_urdf(path)
    good = erd_path("ur_description/urdf/ur3_robot.urdf")
    text = re.sub(r'<robot name="[^"]*"', "<robot", good.read_text(), count=1)
    p = tmp_path / "my_ur3.urdf"
    p.write_text(text)
    r = robot_from_urdf(p)
    assert r.name == "my_ur3" and r.n == 6
    assert robot_from_urdf(text).name == "robot"
    ref = robot_from_urdf(good)
    for a, b in zip(r.joints, ref.joints):
        np.testing.assert_array_equal(a.placement, b.placement)
