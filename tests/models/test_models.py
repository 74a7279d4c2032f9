"""The built-in models: registry, parameters, errors, and their physics against closed forms and
against the Robotics Toolbox for Python.

robodyn's own kinematics and dynamics are not used here: ``_reference`` holds small NumPy
references (FK from the joints, ``M`` from the Jacobian formula with central differences of step
1e-6, hence the 1e-6 tolerance on M and g; FK is exact to 1e-10).
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import math

import numpy as np
import pytest

import robodyn as rd
from robodyn import models
from robodyn.model.robot import Body


from . import _reference as ref

G0 = 9.81
FK_TOL = 1e-10
DYN_TOL = 1e-6  # central differences with h = 1e-6

EXPECTED = (
    "cartesian_2p", "skew_cartesian_2p", "pr", "planar_2r", "planar_3r", "spatial_3r",
    "pendulum", "puma560", "stanford_arm",
)
PLANAR = ("planar_2r", "planar_3r", "pendulum")


def random_q(robot, rng):
    """Seeded random configuration inside the joint limits (±π where unbounded)."""
    lo = np.where(np.isfinite(robot.limits.q_min), robot.limits.q_min, -math.pi)
    hi = np.where(np.isfinite(robot.limits.q_max), robot.limits.q_max, math.pi)
    return rng.uniform(lo, hi)


def fingerprint(robot) -> np.ndarray:
    parts = [robot.gravity.ravel(), robot.T_tip.ravel()]
    for j, b in zip(robot.joints, robot.bodies):
        parts += [j.placement.ravel(), j.axis, [j.q_min, j.q_max, b.mass], b.com, b.inertia.ravel()]
    return np.concatenate([np.asarray(p, dtype=float) for p in parts])


@pytest.fixture(scope="module")
def rtb():
    return pytest.importorskip("roboticstoolbox")


# --------------------------------------------------------------------------- registry


def test_available_lists_every_model_in_order():
    assert models.available() == EXPECTED + ("parallelogram", "flexible_joint", "planar_2r_elastic")  # a closed chain, elastic joints
    for name in EXPECTED:
        assert callable(getattr(models, name))


@pytest.mark.parametrize("name", EXPECTED)
def test_every_model_loads_with_defaults(name):
    robot = models.get(name)
    assert isinstance(robot, rd.Robot)
    assert robot.name == name
    assert robot.joint_names == tuple(f"joint{i + 1}" for i in range(robot.n))
    assert robot.dh_convention == "standard"
    expected_g = (0.0, -G0, 0.0) if name in PLANAR else (0.0, 0.0, -G0)
    np.testing.assert_array_equal(robot.gravity, expected_g)
    assert np.all(robot.masses > 0)
    assert fingerprint(robot).tolist() == fingerprint(getattr(models, name)()).tolist()


@pytest.mark.parametrize("name", EXPECTED)
def test_gravity_and_name_are_overridable(name):
    robot = models.get(name, gravity=(0.0, 0.0, 0.0), name="mine")
    assert robot.name == "mine"
    np.testing.assert_array_equal(robot.gravity, 0.0)


def _changed(default):
    """A different valid value for a parameter default."""
    if default is None:  # pendulum lc
        return 0.3
    if isinstance(default, bool):  # puma560 drives
        return not default
    arr = np.asarray(default, dtype=float)
    new = arr * 1.25 + 0.01
    new = np.where(arr == -np.inf, -1.0, np.where(arr == np.inf, 2.0, new))
    return float(new) if arr.ndim == 0 else new.tolist()


_OVERRIDES = [
    (name, p.name)
    for name in EXPECTED
    for p in inspect.signature(getattr(models, name)).parameters.values()
    if p.name != "name"
]


@pytest.mark.parametrize("name,param", _OVERRIDES)
def test_overriding_any_parameter_changes_the_robot(name, param):
    default = inspect.signature(getattr(models, name)).parameters[param].default
    a, b = models.get(name), models.get(name, **{param: _changed(default)})
    before, after = fingerprint(a), fingerprint(b)
    assert before.shape == after.shape
    assert not np.array_equal(before, after) or a.fingerprint() != b.fingerprint(), (
        f"{name}({param}=...) did not change the robot")


def test_unknown_parameter_message():
    with pytest.raises(rd.DescriptionError) as info:
        models.get("planar_2r", x=1.0)
    assert str(info.value) == (
        "model 'planar_2r': unknown parameter 'x' (parameters: l1, l2, lc1, lc2, m1, m2, I1, I2, "
        "q_min, q_max, gravity, name)"
    )
    with pytest.raises(rd.DescriptionError) as info:
        models.pendulum(mass=1.0)
    assert str(info.value) == (
        "model 'pendulum': unknown parameter 'mass' (parameters: m, l, lc, I, q_min, q_max, "
        "gravity, name)"
    )


def test_unknown_model_message():
    with pytest.raises(rd.DescriptionError) as info:
        models.get("puma600")
    assert str(info.value) == (
        "unknown model 'puma600' (available: cartesian_2p, skew_cartesian_2p, pr, planar_2r, "
        "planar_3r, spatial_3r, pendulum, puma560, stanford_arm, parallelogram, flexible_joint, "
        "planar_2r_elastic)"
    )
    with pytest.raises(rd.DescriptionError, match="unknown model"):
        models.parameters("nope")


def test_parameters_lists_the_keywords():
    assert models.parameters("pendulum") == ("m", "l", "lc", "I", "q_min", "q_max", "gravity", "name")


def test_invalid_parameter_value_is_a_description_error():
    with pytest.raises(rd.DescriptionError, match=r"^robot 'planar_2r': link 1 \('joint1'\): mass must not be negative, got -1 kg$"):
        models.planar_2r(m1=-1.0)
    with pytest.raises(rd.DescriptionError, match="triangle inequality"):
        models.spatial_3r(I2=(1.0, 0.1, 0.1))


def test_get_equals_direct_call():
    a = models.get("puma560", a2=0.5)
    b = models.puma560(a2=0.5)
    assert fingerprint(a).tolist() == fingerprint(b).tolist()


def test_docstring_examples_run():
    # the submodules by import path: the package attribute `puma560` is the model function
    names = ("robodyn.models", "robodyn.models.textbook", "robodyn.models.puma560", "robodyn.models.stanford")
    for module in map(importlib.import_module, names):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0, module.__name__
    for name in EXPECTED:  # the public wrappers carry the docstrings
        doc = inspect.getdoc(getattr(models, name))
        assert "References" in doc and "Parameters" in doc and "Examples" in doc


@pytest.mark.parametrize("name", EXPECTED)
def test_limits_are_in_the_joints(name):
    robot = models.get(name)
    assert np.all(robot.limits.q_min <= robot.limits.q_max)


def test_puma_and_stanford_joint_limits_from_the_source():
    deg = math.pi / 180
    lim = models.puma560().limits
    np.testing.assert_allclose(lim.q_min / deg, [-160, -45, -225, -110, -100, -266])
    np.testing.assert_allclose(lim.q_max / deg, [160, 225, 45, 170, 100, 266])
    lim = models.stanford_arm().limits
    np.testing.assert_allclose(lim.q_min, [-170 * deg, -170 * deg, 0.3048, -170 * deg, -90 * deg, -170 * deg])
    np.testing.assert_allclose(lim.q_max, [170 * deg, 170 * deg, 1.27, 170 * deg, 90 * deg, 170 * deg])


# --------------------------------------------------------------------------- forward kinematics


def test_planar_2r_and_3r_fk_closed_form():
    rng = np.random.default_rng(1)
    for _ in range(20):
        l1, l2, l3 = rng.uniform(0.2, 2.0, 3)
        q = rng.uniform(-math.pi, math.pi, 3)
        T = ref.fk(models.planar_2r(l1=l1, l2=l2), q[:2])
        s = q[0] + q[1]
        np.testing.assert_allclose(T[:3, 3], [l1 * math.cos(q[0]) + l2 * math.cos(s),
                                              l1 * math.sin(q[0]) + l2 * math.sin(s), 0.0],
                                   atol=FK_TOL)
        np.testing.assert_allclose(T[:2, 0], [math.cos(s), math.sin(s)], atol=FK_TOL)
        T = ref.fk(models.planar_3r(l1=l1, l2=l2, l3=l3), q)
        s3 = q.sum()
        np.testing.assert_allclose(T[:2, 3], [l1 * math.cos(q[0]) + l2 * math.cos(s) + l3 * math.cos(s3),
                                              l1 * math.sin(q[0]) + l2 * math.sin(s) + l3 * math.sin(s3)],
                                   atol=FK_TOL)


def test_spatial_3r_fk_closed_form():
    rng = np.random.default_rng(2)
    d1, l2, l3 = 0.4, 0.7, 0.5
    robot = models.spatial_3r(d1=d1, l2=l2, l3=l3)
    for _ in range(20):
        q1, q2, q3 = rng.uniform(-math.pi, math.pi, 3)
        r = l2 * math.cos(q2) + l3 * math.cos(q2 + q3)
        expected = [math.cos(q1) * r, math.sin(q1) * r, d1 + l2 * math.sin(q2) + l3 * math.sin(q2 + q3)]
        np.testing.assert_allclose(ref.fk(robot, [q1, q2, q3])[:3, 3], expected, atol=FK_TOL)


def test_prismatic_axes():
    T = ref.link_poses(models.cartesian_2p(), [0.3, 0.7])
    np.testing.assert_allclose(T[-1][:3, 3], [0.7, 0.0, 0.3], atol=FK_TOL)  # z up, then x
    alpha = 0.6
    T = ref.link_poses(models.skew_cartesian_2p(angle=alpha), [0.0, 1.0])
    np.testing.assert_allclose(T[-1][:3, 3], [math.sin(alpha), 0.0, math.cos(alpha)], atol=FK_TOL)
    # PR: q2 = 0 points the link along +x, q2 > 0 raises it
    T = ref.fk(models.pr(l2=1.0), [0.2, 0.5])
    np.testing.assert_allclose(T[:3, 3], [math.cos(0.5), 0.0, 0.2 + math.sin(0.5)], atol=FK_TOL)


@pytest.mark.parametrize("name", EXPECTED)
def test_fk_matches_rtb_built_from_the_same_dh_table(name, rtb):
    rng = np.random.default_rng(3)
    robot = models.get(name)
    other = ref.rtb_from_dh(robot)
    for _ in range(10):
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.fk(robot, q), other.fkine(q).A, atol=FK_TOL)
        # link_frames really are the DH frames
        np.testing.assert_allclose(ref.dh_frames(robot, q)[-1], other.fkine(q).A, atol=FK_TOL)


def test_puma560_fk_matches_rtb(rtb):
    rng = np.random.default_rng(4)
    robot, other = models.puma560(), rtb.models.DH.Puma560()
    for _ in range(20):
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.fk(robot, q), other.fkine(q).A, atol=FK_TOL)
        frames = ref.dh_frames(robot, q)
        T = np.eye(4)
        for i, L in enumerate(other.links):
            T = T @ L.A(q[i]).A
            np.testing.assert_allclose(frames[i], T, atol=FK_TOL)


def _rtb_stanford_as_documented(rtb):
    """rtb's Stanford with the documented choices: a3 = 0, d6 = 0.263, link 5 from 2002, no Jm."""
    other = rtb.models.DH.Stanford()
    other.links[2].a = 0.0
    other.links[5].d = 0.263
    other.links[4].r = np.array([0.0, 0.0, 0.566])
    other.links[4].I = np.diag([0.003, 0.003, 0.0004])
    for L in other.links:
        L.Jm = 0.0
    return other


