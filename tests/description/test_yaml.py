"""robodyn YAML format: reading, units, exact round trips, error messages."""

from __future__ import annotations

import math
import re
import textwrap

import numpy as np
import pytest

import robodyn as rd

from robodyn.description.dh import DHLink, rot_x, rot_z, trans
from robodyn.description.urdf import rpy_to_matrix
from robodyn.description.yamlfile import robot_to_yaml, save_yaml
from robodyn.model.io import robot_from_yaml
from robodyn.errors import DescriptionError
from robodyn.model.robot import Robot
from tests.description.conftest import erd_path


def doc(text: str) -> str:
    return textwrap.dedent(text).lstrip()


def assert_exact(r1: Robot, r2: Robot) -> None:
    """Bit-identical arrays and equal names and limits."""
    assert r1.name == r2.name and r1.n == r2.n
    assert r1.joint_names == r2.joint_names and r1.joint_types == r2.joint_types
    assert r1.link_names == r2.link_names
    assert np.array_equal(r1.gravity, r2.gravity) and np.array_equal(r1.T_tip, r2.T_tip)
    for j1, j2 in zip(r1.joints, r2.joints):
        assert np.array_equal(j1.axis, j2.axis)
        assert np.array_equal(j1.placement, j2.placement)
        for f in ("q_min", "q_max", "qd_max", "tau_max"):
            assert getattr(j1, f) == getattr(j2, f)
    for b1, b2 in zip(r1.bodies, r2.bodies):
        assert b1.mass == b2.mass
        assert np.array_equal(b1.com, b2.com) and np.array_equal(b1.inertia, b2.inertia)
    for F1, F2 in zip(r1.link_frames, r2.link_frames):
        assert np.array_equal(F1, F2)


def random_dh_robot(convention: str, *, tool: bool) -> Robot:
    rng = np.random.default_rng(7)
    links = []
    for i, jt in enumerate("RRPRR"):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag(rng.uniform(0.02, 0.03, size=3)) @ Q.T  # principal moments obey the triangle rule
        links.append(
            DHLink(
                a=float(rng.uniform(0, 0.5)), alpha=float(rng.choice([0, math.pi / 2, -math.pi / 2, 0.3])),
                d=0.0 if jt == "P" else float(rng.uniform(0, 0.3)), joint=jt,
                offset=float(rng.uniform(-1, 1)), mass=float(rng.uniform(0.5, 3)),
                com=rng.normal(size=3) * 0.1, inertia=I,
                q_min=-2.5, q_max=2.5 if i else math.inf, qd_max=3.0, tau_max=math.inf if i == 2 else 50.0,
                name=None if i == 1 else f"J{i}",
            )
        )
    T_tool = trans(0.01, 0.02, 0.1) @ rot_x(0.3) @ rot_z(-1.1) if tool else None
    return Robot.from_dh(links, convention=convention, gravity=(0.1, 0.0, -9.8), name="rnd", T_tip=T_tool)


# ---------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("tool", [False, True])
def test_dh_round_trip_is_exact(convention, tool):
    r = random_dh_robot(convention, tool=tool)
    text = robot_to_yaml(r)
    assert "dh:" in text and ".inf" in text
    back = robot_from_yaml(text)
    assert_exact(r, back)
    assert back.dh_convention == convention and back.source == "yaml"
    assert [L.as_dict() for L in back.dh] == [L.as_dict() for L in r.dh]


def test_non_dh_robot_round_trip_is_exact():
    # with_payload keeps the DH table as provenance of the geometry, but its rows no longer give
    # the last body: the joints form is written (the link frames are not the identity)
    r = random_dh_robot("standard", tool=True).with_payload(0.7, com=(0.0, 0.01, 0.03))
    assert r.dh is not None
    text = robot_to_yaml(r)
    assert "joints:" in text and "frame:" in text
    assert_exact(r, robot_from_yaml(text))


def test_urdf_robot_round_trip_is_exact(tmp_path):
    r = Robot.from_urdf(erd_path("ur_description/urdf/ur5_robot.urdf"))
    p = tmp_path / "ur5.yaml"
    save_yaml(r, p)
    back = robot_from_yaml(p)
    assert_exact(r, back)
    assert (back.base_name, back.tip_name, back.source) == ("world", "wrist_3_link", "yaml")
    assert_exact(back, robot_from_yaml(robot_to_yaml(back)))


