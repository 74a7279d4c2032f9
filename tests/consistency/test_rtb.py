"""Published DH data as the Robotics Toolbox ships it, against the toolbox's own dynamics.

The toolbox's PUMA 560 (Armstrong, Khatib & Burdick 1986 via Corke) holds a massless link 1
with a lone I_yy = 0.35 kg·m² and a link 3 whose principal moments violate the triangle
inequality: robodyn refuses it with ``strict=True`` (naming the row and the inequality) and
loads it with ``strict=False`` (one warning per row); its rigid-body ``rne`` (motors and
friction set to zero) is then reproduced to 1e-9.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import robodyn as rd
from tests.consistency.test_pinocchio import close

rtb = pytest.importorskip("roboticstoolbox")


def rigid_rtb_puma():
    p = rtb.models.DH.Puma560()
    p = p.nofriction(coulomb=True, viscous=True)
    for L in p.links:
        L.Jm = 0.0  # no rotor inertia: the rigid-body model
    return p


def dh_rows(p):
    return [
        rd.DHLink(a=L.a, alpha=L.alpha, d=L.d, offset=L.offset, mass=L.m, com=L.r, inertia=L.I,
                  q_min=L.qlim[0], q_max=L.qlim[1], name=f"j{k + 1}")
        for k, L in enumerate(p.links)
    ]


def test_toolbox_puma560_is_refused_strictly_and_named():
    with pytest.raises(rd.DescriptionError, match=r"^robot 'puma': link 1 \('j1'\): zero mass with a non-zero "
                       r"inertia tensor$"):
        rd.Robot.from_dh(dh_rows(rigid_rtb_puma()), name="puma")


def test_toolbox_puma560_loads_leniently_and_matches_rne():
    p = rigid_rtb_puma()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = rd.Robot.from_dh(dh_rows(p), name="puma", strict=False)
    messages = [str(w.message) for w in record if issubclass(w.category, rd.DescriptionWarning)]
    assert len(messages) == 2
    assert messages[0] == ("robot 'puma': link 1 ('j1'): zero mass with a non-zero inertia tensor "
                           "(accepted: strict=False)")
    assert re.fullmatch(r"robot 'puma': link 3 \('j3'\): principal moments 0\.0125, 0\.066, 0\.086 violate the "
                        r"triangle inequality \(accepted: strict=False\)", messages[1])
    assert not robot.strict
    # the lone I_yy of link 1 enters M: it is not dropped
    np.testing.assert_allclose(robot.bodies[0].inertia[1, 1] + robot.bodies[0].inertia[2, 2], 0.35)
    dyn = rd.dynamics(robot, backend="casadi")
    rng = np.random.default_rng(7)
    for _ in range(4):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, 6) for _ in range(3))
        close(dyn.inverse_dynamics(q, qd, qdd), p.rne(q, qd, qdd))
        close(dyn.mass_matrix(q), p.inertia(q))
        close(dyn.gravity(q), p.gravload(q))
    # derived robots keep the leniency without repeating the warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        heavier = robot.with_payload(1.0)
    assert not heavier.strict


def test_builtin_puma560_with_drives_matches_the_toolbox_rne():
    """Motors (J_m G²), viscous (G² B) and asymmetric Coulomb (|G| T_c±) friction, joints 1 and 3
    with negative gear ratios: robodyn's inverse dynamics equals the toolbox's full ``rne``."""
    p = rtb.models.DH.Puma560()
    robot = rd.models.puma560(drives=True)
    np.testing.assert_array_equal(robot.motors.ratio, [L.G for L in p.links])
    dyn = rd.dynamics(robot, backend="casadi")
    rigid = rd.models.puma560()
    rng = np.random.default_rng(11)
    for k in range(6):
        q, qdd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.5, 1.5, 6)
        # every sign pattern of the velocities, away from zero (the Coulomb switch)
        qd = rng.uniform(0.2, 1.5, 6) * rng.choice([-1.0, 1.0], 6)
        ref = p.rne(q, qd, qdd)
        # the built-in's links 1 and 3 carry physically corrected data (see its docstring); the
        # toolbox's own numbers give the same drive terms: compare the difference to the rigid arm
        drive_ref = ref - rigid_rtb_puma().rne(q, qd, qdd)
        drive = dyn.inverse_dynamics(q, qd, qdd) - rd.dynamics(rigid, backend="casadi").inverse_dynamics(q, qd, qdd)
        close(drive, drive_ref)
    # and the exact data (toolbox rows, strict=False) with the same drives: the whole rne
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rd.DescriptionWarning)
        exact = rd.Robot.from_dh(dh_rows(p), name="puma", strict=False)
    exact = exact.replace(motors=robot.motors, friction=robot.friction)
    edyn = rd.dynamics(exact, backend="casadi")
    for _ in range(4):
        q, qdd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.5, 1.5, 6)
        qd = rng.uniform(0.2, 1.5, 6) * rng.choice([-1.0, 1.0], 6)
        close(edyn.inverse_dynamics(q, qd, qdd), p.rne(q, qd, qdd))
        close(edyn.friction_torque(qd), -np.array([L.friction(v) for L, v in zip(p.links, qd)]))


def test_asymmetric_coulomb_levels_follow_the_joint_velocity():
    robot = rd.models.planar_2r().with_friction(coulomb=[[0.5, 0.2], [0.3, 0.3]], viscous=0.1)
    dyn = rd.dynamics(robot, backend="casadi")
    np.testing.assert_allclose(dyn.friction_torque([1.0, 2.0]), [0.6, 0.5])
    np.testing.assert_allclose(dyn.friction_torque([-1.0, -2.0]), [-0.3, -0.5])
    np.testing.assert_array_equal(dyn.friction_torque([0.0, 0.0]), [0.0, 0.0])
    smooth = rd.dynamics(robot, backend="casadi", smoothing=1e-3)
    np.testing.assert_allclose(smooth.friction_torque([1.0, -2.0]), [0.6, -0.5], rtol=1e-12)
    with pytest.raises(rd.DescriptionError, match=r"coulomb: expected a number, 2 numbers or 2 pairs "
                       r"\(F_C\+, F_C-\), got shape \(2, 3\)"):
        rd.models.planar_2r().with_friction(coulomb=np.ones((2, 3)))
    with pytest.raises(rd.DescriptionError, match=r"friction coulomb: must not be negative"):
        rd.models.planar_2r().with_friction(coulomb=[[0.5, -0.2], [0.3, 0.3]])
