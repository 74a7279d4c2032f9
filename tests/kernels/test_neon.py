"""The aarch64 NEON kernels, compiled and run: cross-compiled, under user-mode emulation.

This machine is x86-64, so the ``"neon"`` CPU level (2 lanes of float64) cannot run natively.
For each kernel the C that :func:`robodyn.kernels.build.c_source` generates at the ``"neon"``
and ``"baseline"`` levels (without ``RD_WITH_PYTHON``: no Python.h on the target) is appended
with a small C driver (``neon_driver.c``: inputs from a file, the library's plain C entries
``rd_batch`` and ``rd_single``, outputs to a file), compiled with the flags robodyn uses for
that level by ``aarch64-linux-gnu-gcc`` and run under ``qemu-aarch64``. The same source and
driver built natively at this host's level give the x86 results. Compared, per entry, to 1e-13
relative (the documented bound between paths and CPU levels, from fused multiply-adds): batch
sizes 1-17 (every remainder after whole blocks of 2), strided inputs from a misaligned base into
misaligned outputs, a broadcast input, and single calls (the scalar path); the x86 results are
anchored to CasADi's evaluator. Also: two-thread batches (the same bits), a non-finite sample
inside a block, the staged RK4 loop of robodyn.kernels.rollout, Clang for aarch64 when one is
installed; the vector sin/cos against the target's libm over ±1e4 rad and against the exact
values (mpmath; at the host's vector level too); the level detection and the refusal of other
levels' libraries on a simulated aarch64 host.

Needs Debian's ``gcc-aarch64-linux-gnu``, ``libc6-dev-arm64-cross`` and ``qemu-user``
(``.ci/run`` installs them when it can); skips with the reason when one is missing.
"""

from __future__ import annotations

import math
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.kernels import build, simd
from tests.kernels.test_simd import sin_cos_arguments

RTOL = 1e-13
DRIVER = (Path(__file__).parent / "neon_driver.c").read_text()
CROSS = "aarch64-linux-gnu-gcc"
SYSROOT = Path("/usr/aarch64-linux-gnu")


def _missing() -> str | None:
    """Why the aarch64 toolchain cannot be used here (``None``: it can)."""
    if shutil.which(CROSS) is None:
        return f"no {CROSS} (Debian: apt-get install gcc-aarch64-linux-gnu libc6-dev-arm64-cross)"
    if not (SYSROOT / "include" / "stdio.h").exists():
        return f"no aarch64 C library headers in {SYSROOT} (Debian: apt-get install libc6-dev-arm64-cross)"
    if shutil.which("qemu-aarch64") is None:
        return "no qemu-aarch64 (Debian: apt-get install qemu-user)"
    if build.compiler() is None:
        return "no native C compiler for the x86 reference"
    return None


#: the tests that compile and run aarch64 programs (the level detection test needs none of it)
needs_toolchain = pytest.mark.skipif(_missing() is not None, reason=str(_missing()))


def _flags(size: int, level: str) -> list[str]:
    """robodyn's compiler flags for ``level`` and a source of ``size`` characters, for a program
    (no ``-shared``) without the Python entries."""
    return [f for f in build._flags(size, level)
            if f != "-shared" and f != "-DRD_WITH_PYTHON" and not f.startswith("-I")]