def test_yaml_twice_is_the_same_text():
    r = random_dh_robot("modified", tool=True)
    text = robot_to_yaml(r)
    assert robot_to_yaml(robot_from_yaml(text)) == text


# ---------------------------------------------------------------------------- reading
DH_RAD = doc(
    """
    name: two
    dh:
      convention: standard
      links:
        - {a: 0.5, alpha: 1.5707963267948966, d: 0.1, joint: R, offset: 0.5235987755982988,
           mass: 2.0, com: [-0.25, 0.0, 0.01], inertia: [0.01, 0.02, 0.02],
           q_min: -1.5707963267948966, q_max: 3.141592653589793, qd_max: 3.141592653589793, tau_max: 10}
        - {a: 0.2, alpha: 0.0, theta: 0.7853981633974483, joint: P, offset: 0.05,
           mass: 1.0, com: [0.0, 0.0, -0.1], q_min: 0.0, q_max: 0.3, qd_max: 0.25}
      tool: {xyz: [0.0, 0.0, 0.12], rpy: [0.0, 0.0, 1.5707963267948966]}
    """
)
DH_DEG = doc(
    """
    name: two
    units: {angle: deg, length: mm}
    dh:
      convention: standard
      links:
        - {a: 500, alpha: 90, d: 100, joint: R, offset: 30,
           mass: 2.0, com: [-250, 0, 10], inertia: {ixx: 0.01, iyy: 0.02, izz: 0.02},
           q_min: -90, q_max: 180, qd_max: 180, tau_max: 10}
        - {a: 200, alpha: 0, theta: 45, joint: P, offset: 50,
           mass: 1.0, com: [0, 0, -100], q_min: 0, q_max: 300, qd_max: 250}
      tool: {xyz: [0, 0, 120], rpy: [0, 0, 90]}
    """
)


