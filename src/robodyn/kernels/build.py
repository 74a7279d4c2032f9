"""CasADi graph → C source → shared library, compiled once and cached on disk.

The generated file holds the scalar code of one function (robodyn's, from its SX instruction
list, :func:`robodyn.kernels.simd.scalar_source`; CasADi's generated code for an operation that
generator does not know), the vector block code, plus the kernel side of the driver: the sizes,
the finiteness check of one sample and a table of entry points (``rd_kernel_table``). Plain C:
no ``Python.h``, no threads. One shared driver (:func:`shim`, ``robodyn_shim_<hash>.so``,
model-independent, cached beside the kernels) runs every kernel library through its table:
single samples (``rd_t_single``), batches on persistent worker threads (``rd_t_batch``) and the
Python-object entries (``rd_py_call_entry``, ``rd_py_batch_entry``), for any number of inputs
and outputs. Only identifiers chosen by robodyn appear in
the source and on the compiler command line; the cache key is a SHA-256 of the model's
fingerprint, the sources that build graphs (:func:`code_sources`), the compiler's identity, the
flags and the machine. Libraries are written to a temporary
file in the cache folder and renamed into place, so concurrent processes never load a
half-written file; beside each library an integrity record (size and SHA-256) is checked
before the library is loaded, so a file damaged on disk is rebuilt, never loaded. A cache
folder that cannot be written is replaced by a private temporary folder for the process.
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import hashlib
import json
import logging
import os
import platform
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import warnings
from functools import lru_cache
from typing import Any, Callable, NamedTuple
from pathlib import Path

import casadi as ca

from robodyn.errors import KernelBuildError, KernelCacheWarning
from robodyn.kernels import simd as _simd

__all__ = [
    "compiler", "cache_dir", "c_source", "code_sources", "code_version", "kernel_library", "compile_library", "find_library", "is_cached",
    "check_library", "library_name", "library_path", "record_path", "CFLAGS", "shim", "shim_name", "shim_source",
    "last_batch", "KernelSource", "kernel_source", "library_source", "compile_source", "level_mark",
]

log = logging.getLogger(__name__)

#: base flags; ``-ffp-contract=fast`` restores fused multiply-adds (``-std=c99`` turns them off),
#: the CPU level's ``-march`` is added by :func:`robodyn.kernels.simd.level_flags`
CFLAGS = ("-O2", "-pipe", "-fPIC", "-shared", "-pthread", "-fno-math-errno", "-std=c99", "-ffp-contract=fast")

#: the layout of the table every kernel library exports (``rd_kernel_table``) and the shared
#: driver reads; shared by both texts, so that they cannot disagree
_TABLE = r"""
#define RD_TABLE_ABI 2
typedef struct {
  int abi, n_in, n_out, lanes;
  const long long* in_size;   /* doubles per sample of each input */
  const long long* out_size;  /* ... and of each output */
  long long row;              /* doubles per sample of all outputs */
  int wide;                   /* 1: wide rows (the driver may stream them) */
  long long stream_bytes;     /* ... streamed in batches whose results take at least this many bytes */
  /* one sample on the scalar path: 0 evaluated; 1 the function failed; RD_NONFINITE (2) an
     output holds inf/NaN although every input of the sample is finite */
  int (*one)(const double* const* in, double* const* out);
  /* `lanes` samples (pointers ip[k * lanes + l], op[k * lanes + l]); 1 when every output is
     finite (else the block is evaluated again on the scalar path) */
  int (*block)(const double* const* ip, double* const* op);
} rd_table;
"""

#: the kernel side of the driver, compiled into every kernel library: sizes, the finiteness
#: check, one sample, and the table of entry points the shared driver (:data:`_SHIM`) runs
_DRIVER = r"""
/* ---- robodyn kernel entry table (fixed text; FN is a robodyn-chosen identifier) ---- */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define RD_NIN {n_in}
#define RD_NOUT {n_out}
/* status codes: 0 evaluated; 1 the CasADi function failed;
   RD_NONFINITE an output holds inf/NaN although every input of the sample is finite */
#define RD_NONFINITE 2
/* batches whose results take at least this many bytes stream them to memory (wide rows only) */
#define RD_STREAM_BYTES {stream_bytes}LL
#define RD_STREAM_ROW {stream_row}

/* doubles per sample of each input and each output */
static const long long rd_in_size[RD_NIN] = {{{in_sizes}}};
static const long long rd_out_size[RD_NOUT] = {{{out_sizes}}};

/* 1 when all n doubles are finite. Branch-free on the IEEE-754 bits: the exponent field plus
   one carries into the sign bit only when the field is all ones (inf, NaN). Four accumulators:
   about 4x faster than an isfinite() loop for a 6x6 matrix. */
static int rd_all_finite(const double* x, long long n) {{
  const unsigned long long e = 0x7ff0000000000000ULL, one = 0x0010000000000000ULL;
  unsigned long long a0 = 0, a1 = 0, a2 = 0, a3 = 0, b;
  long long i = 0;
  for (; i + 4 <= n; i += 4) {{
    memcpy(&b, x + i, 8); a0 |= (b & e) + one;
    memcpy(&b, x + i + 1, 8); a1 |= (b & e) + one;
    memcpy(&b, x + i + 2, 8); a2 |= (b & e) + one;
    memcpy(&b, x + i + 3, 8); a3 |= (b & e) + one;
  }}
  for (; i < n; ++i) {{ memcpy(&b, x + i, 8); a0 |= (b & e) + one; }}
  return !((a0 | a1 | a2 | a3) >> 63);
}}

/* Called after each evaluation: the outputs are scanned (cheap); only when one is not finite
   are the inputs looked at (non-finite inputs may propagate: the caller's choice). */
static int rd_check(const double* const* in, double* const* out) {{
  int k, finite = 1;
  for (k = 0; k < RD_NOUT; ++k) finite &= rd_all_finite(out[k], rd_out_size[k]);
  if (finite) return 0;
  for (k = 0; k < RD_NIN; ++k) if (!rd_all_finite(in[k], rd_in_size[k])) return 0;
  return RD_NONFINITE;
}}

static int rd_eval(const double* const* in, double* const* out, casadi_int* iw, casadi_real* w,
                   const casadi_real** arg, casadi_real** res) {{
  int k;
  for (k = 0; k < RD_NIN; ++k) arg[k] = in[k];
  for (k = 0; k < RD_NOUT; ++k) res[k] = out[k];
  return {fn}(arg, res, iw, w, 0);
}}

/* One sample: in[RD_NIN] inputs, out[RD_NOUT] outputs. Returns a status code. */
static int rd_one(const double* const* in, double* const* out) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  {fn}_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  {{
    const casadi_real* arg[sz_arg > RD_NIN ? sz_arg : RD_NIN];
    casadi_real* res[sz_res > RD_NOUT ? sz_res : RD_NOUT];
    casadi_int iw[sz_iw > 0 ? sz_iw : 1];
    casadi_real w[sz_w > 0 ? sz_w : 1];
    return rd_eval(in, out, iw, w, arg, res) ? 1 : rd_check(in, out);
  }}
}}
""" + _TABLE.replace("{", "{{").replace("}", "}}") + r"""
static const rd_table rd_kernel = {{
  RD_TABLE_ABI, RD_NIN, RD_NOUT, RD_W, rd_in_size, rd_out_size, {row}, {row} >= RD_STREAM_ROW, RD_STREAM_BYTES, rd_one,
#if RD_W > 1
  rd_block
#else
  0
#endif
}};

/* the entry points of this kernel, run by the shared driver (robodyn_shim) */
CASADI_SYMBOL_EXPORT const rd_table* rd_kernel_table(void) {{ return &rd_kernel; }}
"""

#: the shared driver: one library per compiler, Python and machine (``robodyn_shim_<hash>.so``
#: in the kernel cache, built on first use, model- and kernel-independent), which runs any
#: kernel library through its table (:data:`_TABLE`): single samples, batches on persistent
#: worker threads, and the Python-object entries (buffer protocol). Kernels are plain C
#: without ``Python.h`` and without this text: both cost compile time in every kernel.
_SHIM = r"""
/* ---- robodyn shared driver (fixed text) ---- */
#if defined(__linux__)
#define _GNU_SOURCE  /* POSIX 2008 and sched_getcpu, pthread_setaffinity_np (rd_pool_steer) */
#else
#define _POSIX_C_SOURCE 200809L
#endif
#ifdef RD_WITH_PYTHON
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#endif
#include <pthread.h>
#include <sched.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define RD_EXPORT __attribute__((visibility("default")))
""" + _TABLE + r"""
#define RD_NONFINITE 2
#define RD_UNSUPPORTED (-2)   /* a table this driver cannot run (another layout, too many signals) */
#define RD_MAX_THREADS 64
#define RD_MAX_IO 32          /* inputs, and outputs, of one kernel */
#define RD_MAX_LANES 16
/* a worker that has finished a batch stays awake this long (ns) before it sleeps: the next
   batch of a loop finds it running (waking a sleeping thread costs tens of microseconds on a
   virtual machine, and the scheduler may place the woken worker on the caller's own core while
   the other one is busy). While it waits it yields its core to any other runnable thread
   (sched_yield): awake, but taking no time from other work. */
