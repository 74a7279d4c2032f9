"""Simulation speed: robodyn's compiled RK4 loop against MuJoCo's native ``rollout``.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_simulate.py

The Panda of example-robot-data (7 joints, fingers locked at 0 in both: fixed joints in the
URDF given to MuJoCo, visual and collision geometry stripped), RK4 at dt = 1 ms, PD plus
gravity compensation to a set-point (robodyn: ``rd.controllers.PDGravity``; MuJoCo: position
actuators ``kp`` with velocity feedback ``-kd q̇`` and ``gravcomp`` on every body, all evaluated
in each RK4 stage by both). Joint damping, friction loss, armature and limits are off in MuJoCo
(robodyn's Panda has none). Cases: one run of 10 s, and 1000 runs of 1 s in one batch, both on
one thread. Medians of interleaved repeats; the final states of the two are compared (the same
model and law should give the same motion). Never a timed test.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import robodyn as rd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests._peers import erd  # noqa: E402

URDF = "panda_description/urdf/panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
Q_REF = np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.6, 0.5])
Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
KP = np.array([200.0, 200.0, 200.0, 200.0, 50.0, 50.0, 20.0])
KD = np.array([30.0, 30.0, 30.0, 30.0, 8.0, 8.0, 3.0])


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def interleaved_medians(fns, repeats: int) -> list[float]:
    for fn in fns:
        fn()  # warm-up (builds kernels)
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def mujoco_model(path: Path):
    import mujoco

    xml = path.read_text()
    xml = re.sub(r"<visual>.*?</visual>", "", xml, flags=re.S)
    xml = re.sub(r"<collision>.*?</collision>", "", xml, flags=re.S)
    for j in FINGERS:  # locked at 0, as in robodyn's model
        xml = re.sub(rf'(<joint name="{j}"[^>]*type=")prismatic(")', r"\1fixed\2", xml)
    spec = mujoco.MjSpec.from_string(xml)
    for body in spec.bodies:
        body.gravcomp = 1.0
    names = [j.name for j in spec.joints]
    for i, name in enumerate(names):
        act = spec.add_actuator()
        act.name = f"pd_{name}"
        act.target = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[0] = KP[i]
        act.biasprm[:3] = [0.0, -KP[i], -KD[i]]
    model = spec.compile()
    model.opt.timestep = 1e-3
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.dof_armature[:] = 0.0
    assert model.nv == 7 and model.nu == 7, (model.nv, model.nu)
    return mujoco, model


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--runs", type=int, default=1000)
    args = ap.parse_args(argv)
    path = erd(URDF)
    robot = rd.Robot.from_urdf(path, tip="panda_link8")
    dyn = rd.dynamics(robot, threads=1)
    ctrl = rd.controllers.PDGravity(KP, KD, q_ref=Q_REF)
    mujoco, mjm = mujoco_model(path)
    from mujoco import rollout

    data = mujoco.MjData(mjm)
    nstate = mujoco.mj_stateSize(mjm, mujoco.mjtState.mjSTATE_FULLPHYSICS)

    def mj_state(q0: np.ndarray) -> np.ndarray:
        d = mujoco.MjData(mjm)
        d.qpos[:] = q0
        mujoco.mj_forward(mjm, d)
        s = np.empty(nstate)
        mujoco.mj_getState(mjm, d, s, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        return s

    rng = np.random.default_rng(0)
    q0_batch = Q0 + rng.uniform(-0.2, 0.2, (args.runs, 7))
    s_one = mj_state(Q0)[None]
    s_batch = np.stack([mj_state(q) for q in q0_batch])
    ctrl_mj = np.broadcast_to(Q_REF, (1, 1, 7))
    out_one = np.empty((1, 10_000, nstate))
    out_batch = np.empty((args.runs, 1000, nstate))

    results = {}

    def rd_one():
        results["rd_one"] = rd.simulate(dyn, Q0, np.zeros(7), 10.0, controller=ctrl, threads=1, progress=False)

    def rd_batch():
        results["rd_batch"] = rd.simulate(dyn, q0_batch, np.zeros(7), 1.0, controller=ctrl, threads=1, progress=False)

    def mj_one():
        rollout.rollout(mjm, data, s_one, np.ascontiguousarray(np.broadcast_to(Q_REF, (1, 10_000, 7))),
                        nstep=10_000, state=out_one)

    def mj_batch():
        rollout.rollout(mjm, data, s_batch, np.ascontiguousarray(np.broadcast_to(Q_REF, (1, 1000, 7))),
                        nstep=1000, state=out_batch)

    t_build = time.perf_counter()
    rd_one()
    t_build = time.perf_counter() - t_build
    med = interleaved_medians([rd_one, mj_one, rd_batch, mj_batch], args.repeats)
    loop_one = results["rd_one"].stats.wall_time
    loop_batch = results["rd_batch"].stats.wall_time
    # the same motion? (MuJoCo's state rows are after each step: row k is t = (k + 1) dt)
    q_rd = results["rd_one"].q[-1]
    q_mj = out_one[0, -1, 1:1 + 7]
    qb_rd = results["rd_batch"].q[:, -1]
    qb_mj = out_batch[:, -1, 1:1 + 7]
    traj_rd = results["rd_one"].q[1:1001]
    traj_mj = out_one[0, :1000, 1:8]

    print(f"# robodyn {rd.__version__} simulation benchmark — {time.strftime('%Y-%m-%d')} — {cpu_name()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}, MuJoCo {mujoco.__version__}; "
          f"medians of {args.repeats} interleaved repeats, one thread")
    print(f"(first simulate call, kernels built or loaded from the cache: {t_build:.2f} s)\n")
    print("| case | robodyn rd.simulate (whole call) | robodyn C loop alone | MuJoCo rollout | ratio MuJoCo / robodyn (whole, loop) |")
    print("|---|---|---|---|---|")
    print(f"| Panda 10 s at 1 kHz, RK4, PD + gravity | {med[0] * 1e3:.1f} ms | {loop_one * 1e3:.1f} ms | "
          f"{med[1] * 1e3:.1f} ms | {med[1] / med[0]:.1f}×, {med[1] / loop_one:.1f}× |")
    print(f"| {args.runs} runs × 1 s, one batch | {med[2] * 1e3:.0f} ms | {loop_batch * 1e3:.0f} ms | "
          f"{med[3] * 1e3:.0f} ms | {med[3] / med[2]:.1f}×, {med[3] / loop_batch:.1f}× |")
    print(f"\nper RK4 step: robodyn {med[0] / 1e4 * 1e6:.2f} µs (loop {loop_one / 1e4 * 1e6:.2f} µs), "
          f"MuJoCo {med[1] / 1e4 * 1e6:.2f} µs")
    print(f"same motion: max |q_robodyn − q_MuJoCo| over the first second {np.max(np.abs(traj_rd - traj_mj)):.1e} rad, "
          f"at 10 s {np.max(np.abs(q_rd - q_mj)):.1e} rad; batch at 1 s {np.max(np.abs(qb_rd - qb_mj)):.1e} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
