"""Review of the kinematics kernels and the task-space dynamics against Pinocchio, independent
formulas and central differences.

* ``fk``, ``jacobian``, ``jacobian_derivative`` of URDF tips below fixed, rotated joints (UR5
  ``tool0`` and ``ee_link``, Panda ``panda_hand``) and of a chain cut at a raised base against
  Pinocchio's frames (LOCAL_WORLD_ALIGNED, linear part at the frame origin); ``J̇ q̇`` against
  Pinocchio's classical acceleration of the frame at q̈ = 0 (the bias acceleration);
* the PUMA 560 (standard DH) against the DH product written out here, J from central
  differences of ``fk``, J̇ from central differences of J along q̇ and ``J̇ q̇`` from the second
  difference of the tool's position along q + t q̇; a DH chain with prismatic joints alike;
* Λ, J̄, μ, p̄ and N against their definitions (M, c, g and J̇ from Pinocchio, Λ in 60-digit
  arithmetic near a singularity) and their identities on the 7-joint Panda; the UR5's wrist
  singularity;
* hostile input: tips that do not exist, wrong shapes.

All on CasADi's evaluator (the same graphs compile: tests/kernels checks compiled = in-process).
"""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from tests._peers import erd, pin_model, pinocchio

UR5 = "ur_description/urdf/ur5_robot.urdf"
PANDA = "panda_description/urdf/panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
H = 1e-6


def close(a, b, tol=1e-9):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def mv(A, v):
    return np.einsum("...ij,...j->...i", A, v)


