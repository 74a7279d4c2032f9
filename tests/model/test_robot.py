"""The immutable Robot: derived robots and their validation."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd


@pytest.fixture
def robot():
    return rd.models.planar_2r()


def test_robot_is_immutable(robot):
    with pytest.raises(Exception):
        robot.name = "x"
    with pytest.raises(ValueError):
        robot.gravity[0] = 1.0
    with pytest.raises(ValueError):
        robot.joints[0].placement[0, 0] = 2.0


def test_with_payload_adds_mass_at_the_tip(robot, rng):
    heavy = robot.with_payload(2.0)
    assert heavy.masses.sum() == pytest.approx(robot.masses.sum() + 2.0)
    q = rng.uniform(-2, 2, size=2)
    # a point mass at the tip of a planar 2R: extra gravity torque = m g0 (J_v^T e_y)
    J = rd.kinematics(robot).jacobian(q)
    extra = rd.dynamics(heavy).gravity(q) - rd.dynamics(robot).gravity(q)
    np.testing.assert_allclose(extra, 2.0 * 9.81 * J[1], atol=1e-10)
    assert robot.masses.sum() == pytest.approx(rd.models.planar_2r().masses.sum())  # unchanged


def test_with_gravity_and_zero_gravity(robot, rng):
    space = robot.with_gravity([0.0, 0.0, 0.0])
    np.testing.assert_array_equal(rd.dynamics(space).gravity(rng.normal(size=(4, 2))), 0.0)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda r: r.with_motors([1, 2, 3], [1, 1]), "robot 'planar_2r': motor inertia: expected a number or 2 numbers (one per joint), got shape (3,)"),
        (lambda r: r.with_motors(-1.0, 10), "robot 'planar_2r': motor inertia: must not be negative, got [-1.0, -1.0]"),
        (lambda r: r.with_motors(1e-4, 0), "robot 'planar_2r': motor ratio: must not be zero, got [0.0, 0.0]"),
        (lambda r: r.with_motors(1e-4, 10, coupling=np.ones((2, 2))), "robot 'planar_2r': motor coupling matrix is singular"),
        (lambda r: r.with_motors(1e-4, [10, 5], coupling=[[10, 0], [3, 6]]),
         "robot 'planar_2r': motor ratio of joint 2 is 5 but the coupling Γ (θ_m = Γ q) has 6 on its diagonal: "
         "the dynamics use Γ, so give ratio = diag(Γ)"),
        (lambda r: r.with_motors(float("nan"), 10), "robot 'planar_2r': motor inertia: contains NaN or an infinite number"),
        (lambda r: r.with_friction(viscous=[1, 2, 3]), "robot 'planar_2r': friction viscous: expected a number or 2 numbers (one per joint), got shape (3,)"),
        (lambda r: r.with_friction(coulomb=-0.1),
         "robot 'planar_2r': friction coulomb: must not be negative, got [[-0.1, -0.1], [-0.1, -0.1]]"),
        (lambda r: r.with_friction(stribeck_velocity=0.0), "robot 'planar_2r': friction stribeck_velocity: must be positive, got [0.0, 0.0]"),
        (lambda r: r.with_payload("x"), "payload mass: must be a positive finite number, got 'x'"),
        (lambda r: r.with_payload(-1.0), "payload mass: must be a positive finite number, got -1.0"),
    ],
)
def test_bad_derived_robots_are_refused(robot, make, message):
    with pytest.raises(rd.DescriptionError) as info:
        make(robot)
    assert str(info.value) == message


def test_limits_and_names(robot):
    lim = robot.limits
    assert lim.q_min.shape == (2,) and np.all(lim.qd_max == np.inf)
    assert robot.joint_names == ("joint1", "joint2") and robot.joint_types == ("R", "R")


def test_motors_and_friction_are_validated_on_every_construction():
    import robodyn as rd

    r = rd.models.planar_2r()
    with pytest.raises(rd.DescriptionError, match=r"^robot 'planar_2r': motor inertia: must not be negative, got "
                       r"\[-1.0, 1.0\]$"):
        r.replace(motors=rd.Motors(np.array([-1.0, 1.0]), np.array([1.0, 1.0]), np.eye(2)))
    with pytest.raises(rd.DescriptionError, match=r"^robot 'planar_2r': motor coupling matrix is singular$"):
        r.with_motors([1e-4, 1e-4], [10.0, 10.0], coupling=np.ones((2, 2)))
    with pytest.raises(rd.DescriptionError, match=r"^robot 'planar_2r': friction stribeck_velocity: must be "
                       r"positive, got \[0.0, 0.0\]$"):
        r.with_friction(stribeck_velocity=0.0)


def test_lugre_parameters_are_refused_not_ignored():
    import robodyn as rd

    # the static model would ignore them: sigma0/sigma1 need model="lugre" (tests/extensions/test_lugre.py)
    with pytest.raises(rd.DescriptionError, match=r"sigma0 is a parameter of the LuGre model; pass model='lugre'"):
        rd.models.planar_2r().with_friction(viscous=0.1, sigma0=1e5)