def test_degrees_and_millimetres_are_converted():
    r_si, r_deg = robot_from_yaml(DH_RAD), robot_from_yaml(DH_DEG)
    for j1, j2 in zip(r_si.joints, r_deg.joints):
        np.testing.assert_allclose(j1.placement, j2.placement, rtol=0, atol=1e-15)
    for b1, b2 in zip(r_si.bodies, r_deg.bodies):
        assert b1.mass == b2.mass
        np.testing.assert_allclose(b1.com, b2.com, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(b1.inertia, b2.inertia)  # inertia is never converted
    np.testing.assert_allclose(r_si.T_tip, r_deg.T_tip, rtol=0, atol=1e-15)
    for f in ("q_min", "q_max", "qd_max", "tau_max"):
        np.testing.assert_allclose(getattr(r_si.limits, f), getattr(r_deg.limits, f), rtol=1e-15)
    np.testing.assert_allclose(r_deg.limits.q_max, [math.pi, 0.3], rtol=1e-15)
    assert r_deg.dh[0].alpha == pytest.approx(math.pi / 2, abs=1e-15)


def test_joints_form_and_units():
    si = doc(
        """
        name: arm
        gravity: [0, 0, -9.81]
        base: ground
        joints:
          - name: shoulder
            type: R
            parent_pose: {xyz: [0, 0, 0.3], rpy: [0.5, 0, 0]}
            axis: [0, 0, 2]
            link: {name: upper, mass: 2, com: [0.1, 0, 0], inertia: [[0.02, 0.001, 0], [0.001, 0.03, 0], [0, 0, 0.03]]}
            limits: {q_min: -1.5707963267948966, q_max: 1.5707963267948966, qd_max: 2, tau_max: 40}
          - name: slide
            type: P
            parent_pose: {xyz: [0.5, 0, 0], rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}
            axis: [1, 0, 0]
            link: {mass: 1, com: [0, 0, 0]}
            limits: {q_min: 0, q_max: 0.2, qd_max: 0.1}
        tip: {name: flange, xyz: [0, 0, 0.05], rpy: [0, 0, 0]}
        """
    )
    mm = (
        si.replace("[0, 0, 0.3], rpy: [0.5, 0, 0]", f"[0, 0, 300], rpy: [{math.degrees(0.5)!r}, 0, 0]")
        .replace("-1.5707963267948966, q_max: 1.5707963267948966, qd_max: 2",
                 f"-90, q_max: 90, qd_max: {math.degrees(2.0)!r}")
        .replace("com: [0.1, 0, 0]", "com: [100, 0, 0]")
        .replace("[0.5, 0, 0], rotation", "[500, 0, 0], rotation")
        .replace("q_max: 0.2, qd_max: 0.1", "q_max: 200, qd_max: 100")
        .replace("[0, 0, 0.05]", "[0, 0, 50]")
    )
    mm = "units: {angle: deg, length: mm}\n" + mm
    a, b = robot_from_yaml(si), robot_from_yaml(mm)
    assert a.joint_names == ("shoulder", "slide") and a.link_names == ("upper", "link2")
    assert (a.base_name, a.tip_name, a.source) == ("ground", "flange", "yaml")
    np.testing.assert_array_equal(a.joints[0].axis, [0, 0, 1])
    np.testing.assert_array_equal(a.joints[0].placement[:3, :3], rpy_to_matrix((0.5, 0, 0)))
    np.testing.assert_array_equal(a.joints[1].placement, trans(0.5) @ rot_z(math.pi / 2).round(15))
    for x, y in zip(a.joints + a.bodies, b.joints + b.bodies):
        for f in ("placement", "axis", "com", "inertia"):
            if hasattr(x, f):
                np.testing.assert_allclose(getattr(x, f), getattr(y, f), rtol=0, atol=1e-15)
    for f in ("q_min", "q_max", "qd_max", "tau_max"):
        np.testing.assert_allclose(getattr(a.limits, f), getattr(b.limits, f), rtol=1e-15)
    np.testing.assert_allclose(a.T_tip, b.T_tip, atol=1e-15)


def test_inertia_forms_agree():
    def robot(inertia):
        return robot_from_yaml(f"joints:\n  - {{type: R, link: {{mass: 1, inertia: {inertia}}}}}\n")

    full = robot("[[1, 0.1, 0], [0.1, 2, 0.2], [0, 0.2, 2.5]]").bodies[0].inertia
    mapping = robot("{ixx: 1, iyy: 2, izz: 2.5, ixy: 0.1, iyz: 0.2}").bodies[0].inertia
    np.testing.assert_array_equal(full, mapping)
    np.testing.assert_array_equal(robot("[1, 2, 2.5]").bodies[0].inertia, np.diag([1, 2, 2.5]))


# ---------------------------------------------------------------------------- errors
JOINT = "joints:\n  - {type: R, link: {mass: 1}}\n"
DH = "dh:\n  links:\n    - {a: 1, alpha: 0, mass: 1}\n"
ERRORS = [
    ("", r"empty document"),
    ("- 1\n- 2\n", r"expected a mapping, got list"),
    ("mass: 3\n" + JOINT, r"unknown field 'mass'"),
    ("name: x\n", r"give exactly one of 'dh' \(a DH table\) or 'joints' \(explicit joints\)"),
    (JOINT + DH, r"give exactly one of 'dh' \(a DH table\) or 'joints' \(explicit joints\)"),
    ("units: {angle: grad}\n" + JOINT, r"units: unknown angle unit 'grad' \(expected 'rad' or 'deg'\)"),
    ("units: {length: inch}\n" + JOINT, r"units: unknown length unit 'inch' \(expected 'm' or 'mm'\)"),
    ("units: {time: s}\n" + JOINT, r"units: unknown field 'time'"),
    ("gravity: [0, 0]\n" + JOINT, r"field 'gravity' must be a list of 3 numbers, got \[0, 0\]"),
    ("dh:\n  convention: craig\n  links: []\n", r"dh: unknown convention 'craig' \(expected 'standard' or 'modified'\)"),
    ("dh:\n  links: []\n", r"dh: field 'links' must be a non-empty list"),
    ("dh:\n  links:\n    - {a: 1, alpha: 0}\n", r"links\[0\]: missing field 'mass'"),
    (DH + "    - {a: 1, alpha: 0, mas: 1}\n", r"links\[1\]: unknown field 'mas'"),
    (DH + "    - {a: one, alpha: 0, mass: 1}\n", r"links\[1\]: field 'a' must be a number, got 'one'"),
    (DH + "    - {a: .nan, alpha: 0, mass: 1}\n", r"links\[1\]: field 'a' is NaN or infinite"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, joint: S}\n", r"links\[1\]: unknown joint type 'S' \(expected 'R' or 'P'\)"),
    (DH + "    - {a: 1, alpha: 0, mass: -2}\n", r"links\[1\]: mass must not be negative, got -2 kg"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, theta: 0.1}\n",
     r"links\[1\]: revolute joint: theta is the joint variable; use offset"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, com: [0, 0]}\n", r"links\[1\]: field 'com' must be a list of 3 numbers, got \[0, 0\]"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, inertia: [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]}\n",
     r"links\[1\]: inertia tensor is not symmetric"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, inertia: {ixx: 1, ixq: 0}}\n", r"links\[1\]: inertia: unknown field 'ixq'"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, inertia: 5}\n",
     r"links\[1\]: field 'inertia' must be a 3x3 matrix, 3 diagonal values or a mapping ixx..iyz"),
    (DH + "  tool: {xyz: [0, 0, 1], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}\n", r"dh.tool: rotation: not a rotation matrix"),
    (DH + "  tool: {xyz: [0, 0, 1], rpy: [0, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n",
     r"dh.tool: give either 'rpy' or 'rotation', not both"),
    (DH + "  tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n",
     r"dh.tool: last row of a 4x4 pose must be \[0, 0, 0, 1\]"),
    (DH + "tip: {name: t}\n", r"'base' and 'tip' belong to the joints form; use dh.tool"),
    ("joints: []\n", r"field 'joints' must be a non-empty list"),
    ("joints:\n  - {link: {mass: 1}}\n", r"joints\[0\]: missing field 'type'"),
    ("joints:\n  - {type: H, link: {mass: 1}}\n", r"joints\[0\]: unknown joint type 'H' \(expected 'R' or 'P'\)"),
    ("joints:\n  - {type: R}\n", r"joints\[0\]: missing field 'link'"),
    ("joints:\n  - {type: R, link: {com: [0, 0, 0]}}\n", r"joints\[0\].link: missing field 'mass'"),
    ("joints:\n  - {type: R, link: {mas: 1}}\n", r"joints\[0\].link: unknown field 'mas'"),
    ("joints:\n  - {type: R, axis: [0, 0, 0], link: {mass: 1}}\n", r"joints\[0\]: field 'axis' is the zero vector"),
    ("joints:\n  - {type: R, link: {mass: 0, inertia: [1, 1, 1]}}\n", r"joints\[0\].link: zero mass with a non-zero inertia tensor"),
    ("joints:\n  - {type: R, link: {mass: 1, inertia: [1, 1, 3]}}\n",
     r"joints\[0\].link: principal moments 1, 1, 3 violate the triangle inequality"),
    ("joints:\n  - {type: R, link: {mass: 1}, limits: {q_mn: 0}}\n", r"joints\[0\].limits: unknown field 'q_mn'"),
    ("joints:\n  - {type: R, link: {mass: 1}, limits: {q_min: 1, q_max: 0}}\n",
     r"robot 'robot', joint 'joint1': q_min 1 is greater than q_max 0"),
    ("joints:\n  - {type: R, parent_pose: {xyz: [0, 0, 1], ryp: [0, 0, 0]}, link: {mass: 1}}\n",
     r"joints\[0\].parent_pose: unknown field 'ryp'"),
    (JOINT + "tip: {name: t, xyz: [0, 0, .inf]}\n", r"tip: field 'xyz' is NaN or infinite"),
    ("name: x\njoints: [\n", r"invalid YAML at line 3, column 1: expected the node content, but found '<stream end>'"),
    # values of the wrong YAML type
    ("units: {angle: [deg]}\n" + JOINT, r"units: unknown angle unit \['deg'\] \(expected 'rad' or 'deg'\)"),
    ("units: {length: {mm: 1}}\n" + JOINT, r"units: unknown length unit \{'mm': 1\} \(expected 'm' or 'mm'\)"),
    ("units: {angle: null}\n" + JOINT, r"units: unknown angle unit None \(expected 'rad' or 'deg'\)"),
    ("units: null\n" + JOINT, r"units: expected a mapping, got null"),
    ("name: [a]\n" + JOINT, r"field 'name' must be a string, got \['a'\]"),
    ("base: {a: 1}\n" + JOINT, r"field 'base' must be a string, got \{'a': 1\}"),
    ("gravity: {x: 1}\n" + JOINT, r"field 'gravity' must be a list of 3 numbers, got \{'x': 1\}"),
    ("gravity: [0, 0, true]\n" + JOINT, r"field 'gravity' must be a number, got True"),
    (JOINT + "tip: [1]\n", r"tip: expected a mapping, got list"),
    ("dh:\n  convention: [modified]\n  links: []\n", r"dh: unknown convention \['modified'\] \(expected 'standard' or 'modified'\)"),
    ("dh: [1]\n", r"dh: expected a mapping, got list"),
    ("dh:\n  links: {a: 1}\n", r"dh: field 'links' must be a non-empty list"),
    (DH + "    - [1, 2]\n", r"links\[1\]: expected a mapping, got list"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, joint: {R: 1}}\n", r"links\[1\]: unknown joint type \{'R': 1\} \(expected 'R' or 'P'\)"),
    (DH + "    - {a: 1, alpha: 0, mass: [1]}\n", r"links\[1\]: field 'mass' must be a number, got \[1\]"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, name: 7}\n", r"links\[1\]: field 'name' must be a string, got 7"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, q_min: null}\n", r"links\[1\]: field 'q_min' must be a number, got None"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, inertia: {ixx: [1]}}\n", r"links\[1\]: field 'inertia.ixx' must be a number, got \[1\]"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, inertia: [[1, 0, 0], 5, 6]}\n",
     r"links\[1\]: field 'inertia' must be a list of 3 numbers, got 5"),
    (DH + "    - {a: 1" + "0" * 400 + ", alpha: 0, mass: 1}\n", r"links\[1\]: field 'a' is too large to be a float"),
    (DH + "  tool: 3\n", r"dh.tool: expected a mapping, got int"),
    (DH + "  tool: [[1, 0, 0, 0], [0, 1, 0, 0]]\n", r"dh.tool: field 'tool' must be a 4x4 matrix \(list of rows\)"),
    ("joints: {type: R}\n", r"field 'joints' must be a non-empty list"),
    ("joints:\n  - {type: [R], link: {mass: 1}}\n", r"joints\[0\]: unknown joint type \['R'\] \(expected 'R' or 'P'\)"),
    ("joints:\n  - {type: R, link: null}\n", r"joints\[0\].link: expected a mapping, got null"),
    ("joints:\n  - {type: R, link: {mass: 1}, limits: null}\n", r"joints\[0\].limits: expected a mapping, got null"),
    ("joints:\n  - {type: R, link: {mass: 1}, limits: {q_max: [1]}}\n",
     r"joints\[0\].limits: field 'q_max' must be a number, got \[1\]"),
    ("joints:\n  - {type: R, parent_pose: [0, 0, 1], link: {mass: 1}}\n", r"joints\[0\].parent_pose: expected a mapping, got list"),
    ("joints:\n  - {type: R, parent_pose: {xyz: 1}, link: {mass: 1}}\n",
     r"joints\[0\].parent_pose: field 'xyz' must be a list of 3 numbers, got 1"),
    ("joints:\n  - {type: R, link: {mass: 1, frame: 0}}\n", r"joints\[0\].link.frame: expected a mapping, got int"),
    ("joints:\n  - {type: R, link: {mass: 1, name: {a: b}}}\n", r"joints\[0\].link: field 'name' must be a string, got \{'a': 'b'\}"),
    ("joints:\n  - {name: [q], type: R, link: {mass: 1}}\n", r"joints\[0\]: field 'name' must be a string, got \['q'\]"),
    # duplicate keys
    ("name: a\nname: b\n" + JOINT, r"invalid YAML at line 2, column 1: found duplicate key 'name'"),
    ("joints:\n  - {type: R, type: P, link: {mass: 1}}\n", r"invalid YAML at line 2, column 15: found duplicate key 'type'"),
    # magnitudes
    ("joints:\n  - {type: R, axis: [1.0e-170, 0, 0], link: {mass: 1}}\n",
     r"joints\[0\]: field 'axis' is too small to normalise \(norm 1e-170\)"),
    ("joints:\n  - {type: R, parent_pose: {xyz: [1.0e308, 0, 0]}, link: {mass: 1}}\n",
     r"joints\[0\].parent_pose: field 'xyz': 1e\+308 m is out of range \(more than 1e6 m; wrong units\?\)"),
    ("units: {length: mm}\njoints:\n  - {type: R, link: {mass: 1, com: [0, 2.0e9, 0]}}\n",
     r"joints\[0\].link: field 'com': 2e\+06 m is out of range \(more than 1e6 m; wrong units\?\)"),
    (DH + "    - {a: 1, alpha: 0, mass: 1, d: -1.0e7}\n", r"links\[1\]: field 'd': 1e\+07 m is out of range \(more than 1e6 m; wrong units\?\)"),
    ("[" * 3000 + "]" * 3000 + "\n", r"invalid YAML: nested too deeply"),
]