#define RD_SPIN_NS @SPIN_NS@LL

RD_EXPORT const char rd_cpu_level[] = "@LEVEL_MARK@";

static long long rd_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void rd_relax(void) {
#if defined(__x86_64__) || defined(__i386__)
  __asm__ volatile("pause" ::: "memory");
#elif defined(__aarch64__)
  __asm__ volatile("yield" ::: "memory");
#else
  __asm__ volatile("" ::: "memory");
#endif
}

/* one poll of a waiting loop: a few pauses, then (after the first polls) a yield of the core to
   any other runnable thread, the one being waited for included when it shares this core */
static void rd_wait_step(int i) {
  if (i < 64) { int k; for (k = 0; k < 8; ++k) rd_relax(); }
  else sched_yield();
}

/* The pool's mutex is held for a few instructions at a time: a thread that finds it taken
   polls a while (RD_LOCK_SPINS) before it sleeps, since being woken from a futex costs more
   than the whole wait (scheduler latency) */
#define RD_LOCK_SPINS 200
static void rd_lock(pthread_mutex_t* m) {
  int i;
  for (i = 0; i < RD_LOCK_SPINS; ++i) {
    if (!pthread_mutex_trylock(m)) return;
    rd_wait_step(i);
  }
  pthread_mutex_lock(m);
}

/* 1 when this driver can run the kernel of table t */
RD_EXPORT int rd_t_accepts(const rd_table* t) {
  return t && t->abi == RD_TABLE_ABI && t->n_in >= 1 && t->n_in <= RD_MAX_IO && t->n_out >= 1
         && t->n_out <= RD_MAX_IO && t->lanes >= 1 && t->lanes <= RD_MAX_LANES && t->one
         && (t->lanes == 1 || t->block);
}

/* One sample: in[n_in] inputs, out[n_out] outputs. Returns a status code. */
RD_EXPORT int rd_t_single(const rd_table* t, const double* const* in, double* const* out) {
  if (!rd_t_accepts(t)) return RD_UNSUPPORTED;
  return t->one(in, out);
}

/* A counter on a cache line of its own (the threads claim chunks from it) */
typedef struct { long long v; char pad[56]; } rd_counter;

/* Work shared by the threads of one batch. The chunks (whole blocks of `lanes` samples,
   counted from sample 0, so that every sample goes through the same path, block or
   remainder, whatever the number of threads: the results do not depend on it) are split into
   one contiguous home range per thread, claimed in order from an atomic counter per range: a
   thread takes the chunks of its own range first (the same samples as in the previous call of
   the same size: its cache holds their outputs, no line moves between the cores), then those
   left in the others' ranges, so that a thread kept off its core by other processes does not
   hold the batch. */
typedef struct {
  const rd_table* t;
  long long n, chunk;
  int n_threads, stream;
  const double* const* in;
  const long long* stride;
  double* const* out;
  long long t0;                       /* start of the batch (ns) */
  rd_counter stop_at;                 /* the smallest failing sample found so far (n: none) */
  rd_counter next[RD_MAX_THREADS];    /* next chunk of each home range */
  long long end[RD_MAX_THREADS];      /* one past the last chunk of each home range */
} rd_shared;

typedef struct {
  rd_shared* sh;
  int id, status;
  long long bad;                      /* first sample of this thread that failed (status != 0) */
  long long started, finished, done;  /* ns after the start of the batch; samples evaluated */
  char pad[16];
} rd_job;

/* sample i on the scalar path: its status */
static int rd_sample(const rd_shared* sh, long long i) {
  const rd_table* t = sh->t;
  const double* in[RD_MAX_IO];
  double* out[RD_MAX_IO];
  int k;
  for (k = 0; k < t->n_in; ++k) in[k] = sh->in[k] + i * sh->stride[k];
  for (k = 0; k < t->n_out; ++k) out[k] = sh->out[k] + i * t->out_size[k];
  return t->one(in, out);
}

/* Streaming stores (x86-64: SSE2's, in the baseline). A block's rows of one output are
   consecutive in memory; they are staged in L1 at the offset of their destination within its
   cache line, and every line the staged rows fill whole goes to memory with non-temporal
   stores (no read of the line before it is written, no eviction of the caches' contents). The
   part of a line at the end of a block stays staged until the next block has filled the line:
   a line written in part with streaming stores, the rest much later, leaves the processor's
   write-combining buffers half full and costs a read-modify-write in memory (measured on the
   Panda's mass matrix at 4 lanes, 49 doubles per row: 190-230 ns per sample with each block
   streamed on its own, 90-130 ns with this carry). Lines shared with rows outside the chunk
   (its first and last) are written with plain stores. */
#if defined(__x86_64__)
#include <emmintrin.h>
#define RD_STREAMING 1
static void rd_stream_line(char* dst, const char* src) {
  _mm_stream_pd((double*)dst, _mm_load_pd((const double*)src));
  _mm_stream_pd((double*)(dst + 16), _mm_load_pd((const double*)(src + 16)));
  _mm_stream_pd((double*)(dst + 32), _mm_load_pd((const double*)(src + 32)));
  _mm_stream_pd((double*)(dst + 48), _mm_load_pd((const double*)(src + 48)));
}
static void rd_stream_fence(void) { _mm_sfence(); }
#else
#define RD_STREAMING 0
static void rd_stream_line(char* dst, const char* src) { memcpy(dst, src, 64); }
static void rd_stream_fence(void) {}
#endif

/* one output's staged rows: stage byte j belongs at address line + j (line: 64-byte aligned);
   bytes [lo, hi) are staged and not yet written (hi < 64 between blocks) */
typedef struct { char* stage; char* line; long long lo, hi; } rd_staged;

/* writes the staged bytes that fill whole lines (streamed) or that cannot wait (flush: all) */
static void rd_drain(rd_staged* s, int flush) {
  long long whole = s->hi / 64 * 64, j;
  for (j = 0; j < whole; j += 64) {
    if (s->lo <= j) rd_stream_line(s->line + j, s->stage + j);
    else if (s->lo < j + 64) memcpy(s->line + s->lo, s->stage + s->lo, (size_t)(j + 64 - s->lo));
  }
  if (flush) {
    long long from = s->lo > whole ? s->lo : whole;
    if (s->hi > from) memcpy(s->line + from, s->stage + from, (size_t)(s->hi - from));
    s->line = 0;
    return;
  }
  if (whole > 0) {  /* the partial last line moves to the front: the next block completes it */
    memmove(s->stage, s->stage + whole, (size_t)(s->hi - whole));
    s->line += whole;
    s->lo = s->lo > whole ? s->lo - whole : 0;
    s->hi -= whole;
  }
}

