"""robodyn's kernels against Pinocchio on example-robot-data URDFs and random DH chains.

Tolerance: 1e-9 relative per entry (absolute floor 1e-9 times the array's largest entry).
The Pinocchio models are read by Pinocchio's own URDF parser and converted joint by joint
(tests/_peers.py), so these tests check robodyn's algorithms independently of its parser;
tests/description checks the parser against the same models.
"""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from tests._peers import pin_from_robot, pin_model, pin_terms, robot_from_pin

ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ()),
    "panda": ("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
    "z1": ("z1_description/urdf/z1.urdf", ()),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", ()),
}


def close(a, b, tol=1e-9):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def random_state(rng, n, k=4):
    return [rng.uniform(-2.0, 2.0, size=n) for _ in range(k)]


def compare(robot, model, rng, backend, n_states=3):
    dyn = rd.dynamics(robot, backend=backend)
    for _ in range(n_states):
        q, qd, qdd, tau = random_state(rng, robot.n)
        ref = pin_terms(model, q, qd, qdd, tau)
        close(dyn.inverse_dynamics(q, qd, qdd), ref["tau"])
        close(dyn.mass_matrix(q), ref["M"])
        close(dyn.gravity(q), ref["g"])
        close(dyn.coriolis(q, qd), ref["c"])
        close(dyn.forward_dynamics(q, qd, tau), ref["qdd"], 1e-8)
        close(dyn.coriolis_matrix(q, qd), ref["S"])
        T_tip = ref["fk"] @ np.asarray(robot.T_tip)
        close(dyn.fk(q), T_tip)
        close(dyn.link_poses(q), ref["links"] @ np.asarray(robot.link_frames))
        # Pinocchio's Jacobian is at the last joint's origin: move it to the tip point
        r = T_tip[:3, 3] - ref["fk"][:3, 3]
        J = ref["J"].copy()
        J[:3] -= np.cross(r, J[3:].T).T
        close(dyn.jacobian(q), J)


# every robot on CasADi's evaluator; compiled: the benchmark robots by default, the others slow
_URDF_CASES = [(name, "casadi") for name in sorted(ROBOTS)] + [
    (name, "compiled") if name in ("panda", "ur5") else pytest.param(name, "compiled", marks=pytest.mark.slow)
    for name in sorted(ROBOTS)
]


@pytest.mark.parametrize("name, backend", _URDF_CASES)
def test_urdf_robot_matches_pinocchio(name, rng, backend):
    if backend == "compiled":
        from robodyn.kernels.build import compiler

        if compiler() is None:
            pytest.skip("no C compiler")
    rel, lock = ROBOTS[name]
    model = pin_model(rel, lock=lock)
    compare(robot_from_pin(model, name), model, rng, backend)


def random_dh_chain(rng, n):
    links = []
    for i in range(n):
        joint = "P" if rng.random() < 0.35 else "R"
        # a physical inertia tensor: a cloud of point masses about the CoM
        pts = rng.normal(size=(4, 3)) * 0.2
        inertia = sum(0.25 * (p @ p * np.eye(3) - np.outer(p, p)) for p in pts)
        links.append(
            rd.DHLink(
                a=rng.uniform(-0.5, 0.5), alpha=rng.uniform(-np.pi, np.pi),
                d=0.0 if joint == "P" else rng.uniform(-0.3, 0.3),
                theta=rng.uniform(-np.pi, np.pi) if joint == "P" else 0.0,
                offset=rng.uniform(-0.5, 0.5), joint=joint, mass=rng.uniform(0.2, 3.0),
                com=rng.uniform(-0.2, 0.2, size=3), inertia=inertia,
            )
        )
    return links


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", [1, 2, 3])
# the graphs are checked on CasADi's evaluator by default; compiled = in-process is checked in
# tests/kernels, and compiling six random chains here (about 30 s) is left to the slow run
@pytest.mark.parametrize("backend", ["casadi", pytest.param("compiled", marks=pytest.mark.slow)])
def test_random_dh_chain_matches_pinocchio(convention, seed, backend):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    g = rng.normal(size=3) * 5.0
    robot = rd.Robot.from_dh(random_dh_chain(rng, n), convention=convention, gravity=g)
    compare(robot, pin_from_robot(robot), rng, backend, n_states=2)


