"""SIMD across samples: CPU levels, and C code for a block of samples from an SX instruction list.

Two parts:

* **CPU levels.** The instruction-set level a kernel library is compiled for: ``"baseline"``
  (the compiler's default target, scalar code only), ``"x86-64-v3"`` (AVX2 + FMA, 4 lanes of
  float64), ``"x86-64-v4"`` (AVX-512, 8 lanes) and on aarch64 ``"neon"`` (2 lanes).
  :func:`cpu_level` is the highest level both this CPU and the compiler support, or the level
  ``$ROBODYN_CPU_LEVEL`` asks for (never above what the CPU runs). The level is part of the
  kernel cache key and of each library's integrity record, and it is checked before a library
  is loaded (:func:`robodyn.kernels.build.check_library`).

* **The block function.** :func:`block_source` turns a ``casadi.Function`` of SX type into C
  straight-line code that evaluates one block of ``lanes`` samples at once with GCC/Clang
  vector types (``__attribute__((vector_size))``): one vector instruction per SX instruction,
  the same operations in the same order as CasADi's scalar code. ``sin`` and ``cos`` are
  vectorised (fdlibm's kernels after a Cody–Waite reduction by π/2 in three parts: below
  1 ulp of the exact value for ``|x| ≤ 1e5`` rad, 0.73 ulp the largest error measured, so
  within 1 ulp of libm; beyond, or for inf/NaN, the lanes call libm — correct,
  slower); other transcendental operations call libm lane by lane (the same functions as the
  scalar code). An operation the generator does not know gives no block function: the kernel
  then runs on the scalar path only (correct, never a wrong number).

* **The scalar code.** :func:`scalar_source`: the same statements on ``double`` (single calls,
  a batch's remainder, the simulation loops), with ``sin``/``cos`` the same fdlibm kernels on
  one double and ``fmin``/``fmax`` inline — no library call in the straight-line code — and,
  at levels with 32 floating-point registers, in an order scheduled by latency.
"""

from __future__ import annotations

import heapq
import os
import platform
import shlex
import subprocess
from functools import lru_cache

import casadi as ca

from robodyn.errors import ArgumentError

__all__ = [
    "LEVELS", "LANES", "levels", "cpu_level", "detected_level", "level_flags", "level_rank", "block_source", "VECTOR_MATH",
    "SIN_COS_RANGE", "CHUNK", "SCALAR_MATH", "scalar_source", "schedule_window",
]