/* samples [start, stop) of one chunk; the first failing sample in *bad, its status returned */
static int rd_range(const rd_shared* sh, long long start, long long stop, long long* bad) {
  const rd_table* t = sh->t;
  const int W = t->lanes, nin = t->n_in, nout = t->n_out;
  long long i = start;
  int status, k, l;
  if (W > 1) {
    /* blocks of W samples in the vector code; a block with a non-finite output is evaluated
       again on the scalar path, which names the failing sample */
    /* sized for this kernel (C99 arrays of variable length), not for the largest one the
       driver accepts (32 signals x 16 lanes: 20 KiB of stack, which with the vector code's own
       frame overflowed a thread started with threading.stack_size(64 KiB)) */
    const int nip = nin * W, nop = nout * W;
    const double* ip[nip];
    double* op[nop];
    long long step_ip[nip], step_op[nop];
    rd_staged staged[nout];
    char* area = 0;
    int j, stream = sh->stream;
    if (stream) {  /* each output's stage: a partial line, one block's rows, the line they end in */
      long long bytes = 0;
      for (k = 0; k < nout; ++k) bytes += (W * t->out_size[k] * 8 + 191) / 64 * 64;
      if (posix_memalign((void**)&area, 64, (size_t)bytes)) { area = 0; stream = 0; }
      for (k = 0, bytes = 0; stream && k < nout; ++k) {
        staged[k].stage = area + bytes; staged[k].line = 0;
        bytes += (W * t->out_size[k] * 8 + 191) / 64 * 64;
      }
    }
    for (k = 0; k < nin; ++k)
      for (l = 0; l < W; ++l) {
        ip[k * W + l] = sh->in[k] + (i + l) * sh->stride[k];
        step_ip[k * W + l] = W * sh->stride[k];
      }
    for (k = 0; k < nout; ++k)
      for (l = 0; l < W; ++l) {
        op[k * W + l] = sh->out[k] + (i + l) * t->out_size[k];
        step_op[k * W + l] = W * t->out_size[k];
      }
    for (; i + W <= stop; i += W) {
      int ok;
      if (stream) {
        double* sp[nop];
        for (k = 0; k < nout; ++k) {
          rd_staged* s = &staged[k];
          char* dst = (char*)op[k * W];
          if (!s->line) {  /* a fresh stage: the rows begin at their offset within the line */
            s->lo = s->hi = (long long)((unsigned long long)dst % 64);
            s->line = dst - s->hi;
          }
          for (l = 0; l < W; ++l) sp[k * W + l] = (double*)(s->stage + s->hi) + l * t->out_size[k];
        }
        ok = t->block(ip, sp);
        for (k = 0; k < nout; ++k) {
          /* a failing block: the rows staged before it written (plain stores: less than a
             line), its own evaluated again below, straight into their rows */
          if (ok) staged[k].hi += W * t->out_size[k] * 8;
          rd_drain(&staged[k], !ok);
        }
      } else
        ok = t->block(ip, op);
      if (!ok) {
        for (l = 0; l < W; ++l) {
          status = rd_sample(sh, i + l);
          if (status) { *bad = i + l; free(area); return status; }
        }
      }
      /* the next block's pointers: flat loops (vectorised) */
      for (j = 0; j < nip; ++j) ip[j] += step_ip[j];
      for (j = 0; j < nop; ++j) op[j] += step_op[j];
    }
    if (stream)
      for (k = 0; k < nout; ++k) if (staged[k].line) rd_drain(&staged[k], 1);
    free(area);
  }
  for (; i < stop; ++i) {  /* the remainder (all samples of a kernel without a block function) */
    status = rd_sample(sh, i);
    if (status) { *bad = i; return status; }
  }
  return 0;
}

/* One thread's share: its home range, then what is left of the others' */
static void rd_work(rd_job* job) {
  rd_shared* sh = job->sh;
  int T = sh->n_threads, k;
  /* the caller's home range is the last one: the end of the arrays is what its core read or
     wrote last (NumPy made the inputs there, or an earlier call went through them), so that is
     what its cache holds; worker id j has range j - 1 */
  int home = (job->id + T - 1) % T;
  long long done = 0;
  job->started = rd_now() - sh->t0;
  for (k = 0; k < T; ++k) {
    int u = (home + k) % T;
    for (;;) {
      long long c = __atomic_fetch_add(&sh->next[u].v, 1, __ATOMIC_RELAXED), start, stop, bad = -1, seen;
      int status;
      if (c >= sh->end[u]) break;
      start = c * sh->chunk;
      /* the chunks of a range are claimed in order: the rest of this one lies beyond a failure */
      if (start > __atomic_load_n(&sh->stop_at.v, __ATOMIC_RELAXED)) break;
      stop = start + sh->chunk < sh->n ? start + sh->chunk : sh->n;
      status = rd_range(sh, start, stop, &bad);
      done += (status ? bad : stop) - start;
      if (status) {
        /* samples after the smallest failure found by any thread need not be evaluated; those
           before it must be, in every range: this thread goes on with the other ranges (a
           worker may never come, the caller always does), the rest of this one lies beyond */
        if (!job->status || bad < job->bad) { job->status = status; job->bad = bad; }
        seen = __atomic_load_n(&sh->stop_at.v, __ATOMIC_RELAXED);
        while (bad < seen && !__atomic_compare_exchange_n(&sh->stop_at.v, &seen, bad, 0, __ATOMIC_RELAXED,
                                                            __ATOMIC_RELAXED)) {}
        break;
      }
    }
  }
  if (sh->stream) rd_stream_fence();  /* this thread's streamed rows visible before it reports */
  job->done = done;
  job->finished = rd_now() - sh->t0;
}

static void* rd_thread(void* p) { rd_work((rd_job*)p); return 0; }

/* Persistent workers: started by the first batch that asks for more than one thread, shared by
   every kernel of the process, parked between batches (after RD_SPIN_NS awake). One batch at a
   time uses them (a concurrent batch from another Python thread starts threads of its own); a
   forked child starts afresh. */
static pthread_mutex_t rd_pool_use = PTHREAD_MUTEX_INITIALIZER;  /* held by the batch using the pool */
static pthread_mutex_t rd_pool_m = PTHREAD_MUTEX_INITIALIZER;    /* guards the fields below */
static pthread_cond_t rd_pool_go = PTHREAD_COND_INITIALIZER, rd_pool_done = PTHREAD_COND_INITIALIZER;
static int rd_pool_size = 0;       /* workers started (ids 1..rd_pool_size) */
static long long rd_pool_gen = 0;  /* batches handed to the pool so far (read unlocked by spinning workers) */
static int rd_pool_want = 0;       /* threads of the current batch, the caller included */
static int rd_pool_busy = 0;       /* pool workers inside the current batch (read unlocked by the caller) */
static int rd_pool_closed = 1;     /* the current batch takes no more workers */
static int rd_pool_sleepers = 0;   /* workers waiting on rd_pool_go */
static int rd_pool_waiting = 0;    /* the caller waits on rd_pool_done */
static rd_job* rd_pool_jobs = 0;
static int rd_pool_forked = 0;
static long long rd_pool_born[RD_MAX_THREADS];  /* rd_pool_gen when worker id was started */
static pthread_t rd_pool_thread[RD_MAX_THREADS];  /* worker id's thread */
#if defined(__linux__)
static cpu_set_t rd_pool_home;                    /* the caller's CPUs at the last rd_pool_steer */
static int rd_pool_pinned[RD_MAX_THREADS];        /* worker id's CPUs narrowed by rd_pool_steer */
#endif
static long long rd_pool_steers = 0;              /* wake-ups steered so far (rd_t_pool_steers) */
static long long rd_last[3 * RD_MAX_THREADS + 2]; /* the last batch: threads, n, then per thread started, finished, done */

static void rd_pool_child(void) {  /* after fork: no workers in the child */
  pthread_mutex_init(&rd_pool_use, 0); pthread_mutex_init(&rd_pool_m, 0);
  pthread_cond_init(&rd_pool_go, 0); pthread_cond_init(&rd_pool_done, 0);
  rd_pool_size = 0; rd_pool_want = 0; rd_pool_busy = 0; rd_pool_closed = 1; rd_pool_sleepers = 0;
  rd_pool_waiting = 0;
#if defined(__linux__)
  memset(rd_pool_pinned, 0, sizeof rd_pool_pinned);
#endif
}

static void* rd_pool_main(void* p) {
  int id = (int)(long long)p;
  long long seen;
  rd_lock(&rd_pool_m);
  seen = rd_pool_born[id];  /* a batch handed out after its start is one it takes part in */
  for (;;) {
    if (rd_pool_gen == seen) {
      long long until = rd_now() + RD_SPIN_NS;
      int i = 0;
      pthread_mutex_unlock(&rd_pool_m);
      while (__atomic_load_n(&rd_pool_gen, __ATOMIC_ACQUIRE) == seen && rd_now() < until) rd_wait_step(i++);
      rd_lock(&rd_pool_m);
      while (rd_pool_gen == seen) {
        ++rd_pool_sleepers;
        pthread_cond_wait(&rd_pool_go, &rd_pool_m);
        --rd_pool_sleepers;
      }
    }
    seen = rd_pool_gen;
#if defined(__linux__)
    if (rd_pool_pinned[id]) {
      /* woken on another CPU than the caller's: the caller's CPUs again, so that the scheduler
         may move it when the caller moves onto its CPU (it stays where it runs now) */
      cpu_set_t home = rd_pool_home;
      rd_pool_pinned[id] = 0;
      pthread_mutex_unlock(&rd_pool_m);
      pthread_setaffinity_np(pthread_self(), sizeof home, &home);
      rd_lock(&rd_pool_m);
    }
#endif
    /* a worker woken after the caller has finished the batch stays out (the batch and its
       jobs may be gone): the caller never waits for a worker that another process keeps off
       the CPU and that would find no work left */
    if (id < rd_pool_want && !rd_pool_closed) {
      rd_job* job = &rd_pool_jobs[id];
      __atomic_store_n(&rd_pool_busy, rd_pool_busy + 1, __ATOMIC_RELAXED);
      pthread_mutex_unlock(&rd_pool_m);
      rd_work(job);
      rd_lock(&rd_pool_m);
      __atomic_store_n(&rd_pool_busy, rd_pool_busy - 1, __ATOMIC_RELEASE);
      if (rd_pool_busy == 0 && rd_pool_waiting) pthread_cond_signal(&rd_pool_done);
    }
  }
  return 0;
}

