"""Compiled simulation kernels: a fixed step looped in C over the steps of many runs, and the
closed-loop right-hand side and its Jacobian for SciPy's adaptive solvers.

A :class:`StepKernels` object holds, for one model, one control law and one method, the
compiled step ``(x, w, p) -> (x_next, tau)`` of :mod:`robodyn.graphs.integrators`. Its library
is built by :func:`robodyn.kernels.build.kernel_library` (same cache, integrity records and
compiler) with the rollout loop ``rd_rollout`` appended to the standard driver: a C loop over
the steps of each run, runs split across pthreads, no Python per step. A run whose state (or
torque) turns non-finite stops there and reports the step. The cache key holds a hash of the
loop's text and of the law and method.
"""

from __future__ import annotations

import collections
import ctypes
import hashlib
from typing import Any

import numpy as np

from robodyn.errors import ShapeError
from robodyn.graphs.integrators import (
    StateModel, jacobian_function, param_size, rhs_function, stage_input_size, step_function, step_input_size,
)
from robodyn.kernels import build as _build
from robodyn.kernels.evaluate import Kernel

__all__ = ["StepKernels", "ROLLOUT_DRIVER", "StepOut", "RhsOut"]

#: the rollout loop appended to the batch driver (FN: the step function's identifier)
_RUN_JOBS = r"""
/* Runs worker(job t) for t < n (n <= 64): on this thread for n = 1, else one pthread each (a
   thread that cannot be created runs its job here). */
static void rd_run_jobs(void* (*worker)(void*), void* jobs, size_t size, int n) {
  pthread_t threads[64];
  int t;
  if (n == 1) { worker(jobs); return; }
  for (t = 0; t < n; ++t)
    if (pthread_create(&threads[t], 0, worker, (char*)jobs + t * size)) { worker((char*)jobs + t * size); threads[t] = 0; }
  for (t = 0; t < n; ++t) if (threads[t]) pthread_join(threads[t], 0);
}
"""

#: where a run's samples go: the state x = (q, q̇, z) in three segments and the torque, each
#: segment its own array (run stride, row stride, length), so that the result's arrays are
#: written by the loop itself, no copy afterwards (one (B, N + 1, n_x) array is three segments
#: of row stride n_x too)
_SEGMENTS = r"""
/* segment s of run r, row k: seg[s].p + r * seg[s].run + k * seg[s].row, seg[s].len doubles;
   segments 0..2 hold the state (concatenated: q, qd, z), segment 3 the torque */
typedef struct { double* p; long long run, row, len; } rd_seg;

static void rd_x_get(const rd_seg* seg, long long r, long long k, double* x) {
  int s;
  for (s = 0; s < 3; ++s) {
    if (seg[s].len) memcpy(x, seg[s].p + r * seg[s].run + k * seg[s].row, sizeof(double) * (size_t)seg[s].len);
    x += seg[s].len;
  }
}

static void rd_x_put(const rd_seg* seg, long long r, long long k, const double* x) {
  int s;
  for (s = 0; s < 3; ++s) {
    if (seg[s].len) memcpy(seg[s].p + r * seg[s].run + k * seg[s].row, x, sizeof(double) * (size_t)seg[s].len);
    x += seg[s].len;
  }
}

static double* rd_tau_at(const rd_seg* seg, long long r, long long k) { return seg[3].p + r * seg[3].run + k * seg[3].row; }

/* the four segments from the caller's arrays: ptr[s], info[3 s .. 3 s + 2] = run, row, len */
static void rd_segments(rd_seg* seg, double* const* ptr, const long long* info) {
  int s;
  for (s = 0; s < 4; ++s) { seg[s].p = ptr[s]; seg[s].run = info[3 * s]; seg[s].row = info[3 * s + 1]; seg[s].len = info[3 * s + 2]; }
}
"""