def test_stanford_fk_matches_rtb(rtb):
    rng = np.random.default_rng(5)
    robot = models.stanford_arm()
    other = _rtb_stanford_as_documented(rtb)
    plain = rtb.models.DH.Stanford()
    plain.links[2].a = 0.0  # the only kinematic difference left when d6 = 0
    robot_d6_0 = models.stanford_arm(d6=0.0)
    for _ in range(20):
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.fk(robot, q), other.fkine(q).A, atol=FK_TOL)
        np.testing.assert_allclose(ref.fk(robot_d6_0, q), plain.fkine(q).A, atol=FK_TOL)


# --------------------------------------------------------------------------- inertial parameters


def _in_dh_frame(robot, i) -> Body:
    """Body i expressed in DH frame i (link_frames[i] is the DH frame's pose in F_i)."""
    return robot.bodies[i].transformed(np.linalg.inv(robot.link_frames[i]))


def test_puma560_inertial_parameters_match_rtb(rtb):
    robot, other = models.puma560(), rtb.models.DH.Puma560()
    for i, L in enumerate(other.links):
        body = _in_dh_frame(robot, i)
        np.testing.assert_allclose(body.com, L.r, atol=1e-12)
        if i == 0:  # documented: placeholder mass, thin-disc Ixx, Izz; Iyy from the source
            assert L.m == 0.0 and body.mass == 1.0
            np.testing.assert_allclose(np.diag(body.inertia), [0.175, L.I[1, 1], 0.175], atol=1e-12)
        elif i == 2:  # documented: Izz raised from 0.0125 to 0.020
            np.testing.assert_allclose(body.mass, L.m)
            np.testing.assert_allclose(np.diag(body.inertia), [0.066, 0.086, 0.020], atol=1e-12)
            assert L.I[2, 2] == 0.0125
        else:
            np.testing.assert_allclose(body.mass, L.m)
            np.testing.assert_allclose(body.inertia, L.I, atol=1e-12)