/* Before sleeping workers are woken: a woken thread may be queued on the CPU of the thread that
   woke it (Linux's wake-affine placement), where it waits until the caller has finished the
   batch alone (on this virtual machine, 30 of 40 two-thread calls of 10^4 samples after a
   10 ms pause ran without their worker). The workers' CPUs: the caller's, without the one it
   runs on now (when that leaves any), until each has woken (rd_pool_main gives it the caller's
   CPUs back); a caller allowed one CPU only gets its workers on that CPU (else they would keep
   the CPUs an earlier steering or their creation gave them, outside the caller's mask: e.g. the
   core a process left to a control loop after the pool had started). Called with rd_pool_m held. */
static void rd_pool_steer(void) {
#if defined(__linux__)
  cpu_set_t mask;
  int cpu = sched_getcpu(), k;
  if (cpu < 0 || cpu >= CPU_SETSIZE || pthread_getaffinity_np(pthread_self(), sizeof mask, &mask)) return;
  rd_pool_home = mask;
  CPU_CLR(cpu, &mask);
  if (CPU_COUNT(&mask) == 0) {  /* one CPU: the workers share it (nothing to give back on waking) */
    for (k = 1; k <= rd_pool_size; ++k) {
      pthread_setaffinity_np(rd_pool_thread[k], sizeof rd_pool_home, &rd_pool_home);
      rd_pool_pinned[k] = 0;
    }
    return;
  }
  for (k = 1; k <= rd_pool_size; ++k)
    rd_pool_pinned[k] = pthread_setaffinity_np(rd_pool_thread[k], sizeof mask, &mask) == 0;
  ++rd_pool_steers;
#endif
}

/* how many wake-ups of sleeping workers were steered off the caller's CPU (for the tests) */
RD_EXPORT long long rd_t_pool_steers(void) {
  long long n;
  rd_lock(&rd_pool_m);
  n = rd_pool_steers;
  pthread_mutex_unlock(&rd_pool_m);
  return n;
}

/* jobs[0] on this thread, jobs[1..n_threads-1] on the pool; 0 when the pool is busy */
static int rd_pool_run(rd_job* jobs, int n_threads) {
  pthread_attr_t attr;
  if (pthread_mutex_trylock(&rd_pool_use)) return 0;
  rd_lock(&rd_pool_m);
  if (!rd_pool_forked) rd_pool_forked = pthread_atfork(0, 0, rd_pool_child) == 0 ? 1 : -1;
  pthread_attr_init(&attr);
  pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
  while (rd_pool_size < n_threads - 1) {
    pthread_t th;
    rd_pool_born[rd_pool_size + 1] = rd_pool_gen;
    if (pthread_create(&th, &attr, rd_pool_main, (void*)(long long)(rd_pool_size + 1))) break;
    rd_pool_thread[++rd_pool_size] = th;
  }
  pthread_attr_destroy(&attr);
  /* a worker that could not be started: the others do its share (they take what is left) */
  rd_pool_want = n_threads <= rd_pool_size + 1 ? n_threads : rd_pool_size + 1;
  rd_pool_closed = 0;
  rd_pool_jobs = jobs;
  __atomic_store_n(&rd_pool_gen, rd_pool_gen + 1, __ATOMIC_RELEASE);
  if (rd_pool_sleepers) { rd_pool_steer(); pthread_cond_broadcast(&rd_pool_go); }
  pthread_mutex_unlock(&rd_pool_m);
  rd_work(&jobs[0]);  /* returns when no chunk is left to claim */
  rd_lock(&rd_pool_m);
  rd_pool_closed = 1;   /* late workers stay out; those inside finish their chunks */
  if (rd_pool_busy > 0) {  /* their last chunk: a short wait, awake */
    long long until = rd_now() + RD_SPIN_NS;
    int i = 0;
    pthread_mutex_unlock(&rd_pool_m);
    while (__atomic_load_n(&rd_pool_busy, __ATOMIC_ACQUIRE) > 0 && rd_now() < until) rd_wait_step(i++);
    rd_lock(&rd_pool_m);
    rd_pool_waiting = 1;
    while (rd_pool_busy > 0) pthread_cond_wait(&rd_pool_done, &rd_pool_m);
    rd_pool_waiting = 0;
  }
  rd_pool_jobs = 0;
  pthread_mutex_unlock(&rd_pool_m);
  pthread_mutex_unlock(&rd_pool_use);
  return 1;
}

/* Evaluates n samples of the kernel of table t: input k of sample i at in[k] + i * stride[k]
   (stride 0 broadcasts one sample), output k at out[k] + i * out_size[k]. Returns the status
   of the first failing sample (0 when none failed) and stores its index in *first_bad
   (samples after a failure may be left unevaluated). The calling thread is one of the
   n_threads workers. */
RD_EXPORT int rd_t_batch(const rd_table* t, long long n, const double* const* in, const long long* stride,
                         double* const* out, int n_threads, long long* first_bad) {
  rd_shared sh;
  rd_job jobs[RD_MAX_THREADS];
  pthread_t threads[RD_MAX_THREADS];
  int k, started[RD_MAX_THREADS], best = -1;
  long long n_chunks;
  if (!rd_t_accepts(t)) return RD_UNSUPPORTED;
  if (n <= 0) return 0;  /* nothing to evaluate */
  if (n_threads < 1) n_threads = 1;
  if (n_threads > RD_MAX_THREADS) n_threads = RD_MAX_THREADS;
  if (n_threads > n) n_threads = (int)(n > 0 ? n : 1);
  sh.t = t; sh.n = n; sh.stop_at.v = n; sh.in = in; sh.stride = stride; sh.out = out;
  /* large results (beyond the caches, not read again soon) of wide rows (a mass matrix, not a
     torque vector: for short rows the staging costs more than it saves) are streamed */
  sh.stream = RD_STREAMING && t->lanes > 1 && t->wide && n * t->row * 8 >= t->stream_bytes;
  for (k = 0; sh.stream && k < t->n_out; ++k) sh.stream = (unsigned long long)out[k] % 8 == 0;
  /* about 64 chunks per thread (the last chunk bounds the wait for the slowest thread), at
     least 256 samples (few claims), whole blocks */
  sh.chunk = n_threads == 1 ? n : n / (64 * n_threads);
  if (sh.chunk < 256) sh.chunk = 256;
  sh.chunk = (sh.chunk + t->lanes - 1) / t->lanes * t->lanes;
  n_chunks = (n + sh.chunk - 1) / sh.chunk;
  if (n_threads > n_chunks) n_threads = (int)n_chunks;
  sh.n_threads = n_threads;
  for (k = 0; k < n_threads; ++k) {
    sh.next[k].v = n_chunks * k / n_threads;
    sh.end[k] = n_chunks * (k + 1) / n_threads;
    jobs[k].sh = &sh; jobs[k].id = k; jobs[k].status = 0; jobs[k].bad = -1;
    jobs[k].started = jobs[k].finished = -1; jobs[k].done = 0; started[k] = 0;
  }
  sh.t0 = rd_now();
  if (n_threads == 1) rd_work(&jobs[0]);
  else if (!rd_pool_run(jobs, n_threads)) {  /* the pool is busy with another batch: threads of our own */
    for (k = 1; k < n_threads; ++k) started[k] = pthread_create(&threads[k], 0, rd_thread, &jobs[k]) == 0;
    rd_work(&jobs[0]);  /* the caller works too (a thread that could not be started: the others do its share) */
    for (k = 1; k < n_threads; ++k) if (started[k]) pthread_join(threads[k], 0);
  }
  rd_last[0] = n_threads; rd_last[1] = n;  /* (a concurrent batch may mix its figures in: statistics only) */
  for (k = 0; k < n_threads; ++k) {
    rd_last[2 + 3 * k] = jobs[k].started; rd_last[3 + 3 * k] = jobs[k].finished; rd_last[4 + 3 * k] = jobs[k].done;
  }
  for (k = 0; k < n_threads; ++k)
    if (jobs[k].status && (best < 0 || jobs[k].bad < jobs[best].bad)) best = k;
  if (best < 0) return 0;
  if (first_bad) *first_bad = jobs[best].bad;
  return jobs[best].status;
}

/* The last batch's threads: out[0] threads, out[1] samples, then per thread the ns from the
   start of the batch to its first chunk (-1: it took no part) and to its end, and its samples */
RD_EXPORT int rd_t_last_batch(long long* out, int size) {
  int k;
  for (k = 0; k < size && k < 3 * RD_MAX_THREADS + 2; ++k) out[k] = rd_last[k];
  return (int)rd_last[0];
}

#ifdef RD_WITH_PYTHON
/* The Python-object entries (buffer protocol): no pointer extraction in Python. Each is a
   builtin whose self is a capsule holding the kernel's table. */