def pin_frame_terms(model, frame, q, qd):
    """Pinocchio's pose, J, J̇ (LOCAL_WORLD_ALIGNED) and classical acceleration at q̈ = 0 of a frame."""
    pin = pinocchio()
    data = model.createData()
    fid = model.getFrameId(frame)
    assert fid < model.nframes, frame
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    pin.forwardKinematics(model, data, q, qd, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.computeJointJacobiansTimeVariation(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    T = data.oMf[fid].homogeneous.copy()
    J = pin.getFrameJacobian(model, data, fid, lwa).copy()
    Jd = pin.getFrameJacobianTimeVariation(model, data, fid, lwa).copy()
    a = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
    return T, J, Jd, np.concatenate([a.linear, a.angular])


# ------------------------------------------------------------------ URDF tips against Pinocchio
@pytest.mark.parametrize("rel, tip, lock", [
    (UR5, "tool0", ()),            # wrist_3_link -> tool0: a fixed joint rotated by rpy (-pi/2, 0, 0)
    (UR5, "ee_link", ()),          # a fixed joint rotated about z and offset along y
    (PANDA, "panda_hand", FINGERS),  # two fixed joints below joint 7, rotated by -pi/4 about z
], ids=["ur5-tool0", "ur5-ee_link", "panda-hand"])
def test_fixed_tip_frames_match_pinocchio(rel, tip, lock, rng):
    robot = rd.Robot.from_urdf(erd(rel), tip=tip)
    model = pin_model(rel, lock=lock)
    kin = rd.kinematics(robot, backend="casadi")
    qs = rng.uniform(-2.0, 2.0, size=(2, robot.n))
    qds = rng.uniform(-2.0, 2.0, size=(2, robot.n))
    for q, qd in zip(qs, qds):
        T, J, Jd, a0 = pin_frame_terms(model, tip, q, qd)
        close(kin.fk(q), T, 1e-10)
        close(kin.jacobian(q), J, 1e-10)
        close(kin.jacobian_derivative(q, qd), Jd, 1e-9)
        # the bias acceleration: the tool's classical (linear) and angular acceleration at q̈ = 0
        close(kin.jacobian_derivative(q, qd) @ qd, a0, 1e-9)
    # batched = one by one
    close(kin.jacobian_derivative(qs, qds), np.array([kin.jacobian_derivative(q, v) for q, v in zip(qs, qds)]), 0)


def test_chain_cut_at_a_raised_base_is_in_the_base_frame(rng):
    """base='upper_arm_link': the shoulder joints are locked at 0; poses, J and J̇ are in the
    frame of upper_arm_link (Pinocchio's world quantities mapped into it)."""
    pin = pinocchio()
    robot = rd.Robot.from_urdf(erd(UR5), base="upper_arm_link", tip="tool0")
    assert robot.joint_names == ("elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    model = pin_model(UR5)
    kin = rd.kinematics(robot, backend="casadi")
    q, qd = rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 4)
    q_full, qd_full = np.r_[0.0, 0.0, q], np.r_[0.0, 0.0, qd]
    T, J, Jd, a0 = pin_frame_terms(model, "tool0", q_full, qd_full)
    data = model.createData()
    pin.forwardKinematics(model, data, q_full)
    pin.updateFramePlacements(model, data)
    B = data.oMf[model.getFrameId("upper_arm_link")].homogeneous
    R = B[:3, :3]
    close(kin.fk(q), np.linalg.inv(B) @ T, 1e-10)
    rot6 = np.kron(np.eye(2), R.T)
    close(kin.jacobian(q), rot6 @ J[:, 2:], 1e-10)
    close(kin.jacobian_derivative(q, qd), rot6 @ Jd[:, 2:], 1e-9)
    # and the links: link_poses are the joints' child links in the base frame
    names = ("forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")
    data = model.createData()
    pin.forwardKinematics(model, data, q_full)
    pin.updateFramePlacements(model, data)
    ref = [np.linalg.inv(B) @ data.oMf[model.getFrameId(nm)].homogeneous for nm in names]
    close(kin.link_poses(q), np.array(ref), 1e-10)


# ------------------------------------------------------------------ DH robots, independently
def dh_standard(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def puma_fk_by_hand(q):
    """The PUMA 560's DH table (the model's docstring: Corke's standard table, zero offsets)."""
    d1, a2, d3, a3, d4 = 26.45 * 0.0254, 0.4318, 0.15005, 0.0203, 0.4318
    table = [(d1, 0, np.pi / 2), (0, a2, 0), (d3, a3, -np.pi / 2), (d4, 0, np.pi / 2), (0, 0, -np.pi / 2), (0, 0, 0)]
    T, frames = np.eye(4), []
    for qi, (d, a, alpha) in zip(q, table):
        T = T @ dh_standard(qi, d, a, alpha)
        frames.append(T)
    return np.array(frames)


def fd_jacobian(fk, q):
    """Geometric Jacobian from central differences of a pose function: ṗ and ω from Ṙ Rᵀ."""
    cols = []
    for k in range(len(q)):
        e = np.zeros(len(q))
        e[k] = H
        Tp, Tm, T = fk(q + e), fk(q - e), fk(q)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * H)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * H) @ T[:3, :3].T
        cols.append(np.r_[dp, W[2, 1], W[0, 2], W[1, 0]])
    return np.array(cols).T


@pytest.fixture(scope="module")
def puma():
    return rd.kinematics(rd.models.puma560(), backend="casadi")


def test_puma560_kinematics_against_its_dh_table_and_central_differences(puma, rng):
    for _ in range(3):
        q, qd = rng.uniform(-2.5, 2.5, 6), rng.uniform(-2, 2, 6)
        frames = puma_fk_by_hand(q)
        close(puma.link_poses(q), frames, 1e-12)
        close(puma.fk(q), frames[-1], 1e-12)
        J = puma.jacobian(q)
        close(J, fd_jacobian(puma.fk, q), 1e-8)
        Jd = puma.jacobian_derivative(q, qd)
        close(Jd, (puma.jacobian(q + H * qd) - puma.jacobian(q - H * qd)) / (2 * H), 1e-8)
        # bias acceleration: d²p/dt² along q(t) = q + t q̇ (q̈ = 0) is the linear part of J̇ q̇
        h = 1e-4
        p = lambda t: puma.fk(q + t * qd)[:3, 3]  # noqa: E731
        close((Jd @ qd)[:3], (p(h) - 2 * p(0) + p(-h)) / h**2, 1e-6)
        # angular part: ω̇ = d/dt (J_ω q̇) along the same motion
        close((Jd @ qd)[3:], (puma.jacobian(q + H * qd)[3:] @ qd - puma.jacobian(q - H * qd)[3:] @ qd) / (2 * H), 1e-8)


def test_prismatic_joints_jacobian_and_derivative_by_central_differences(rng):
    """A standard DH chain R P R P (m/m for the prismatic columns: no angular part)."""
    links = [
        rd.DHLink(a=0.3, alpha=0.4, d=0.1, joint="R", mass=1.0, com=[0.1, 0, 0], inertia=np.eye(3) * 0.01),
        rd.DHLink(a=0.2, alpha=-0.7, theta=0.5, joint="P", mass=1.0, com=[0, 0.1, 0], inertia=np.eye(3) * 0.01),
        rd.DHLink(a=0.1, alpha=1.1, d=0.2, joint="R", mass=1.0, com=[0, 0, 0.1], inertia=np.eye(3) * 0.01),
        rd.DHLink(a=0.25, alpha=0.3, theta=-0.4, joint="P", mass=1.0, com=[0.1, 0, 0], inertia=np.eye(3) * 0.01),
    ]
    kin = rd.kinematics(rd.Robot.from_dh(links), backend="casadi")
    for _ in range(2):
        q, qd = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
        J = kin.jacobian(q)
        close(J, fd_jacobian(kin.fk, q), 1e-8)
        close(J[3:, [1, 3]], np.zeros((3, 2)), 0)
        close(np.linalg.norm(J[:3, [1, 3]], axis=0), [1.0, 1.0], 1e-12)
        close(kin.jacobian_derivative(q, qd), (kin.jacobian(q + H * qd) - kin.jacobian(q - H * qd)) / (2 * H), 1e-8)


# ------------------------------------------------------------------ task-space dynamics
@pytest.fixture(scope="module")
def panda():
    robot = rd.Robot.from_urdf(erd(PANDA), tip="panda_link8")
    return rd.dynamics(robot, backend="casadi")


def test_panda_pose_task_against_definitions_with_pinocchio_terms(panda, rng):
    """7 joints, 6 task rows: Λ = (J M⁻¹ Jᵀ)⁻¹, J̄ = M⁻¹ Jᵀ Λ, μ = J̄ᵀ c − Λ J̇ q̇, p̄ = J̄ᵀ g,
    N = I − J̄ J with M, c, g, J, J̇ from Pinocchio; the identities of the dynamically consistent
    inverse and of N."""
    pin = pinocchio()
    model = pin_model(PANDA, lock=FINGERS)
    data = model.createData()
    q, qd = rng.uniform(-1.5, 1.5, 7), rng.uniform(-1.5, 1.5, 7)
    cm = rd.cartesian_dynamics(panda, q, qd, "pose")
    assert cm.redundant and cm.M_p.shape == (6, 6) and cm.N.shape == (7, 7)
    _, J, Jd, _ = pin_frame_terms(model, "panda_link8", q, qd)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    c = pin.nonLinearEffects(model, data, q, qd).copy() - g
    # robodyn drops the fingers' joints and merges their bodies at 0: Pinocchio's reduced model
    # keeps them as bodies too (same mass), so the joint-space terms agree
    close(panda.mass_matrix(q), M, 1e-9)
    Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    Jbar = np.linalg.solve(M, J.T) @ Lam
    close(cm.J, J, 1e-10)
    close(cm.Jdot, Jd, 1e-9)
    close(cm.Lambda, Lam, 1e-8)
    close(cm.J_bar, Jbar, 1e-8)
    close(cm.c_p, Jbar.T @ c - Lam @ Jd @ qd, 1e-8)
    close(cm.g_p, Jbar.T @ g, 1e-8)
    close(cm.N, np.eye(7) - Jbar @ J, 1e-8)
    # identities: a generalized inverse, dynamically consistent, N a projector onto ker J that is
    # M-orthogonal (M N = Nᵀ M: null-space motions do no work against task forces)
    close(cm.J @ cm.J_bar, np.eye(6), 1e-10)
    close(cm.J @ cm.N, np.zeros((6, 7)), 1e-10)
    close(cm.N @ cm.N, cm.N, 1e-10)
    close(cm.N @ cm.J_bar, np.zeros((7, 6)), 1e-10)
    close(M @ cm.N, cm.N.T @ M, 1e-10)
    s = np.linalg.svd(cm.N, compute_uv=False)
    assert s[0] > 1 and s[1] < 1e-12 * s[0]  # rank 7 − 6 = 1
    # Λ is the inertia the tool feels: τ = Jᵀ F + Nᵀ τ0 gives Λ ẍ + μ + p̄ = F, whatever τ0
    F, tau0 = rng.normal(size=6), rng.normal(size=7)
    qdd = panda.forward_dynamics(q, qd, J.T @ F + cm.N.T @ tau0)
    close(cm.force(J @ qdd + Jd @ qd), F, 1e-9)


def _lambda_60_digits(J, M):
    import mpmath as mp

    with mp.workdps(60):
        Jm, Mm = mp.matrix(J.tolist()), mp.matrix(M.tolist())
        return np.array(mp.inverse(Jm * mp.inverse(Mm) * Jm.T).tolist(), dtype=float)


@pytest.mark.parametrize("eps", [1e-3, 1e-6])
def test_panda_near_its_stretched_singularity_is_accurate(panda, eps):
    """q = eps·v approaches q = 0 (upright, J of rank 5): Λ grows as 1/eps² and is still right to
    1e-12 of its size against 60-digit arithmetic on the same J and M; the identities hold to
    the accuracy J̄'s size allows."""
    q = eps * np.array([0.3, 0.5, -0.2, -0.7, 0.4, 0.6, 0.1])
    cm = rd.cartesian_dynamics(panda, q, np.full(7, 0.3), "pose")
    ref = _lambda_60_digits(cm.J, panda.mass_matrix(q))
    assert np.abs(ref).max() > 1e-2 / eps**2
    close(cm.Lambda, ref, 1e-12)
    scale = np.abs(cm.J_bar).max() * np.abs(cm.J).max()
    np.testing.assert_allclose(cm.J @ cm.N, 0, atol=1e-13 * scale)
    np.testing.assert_allclose(cm.J @ cm.J_bar, np.eye(6), atol=1e-13 * scale)
    with pytest.raises(rd.NumericalError, match=r"task Jacobian is singular at q = \[0\.0, 0\.0"):
        rd.cartesian_dynamics(panda, np.zeros(7), np.zeros(7), "pose")


@pytest.fixture(scope="module")
def ur5():
    return rd.dynamics(rd.Robot.from_urdf(erd(UR5)), backend="casadi")


def test_ur5_wrist_singularity(ur5):
    """q5 → 0 aligns the axes of joints 4 and 6: σ_min ∝ |q5|. Accepted above rcond, accurate
    (M_p against 60 digits), refused at and below it with σ_min named; a larger rcond refuses
    earlier."""
    q = np.array([0.1, -0.8, 1.0, -0.6, 0.0, 0.3])
    qd = np.array([0.2, -0.1, 0.3, 0.1, -0.2, 0.4])
    for q5 in (1e-3, 1e-7):
        q[4] = q5
        cm = rd.cartesian_dynamics(ur5, q, qd, "pose")
        close(cm.M_p, _lambda_60_digits(cm.J, ur5.mass_matrix(q)), 1e-9)
        assert 0.1 < float(cm.sigma_min) / q5 < 10
    # τ = Jᵀ (M_p ẍ + c_p + g_p) loses digits as ε (σ_max/σ_min)²: at q5 = 1e-3 to 1e-9 relative
    # (at q5 = 1e-7 the round trip is good to 3e-5 only, although M_p, c_p, g_p are right)
    q[4] = 1e-3
    cm = rd.cartesian_dynamics(ur5, q, qd, "pose")
    close(cm.J.T @ cm.force(cm.J @ np.ones(6) + cm.Jdot @ qd), ur5.rigid_inverse_dynamics(q, qd, np.ones(6)), 1e-9)
    for q5 in (0.0, 1e-9):
        q[4] = q5
        with pytest.raises(rd.NumericalError, match=r"smallest singular value .* ≤ rcond · largest = 1e-08"):
            rd.cartesian_dynamics(ur5, q, qd, "pose")
    q[4] = 1e-4
    with pytest.raises(rd.NumericalError, match=r"rcond · largest = 0\.001"):
        rd.cartesian_dynamics(ur5, q, qd, "pose", rcond=1e-3)


# ------------------------------------------------------------------ hostile input
@pytest.mark.parametrize("kw, message", [
    ({"tip": "nope"}, "tip link 'nope' not found"),
    ({"base": "nope"}, "base link 'nope' not found"),
    ({"tip": "base_link"}, "no moving joint between base 'world' and tip 'base_link'"),
    ({"base": "tool0", "tip": "base_link"}, "no chain connects base 'tool0' to tip 'base_link'"),
])
def test_tips_that_do_not_exist_are_refused_by_name(kw, message):
    with pytest.raises(rd.DescriptionError, match=message):
        rd.Robot.from_urdf(erd(UR5), **kw)


def test_kinematics_shapes_and_non_finite_input(puma):
    with pytest.raises(rd.ShapeError, match=r"fk: argument 'q' must have shape \(6,\) or \(\.\.\., 6\), got \(5,\)"):
        puma.fk(np.zeros(5))
    with pytest.raises(rd.ShapeError, match=r"jacobian_derivative: batch axes do not broadcast"):
        puma.jacobian_derivative(np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(rd.ShapeError, match="real numbers"):
        puma.jacobian(np.zeros(6, complex))
    assert puma.link_poses(np.zeros((2, 3, 6))).shape == (2, 3, 6, 4, 4)
    # a NaN joint position poisons what depends on it: never a finite wrong number
    q = np.zeros(6)
    q[2] = np.nan
    T, J = puma.fk(q), puma.jacobian(q)
    assert np.isnan(T[:3, 3]).all() and np.isnan(J[:3, :3]).any(axis=0).all()
    assert np.isfinite(puma.link_poses(q)[:2]).all() and np.isnan(puma.link_poses(q)[2:, :3]).any()


def test_dh_conventions_with_prismatic_joints_offsets_and_a_tool_against_the_product(rng):
    """fk and link_poses of standard and modified (Craig) DH chains R P R P R with offsets and a
    tool T_tip, against the product of elementary transforms written out here."""
    def Rz(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])

    def Rx(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])

    def Tr(x=0.0, z=0.0):
        T = np.eye(4)
        T[0, 3], T[2, 3] = x, z
        return T

    rows = []
    for i in range(5):
        kind = "P" if i in (1, 3) else "R"
        rows.append(dict(a=rng.uniform(-0.5, 0.5), alpha=rng.uniform(-3, 3), d=0.0 if kind == "P" else rng.uniform(-0.3, 0.3),
                         theta=rng.uniform(-3, 3) if kind == "P" else 0.0, offset=rng.uniform(-0.5, 0.5), joint=kind))
    T_tip = Rz(0.3) @ Tr(x=0.1) @ Rx(-0.6) @ Tr(z=0.05)
    for convention in ("standard", "modified"):
        links = [rd.DHLink(**r, mass=1.0, com=[0.01, 0.02, 0.03], inertia=[0.01, 0.01, 0.01]) for r in rows]
        kin = rd.kinematics(rd.Robot.from_dh(links, convention=convention, T_tip=T_tip), backend="casadi")
        q = rng.uniform(-1, 1, 5)
        T, frames = np.eye(4), []
        for qi, r in zip(q, rows):
            theta = r["theta"] + (qi + r["offset"] if r["joint"] == "R" else 0.0)
            d = r["d"] + (qi + r["offset"] if r["joint"] == "P" else 0.0)
            A = (Rz(theta) @ Tr(z=d) @ Tr(x=r["a"]) @ Rx(r["alpha"]) if convention == "standard"
                 else Rx(r["alpha"]) @ Tr(x=r["a"]) @ Rz(theta) @ Tr(z=d))
            T = T @ A
            frames.append(T)
        close(kin.link_poses(q), np.array(frames), 1e-12)
        close(kin.fk(q), frames[-1] @ T_tip, 1e-12)
        close(kin.jacobian(q), fd_jacobian(kin.fk, q), 1e-8)