class Program:
    """One kernel's generated C at one CPU level with the driver, built for aarch64 or the host."""

    def __init__(self, fn: ca.Function, level: str, folder: Path, *, target: str, extra_driver: str = "",
                 cc: list[str] | None = None) -> None:
        self.fn, self.level, self.target = fn, level, target
        self.sizes_in = [fn.nnz_in(k) for k in range(fn.n_in())]
        self.sizes_out = [fn.nnz_out(k) for k in range(fn.n_out())]
        (code, driver), vector = build._source_parts(fn, extra_driver, level)
        self.folder = folder / f"{fn.name()}-{level}-{target}"
        self.folder.mkdir()
        (self.folder / "main.c").write_text(("#define RD_T_RK4 1\n" if extra_driver else "") + code + vector + driver + DRIVER)
        # the shared driver, without Python (its level mark renamed: the program holds the kernel's)
        (self.folder / "shim.c").write_text(build.shim_source().replace("rd_cpu_level", "rd_shim_cpu_level"))
        if cc is None:
            cc = [CROSS] if target == "aarch64" else shlex.split(build.compiler()[0])
        flags = _flags(len(code) + len(driver), level)
        proc = subprocess.run([*cc, *flags, "-o", "main", "main.c", "shim.c", "-lm"], cwd=self.folder,
                              capture_output=True, text=True, timeout=600, check=False)
        assert proc.returncode == 0, f"{fn.name()} at {level} for {target} ({cc[0]}): {proc.stderr[:3000]}"
        self.exe = self.folder / "main"

    def run(self, mode: str, inputs: list[np.ndarray], *args: int) -> np.ndarray:
        """The driver's output (doubles) for ``inputs`` (one (n, size) array per kernel input)
        and the further arguments ``args`` (threads, steps)."""
        n = inputs[0].shape[0]
        with open(self.folder / "in.bin", "wb") as fh:
            fh.write(np.int64(n).tobytes())
            for x, size in zip(inputs, self.sizes_in):
                fh.write(np.ascontiguousarray(x, dtype=np.float64).reshape(n, size).tobytes())
        cmd = [str(self.exe), mode, "in.bin", "out.bin", *map(str, args)]
        if self.target == "aarch64":
            cmd = ["qemu-aarch64", "-L", str(SYSROOT), *cmd]
        proc = subprocess.run(cmd, cwd=self.folder, capture_output=True, text=True, timeout=600, check=False)
        assert proc.returncode == 0, f"{self.fn.name()} at {self.level} on {self.target}: {proc.returncode} {proc.stderr}"
        out = np.fromfile(self.folder / "out.bin", dtype=np.float64)
        assert out[:2].tolist() == [self.fn.n_in(), self.fn.n_out()]
        self.lanes = int(out[2])
        return out[3:]

    def cases(self, inputs: list[np.ndarray]) -> dict[str, list[np.ndarray]]:
        """The driver's ``cases``, each the list of outputs (arrays (m, size)), statuses checked."""
        raw = self.run("cases", inputs)
        n = inputs[0].shape[0]
        pos = 0
        got: dict[str, list[np.ndarray]] = {}

        def take(m: int, what: str) -> list[np.ndarray]:
            nonlocal pos
            status, bad = raw[pos:pos + 2]
            assert status == 0 and bad == -1, f"{self.fn.name()} at {self.level} on {self.target}, {what}: status {status}"
            pos += 2
            outs = []
            for size in self.sizes_out:
                outs.append(raw[pos:pos + m * size].reshape(m, size))
                pos += m * size
            return outs

        for m in range(1, n + 1):
            got[f"batch of {m}"] = take(m, f"batch of {m}")
        got["strided misaligned"] = take(n, "strided misaligned")
        got["broadcast input 0"] = take(n, "broadcast input 0")
        singles = [take(1, f"single call {i}") for i in range(n)]
        got["single calls"] = [np.concatenate([s[k] for s in singles]) for k in range(len(self.sizes_out))]
        assert pos == raw.size
        return got


def _close(got: list[np.ndarray], want: list[np.ndarray], what: str) -> None:
    for k, (g, w) in enumerate(zip(got, want)):
        np.testing.assert_allclose(g, w, rtol=RTOL, atol=RTOL * max(1.0, np.abs(w).max()), err_msg=f"{what}, output {k}")


def _casadi(fn: ca.Function, inputs: list[np.ndarray]) -> list[np.ndarray]:
    """CasADi's evaluator, sample by sample (the reference the x86 results are anchored to)."""
    n = inputs[0].shape[0]
    rows = [[np.asarray(v).ravel(order="F") for v in fn.call([x[i] for x in inputs])] for i in range(n)]
    return [np.stack([r[k] for r in rows]) for k in range(fn.n_out())]