ROLLOUT_DRIVER = _RUN_JOBS + _SEGMENTS + r"""
/* ---- robodyn rollout loop (fixed text) ----
   The step function FN(x, w, p) -> (x_next, tau) is applied n_steps times per run. Run r's
   state at step k is read from and written to the state segments (rd_x_get/rd_x_put, row k;
   row k_start given), its torques to segment 3; its step inputs W[r * w_run + k * w_step]
   (strides 0 broadcast), the parameters P (one vector for all runs). Steps k_start ..
   k_stop - 1 are taken; with final != 0 the torque at the last state (k_stop) is evaluated
   too. done[r] is set to the number of the first step whose result is not finite (or
   failed), else left alone; that step's state is still written. */
typedef struct {
  long long r0, r1, k_start, k_stop, w_run, w_step;
  const double *W, *P;
  rd_seg seg[4];
  long long* done;
  int final, status;
} rd_roll_job;

static void* rd_roll_worker(void* arg_) {
  rd_roll_job* job = (rd_roll_job*)arg_;
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  long long r, k;
  const long long nx = rd_out_size[0];
  const double* in[3];
  double* out[2];
  double *buf, *x, *xn, *t;
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  FN_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  arg = (const casadi_real**)malloc(sizeof(casadi_real*) * (sz_arg > 3 ? sz_arg : 3));
  res = (casadi_real**)malloc(sizeof(casadi_real*) * (sz_res > 2 ? sz_res : 2));
  iw = (casadi_int*)malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  w = (casadi_real*)malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  buf = (double*)malloc(sizeof(double) * (2 * nx + 1));
  if (!arg || !res || !iw || !w || !buf) { job->status = -1; goto done; }
  x = buf; xn = buf + nx;
  for (r = job->r0; r < job->r1; ++r) {
    const double* W = job->W + r * job->w_run;
    if (job->done[r] >= 0) continue;  /* stopped in an earlier chunk */
    in[2] = job->P;
    rd_x_get(job->seg, r, job->k_start, x);
    for (k = job->k_start; k < job->k_stop; ++k) {
      int bad;
      in[0] = x;
      in[1] = W + k * job->w_step;
      out[0] = xn;
      out[1] = rd_tau_at(job->seg, r, k);
      bad = rd_eval(in, out, iw, w, arg, res);
      rd_x_put(job->seg, r, k + 1, xn);
      if (bad || !rd_all_finite(xn, nx) || !rd_all_finite(out[1], rd_out_size[1])) { job->done[r] = k; break; }
      t = x; x = xn; xn = t;
    }
    if (job->final && job->done[r] < 0) {
      k = job->k_stop;
      in[0] = x;
      in[1] = W + k * job->w_step;
      out[0] = xn;
      out[1] = rd_tau_at(job->seg, r, k);
      if (rd_eval(in, out, iw, w, arg, res) || !rd_all_finite(out[1], rd_out_size[1])) job->done[r] = k;
    }
  }
done:
  free((void*)arg); free(res); free(iw); free(w); free(buf);
  return 0;
}

CASADI_SYMBOL_EXPORT int rd_rollout(long long n_runs, long long k_start, long long k_stop, int final,
                                    double* const* seg_ptr, const long long* seg_info,
                                    const double* W, long long w_run, long long w_step, const double* P,
                                    long long* done, int n_threads) {
  rd_roll_job jobs[64];
  int t;
  if (n_threads < 1) n_threads = 1;
  if (n_threads > 64) n_threads = 64;
  if (n_threads > n_runs) n_threads = (int)(n_runs > 0 ? n_runs : 1);
  for (t = 0; t < n_threads; ++t) {
    rd_roll_job j = {n_runs * t / n_threads, n_runs * (t + 1) / n_threads, k_start, k_stop, w_run, w_step,
                     W, P, {{0}}, done, final, 0};
    rd_segments(j.seg, seg_ptr, seg_info);
    jobs[t] = j;
  }
  rd_run_jobs(rd_roll_worker, jobs, sizeof(rd_roll_job), n_threads);
  for (t = 0; t < n_threads; ++t) if (jobs[t].status) return jobs[t].status;
  return 0;
}
"""