static int rd_buf(PyObject* o, Py_buffer* b, Py_ssize_t n, int out) {
  if (PyObject_GetBuffer(o, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (out ? PyBUF_WRITABLE : 0))) {
    PyErr_Clear(); return -1;
  }
  if ((!out && b->ndim != 1) || b->len != n * (Py_ssize_t)sizeof(double) || !b->format
      || b->format[0] != 'd' || b->format[1] != 0) { PyBuffer_Release(b); return -1; }
  return 0;
}

/* 1 when the bytes of an output (buffers nin..n-1) meet those of an input or of another output
   (all C-contiguous): the kernel would read inputs it has overwritten, or two outputs would hold
   one's numbers; the general path copies such inputs and refuses such outputs */
static int rd_overlap(const Py_buffer* b, int nin, int n) {
  int i, j;
  for (i = nin; i < n; ++i)
    for (j = 0; j < i; ++j) {
      const char *a0 = (const char*)b[i].buf, *a1 = a0 + b[i].len, *c0 = (const char*)b[j].buf, *c1 = c0 + b[j].len;
      if (a0 < c1 && c0 < a1) return 1;
    }
  return 0;
}

/* kernel(in_1, ..., in_NIN, out_1, ..., out_NOUT) -> True when evaluated, False when the
   arguments need the general path (or the evaluation failed: the general path evaluates again
   and raises the error). Inputs: one sample each (1-d); outputs: one sample each. Called with
   the GIL held; one sample is too little work to release it. */
static PyObject* rd_py_call(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  const rd_table* t = (const rd_table*)PyCapsule_GetPointer(self, 0);
  Py_buffer b[2 * RD_MAX_IO];
  const double* in[RD_MAX_IO];
  double* out[RD_MAX_IO];
  int k, got = 0, status = -1, nin = t->n_in;
  if (nargs != nin + t->n_out) { Py_RETURN_FALSE; }
  for (k = 0; k < nargs; ++k) {
    int is_out = k >= nin;
    if (rd_buf(args[k], &b[k], is_out ? t->out_size[k - nin] : t->in_size[k], is_out)) goto done;
    got = k + 1;
    if (is_out) out[k - nin] = (double*)b[k].buf; else in[k] = (const double*)b[k].buf;
  }
  if (rd_overlap(b, nin, got)) goto done;
  status = t->one(in, out);
done:
  for (k = 0; k < got; ++k) PyBuffer_Release(&b[k]);
  if (status == 0) { Py_RETURN_TRUE; }
  Py_RETURN_FALSE;
}

/* batch(in_1, ..., in_NIN, out_1, ..., out_NOUT, n, threads) -> True when evaluated, False
   otherwise (arguments that need the general path, or a failed evaluation: the general path
   evaluates again and raises). Each input is a C-contiguous float64 buffer of one sample
   (broadcast) or of n samples, each output one of n samples; the GIL is released while the
   samples are evaluated. */
static PyObject* rd_py_batch(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  const rd_table* t = (const rd_table*)PyCapsule_GetPointer(self, 0);
  Py_buffer b[2 * RD_MAX_IO];
  const double* in[RD_MAX_IO];
  double* out[RD_MAX_IO];
  long long stride[RD_MAX_IO];
  long long n, first_bad = -1;
  int k, got = 0, ok = 0, threads, status = 0, nin = t->n_in, nout = t->n_out;
  if (nargs != nin + nout + 2) { Py_RETURN_FALSE; }
  n = PyLong_AsLongLong(args[nin + nout]);
  threads = (int)PyLong_AsLong(args[nin + nout + 1]);
  if (PyErr_Occurred()) { PyErr_Clear(); Py_RETURN_FALSE; }
  for (k = 0; k < nin; ++k) {
    if (PyObject_GetBuffer(args[k], &b[k], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT)) { PyErr_Clear(); goto done; }
    got = k + 1;
    if (!b[k].format || b[k].format[0] != 'd' || b[k].format[1] != 0) goto done;
    if (b[k].len == t->in_size[k] * (Py_ssize_t)sizeof(double)) stride[k] = 0;
    else if (b[k].len == n * t->in_size[k] * (Py_ssize_t)sizeof(double)) stride[k] = t->in_size[k];
    else goto done;
    in[k] = (const double*)b[k].buf;
  }
  for (k = 0; k < nout; ++k) {
    if (rd_buf(args[nin + k], &b[nin + k], n * t->out_size[k], 1)) goto done;
    got = nin + k + 1;
    out[k] = (double*)b[nin + k].buf;
  }
  if (rd_overlap(b, nin, got)) goto done;
  Py_BEGIN_ALLOW_THREADS
  status = rd_t_batch(t, n, in, stride, out, threads, &first_bad);
  Py_END_ALLOW_THREADS
  ok = status == 0;
done:
  for (k = 0; k < got; ++k) PyBuffer_Release(&b[k]);
  if (!ok) { Py_RETURN_FALSE; }
  Py_RETURN_TRUE;
}

static PyMethodDef rd_py_call_def = {"rd_call", (PyCFunction)(void (*)(void))rd_py_call, METH_FASTCALL,
                                     "robodyn kernel single call"};
static PyMethodDef rd_py_batch_def = {"rd_batch", (PyCFunction)(void (*)(void))rd_py_batch, METH_FASTCALL,
                                      "robodyn kernel batch call"};

static PyObject* rd_py_entry(PyMethodDef* def, const rd_table* t) {
  PyObject *cap, *fn;
  if (!rd_t_accepts(t)) { PyErr_SetString(PyExc_ValueError, "robodyn: a kernel table this driver cannot run"); return 0; }
  cap = PyCapsule_New((void*)t, 0, 0);
  if (!cap) return 0;
  fn = PyCFunction_New(def, cap);
  Py_DECREF(cap);
  return fn;
}