def test_stanford_inertial_parameters_match_rtb(rtb):
    robot, other = models.stanford_arm(), rtb.models.DH.Stanford()
    for i, L in enumerate(other.links):
        body = _in_dh_frame(robot, i)
        np.testing.assert_allclose(body.mass, L.m)
        if i == 4:  # documented: the 2002 row (the later one is shifted and not realizable)
            np.testing.assert_allclose(body.com, [0.0, 0.0, 0.566], atol=1e-12)
            np.testing.assert_allclose(np.diag(body.inertia), [0.003, 0.003, 0.0004], atol=1e-12)
            np.testing.assert_allclose(L.r, [0.0, 0.566, 0.003])
        else:
            np.testing.assert_allclose(body.com, L.r, atol=1e-12)
            np.testing.assert_allclose(body.inertia, L.I, atol=1e-12)


def test_motor_constants():
    assert models.PUMA560_MOTOR_INERTIA == (200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6)
    assert models.PUMA560_GEAR_RATIO == (-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686)
    assert len(models.STANFORD_MOTOR_INERTIA) == len(models.STANFORD_GEAR_RATIO) == 6
    models.puma560().with_motors(models.PUMA560_MOTOR_INERTIA, models.PUMA560_GEAR_RATIO)


def test_puma_motor_constants_match_rtb(rtb):
    other = rtb.models.DH.Puma560()
    np.testing.assert_array_equal([L.Jm for L in other.links], models.PUMA560_MOTOR_INERTIA)
    np.testing.assert_array_equal([L.G for L in other.links], models.PUMA560_GEAR_RATIO)
    other = rtb.models.DH.Stanford()
    np.testing.assert_array_equal([L.Jm for L in other.links], models.STANFORD_MOTOR_INERTIA)