#: RK4 looped in C over the compiled closed-loop right-hand side (appended to the rhs library).
#: Why not the fused step graph: one RK4 step of a 7-joint arm as one straight-line function is
#: four forward dynamics inlined (≈ 150k characters of C, compiled at -O1, and larger than the
#: instruction cache); calling the one right-hand side four times keeps its code hot. Measured
#: on the Panda (PD + gravity, 1 kHz): 3.6 µs per step fused, see benchmarks/bench_simulate.py
#: for the staged figure. The arithmetic is the fused graph's, operation for operation.
STAGED_RK4_DRIVER = _RUN_JOBS + _SEGMENTS + r"""
/* ---- robodyn staged RK4 loop (fixed text) ----
   FN(x, w, p) -> (xdot, tau) is the closed-loop right-hand side (one stage input w of
   rd_in_size[1] doubles); a step's input holds one stage input (held over the step) or three
   (at t, t + dt/2, t + dt: w_len = 3 rd_in_size[1]). dt = P[0]. Segments, layout and stop
   rule as rd_rollout. A run's current state is kept in a buffer of the worker (the RD_W
   states of a block side by side), the samples are written out after each step, the first
   stage's torque straight into the torque segment. */
typedef struct {
  long long r0, r1, k_start, k_stop, w_run, w_step, w_len;
  const double *W, *P;
  rd_seg seg[4];
  long long* done;
  int final, status;
} rd_rk4_job;

typedef struct {
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  double *x, *k1, *k2, *k3, *k4, *xs, *tau_s;  /* one run's stage buffers; RD_W runs' with blocks */
  double *zero;                                  /* a finite dummy state and stage input */
} rd_rk4_buf;

/* run r on the scalar path (its own function: inlined into the worker, the loop measured 2 %
   slower on the Panda) */
static __attribute__((noinline)) void rd_rk4_run(rd_rk4_job* job, long long r, rd_rk4_buf* b) {
  const long long nx = rd_out_size[0], nu = rd_out_size[1], ns = rd_in_size[1];
  const double h = job->P[0];
  const double* in[3];
  double* out[2];
  double *x = b->x, *k1 = b->k1, *k2 = b->k2, *k3 = b->k3, *k4 = b->k4, *xs = b->xs, *tau_s = b->tau_s;
  const double* W = job->W + r * job->w_run;
  long long k, i;
  in[2] = job->P;
  rd_x_get(job->seg, r, job->k_start, x);
  for (k = job->k_start; k < job->k_stop; ++k) {
    const double* w0 = W + k * job->w_step;
    const double* wh = job->w_len == 3 * ns ? w0 + ns : w0;
    const double* w1 = job->w_len == 3 * ns ? w0 + 2 * ns : w0;
    double* tau = rd_tau_at(job->seg, r, k);
    int bad;
    in[0] = x; in[1] = w0; out[0] = k1; out[1] = tau;
    bad = rd_eval(in, out, b->iw, b->w, b->arg, b->res);
    for (i = 0; i < nx; ++i) xs[i] = x[i] + 0.5 * h * k1[i];
    in[0] = xs; in[1] = wh; out[0] = k2; out[1] = tau_s;
    bad |= rd_eval(in, out, b->iw, b->w, b->arg, b->res);
    for (i = 0; i < nx; ++i) xs[i] = x[i] + 0.5 * h * k2[i];
    out[0] = k3;
    bad |= rd_eval(in, out, b->iw, b->w, b->arg, b->res);
    for (i = 0; i < nx; ++i) xs[i] = x[i] + h * k3[i];
    in[1] = w1; out[0] = k4;
    bad |= rd_eval(in, out, b->iw, b->w, b->arg, b->res);
    for (i = 0; i < nx; ++i) x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    rd_x_put(job->seg, r, k + 1, x);
    if (bad || !rd_all_finite(x, nx) || !rd_all_finite(tau, nu)) { job->done[r] = k; return; }
  }
}

/* the torque at the last state (k_stop) of run r */
static void rd_rk4_final(rd_rk4_job* job, long long r, rd_rk4_buf* b) {
  const long long nu = rd_out_size[1];
  const double* in[3];
  double* out[2];
  long long k = job->k_stop;
  rd_x_get(job->seg, r, k, b->x);
  in[0] = b->x; in[1] = job->W + r * job->w_run + k * job->w_step; in[2] = job->P;
  out[0] = b->k1; out[1] = rd_tau_at(job->seg, r, k);
  if (rd_eval(in, out, b->iw, b->w, b->arg, b->res) || !rd_all_finite(out[1], nu)) job->done[r] = k;
}

#if RD_W > 1
/* runs r0 .. r0 + RD_W - 1 at once: each stage is one call of the vector right-hand side
   (rd_block), the same arithmetic per run as rd_rk4_run. A run that stops (or had stopped)
   is fed a finite dummy state and writes to scratch from then on. */
static void rd_rk4_block(rd_rk4_job* job, long long r0, rd_rk4_buf* b) {
  const long long nx = rd_out_size[0], nu = rd_out_size[1], ns = rd_in_size[1];
  const double h = job->P[0];
  const double* ip[3 * RD_W];
  double* op[2 * RD_W];
  const double* W[RD_W];
  double* xl[RD_W];  /* lane l's current state: its buffer, or the dummy once stopped */
  int live[RD_W], l;
  long long k, i;
  for (l = 0; l < RD_W; ++l) {
    W[l] = job->W + (r0 + l) * job->w_run;
    live[l] = job->done[r0 + l] < 0;
    xl[l] = live[l] ? b->x + l * nx : b->zero;
    if (live[l]) rd_x_get(job->seg, r0 + l, job->k_start, xl[l]);
    ip[2 * RD_W + l] = job->P;
  }
  for (k = job->k_start; k < job->k_stop; ++k) {
    int any = 0;
    for (l = 0; l < RD_W; ++l) any |= live[l];
    if (!any) return;
    /* stage 1 */
    for (l = 0; l < RD_W; ++l) {
      ip[l] = xl[l];
      ip[RD_W + l] = live[l] ? W[l] + k * job->w_step : b->zero;
      op[l] = b->k1 + l * nx;
      op[RD_W + l] = live[l] ? rd_tau_at(job->seg, r0 + l, k) : b->tau_s + l * nu;
    }
    rd_block(ip, op);
    for (l = 0; l < RD_W; ++l) {
      const double* x = xl[l];
      for (i = 0; i < nx; ++i) b->xs[l * nx + i] = x[i] + 0.5 * h * b->k1[l * nx + i];
    }
    /* stages 2 and 3 at t + h/2 */
    for (l = 0; l < RD_W; ++l) {
      const double* w0 = ip[RD_W + l];
      ip[l] = b->xs + l * nx;
      ip[RD_W + l] = live[l] && job->w_len == 3 * ns ? w0 + ns : w0;
      op[l] = b->k2 + l * nx;
      op[RD_W + l] = b->tau_s + l * nu;
    }
    rd_block(ip, op);
    for (l = 0; l < RD_W; ++l) {
      const double* x = xl[l];
      for (i = 0; i < nx; ++i) b->xs[l * nx + i] = x[i] + 0.5 * h * b->k2[l * nx + i];
      op[l] = b->k3 + l * nx;
    }
    rd_block(ip, op);
    /* stage 4 at t + h */
    for (l = 0; l < RD_W; ++l) {
      const double* x = xl[l];
      const double* w0 = live[l] ? W[l] + k * job->w_step : b->zero;
      for (i = 0; i < nx; ++i) b->xs[l * nx + i] = x[i] + h * b->k3[l * nx + i];
      ip[RD_W + l] = live[l] && job->w_len == 3 * ns ? w0 + 2 * ns : w0;
      op[l] = b->k4 + l * nx;
    }
    rd_block(ip, op);
    for (l = 0; l < RD_W; ++l) {
      const double *k1 = b->k1 + l * nx, *k2 = b->k2 + l * nx, *k3 = b->k3 + l * nx, *k4 = b->k4 + l * nx;
      double* x = xl[l];
      if (!live[l]) continue;
      for (i = 0; i < nx; ++i) x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      rd_x_put(job->seg, r0 + l, k + 1, x);
      if (!rd_all_finite(x, nx) || !rd_all_finite(rd_tau_at(job->seg, r0 + l, k), nu)) {
        job->done[r0 + l] = k; live[l] = 0; xl[l] = b->zero;
      }
    }
  }
}
#endif

static void* rd_rk4_worker(void* arg_) {
  rd_rk4_job* job = (rd_rk4_job*)arg_;
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  long long r;
  const long long nx = rd_out_size[0], nu = rd_out_size[1], ns = rd_in_size[1];
  rd_rk4_buf b;
  FN_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  b.arg = (const casadi_real**)malloc(sizeof(casadi_real*) * (sz_arg > 3 ? sz_arg : 3));
  b.res = (casadi_real**)malloc(sizeof(casadi_real*) * (sz_res > 2 ? sz_res : 2));
  b.iw = (casadi_int*)malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  b.w = (casadi_real*)malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  b.x = (double*)malloc(sizeof(double) * ((6 * nx + nu) * RD_W + 1));
  b.zero = (double*)calloc((size_t)(nx + 3 * ns + 1), sizeof(double));
  if (!b.arg || !b.res || !b.iw || !b.w || !b.x || !b.zero) { job->status = -1; goto done; }
  b.k1 = b.x + nx * RD_W; b.k2 = b.k1 + nx * RD_W; b.k3 = b.k2 + nx * RD_W; b.k4 = b.k3 + nx * RD_W;
  b.xs = b.k4 + nx * RD_W; b.tau_s = b.xs + nx * RD_W;
  r = job->r0;
#if RD_W > 1
  for (; r + RD_W <= job->r1; r += RD_W) rd_rk4_block(job, r, &b);
#endif
  for (; r < job->r1; ++r)
    if (job->done[r] < 0) rd_rk4_run(job, r, &b);  /* else: stopped in an earlier chunk */
  if (job->final)
    for (r = job->r0; r < job->r1; ++r)
      if (job->done[r] < 0) rd_rk4_final(job, r, &b);
done:
  free((void*)b.arg); free(b.res); free(b.iw); free(b.w); free(b.x); free(b.zero);
  return 0;
}

CASADI_SYMBOL_EXPORT int rd_rollout_rk4(long long n_runs, long long k_start, long long k_stop, int final,
                                        double* const* seg_ptr, const long long* seg_info,
                                        const double* W, long long w_run, long long w_step, long long w_len,
                                        const double* P, long long* done, int n_threads) {
  rd_rk4_job jobs[64];
  int t;
  if (n_threads < 1) n_threads = 1;
  if (n_threads > 64) n_threads = 64;
  if (n_threads > n_runs) n_threads = (int)(n_runs > 0 ? n_runs : 1);
  for (t = 0; t < n_threads; ++t) {
    /* run ranges of whole blocks from run 0: each run takes the same path whatever the threads */
    long long a = t == 0 ? 0 : (n_runs * t / n_threads) / RD_W * RD_W;
    long long z = t == n_threads - 1 ? n_runs : (n_runs * (t + 1) / n_threads) / RD_W * RD_W;
    rd_rk4_job j = {a, z, k_start, k_stop, w_run, w_step, w_len, W, P, {{0}}, done, final, 0};
    rd_segments(j.seg, seg_ptr, seg_info);
    jobs[t] = j;
  }
  rd_run_jobs(rd_rk4_worker, jobs, sizeof(rd_rk4_job), n_threads);
  for (t = 0; t < n_threads; ++t) if (jobs[t].status) return jobs[t].status;
  return 0;
}
"""

