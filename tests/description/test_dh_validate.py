"""DH input checks (T_tip, gravity) and robot validation of homogeneous transforms and magnitudes."""

from __future__ import annotations

import re

import numpy as np
import pytest

from robodyn.description.dh import DHLink, trans
from robodyn.errors import DescriptionError, DescriptionWarning
from robodyn.model.robot import Body, Joint, Robot

LINKS = [DHLink(a=1.0, alpha=0.0, mass=1.0, com=(0.5, 0, 0), inertia=np.zeros((3, 3)))]
HEAD = "robot 'x': T_tip must be a 4x4 homogeneous transform"


@pytest.mark.parametrize(
    "T_tip, detail",
    [
        (np.ones((4, 4)), ": last row is [1, 1, 1, 1], not [0, 0, 0, 1]"),
        (np.eye(3), ", got an array of shape (3, 3)"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), ": its rotation part (top-left 3x3) is not a rotation matrix"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), ": its rotation part (top-left 3x3) is not a rotation matrix"),
        (np.full((4, 4), np.nan), ": it contains NaN or an infinite number"),
        ("abc", ", got 'abc'"),
    ],
)
def test_dh_T_tip_must_be_a_homogeneous_transform(T_tip, detail):
    with pytest.raises(DescriptionError, match="^" + re.escape(HEAD + detail) + "$"):
        Robot.from_dh(LINKS, T_tip=T_tip, name="x")


def test_dh_T_tip_good():
    r = Robot.from_dh(LINKS, T_tip=trans(0, 0, 0.1), name="x")
    np.testing.assert_array_equal(r.T_tip, trans(1.0, 0, 0.1))


@pytest.mark.parametrize("gravity", ["abc", [0, 0], None, [[0, 0, 1]], ["a", "b", "c"]])
def test_dh_gravity_must_be_3_numbers(gravity):
    with pytest.raises(DescriptionError, match="^" + re.escape(f"robot 'x': gravity must be 3 numbers, got {gravity!r}") + "$"):
        Robot.from_dh(LINKS, gravity=gravity, name="x")


def _robot(**over):
    kw = dict(
        name="r",
        joints=(Joint("q1", "R", (0, 0, 1), np.eye(4)),),
        bodies=(Body(1.0, (0, 0, 0), np.zeros((3, 3))),),
        link_names=("l1",),
    )
    kw.update(over)
    return Robot(**kw)


def test_robot_tip_and_link_frames_are_checked():
    bad_row = np.eye(4)
    bad_row[3] = (0, 0, 1, 1)
    skew = np.eye(4)
    skew[0, 1] = 0.5
    with pytest.raises(DescriptionError, match=r"^robot 'r': the tip frame T_tip must be a 4x4 homogeneous transform: "
                       r"last row is \[0, 0, 1, 1\], not \[0, 0, 0, 1\]$"):
        _robot(T_tip=bad_row)
    with pytest.raises(DescriptionError, match=r"^robot 'r', link 'l1': the link frame must be a 4x4 homogeneous "
                       r"transform: its rotation part \(top-left 3x3\) is not a rotation matrix$"):
        _robot(link_frames=(skew,))
    with pytest.raises(DescriptionError, match=r"^robot 'r', joint 'q1': the placement must be a 4x4 homogeneous "
                       r"transform: last row is \[0, 0, 1, 1\], not \[0, 0, 0, 1\]$"):
        _robot(joints=(Joint("q1", "R", (0, 0, 1), bad_row),))
    _robot(T_tip=trans(0, 0, 1), link_frames=(trans(1, 0, 0),))  # fine


def test_huge_lengths_are_refused():
    with pytest.raises(DescriptionError, match=r"^robot 'r', joint 'q1': placement translation: 1e\+07 m is out of "
                       r"range \(more than 1e6 m; wrong units\?\)$"):
        _robot(joints=(Joint("q1", "R", (0, 0, 1), trans(1e7, 0, 0)),))
    with pytest.raises(DescriptionError, match=r"^robot 'r': tip frame T_tip translation: 1e\+300 m is out of range"):
        _robot(T_tip=trans(0, 0, -1e300))
    with pytest.raises(DescriptionError, match=r"^robot 'r', link 'l1': com: 2e\+06 m is out of range"):
        _robot(bodies=(Body(1.0, (0, 2e6, 0), np.zeros((3, 3))),))
    with pytest.raises(DescriptionError, match=r"^robot 'dh_robot': link 2: field 'a' 1e\+08 m is out of range"):
        Robot.from_dh([LINKS[0], DHLink(a=1e8, alpha=0.0, mass=1.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))],
                      convention="modified")


# ---------------------------------------------------------------------------- DH rows (from_dh checks them)
def _row(**over):
    kw = dict(a=1.0, alpha=0.0, mass=1.0, com=(0.5, 0, 0), inertia=np.zeros((3, 3)))
    kw.update(over)
    return DHLink(**kw)


