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

ROLLOUT_DRIVER = _RUN_JOBS + r"""
/* ---- robodyn rollout loop (fixed text) ----
   The step function FN(x, w, p) -> (x_next, tau) is applied n_steps times per run.
   Run r's states are X[r * x_run + k * NX] (k = 0 .. n_total, X[.., k_start] given), its torques
   TAU[r * tau_run + k * NU]; its step inputs W[r * w_run + k * w_step] (strides 0 broadcast),
   the parameters P (one vector for all runs). Steps k_start .. k_stop - 1 are taken; with
   final != 0 the torque at the last state (k_stop) is evaluated too. done[r] is set to the
   number of the first step whose result is not finite (or failed), else left alone. */
typedef struct {
  long long r0, r1, k_start, k_stop, x_run, tau_run, w_run, w_step;
  const double *W, *P;
  double *X, *TAU;
  long long* done;
  int final, status;
} rd_roll_job;

static void* rd_roll_worker(void* arg_) {
  rd_roll_job* job = (rd_roll_job*)arg_;
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  long long r, k;
  const double* in[3];
  double* out[2];
  double* scratch;
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  FN_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  arg = (const casadi_real**)malloc(sizeof(casadi_real*) * (sz_arg > 3 ? sz_arg : 3));
  res = (casadi_real**)malloc(sizeof(casadi_real*) * (sz_res > 2 ? sz_res : 2));
  iw = (casadi_int*)malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  w = (casadi_real*)malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  scratch = (double*)malloc(sizeof(double) * (rd_out_size[0] > 0 ? rd_out_size[0] : 1));
  if (!arg || !res || !iw || !w || !scratch) { job->status = -1; goto done; }
  for (r = job->r0; r < job->r1; ++r) {
    double* X = job->X + r * job->x_run;
    double* TAU = job->TAU + r * job->tau_run;
    const double* W = job->W + r * job->w_run;
    if (job->done[r] >= 0) continue;  /* stopped in an earlier chunk */
    in[2] = job->P;
    for (k = job->k_start; k < job->k_stop; ++k) {
      in[0] = X + k * rd_out_size[0];
      in[1] = W + k * job->w_step;
      out[0] = X + (k + 1) * rd_out_size[0];
      out[1] = TAU + k * rd_out_size[1];
      if (rd_eval(in, out, iw, w, arg, res) || !rd_all_finite(out[0], rd_out_size[0])
          || !rd_all_finite(out[1], rd_out_size[1])) { job->done[r] = k; break; }
    }
    if (job->final && job->done[r] < 0) {
      k = job->k_stop;
      in[0] = X + k * rd_out_size[0];
      in[1] = W + k * job->w_step;
      out[0] = scratch;
      out[1] = TAU + k * rd_out_size[1];
      if (rd_eval(in, out, iw, w, arg, res) || !rd_all_finite(out[1], rd_out_size[1])) job->done[r] = k;
    }
  }
done:
  free((void*)arg); free(res); free(iw); free(w); free(scratch);
  return 0;
}

CASADI_SYMBOL_EXPORT int rd_rollout(long long n_runs, long long k_start, long long k_stop, int final,
                                    double* X, long long x_run, double* TAU, long long tau_run,
                                    const double* W, long long w_run, long long w_step, const double* P,
                                    long long* done, int n_threads) {
  rd_roll_job jobs[64];
  int t;
  if (n_threads < 1) n_threads = 1;
  if (n_threads > 64) n_threads = 64;
  if (n_threads > n_runs) n_threads = (int)(n_runs > 0 ? n_runs : 1);
  for (t = 0; t < n_threads; ++t) {
    rd_roll_job j = {n_runs * t / n_threads, n_runs * (t + 1) / n_threads, k_start, k_stop, x_run, tau_run,
                     w_run, w_step, W, P, X, TAU, done, final, 0};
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
STAGED_RK4_DRIVER = _RUN_JOBS + r"""
/* ---- robodyn staged RK4 loop (fixed text) ----
   FN(x, w, p) -> (xdot, tau) is the closed-loop right-hand side (one stage input w of
   rd_in_size[1] doubles); a step's input holds one stage input (held over the step) or three
   (at t, t + dt/2, t + dt: w_len = 3 rd_in_size[1]). dt = P[0]. Layout and stop rule as
   rd_rollout. */
typedef struct {
  long long r0, r1, k_start, k_stop, x_run, tau_run, w_run, w_step, w_len;
  const double *W, *P;
  double *X, *TAU;
  long long* done;
  int final, status;
} rd_rk4_job;

typedef struct {
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  double *k1, *k2, *k3, *k4, *xs, *tau_s;  /* one run's stage buffers; RD_W runs' with blocks */
  double *zero;                              /* a finite dummy state and stage input */
} rd_rk4_buf;