def _vector_ops(exe: Path) -> int:
    """Number of 2-lane float64 NEON arithmetic instructions in an aarch64 program."""
    objdump = shutil.which("aarch64-linux-gnu-objdump")
    assert objdump is not None  # binutils-aarch64-linux-gnu comes with the cross compiler
    text = subprocess.run([objdump, "-d", str(exe)], capture_output=True, text=True, check=True).stdout
    return len(re.findall(r"\bf(?:add|sub|mul|div|mla|mls|neg|abs)\s+v\d+\.2d", text))


def check_kernel(fn: ca.Function, folder: Path, rng, *, baseline: bool = True, n: int = 17,
                 cc: list[str] | None = None) -> dict[str, int]:
    """Build ``fn`` at neon (and baseline) for aarch64 and at this host's level natively; run
    every case of the driver and compare; returns the lanes of each build."""
    inputs = [rng.uniform(-2.0, 2.0, (n, fn.nnz_in(k))) for k in range(fn.n_in())]
    host = Program(fn, simd.cpu_level(), folder, target="x86")
    ref = host.cases(inputs)
    # the x86 results are the kernel's: CasADi's evaluator (no FMA) sample by sample
    vm = _casadi(fn, inputs)
    _close(ref["single calls"], vm, f"{fn.name()}: x86 single calls against CasADi's evaluator")
    _close(ref[f"batch of {n}"], vm, f"{fn.name()}: x86 batch against CasADi's evaluator")
    assert max(np.ptp(v) for v in vm) > 0  # not a constant
    lanes = {"x86": host.lanes}
    for level in ("neon", "baseline") if baseline else ("neon",):
        arm = Program(fn, level, folder, target="aarch64", cc=cc)
        got = arm.cases(inputs)
        lanes[level] = arm.lanes
        assert arm.lanes == simd.LANES[level], f"{fn.name()} at {level}: {arm.lanes} lanes"
        # the mark an aarch64 host's build.check_library looks for in the library's bytes
        assert (build._LEVEL_MARK + level + "\0").encode() in arm.exe.read_bytes()
        if level == "neon":
            assert _vector_ops(arm.exe) > 0, f"{fn.name()}: no NEON float64 vector arithmetic in the program"
        for case, outs in got.items():
            _close(outs, ref[case], f"{fn.name()} at {level} on aarch64 against x86, {case}")
            if case != "broadcast input 0":  # the same samples: every path against the target's scalar path
                m = outs[0].shape[0]
                _close(outs, [s[:m] for s in got["single calls"]], f"{fn.name()} at {level} on aarch64, {case} against its single calls")
        b = got["broadcast input 0"]
        bref = _casadi(fn, [np.repeat(inputs[0][n // 2][None], n, axis=0), *inputs[1:]])
        _close(b, bref, f"{fn.name()} at {level} on aarch64, broadcast input against CasADi's evaluator")
    return lanes


def _clang(folder: Path) -> tuple[list[str] | None, str]:
    """Clang targeting aarch64 with the cross compiler's C library (the compiler of Apple's
    aarch64 machines: the vector code has a Clang branch, ``__builtin_shufflevector``), or
    ``None`` and why not."""
    found = shutil.which("clang") or next(
        (str(p) for p in sorted(Path("/usr/bin").glob("clang-[0-9]*"), reverse=True) if re.fullmatch(r"clang-\d+", p.name)),
        None)
    if found is None:
        return None, "no clang (Debian: apt-get install clang)"
    cmd = [found, "--target=aarch64-linux-gnu"]
    (folder / "probe.c").write_text("#include <math.h>\nint main(void) { return (int)sin(0.0); }\n")
    proc = subprocess.run([*cmd, "-o", "probe", "probe.c", "-lm"], cwd=folder, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        return None, f"{found} cannot build for aarch64 here: {proc.stderr.strip()[:300]}"
    return cmd, ""


# ---------------------------------------------------------------------------- kernels
def _planar_2r():
    return rd.dynamics(rd.models.planar_2r(), backend="casadi")


@needs_toolchain
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_neon_kernels_of_planar_2r_equal_the_x86_results(compiler, tmp_path, rng):
    cc = None
    if compiler == "clang":
        cc, why = _clang(tmp_path)
        if cc is None:
            pytest.skip(why)
    dyn = _planar_2r()
    for name in ("forward_dynamics", "inverse_dynamics_derivatives"):
        lanes = check_kernel(dyn.function(name), tmp_path, rng, baseline=False, cc=cc)
        assert lanes["neon"] == 2


@needs_toolchain
@pytest.mark.slow
def test_neon_and_baseline_kernels_of_planar_2r_and_the_panda_equal_the_x86_results(tmp_path, rng):
    from tests._peers import erd

    names = ("inverse_dynamics", "mass_matrix", "forward_dynamics", "inverse_dynamics_derivatives")
    panda = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
    friction = rd.models.planar_2r().with_friction(viscous=0.1, coulomb=[[0.2, 0.3], [0.1, 0.2]], static=0.5)
    for tag, dyn, which in (("planar_2r", _planar_2r(), names), ("panda", rd.dynamics(panda, backend="casadi"), names),
                            ("friction", rd.dynamics(friction, backend="casadi"),
                             ("inverse_dynamics", "forward_dynamics_derivatives"))):
        (tmp_path / tag).mkdir()
        for name in which:
            lanes = check_kernel(dyn.function(name), tmp_path / tag, rng)
            assert lanes["neon"] == 2 and lanes["baseline"] == 1


@needs_toolchain
def test_neon_batches_name_a_non_finite_sample_and_give_the_same_bits_on_two_threads(tmp_path, rng):
    prog = Program(_planar_2r().function("inverse_dynamics"), "neon", tmp_path, target="aarch64")
    n = 1201  # chunks of 256 samples for two threads (persistent workers), a remainder after blocks of 2
    X = [rng.uniform(-2.0, 2.0, (n, 2)) for _ in range(3)]
    one = prog.run("batch", X, 1)
    assert one[:2].tolist() == [0, -1] and prog.lanes == 2
    np.testing.assert_array_equal(prog.run("batch", X, 2), one)
    _close([one[2:].reshape(n, 2)], _casadi(prog.fn, X), "neon inverse dynamics, a batch of 1201")
    X[1][5] = 1e200  # q̇ overflows τ to inf (finite inputs): status RD_NONFINITE (2), sample 5
    X[1][2] = np.nan  # a non-finite input propagates silently (sample 2 of another block)
    for threads in (1, 2):
        assert prog.run("batch", X, threads)[:2].tolist() == [2, 5]
    X[1][5] = 0.0
    got = prog.run("batch", X, 2)
    assert got[:2].tolist() == [0, -1]
    tau = got[2:].reshape(n, 2)
    assert np.isnan(tau[2]).all() and np.isfinite(np.delete(tau, 2, axis=0)).all()


def _rk4(program: Program, x0, W, P, steps: int, threads: int):
    B, nx = x0.shape
    raw = program.run("rk4", [x0, W, np.tile(P, (B, 1))], threads, steps)
    nu = program.sizes_out[1]
    X = raw[:B * (steps + 1) * nx].reshape(B, steps + 1, nx)
    TAU = raw[X.size:X.size + B * (steps + 1) * nu].reshape(B, steps + 1, nu)
    return X, TAU, raw[X.size + TAU.size:].astype(np.int64)


@needs_toolchain
def test_neon_rk4_rollout_blocks_of_runs_equal_the_x86_loop(tmp_path, rng):
    """The staged RK4 loop (robodyn.kernels.rollout) over the closed-loop right-hand side: runs
    in blocks of 2 through the NEON block, one stopping at once, on 1 and 2 threads."""
    from robodyn.graphs.integrators import rhs_function
    from robodyn.kernels.rollout import STAGED_RK4_DRIVER, StepKernels

    arm = rd.models.planar_2r().with_friction(viscous=0.1, coulomb=0.2, static=0.3)
    sk = StepKernels(rd.dynamics(arm, backend="casadi"), "pd_gravity")
    fname = "rd_rhs_pd_gravity"  # as StepKernels.rhs builds it
    fn = rhs_function(sk.sm, "pd_gravity", fname)
    extra = STAGED_RK4_DRIVER.replace("FN_work", f"{fname}_work")
    B, N = 7, 200  # three blocks of 2 runs and a remainder run
    x0 = rng.uniform(-1, 1, (B, sk.n_x))
    W = rng.uniform(-1, 1, (B, sk.n_w1))  # a set-point per run, held
    P = np.concatenate([[1e-3], -50 * np.ones(sk.n_u), 50 * np.ones(sk.n_u), 40 * np.ones(2), 4 * np.ones(2)])
    assert P.size == sk.n_p
    x0[3, 2:] = [1e200, -1e200]  # run 3 overflows at once (stops at step 0); its block goes on
    host = Program(fn, simd.cpu_level(), tmp_path, target="x86", extra_driver=extra)
    X, TAU, done = _rk4(host, x0, W, P, N, 1)
    assert done[3] == 0 and (np.delete(done, 3) == -1).all()
    assert np.ptp(np.delete(X, 3, axis=0)[:, :, :2], axis=1).min() > 1e-3  # every live run moves
    arm_prog = Program(fn, "neon", tmp_path, target="aarch64", extra_driver=extra)
    Xa, TAUa, done_a = _rk4(arm_prog, x0, W, P, N, 1)
    assert arm_prog.lanes == 2
    np.testing.assert_array_equal(done_a, done)
    for r in range(B):
        stop = N + 1 if done[r] < 0 else done[r] + 2
        np.testing.assert_allclose(Xa[r, :stop], X[r, :stop], rtol=1e-12, atol=1e-12, err_msg=f"run {r}")
        np.testing.assert_allclose(TAUa[r, :stop - 1], TAU[r, :stop - 1], rtol=1e-12, atol=1e-12, err_msg=f"run {r}")
        assert (Xa[r, stop:] == 1e300).all() and (TAUa[r, stop:] == 1e300).all()  # nothing after the stop
    two = _rk4(arm_prog, x0, W, P, N, 2)
    for a, b in zip(two, (Xa, TAUa, done_a)):
        np.testing.assert_array_equal(a, b)  # threads split at whole blocks: identical


# ---------------------------------------------------------------------------- sin and cos
def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of a from b in units of the last place of b."""
    return np.abs(a - b) / np.spacing(np.abs(b))


def _sincos_function() -> ca.Function:
    x = ca.SX.sym("x")
    # sin and cos of one value (one reduction for both), and each alone (of other values)
    return ca.Function("rd_test_sincos", [x], [ca.sin(x), ca.cos(x), ca.sin(2 * x), ca.cos(3 * x)])


@pytest.fixture(scope="module")
def sincos(tmp_path_factory):
    return Program(_sincos_function(), "neon", tmp_path_factory.mktemp("neon-sincos"), target="aarch64")


def _libm(prog: Program, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sin and cos of x from the target's libm."""
    raw = prog.run("libm", [x[:, None]]).reshape(-1, 2)
    return raw[:, 0], raw[:, 1]


@needs_toolchain
def test_neon_sin_cos_are_within_one_ulp_of_the_aarch64_libm_over_1e4_rad(sincos, rng):
    x = sin_cos_arguments(rng)
    raw = sincos.run("batch", [x[:, None]])
    assert sincos.lanes == 2 and raw[:2].tolist() == [0, -1]
    s, c, s2, c3 = raw[2:].reshape(4, -1)  # outputs one after the other, each (n, 1)
    ls, lc = _libm(sincos, x)
    ls2, _ = _libm(sincos, 2 * x)
    _, lc3 = _libm(sincos, 3 * x)
    for got, want, what in ((s, ls, "sin x"), (c, lc, "cos x"), (s2, ls2, "sin 2x"), (c3, lc3, "cos 3x")):
        err = _ulps(got, want)
        assert err.max() <= 1.0, f"{what}: {err.max():.2f} ulp at x = {x[err.argmax()]!r}"
    # the target's libm is the host's (glibc's sin/cos): the reference is not a broken emulation
    host = np.array([math.sin(v) for v in x[:2000]])
    assert _ulps(ls[:2000], host).max() <= 1.0
    assert np.ptp(s) > 1.9 and np.ptp(c) > 1.9


@needs_toolchain
def test_neon_sin_cos_outside_the_fast_range_are_the_aarch64_libm(sincos):
    # pairs (blocks of 2) of finite arguments far outside the range: the fast path's reduction
    # would give finite, wrong numbers for them (not caught by the non-finite fallback)
    x = np.array([1e5 * 1.0001, -3e5, 1e6, 123456789.0, 1e17, -3e18, 1e20, 2.0**60, 1e22, -1e300,
                  np.inf, -np.inf, np.nan, 2.5, 0.5])
    raw = sincos.run("batch", [x[:, None]])
    s, c, _, _ = raw[2:].reshape(4, -1)
    ls, lc = _libm(sincos, x)
    for k, v in enumerate(x):
        if abs(v) <= simd.SIN_COS_RANGE:  # in range (2.5, 0.5: beside a NaN, the scalar code's inline sin/cos)
            assert _ulps(np.array([s[k], c[k]]), np.array([ls[k], lc[k]])).max() <= 1.0, v
        elif math.isfinite(v):
            assert s[k] == ls[k] and c[k] == lc[k], v
        else:
            assert math.isnan(s[k]) and math.isnan(c[k]), v
    # a sample whose output is not finite although its input is, would be status 2; here every
    # non-finite output comes from a non-finite input: the batch succeeds
    assert raw[:2].tolist() == [0, -1]


@pytest.mark.parametrize("where", ["neon", "host"])
def test_vector_sin_cos_are_within_one_ulp_of_the_exact_values(where, tmp_path, rng):
    """The error against sin and cos to 120 bits (mpmath), not against libm (within 0.5 ulp
    itself, so "1 ulp from libm" would allow 1.5): below 1 ulp at the NEON level (on aarch64)
    and at this host's vector level. Among the arguments, those where the reduction's dropped
    rounding errors (fixed) gave 1.3-1.44 ulp."""
    import mpmath

    if where == "neon":
        if _missing() is not None:
            pytest.skip(str(_missing()))
        prog = Program(_sincos_function(), "neon", tmp_path, target="aarch64")
    else:
        if build.compiler() is None or simd.LANES[simd.cpu_level()] == 1:
            pytest.skip("no vector level on this host")
        prog = Program(_sincos_function(), simd.cpu_level(), tmp_path, target="x86")
    x = np.concatenate([
        [380.64041056153656, 8310.030237719118, 1.0641747292470773, 4154.504286611338, -1.0687036923647035,
         -2.0885589035102052],
        rng.uniform(-1e4, 1e4, 1500), rng.uniform(-4.0, 4.0, 1000),
        (rng.integers(-6000, 6000, 300) * (np.pi / 2)) * (1 + rng.uniform(-1e-15, 1e-15, 300)),
    ])
    raw = prog.run("batch", [x[:, None]])
    assert raw[:2].tolist() == [0, -1] and prog.lanes == simd.LANES[prog.level] > 1
    s, c, _, _ = raw[2:].reshape(4, -1)
    mpmath.mp.prec = 120
    for got, f, what in ((s, mpmath.sin, "sin"), (c, mpmath.cos, "cos")):
        exact = [f(mpmath.mpf(float(v))) for v in x]
        err = np.array([float(abs(mpmath.mpf(float(g)) - e)) for g, e in zip(got, exact)])
        ulps = err / np.spacing(np.abs(np.array([float(e) for e in exact])))
        assert ulps.max() < 1.0, f"{what} at {where}: {ulps.max():.3f} ulp at x = {x[ulps.argmax()]!r}"


# ---------------------------------------------------------------------------- the level on aarch64
def _fake_library(folder: Path, level: str) -> Path:
    """A file that passes the integrity check as a library of ``level`` (never loaded here)."""
    path = folder / f"rd_test_{level}_0123.so"
    blob = b"\x7fELF" + (build._LEVEL_MARK + level + "\0").encode() + bytes(64)
    path.write_bytes(blob)
    build.record_path(path).write_bytes(build._record_bytes(path.name, blob, level))
    return path


_CPUINFO = {
    # an aarch64 Linux host (a Cortex-A72's first lines)
    "aarch64": "processor\t: 0\nBogoMIPS\t: 108.00\nFeatures\t: fp asimd evtstrm crc32 cpuid\n"
               "CPU implementer\t: 0x41\n\nprocessor\t: 1\nFeatures\t: fp asimd evtstrm crc32 cpuid\n",
    # an aarch64 CPU without Advanced SIMD (not a Linux or macOS target, but the rule holds)
    "no simd": "processor\t: 0\nFeatures\t: fp evtstrm\n",
    # an aarch64 process under qemu-user on an x86-64 host: the host's file
    "x86 host": "processor\t: 0\nvendor_id\t: GenuineIntel\nflags\t\t: fpu vme sse2 avx avx2 fma\nvmx flags\t: ept\n",
}


def test_the_neon_level_is_detected_and_checked_on_an_aarch64_host(monkeypatch, tmp_path):
    """On an aarch64 host (simulated: the machine name and /proc/cpuinfo) the levels are
    baseline and neon, NEON is detected from the Features line's "asimd" (and assumed without
    one: macOS has no /proc/cpuinfo, qemu-user shows the x86-64 host's), the override is
    checked, each level has its own library name, and a library of a level this host does not
    run (x86-64, or neon on a baseline override) is refused before it is loaded; on x86-64 a
    neon library is refused."""
    neon_lib, x86_lib = _fake_library(tmp_path, "neon"), _fake_library(tmp_path, "x86-64-v4")
    if "neon" not in simd.levels():  # an x86-64 host (this one)
        assert "which this machine does not run" in build.check_library(neon_lib)
    for name, text in _CPUINFO.items():
        (tmp_path / name).write_text(text)
    monkeypatch.setattr(simd.platform, "machine", lambda: "x86_64")
    assert simd._cpu_flags(str(tmp_path / "x86 host")) == {"fpu", "vme", "sse2", "avx", "avx2", "fma"}
    assert simd._cpu_flags(str(tmp_path / "aarch64")) == set()  # no flags line: not x86's features
    monkeypatch.delenv("ROBODYN_CPU_LEVEL", raising=False)
    read = simd._cpu_flags
    for machine, cpuinfo, want in (("aarch64", "aarch64", "neon"), ("aarch64", "no simd", "baseline"),
                                   ("aarch64", "x86 host", "neon"), ("arm64", "missing", "neon")):
        monkeypatch.setattr(simd.platform, "machine", lambda m=machine: m)
        monkeypatch.setattr(simd, "_cpu_flags", lambda p=str(tmp_path / cpuinfo): read(p))
        assert simd._cpu_flags() == {"aarch64": {"fp", "asimd", "evtstrm", "crc32", "cpuid"}, "no simd": {"fp", "evtstrm"},
                                     "x86 host": set(), "missing": None}[cpuinfo]
        simd.detected_level.cache_clear()
        try:
            assert simd.levels() == ("baseline", "neon")
            assert simd.detected_level() == want and simd.cpu_level() == want
            assert build.check_library(x86_lib) == (
                f"it was built for the CPU level 'x86-64-v4', which this machine does not run (its level: {want!r})")
            if want == "neon":
                assert build.check_library(neon_lib) is None
                name_neon = build.library_name("rd_gravity", "f" * 64)
                monkeypatch.setenv("ROBODYN_CPU_LEVEL", "baseline")
                assert simd.cpu_level() == "baseline"
                assert build.library_name("rd_gravity", "f" * 64) != name_neon
                assert "which this machine does not run (its level: 'baseline')" in build.check_library(neon_lib)
                monkeypatch.setenv("ROBODYN_CPU_LEVEL", "x86-64-v3")
                with pytest.raises(rd.ArgumentError, match=r"one of baseline, neon on this aarch64 machine"):
                    simd.cpu_level()
            else:
                assert "which this machine does not run" in build.check_library(neon_lib)
                monkeypatch.setenv("ROBODYN_CPU_LEVEL", "neon")
                with pytest.raises(rd.ArgumentError, match=r"above what this CPU and compiler support \('baseline'\)"):
                    simd.cpu_level()
            monkeypatch.delenv("ROBODYN_CPU_LEVEL")
        finally:
            simd.detected_level.cache_clear()
    assert simd.LANES["neon"] == 2 and simd.level_flags("neon") == ()