#: CPU levels, lowest first, per machine family
LEVELS: dict[str, tuple[str, ...]] = {
    "x86_64": ("baseline", "x86-64-v3", "x86-64-v4"),
    "aarch64": ("baseline", "neon"),
}
#: float64 lanes of a block at each level (1: no block function, scalar code only)
LANES = {"baseline": 1, "x86-64-v3": 4, "x86-64-v4": 8, "neon": 2}
_FLAGS = {
    "baseline": (),
    "x86-64-v3": ("-march=x86-64-v3",),
    "x86-64-v4": ("-march=x86-64-v4", "-mprefer-vector-width=512"),
    "neon": (),  # NEON is part of the aarch64 baseline: the vector types need no flag
}
#: CPU feature flags (``/proc/cpuinfo``) each x86-64 level needs (psABI levels; v2 features
#: are implied by v3's on every CPU that has them)
_X86_FEATURES = {
    "x86-64-v3": {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe", "xsave", "sse4_2", "popcnt"},
    "x86-64-v4": {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"},
}
#: |x| up to which the vector sin/cos take the fast path (beyond: libm per lane)
SIN_COS_RANGE = 1e5


def _family() -> str:
    m = platform.machine().lower()
    return {"amd64": "x86_64", "x64": "x86_64", "arm64": "aarch64"}.get(m, m)


def levels() -> tuple[str, ...]:
    """The levels of this machine's family, lowest first (``("baseline",)`` for other families)."""
    return LEVELS.get(_family(), ("baseline",))


def level_rank(level: str) -> int:
    """Position of ``level`` among this machine's levels (``-1`` for a level of another family)."""
    lv = levels()
    return lv.index(level) if level in lv else -1


def _cpu_flags(path: str = "/proc/cpuinfo") -> set[str] | None:
    """The CPU's features from ``path``: its first ``flags`` line on x86-64, its first
    ``Features`` line on aarch64 (only the line of this machine's family: under user-mode
    emulation, an aarch64 process on an x86-64 host reads the host's /proc/cpuinfo); an empty
    set when there is none, ``None`` when the file cannot be read."""
    key = "Features" if _family() == "aarch64" else "flags"
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith(key) and ":" in line:
                    return set(line.split(":", 1)[1].split())
    except OSError:
        return None
    return set()


def _compiler_accepts(flags: tuple[str, ...]) -> bool:
    from robodyn.kernels.build import compiler  # same layer; build imports this module at its top

    cc = compiler()
    if cc is None:
        return False
    if not flags:
        return True
    try:
        proc = subprocess.run([*shlex.split(cc[0]), *flags, "-E", "-x", "c", "-o", os.devnull, os.devnull],
                              capture_output=True, timeout=60, check=False)
    except (OSError, subprocess.SubprocessError):
        return False
    return proc.returncode == 0


@lru_cache(maxsize=None)
def detected_level() -> str:
    """The highest level this CPU runs and the compiler can target (``"baseline"`` when unknown)."""
    family = _family()
    if family == "x86_64":
        flags = _cpu_flags() or set()
        best = "baseline"
        for level in ("x86-64-v3", "x86-64-v4"):
            if not (_X86_FEATURES["x86-64-v3"] | _X86_FEATURES.get(level, set())) <= flags:
                break
            if not _compiler_accepts(_FLAGS[level]):
                break
            best = level
        return best
    if family == "aarch64":
        flags = _cpu_flags()
        # NEON (asimd) is mandatory on aarch64 Linux and macOS; /proc/cpuinfo lists it as "asimd":
        # baseline only when a Features line is there without it
        return "neon" if not flags or "asimd" in flags else "baseline"
    return "baseline"


def cpu_level() -> str:
    """The level kernels are built for and loaded at: ``$ROBODYN_CPU_LEVEL`` when set, else
    :func:`detected_level`.

    Raises
    ------
    ArgumentError
        ``$ROBODYN_CPU_LEVEL`` is not a level of this machine, or is above what this CPU (and the
        compiler) support — such code would stop the process with an illegal instruction.
    """
    env = os.environ.get("ROBODYN_CPU_LEVEL")
    best = detected_level()
    if not env:
        return best
    level = env.strip().lower()
    lv = levels()
    if level not in lv:
        raise ArgumentError(
            f"$ROBODYN_CPU_LEVEL must be one of {', '.join(lv)} on this {_family()} machine, got {env!r}"
        )
    if lv.index(level) > lv.index(best):
        raise ArgumentError(
            f"$ROBODYN_CPU_LEVEL={env!r} is above what this CPU and compiler support ({best!r}): its code "
            "would not run here"
        )
    return level


def level_flags(level: str) -> tuple[str, ...]:
    """Compiler flags of ``level`` (``-march=...``)."""
    return _FLAGS[level]


# ---------------------------------------------------------------------------- vector math (C)
#: C text shared by every block function: the vector types (RD_W lanes, defined before it) and
#: the vector sin/cos. fdlibm's __kernel_sin/__kernel_cos (error < 1 ulp on [-π/4, π/4]) after
#: the reduction x = k π/2 + (y0 + y1) with π/2 in three 33-bit parts (exact products for
#: |k| < 2^20); lanes with |x| > SIN_COS_RANGE, inf or NaN are recomputed with libm.
VECTOR_MATH = r"""
#include <string.h>
typedef double rd_vd __attribute__((vector_size(RD_W * 8)));
typedef long long rd_vi __attribute__((vector_size(RD_W * 8)));
#define RD_SPLAT(c) ((rd_vd){0} + (c))
#if defined(__clang__)
#define RD_SHUF(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
#define RD_SHUF(a, b, ...) __builtin_shuffle(a, b, (rd_vi){__VA_ARGS__})
#endif

#define RD_INLINE static inline __attribute__((always_inline))

RD_INLINE rd_vd rd_vsel(rd_vi m, rd_vd a, rd_vd b) { return (rd_vd)((m & (rd_vi)a) | (~m & (rd_vi)b)); }

/* x = k pi/2 + y0 + y1 (|y0 + y1| <= pi/4 + tiny), n = k mod 4. pi/2 = pio2_1 + pio2_2 +
   pio2_3 + pio2_3t (33, 33, 33 and 53 bits): x - k pio2_1 is exact (an exact product for
   |k| < 2^20, then Sterbenz). The rounding error e = (u - r) - w of each next subtraction
   r = u - w is exact (Fast2Sum: |u| >= |w|; or else the result is small enough to be exact,
   e = 0: below 2^-13 of multiples of 2^-66 in the second step, below 2^-51 of multiples of
   2^-101 in the third; for |x| <= 1e5), and it is carried into what the next step subtracts,
   so y0 + y1 = x - k pi/2 to ~2^-100 relative. (fdlibm takes the later steps only after a
   cancellation, when they are exact; taken always, the second step's error must be carried
   into the third: dropped, errors reached 1.44 ulp.) */
RD_INLINE void rd_vrem_pio2(rd_vd x, rd_vd* y0, rd_vd* y1, rd_vi* n) {
  const double invpio2 = 6.36619772367581382433e-01, big = 6755399441055744.0; /* 1.5 * 2^52 */
  const double pio2_1 = 1.57079632673412561417e+00, pio2_2 = 6.07710050630396597660e-11;
  const double pio2_3 = 2.02226624871116645580e-21, pio2_3t = 8.47842766036889956997e-32;
  rd_vd t = x * invpio2 + big;
  rd_vd fn = t - big;
  rd_vd r = x - fn * pio2_1, w, u;
  u = r; w = fn * pio2_2; r = u - w; w = fn * pio2_3 - ((u - r) - w);  /* the third part, less the error */
  u = r; r = u - w; w = fn * pio2_3t - ((u - r) - w);                  /* x - k pi/2 = r - w */
  *y0 = r - w;
  *y1 = (r - *y0) - w;
  *n = (rd_vi)t & 3;
}

RD_INLINE rd_vd rd_vksin(rd_vd x, rd_vd y) {
  const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
               S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
               S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  rd_vd z = x * x, v = z * x;
  rd_vd r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return x - ((z * (0.5 * y - v * r) - y) - v * S1);
}

RD_INLINE rd_vd rd_vkcos(rd_vd x, rd_vd y) {
  const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
               C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
               C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  rd_vd z = x * x;
  rd_vd r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  rd_vd hz = 0.5 * z, w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + (z * r - x * y));
}

/* sin and cos of every lane */
RD_INLINE void rd_vsincos(rd_vd x, rd_vd* s, rd_vd* c) {
  rd_vd y0, y1, ks, kc, ax;
  rd_vi n, swap, ss, cs, slow;
  int l, any = 0;
  rd_vrem_pio2(x, &y0, &y1, &n);
  ks = rd_vksin(y0, y1);
  kc = rd_vkcos(y0, y1);
  swap = (n & 1) != 0;
  ss = (n & 2) << 62;             /* sin: negative in quadrants 2, 3 */
  cs = ((n + 1) & 2) << 62;       /* cos: negative in quadrants 1, 2 */
  *s = (rd_vd)((rd_vi)rd_vsel(swap, kc, ks) ^ ss);
  *c = (rd_vd)((rd_vi)rd_vsel(swap, ks, kc) ^ cs);
  ax = (rd_vd)((rd_vi)x & 0x7fffffffffffffffLL);
  slow = ~(ax <= RD_SIN_COS_RANGE);  /* also inf and NaN (unordered: false) */
  for (l = 0; l < RD_W; ++l) any |= (int)slow[l];
  if (any)
    for (l = 0; l < RD_W; ++l)
      if (slow[l]) { (*s)[l] = sin(x[l]); (*c)[l] = cos(x[l]); }
}

RD_INLINE rd_vd rd_vsin(rd_vd x) { rd_vd s, c; rd_vsincos(x, &s, &c); return s; }
RD_INLINE rd_vd rd_vcos(rd_vd x) { rd_vd s, c; rd_vsincos(x, &s, &c); return c; }
RD_INLINE rd_vd rd_vfabs(rd_vd x) { return (rd_vd)((rd_vi)x & 0x7fffffffffffffffLL); }

"""

_OPS = {v: k for k, v in vars(ca).items() if k.startswith("OP_") and isinstance(v, int)}
# vector expressions (the same operation as CasADi's scalar code, in the same order)
_VECTOR = {
    "OP_ASSIGN": "{0}", "OP_ADD": "({0}+{1})", "OP_SUB": "({0}-{1})", "OP_MUL": "({0}*{1})", "OP_DIV": "({0}/{1})",
    "OP_NEG": "(-{0})", "OP_SQ": "({0}*{0})", "OP_TWICE": "(2.*{0})", "OP_INV": "(1./{0})", "OP_FABS": "rd_vfabs({0})",
}
# lane by lane, CasADi's own scalar expression (its helpers casadi_sign, ...: in CasADi's code or SCALAR_MATH)
_LANEWISE = {
    "OP_EXP": "exp({0})", "OP_LOG": "log({0})", "OP_POW": "pow({0},{1})", "OP_CONSTPOW": "pow({0},{1})",
    "OP_SQRT": "sqrt({0})", "OP_TAN": "tan({0})", "OP_ASIN": "asin({0})", "OP_ACOS": "acos({0})",
    "OP_ATAN": "atan({0})", "OP_LT": "({0}<{1})", "OP_LE": "({0}<={1})", "OP_EQ": "({0}=={1})",
    "OP_NE": "({0}!={1})", "OP_NOT": "(!{0})", "OP_AND": "({0}&&{1})", "OP_OR": "({0}||{1})",
    "OP_FLOOR": "floor({0})", "OP_CEIL": "ceil({0})", "OP_FMOD": "fmod({0},{1})", "OP_SIGN": "casadi_sign({0})",
    "OP_COPYSIGN": "copysign({0},{1})", "OP_IF_ELSE_ZERO": "({0}?{1}:0)", "OP_ERF": "erf({0})",
    "OP_FMIN": "casadi_fmin({0},{1})", "OP_FMAX": "casadi_fmax({0},{1})", "OP_SINH": "sinh({0})",
    "OP_COSH": "cosh({0})", "OP_TANH": "tanh({0})", "OP_ASINH": "asinh({0})", "OP_ACOSH": "acosh({0})",
    "OP_ATANH": "atanh({0})", "OP_ATAN2": "atan2({0},{1})", "OP_LOG1P": "casadi_log1p({0})",
    "OP_EXPM1": "casadi_expm1({0})", "OP_HYPOT": "casadi_hypot({0},{1})", "OP_REMAINDER": "remainder({0},{1})",
}
_BINARY = {
    "OP_ADD", "OP_SUB", "OP_MUL", "OP_DIV", "OP_POW", "OP_CONSTPOW", "OP_LT", "OP_LE", "OP_EQ", "OP_NE", "OP_AND",
    "OP_OR", "OP_FMOD", "OP_COPYSIGN", "OP_IF_ELSE_ZERO", "OP_FMIN", "OP_FMAX", "OP_ATAN2", "OP_HYPOT",
    "OP_REMAINDER",
}


def _store_outputs(out_off: list[int], lanes: int) -> list[str]:
    """C lines that write ``vout`` (one vector per output entry, lanes = samples) to the samples'
    rows: whole groups of ``lanes`` entries transposed in registers (log2(lanes) stages of
    shuffles, each swapping one bit of the entry index with one of the lane index) and stored
    as one vector per sample; the last entries lane by lane."""
    lines = []
    for k in range(len(out_off) - 1):
        size = out_off[k + 1] - out_off[k]
        j = 0
        while j + lanes <= size:
            v = [f"vout[{out_off[k] + j + r}]" for r in range(lanes)]
            h = 1
            stage = 0
            opened = 0
            while h < lanes:
                new = [""] * lanes
                for r in range(lanes):
                    if r & h:
                        continue
                    a, b = v[r], v[r + h]
                    lo = ", ".join(str(p if not p & h else lanes + p - h) for p in range(lanes))
                    hi = ", ".join(str(p + h if not p & h else lanes + p) for p in range(lanes))
                    new[r], new[r + h] = f"s{stage}_{r}", f"s{stage}_{r + h}"
                    opened += 1
                    lines.append(f"{{ rd_vd s{stage}_{r} = RD_SHUF({a}, {b}, {lo}), "
                                 f"s{stage}_{r + h} = RD_SHUF({a}, {b}, {hi});")
                v = new
                h *= 2
                stage += 1
            lines += [f"memcpy(op[{k * lanes + r}] + {j}, &{v[r]}, sizeof(rd_vd));" for r in range(lanes)]
            lines.append("}" * opened)
            j += lanes
        for jj in range(j, size):
            lines.append(" ".join(f"op[{k * lanes + r}][{jj}] = vout[{out_off[k] + jj}][{r}];" for r in range(lanes)))
    return lines


def _const(x: float) -> str:
    if x != x:
        return "NAN"
    if x in (float("inf"), float("-inf")):
        return "INFINITY" if x > 0 else "(-INFINITY)"
    return repr(float(x))


#: SX instructions per piece of a large kernel's code (see :func:`block_source`), and the size
#: above which a kernel is cut into pieces (smaller ones stay one function: a piece boundary
#: costs a little speed, and their build time is no problem)
CHUNK = 200
SPLIT_ABOVE = 4000

#: C text of the scalar code's helpers (:func:`scalar_source`): CasADi's definitions of the
#: operations C has no operator for, under the names its code generator uses
SCALAR_MATH = r"""
#include <math.h>
#include <string.h>
#ifndef casadi_real
#define casadi_real double
#endif
#ifndef casadi_int
#define casadi_int long long int
#endif
#ifndef CASADI_SYMBOL_EXPORT
#define CASADI_SYMBOL_EXPORT
#endif
static inline double casadi_sign(double x) { return x < 0 ? -1 : x > 0 ? 1 : x; }
/* fmin/fmax inline (a libm call in the middle of straight-line code makes the compiler keep
   every live value in memory across it), C99's values: a NaN operand gives the other; for
   operands +0 and -0 the second (as glibc's x86-64 fmin/fmax) */
static inline double casadi_fmin(double x, double y) { return x < y ? x : y == y ? y : x; }
static inline double casadi_fmax(double x, double y) { return x > y ? x : y == y ? y : x; }
static inline double casadi_log1p(double x) { return log1p(x); }
static inline double casadi_expm1(double x) { return expm1(x); }
static inline double casadi_hypot(double x, double y) { return hypot(x, y); }
/* sin and cos of x inline: the vector code's reduction and fdlibm kernels (VECTOR_MATH's
   rd_vsincos, operation for operation on one double: the same results up to contraction), libm beyond
   |x| <= RD_SCALAR_SIN_COS_RANGE and for inf/NaN. No call in the straight-line code (a call
   makes the compiler keep every live value in memory across it). */
static inline __attribute__((always_inline)) void rd_ssincos(double x, double* s, double* c) {
  const double invpio2 = 6.36619772367581382433e-01, big = 6755399441055744.0; /* 1.5 * 2^52 */
  const double pio2_1 = 1.57079632673412561417e+00;
  const double pio2_2 = 6.07710050630396597660e-11;
  const double pio2_3 = 2.02226624871116645580e-21, pio2_3t = 8.47842766036889956997e-32;
  const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
               S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
               S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
               C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
               C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  double t = x * invpio2 + big, fn = t - big, r = x - fn * pio2_1, w, u, y0, y1, z, v, p, ks, kc, hz, ww, a, b;
  unsigned long long n;
  memcpy(&n, &t, sizeof n);  /* k mod 4 in the low bits */
  u = r; w = fn * pio2_2; r = u - w; w = fn * pio2_3 - ((u - r) - w);  /* as rd_vrem_pio2: the error */
  u = r; r = u - w; w = fn * pio2_3t - ((u - r) - w);                  /* of each step carried */
  y0 = r - w;
  y1 = (r - y0) - w;
  z = y0 * y0; v = z * y0;
  p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  ks = y0 - ((z * (0.5 * y1 - v * p) - y1) - v * S1);
  p = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  hz = 0.5 * z; ww = 1.0 - hz;
  kc = ww + (((1.0 - ww) - hz) + (z * p - y0 * y1));
  a = n & 1 ? kc : ks;
  b = n & 1 ? ks : kc;
  *s = n & 2 ? -a : a;
  *c = (n + 1) & 2 ? -b : b;
  if (__builtin_expect(!(fabs(x) <= RD_SCALAR_SIN_COS_RANGE), 0)) { *s = sin(x); *c = cos(x); }
}
static inline __attribute__((always_inline)) double rd_ssin(double x) { double s, c; rd_ssincos(x, &s, &c); return s; }
static inline __attribute__((always_inline)) double rd_scos(double x) { double s, c; rd_ssincos(x, &s, &c); return c; }
"""
SCALAR_MATH = f"#define RD_SCALAR_SIN_COS_RANGE {SIN_COS_RANGE!r}\n" + SCALAR_MATH

_Stmt = tuple[str, tuple[int, ...], tuple[int, ...]]  # C text, work slots read, work slots written


def _statements(fn: ca.Function, lanes: int, *, window: int = 0) -> tuple[list[_Stmt], list[int]] | None:
    """The C statements of ``fn``'s instruction list for ``lanes`` samples (1: scalar ``double``
    code), each with the work slots it reads and writes, and the output offsets; ``None`` when
    an operation is unknown or an output entry is never written. ``window > 0`` (scalar code of
    one piece): the statements in :func:`_schedule`'s order."""
    n_out = fn.n_out()
    out_off = [sum(fn.nnz_out(j) for j in range(k)) for k in range(n_out + 1)]
    n_w = max(1, fn.sz_w())
    stmts: list[_Stmt] = []
    written = [set() for _ in range(n_out)]
    n_instr = fn.n_instructions()
    ids = [_OPS.get(fn.instruction_id(k), "?") for k in range(n_instr)]
    ins = [list(fn.instruction_input(k)) for k in range(n_instr)]
    outs = [list(fn.instruction_output(k)) for k in range(n_instr)]
    const = fn.instruction_constant
    if lanes == 1 and window > 0 and n_instr <= SPLIT_ABOVE:  # one piece: reorder (see _schedule)
        order, ins, outs = _schedule(ids, ins, outs, window)
        ids = [ids[k] for k in order]
        n_w = n_instr

        def const(k: int, order: list[int] = order) -> float:
            return fn.instruction_constant(order[k])
    # vector code: sin(a) and cos(a) of one work value a (not overwritten in between) share one
    # reduction, the second result kept in a temp slot (after CasADi's, n_w + i) until its
    # instruction; scalar code computes each inline (rd_ssin, rd_scos: the same arithmetic on
    # one double; the compiler shares the reduction of a pair)
    partner: dict[int, tuple[int, int]] = {}
    pending: dict[int, int] = {}  # work index -> the unpaired sin/cos on its current value
    n_temps = 0
    for k in range(n_instr if lanes > 1 else 0):
        op = ids[k]
        if op in ("OP_SIN", "OP_COS") and ins[k]:
            a = ins[k][0]
            j = pending.get(a)
            if j is not None and ids[j] != op:
                partner[j] = (k, n_w + n_temps)
                partner[k] = (j, n_w + n_temps)
                n_temps += 1
                del pending[a]
            else:
                pending[a] = k
        if op != "OP_OUTPUT":
            for o in outs[k]:
                pending.pop(o, None)  # a new value in that work slot
    for k in range(n_instr):
        op, i, o = ids[k], ins[k], outs[k]
        if op == "OP_CONST":
            c = _const(const(k))
            stmts.append((f"w{o[0]} = {f'RD_SPLAT({c})' if lanes > 1 else c};", (), (o[0],)))
        elif op == "OP_INPUT":
            kin, nz = i
            if lanes > 1:
                # lane by lane from the samples' rows (a transposition through memory would
                # stall: scalar stores are not forwarded to a vector load)
                lanes_txt = ", ".join(f"ip[{kin * lanes + l}][{nz}]" for l in range(lanes))
                stmts.append((f"w{o[0]} = (rd_vd){{{lanes_txt}}};", (), (o[0],)))
            else:
                stmts.append((f"w{o[0]} = ip[{kin}][{nz}];", (), (o[0],)))
        elif op == "OP_OUTPUT":
            kout, nz = o
            written[kout].add(nz)
            if lanes > 1:
                stmts.append((f"vout[{out_off[kout] + nz}] = w{i[0]};", (i[0],), ()))
            else:
                stmts.append((f"op[{kout}][{nz}] = w{i[0]};", (i[0],), ()))
        elif op in ("OP_SIN", "OP_COS"):
            if len(i) != 1:
                return None
            p = partner.get(k)
            if lanes == 1:
                stmts.append((f"w{o[0]} = {'rd_ssin' if op == 'OP_SIN' else 'rd_scos'}(w{i[0]});", (i[0],), (o[0],)))
            elif p is None:
                stmts.append((f"w{o[0]} = {'rd_vsin' if op == 'OP_SIN' else 'rd_vcos'}(w{i[0]});", (i[0],), (o[0],)))
            elif p[0] > k:  # the first of the pair: both now, the partner's into its temp
                s_, c_ = (o[0], p[1]) if op == "OP_SIN" else (p[1], o[0])
                stmts.append((f"rd_vsincos(w{i[0]}, &w{s_}, &w{c_});", (i[0],), (o[0], p[1])))
            else:
                stmts.append((f"w{o[0]} = w{p[1]};", (p[1],), (o[0],)))
        elif op in _VECTOR or op in _LANEWISE:
            arity = 2 if op in _BINARY else 1
            if len(i) < arity or len(o) != 1:
                return None
            args = [f"w{a}" for a in i[:arity]]
            if op in _VECTOR:
                text = _VECTOR[op] if lanes > 1 or op != "OP_FABS" else "fabs({0})"
                stmts.append((f"w{o[0]} = {text.format(*args)};", tuple(i[:arity]), (o[0],)))
            elif lanes > 1:
                lane_args = [f"{a}[l]" for a in args]
                stmts.append((f"for (l = 0; l < RD_W; ++l) w{o[0]}[l] = {_LANEWISE[op].format(*lane_args)};",
                              tuple(i[:arity]), (o[0],)))
            else:
                stmts.append((f"w{o[0]} = {_LANEWISE[op].format(*args)};", tuple(i[:arity]), (o[0],)))
        else:
            return None
    if any(len(written[k]) != fn.nnz_out(k) for k in range(n_out)):
        return None
    return stmts, out_off


#: reorder the scalar code of a kernel of one piece by the latency of what depends on each
#: instruction (:func:`_schedule`) at levels with 32 floating-point registers (x86-64-v4,
#: aarch64); with 16 (x86-64 up to v3) the longer-lived values spill and CasADi's order is kept
SCHEDULE = True
#: how far up (instructions of CasADi's order) an instruction may move. Measured on the
#: Panda's closed-loop right-hand side (x86-64-v4, the RK4 loop): unbounded 15 % slower than
#: CasADi's order (the scheduler starts every chain early and the live values outgrow the
#: registers), 700 about 4 % faster; at x86-64-v3 (16 registers) every window tried was slower
SCHEDULE_WINDOW = 700


def _registers(level: str) -> int:
    """Floating-point registers the scalar code of ``level`` has (AVX-512: 32, x86-64 below it:
    16, aarch64: 32)."""
    if level in ("x86-64-v4", "neon") or (level == "baseline" and _family() == "aarch64"):
        return 32
    return 16


def schedule_window(level: str | None = None) -> int:
    """The window of :func:`_schedule` for the scalar code of ``level`` (0: CasADi's order)."""
    level = cpu_level() if level is None else level
    return SCHEDULE_WINDOW if SCHEDULE and _registers(level) >= 32 else 0
#: cycles from an operation's operands to its result, roughly (x86-64 and aarch64 cores of
#: the last decade), for :func:`_schedule`'s priorities; other operations (libm) count 40
_LATENCY = {"OP_INPUT": 5, "OP_CONST": 0, "OP_OUTPUT": 1, "OP_ASSIGN": 0, "OP_ADD": 4, "OP_SUB": 4, "OP_MUL": 4,
            "OP_NEG": 1, "OP_SQ": 4, "OP_TWICE": 4, "OP_INV": 14, "OP_DIV": 14, "OP_FABS": 1, "OP_FMIN": 4,
            "OP_FMAX": 4, "OP_SQRT": 18, "OP_SIN": 60, "OP_COS": 60}


def _schedule(ids: list[str], ins: list[list[int]], outs: list[list[int]], window: int = SCHEDULE_WINDOW) -> tuple[list[int], list[list[int]], list[list[int]]]:
    """The instruction list in a new order, its operands renamed so each value has its own work
    slot (the slot of an instruction's result is its original index): (order of the original
    instructions, their inputs, their outputs in that order).

    CasADi lists the instructions depth first from the outputs, so the long chains of
    dependent operations (a factorization's divisions, one after the other) come together at
    the end, where the processor has nothing else to overlap them with. Here, of the
    instructions whose operands are computed, the one with the longest chain of latencies
    (:data:`_LATENCY`) to an output comes first: the critical chain starts as soon as it can
    and the independent work fills the wait — among the instructions less than ``window``
    past the first one not yet placed (CasADi's order keeps few values live; an unbounded
    reordering keeps too many). The same operations on the same operands (every value keeps
    its producer and its users): only the order of the C statements changes."""
    try:
        return _list_schedule(ids, ins, outs, window)
    except KeyError:  # pragma: no cover - a value read before it is written: keep CasADi's order
        return list(range(len(ids))), ins, outs


def _list_schedule(ids: list[str], ins: list[list[int]], outs: list[list[int]], window: int) -> tuple[list[int], list[list[int]], list[list[int]]]:
    n = len(ids)
    cur: dict[int, int] = {}
    preds: list[list[int]] = []
    new_ins: list[list[int]] = []
    new_outs: list[list[int]] = []
    for k in range(n):
        op, i = ids[k], ins[k]
        if op in ("OP_INPUT", "OP_CONST"):
            p: list[int] = []
            ni = list(i)
        else:
            arity = 1 if op in ("OP_OUTPUT", "OP_SIN", "OP_COS") else (2 if op in _BINARY else 1)
            p = [cur[a] for a in i[:arity]]
            ni = p + list(i[arity:])
        preds.append(p)
        new_ins.append(ni)
        if op == "OP_OUTPUT":
            new_outs.append(list(outs[k]))
        else:
            for o in outs[k]:
                cur[o] = k
            new_outs.append([k] * len(outs[k]))
    succs: list[list[int]] = [[] for _ in range(n)]
    for k in range(n):
        for a in set(preds[k]):
            succs[a].append(k)
    height = [0] * n
    for k in range(n - 1, -1, -1):
        height[k] = _LATENCY.get(ids[k], 40) + max((height[s] for s in succs[k]), default=0)
    waiting = [len(set(p)) for p in preds]
    done = [False] * n
    frontier = 0  # the first instruction (CasADi's order) not yet placed
    ready: list[tuple[int, int]] = []  # operands placed, within the window: (-height, index)
    later: list[int] = []  # operands placed, beyond the window: indices
    for k in range(n):
        if waiting[k] == 0:
            heapq.heappush(ready, (-height[k], k)) if k < window else heapq.heappush(later, k)
    order: list[int] = []
    while ready or later:
        if not ready:  # nothing within the window (cannot happen: the frontier's operands are placed)
            k = heapq.heappop(later)
            heapq.heappush(ready, (-height[k], k))
        _, k = heapq.heappop(ready)
        order.append(k)
        done[k] = True
        while frontier < n and done[frontier]:
            frontier += 1
        for s in succs[k]:
            waiting[s] -= 1
            if waiting[s] == 0:
                heapq.heappush(later, s)
        while later and later[0] < frontier + window:
            s = heapq.heappop(later)
            heapq.heappush(ready, (-height[s], s))
    if len(order) != n:  # pragma: no cover - an instruction list is a DAG
        return list(range(n)), ins, outs
    return order, [new_ins[k] for k in order], [new_outs[k] for k in order]


def _pieces(stmts: list[_Stmt], chunk: int | None, *, name: str, vtype: str, params: str, args: str) -> tuple[list[str], list[str], int]:
    """(C definitions of the piece functions, the calls of them in order, the size of the work
    array ``W`` the caller declares) for ``stmts`` cut into pieces of ``chunk`` statements."""
    if chunk is None:
        chunk = CHUNK if len(stmts) > SPLIT_ABOVE else max(1, len(stmts))
    if chunk < 1:
        raise ArgumentError(f"chunk must be a positive number of instructions, got {chunk}")
    pieces = [stmts[s:s + chunk] for s in range(0, len(stmts), chunk)] or [[]]
    # liveness across pieces: a slot is live at a point when its next access is a read
    live: set[int] = set()
    live_out: list[set[int]] = [set() for _ in pieces]
    live_in: list[set[int]] = [set() for _ in pieces]
    for c in range(len(pieces) - 1, -1, -1):
        wrote = {w for _, _, ws in pieces[c] for w in ws}
        live_out[c] = live & wrote
        for _, rs, ws in reversed(pieces[c]):
            live.difference_update(ws)
            live.update(rs)
        live_in[c] = live & {w for _, rs, _ in pieces[c] for w in rs}  # read here before written
    many = len(pieces) > 1
    defs: list[str] = []
    for c, piece in enumerate(pieces):
        used = sorted({w for _, rs, ws in piece for w in (*rs, *ws)})
        attr = "static __attribute__((noinline)) " if many else "static inline __attribute__((always_inline)) "
        defs.append(f"{attr}void {name}_{c}({vtype}* restrict W, {params}) {{")
        defs += [f"  {vtype} {', '.join(f'w{j}' for j in used[s:s + 16])};" for s in range(0, len(used), 16)]
        defs.append("  int l; (void)l; (void)W;")
        defs += [f"  w{j} = W[{j}];" for j in sorted(live_in[c])]
        defs += ["  " + text for text, _, _ in piece]
        defs += [f"  W[{j}] = w{j};" for j in sorted(live_out[c])]
        defs.append("}")
    crossing = set().union(*live_out)
    calls = [f"{name}_{c}(W, {args});" for c in range(len(pieces))]
    return defs, calls, (max(crossing) + 1) if crossing else 1


def block_source(fn: ca.Function, lanes: int, *, name: str = "rd_block", chunk: int | None = None) -> str | None:
    """C code of ``static int NAME(const double* const* ip, double* const* op)`` that evaluates
    ``lanes`` samples of ``fn`` at once, or ``None`` when ``fn`` cannot be vectorised (not SX,
    an unknown operation, an output entry never written).

    ``ip[k * lanes + l]`` points at input ``k`` of lane ``l``, ``op[k * lanes + l]`` at output
    ``k`` of lane ``l``. Returns 1 when every output of every lane is finite, else 0 (the
    caller then evaluates the block's samples on the scalar path, which names the failure).
    The code assumes ``VECTOR_MATH`` and ``RD_W == lanes`` before it.

    **Pieces.** The instruction list of a large kernel (more than :data:`SPLIT_ABOVE`
    instructions) is cut into pieces of ``chunk`` instructions (default :data:`CHUNK`), each a function of its own (not inlined) whose values live in registers; a
    value one piece computes and a later one reads goes through a work array in memory (``W``,
    indexed by CasADi's work slot), the outputs through ``vout``. GCC's register allocation costs
    more than linear time in the size of a function: over thousands of live vector values (the
    derivative kernels) it dominated the build, so these blocks used to be compiled unoptimised;
    in pieces, an optimised block builds in about linear time, at the cost of a store and an L1
    load per value that crosses a boundary. The same operations in the same order: the pieces
    change where values are kept, not the arithmetic (but a multiply and an add in different
    pieces are not fused: results differ from one piece's in the last bits).
    """
    if lanes < 2 or not fn.is_a("SXFunction"):
        return None
    parts = _statements(fn, lanes)
    if parts is None:
        return None
    stmts, out_off = parts
    n_total = out_off[-1]
    defs, calls, n_w = _pieces(stmts, chunk, name=name, vtype="rd_vd",
                               params="rd_vd* restrict vout, const double* const* ip", args="vout, ip")
    return "\n".join([
        f"/* {fn.name()}: {lanes} samples per call ({fn.n_instructions()} SX instructions, {len(calls)} pieces) */",
        *defs,
        # the evaluation into vout: 1 when every output of every lane is finite
        f"static __attribute__((noinline)) int {name}_eval(const double* const* ip, rd_vd* restrict vout) {{",
        f"  rd_vd W[{n_w}];",
        "  rd_vd chk = RD_SPLAT(0.0);",
        "  int l, ok = 1;",
        *("  " + c for c in calls),
        # inf - inf and NaN - NaN are NaN: chk stays 0 in a lane only when all its outputs are finite
        f"  for (l = 0; l < {n_total}; ++l) chk += vout[l] - vout[l];",
        "  for (l = 0; l < RD_W; ++l) ok &= chk[l] == 0.0;",
        "  return ok;",
        "}",
        # vout (one vector per output entry, lanes = samples) to the samples' rows
        f"static __attribute__((noinline)) void {name}_store(const rd_vd* restrict vout, double* const* op) {{",
        *("  " + line for line in _store_outputs(out_off, lanes)),
        "}",
        f"static int {name}(const double* const* ip, double* const* op) {{",
        f"  rd_vd vout[{max(1, n_total)}];",
        f"  int ok = {name}_eval(ip, vout);",
        f"  {name}_store(vout, op);",
        "  return ok;",
        "}",
    ])


def scalar_source(fn: ca.Function, *, name: str = "rd_scalar", chunk: int | None = None,
                  level: str | None = None) -> str | None:
    """C code of ``static void NAME(const double* const* ip, double* const* op)`` that evaluates
    one sample of ``fn`` (``ip[k]``: input ``k``, ``op[k]``: output ``k``), or ``None`` when the
    generator does not know an operation of ``fn`` (then CasADi's own C code is used).

    The same statements as :func:`block_source` on ``double`` (other operations as CasADi's
    code generator writes them: the same arithmetic as CasADi's C code), in pieces of
    ``chunk`` instructions, so a large kernel's scalar code builds optimised in about linear
    time. No library call in the straight-line code: ``sin``/``cos`` are the vector code's
    kernels on one double (``rd_ssincos``: a single call and a batch's vector block give the
    same bits for the sine and cosine of an input, up to the last bit where the compiler fuses
    an argument's product differently; libm beyond :data:`SIN_COS_RANGE`), ``fmin``/``fmax`` inline (C99's values).
    A kernel of one piece is list-scheduled by latency (:func:`_schedule`) for ``level``
    (default :func:`cpu_level`) when it has 32 floating-point registers
    (:func:`schedule_window`). Assumes ``SCALAR_MATH`` before it.
    """
    if not fn.is_a("SXFunction"):
        return None
    parts = _statements(fn, 1, window=schedule_window(level))
    if parts is None:
        return None
    stmts, _ = parts
    defs, calls, n_w = _pieces(stmts, chunk, name=name, vtype="double",
                               params="double* const* op, const double* const* ip", args="op, ip")
    return "\n".join([
        f"/* {fn.name()}: one sample per call ({fn.n_instructions()} SX instructions, {len(calls)} pieces) */",
        *defs,
        f"static void {name}(const double* const* ip, double* const* op) {{",
        f"  double W[{n_w}];",
        *("  " + c for c in calls),
        "}",
    ])
