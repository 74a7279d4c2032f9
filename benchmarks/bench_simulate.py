"""Simulation speed: robodyn's compiled RK4 loop against MuJoCo's native ``rollout`` and the
Robotics Toolbox's ``fdyn``.

Run:  .venv/bin/pip install -e ".[bench,test]" && .venv/bin/python benchmarks/bench_simulate.py
      (``--only mujoco`` or ``--only rtb`` for one part; ``uptime`` beside the figures: the
      machine's load changes them, the ratios of interleaved repeats less so; ``--only loop``
      times the compiled RK4 loop alone in a C harness, ``rk4_loop.c``, and prints the
      callgrind command for its instruction count)

The Panda of example-robot-data (7 joints, fingers locked at 0 in both: fixed joints in the
URDF given to MuJoCo, visual and collision geometry stripped), RK4 at dt = 1 ms, PD plus
gravity compensation to a set-point (robodyn: ``rd.controllers.PDGravity``; MuJoCo: position
actuators ``kp`` with velocity feedback ``-kd q̇`` and ``gravcomp`` on every body, all evaluated
in each RK4 stage by both). Joint damping, friction loss, armature and limits are off in MuJoCo
(robodyn's Panda has none). Cases: one run of 10 s, and 1000 runs of 1 s in one batch, both on
one thread. Medians of interleaved repeats; the final states of the two are compared (the same
model and law should give the same motion). Never a timed test.

The Robotics Toolbox part: its PUMA 560 (``rtb.models.DH.Puma560()`` with its drives — rotor
inertias J_m, gear ratios G, viscous friction B —, Coulomb friction off: a discontinuity its
adaptive integrator crawls through) and robodyn's model of the same numbers (the toolbox's rows
with ``strict=False``, ``with_motors(J_m, G)``, link-side viscous friction G² B; checked against
``p.accel``), PD plus gravity compensation (the toolbox: a Python torque function with
``gravload``), no saturation. ``fdyn`` integrates with SciPy's RK45 at its default tolerances
(rtol 1e-3, atol 1e-6), and again at rtol 1e-8, atol 1e-10 (accuracy like RK4 at 1 kHz); robodyn
runs RK4 at 1 kHz. Each side's span is printed; the ratio is of the cost per simulated second.
The error column is each run's distance to robodyn's RK4 at 0.125 ms at the end of its span.
Skipped when roboticstoolbox-python is not installed.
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


def interleaved_times(fns, repeats: int) -> tuple[list[list[float]], list[list[float]]]:
    """(wall times, CPU times of the calling thread) of each function over interleaved repeats,
    after one warm-up call each. The thread's CPU time leaves out the time other processes
    held the core (the machine's load); both peers run on the calling thread here."""
    for fn in fns:
        fn()  # warm-up (builds kernels)
    wall: list[list[float]] = [[] for _ in fns]
    cpu: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            c0, t0 = time.thread_time(), time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.thread_time() - c0)
    return wall, cpu


def interleaved_medians(fns, repeats: int) -> list[float]:
    return [statistics.median(t) for t in interleaved_times(fns, repeats)[0]]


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


def header(args: argparse.Namespace, extra: str = "") -> None:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"# robodyn {rd.__version__} simulation benchmark — {time.strftime('%Y-%m-%d %H:%M')} — {cpu_name()}, "
          f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, Python "
          f"{platform.python_version()}{extra}; medians of {args.repeats} interleaved repeats, one thread")