@pytest.mark.parametrize("text, message", ERRORS, ids=range(len(ERRORS)))
def test_errors(text, message):
    with pytest.raises(DescriptionError, match="^YAML: " + message + "$"):
        robot_from_yaml(text)


def test_error_names_the_file(tmp_path):
    p = tmp_path / "robot.yaml"
    p.write_text(DH + "    - {a: 1, alpha: 0, mass: 1}\n    - {a: 1, alpha: 0, mas: 1}\n")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": links\[2\]: unknown field 'mas'$"):
        robot_from_yaml(p)
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": links\[2\]: unknown field 'mas'$"):
        robot_from_yaml(str(p))


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(DescriptionError, match="^file not found: " + re.escape(repr(str(missing))) + "$"):
        robot_from_yaml(missing)
    with pytest.raises(DescriptionError, match=r"^file not found: 'nope.yml'$"):
        robot_from_yaml("nope.yml")


def test_yaml_merge_keys_may_be_overridden():
    r = robot_from_yaml("joints:\n  - &j {name: a, type: R, link: {mass: 1}}\n  - {<<: *j, name: b}\n")
    assert r.joint_names == ("a", "b")


def test_binary_latin1_and_directory_files(tmp_path):
    p = tmp_path / "robot.yaml"
    p.write_bytes("name: caf\xe9\n".encode("latin-1") + JOINT.encode())
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": not a UTF-8 text file \(byte 0xe9 at "
                       r"offset 9; YAML files must be UTF-8\)$"):
        robot_from_yaml(p)
    p.write_bytes(b"\x7fELF\x02\x01\x00\x00")
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": not a text file \(YAML expected\)$"):
        robot_from_yaml(str(p))
    p.write_bytes(b"\xef\xbb\xbfname: bom\n" + JOINT.encode())  # a UTF-8 BOM is fine
    assert robot_from_yaml(p).name == "bom"
    with pytest.raises(DescriptionError, match="^" + re.escape(str(tmp_path)) + r": is a directory \(a YAML file expected\)$"):
        robot_from_yaml(str(tmp_path))