# --------------------------------------------------------------------------- mass matrix and gravity


@pytest.mark.parametrize("name", EXPECTED)
def test_dynamics_match_rtb_built_from_the_same_dh_table(name, rtb):
    rng = np.random.default_rng(6)
    robot = models.get(name)
    other = ref.rtb_from_dh(robot)
    for _ in range(5):
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.mass_matrix(robot, q), other.inertia(q), atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), other.gravload(q), atol=DYN_TOL)


def test_puma560_dynamics_match_rtb(rtb):
    rng = np.random.default_rng(7)
    robot = models.puma560()
    original = rtb.models.DH.Puma560()
    fixed = rtb.models.DH.Puma560()
    for A in (original, fixed):
        for L in A.links:
            L.Jm = 0.0  # compare the rigid bodies only
    fixed.links[2].I = np.diag([0.066, 0.086, 0.020])
    for _ in range(10):
        q = random_q(robot, rng)
        M = ref.mass_matrix(robot, q)
        # link 1's placeholder mass and thin-disc moments do not enter M or g
        np.testing.assert_allclose(M, fixed.inertia(q), atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), fixed.gravload(q), atol=DYN_TOL)
        # the documented bound on the effect of the link-3 correction
        assert np.abs(M - original.inertia(q)).max() <= 0.0075 + DYN_TOL