# robodyn's own URDF reader, end to end: kinematics and dynamics against Pinocchio
URDF_CHAINS = {
    # name: (file, tip for robodyn, joints Pinocchio locks, compare the dynamics too)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, (), True),
    "z1": ("z1_description/urdf/z1.urdf", None, (), True),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, (), True),
    # robodyn drops the movable fingers, Pinocchio's reduced model keeps their mass: kinematics only
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8", ("panda_finger_joint1", "panda_finger_joint2"), False),
}


def pin_frame(model, frame, q):
    """Pinocchio's pose and LOCAL_WORLD_ALIGNED Jacobian of a frame."""
    from tests._peers import pinocchio

    pin = pinocchio()
    data = model.createData()
    fid = model.getFrameId(frame)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].homogeneous.copy(), J


@pytest.mark.parametrize("name", sorted(URDF_CHAINS))
def test_from_urdf_matches_pinocchio(name, rng):
    from tests._peers import erd

    rel, tip, lock, dynamics_too = URDF_CHAINS[name]
    robot = rd.Robot.from_urdf(erd(rel), tip=tip)
    model = pin_model(rel, lock=lock)
    assert robot.n == model.nv
    dyn = rd.dynamics(robot, backend="casadi")  # the reader end to end; compiled: test above
    for _ in range(3):
        q, qd, qdd, tau = random_state(rng, robot.n)
        ref = pin_terms(model, q, qd, qdd, tau)
        close(dyn.link_poses(q), ref["links"], 1e-10)
        if not dynamics_too:
            # the tip frame (panda_link8, fixed below joint 7): pose and frame Jacobian
            fk_ref, J_ref = pin_frame(model, tip, q)
            close(dyn.fk(q), fk_ref, 1e-10)
            close(dyn.jacobian(q), J_ref, 1e-10)
        if dynamics_too:
            close(dyn.fk(q), ref["fk"], 1e-10)
            close(dyn.jacobian(q), ref["J"], 1e-10)
            close(dyn.inverse_dynamics(q, qd, qdd), ref["tau"])
            close(dyn.mass_matrix(q), ref["M"])
            close(dyn.forward_dynamics(q, qd, tau), ref["qdd"], 1e-8)
            close(dyn.coriolis_matrix(q, qd), ref["S"])


# derivatives: computeRNEADerivatives / computeABADerivatives, on CasADi's evaluator (the same
# graphs compile: tests/kernels/test_derivatives.py checks compiled = in-process)
@pytest.fixture(scope="module", params=["ur5", "panda"])
def pin_twin(request):
    rel, lock = ROBOTS[request.param]
    model = pin_model(rel, lock=lock)
    return model, rd.dynamics(robot_from_pin(model, request.param), backend="casadi")


def test_derivatives_match_pinocchio(pin_twin, rng):
    """(∂τ/∂q, ∂τ/∂q̇, M) and (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) to 1e-8 relative, per entry."""
    from tests._peers import pinocchio

    pin = pinocchio()
    model, dyn = pin_twin
    data = model.createData()
    for _ in range(3):
        q, qd, qdd, tau = random_state(rng, model.nv)
        d = dyn.inverse_dynamics_derivatives(q, qd, qdd)
        for ours, ref in zip(d, pin.computeRNEADerivatives(model, data, q, qd, qdd)):
            close(ours, ref, 1e-8)
        d = dyn.forward_dynamics_derivatives(q, qd, tau)
        for ours, ref in zip(d, pin.computeABADerivatives(model, data, q, qd, tau)):
            close(ours, ref, 1e-8)