def mujoco_part(args: argparse.Namespace) -> None:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        print("MuJoCo is not installed (pip install -e '.[bench]'): its comparison is skipped")
        return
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
    loops: dict[str, list[float]] = {"rd_one": [], "rd_batch": []}

    def rd_one():
        results["rd_one"] = None  # the previous result is not kept alive during the call
        results["rd_one"] = rd.simulate(dyn, Q0, np.zeros(7), 10.0, controller=ctrl, threads=1, progress=False)
        loops["rd_one"].append(results["rd_one"].stats.wall_time)

    def rd_batch():
        results["rd_batch"] = None
        results["rd_batch"] = rd.simulate(dyn, q0_batch, np.zeros(7), 1.0, controller=ctrl, threads=1, progress=False)
        loops["rd_batch"].append(results["rd_batch"].stats.wall_time)

    def mj_one():
        rollout.rollout(mjm, data, s_one, np.ascontiguousarray(np.broadcast_to(Q_REF, (1, 10_000, 7))),
                        nstep=10_000, state=out_one)

    def mj_batch():
        rollout.rollout(mjm, data, s_batch, np.ascontiguousarray(np.broadcast_to(Q_REF, (1, 1000, 7))),
                        nstep=1000, state=out_batch)

    t_build = time.perf_counter()
    rd_one()
    t_build = time.perf_counter() - t_build
    wall, cpu = interleaved_times([rd_one, mj_one, rd_batch, mj_batch], args.repeats)
    med = [statistics.median(t) for t in wall]
    cpu_med = [statistics.median(t) for t in cpu]
    # the ratio of each repeat (the two calls next to each other in time): its spread shows
    # how reliably the target is met
    one_ratios = sorted(m / r for r, m in zip(wall[0], wall[1]))
    loop_one = statistics.median(loops["rd_one"][-args.repeats:])  # the C loop (and its output arrays)
    loop_batch = statistics.median(loops["rd_batch"][-args.repeats:])
    # the same motion? (MuJoCo's state rows are after each step: row k is t = (k + 1) dt)
    q_rd = results["rd_one"].q[-1]
    q_mj = out_one[0, -1, 1:1 + 7]
    qb_rd = results["rd_batch"].q[:, -1]
    qb_mj = out_batch[:, -1, 1:1 + 7]
    traj_rd = results["rd_one"].q[1:1001]
    traj_mj = out_one[0, :1000, 1:8]

    header(args, f", MuJoCo {mujoco.__version__}")
    print(f"(first simulate call, kernels built or loaded from the cache: {t_build:.2f} s)\n")
    print("| case | robodyn rd.simulate (whole call) | robodyn C loop alone | MuJoCo rollout | ratio MuJoCo / robodyn (whole, loop) |")
    print("|---|---|---|---|---|")
    print(f"| Panda 10 s at 1 kHz, RK4, PD + gravity | {med[0] * 1e3:.1f} ms | {loop_one * 1e3:.1f} ms | "
          f"{med[1] * 1e3:.1f} ms | {med[1] / med[0]:.1f}×, {med[1] / loop_one:.1f}× |")
    print(f"| {args.runs} runs × 1 s, one batch | {med[2] * 1e3:.0f} ms | {loop_batch * 1e3:.0f} ms | "
          f"{med[3] * 1e3:.0f} ms | {med[3] / med[2]:.1f}×, {med[3] / loop_batch:.1f}× |")
    print(f"\nper RK4 step: robodyn {med[0] / 1e4 * 1e6:.2f} µs (loop {loop_one / 1e4 * 1e6:.2f} µs), "
          f"MuJoCo {med[1] / 1e4 * 1e6:.2f} µs")
    print(f"one run, ratio of each repeat (wall): {one_ratios[0]:.1f}× … {one_ratios[-1]:.1f}× (median "
          f"{statistics.median(one_ratios):.1f}×); by the thread's CPU time: robodyn {cpu_med[0] * 1e3:.1f} ms, "
          f"MuJoCo {cpu_med[1] * 1e3:.1f} ms, {cpu_med[1] / cpu_med[0]:.1f}×; batch {cpu_med[3] / cpu_med[2]:.1f}×")
    print(f"same motion: max |q_robodyn − q_MuJoCo| over the first second {np.max(np.abs(traj_rd - traj_mj)):.1e} rad, "
          f"at 10 s {np.max(np.abs(q_rd - q_mj)):.1e} rad; batch at 1 s {np.max(np.abs(qb_rd - qb_mj)):.1e} rad")
    targets = ((med[1] / med[0], 5.0, "one run, whole call"), (med[3] / med[2], 10.0, f"{args.runs} runs, whole call"))
    for got, want, what in targets:
        print(f"target ≥ {want:g}× ({what}): {got:.1f}× — {'met' if got >= want else 'NOT met'}")