def test_puma560_link1_mass_is_irrelevant():
    rng = np.random.default_rng(8)
    heavy = models.puma560(masses=(50.0, 17.4, 4.8, 0.82, 0.34, 0.09))
    light = models.puma560()
    for _ in range(5):
        q = random_q(light, rng)
        np.testing.assert_allclose(ref.mass_matrix(heavy, q), ref.mass_matrix(light, q), atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(heavy, q), ref.gravity(light, q), atol=DYN_TOL)


def test_stanford_dynamics_match_rtb(rtb):
    rng = np.random.default_rng(9)
    robot = models.stanford_arm()
    other = _rtb_stanford_as_documented(rtb)
    for _ in range(10):
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.mass_matrix(robot, q), other.inertia(q), atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), other.gravload(q), atol=DYN_TOL)


def test_planar_2r_closed_form():
    rng = np.random.default_rng(10)
    for _ in range(20):
        l1, l2 = rng.uniform(0.3, 2.0, 2)
        lc1, lc2 = rng.uniform(0.1, 1.0, 2) * (l1, l2)
        m1, m2, I1, I2 = rng.uniform(0.5, 5.0, 4)
        robot = models.planar_2r(l1=l1, l2=l2, lc1=lc1, lc2=lc2, m1=m1, m2=m2, I1=I1, I2=I2)
        q = rng.uniform(-math.pi, math.pi, 2)
        c2, c1, c12 = math.cos(q[1]), math.cos(q[0]), math.cos(q[0] + q[1])
        m11 = I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
        m12 = I2 + m2 * (lc2**2 + l1 * lc2 * c2)
        m22 = I2 + m2 * lc2**2
        np.testing.assert_allclose(ref.mass_matrix(robot, q), [[m11, m12], [m12, m22]], atol=DYN_TOL)
        g1 = (m1 * lc1 + m2 * l1) * G0 * c1 + m2 * lc2 * G0 * c12
        g2 = m2 * lc2 * G0 * c12
        np.testing.assert_allclose(ref.gravity(robot, q), [g1, g2], atol=DYN_TOL)


def test_pendulum_closed_form():
    rng = np.random.default_rng(11)
    for _ in range(10):
        m, l, I = rng.uniform(0.5, 3.0, 3)
        lc = rng.uniform(0.1, 1.0) * l
        q = rng.uniform(-math.pi, math.pi, 1)
        robot = models.pendulum(m=m, l=l, lc=lc, I=I)
        np.testing.assert_allclose(ref.mass_matrix(robot, q), [[I + m * lc**2]], atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), [m * G0 * lc * math.cos(q[0])], atol=DYN_TOL)
    # default: the ideal pendulum, mass at the tip
    robot = models.pendulum(m=2.0, l=0.5)
    np.testing.assert_allclose(ref.mass_matrix(robot, [0.3]), [[2.0 * 0.25]], atol=DYN_TOL)
    np.testing.assert_allclose(ref.gravity(robot, [-math.pi / 2]), [0.0], atol=DYN_TOL)