def test_unsafe_yaml_is_refused():
    with pytest.raises(DescriptionError, match=r"^YAML: invalid YAML at line 1, column 7: "):
        robot_from_yaml("name: !!python/object/apply:os.system ['true']\n" + JOINT)


def test_motors_and_friction_are_not_refused():
    r = random_dh_robot("modified", tool=False).with_motors([1e-4] * 5, [100] * 5).with_friction(viscous=0.1)
    assert_exact(r, robot_from_yaml(robot_to_yaml(r)))


def test_tool_and_tip_pose_are_exclusive():
    text = DH + "  tool: {xyz: [0, 0, 1]}\n  tip_pose: {xyz: [0, 0, 1]}\n"
    with pytest.raises(DescriptionError, match=r"^YAML: dh: give either 'tool' or 'tip_pose', not both$"):
        robot_from_yaml(text)


def test_tip_pose_sets_the_tip_in_the_last_body_frame():
    r = robot_from_yaml(DH + "  tip_pose: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}\n")
    np.testing.assert_array_equal(r.T_tip, trans(0, 0, 0.5))
    assert r.dh is not None


def test_builtin_models_round_trip():
    from robodyn import models

    for name in models.available():
        r = models.get(name)
        if not isinstance(r, rd.Robot):
            continue  # the parallelogram is a LagrangianSystem, not a serial chain
        assert_exact(r, robot_from_yaml(robot_to_yaml(r)))


