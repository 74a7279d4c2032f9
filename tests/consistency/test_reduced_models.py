"""URDF chains with locked joints against Pinocchio's reduced models, in dynamics.

robodyn reads the URDF itself, locks every movable joint that is not on the chain base → tip
(grippers, other arms, heads, joints beyond the tip or above the base) and merges their bodies;
Pinocchio reads the same file with its own parser and ``buildReducedModel`` locks the same
joints at the same values. τ, M, g, c and q̈ must agree to 1e-9 (relative per entry).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import robodyn as rd
from tests._peers import erd, pin_q, pin_reduced_model, pinocchio
from tests.consistency.test_pinocchio import close

# (file, base, tip): arms with grippers or side branches, tips before and beyond the gripper,
# bases that are not the root
CHAINS = {
    "panda-link8": ("panda_description/urdf/panda.urdf", None, "panda_link8"),
    "panda-link4": ("panda_description/urdf/panda.urdf", None, "panda_link4"),
    "panda-base2": ("panda_description/urdf/panda.urdf", "panda_link2", "panda_link8"),
    "so100": ("so_arm_description/urdf/so100.urdf", None, "gripper"),
    "so101": ("so_arm_description/urdf/so101.urdf", None, "gripper_link"),
    "so101-jaw": ("so_arm_description/urdf/so101.urdf", None, None),
    "z1": ("z1_description/urdf/z1.urdf", None, "link06"),
    "ur5-gripper": ("ur_description/urdf/ur5_gripper.urdf", None, "wrist_3_link"),
    "tiago": ("tiago_description/robots/tiago.urdf", "torso_lift_link", "arm_7_link"),
    "tiago-dual": ("tiago_description/robots/tiago_dual.urdf", "torso_lift_link", "arm_left_7_link"),
    "baxter": ("baxter_description/urdf/baxter.urdf", None, "right_wrist"),
    "talos-arm": ("talos_data/robots/talos_left_arm.urdf", None, "arm_left_6_link"),
    "kinova": ("kinova_description/robots/kinova.urdf", None, "j2s6s200_link_6"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, None),
    # arms of bigger robots: everything else (legs, the other arm, head, grippers) locked, and
    # bases that are not the root
    "pr2-arm": ("pr2_description/urdf/pr2.urdf", "torso_lift_link", "r_wrist_roll_link"),
    "talos-full-arm": ("talos_data/robots/talos_full_v2.urdf", "torso_2_link", "arm_left_7_link"),
    "icub-arm": ("icub_description/robots/icub.urdf", "chest", "l_hand"),
    "baxter-torso": ("baxter_description/urdf/baxter.urdf", "torso", "left_wrist"),
    "ur3-gripper": ("ur_description/urdf/ur3_gripper.urdf", None, "wrist_3_link"),
}


def reduced_pair(rel, base, tip, lock=None, strict=True):
    """(robodyn robot, Pinocchio reduced model) of one chain with the same locked joints."""
    robot = rd.Robot.from_urdf(erd(rel), base=base, tip=tip, lock=lock, strict=strict)
    return robot, pin_reduced_model(erd(rel), robot)


def compare_dynamics(robot, model, rng, n_states=2):
    pin = pinocchio()
    data = model.createData()
    # CasADi's evaluator: the same graphs as the compiled kernels (tests/kernels checks that they
    # agree), without compiling five kernels for each of these 26 robots
    dyn = rd.dynamics(robot, backend="casadi")
    for _ in range(n_states):
        q, qd, qdd, tau = (rng.uniform(-1.5, 1.5, size=robot.n) for _ in range(4))
        pq = pin_q(model, q)
        close(dyn.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, pq, qd, qdd))
        M = pin.crba(model, data, pq)
        close(dyn.mass_matrix(q), np.triu(M) + np.triu(M, 1).T)
        g = pin.computeGeneralizedGravity(model, data, pq)
        close(dyn.gravity(q), g)
        close(dyn.coriolis(q, qd), pin.nonLinearEffects(model, data, pq, qd) - g)
        close(dyn.forward_dynamics(q, qd, tau), pin.aba(model, data, pq, qd, tau), 1e-8)


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_locked_chain_matches_pinocchio_reduced_model(name, rng):
    rel, base, tip = CHAINS[name]
    robot, model = reduced_pair(rel, base, tip)
    compare_dynamics(robot, model, rng)


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_locked_chain_at_nonzero_locks_matches_pinocchio(name, rng):
    """Every locked joint (but mimic followers, which follow their leader) at a random position
    inside its limits (and within ±1)."""
    rel, base, tip = CHAINS[name]
    robot, _ = reduced_pair(rel, base, tip)
    joints = {j.get("name"): j for j in ET.parse(erd(rel)).getroot().findall("joint")}
    lock = {}
    for lj in robot.locked:
        el = joints[lj.name]
        if lj.type not in ("R", "P") or el.find("mimic") is not None:
            continue
        lim = el.find("limit")
        lo, hi = -1.0, 1.0
        if lim is not None and el.get("type") != "continuous":
            lo, hi = max(lo, float(lim.get("lower", lo))), min(hi, float(lim.get("upper", hi)))
        lock[lj.name] = float(rng.uniform(lo, hi))
    if not lock:
        pytest.skip("no joint to lock")
    robot, model = reduced_pair(rel, base, tip, lock=lock)
    got = {lj.name: lj.value for lj in robot.locked}
    assert all(got[k] == v for k, v in lock.items())
    compare_dynamics(robot, model, rng)


def test_panda_link4_gravity_includes_the_locked_arm():
    robot, model = reduced_pair("panda_description/urdf/panda.urdf", None, "panda_link4")
    pin = pinocchio()
    q = np.array([0.0, 0.8, 0.0, -1.2])
    g = rd.dynamics(robot, backend="casadi").gravity(q)
    close(g, pin.computeGeneralizedGravity(model, model.createData(), q))
    # the arm beyond link 4 (about 9 kg) is part of the model: far above the link-4-only value
    assert robot.masses.sum() > 15.0
    assert {lj.name for lj in robot.locked} == {
        "panda_joint5", "panda_joint6", "panda_joint7", "panda_finger_joint1", "panda_finger_joint2"}


def test_base_not_root_rotates_gravity():
    robot, model = reduced_pair("panda_description/urdf/panda.urdf", "panda_link2", "panda_link8",
                                lock={"panda_joint1": 0.3, "panda_joint2": -0.7})
    # panda_joint2 tilts link 2: gravity in its frame is no longer along -z
    assert abs(robot.gravity[2]) < 9.81 - 1e-3 and np.isclose(np.linalg.norm(robot.gravity), 9.81)
    compare_dynamics(robot, model, np.random.default_rng(3))


@pytest.mark.filterwarnings("ignore::robodyn.errors.DescriptionWarning")
def test_lenient_chain_with_published_non_physical_links_matches_pinocchio(rng):
    """The PR2 from its base: the locked head carries ``sensor_mount_link``, whose moments violate
    the triangle inequality. Refused strictly; with strict=False the same numbers as Pinocchio."""
    rel = "pr2_description/urdf/pr2.urdf"
    with pytest.raises(rd.DescriptionError, match=r"link 'sensor_mount_link': principal moments"):
        rd.Robot.from_urdf(erd(rel), base="base_footprint", tip="r_forearm_link")
    robot, model = reduced_pair(rel, "base_footprint", "r_forearm_link", strict=False)
    compare_dynamics(robot, model, rng)