def test_pr_closed_form():
    rng = np.random.default_rng(12)
    for _ in range(10):
        m1, m2, l2, I2 = rng.uniform(0.5, 5.0, 4)
        lc2 = rng.uniform(0.1, 1.0) * l2
        robot = models.pr(m1=m1, m2=m2, l2=l2, lc2=lc2, I2=I2)
        q = random_q(robot, rng)
        c2 = math.cos(q[1])
        M = [[m1 + m2, m2 * lc2 * c2], [m2 * lc2 * c2, I2 + m2 * lc2**2]]
        np.testing.assert_allclose(ref.mass_matrix(robot, q), M, atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), [(m1 + m2) * G0, m2 * lc2 * G0 * c2], atol=DYN_TOL)


def test_cartesian_closed_forms():
    rng = np.random.default_rng(13)
    for _ in range(10):
        m1, m2 = rng.uniform(0.5, 5.0, 2)
        alpha = rng.uniform(0.1, math.pi - 0.1)
        robot = models.cartesian_2p(m1=m1, m2=m2)
        q = random_q(robot, rng)
        np.testing.assert_allclose(ref.mass_matrix(robot, q), np.diag([m1 + m2, m2]), atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), [(m1 + m2) * G0, 0.0], atol=DYN_TOL)
        robot = models.skew_cartesian_2p(m1=m1, m2=m2, angle=alpha)
        m12 = m2 * math.cos(alpha)
        np.testing.assert_allclose(ref.mass_matrix(robot, q), [[m1 + m2, m12], [m12, m2]], atol=DYN_TOL)
        np.testing.assert_allclose(ref.gravity(robot, q), [(m1 + m2) * G0, m12 * G0], atol=DYN_TOL)
    # angle = π/2 is the orthogonal Cartesian robot
    np.testing.assert_allclose(ref.mass_matrix(models.skew_cartesian_2p(angle=math.pi / 2), [0.1, 0.2]),
                               np.diag([15.0, 5.0]), atol=DYN_TOL)


def test_spatial_3r_block_structure():
    rng = np.random.default_rng(14)
    robot = models.spatial_3r()
    q0 = rng.uniform(-math.pi, math.pi, 3)
    M0 = ref.mass_matrix(robot, q0)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 3)
        M = ref.mass_matrix(robot, q)
        np.testing.assert_allclose(M[0, 1:], 0.0, atol=DYN_TOL)  # m12 = m13 = 0
        np.testing.assert_allclose(M[1:, 0], 0.0, atol=DYN_TOL)
        np.testing.assert_allclose(M[2, 2], M0[2, 2], atol=DYN_TOL)  # m33 constant
        # m22, m23 depend on q3 only; m11 on q2, q3 only
        q_same3 = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), q[2]])
        np.testing.assert_allclose(ref.mass_matrix(robot, q_same3)[1:, 1:], M[1:, 1:], atol=DYN_TOL)
        q_same23 = np.array([rng.uniform(-3, 3), q[1], q[2]])
        np.testing.assert_allclose(ref.mass_matrix(robot, q_same23)[0, 0], M[0, 0], atol=DYN_TOL)
    # and m11 really depends on q2 (not a trivially decoupled model)
    assert abs(ref.mass_matrix(robot, [0, 0, 0])[0, 0] - ref.mass_matrix(robot, [0, 1.0, 0])[0, 0]) > 0.1


def test_planar_3r_gravity_closed_form():
    rng = np.random.default_rng(15)
    robot = models.planar_3r()
    l1, l2 = 1.0, 0.8
    lc, m = (0.5, 0.4, 0.25), (3.0, 1.5, 0.6)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 3)
        c1, c12, c123 = math.cos(q[0]), math.cos(q[0] + q[1]), math.cos(q.sum())
        g3 = m[2] * lc[2] * c123
        g2 = m[1] * lc[1] * c12 + m[2] * (l2 * c12 + lc[2] * c123)
        g1 = m[0] * lc[0] * c1 + m[1] * (l1 * c1 + lc[1] * c12) + m[2] * (l1 * c1 + l2 * c12 + lc[2] * c123)
        np.testing.assert_allclose(ref.gravity(robot, q), G0 * np.array([g1, g2, g3]), atol=DYN_TOL)