def test_documented_examples_load():
    """The two examples of docs/yaml-format.md."""
    from pathlib import Path

    md = Path(__file__).resolve().parents[2] / "docs" / "yaml-format.md"
    if not md.is_file():
        pytest.skip("docs/yaml-format.md not found")
    blocks = re.findall(r"```yaml\n(.*?)```", md.read_text(), flags=re.S)
    full = [b for b in blocks if "name:" in b]
    assert len(full) == 2
    dh_robot, joints_robot = (robot_from_yaml(b) for b in full)
    assert dh_robot.n == 2 and dh_robot.dh is not None
    assert joints_robot.joint_names == ("shoulder", "elbow") and joints_robot.tip_name == "flange"


# ---------------------------------------------------------------------------- motors and friction
def test_motors_and_friction_round_trip_exactly():
    base = rd.models.puma560()
    G = np.diag([62.6, 107.8, 53.7, 76.0, 71.9, 76.7]) + np.diag([0.0, 0.0, 0.0, 0.0, 1.2], k=1)
    robot = base.with_motors([2e-4] * 3 + [3.3e-5] * 3, [62.6, 107.8, 53.7, 76.0, 71.9, 76.7], coupling=G)
    robot = robot.with_friction(viscous=[1.48e-3, 8.17e-4, 1.38e-3, 7.12e-5, 8.26e-5, 3.67e-5],
                                coulomb=0.1, static=[0.2] * 6, stribeck_velocity=0.05)
    back = robot_from_yaml(robot_to_yaml(robot))
    assert back.fingerprint() == robot.fingerprint()
    np.testing.assert_array_equal(back.motors.coupling, G)
    # uncoupled motors write no coupling matrix
    text = robot_to_yaml(base.with_motors([1e-4] * 6, [50.0] * 6))
    assert "coupling" not in text and robot_from_yaml(text).motors is not None