/* Python callables for the single-call and the batch path of a kernel (through ctypes.PyDLL) */
RD_EXPORT PyObject* rd_py_call_entry(const rd_table* t) { return rd_py_entry(&rd_py_call_def, t); }
RD_EXPORT PyObject* rd_py_batch_entry(const rd_table* t) { return rd_py_entry(&rd_py_batch_def, t); }
#endif
"""
#: how long a worker stays awake after a batch (:data:`_SHIM`), in ns (yielding its core meanwhile)
SPIN_NS = 1_000_000


@lru_cache(maxsize=None)
def compiler() -> tuple[str, str] | None:
    """``(command, identity)`` of the C compiler (``$CC``, which may hold a launcher such as
    ``ccache gcc``, or ``cc``), or ``None`` if there is none."""
    words = shlex.split(os.environ.get("CC", "cc")) or ["cc"]  # e.g. CC="ccache gcc"
    path = shutil.which(words[0])
    if path is None:
        return None
    try:
        ver = subprocess.run([path, *words[1:], "--version"], capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    if ver.returncode != 0:
        return None
    return shlex.join([path, *words[1:]]), (ver.stdout.strip().splitlines() or [path])[0]


def cache_dir() -> Path:
    """The kernel cache: ``$ROBODYN_CACHE_DIR``, else ``$XDG_CACHE_HOME/robodyn``, else ``~/.cache/robodyn``."""
    env = os.environ.get("ROBODYN_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "robodyn"
    return base / "kernels"


def c_source(fn: ca.Function, *, extra_driver: str = "", level: str | None = None) -> str:
    """C source of ``fn`` with the batch driver appended (any number of inputs and outputs).

    ``extra_driver`` is more C text appended after the driver (e.g. the rollout loop of
    :mod:`robodyn.kernels.rollout`), which may call the driver's static helpers; its author
    puts a hash of it into the fingerprint (this module's hash does not cover it).
    ``level`` is the CPU level (:func:`robodyn.kernels.simd.cpu_level` by default): above the
    baseline, the source holds the block function ``rd_block`` of
    :func:`robodyn.kernels.simd.block_source` (``RD_W`` samples per call), which the shared
    driver's ``rd_t_batch`` runs over whole blocks, the remainder on the scalar code. The level is written into
    the library (``rd_cpu_level``, checked before it is loaded).

    Raises
    ------
    KernelBuildError
        ``fn`` has no input or no output (a kernel has at least one of each).
    """
    scalar, simd = _source_parts(fn, extra_driver, level)
    return scalar[0] + simd + scalar[1]


_LEVEL_MARK = "robodyn-cpu-level:"  # + the level: a string in every library (rd_cpu_level)


def level_mark(level: str) -> str:
    """The C line that marks a library with its CPU level (checked before it is loaded)."""
    return f'CASADI_SYMBOL_EXPORT const char rd_cpu_level[] = "{_LEVEL_MARK}{level}";\n'


def _source_parts(fn: ca.Function, extra_driver: str, level: str | None) -> tuple[tuple[str, str], str]:
    """((the scalar code, the driver), the vector code between them) of :func:`c_source`."""
    if fn.n_in() < 1 or fn.n_out() < 1:
        raise KernelBuildError(f"kernel {fn.name()}: needs at least one input and one output")
    driver = _DRIVER.format(
        fn=fn.name(), n_in=fn.n_in(), n_out=fn.n_out(), stream_bytes=STREAM_BYTES, stream_row=STREAM_ROW,
        row=sum(fn.nnz_out(k) for k in range(fn.n_out())),
        in_sizes=", ".join(str(fn.nnz_in(k)) for k in range(fn.n_in())),
        out_sizes=", ".join(str(fn.nnz_out(k)) for k in range(fn.n_out())),
    )
    if level is None:
        level = _simd.cpu_level()
    lanes = _simd.LANES[level]
    # the scalar path (single calls, a batch's remainder): robodyn's own code from the SX
    # instruction list, in pieces (simd.scalar_source), else CasADi's code
    scalar = _simd.scalar_source(fn) if _OWN_SCALAR else None
    if scalar is not None:
        code = _simd.SCALAR_MATH + "\n" + scalar + "\n" + _SCALAR_ENTRY.format(fn=fn.name())
    else:
        cg = ca.CodeGenerator(
            "rd_kernel.c",
            {"with_header": False, "casadi_real": "double", "casadi_int": "long long int", "verbose": False},
        )
        cg.add(fn)
        code = cg.dump()
    block = _simd.block_source(fn, lanes) if lanes > 1 else None
    if block is None:
        lanes = 1
        if _simd.LANES[level] > 1:
            log.info("kernel %s: no vector code (an operation the generator does not know); scalar path", fn.name())
    header = ""  # plain C: the Python-object entries are the shared driver's (_SHIM)
    simd = f"\n#define RD_W {lanes}\n#define RD_SIN_COS_RANGE {_simd.SIN_COS_RANGE!r}\n"
    if block is not None:
        simd += _simd.VECTOR_MATH + "\n" + block + "\n"
    simd += level_mark(level) + "CASADI_SYMBOL_EXPORT int rd_lanes(void) { return RD_W; }\n"
    return (header + code, driver + extra_driver), simd


@lru_cache(maxsize=None)
def python_include() -> str | None:
    """The folder holding ``Python.h`` (enables the fast single-call entry), or ``None``."""
    inc = sysconfig.get_paths().get("include")
    return inc if inc and (Path(inc) / "Python.h").exists() else None


def _machine_tag() -> str:
    return f"{sys.platform}-{platform.machine()}"


def code_sources() -> list[Path]:
    """The robodyn sources that shape generated code: every module of ``graphs/`` (the registry
    included) and ``extensions/``, the model modules that feed the graphs (``model/``), this
    driver and the vector-code generator (``kernels/simd.py``). Closed-form models add theirs to their fingerprint (``closed_form.numeric``)."""
    root = Path(__file__).resolve().parent.parent
    files = [p for folder in ("graphs", "extensions", "model") for p in (root / folder).rglob("*.py")]
    return sorted(files) + [Path(__file__).resolve(), Path(_simd.__file__).resolve()]


@lru_cache(maxsize=None)
def code_version() -> str:
    """Hash of :func:`code_sources` (their paths relative to the package, and their bytes)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in code_sources():
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


#: results of a batch of at least this many bytes are written with non-temporal (streaming)
#: stores: beyond the caches of both cores (a result of that size is not read again soon)
STREAM_BYTES = 4 << 20
#: ... when a sample's results hold at least this many doubles (wide rows)
STREAM_ROW = 32
_OWN_SCALAR = True  # the scalar path from robodyn's generator (simd.scalar_source), not CasADi's C code
_LARGE_SOURCE = 150_000  # characters; larger kernels compile at -O1 (4x faster to build, ~same speed)

#: CasADi's entry points over robodyn's scalar code (the driver and the rollout loops call them)
_SCALAR_ENTRY = r"""
static int {fn}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {{
  *sz_arg = 0; *sz_res = 0; *sz_iw = 0; *sz_w = 0;
  return 0;
}}
static int {fn}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {{
  (void)iw; (void)w; (void)mem;
  rd_scalar(arg, res);
  return 0;
}}
"""


def _flags(source_size: int = 0, level: str | None = None) -> list[str]:
    """Compiler flags of a kernel library (plain C: no ``Python.h``, see :data:`_SHIM`)."""
    flags = list(CFLAGS) + list(_simd.level_flags(_simd.cpu_level() if level is None else level))
    if source_size > _LARGE_SOURCE:
        flags[flags.index("-O2")] = "-O1"
    return flags


def _shim_flags() -> list[str]:
    """Compiler flags of the shared driver: the baseline of the machine (no ``-march``: the
    driver's loops are not where the time goes), with ``Python.h`` where it is found."""
    # -O3: the per-block pointer loops vectorised (the driver is small: a fraction of a second)
    flags = ["-O3" if f == "-O2" else f for f in CFLAGS if f != "-ffp-contract=fast"]
    py_inc = python_include()
    if py_inc is not None:
        flags += ["-DRD_WITH_PYTHON", "-I" + py_inc]
    return flags


def shim_source() -> str:
    """C source of the shared driver (:data:`_SHIM`)."""
    return _SHIM.replace("@SPIN_NS@", str(SPIN_NS)).replace("@LEVEL_MARK@", _LEVEL_MARK + _SHIM_LEVEL)


_SHIM_LEVEL = "baseline"  # the shared driver's CPU level: the lowest of every family


def shim_name() -> str:
    """File name of the shared driver: a hash of its source, the compiler, its flags, the
    machine and Python (whose headers its Python-object entries are compiled against)."""
    cc = compiler()
    key = hashlib.sha256(
        "\0".join([shim_source(), cc[1] if cc else "none", " ".join(_shim_flags()), _machine_tag(), sys.version]).encode()
    ).hexdigest()[:32]
    return f"robodyn_shim_{key}.so"


def library_name(name: str, fingerprint: str) -> str:
    """File name of kernel ``name``'s library for a robot with the given content fingerprint.

    The name holds a hash of the kernel, the robot, robodyn's code generator, the compiler,
    the flags, the CPU level (:func:`robodyn.kernels.simd.cpu_level`), the machine, Python and
    CasADi: any change gives a new file.

    Raises
    ------
    ArgumentError
        ``$ROBODYN_CPU_LEVEL`` is malformed or above what this CPU runs.
    """
    cc = compiler()
    cc_id = cc[1] if cc else "none"
    level = _simd.cpu_level()
    key = hashlib.sha256(
        "\0".join(
            [name, fingerprint, code_version(), cc_id, " ".join(_flags(level=level)), level, _machine_tag(),
             sys.version, ca.__version__]
        ).encode()
    ).hexdigest()[:32]
    return f"{name}_{key}.so"


def library_path(name: str, fingerprint: str) -> Path:
    """Path of kernel ``name``'s library in the configured cache folder (:func:`cache_dir`)."""
    return cache_dir() / library_name(name, fingerprint)


def record_path(lib_path: Path) -> Path:
    """The integrity record beside a cached library: ``<library stem>.json``."""
    return lib_path.with_suffix(RECORD_SUFFIX)


# ---------------------------------------------------------------------------- integrity records
RECORD_SUFFIX = ".json"
_RECORD_FORMAT = "robodyn-kernel-library-2"


def _record_bytes(lib_name: str, blob: bytes, level: str) -> bytes:
    return json.dumps(
        {"format": _RECORD_FORMAT, "library": lib_name, "size": len(blob),
         "sha256": hashlib.sha256(blob).hexdigest(), "cpu_level": level},
        sort_keys=True,
    ).encode()


def check_library(lib_path: Path) -> str | None:
    """``None`` when the library matches its integrity record, else what is wrong (a phrase).

    The record holds the library's file name, size, SHA-256 and CPU level. Any mismatch, a
    missing or garbled record, and an empty, truncated or unreadable library are reported: such
    a file is never handed to the dynamic loader (a truncated library would crash the process
    with SIGBUS while it is being loaded). So is a library whose CPU level (in its record and in
    its bytes, ``rd_cpu_level``) is above this machine's :func:`robodyn.kernels.simd.cpu_level`
    (its code could stop the process with an illegal instruction), or of another family.
    """
    try:
        raw = record_path(lib_path).read_bytes()
    except FileNotFoundError:
        return "its integrity record is missing"
    except OSError as exc:
        return f"its integrity record cannot be read ({exc.strerror or exc})"
    try:
        rec = json.loads(raw)
        ok = (
            isinstance(rec, dict) and rec.get("format") == _RECORD_FORMAT
            and rec.get("library") == lib_path.name and type(rec.get("size")) is int
            and isinstance(rec.get("sha256"), str) and isinstance(rec.get("cpu_level"), str)
        )
    except ValueError:  # not JSON (UnicodeDecodeError included)
        ok = False
    if not ok:
        return "its integrity record is garbled"
    try:
        blob = lib_path.read_bytes()
    except OSError as exc:
        return f"it cannot be read ({exc.strerror or exc})"
    if not blob:
        return "it is empty"
    if len(blob) != rec["size"]:
        return f"it has {len(blob)} bytes, its record says {rec['size']}: truncated or overwritten"
    if hashlib.sha256(blob).hexdigest() != rec["sha256"]:
        return "its SHA-256 differs from its record: overwritten or corrupted"
    level = rec["cpu_level"]
    if (_LEVEL_MARK + level + "\0").encode() not in blob:
        return f"it was not built for the CPU level {level!r} its record names"
    here = _simd.cpu_level()
    if _simd.level_rank(level) < 0 or _simd.level_rank(level) > _simd.level_rank(here):
        return f"it was built for the CPU level {level!r}, which this machine does not run (its level: {here!r})"
    return None


# ---------------------------------------------------------------------------- cache folders
class _NoWritableFolder(KernelBuildError):
    """Neither the cache folder nor a private temporary folder can be written."""


class _Folders:
    """Where this process reads and writes kernel libraries.

    The configured folder (:func:`cache_dir`) when it can be written; once it is found
    unusable, a private temporary folder (created once, removed at exit) for new libraries.
    """

    def __init__(self) -> None:
        self.lock = threading.RLock()
        self.unusable: dict[Path, str] = {}  # configured folder -> why it cannot be written
        self.private: Path | None = None
        self.private_error: str | None = None

    def read_folders(self) -> list[Path]:
        folders = []
        configured = _configured()
        if isinstance(configured, Path):
            folders.append(configured)
        if self.private is not None:
            folders.append(self.private)
        return folders

    def write_folder(self) -> Path:
        """The folder new libraries go to (warns once when it is not the configured one)."""
        with self.lock:
            configured = _configured()
            if isinstance(configured, Path) and configured not in self.unusable:
                why = _why_unwritable(configured)
                if why is None:
                    return configured
                return self.mark_unusable(configured, why)
            if isinstance(configured, str) and configured not in self.unusable:
                return self.mark_unusable(configured, configured)
            return self._private_or_raise(configured)

    def mark_unusable(self, folder: Path | str, why: str) -> Path:
        """Record that ``folder`` cannot be written; the folder to use instead."""
        with self.lock:
            if folder == self.private:
                self.private, self.private_error = None, why
                return self._private_or_raise(_configured())
            first = folder not in self.unusable
            self.unusable[folder] = why
            private = self._private_or_raise(folder)
            if first:
                shown = folder if isinstance(folder, Path) else "(none)"
                warnings.warn(
                    KernelCacheWarning(
                        f"robodyn: the kernel cache folder {shown} cannot be used ({why}); compiled "
                        f"kernels go to a private temporary folder {private} for this process "
                        "(removed at exit). Set ROBODYN_CACHE_DIR to a writable folder to keep them."
                    ),
                    stacklevel=_user_stacklevel(),
                )
            return private

    def _private_or_raise(self, configured: Path | str) -> Path:
        if self.private is None and self.private_error is None:
            try:
                folder = Path(tempfile.mkdtemp(prefix="robodyn-kernels-"))
            except OSError as exc:  # no usable temporary folder either (FileNotFoundError included)
                where = Path(exc.filename).parent if exc.filename else None
                self.private_error = _describe(where, exc)
            else:
                atexit.register(shutil.rmtree, folder, ignore_errors=True)
                self.private = folder
        if self.private is not None:
            return self.private
        shown = configured if isinstance(configured, Path) else "(none)"
        raise _NoWritableFolder(
            f"no folder can hold compiled kernels: the cache folder {shown} "
            f"({self.unusable.get(configured, 'unusable')}) and a private temporary folder "
            f"({self.private_error})"
        )


def _configured() -> Path | str:
    """The configured cache folder, or a phrase saying why there is none."""
    try:
        return cache_dir()
    except RuntimeError as exc:  # Path.home() without $HOME or a passwd entry
        return f"no home folder: {exc}"


def _describe(folder: Path | None, exc: OSError) -> str:
    """Why writing into ``folder`` failed, in words: its first existing ancestor that is not a
    folder (``ROBODYN_CACHE_DIR`` set to a file, to ``/dev/null``), else the system's reason."""
    if folder is not None:
        for p in (folder, *folder.parents):
            if os.path.lexists(p):
                if not os.path.isdir(p):
                    return f"{p} exists and is not a folder"
                break
    return exc.strerror or str(exc)


def _why_unwritable(folder: Path) -> str | None:
    """``None`` when ``folder`` is, or was just made, a folder this process can write files in."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe_", dir=folder)
    except OSError as exc:
        return _describe(folder, exc)
    os.close(fd)
    try:
        os.unlink(probe)
    except OSError:
        pass
    return None


_folders = _Folders()


def _user_stacklevel() -> int:
    """``stacklevel`` for :func:`warnings.warn` that points at the first frame outside robodyn."""
    root = str(Path(__file__).resolve().parent.parent)
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename.startswith(root):
        frame, level = frame.f_back, level + 1
    return level


def find_library(name: str, fingerprint: str) -> tuple[Path | None, list[tuple[Path, str]]]:
    """A cached library of kernel ``name`` that matches its record (or ``None``), and the
    damaged candidates met on the way, each with what is wrong with it."""
    return _find(library_name(name, fingerprint))


def _find(file: str) -> tuple[Path | None, list[tuple[Path, str]]]:
    damaged = []
    for folder in _folders.read_folders():
        path = folder / file
        if not os.path.lexists(path):
            continue  # not built yet (a record alone is left to be replaced)
        why = check_library(path)
        if why is None:
            return path, damaged
        damaged.append((path, why))
    return None, damaged


def is_cached(name: str, fingerprint: str) -> bool:
    """Whether a library of kernel ``name`` and its record are on disk (not verified here)."""
    file = library_name(name, fingerprint)
    return any(
        os.path.exists(folder / file) and os.path.exists(record_path(folder / file))
        for folder in _folders.read_folders()
    )


# ---------------------------------------------------------------------------- compile and load
def kernel_library(
    name: str, fingerprint: str, make_function: Callable[[], ca.Function], *, extra_driver: str = ""
) -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    """The loaded library of kernel ``name``: from the cache when it is intact, else compiled.

    ``make_function`` builds the ``casadi.Function`` only when a library must be compiled;
    ``extra_driver`` is C text appended to its source (:func:`c_source`).
    A cached library is checked against its integrity record before it is loaded; a damaged
    one (and one the loader refuses) is rebuilt after one :class:`robodyn.KernelCacheWarning`.
    The shared driver that runs it (:func:`shim`) is loaded (or built) first.

    Raises
    ------
    KernelBuildError
        No compiler, compilation failed, a freshly built library cannot be loaded, or no folder
        at all can be written (a private subclass; ``rd.dynamics`` then falls back to CasADi's
        evaluator unless ``backend="compiled"`` was asked for).
    """
    if compiler() is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    accepts = shim()[0].rd_t_accepts
    return _load_or_build(
        library_name(name, fingerprint), name,
        lambda: compile_library(name, fingerprint, make_function, extra_driver=extra_driver),
        lambda path: _dlopen(path, accepts),
    )


def _load_or_build(file: str, name: str, build: Callable[[], Path], load: Callable[[Path], object]) -> Any:
    """``load`` of the intact cached ``file``, else of the one ``build`` makes (one warning
    when a damaged one is replaced)."""
    path, damaged = _find(file)
    if path is not None:
        try:
            return load(path)
        except OSError as exc:
            damaged.append((path, f"the loader refuses it: {exc}"))
    if damaged:
        where, why = damaged[0]
        warnings.warn(
            KernelCacheWarning(f"robodyn: the cached kernel library {where} is damaged ({why}); rebuilding it"),
            stacklevel=_user_stacklevel(),
        )
    fresh = build()
    try:
        return load(fresh)
    except OSError as exc:
        raise KernelBuildError(
            f"kernel {name}: the freshly compiled library {fresh} cannot be loaded ({exc}); if its "
            "folder is on a file system mounted noexec, set ROBODYN_CACHE_DIR to another folder"
        ) from None


_shim_lock = threading.Lock()
_shims: dict[str, tuple[ctypes.CDLL, ctypes.PyDLL]] = {}


def shim() -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    """The shared driver (:data:`_SHIM`), loaded without and with the GIL: from the cache, else
    compiled there (once per compiler, Python and machine; a fraction of a second).

    Raises
    ------
    KernelBuildError
        As :func:`kernel_library`.
    """
    file = shim_name()
    got = _shims.get(file)
    if got is not None:
        return got
    with _shim_lock:
        got = _shims.get(file)
        if got is None:
            got = _load_or_build(file, "robodyn_shim (the shared driver)", lambda: _compile_shim(file), _dlopen_shim)
            _shims[file] = got
    return got


def _compile_shim(file: str) -> Path:
    cc = compiler()
    if cc is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    src = shim_source()
    for _ in range(3):  # as compile_library
        folder = _folders.write_folder()
        try:
            return _compile_into(folder, file, "robodyn_shim", src, cc, _shim_flags(), _SHIM_LEVEL)
        except OSError as exc:
            _folders.mark_unusable(folder, _describe(folder, exc))
    raise _NoWritableFolder("the shared kernel driver: no folder could be written")  # pragma: no cover


def _dlopen_shim(path: Path) -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    lib = ctypes.CDLL(str(path))
    try:
        for nm in ("rd_t_accepts", "rd_t_single", "rd_t_batch", "rd_t_last_batch"):
            getattr(lib, nm)
    except AttributeError as exc:
        raise OSError(f"not the robodyn kernel driver: {exc}") from None
    lib.rd_t_accepts.argtypes = [ctypes.c_void_p]
    lib.rd_t_accepts.restype = ctypes.c_int
    lib.rd_t_last_batch.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.rd_t_last_batch.restype = ctypes.c_int
    return lib, ctypes.PyDLL(str(path))


def last_batch() -> tuple[tuple[float, float, int], ...]:
    """How the threads shared the process's last batch: per thread (the caller first), the
    seconds from the start of the batch to its first chunk (``nan``: it took no part, e.g. a
    worker kept off the CPU until the others had finished) and to its end, and its samples."""
    lib = shim()[0]
    buf = (ctypes.c_longlong * (3 * 64 + 2))()
    n_threads = lib.rd_t_last_batch(buf, len(buf))
    rows = []
    for k in range(n_threads):
        started, finished, done = buf[2 + 3 * k], buf[3 + 3 * k], buf[4 + 3 * k]
        rows.append((started * 1e-9 if started >= 0 else float("nan"),
                     finished * 1e-9 if finished >= 0 else float("nan"), int(done)))
    return tuple(rows)


class KernelSource(NamedTuple):
    """The generated C of one kernel library, ready to compile (:func:`kernel_source`)."""

    name: str
    file: str       #: the library's file name (:func:`library_name`)
    fn_name: str
    src: str
    flags: tuple[str, ...]
    level: str
    #: hash of what the compiler sees, the kernel's own name left out: kernels of the same code
    #: (e.g. inverse dynamics and its rigid-body part for a robot without motors or friction)
    #: share one compilation
    content: str


def kernel_source(
    name: str, fingerprint: str, make_function: Callable[[], ca.Function], *, extra_driver: str = ""
) -> KernelSource:
    """The C source of kernel ``name``'s library with its flags (:func:`compile_source`)."""
    level = _simd.cpu_level()
    fn = make_function()
    (code, driver), simd = _source_parts(fn, extra_driver, level)
    # -O1 for large kernels, judged by the scalar code
    return _source_of(name, fingerprint, fn.name(), code + simd + driver, len(code) + len(driver), level)


def library_source(name: str, fingerprint: str, src: str) -> KernelSource:
    """A :class:`KernelSource` of C text that is no kernel of the registry (e.g. a CasADi
    ``external``), for :func:`compile_source`: at this CPU level, with the kernels' flags, marked
    with its level and cached like a kernel under ``name`` and ``fingerprint``."""
    level = _simd.cpu_level()
    src += level_mark(level)
    return _source_of(name, fingerprint, name, src, len(src), level)


def _source_of(name: str, fingerprint: str, fn_name: str, src: str, size: int, level: str) -> KernelSource:
    cc = compiler()
    if cc is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    flags = tuple(_flags(size, level))
    content = hashlib.sha256(
        "\0".join([src.replace(fn_name, "\0FN\0"), " ".join(flags), cc[1], level, _machine_tag()]).encode()
    ).hexdigest()
    return KernelSource(name, library_name(name, fingerprint), fn_name, src, flags, level, content)


_by_content: "collections.OrderedDict[str, bytes]" = collections.OrderedDict()  # content -> library bytes
_by_content_lock = threading.Lock()
_BY_CONTENT = 32  # libraries kept (a few MB at most)


def compile_library(
    name: str, fingerprint: str, make_function: Callable[[], ca.Function], *, extra_driver: str = ""
) -> Path:
    """Generate and compile kernel ``name`` into the cache (or the private fallback folder).

    The library and its integrity record are staged in the cache folder and renamed into
    place, the record first: a reader finds either nothing (and compiles too), or a library
    with its record. Returns the library's path.
    """
    return compile_source(kernel_source(name, fingerprint, make_function, extra_driver=extra_driver))


def compile_source(source: KernelSource) -> Path:
    """Compile a :class:`KernelSource` into the cache (as :func:`compile_library`); a source
    this process has compiled already under another kernel's name (same :attr:`KernelSource.content`)
    is not compiled again: that library's bytes are stored under this name."""
    cc = compiler()
    if cc is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    with _by_content_lock:
        blob = _by_content.get(source.content)
    for _ in range(3):  # the configured folder, the private one, (a private one made anew)
        folder = _folders.write_folder()
        try:
            if blob is not None:
                log.info("kernel %s: the code of a kernel compiled before, its library reused", source.fn_name)
                return _store(folder, source.file, blob, source.level)
            path, blob = _compile_into(folder, source.file, source.fn_name, source.src, cc, list(source.flags),
                                       source.level, keep=True)
            with _by_content_lock:
                _by_content[source.content] = blob
                while len(_by_content) > _BY_CONTENT:
                    _by_content.popitem(last=False)
            return path
        except OSError as exc:  # the folder could not be written after all (full, read-only, removed)
            _folders.mark_unusable(folder, _describe(folder, exc))
    raise _NoWritableFolder(f"kernel {source.name}: no folder could be written")  # pragma: no cover


def _compile_into(folder: Path, file: str, fn_name: str, src: str, cc: tuple[str, str], flags: list[str],
                  level: str, *, keep: bool = False) -> Any:
    """Compile ``src`` into ``folder / file`` with its record; ``OSError`` when ``folder`` cannot
    be written. Returns the path (and the library's bytes when ``keep``)."""
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="build_", dir=folder, ignore_cleanup_errors=True) as tmp:
        (Path(tmp) / "kernel.c").write_text(src)
        # fixed relative file names, run inside the build folder: no path reaches the command line
        cmd = [*shlex.split(cc[0]), *flags, "-o", "kernel.so", "kernel.c", "-lm"]
        log.info("compiling kernel %s", fn_name)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=600, check=False)
        except (OSError, subprocess.SubprocessError) as exc:
            raise KernelBuildError(f"kernel {fn_name}: compiler could not run: {exc}") from None
        if proc.returncode != 0:
            raise KernelBuildError(
                f"kernel {fn_name}: compilation failed ({cc[0]}): {proc.stderr.strip()[:2000]}"
            )
        blob = (Path(tmp) / "kernel.so").read_bytes()
        log.info("kernel %s compiled in %.2f s", fn_name, time.perf_counter() - t0)
    path = _store(folder, file, blob, level)
    return (path, blob) if keep else path