# ---------------------------------------------------------------------------- Robotics Toolbox
RTB_KP = np.array([200.0, 200.0, 200.0, 20.0, 20.0, 20.0])
RTB_KD = np.array([20.0, 20.0, 20.0, 2.0, 2.0, 2.0])
RTB_Q0 = np.array([0.0, -0.6, 0.4, 0.3, -0.4, 0.5])
RTB_QREF = RTB_Q0 + np.array([0.5, -0.3, 0.4, -0.6, 0.5, -0.4])


def rtb_puma():
    """The toolbox's PUMA 560 with its drives (Coulomb off) and robodyn's model of its numbers."""
    import warnings

    import roboticstoolbox as rtb

    p = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=False)
    rows = [rd.DHLink(a=L.a, alpha=L.alpha, d=L.d, offset=L.offset, mass=L.m, com=L.r, inertia=L.I,
                      q_min=L.qlim[0], q_max=L.qlim[1], name=f"j{k + 1}") for k, L in enumerate(p.links)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rd.DescriptionWarning)  # link 1's lone I_yy, link 3's moments
        robot = rd.Robot.from_dh(rows, name="puma560_rtb", strict=False)
    G = np.array([L.G for L in p.links])
    robot = robot.with_motors([L.Jm for L in p.links], G).with_friction(viscous=G**2 * np.array([L.B for L in p.links]))
    return rtb, p, robot


def _sine_reference(t: np.ndarray):
    """q_r(t) = q0 + A sin(ω t) per joint, and its two derivatives (the toolbox gets the same
    functions exactly, robodyn samples of them at 1 ms, interpolated by cubic Hermite splines)."""
    A = np.array([0.6, 0.4, 0.5, 0.8, 0.7, 0.9])
    w = np.array([2.0, 2.5, 3.0, 3.5, 4.0, 4.5])
    t = np.asarray(t, float)[..., None]
    return RTB_Q0 + A * np.sin(w * t), A * w * np.cos(w * t), -A * w**2 * np.sin(w * t)


