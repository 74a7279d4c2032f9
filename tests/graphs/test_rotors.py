"""The complete rotor model (``with_motors(..., model="complete")``): each rotor a rigid body on
the preceding link, checked against an independent closed form, the simplified model where the
extra terms vanish, the identities of a mechanical system, and Pinocchio with rotor joints."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn.errors import DescriptionError

N1, N2, G21 = 50.0, 30.0, 4.0  # Γ = [[n1, 0], [g21, n2]]: rotor 2 also turns with joint 1
IM1, IM2 = 1.2e-3, 8.0e-4  # kg·m²
MR1, MR2 = 0.7, 0.45  # kg


def _central(f, x, h=1e-6):
    """Central differences of ``f`` at ``x`` along each coordinate, stacked on the last axis."""
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def _two_r_with_rotors():
    """planar_2r with complete rotors: rotor 1 on the base, rotor 2 at the elbow on link 1."""
    G = np.array([[N1, 0.0], [G21, N2]])
    return rd.models.planar_2r().with_motors(
        [IM1, IM2], [N1, N2], coupling=G, model="complete", rotor_mass=[MR1, MR2], rotor_transverse_inertia=5e-4)


def _two_r_lagrangian():
    """The same arm written independently as a rd.LagrangianSystem: CoMs and planar angles of
    the two links and the two rotors (rotor 2 on link 1: at the elbow, angle q1 + θ_m2)."""
    q1, q2 = sp.symbols("q1 q2", real=True)
    l1, lc1, lc2, m1, m2, I1, I2 = 1.0, 0.5, 0.4, 3.0, 1.5, 0.25, 0.08  # planar_2r's defaults
    c1, s1, c12, s12 = sp.cos(q1), sp.sin(q1), sp.cos(q1 + q2), sp.sin(q1 + q2)
    bodies = [
        dict(mass=m1, com=(lc1 * c1, lc1 * s1), angle=q1, inertia=I1, name="link1"),
        dict(mass=m2, com=(l1 * c1 + lc2 * c12, l1 * s1 + lc2 * s12), angle=q1 + q2, inertia=I2, name="link2"),
        dict(mass=MR1, com=(0, 0), angle=N1 * q1, inertia=IM1, name="rotor1"),
        dict(mass=MR2, com=(l1 * c1, l1 * s1), angle=q1 + (G21 * q1 + N2 * q2), inertia=IM2, name="rotor2"),
    ]
    return rd.LagrangianSystem([q1, q2], bodies, gravity=(0, -9.81), name="2r_rotors")


def test_planar_2r_equals_an_independent_lagrangian_derivation(rng):
    dyn = rd.dynamics(_two_r_with_rotors(), backend="casadi")
    ref = rd.dynamics(_two_r_lagrangian(), backend="casadi")
    q, qd, qdd = rng.uniform(-2, 2, (3, 4, 2))
    np.testing.assert_allclose(dyn.mass_matrix(q), ref.mass_matrix(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.coriolis(q, qd), ref.coriolis(q, qd), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.gravity(q), ref.gravity(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.potential_energy(q), ref.potential_energy(q), rtol=1e-12, atol=1e-12)
    # motor side: τ = Γᵀ τ_m still holds (the input map is the transmission's)
    G = np.array([[N1, 0.0], [G21, N2]])
    np.testing.assert_allclose(dyn.motor_inverse_dynamics(q, qd, qdd) @ G, dyn.inverse_dynamics(q, qd, qdd),
                               rtol=1e-12)


def test_one_joint_without_mass_and_transverse_inertia_is_the_simplified_model(rng):
    p = rd.models.pendulum()
    s = rd.dynamics(p.with_motors(2e-4, 40.0), backend="casadi")
    c = rd.dynamics(p.with_motors(2e-4, 40.0, model="complete"), backend="casadi")
    q, qd, qdd = rng.uniform(-2, 2, (3, 5, 1))
    np.testing.assert_allclose(c.mass_matrix(q), s.mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(c.inverse_dynamics(q, qd, qdd), s.inverse_dynamics(q, qd, qdd), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(c.kinetic_energy(q, qd), s.kinetic_energy(q, qd), rtol=1e-14)


def test_planar_2r_difference_to_the_simplified_model(rng):
    """ΔM = [[I_m2 + m_r2 l1², I_m2 n_r2], [I_m2 n_r2, 0]], Δg = (m_r2 g0 l1 cos q1, 0): the rotor
    of joint 2 turns with link 1 (the lecture drops that), its mass sits at the elbow."""
    r = rd.models.planar_2r()
    s = rd.dynamics(r.with_motors([IM1, IM2], [N1, N2]), backend="casadi")
    c = rd.dynamics(r.with_motors([IM1, IM2], [N1, N2], model="complete", rotor_mass=[MR1, MR2]), backend="casadi")
    q, qd = rng.uniform(-2, 2, (2, 4, 2))
    l1 = 1.0
    dM = np.array([[IM2 + MR2 * l1**2, IM2 * N2], [IM2 * N2, 0.0]])
    np.testing.assert_allclose(c.mass_matrix(q) - s.mass_matrix(q), np.broadcast_to(dM, (4, 2, 2)), atol=1e-12)
    np.testing.assert_allclose(c.coriolis(q, qd) - s.coriolis(q, qd), 0.0, atol=1e-12)  # ΔM is constant
    dg = np.stack([MR2 * 9.81 * l1 * np.cos(q[:, 0]), np.zeros(4)], axis=1)
    np.testing.assert_allclose(c.gravity(q) - s.gravity(q), dg, atol=1e-12)


@pytest.fixture(scope="module")
def spatial():
    """spatial_3r with complete rotors: masses, transverse inertias, a coupled Γ and rotor 3
    displaced on link 2 and tilted (so its carrier's rotation changes its spin direction)."""
    r = rd.models.spatial_3r()
    c, s = np.cos(0.4), np.sin(0.4)
    F3 = np.eye(4)
    F3[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    F3[:3, 3] = [0.05, -0.02, 0.03]
    frames = np.array([r.with_motors(0.0, 1.0, model="complete").motors.rotor_frames[k] for k in range(3)])
    frames[2] = frames[2] @ F3
    G = np.array([[60.0, 0, 0], [0, 45.0, 0], [0, 12.0, -35.0]])
    return r.with_motors([3e-4, 2e-4, 1e-4], [60.0, 45.0, -35.0], coupling=G, model="complete",
                         rotor_mass=[1.1, 0.8, 0.5], rotor_transverse_inertia=[2e-4, 1.5e-4, 9e-5], rotor_frames=frames)


def test_identities_of_the_spatial_arm(spatial, rng):
    dyn = rd.dynamics(spatial, backend="casadi")
    simple = rd.dynamics(rd.models.spatial_3r().with_motors([3e-4, 2e-4, 1e-4], [60.0, 45.0, -35.0],
                                                            coupling=spatial.motors.coupling), backend="casadi")
    for _ in range(3):
        q, qd, qdd = rng.uniform(-1.5, 1.5, (3, 3))
        M = dyn.mass_matrix(q)
        assert np.all(np.linalg.eigvalsh(M) > 0) and np.array_equal(M, M.T)
        c, g, S = dyn.coriolis(q, qd), dyn.gravity(q), dyn.coriolis_matrix(q, qd)
        np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd), M @ qdd + c + g, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(S @ qd, c, rtol=1e-11, atol=1e-11)
        Mdot = _central(lambda x: dyn.mass_matrix(x), q) @ qd
        N = Mdot - 2 * S
        np.testing.assert_allclose(N, -N.T, atol=1e-7)
        np.testing.assert_allclose(_central(lambda x: dyn.potential_energy(x), q), g, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(dyn.kinetic_energy(q, qd), 0.5 * qd @ M @ qd, rtol=1e-12)
        # c(q, q̇) from Newton–Euler equals the Christoffel form of M by central differences
        dM = _central(lambda x: dyn.mass_matrix(x), q)  # dM[i, j, k] = ∂M_ij/∂q_k
        chris = 0.5 * (dM + dM.transpose(0, 2, 1) - dM.transpose(2, 1, 0))
        np.testing.assert_allclose(np.einsum("ijk,j,k->i", chris, qd, qd), c, rtol=1e-6, atol=1e-7)
    # the gyroscopic and carried-rotor terms make M_complete − M_simplified depend on q
    q1, q2 = rng.uniform(-1.5, 1.5, (2, 3))
    d1, d2 = dyn.mass_matrix(q1) - simple.mass_matrix(q1), dyn.mass_matrix(q2) - simple.mass_matrix(q2)
    assert np.max(np.abs(d1 - d2)) > 1e-3


def test_energy_is_conserved_along_a_free_motion(spatial):
    """τ = 0, no friction: T + U constant along forward dynamics (RK4, small steps)."""
    dyn = rd.dynamics(spatial, backend="casadi")
    x = np.array([0.3, -0.5, 0.8, 0.4, -0.3, 0.6])

    def f(x):
        return np.concatenate([x[3:], dyn.forward_dynamics(x[:3], x[3:], np.zeros(3))])

    def energy(x):
        return float(dyn.kinetic_energy(x[:3], x[3:]) + dyn.potential_energy(x[:3]))

    E0, h = energy(x), 2e-3
    for _ in range(150):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(energy(x) - E0) < 1e-7 * max(1.0, abs(E0))


def test_fingerprint_yaml_summary_and_symbolic(spatial, tmp_path):
    simple = rd.models.spatial_3r().with_motors(spatial.motors.inertia, spatial.motors.ratio,
                                                coupling=spatial.motors.coupling)
    assert simple.fingerprint() != spatial.fingerprint()
    heavier = spatial.with_motors(spatial.motors.inertia, spatial.motors.ratio, coupling=spatial.motors.coupling,
                                  model="complete", rotor_mass=[1.1, 0.8, 0.51],
                                  rotor_transverse_inertia=spatial.motors.rotor_transverse_inertia,
                                  rotor_frames=spatial.motors.rotor_frames)
    assert heavier.fingerprint() != spatial.fingerprint()
    path = tmp_path / "arm.yaml"
    rd.save_yaml(spatial, path)
    back = rd.load(path)
    assert back.motors.model == "complete" and back.fingerprint() == spatial.fingerprint()
    for f in ("rotor_mass", "rotor_transverse_inertia", "rotor_frames", "coupling"):
        np.testing.assert_array_equal(getattr(back.motors, f), getattr(spatial.motors, f))
    text = spatial.summary()
    assert "complete rotor model" in text and "rotor 3 on link2" in text
    assert "simplified rotor model" in simple.summary()
    with pytest.raises(rd.RobodynError, match="complete rotor model"):
        rd.symbolic(spatial)


@pytest.mark.parametrize("kwargs, message", [
    (dict(rotor_mass=1.0), r"rotor_mass only enter the complete rotor model"),
    (dict(model="full"), r"model must be 'simplified' or 'complete', got 'full'"),
    (dict(model="complete", rotor_mass=[1.0, -1.0]), r"rotor_mass of joint 2: must not be negative"),
    (dict(model="complete", rotor_transverse_inertia=np.nan), r"rotor_transverse_inertia: contains NaN"),
    (dict(model="complete", rotor_frames=np.eye(4)), r"rotor_frames: expected 2 4x4 transforms"),
    (dict(model="complete", rotor_frames=[np.eye(4), 2 * np.eye(4)]), r"rotor_frames\[1\] \(rotor of joint 2\)"),
])
def test_bad_rotor_options_are_refused(kwargs, message):
    with pytest.raises(DescriptionError, match=message):
        rd.models.planar_2r().with_motors(1e-4, 50.0, **kwargs)


def test_against_pinocchio_with_rotor_joints(rng):
    """UR5 (example-robot-data) with the rotors as extra revolute joints on the carrying links in
    Pinocchio, reduced by G = [I; Γ]: same M and τ."""
    from tests._peers import erd, pinocchio

    pin = pinocchio()
    robot = rd.Robot.from_urdf(erd("ur_description/urdf/ur5_robot.urdf"))
    n = robot.n
    G = np.diag(rng.uniform(30, 100, n))
    G[4, 3], G[5, 4] = 7.0, -5.0  # coupled wrist
    frames = np.array([robot.with_motors(0.0, 1.0, model="complete").motors.rotor_frames[k] for k in range(n)])
    for k in range(n):  # displaced and tilted rotors
        T = np.eye(4)
        a = rng.uniform(-0.5, 0.5)
        T[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
        T[:3, 3] = rng.uniform(-0.05, 0.05, 3)
        frames[k] = frames[k] @ T
    I_m, m_r, I_t = rng.uniform(1e-5, 1e-3, n), rng.uniform(0.1, 1.0, n), rng.uniform(1e-5, 1e-3, n)
    arm = robot.with_motors(I_m, np.diag(G), coupling=G, model="complete", rotor_mass=m_r,
                            rotor_transverse_inertia=I_t, rotor_frames=frames)
    # depth first, as Pinocchio's CRBA needs (every subtree contiguous in v): rotor k, then link k
    model = pin.Model()
    model.gravity = pin.Motion(np.array(robot.gravity), np.zeros(3))
    parent, order = 0, []
    for k, (j, b) in enumerate(zip(robot.joints, robot.bodies)):
        F = frames[k]
        rid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(F[:3, :3].copy(), F[:3, 3].copy()), f"rotor{k + 1}")
        model.appendBodyToJoint(rid, pin.Inertia(m_r[k], np.zeros(3), np.diag([I_t[k], I_t[k], I_m[k]])),
                                pin.SE3.Identity())
        jm = pin.JointModelRevoluteUnaligned(*j.axis)
        P = np.asarray(j.placement)
        parent = model.addJoint(parent, jm, pin.SE3(P[:3, :3].copy(), P[:3, 3].copy()), j.name)
        model.appendBodyToJoint(parent, pin.Inertia(b.mass, np.array(b.com), np.array(b.inertia)), pin.SE3.Identity())
        order += [n + k, k]  # Pinocchio's v: (θ_m1, q1, θ_m2, q2, ...) of the tree's (q, θ_m)
    data = model.createData()
    Gt = np.vstack([np.eye(n), G])[order]  # Pinocchio's coordinates from q
    dyn = rd.dynamics(arm, backend="casadi")
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, (3, n))
        Mt = pin.crba(model, data, Gt @ q)
        Mt = np.triu(Mt) + np.triu(Mt, 1).T
        np.testing.assert_allclose(dyn.mass_matrix(q), Gt.T @ Mt @ Gt, rtol=1e-9, atol=1e-9)
        tau = Gt.T @ pin.rnea(model, data, Gt @ q, Gt @ qd, Gt @ qdd)
        np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd), tau, rtol=1e-9, atol=1e-9)