def _store(folder: Path, file: str, blob: bytes, level: str) -> Path:
    """Write a library and its record into ``folder`` (staged, renamed into place, the record first)."""
    lib_path = folder / file
    folder.mkdir(parents=True, exist_ok=True)
    staged: list[str] = []
    try:
        for suffix, data in ((RECORD_SUFFIX, _record_bytes(file, blob, level)), (".so", blob)):
            fd, name = tempfile.mkstemp(prefix=".staged_", suffix=suffix, dir=folder)
            staged.append(name)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        os.replace(staged[0], record_path(lib_path))  # atomic on POSIX: readers see all or nothing
        os.replace(staged[1], lib_path)
    finally:
        for name in staged:
            if os.path.lexists(name):
                try:
                    os.unlink(name)
                except OSError:
                    pass
    return lib_path


def _dlopen(path: Path, accepts: Any = None) -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    """Load a kernel library twice: without the GIL (batches) and with it (Python-object
    entries); ``OSError`` when it has no table the shared driver runs (``accepts``)."""
    lib = ctypes.CDLL(str(path))
    try:
        table = lib.rd_kernel_table
    except AttributeError as exc:
        raise OSError(f"not a robodyn kernel library: {exc}") from None
    table.argtypes = []
    table.restype = ctypes.c_void_p
    if accepts is not None and not accepts(table()):
        raise OSError("its entry table is not one the shared driver runs (another robodyn version?)")
    return lib, ctypes.PyDLL(str(path))