@pytest.mark.parametrize("block, message", [
    ("motors: {inertia: 1e-4}\n", r"motors: missing field 'ratio'"),
    ("motors: {inertia: [0.001], ratio: 50}\n", r"motors: field 'inertia' must be a list of 2 numbers, got \[0.001\]"),
    ("motors: {inertia: 1e-4, ratio: 50, gear: 1}\n", r"motors: unknown field 'gear'"),
    ("motors: {inertia: -1e-4, ratio: 50}\n", r"robot 'two': motor inertia: must not be negative, got \[-0.0001, -0.0001\]"),
    ("friction: {viscous: .nan}\n", r"friction: field 'viscous' is NaN or infinite"),
    ("friction: {viscous: -1}\n", r"robot 'two': friction viscous: must not be negative"),
    ("friction: {sigma0: 1}\n", r"robot 'two': friction: sigma0 is a parameter of the LuGre model; pass model='lugre'"),
    ("friction: {lugre: 1}\n", r"friction: unknown field 'lugre'"),
])
def test_motor_and_friction_errors_name_the_file(tmp_path, block, message):
    p = tmp_path / "two.yaml"
    p.write_text("name: two\njoints:\n  - {type: R, link: {mass: 1, com: [0.5, 0, 0]}}\n"
                 "  - {type: R, parent_pose: {xyz: [1, 0, 0]}, link: {mass: 1, com: [0.5, 0, 0]}}\n" + block)
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + ": " + message):
        robot_from_yaml(p)