@pytest.mark.parametrize("over, message", [
    (dict(a=float("nan")), "link 2: field 'a' is NaN"),
    (dict(alpha=float("inf")), "link 2: field 'alpha' is infinite"),
    (dict(d="x"), "link 2: field 'd' must be a real number, got 'x'"),
    (dict(mass=1 + 2j), "link 2: field 'mass' must be a real number, got (1+2j)"),
    (dict(mass=True), "link 2: field 'mass' must be a real number, got True"),
    (dict(mass=-1.0), "link 2: mass must not be negative, got -1 kg"),
    (dict(mass=1e12), "link 2: mass 1e+12 kg is out of range (more than 1e+09 kg; wrong units?)"),
    (dict(inertia=np.eye(3) * (1 + 1j)), "link 2: field 'inertia' must be 3x3 or 3 numbers (real numbers), got"),
    (dict(inertia=np.eye(3) * 1e308), "link 2: inertia entry 1e+308 kg·m² is out of range"),
    (dict(inertia=[1, 2]), "link 2: field 'inertia' must be 3x3 or 3 numbers, got shape (2,)"),
    (dict(inertia=[[1, 2, 3], [4]]), "link 2: field 'inertia' must be 3x3 or 3 numbers, got"),
    (dict(com=None), "link 2: field 'com' must be 3 numbers, got None"),
    (dict(joint=["R"]), "link 2: unknown joint type ['R'] (expected 'R' or 'P')"),
    (dict(name=["x"]), "link 2: field 'name' must be a string, got ['x']"),
    (dict(q_min=1.0, q_max=0.0), "link 2: limit q_min 1 is greater than q_max 0"),
    (dict(tau_max=0.0), "link 2: limit 'tau_max' must be positive, got 0"),
    (dict(inertia=[1.0, 1.0, 3.0]), "link 2: principal moments 1, 1, 3 violate the triangle inequality"),
])
def test_dh_row_errors_name_the_row(over, message):
    with pytest.raises(DescriptionError, match="^" + re.escape("robot 'x': " + message)):
        Robot.from_dh([_row(), _row(**over)], name="x")


def test_dh_table_must_be_rows():
    for table, what in ((None, "NoneType"), ("RR", "str"), (5, "int")):
        with pytest.raises(DescriptionError, match=rf"^robot 'dh_robot': the DH table must be a sequence of "
                           rf"rd.DHLink rows, got {what}$"):
            Robot.from_dh(table)
    with pytest.raises(DescriptionError, match=r"^robot 'dh_robot': link 1: not a rd.DHLink \(got dict\)$"):
        Robot.from_dh([{"a": 1}])
    with pytest.raises(DescriptionError, match=r"^robot name must be a string, got \['a'\]$"):
        Robot.from_dh([_row()], name=["a"])


def test_massless_rows_are_fine_and_named_rows_are_named():
    r = Robot.from_dh([_row(), _row(mass=0.0, com=(0, 0, 0), name="virtual"), _row()])
    assert r.masses.tolist() == [1.0, 0.0, 1.0]
    with pytest.raises(DescriptionError, match=r"^robot 'x': link 2 \('elbow'\): field 'a' is NaN$"):
        Robot.from_dh([_row(), _row(a=float("nan"), name="elbow")], name="x")


def test_strict_false_accepts_non_physical_rows_with_one_warning_each():
    rows = [_row(inertia=[1.0, 1.0, 3.0]), _row(mass=0.0, com=(0, 0, 0), inertia=[0.0, 0.0, 0.3])]
    with pytest.warns(DescriptionWarning) as record:
        r = Robot.from_dh(rows, name="x", strict=False)
    assert [str(w.message) for w in record] == [
        "robot 'x': link 1: principal moments 1, 1, 3 violate the triangle inequality (accepted: strict=False)",
        "robot 'x': link 2: zero mass with a non-zero inertia tensor (accepted: strict=False)",
    ]
    assert not r.strict
    # NaN and negative masses stay errors
    with pytest.raises(DescriptionError, match=r"^robot 'x': link 1: mass must not be negative, got -1 kg$"):
        Robot.from_dh([_row(mass=-1.0)], name="x", strict=False)


def test_a_joint_that_moves_no_mass_is_warned_about():
    rows = [_row(), _row(mass=0.0, com=(0, 0, 0))]
    with pytest.warns(DescriptionWarning, match=r"^robot 'x': joint 'joint2' moves no mass \(every body beyond is "
                      r"massless or lies on the joint axis\); M\(q\) is singular and forward dynamics will raise "
                      r"rd.NumericalError"):
        r = Robot.from_dh(rows, name="x")
    # rotor inertia removes the singularity: no warning for the derived robot
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r.with_motors([1e-4, 1e-4], [50.0, 50.0])
        # a point mass on the last joint's axis moves no mass either
    with pytest.warns(DescriptionWarning, match=r"joint 'joint2' moves no mass"):
        Robot.from_dh([_row(), _row(a=0.0, com=(0, 0, 0.3))], name="y")
