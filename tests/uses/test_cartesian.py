"""Task-space dynamics: M_p SPD, Ṁ_p − 2 S_p skew (central differences along a motion), task
forces that reproduce the joint torques, Λ = M_p for square tasks, the redundant-robot
quantities (J̄, N), J̇ against central differences (and Pinocchio, slow)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import robodyn as rd

H = 1e-6


def close(a, b, tol=1e-9):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


@pytest.fixture(scope="module")
def dyn():
    return rd.dynamics(rd.models.planar_2r(), backend="casadi")


def states(rng, n, k=4):
    q = rng.uniform(-2.5, 2.5, size=(k, n))
    q[:, 1:] = np.sign(q[:, 1:]) * np.clip(np.abs(q[:, 1:]), 0.4, None)  # away from the stretched arm
    return q, rng.uniform(-1.5, 1.5, size=(k, n)), rng.uniform(-3, 3, size=(k, n))


def mv(A, v):
    return np.einsum("...ij,...j->...i", A, v)


def test_jacobian_derivative_is_the_time_derivative_of_the_jacobian(dyn, rng):
    q, qd, _ = states(rng, 2)
    Jdot = dyn.jacobian_derivative(q, qd)
    assert Jdot.shape == (4, 6, 2)
    close(Jdot, (dyn.jacobian(q + H * qd) - dyn.jacobian(q - H * qd)) / (2 * H), 1e-7)


def test_square_task_on_the_2r(dyn, rng):
    """Position task in the plane (rows x, y of the 2R's Jacobian; its z row is zero)."""
    q, qd, qdd = states(rng, 2)
    cm = rd.cartesian_dynamics(dyn, q, qd, "position", rows=(0, 1))
    assert not cm.redundant and cm.M_p.shape == (4, 2, 2) and cm.S_p.shape == (4, 2, 2)
    # SPD
    close(cm.M_p, np.swapaxes(cm.M_p, -1, -2), 0)
    assert (np.linalg.eigvalsh(cm.M_p) > 0).all()
    # Λ = (J M⁻¹ Jᵀ)⁻¹ equals J⁻ᵀ M J⁻¹; J̄ = J⁻¹, N = 0
    M = dyn.mass_matrix(q)
    J = cm.J
    close(np.linalg.inv(J @ np.linalg.solve(M, np.swapaxes(J, -1, -2))), cm.M_p, 1e-10)
    close(cm.J_bar, np.linalg.inv(J), 1e-12)
    close(cm.N, np.zeros((4, 2, 2)), 0)
    # task forces reproduce the joint torques: Jᵀ F = M q̈ + c + g for ẍ = J q̈ + J̇ q̇
    xdd = mv(J, qdd) + mv(cm.Jdot, qd)
    F = cm.force(xdd)
    close(mv(np.swapaxes(J, -1, -2), F), dyn.rigid_inverse_dynamics(q, qd, qdd), 1e-10)
    # c_p = S_p ẋ
    close(mv(cm.S_p, cm.xd), cm.c_p, 1e-10)
    close(cm.xd, mv(J, qd), 0)


def test_Mp_dot_minus_2Sp_is_skew_along_a_motion(dyn, rng):
    """Ṁ_p by central differences of M_p along q(t) = q + t q̇."""
    q, qd, _ = states(rng, 2)
    cm = rd.cartesian_dynamics(dyn, q, qd, "position", rows=(0, 1))
    plus = rd.cartesian_dynamics(dyn, q + H * qd, qd, "position", rows=(0, 1)).M_p
    minus = rd.cartesian_dynamics(dyn, q - H * qd, qd, "position", rows=(0, 1)).M_p
    K = (plus - minus) / (2 * H) - 2 * cm.S_p
    close(K + np.swapaxes(K, -1, -2), np.zeros_like(K), 1e-6)
    assert np.abs(K).max() > 1e-2  # not trivially zero


def test_a_casadi_task_map_gives_the_same_model(dyn, rng):
    """x = (x, y) of the tool from the robot's own fk function (a casadi.Function of q)."""
    fk = dyn.function("fk")
    qs = ca.SX.sym("q", 2)
    T = fk(qs)  # the 4x4 pose
    task = ca.Function("xy", [qs], [ca.vertcat(T[0, 3], T[1, 3])])
    q, qd, _ = states(rng, 2)
    a = rd.cartesian_dynamics(dyn, q, qd, task)
    b = rd.cartesian_dynamics(dyn, q, qd, "position", rows=(0, 1))
    for name in ("M_p", "c_p", "g_p", "J", "Jdot", "S_p"):
        close(getattr(a, name), getattr(b, name), 1e-10)
    # unbatched in, unbatched out
    one = rd.cartesian_dynamics(dyn, q[0], qd[0], task)
    assert one.M_p.shape == (2, 2) and one.c_p.shape == (2,)
    close(one.M_p, b.M_p[0], 1e-10)


def test_redundant_task_on_the_2r(dyn, rng):
    """One task row (the tool's height y) on two joints: Λ, J̄, μ, p̄ and N."""
    q, qd, qdd = states(rng, 2)
    cm = rd.cartesian_dynamics(dyn, q, qd, "position", rows=(1,))
    assert cm.redundant and cm.M_p.shape == (4, 1, 1) and cm.S_p is None
    M = dyn.mass_matrix(q)
    J, JT = cm.J, np.swapaxes(cm.J, -1, -2)
    close(cm.Lambda, np.linalg.inv(J @ np.linalg.solve(M, JT)), 1e-10)
    assert (cm.M_p[:, 0, 0] > 0).all()
    close(J @ cm.J_bar, np.ones((4, 1, 1)), 1e-10)
    close(cm.N @ cm.N, cm.N, 1e-10)  # a projector
    close(J @ cm.N, np.zeros((4, 1, 2)), 1e-10)  # null-space velocities move no task coordinate
    close(cm.N @ cm.J_bar, np.zeros((4, 2, 1)), 1e-10)  # dynamically consistent: N J̄ = 0
    # J̄ᵀ τ = Λ ẍ + μ + p̄ for any joint motion
    tau = dyn.rigid_inverse_dynamics(q, qd, qdd)
    close(mv(np.swapaxes(cm.J_bar, -1, -2), tau), cm.force(mv(J, qdd) + mv(cm.Jdot, qd)), 1e-10)


def test_errors(dyn):
    with pytest.raises(rd.NumericalError, match=r"^cartesian_dynamics: the task Jacobian is singular at "
                                                 r"q = \[0\.3, 0\.0\]: smallest singular value [-\d.e]+ ≤ rcond · largest = 1e-08 · 1\.97$"):
        rd.cartesian_dynamics(dyn, [0.3, 0.0], [0.0, 0.0], "position", rows=(0, 1))
    with pytest.raises(rd.ArgumentError, match=r"the task has 3 rows but the robot 2 joints: no task inertia "
                                                r"exists; choose 2 or fewer rows with rows=\.\.\. \(e\.g\. rows=\(0, 1\)\)"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], "position")
    with pytest.raises(rd.ArgumentError, match=r"task must be 'position', 'pose' or a casadi.Function, got 'orientation'"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], "orientation")
    with pytest.raises(rd.ArgumentError, match=r"rows must be distinct int indices in 0\.\.2, got \(0, 0\)"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], "position", rows=(0, 0))
    with pytest.raises(rd.ArgumentError, match=r"rows must be distinct int indices in 0\.\.2, got \(0, 3\)"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], "position", rows=(0, 3))
    qs = ca.SX.sym("q", 3)
    with pytest.raises(rd.ArgumentError, match=r"the task map's input must be q of size 2, got shape \(3, 1\)"):
        rd.cartesian_dynamics(dyn, [0.3, 1.0], [0.0, 0.0], ca.Function("bad", [qs], [qs[0]]))
    with pytest.raises(rd.ArgumentError, match="needs a robot with kinematics"):
        rd.cartesian_dynamics(rd.dynamics(rd.models.parallelogram(), backend="casadi"), [0.3, 1.0], [0.0, 0.0])
    with pytest.raises(rd.ArgumentError, match="an elastic-joint robot has no task-space model"):
        rd.cartesian_dynamics(rd.dynamics(rd.models.planar_2r_elastic(), backend="casadi"), np.zeros(4), np.zeros(4))


