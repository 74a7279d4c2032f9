"""DH input checks (T_tip, gravity) and robot validation of homogeneous transforms and magnitudes."""

from __future__ import annotations

import re

import numpy as np
import pytest

from robodyn.description.dh import DHLink, trans
from robodyn.errors import DescriptionError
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
    with pytest.raises(DescriptionError, match=r"^robot 'dh_robot', joint 'joint2': placement translation: 1e\+08 m"):
        Robot.from_dh([LINKS[0], DHLink(a=1e8, alpha=0.0, mass=1.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))],
                      convention="modified")
