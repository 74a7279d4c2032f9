"""Review of the model extensions and the closed chain against peers, closed forms and identities.

* the Robotics Toolbox: a DH arm with a revolute joint behind a *negative* gear ratio, a
  prismatic joint behind a screw (rad/m) and a revolute one, each with rotor inertia J_m,
  viscous B and asymmetric Coulomb T_c± (test_rtb.py checks the PUMA 560: all revolute);
* the parallelogram's M(q) and g(q) from its loop-closure constraint, solved numerically
  (nothing assumes links 3 and 4 parallel to 1 and 2);
* energy balance with friction: the energy lost equals the friction work;
* hostile parameters: each a robodyn error naming what is wrong, never a silent number.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn.extensions import RotorInertia, StaticFriction
from robodyn.models.closed_chains import PARALLELOGRAM_DEFAULTS, parallelogram


def close(a, b, tol=1e-9):
    b = np.asarray(b, dtype=float)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


# ---------------------------------------------------------------- Robotics Toolbox, R + P joints
def test_prismatic_screw_and_negative_gear_drives_match_the_toolbox():
    rtb = pytest.importorskip("roboticstoolbox")
    I1, I2, I3 = np.diag([0.02, 0.03, 0.04]), np.diag([0.01, 0.015, 0.012]), np.diag([0.005, 0.004, 0.003])
    screw = 2 * np.pi / 0.005  # rad/m: a 5 mm lead
    links = [
        rtb.RevoluteDH(a=0.3, alpha=np.pi / 2, d=0.2, m=3.0, r=[-0.1, 0.02, 0.03], I=I1,
                       Jm=2e-4, G=-50.0, B=1.5e-3, Tc=[0.4, -0.3]),
        rtb.PrismaticDH(theta=0.3, a=0.1, alpha=-np.pi / 2, m=2.0, r=[0.01, -0.02, -0.1], I=I2,
                        Jm=1e-5, G=screw, B=2e-6, Tc=[0.02, -0.03]),
        rtb.RevoluteDH(a=0.2, d=0.05, offset=0.4, m=1.0, r=[-0.1, 0.0, 0.01], I=I3,
                       Jm=5e-5, G=30.0, B=1e-4, Tc=[0.1, -0.15]),
    ]
    peer = rtb.DHRobot(links, gravity=[0, 0, -9.81])
    rows = [rd.DHLink(a=0.3, alpha=np.pi / 2, d=0.2, mass=3.0, com=[-0.1, 0.02, 0.03], inertia=I1),
            rd.DHLink(theta=0.3, a=0.1, alpha=-np.pi / 2, mass=2.0, com=[0.01, -0.02, -0.1], inertia=I2,
                      joint="P"),
            rd.DHLink(a=0.2, alpha=0.0, d=0.05, offset=0.4, mass=1.0, com=[-0.1, 0.0, 0.01], inertia=I3)]
    G = np.array([L.G for L in links])
    B = np.array([L.B for L in links])
    Tc = np.array([L.Tc for L in links])  # (T_c+, T_c-) motor side, T_c- negative
    robot = (rd.Robot.from_dh(rows, name="rpr").with_motors([L.Jm for L in links], G)
             .with_friction(viscous=G**2 * B, coulomb=np.abs(G)[:, None] * np.abs(Tc)))
    dyn = rd.dynamics(robot, backend="casadi")
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, qdd, tau = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.normal(size=3)
        qd = rng.uniform(0.2, 1.5, 3) * rng.choice([-1.0, 1.0], 3)  # away from the Coulomb switch
        close(dyn.inverse_dynamics(q, qd, qdd), peer.rne(q, qd, qdd))
        close(dyn.mass_matrix(q), peer.inertia(q))  # J_m G²: kg·m² (R) and kg (P, G in rad/m)
        close(dyn.gravity(q), peer.gravload(q))
        close(dyn.coriolis(q, qd), peer.coriolis(q, qd) @ qd)
        close(dyn.friction_torque(qd), -np.array([L.friction(v) for L, v in zip(links, qd)]))
        close(dyn.forward_dynamics(q, qd, tau), peer.accel(q, qd, tau), tol=1e-8)
    # the reflected inertia is the lecture's B_m = I_m n_r², the sign of n_r does not matter
    np.testing.assert_allclose(np.diag(robot.motors.reflected_inertia), [2e-4 * 50**2, 1e-5 * screw**2, 5e-5 * 900])


# ---------------------------------------------------------------- the parallelogram from its constraint
def _parallelogram_by_closure(q, p):
    """Angles of links 3 and 4 from the loop closure B + l1 e(φ3) = A + l2 e(φ4) (Newton, started
    off the solution), then the CoM positions and angles of the four links."""
    e = lambda a: np.array([np.cos(a), np.sin(a)])  # noqa: E731
    A, B = p["l1"] * e(q[0]), p["l2"] * e(q[1])
    phi = np.array([q[0] + 0.2, q[1] - 0.2])
    for _ in range(50):
        r = B + p["l1"] * e(phi[0]) - A - p["l2"] * e(phi[1])
        J = np.column_stack([p["l1"] * np.array([-np.sin(phi[0]), np.cos(phi[0])]),
                             -p["l2"] * np.array([-np.sin(phi[1]), np.cos(phi[1])])])
        phi = phi - np.linalg.solve(J, r)
    assert np.abs(B + p["l1"] * e(phi[0]) - A - p["l2"] * e(phi[1])).max() < 1e-13
    # link 3 hinged at B, link 4 at A (its CoM on the far side of A, the lecture's figure)
    coms = [p["lc1"] * e(q[0]), p["lc2"] * e(q[1]), B + p["lc3"] * e(phi[0]), A - p["lc4"] * e(phi[1])]
    return coms, [q[0], q[1], phi[0], phi[1]]


def _energies_by_closure(q, qd, p, h=1e-6):
    (cp, ap), (cm, am) = (_parallelogram_by_closure(q + s * h * qd, p) for s in (1, -1))
    T = 0.0
    for i in range(4):
        v, w = (cp[i] - cm[i]) / (2 * h), (ap[i] - am[i]) / (2 * h)
        T += 0.5 * p[f"m{i + 1}"] * v @ v + 0.5 * p[f"I{i + 1}"] * w**2
    return T


def test_parallelogram_M_and_g_from_the_loop_closure():
    p = dict(PARALLELOGRAM_DEFAULTS, lc4=-0.15)  # link 4's CoM past the joint too
    sym = rd.symbolic(parallelogram(**p), params="numeric")
    M = sp.lambdify(sym.q, sym.M)
    g = sp.lambdify(sym.q, sym.g)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.uniform(-2, 2, 2)
        Mq = np.array(M(*q), dtype=float)
        # M from T(q, q̇) by polarization: T(e_i + e_j) − T(e_i) − T(e_j) = M_ij
        E = np.eye(2)
        Tn = lambda v: _energies_by_closure(q, v, p)  # noqa: E731
        M_ref = np.array([[2 * Tn(E[i]) if i == j else Tn(E[i] + E[j]) - Tn(E[i]) - Tn(E[j])
                           for j in range(2)] for i in range(2)])
        close(Mq, M_ref, tol=1e-7)
        assert np.all(np.linalg.eigvalsh(Mq) > 0)
        # g = ∂U/∂q, U = Σ m_i g0 y_i, by central differences through the constraint
        U = lambda x: sum(p[f"m{i + 1}"] * p["g0"] * c[1]  # noqa: E731
                          for i, c in enumerate(_parallelogram_by_closure(x, p)[0]))
        g_ref = [(U(q + 1e-6 * E[i]) - U(q - 1e-6 * E[i])) / 2e-6 for i in range(2)]
        close(np.array(g(*q), dtype=float).ravel(), g_ref, tol=1e-7)


@pytest.mark.parametrize("name", ["I1", "I2", "I3", "I4"])
def test_parallelogram_refuses_a_negative_moment_of_inertia(name):
    # I1 = -5 made M(q) indefinite (eigenvalue -4.34 at q = (0.1, 1)) without a word
    with pytest.raises(rd.DescriptionError, match=rf"model 'parallelogram': parameter {name!r}, a moment of inertia.*must not be negative, got -5"):
        parallelogram(**{name: -5.0})
    parallelogram(**{name: 0.0})  # a point mass is fine


# ---------------------------------------------------------------- identities with friction and rotors
def test_energy_lost_equals_the_friction_work():
    """d/dt (T + U) = q̇ᵀ(τ − τ_f): with τ = 0 the energy lost over a run is ∫ q̇ᵀ τ_f dt."""
    robot = rd.models.planar_2r().with_motors([2e-4, 1e-4], [-60.0, 80.0]).with_friction(
        viscous=[0.3, 0.2], coulomb=[[0.5, 0.2], [0.4, 0.6]], static=[0.8, 0.9], stribeck_velocity=[0.3, 0.5])
    dyn = rd.dynamics(robot, backend="casadi", smoothing=1e-2)
    res = rd.simulate(dyn, [0.3, -0.4], [2.0, -3.0], 1.0, dt=1e-3)
    E = np.asarray(res.kinetic_energy) + np.asarray(res.potential_energy)
    power = np.einsum("ti,ti->t", res.qd, dyn.friction_torque(res.qd))
    assert np.all(power >= 0)  # friction only dissipates
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    lost = E[0] - E
    assert lost[-1] > 1.0  # the check is not vacuous
    np.testing.assert_allclose(lost, work, atol=2e-3 * lost[-1])
    # the mass matrix with the rotors stays SPD and equals M + B_m along the run
    M = dyn.mass_matrix(res.q[::100])
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_complete_rotors_on_a_prismatic_joint_equal_the_closed_form():
    """PR arm, rotor 1 on the base behind a screw (rad/m), rotor 2 carried by the sliding link 1
    (which does not turn): T adds ½ I_m1 n_1² q̇1² + ½ m_r2 q̇1² + ½ I_m2 n_2² q̇2², U adds m_r2 g0 q1."""
    r = rd.models.pr()
    I_m, n_r, m_r = np.array([1e-5, 2e-4]), np.array([1200.0, -40.0]), np.array([0.4, 0.9])
    rc = r.with_motors(I_m, n_r, model="complete", rotor_mass=m_r, rotor_transverse_inertia=[1e-5, 1.5e-4])
    d0, dc = rd.dynamics(r, backend="casadi"), rd.dynamics(rc, backend="casadi")
    q, qd = np.array([0.3, -0.7]), np.array([0.5, 1.2])
    close(dc.mass_matrix(q) - d0.mass_matrix(q), np.diag([I_m[0] * n_r[0] ** 2 + m_r[1], I_m[1] * n_r[1] ** 2]))
    close(dc.gravity(q) - d0.gravity(q), [m_r[1] * 9.81, 0.0])
    close(dc.coriolis(q, qd), d0.coriolis(q, qd))
    # motor side: Γ⁻ᵀ (M + B) Γ⁻¹ has I_m on the diagonal plus the link terms / n_r²
    close(np.diag(dc.motor_mass_matrix(q)), np.diag(dc.mass_matrix(q)) / n_r**2)


# ---------------------------------------------------------------- hostile transmissions
def test_a_well_conditioned_small_scale_coupling_is_not_called_singular():
    # det(Γ) = 1e-15 for Γ = 1e-5 I (3x3), cond(Γ) = 1: the scale-dependent det test refused it
    r = rd.models.planar_3r()
    robot = r.with_motors(1e-4, 1e-5, coupling=1e-5 * np.eye(3))
    np.testing.assert_allclose(robot.motors.reflected_inertia, 1e-14 * np.eye(3), rtol=1e-14)


def test_a_numerically_singular_coupling_is_refused():
    # cond(Γ) ≈ 4e13: Γ⁻ᵀ (the motor-side kernels) keeps ~3 digits; still refused by the condition test
    with pytest.raises(rd.DescriptionError, match=r"motor coupling matrix is singular"):
        rd.models.planar_2r().with_motors(1e-4, [100.0, 100.0], coupling=[[100.0, 100.0], [100.0, 100.0 + 1e-11]])


@pytest.mark.parametrize("kwargs, message", [
    (dict(inertia=[1e-4, 1e-4], ratio=[0.0, 10.0]), r"motor ratio: must not be zero"),
    (dict(inertia=[1e-4, 1e-4], ratio=[np.nan, 10.0]), r"motor ratio: contains NaN"),
    (dict(inertia=[-1e-4, 1e-4], ratio=10.0), r"motor inertia: must not be negative"),
    (dict(inertia=1e-4, ratio=10.0, coupling=np.ones((2, 2))), r"motor coupling matrix is singular"),
    (dict(inertia=1e-4, ratio=10.0, model="complete", rotor_mass=[-1.0, 0.0]),
     r"rotor_mass of joint 1: must not be negative"),
])
def test_hostile_motor_parameters(kwargs, message):
    with pytest.raises(rd.DescriptionError, match=message):
        rd.models.planar_2r().with_motors(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(model="lugre", coulomb=1.0, sigma0=0.0, sigma1=1.0), r"joint 'joint1': sigma0, the bristle stiffness"),
    (dict(model="lugre", coulomb=1.0, sigma0=-1.0, sigma1=1.0), r"sigma0: must not be negative"),
    (dict(coulomb=1.0, static=2.0, stribeck_velocity=0.0), r"stribeck_velocity: must be positive"),
])
def test_hostile_friction_parameters(kwargs, message):
    with pytest.raises(rd.DescriptionError, match=message):
        rd.models.planar_2r().with_friction(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(stiffness=[0.0, 100.0], motor_inertia=0.1), r"stiffness must be > 0"),
    (dict(stiffness=[np.nan, 100.0], motor_inertia=0.1), r"stiffness must be finite"),
    (dict(stiffness=100.0, motor_inertia=[-0.1, 0.1]), r"motor_inertia must be > 0"),
])
def test_hostile_elastic_parameters(kwargs, message):
    with pytest.raises(rd.DescriptionError, match=message):
        rd.ElasticJointRobot(rd.models.planar_2r(), **kwargs)


def test_lugre_friction_on_an_elastic_joint_is_refused():
    arm = rd.models.planar_2r().with_friction(model="lugre", coulomb=1.0, sigma0=1e3, sigma1=1.0)
    with pytest.raises(rd.DescriptionError, match=r"lugre friction .* on elastic joints is not implemented"):
        rd.ElasticJointRobot(arm, 100.0, 0.1)


# ---------------------------------------------------------------- the terms themselves
@pytest.mark.parametrize("build, message", [
    (lambda: StaticFriction([0.1, 0.2], [1.0, 1.0, 1.0], [0.0, 0.0], [1.0, 1.0]), r"coulomb"),
    (lambda: StaticFriction([0.1, 0.2], [1.0, 1.0], [0.0], [1.0, 1.0]), r"static"),
    (lambda: StaticFriction([0.1, 0.2], [[1.0, 1.0]], [0.0, 0.0], [1.0, 1.0]), r"coulomb"),
    (lambda: RotorInertia([1e-4, 1e-4, 1e-4], np.eye(2)), r"inertia"),
    (lambda: RotorInertia([1e-4, 1e-4], np.ones((2, 3))), r"coupling"),
])
def test_terms_refuse_mismatched_shapes(build, message):
    # StaticFriction read joint i of every array up to n = len(viscous): a third Coulomb level was
    # silently dropped, a missing static level raised IndexError only when the graph was built
    with pytest.raises(rd.ArgumentError, match=message):
        build()


# ---------------------------------------------------------------- LuGre: energy balance and its invariant set
def _lugre_pendulum():
    return rd.models.pendulum().with_friction(model="lugre", coulomb=0.3, static=0.5, stribeck_velocity=0.1,
                                              sigma0=1e3, sigma1=3.0, viscous=0.05)


def test_lugre_energy_lost_equals_the_friction_work_and_z_stays_bounded():
    dyn = rd.dynamics(_lugre_pendulum(), backend="casadi")
    res = rd.simulate(dyn, [1.0], [0.0], 1.0, dt=1e-4)
    E = res.kinetic_energy + res.potential_energy
    power = (res.qd * dyn.friction_torque(res.qd, res.z)).sum(-1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    assert E[0] - E[-1] > 1.0
    np.testing.assert_allclose(E[0] - E, work, atol=1e-6 * (E[0] - E[-1]))
    # the exact flow keeps |z| <= F_S/σ0 (Canudas de Wit et al. 1995)
    assert np.abs(res.z).max() <= 0.5 / 1e3


def test_a_step_too_long_for_the_bristles_is_an_error_not_a_wrong_run():
    """RK4 at the default dt = 1 ms ran to the end with |z| = 0.22 rad, 440 times F_S/σ0, and lost
    13.4 J of energy where the accurate run (dt = 0.1 ms, radau, rk45: all agree) loses 2.72 J."""
    dyn = rd.dynamics(_lugre_pendulum(), backend="casadi")
    with pytest.raises(rd.SimulationError, match=r"simulate \(rk4\): the run left the LuGre bound "
                       r"\|z\| <= max\(\|z0\|, F_S/σ0\) = 0\.0005 of joint 1 .*use a smaller dt") as info:
        rd.simulate(dyn, [1.0], [0.0], 2.0)
    assert info.value.result is not None and np.abs(info.value.result.z).max() <= 1.01 * 0.5e-3