def test_an_empty_task_map_is_refused():
    """Defect: a task map with no output rows ended in NumPy's IndexError from the SVD."""
    import casadi as ca

    dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    qs = ca.SX.sym("q", 2)
    with pytest.raises(rd.ArgumentError, match=r"cartesian_dynamics: the task map 'empty' has no output rows"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], ca.Function("empty", [qs], [ca.SX(0, 1)]))


def test_task_force_torques_are_gauss_least_constraint_not_least_acceleration(panda, rng):
    """τ = Jᵀ F of F = Λ ẍ + μ + p̄ is, among all torques τ + Nᵀ τ0 giving the same ẍ, the one
    of least τᵀ M⁻¹ τ, and its q̈ deviates from the free motion's M-orthogonally to the null
    space (Gauss); it is NOT the q̈ of least ½ q̈ᵀ M q̈ (the docstring said so before)."""
    q, qd = rng.uniform(-1.5, 1.5, 7), rng.uniform(-1.5, 1.5, 7)
    cm = rd.cartesian_dynamics(panda, q, qd, "pose")
    M, J = panda.mass_matrix(q), cm.J
    xdd = rng.normal(size=6)
    tau = J.T @ cm.force(xdd)
    qdd = panda.forward_dynamics(q, qd, tau)
    close(J @ qdd + cm.Jdot @ qd, xdd, 1e-9)
    norm = lambda t: t @ np.linalg.solve(M, t)  # noqa: E731
    for _ in range(3):
        other = tau + cm.N.T @ rng.normal(size=7)
        close(J @ panda.forward_dynamics(q, qd, other) + cm.Jdot @ qd, xdd, 1e-9)
        assert norm(other) > norm(tau)
    free = panda.forward_dynamics(q, qd, np.zeros(7))
    close((qdd - free) @ M @ cm.N, np.zeros(7), 1e-9)
    b = xdd - cm.Jdot @ qd
    least = np.linalg.solve(M, J.T) @ np.linalg.solve(J @ np.linalg.solve(M, J.T), b)
    assert np.abs(least - qdd).max() > 1e-3