#: the outputs of the step kernel and of the right-hand side
StepOut = collections.namedtuple("StepOut", ["x_next", "tau"])
RhsOut = collections.namedtuple("RhsOut", ["xdot", "tau"])

_VERSION = hashlib.sha256((ROLLOUT_DRIVER + STAGED_RK4_DRIVER).encode()).hexdigest()


def _key(fingerprint: str, *parts: object) -> str:
    return hashlib.sha256("\0".join([fingerprint, _VERSION, *map(str, parts)]).encode()).hexdigest()


class StepKernels:
    """The compiled simulation kernels of one model (its ``rd.dynamics`` object) and control law.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        The model's kernels (their terms, smoothing, backend, fingerprint and threads are used).
    law : {"input", "pd", "pd_gravity", "computed_torque"}
        The control law compiled into the step (:mod:`robodyn.graphs.integrators`).

    Notes
    -----
    On the ``"casadi"`` backend (no compiler) the same functions run on CasADi's evaluator and
    :meth:`rollout` loops over the steps in Python (slow, same numbers).
    """

    def __init__(self, dyn: Any, law: str) -> None:
        self.dyn = dyn
        self.law = law
        self.sm = StateModel(dyn.terms, smoothing=dyn.smoothing)
        self.n_x, self.n_u = self.sm.n_x, self.sm.n_u
        self.n_p = param_size(law, self.sm)
        self.n_w1 = stage_input_size(law, self.sm)
        self._steps: dict[str, tuple[Kernel, Any]] = {}
        self._rhs: Kernel | None = None
        self._rhs_libs: Any = None
        self._jac: Kernel | None = None

    # ------------------------------------------------------------------ building
    def _kernel(self, name: str, make: Any, in_sizes: tuple[int, ...], outs: tuple[tuple[str, tuple[int, ...]], ...],
                extra: str = "", result_type: Any = None) -> tuple[Kernel, Any]:
        libs = None
        fn = None
        if self.dyn.backend == "compiled":
            fp = _key(self.dyn.fingerprint, name, self.law, self.sm.n_x)
            try:
                libs = _build.kernel_library(f"rd_{name}_{self.law}", fp, make, extra_driver=extra)
            except _build._NoWritableFolder as exc:  # as rd.dynamics does: CasADi's evaluator, one warning
                import warnings

                from robodyn.errors import KernelCacheWarning, user_stacklevel

                warnings.warn(KernelCacheWarning(
                    f"robodyn: {exc}; the simulation runs on CasADi's evaluator (a Python loop, much slower). "
                    "Set ROBODYN_CACHE_DIR to a writable folder."), stacklevel=user_stacklevel())
                fn = make()
        else:
            fn = make()
        k = Kernel(
            f"{name} ({self.law})", ("x", "w", "p"), in_sizes, [o[0] for o in outs], [o[1] for o in outs],
            backend="compiled" if libs is not None else "casadi", libs=libs, fn=fn, threads=self.dyn.threads,
            result_type=result_type,
        )
        return k, libs

    def step(self, method: str) -> Kernel:
        """The step kernel ``(x, w, p) -> (x_next, tau)`` of ``method`` (``"rk4"``, ``"euler"``)."""
        got = self._steps.get(method)
        if got is None:
            fname = f"rd_step_{method}_{self.law}"
            n_w = step_input_size(self.law, method, self.sm)
            driver = ROLLOUT_DRIVER.replace("FN_work", f"{fname}_work")
            got = self._kernel(
                f"step_{method}", lambda: step_function(self.sm, self.law, method, fname),
                (self.n_x, n_w, self.n_p), (("x_next", (self.n_x,)), ("tau", (self.n_u,))), driver, StepOut,
            )
            self._steps[method] = got
        return got[0]

    def rhs(self) -> Kernel:
        """The closed-loop right-hand side ``(x, w, p) -> (xdot, tau)`` (one stage input ``w``)."""
        if self._rhs is None:
            fname = f"rd_rhs_{self.law}"
            self._rhs, self._rhs_libs = self._kernel(
                "rhs", lambda: rhs_function(self.sm, self.law, fname),
                (self.n_x, self.n_w1, self.n_p), (("xdot", (self.n_x,)), ("tau", (self.n_u,))),
                STAGED_RK4_DRIVER.replace("FN_work", f"{fname}_work"), RhsOut,
            )
        return self._rhs

    def jacobian(self) -> Kernel:
        """``∂ẋ/∂x`` of the closed-loop right-hand side, ``(x, w, p) -> J (n_x, n_x)`` (exact, by AD)."""
        if self._jac is None:
            self._jac = self._kernel(
                "rhs_jacobian", lambda: jacobian_function(self.sm, self.law, f"rd_rhs_jacobian_{self.law}"),
                (self.n_x, self.n_w1, self.n_p), (("J", (self.n_x, self.n_x)),),
            )[0]
        return self._jac

    # ------------------------------------------------------------------ the loop
    def uses_rhs(self, method: str) -> bool:
        """Whether :meth:`rollout` of ``method`` runs the staged loop over the compiled
        right-hand side (RK4 on a compiled backend) rather than the step kernel."""
        if method != "rk4" or self.dyn.backend != "compiled":
            return False
        self.rhs()
        return self._rhs_libs is not None

    def loop_kernel(self, method: str) -> Kernel:
        """The kernel :meth:`rollout` of ``method`` evaluates (built or loaded now)."""
        return self.rhs() if self.uses_rhs(method) else self.step(method)

    def _segments(self, X: Any, TAU: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
        """The state arrays (q, q̇, z) and the segment table of the C loops (see ``_SEGMENTS``)."""
        n, n_z = self.sm.n, self.sm.n_z
        if isinstance(X, np.ndarray):
            if X.ndim != 3 or X.shape[2] != self.n_x:
                raise ShapeError(f"rollout: X must have shape (B, N + 1, {self.n_x}), got {X.shape}")
            parts = [X, X, X]
            offsets = [0, n, 2 * n]
            row = [self.n_x] * 3
        else:
            parts = list(X)
            if len(parts) != 3:
                raise ShapeError("rollout: X must be one state array or a tuple (Q, QD, Z)")
            offsets = [0, 0, 0]
            row = [n, n, n_z]
        lens = [n, n, n_z]
        B, n1 = parts[0].shape[:2]
        for a, nm in ((parts[0], "Q"), (parts[1], "QD"), (parts[2], "Z"), (TAU, "TAU")):
            if not a.flags.c_contiguous or a.dtype != np.float64:
                raise ShapeError(f"rollout: {nm} must be a C-contiguous float64 array")
            if a.shape[:2] != (B, n1):
                raise ShapeError(f"rollout: {nm} has shape {a.shape}, expected ({B}, {n1}, ...)")
        for a, r, ln, nm in zip(parts, row, lens, ("Q", "QD", "Z")):
            if a.shape[2] != r:
                raise ShapeError(f"rollout: {nm} must have {r} columns, got {a.shape}")
        if TAU.shape[2] != self.n_u:
            raise ShapeError(f"rollout: TAU must have {self.n_u} columns, got {TAU.shape}")
        ptrs = np.array([a.ctypes.data + 8 * o for a, o in zip(parts, offsets)] + [TAU.ctypes.data], dtype=np.uint64)
        info = np.array([[n1 * r, r, ln] for r, ln in zip(row, lens)] + [[n1 * self.n_u, self.n_u, self.n_u]],
                        dtype=np.int64)
        return parts, ptrs, info

    def rollout(self, method: str, X: Any, TAU: np.ndarray, W: np.ndarray, P: np.ndarray,
                done: np.ndarray, k_start: int, k_stop: int, *, final: bool, threads: int = 1) -> None:
        """Take steps ``k_start .. k_stop − 1`` of every run, in place.

        Parameters
        ----------
        X : ndarray, shape (B, N + 1, n_x), or tuple (Q, QD, Z)
            States, one array (``x = (q, q̇, z)`` per row) or the three arrays ``(B, N + 1, n)``,
            ``(B, N + 1, n)``, ``(B, N + 1, n_z)`` of a result (written by the loop, no copy);
            row ``k_start`` is given, later rows are written.
        TAU : ndarray, shape (B, N + 1, n_u)
            Applied torques, written for steps ``k_start .. k_stop − 1`` (and ``k_stop`` when ``final``).
        W : ndarray, shape (B or 1, N + 1 or 1, n_w)
            Step inputs (size-1 axes broadcast).
        P : ndarray, shape (n_p,)
            Parameters.
        done : ndarray of int64, shape (B,)
            −1 for a run that goes on; set to the first step that turned non-finite (that step's
            state is written too).
        final : bool
            Evaluate the torque at the state ``k_stop`` too (the last sample).
        threads : int
            Runs are split across this many threads.
        """
        parts, ptrs, info = self._segments(X, TAU)
        B = parts[0].shape[0]
        for a, nm in ((W, "W"), (P, "P"), (done, "done")):
            if not a.flags.c_contiguous:
                raise ShapeError(f"rollout: {nm} must be C-contiguous")
        if done.shape != (B,) or done.dtype != np.int64:
            raise ShapeError(f"rollout: done must be an int64 array of shape ({B},)")
        w_run = W.shape[1] * W.shape[2] if W.shape[0] > 1 else 0
        w_step = W.shape[2] if W.shape[1] > 1 else 0
        ll, vp = ctypes.c_longlong, ctypes.c_void_p
        if self.uses_rhs(method):
            fn = self._rhs_libs[0].rd_rollout_rk4
            fn.argtypes = [ll, ll, ll, ctypes.c_int, vp, vp, vp, ll, ll, ll, vp, vp, ctypes.c_int]
            fn.restype = ctypes.c_int
            status = fn(B, k_start, k_stop, int(final), ptrs.ctypes.data, info.ctypes.data,
                        W.ctypes.data, w_run, w_step, W.shape[2], P.ctypes.data, done.ctypes.data, int(threads))
            if status == -1:
                raise MemoryError("rollout: no memory for the step's work arrays")
            return
        kernel = self.step(method)
        libs = self._steps[method][1]
        if libs is None:  # CasADi's evaluator: the same step, looped in Python
            self._rollout_python(kernel, parts, TAU, W, P, done, k_start, k_stop, final)
            return
        fn = libs[0].rd_rollout
        fn.argtypes = [ll, ll, ll, ctypes.c_int, vp, vp, vp, ll, ll, vp, vp, ctypes.c_int]
        fn.restype = ctypes.c_int
        status = fn(B, k_start, k_stop, int(final), ptrs.ctypes.data, info.ctypes.data,
                    W.ctypes.data, w_run, w_step, P.ctypes.data, done.ctypes.data, int(threads))
        if status == -1:
            raise MemoryError("rollout: no memory for the step's work arrays")

    def _rollout_python(self, kernel: Kernel, parts: list[np.ndarray], TAU: np.ndarray, W: np.ndarray,
                        P: np.ndarray, done: np.ndarray, k_start: int, k_stop: int, final: bool) -> None:
        fn = kernel.fn
        n, n_z = self.sm.n, self.sm.n_z
        one = parts[0] is parts[1]  # a single state array

        def get(r: int, k: int) -> np.ndarray:
            if one:
                return parts[0][r, k]
            return np.concatenate([parts[0][r, k], parts[1][r, k], parts[2][r, k]])

        def put(r: int, k: int, x: np.ndarray) -> None:
            if one:
                parts[0][r, k] = x
            else:
                parts[0][r, k], parts[1][r, k], parts[2][r, k] = x[:n], x[n:2 * n], x[2 * n:2 * n + n_z]

        for r in range(TAU.shape[0]):
            if done[r] >= 0:
                continue
            Wr = W[r if W.shape[0] > 1 else 0]
            last = k_stop + (1 if final else 0)
            for k in range(k_start, last):
                x_next, tau = fn(get(r, k), Wr[k if Wr.shape[0] > 1 else 0], P)
                x_next = np.asarray(x_next).ravel()
                tau = np.asarray(tau).ravel()
                TAU[r, k] = tau
                if k < k_stop:
                    put(r, k + 1, x_next)
                if not (np.isfinite(tau).all() and (k == k_stop or np.isfinite(x_next).all())):
                    done[r] = k
                    break
