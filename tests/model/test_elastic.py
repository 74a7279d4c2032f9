"""The elastic-joint robot as a model: protocol, validation (exact messages), derived models, built-ins."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import robodyn as rd
from robodyn import models


@pytest.fixture
def arm():
    return rd.models.planar_2r()


@pytest.fixture
def elastic(arm):
    return rd.ElasticJointRobot(arm, [100.0, 80.0], [0.05, 0.04], damping=[0.1, 0.0])


# --------------------------------------------------------------------------- the model protocol
def test_it_is_a_model_of_2n_coordinates_and_n_inputs(elastic):
    assert isinstance(elastic, rd.Model)
    assert elastic.n == 4 and elastic.n_links == 2
    assert elastic.coordinates == ("q1", "q2", "theta1", "theta2")
    assert elastic.inputs == ("tau1", "tau2")
    assert elastic.state_layout == (("q", 4), ("qd", 4))
    assert elastic.name == "planar_2r_elastic"
    assert repr(elastic) == "ElasticJointRobot(name='planar_2r_elastic', N=2, n=4)"


def test_parameters_are_stored_as_read_only_float_vectors(arm):
    e = rd.ElasticJointRobot(arm, 100.0, 0.05)  # scalars: one value for every joint
    np.testing.assert_array_equal(e.stiffness, [100.0, 100.0])
    np.testing.assert_array_equal(e.motor_inertia, [0.05, 0.05])
    np.testing.assert_array_equal(e.damping, [0.0, 0.0])
    assert not e.has_damping
    for a in (e.stiffness, e.motor_inertia, e.damping):
        assert a.dtype == np.float64 and not a.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.stiffness = np.ones(2)  # type: ignore[misc]


def test_the_fingerprint_follows_every_parameter(elastic, arm):
    fp = elastic.fingerprint()
    assert fp == rd.ElasticJointRobot(arm, [100.0, 80.0], [0.05, 0.04], damping=[0.1, 0.0]).fingerprint()
    assert fp != arm.fingerprint()
    others = [
        elastic.with_stiffness([100.0, 81.0]),
        elastic.with_motor_inertia([0.05, 0.041]),
        elastic.with_damping([0.1, 0.01]),
        elastic.with_damping(None),
        elastic.with_payload(0.5),
        elastic.with_gravity([0.0, 0.0, -9.81]),
    ]
    assert len({fp, *(o.fingerprint() for o in others)}) == 1 + len(others)


def test_with_methods_return_new_models_and_leave_the_original(elastic):
    stiffer = elastic.with_stiffness(1e4)
    np.testing.assert_array_equal(stiffer.stiffness, [1e4, 1e4])
    np.testing.assert_array_equal(elastic.stiffness, [100.0, 80.0])
    np.testing.assert_array_equal(stiffer.motor_inertia, elastic.motor_inertia)
    np.testing.assert_array_equal(stiffer.damping, elastic.damping)
    loaded = elastic.with_payload(0.5)
    assert loaded.robot.bodies[-1].mass == pytest.approx(elastic.robot.bodies[-1].mass + 0.5)
    assert elastic.with_damping(None).damping.tolist() == [0.0, 0.0]


def test_rigid_limit_is_the_robot_with_the_motor_inertia_added(elastic):
    rigid = elastic.rigid_limit()
    assert isinstance(rigid, rd.Robot) and rigid.n == 2
    np.testing.assert_array_equal(rigid.motors.reflected_inertia, np.diag([0.05, 0.04]))


def test_summary_lists_the_parameters_per_joint(elastic):
    text = elastic.summary()
    lines = text.splitlines()
    assert lines[0] == ("planar_2r_elastic: elastic-joint robot, N = 2 joints, n = 4 coordinates "
                        "(q links, θ motors), 2 motor torque inputs")
    assert re.fullmatch(r"joint1\s+R\s+100\s+0\.05\s+0\.1", lines[2])
    assert re.fullmatch(r"joint2\s+R\s+80\s+0\.04\s+0", lines[3])
    assert "planar_2r: 2 joints (RR)" in text


# --------------------------------------------------------------------------- validation
def _raises(message, *args, **kwargs):
    with pytest.raises(rd.DescriptionError) as exc:
        rd.ElasticJointRobot(*args, **kwargs)
    assert str(exc.value) == message


def test_the_robot_must_be_a_rigid_robot():
    _raises("ElasticJointRobot: robot must be a robodyn.Robot, got str", "planar_2r", 1.0, 1.0)


def test_a_robot_with_motors_is_refused(arm):
    _raises(
        "elastic robot 'planar_2r': the robot already has motors; give their inertia as motor_inertia "
        "(B_m = I_m n_r², kg·m²) on the robot without motors",
        arm.with_motors([1e-4, 1e-4], [100.0, 100.0]), 100.0, 0.05,
    )


def test_a_robot_with_friction_keeps_it_on_the_motor_side(arm):
    e = rd.ElasticJointRobot(arm.with_friction(viscous=0.1, coulomb=0.2), 100.0, 0.05)
    assert e.robot.friction is not None
    assert e.rigid_limit().friction is not None  # K → ∞: the rigid robot with the same friction
    np.testing.assert_array_equal(e.rigid_limit().friction.viscous, [0.1, 0.1])
    assert "friction: the links' friction below acts on the motor side" in e.summary()
    assert e.fingerprint() != rd.ElasticJointRobot(arm, 100.0, 0.05).fingerprint()


@pytest.mark.parametrize("kwargs, message", [
    (dict(stiffness=[1.0, 2.0, 3.0]),
     "stiffness must be a scalar or have shape (2,) (one per joint), got shape (3,)"),
    (dict(stiffness=[[1.0, 0.0], [0.0, 2.0]]),
     "stiffness must be a scalar or have shape (2,) (one per joint), got shape (2, 2)"),
    (dict(stiffness=[1.0, np.inf]), "stiffness must be finite, got [1.0, inf]"),
    (dict(stiffness=[1.0, np.nan]), "stiffness must be finite, got [1.0, nan]"),
    (dict(stiffness=[1.0, 0.0]), "stiffness must be > 0 (N·m/rad or N/m), got [1.0, 0.0]"),
    (dict(stiffness="stiff"), "stiffness must be real numbers, got 'stiff'"),
    (dict(motor_inertia=[0.05, -0.01]), "motor_inertia must be > 0 (kg·m²), got [0.05, -0.01]"),
    (dict(motor_inertia=0.0), "motor_inertia must be > 0 (kg·m²), got [0.0, 0.0]"),
    (dict(damping=[-0.1, 0.0]), "damping must be >= 0 (N·m·s/rad or N·s/m), got [-0.1, 0.0]"),
    (dict(damping=[0.1]), "damping must be a scalar or have shape (2,) (one per joint), got shape (1,)"),
])
def test_parameters_are_checked(arm, kwargs, message):
    args = dict(stiffness=[100.0, 80.0], motor_inertia=[0.05, 0.04]) | kwargs
    _raises(f"elastic robot 'planar_2r': {message}", arm, **args)


def test_derived_models_are_checked_again(elastic):
    with pytest.raises(rd.DescriptionError, match=re.escape("stiffness must be > 0")):
        elastic.with_stiffness(-1.0)


# --------------------------------------------------------------------------- built-ins
def test_the_builtins_are_in_the_catalog():
    assert {"flexible_joint", "planar_2r_elastic"} <= set(models.available())
    assert models.parameters("flexible_joint") == (
        "stiffness", "motor_inertia", "damping", "m", "l", "lc", "I", "gravity", "name")
    with pytest.raises(rd.DescriptionError) as exc:
        models.get("planar_2r_elastic", K=1.0)
    assert str(exc.value) == ("model 'planar_2r_elastic': unknown parameter 'K' (parameters: stiffness, "
                              "motor_inertia, damping, name)")


def test_flexible_joint_defaults():
    e = models.flexible_joint()
    assert isinstance(e, rd.ElasticJointRobot) and e.n == 2 and e.name == "flexible_joint"
    # B_m = (J_rotor + J_tach) K_g² of the SRV02 (User Manual v1.0, Table 3.1)
    assert e.motor_inertia[0] == pytest.approx((3.90e-7 + 7.06e-8) * 70.0**2, rel=1e-15)
    np.testing.assert_array_equal(e.stiffness, [1.5])
    np.testing.assert_array_equal(e.robot.gravity, [0.0, 0.0, -9.81])  # horizontal plane: no gravity torque
    assert rd.load("flexible_joint").fingerprint() == e.fingerprint()


def test_planar_2r_elastic_is_built_on_the_planar_2r():
    e = models.planar_2r_elastic()
    assert e.robot.fingerprint() == rd.models.planar_2r().fingerprint()
    np.testing.assert_array_equal(e.stiffness, [2000.0, 1000.0])
    np.testing.assert_array_equal(e.motor_inertia, [0.5, 0.2])
    assert not e.has_damping


def test_dynamics_and_kinematics_of_the_model(elastic):
    from robodyn.kernels.dynamics import ElasticDynamics

    dyn = rd.dynamics(elastic, backend="casadi")
    assert isinstance(dyn, ElasticDynamics)
    assert elastic.dynamics(backend="casadi") is dyn
    with pytest.raises(rd.ArgumentError, match=r"^kinematics\(robot\): robot must be a robodyn\.Robot, got "
                                              r"ElasticJointRobot"):
        rd.kinematics(elastic)


def test_lugre_friction_is_refused_on_elastic_joints(arm):
    lugre = arm.with_friction(model="lugre", sigma0=1e3, sigma1=1.0, viscous=0.1, coulomb=0.2, static=0.3,
                              stribeck_velocity=0.1)
    _raises(
        "elastic robot 'planar_2r': lugre friction (internal bristle states) on elastic joints is not "
        "implemented; use static friction (viscous, coulomb, static, stribeck_velocity)",
        lugre, 100.0, 0.05,
    )
