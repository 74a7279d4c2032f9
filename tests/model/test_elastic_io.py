"""Elastic-joint robots in the YAML format (``elastic:``), ``rd.load``/``robodyn show`` of such a
file, and a prismatic elastic joint against the hand-written two-mass spring system."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from robodyn.cli.main import main

#: one prismatic joint along z (gravity along −z does work on it), a 2 kg slider
SLIDER = """\
name: slider
gravity: [0.0, 0.0, -9.81]
joints:
- name: lift
  type: P
  axis: [0, 0, 1]
  link: {mass: 2.0, com: [0.0, 0.0, 0.1], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.02}}
elastic:
  stiffness: 4000.0
  motor_inertia: 0.8
"""
MASS, K_P, B_P, G0 = 2.0, 4000.0, 0.8, 9.81


@pytest.mark.parametrize("model", [
    rd.models.planar_2r_elastic(),
    rd.models.planar_2r_elastic(damping=[0.25, 0.0], stiffness=[1e3 / 3, 0.1], name="arm"),
    rd.models.flexible_joint(),
], ids=["2r", "2r-damped-renamed", "flexible_joint"])
def test_elastic_robots_are_written_and_read_back_exactly(model, tmp_path):
    text = rd.robot_to_yaml(model)
    assert "elastic:" in text
    back = rd.robot_from_yaml(text)
    assert isinstance(back, rd.ElasticJointRobot)
    assert back.name == model.name
    assert back.fingerprint() == model.fingerprint()  # links, K, B_m and D bit for bit
    for a in ("stiffness", "motor_inertia", "damping"):
        np.testing.assert_array_equal(getattr(back, a), getattr(model, a))
    path = tmp_path / "e.yaml"
    rd.save_yaml(model, path)
    loaded = rd.load(path)
    assert isinstance(loaded, rd.ElasticJointRobot) and loaded.fingerprint() == model.fingerprint()
    assert rd.robot_to_yaml(loaded) == text


def test_a_hand_written_file_and_its_defaults():
    e = rd.robot_from_yaml(SLIDER)
    assert isinstance(e, rd.ElasticJointRobot)
    assert e.name == "slider_elastic" and e.n == 2 and e.robot.joints[0].type == "P"
    assert e.stiffness.tolist() == [K_P] and e.motor_inertia.tolist() == [B_P] and e.damping.tolist() == [0.0]
    assert "damping" not in rd.robot_to_yaml(e) and "name: slider_elastic" not in rd.robot_to_yaml(e)


def test_the_rigid_reader_refuses_an_elastic_file_rather_than_dropping_it():
    with pytest.raises(rd.DescriptionError, match=r"elastic joints.*ElasticJointRobot.*rd.load"):
        rd.Robot.from_yaml(SLIDER)


@pytest.mark.parametrize("edit, message", [
    (("stiffness: 4000.0", "stifness: 4000.0"), "YAML: elastic: unknown field 'stifness'"),
    (("  stiffness: 4000.0\n", ""), "YAML: elastic: missing field 'stiffness'"),
    (("stiffness: 4000.0", "stiffness: -1.0"), r"YAML: elastic: .*stiffness must be > 0"),
    (("stiffness: 4000.0", "stiffness: [1.0, 2.0]"), r"YAML: elastic: field 'stiffness'"),
    (("motor_inertia: 0.8", "motor_inertia: 0.8\n  damping: -0.1"), r"YAML: elastic: .*damping must be >= 0"),
    (("motor_inertia: 0.8", "motor_inertia: 0.8\n  name: 7"), r"YAML: elastic: field 'name' must be a string"),
    (("elastic:", "motors: {inertia: 1e-4, ratio: 50}\nelastic:"), r"YAML: elastic: .*already has motors"),
])
def test_bad_elastic_sections_name_the_field(edit, message):
    with pytest.raises(rd.DescriptionError, match=message):
        rd.robot_from_yaml(SLIDER.replace(*edit))


def test_robodyn_show_an_elastic_file(tmp_path, capsys):
    path = tmp_path / "slider.yaml"
    path.write_text(SLIDER, encoding="utf-8")
    assert main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "slider_elastic: elastic-joint robot, N = 1" in out
    assert "lift" in out and "4000" in out and "N/m prismatic" in out


# --------------------------------------------------------------------------- a prismatic elastic joint
def test_prismatic_elastic_joint_is_the_two_mass_spring_system(rng):
    # m q̈ + k (q − θ) + m g0 = 0,  b θ̈ + k (θ − q) = τ   (q, θ in m; k N/m; b kg; τ N)
    e = rd.robot_from_yaml(SLIDER)
    dyn = rd.dynamics(e, backend="casadi")
    x = rng.uniform(-0.5, 0.5, (6, 2))
    v = rng.uniform(-1.0, 1.0, (6, 2))
    tau = rng.uniform(-30.0, 30.0, (6, 1))
    q, th = x[:, 0], x[:, 1]
    qdd = (-K_P * (q - th) - MASS * G0) / MASS
    thdd = (tau[:, 0] - K_P * (th - q)) / B_P
    np.testing.assert_allclose(dyn.forward_dynamics(x, v, tau), np.stack([qdd, thdd], axis=1), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(dyn.potential_energy(x), MASS * G0 * (q + 0.1) + 0.5 * K_P * (q - th) ** 2,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.kinetic_energy(x, v), 0.5 * MASS * v[:, 0] ** 2 + 0.5 * B_P * v[:, 1] ** 2,
                               rtol=1e-12)


def test_prismatic_elastic_joint_along_a_trajectory_in_closed_form():
    # q(t) = 0.1 sin(3t): θ = q + (m q̈ + m g0)/k, τ = b θ̈ + m q̈ + m g0 with θ̈ = q̈ + m q⁗/k
    e = rd.robot_from_yaml(SLIDER)
    dyn = rd.dynamics(e, backend="casadi")
    t = np.linspace(0.0, 2.0, 9)
    a, w = 0.1, 3.0
    q, qd, qdd, qddd, qdddd = (a * w ** k * np.sin(w * t + k * np.pi / 2) for k in range(5))
    r = dyn.link_inverse_dynamics(*(np.reshape(s, (-1, 1)) for s in (q, qd, qdd, qddd, qdddd)))
    theta = q + MASS * (qdd + G0) / K_P
    thetadd = qdd + MASS * qdddd / K_P
    np.testing.assert_allclose(r.theta[:, 0], theta, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(r.thetad[:, 0], qd + MASS * qddd / K_P, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(r.thetadd[:, 0], thetadd, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(r.tau[:, 0], B_P * thetadd + MASS * (qdd + G0), rtol=1e-13, atol=1e-12)
