"""Every example-robot-data URDF that Pinocchio loads: one chain each, compared with Pinocchio's
reduced model (every joint off the chain locked at robodyn's lock values).

For each file the chain is picked automatically: root link → the child link of the joint deepest
in Pinocchio's joint tree (then the next deepest, and so on, up to the first joint). A chain may
legitimately be refused by robodyn (a mimic joint that would move with the chain, or a link
merged into one of its bodies whose inertial data are physically impossible); the refusal is
then checked to name such a joint or link of that very chain, and the next leaf is tried.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from robodyn.model.robot import Robot

robot_from_urdf = Robot.from_urdf
from robodyn.errors import DescriptionError, DescriptionWarning
from tests._peers import pin_reduced_model
from tests.description.conftest import _erd_root, erd_path

pin = pytest.importorskip("pinocchio")

_ROOT = _erd_root()
_FILES = sorted(str(p.relative_to(_ROOT)) for p in _ROOT.rglob("*.urdf")) if _ROOT is not None else []
_PHYSICAL = re.compile(
    r": link '([^']+)': (mass must not be negative|zero mass with a non-zero inertia tensor|inertia tensor is not "
    r"symmetric|inertia tensor is not positive semi-definite|principal moments .* violate the triangle inequality)"
)
_MIMIC = re.compile(r": joint '([^']+)': (mimic joints are not supported|mimics joint '([^']+)' of the model)")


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
    """Joints on the chain root → tip, and the links that enter the model: every link below the
    first moving joint of the chain (the rest is locked and merged into the bodies)."""
    chain = []
    cur = tip
    while cur in parent:
        chain.append(parent[cur])
        cur = parent[cur][2]
    chain.reverse()
    first = next((j for j in chain if j[1] != "fixed"), None)
    merged: set[str] = set()
    stack = [first[3]] if first is not None else []
    while stack:
        link = stack.pop()
        merged.add(link)
        stack.extend(j[3] for j in children.get(link, []))
    return chain, merged


def _motion(jtype, axis, q):
    T = np.eye(4)
    if jtype == "P":
        T[:3, 3] = axis * q
        return T
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    return T


def _compare(path, r, rng):
    model = pin_reduced_model(path, r)  # robodyn's joints, in order
    supports = list(range(1, model.njoints))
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
    f = model.frames[model.getFrameId(r.tip_name, pin.FrameType.BODY)]
    assert f.parentJoint == supports[-1]
    np.testing.assert_allclose(r.T_tip, f.placement.homogeneous, rtol=0, atol=1e-12)


@pytest.mark.skipif(_ROOT is None, reason="example-robot-data is not installed")
@pytest.mark.filterwarnings("ignore::robodyn.errors.DescriptionWarning")  # bad links in fixed bases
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
            if m_phys or "which does not exist" in msg:
                if m_phys:
                    assert m_phys.group(1) in merged, msg  # only links that enter the model are checked
                # published data as it is: strict=False loads it (with warnings), as Pinocchio does
                try:
                    r = robot_from_urdf(path, tip=tip, strict=False)
                except DescriptionError as exc2:
                    m_mimic = _MIMIC.search(str(exc2))
                    assert m_mimic, str(exc2)
                    refused.append(str(exc2))
                    continue
                _compare(path, r, rng)
                return
            if m_mimic:
                # a mimic joint on the chain, or one off it that follows a joint of the chain
                assert m_mimic.group(1) in {j[0] for j in chain if j[4]} or m_mimic.group(3) in {
                    j[0] for j in chain}, msg
                refused.append(msg)
                continue
            raise
        _compare(path, r, rng)
        return
    pytest.fail(f"no chain of {relative} loads: {sorted(set(refused))[:5]}")


# ---------------------------------------------------------------------------- the reviewed files
@pytest.mark.parametrize(
    "relative, base, tip, n, bad",
    [
        ("go1_description/urdf/go1.urdf", "trunk", "FL_calf", 3, None),
        ("tiago_description/robots/tiago.urdf", "torso_lift_link", "arm_7_link", 7, None),
        ("b1_description/urdf/b1.urdf", "trunk", "FL_calf", 3, None),
        ("anymal_b_simple_description/robots/anymal.urdf", "base", "LF_SHANK", 3, None),
        ("anymal_c_simple_description/urdf/anymal.urdf", "base", "LF_SHANK", 3, None),
        # a bad link hangs off the chain through a locked joint: it enters the model
        ("pr2_description/urdf/pr2.urdf", "base_footprint", "r_forearm_link", 6, "sensor_mount_link"),
        ("bolt_description/robots/bolt.urdf", "base_link", "FL_UPPER_LEG", 2, "FL_FOOT"),
        ("hyq_description/robots/hyq_no_sensors.urdf", "base_link", "lf_upperleg", 2, "lf_foot"),
    ],
)
@pytest.mark.filterwarnings("ignore::robodyn.errors.DescriptionWarning")
def test_bad_links_outside_the_model_do_not_block(relative, base, tip, n, bad):
    """These files hold physically impossible links in the fixed base (go1, b1, anymal-b:
    ``base``/``trunk``; tiago: ``base_antenna_left_link``; anymal-c: ``depth_camera_front_camera``),
    which give warnings only, and links that the locked branches bring into the model (pr2:
    ``sensor_mount_link`` on the head; bolt: ``FL_FOOT`` below the locked knee; hyq:
    ``lf_foot``), which are errors unless ``strict=False``."""
    path = erd_path(relative)
    if bad is None:
        r = robot_from_urdf(path, base=base, tip=tip)
    else:
        with pytest.raises(DescriptionError, match=f"^{re.escape(str(path))}: link '{bad}': "):
            robot_from_urdf(path, base=base, tip=tip)
        r = robot_from_urdf(path, base=base, tip=tip, strict=False)
        assert not r.strict and "strict=False" in r.summary()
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
    with pytest.warns(DescriptionWarning, match=r"link 'FL_FOOT': zero mass with a non-zero inertia tensor "
                      r"\(accepted: strict=False\)$"):
        assert robot_from_urdf(path, tip="FL_LOWER_LEG", strict=False).n == 3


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