@pytest.mark.parametrize("name, rel, tip", [
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", "panda_link8"),
])
def test_urdf_arms_pose_task(name, rel, tip, rng):
    """UR5 (6 joints: square pose task) and Panda (7 joints: redundant); J̇ equals Pinocchio's
    frame-Jacobian time variation (LOCAL_WORLD_ALIGNED)."""
    from tests._peers import erd, pin_model, pinocchio

    robot = rd.Robot.from_urdf(erd(rel), tip=tip)
    dyn = rd.dynamics(robot, backend="casadi")
    n = robot.n
    q, qd, qdd = (rng.uniform(-1, 1, size=n) for _ in range(3))
    cm = rd.cartesian_dynamics(dyn, q, qd, "pose")
    assert cm.redundant == (n > 6)
    assert (np.linalg.eigvalsh(cm.M_p) > 0).all()
    tau = dyn.rigid_inverse_dynamics(q, qd, qdd)
    F = cm.force(cm.J @ qdd + cm.Jdot @ qd)
    close(cm.J_bar.T @ tau, F, 1e-8)
    if not cm.redundant:
        close(cm.J.T @ F, tau, 1e-8)
    pin = pinocchio()
    lock = ("panda_finger_joint1", "panda_finger_joint2") if name == "panda" else ()
    model = pin_model(rel, lock=lock)
    data = model.createData()
    pin.computeJointJacobiansTimeVariation(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    if tip:
        ref = pin.getFrameJacobianTimeVariation(model, data, model.getFrameId(tip), lwa)
    else:  # robodyn's end effector of this URDF is the last joint's frame (as in test_pinocchio)
        ref = pin.getJointJacobianTimeVariation(model, data, model.njoints - 1, lwa)
    close(dyn.jacobian_derivative(q, qd), ref, 1e-9)