def rtb_part(args: argparse.Namespace) -> None:
    try:
        rtb, p, robot = rtb_puma()
    except ImportError:
        print("roboticstoolbox-python is not installed (pip install -e '.[test]'): its comparison is skipped")
        return
    dyn = rd.dynamics(robot, threads=1)
    rng = np.random.default_rng(3)
    acc = max(np.max(np.abs(dyn.forward_dynamics(q, qd, u) - p.accel(q, qd, u)))
              for q, qd, u in (rng.uniform(-1.5, 1.5, (3, 6)) * [[1], [1], [10]] for _ in range(3)))
    span = 10.0
    t_ref = np.arange(int(round(span / 1e-3)) + 2) * 1e-3
    ref_q, ref_qd, ref_qdd = _sine_reference(t_ref)
    ct_kp, ct_kd = np.full(6, 100.0), np.full(6, 20.0)

    def pd_law(r, t, q, qd):
        return RTB_KP * (RTB_QREF - q) - RTB_KD * qd + r.gravload(q)

    def ct_law(r, t, q, qd):  # the toolbox's full rne at the commanded acceleration
        qr, qdr, qddr = _sine_reference(t)
        return r.rne(q, qd, qddr + ct_kd * (qdr - qd) + ct_kp * (qr - q))

    cases = (
        ("PD + gravity to a set-point (the arm settles within ~1 s)", pd_law,
         rd.controllers.PDGravity(RTB_KP, RTB_KD, q_ref=RTB_QREF)),
        ("computed torque along q0 + A sin(ωt), ω = 2 … 4.5 rad/s (the arm keeps moving)", ct_law,
         rd.controllers.ComputedTorque(ct_kp, ct_kd, reference=(t_ref, ref_q, ref_qd, ref_qdd))),
    )
    header(args, f", roboticstoolbox {getattr(rtb, '__version__', '?')}")
    print(f"PUMA 560 (toolbox data with drives, Coulomb off), no saturation; robodyn's model against p.accel: "
          f"{acc:.1e} rad/s²")
    summary = []
    for title, law, ctrl in cases:
        out: dict[str, object] = {}

        def rd_run(ctrl=ctrl, out=out):
            out["rd"] = rd.simulate(dyn, RTB_Q0, np.zeros(6), span, controller=ctrl, saturate=False, threads=1,
                                    progress=False)

        rd_med = interleaved_medians([rd_run], args.repeats)[0]
        rd_res = out["rd"]
        ref = rd.simulate(dyn, RTB_Q0, np.zeros(6), span, dt=1.25e-4, controller=ctrl, saturate=False, progress=False)

        def err_at(t: float, q: np.ndarray, ref=ref) -> float:
            return float(np.max(np.abs(q - ref.q[int(round(t / 1.25e-4))])))

        rows = [("robodyn rd.simulate, RK4 at 1 kHz (compiled)", span, rd_med, f"{len(rd_res.t) - 1} steps",
                 rd_res.stats.nfev[0], err_at(span, rd_res.q[-1]))]
        ratios = {}
        for label, opts, rspan in (("default rtol 1e-3, atol 1e-6", {}, min(span, args.rtb_span)),
                                   ("rtol 1e-8, atol 1e-10", {"rtol": 1e-8, "atol": 1e-10},
                                    min(span, args.rtb_tight_span))):
            calls = [0]

            def counted(r, t, q, qd, law=law, calls=calls):
                calls[0] += 1
                return law(r, t, q, qd)

            times = []
            for _ in range(max(1, args.rtb_repeats)):
                calls[0] = 0
                t0 = time.perf_counter()
                tg = p.fdyn(rspan, RTB_Q0, counted, solver_args=opts)
                times.append(time.perf_counter() - t0)
            wall = statistics.median(times)
            rows.append((f"Robotics Toolbox fdyn (RK45, {label})", rspan, wall, f"{len(tg.t) - 1} steps", calls[0],
                         err_at(rspan, tg.q[-1])))
            ratios[label] = (wall / rspan) / (rd_med / span)
        box: dict[str, object] = {}

        def rk45(ctrl=ctrl, box=box):
            box["r"] = rd.simulate(dyn, RTB_Q0, np.zeros(6), span, method="rk45", controller=ctrl, saturate=False,
                                   progress=False, rtol=1e-3, atol=1e-6)

        t_rk45 = interleaved_medians([rk45], max(1, args.repeats // 2))[0]
        r = box["r"]
        rows.append(("robodyn rd.simulate rk45 (SciPy's RK45 on the compiled rhs, rtol 1e-3, atol 1e-6)", span,
                     t_rk45, "adaptive", r.stats.nfev[0], err_at(span, r.q[-1])))
        print(f"\n{title}\n")
        print("| run | simulated span | wall time | per simulated second | steps | rhs evaluations | "
              "max |q − reference| at the span's end |")
        print("|---|---|---|---|---|---|---|")
        for label, sp, wall, steps, nfev, err in rows:
            print(f"| {label} | {sp:g} s | {wall * 1e3:.1f} ms | {wall / sp * 1e3:.2f} ms | {steps} | {nfev} | "
                  f"{err:.1e} rad |")
        per_eval_rd = rd_med / rows[0][4]
        per_eval_rtb = rows[1][2] / rows[1][4]
        print(f"\nper right-hand-side evaluation (model + controller; wall time / evaluations): robodyn "
              f"{per_eval_rd * 1e6:.2f} µs (RK4, whole call), toolbox {per_eval_rtb * 1e6:.0f} µs (fdyn, default "
              f"tolerances): {per_eval_rtb / per_eval_rd:.0f}×")
        print("ratio toolbox fdyn / rd.simulate per simulated second: " + ", ".join(
            f"{v:.3g}× ({k})" for k, v in ratios.items()))
        summary.append((title, ratios))
    print("\n(the reference of the error column: robodyn's RK4 at 0.125 ms)")
    for title, ratios in summary:
        got = ratios["default rtol 1e-3, atol 1e-6"]
        print(f"target ≥ 1e4× ({title.split(' (')[0]}, fdyn at its default tolerances): {got:.3g}× — "
              f"{'met' if got >= 1e4 else 'NOT met'}")


def loop_part(args: argparse.Namespace) -> None:
    """The Panda's RK4 loop (``rd_rollout_rk4``) alone, in a C harness (``rk4_loop.c``): the CPU
    time of the calling thread, and the command for callgrind's instruction count."""
    import shutil
    import subprocess
    import sysconfig
    import tempfile

    from robodyn.kernels import rollout as _rollout
    from robodyn.kernels import simd as _simd

    dyn = rd.dynamics(rd.Robot.from_urdf(erd(URDF), tip="panda_link8"), threads=1)
    ctrl = rd.controllers.PDGravity(KP, KD, q_ref=Q_REF)
    case: dict[str, object] = {}
    orig = _rollout.StepKernels.rollout

    def spy(self, method, X, TAU, W, P, done, k_start, k_stop, **kw):  # the loop's arguments
        case.update(W=W.ravel().copy(), P=P.copy(), lib=self._rhs_libs[0]._name, n=k_stop,
                    x0=np.concatenate([X[0][0, 0], X[1][0, 0]]))
        return orig(self, method, X, TAU, W, P, done, k_start, k_stop, **kw)

    _rollout.StepKernels.rollout = spy
    try:
        rd.simulate(dyn, Q0, np.zeros(7), 10.0, controller=ctrl, threads=1, progress=False)
    finally:
        _rollout.StepKernels.rollout = orig
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        print("no C compiler: the loop harness is skipped")
        return
    folder = Path(tempfile.mkdtemp(prefix="rd_rk4_loop_"))
    case_file = folder / "case.txt"
    W, P = case["W"], case["P"]
    case_file.write_text(" ".join([str(case["n"]), str(len(W)), *map(repr, map(float, W)), str(len(P)),
                                   *map(repr, map(float, P)), *map(repr, map(float, case["x0"]))]) + "\n")
    libdir, ver = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDVERSION")
    exe = folder / "rk4_loop"
    subprocess.run([cc, "-O2", "-o", str(exe), str(Path(__file__).with_name("rk4_loop.c")), "-ldl",
                    "-Wl,--no-as-needed", f"-L{libdir}", f"-lpython{ver}", f"-Wl,-rpath,{libdir}"], check=True)
    libs = [str(case["lib"]), *args.loop_libs]
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"# the Panda's RK4 loop alone (10 s, 1 kHz, PD + gravity), CPU level {_simd.cpu_level()}, "
          f"{time.strftime('%Y-%m-%d %H:%M')}, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"CPU time of the thread over {args.repeats * 3} interleaved repeats")
    print(subprocess.run([str(exe), str(case_file), str(args.repeats * 3), *libs], check=True, capture_output=True,
                         text=True).stdout, end="")
    print(f"instruction count (valgrind has no AVX-512: run this with ROBODYN_CPU_LEVEL=x86-64-v3):\n"
          f"  valgrind --tool=callgrind {exe} {case_file} 1 {libs[0]}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--only", choices=("all", "mujoco", "rtb", "loop"), default="all",
                    help="loop: the Panda's compiled RK4 loop alone in a C harness (not part of 'all')")
    ap.add_argument("--loop-libs", nargs="*", default=[],
                    help="with --only loop: more rhs libraries to time beside this one (e.g. another checkout's)")
    ap.add_argument("--rtb-span", type=float, default=10.0, help="span of the toolbox's fdyn at its default tolerances, s")
    ap.add_argument("--rtb-tight-span", type=float, default=10.0, help="span of fdyn at rtol 1e-8, s")
    ap.add_argument("--rtb-repeats", type=int, default=1)
    args = ap.parse_args(argv)
    if args.only in ("all", "mujoco"):
        mujoco_part(args)
        print()
    if args.only in ("all", "rtb"):
        rtb_part(args)
    if args.only == "loop":
        loop_part(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
