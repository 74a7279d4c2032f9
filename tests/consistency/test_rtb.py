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


def rtb_puma_with_drives():
    """The toolbox's PUMA 560 with its drives (rotor inertias J_m, gear ratios G, viscous B),
    Coulomb friction off, and robodyn's model of the same numbers (toolbox rows with
    strict=False, ``with_motors(J_m, G)``, link-side viscous friction G² B)."""
    p = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rd.DescriptionWarning)
        robot = rd.Robot.from_dh(dh_rows(p), name="puma", strict=False)
    G = np.array([L.G for L in p.links])
    robot = robot.with_motors([L.Jm for L in p.links], G).with_friction(viscous=G**2 * np.array([L.B for L in p.links]))
    return p, robot


@pytest.mark.slow
def test_simulate_follows_the_toolbox_fdyn_under_pd_gravity():
    """The same model and the same PD + gravity law: rd.simulate (RK4 at 1 kHz) and the toolbox's
    fdyn (SciPy's RK45 at rtol 1e-11) reach the same state after 0.2 s, to RK4's error (it
    shrinks as h⁴); the models' accelerations agree to rounding. About 3 s (the toolbox's
    Python dynamics, 120 RK45 steps), plus building the kernels."""
    p, robot = rtb_puma_with_drives()
    dyn = rd.dynamics(robot)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, qd, tau = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1, 1, 6), rng.uniform(-20, 20, 6)
        close(dyn.forward_dynamics(q, qd, tau), p.accel(q, qd, tau))
    kp = np.array([200.0, 200.0, 200.0, 20.0, 20.0, 20.0])
    kd = np.array([20.0, 20.0, 20.0, 2.0, 2.0, 2.0])
    q0 = np.array([0.0, -0.6, 0.4, 0.3, -0.4, 0.5])
    q_ref = q0 + np.array([0.5, -0.3, 0.4, -0.6, 0.5, -0.4])

    def law(r, t, q, qd):
        return kp * (q_ref - q) - kd * qd + r.gravload(q)

    T = 0.2
    ref = p.fdyn(T, q0, law, solver_args={"rtol": 1e-11, "atol": 1e-12})
    assert ref.t[-1] == T and len(ref.t) > 20
    ctrl = rd.controllers.PDGravity(kp, kd, q_ref=q_ref)
    res = rd.simulate(dyn, q0, np.zeros(6), T, controller=ctrl, saturate=False, progress=False)
    moved = np.abs(res.q[-1] - q0)
    assert moved.min() > 0.1  # every joint moves
    err = np.max(np.abs(res.q[-1] - ref.q[-1]))
    assert err < 2e-10  # 4.2e-11 rad measured
    np.testing.assert_allclose(res.qd[-1], ref.qd[-1], rtol=0, atol=1e-8)  # 1.1e-9 rad/s measured
    # the difference is RK4's own error: halving the step divides it by about 2⁴ (18 measured)
    fine = rd.simulate(dyn, q0, np.zeros(6), T, dt=5e-4, controller=ctrl, saturate=False, progress=False)
    assert np.max(np.abs(fine.q[-1] - ref.q[-1])) < err / 8
    # a wrong model is seen at this tolerance: 1 % more rotor inertia on joint 1 (3.4e-4 rad apart)
    heavier = robot.with_motors(np.array([L.Jm for L in p.links]) * np.r_[1.01, np.ones(5)],
                                [L.G for L in p.links])
    off = rd.simulate(rd.dynamics(heavier, backend="casadi"), q0, np.zeros(6), T, controller=ctrl, saturate=False,
                      progress=False)
    assert np.max(np.abs(off.q[-1] - ref.q[-1])) > 1e-5