/* run r on the scalar path */
static void rd_rk4_run(rd_rk4_job* job, long long r, rd_rk4_buf* b) {
  const long long nx = rd_out_size[0], nu = rd_out_size[1], ns = rd_in_size[1];
  const double h = job->P[0];
  const double* in[3];
  double* out[2];
  double *k1 = b->k1, *k2 = b->k2, *k3 = b->k3, *k4 = b->k4, *xs = b->xs, *tau_s = b->tau_s;
  double* X = job->X + r * job->x_run;
  double* TAU = job->TAU + r * job->tau_run;
  const double* W = job->W + r * job->w_run;
  long long k, i;
  in[2] = job->P;
  for (k = job->k_start; k < job->k_stop; ++k) {
    const double* x = X + k * nx;
    const double* w0 = W + k * job->w_step;
    const double* wh = job->w_len == 3 * ns ? w0 + ns : w0;
    const double* w1 = job->w_len == 3 * ns ? w0 + 2 * ns : w0;
    double* xn = X + (k + 1) * nx;
    int bad;
    in[0] = x; in[1] = w0; out[0] = k1; out[1] = TAU + k * nu;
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
    for (i = 0; i < nx; ++i) xn[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (bad || !rd_all_finite(xn, nx) || !rd_all_finite(TAU + k * nu, nu)) { job->done[r] = k; return; }
  }
}

/* the torque at the last state (k_stop) of run r */
static void rd_rk4_final(rd_rk4_job* job, long long r, rd_rk4_buf* b) {
  const long long nx = rd_out_size[0], nu = rd_out_size[1];
  const double* in[3];
  double* out[2];
  long long k = job->k_stop;
  in[0] = job->X + r * job->x_run + k * nx; in[1] = job->W + r * job->w_run + k * job->w_step; in[2] = job->P;
  out[0] = b->k1; out[1] = job->TAU + r * job->tau_run + k * nu;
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
  double* X[RD_W];
  double* TAU[RD_W];
  const double* W[RD_W];
  int live[RD_W], l;
  long long k, i;
  for (l = 0; l < RD_W; ++l) {
    X[l] = job->X + (r0 + l) * job->x_run;
    TAU[l] = job->TAU + (r0 + l) * job->tau_run;
    W[l] = job->W + (r0 + l) * job->w_run;
    live[l] = job->done[r0 + l] < 0;
    ip[2 * RD_W + l] = job->P;
  }
  for (k = job->k_start; k < job->k_stop; ++k) {
    int any = 0;
    for (l = 0; l < RD_W; ++l) any |= live[l];
    if (!any) return;
    /* stage 1 */
    for (l = 0; l < RD_W; ++l) {
      const double* w0 = W[l] + k * job->w_step;
      ip[l] = live[l] ? X[l] + k * nx : b->zero;
      ip[RD_W + l] = live[l] ? w0 : b->zero;
      op[l] = b->k1 + l * nx;
      op[RD_W + l] = live[l] ? TAU[l] + k * nu : b->tau_s + l * nu;
    }
    rd_block(ip, op);
    for (l = 0; l < RD_W; ++l) {
      const double* x = ip[l];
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
      const double* x = live[l] ? X[l] + k * nx : b->zero;
      for (i = 0; i < nx; ++i) b->xs[l * nx + i] = x[i] + 0.5 * h * b->k2[l * nx + i];
      op[l] = b->k3 + l * nx;
    }
    rd_block(ip, op);
    /* stage 4 at t + h */
    for (l = 0; l < RD_W; ++l) {
      const double* x = live[l] ? X[l] + k * nx : b->zero;
      const double* w0 = live[l] ? W[l] + k * job->w_step : b->zero;
      for (i = 0; i < nx; ++i) b->xs[l * nx + i] = x[i] + h * b->k3[l * nx + i];
      ip[RD_W + l] = live[l] && job->w_len == 3 * ns ? w0 + 2 * ns : w0;
      op[l] = b->k4 + l * nx;
    }
    rd_block(ip, op);
    for (l = 0; l < RD_W; ++l) {
      const double *x, *k1 = b->k1 + l * nx, *k2 = b->k2 + l * nx, *k3 = b->k3 + l * nx, *k4 = b->k4 + l * nx;
      double* xn;
      if (!live[l]) continue;
      x = X[l] + k * nx;
      xn = X[l] + (k + 1) * nx;
      for (i = 0; i < nx; ++i) xn[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      if (!rd_all_finite(xn, nx) || !rd_all_finite(TAU[l] + k * nu, nu)) { job->done[r0 + l] = k; live[l] = 0; }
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
  b.k1 = (double*)malloc(sizeof(double) * ((5 * nx + nu) * RD_W + 1));
  b.zero = (double*)calloc((size_t)(nx + 3 * ns + 1), sizeof(double));
  if (!b.arg || !b.res || !b.iw || !b.w || !b.k1 || !b.zero) { job->status = -1; goto done; }
  b.k2 = b.k1 + nx * RD_W; b.k3 = b.k2 + nx * RD_W; b.k4 = b.k3 + nx * RD_W; b.xs = b.k4 + nx * RD_W;
  b.tau_s = b.xs + nx * RD_W;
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
  free((void*)b.arg); free(b.res); free(b.iw); free(b.w); free(b.k1); free(b.zero);
  return 0;
}

CASADI_SYMBOL_EXPORT int rd_rollout_rk4(long long n_runs, long long k_start, long long k_stop, int final,
                                        double* X, long long x_run, double* TAU, long long tau_run,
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
    rd_rk4_job j = {a, z, k_start, k_stop, x_run, tau_run, w_run, w_step, w_len, W, P, X, TAU, done, final, 0};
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
    def rollout(self, method: str, X: np.ndarray, TAU: np.ndarray, W: np.ndarray, P: np.ndarray,
                done: np.ndarray, k_start: int, k_stop: int, *, final: bool, threads: int = 1) -> None:
        """Take steps ``k_start .. k_stop − 1`` of every run, in place.

        Parameters
        ----------
        X : ndarray, shape (B, N + 1, n_x)
            States; ``X[:, k_start]`` is given, later rows are written.
        TAU : ndarray, shape (B, N + 1, n_u)
            Applied torques, written for steps ``k_start .. k_stop − 1`` (and ``k_stop`` when ``final``).
        W : ndarray, shape (B or 1, N + 1 or 1, n_w)
            Step inputs (size-1 axes broadcast).
        P : ndarray, shape (n_p,)
            Parameters.
        done : ndarray of int64, shape (B,)
            −1 for a run that goes on; set to the first step that turned non-finite.
        final : bool
            Evaluate the torque at the state ``k_stop`` too (the last sample).
        threads : int
            Runs are split across this many threads.
        """
        B, n1, n_x = X.shape
        for a, nm in ((X, "X"), (TAU, "TAU"), (W, "W"), (P, "P"), (done, "done")):
            if not a.flags.c_contiguous:
                raise ShapeError(f"rollout: {nm} must be C-contiguous")
        if method == "rk4" and self.dyn.backend == "compiled" and self.rhs() is not None and self._rhs_libs is not None:
            w_run = W.shape[1] * W.shape[2] if W.shape[0] > 1 else 0
            w_step = W.shape[2] if W.shape[1] > 1 else 0
            fn = self._rhs_libs[0].rd_rollout_rk4
            ll, vp = ctypes.c_longlong, ctypes.c_void_p
            fn.argtypes = [ll, ll, ll, ctypes.c_int, vp, ll, vp, ll, vp, ll, ll, ll, vp, vp, ctypes.c_int]
            fn.restype = ctypes.c_int
            status = fn(B, k_start, k_stop, int(final), X.ctypes.data, n1 * n_x, TAU.ctypes.data, n1 * self.n_u,
                        W.ctypes.data, w_run, w_step, W.shape[2], P.ctypes.data, done.ctypes.data, int(threads))
            if status == -1:
                raise MemoryError("rollout: no memory for the step's work arrays")
            return
        kernel = self.step(method)
        for a, nm in ((X, "X"), (TAU, "TAU"), (W, "W"), (P, "P"), (done, "done")):
            if not a.flags.c_contiguous:
                raise ShapeError(f"rollout: {nm} must be C-contiguous")
        w_run = W.shape[1] * W.shape[2] if W.shape[0] > 1 else 0
        w_step = W.shape[2] if W.shape[1] > 1 else 0
        libs = self._steps[method][1]
        if libs is None:  # CasADi's evaluator: the same step, looped in Python
            self._rollout_python(kernel, X, TAU, W, P, done, k_start, k_stop, final)
            return
        fn = libs[0].rd_rollout
        ll, vp = ctypes.c_longlong, ctypes.c_void_p
        fn.argtypes = [ll, ll, ll, ctypes.c_int, vp, ll, vp, ll, vp, ll, ll, vp, vp, ctypes.c_int]
        fn.restype = ctypes.c_int
        status = fn(B, k_start, k_stop, int(final), X.ctypes.data, n1 * n_x, TAU.ctypes.data, n1 * self.n_u,
                    W.ctypes.data, w_run, w_step, P.ctypes.data, done.ctypes.data, int(threads))
        if status == -1:
            raise MemoryError("rollout: no memory for the step's work arrays")

    def _rollout_python(self, kernel: Kernel, X: np.ndarray, TAU: np.ndarray, W: np.ndarray, P: np.ndarray,
                        done: np.ndarray, k_start: int, k_stop: int, final: bool) -> None:
        fn = kernel.fn
        for r in range(X.shape[0]):
            if done[r] >= 0:
                continue
            Wr = W[r if W.shape[0] > 1 else 0]
            last = k_stop + (1 if final else 0)
            for k in range(k_start, last):
                x_next, tau = fn(X[r, k], Wr[k if Wr.shape[0] > 1 else 0], P)
                x_next = np.asarray(x_next).ravel()
                tau = np.asarray(tau).ravel()
                TAU[r, k] = tau
                if k < k_stop:
                    X[r, k + 1] = x_next
                if not (np.isfinite(tau).all() and (k == k_stop or np.isfinite(x_next).all())):
                    done[r] = k
                    break
