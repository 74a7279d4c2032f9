"""CasADi graph → C source → shared library, compiled once and cached on disk.

The generated file holds CasADi's code for one function plus a fixed batch driver
(``rd_single``, ``rd_batch``) written here. Only identifiers chosen by robodyn appear in
the source and on the compiler command line; the cache key is a SHA-256 of the source,
the compiler's identity, the flags and the machine. Libraries are written to a temporary
file in the cache folder and renamed into place, so concurrent processes never load a
half-written file.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as ca

from robodyn.errors import KernelBuildError

__all__ = ["compiler", "cache_dir", "c_source", "compile_library", "CFLAGS"]

log = logging.getLogger(__name__)

CFLAGS = ("-O2", "-fPIC", "-shared", "-pthread", "-fno-math-errno", "-std=c99")

_DRIVER = r"""
/* ---- robodyn batch driver (fixed text; FN is a robodyn-chosen identifier) ---- */
#include <pthread.h>
#include <stdlib.h>

#define RD_NIN {n_in}

static int rd_eval(const double** in, double* out, casadi_int* iw, casadi_real* w,
                   const casadi_real** arg, casadi_real** res) {{
  int k;
  for (k = 0; k < RD_NIN; ++k) arg[k] = in[k];
  res[0] = out;
  return {fn}(arg, res, iw, w, 0);
}}

CASADI_SYMBOL_EXPORT int rd_single(const double* a0, const double* a1, const double* a2, double* out) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  const double* in[4];
  {fn}_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  {{
    const casadi_real* arg[sz_arg > 4 ? sz_arg : 4];
    casadi_real* res[sz_res > 1 ? sz_res : 1];
    casadi_int iw[sz_iw > 0 ? sz_iw : 1];
    casadi_real w[sz_w > 0 ? sz_w : 1];
    in[0] = a0; in[1] = a1; in[2] = a2; in[3] = 0;
    return rd_eval(in, out, iw, w, arg, res);
  }}
}}

typedef struct {{
  long long start, stop;
  const double* const* in;
  const long long* stride;
  long long out_size;
  double* out;
  int status;
}} rd_job;

static void* rd_worker(void* p) {{
  rd_job* job = (rd_job*)p;
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  long long i;
  int k;
  const double* in[RD_NIN > 0 ? RD_NIN : 1];
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  {fn}_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  arg = (const casadi_real**)malloc(sizeof(casadi_real*) * (sz_arg > RD_NIN ? sz_arg : RD_NIN));
  res = (casadi_real**)malloc(sizeof(casadi_real*) * (sz_res > 1 ? sz_res : 1));
  iw = (casadi_int*)malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  w = (casadi_real*)malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  if (!arg || !res || !iw || !w) {{ job->status = -1; goto done; }}
  for (i = job->start; i < job->stop; ++i) {{
    for (k = 0; k < RD_NIN; ++k) in[k] = job->in[k] + i * job->stride[k];
    if (rd_eval(in, job->out + i * job->out_size, iw, w, arg, res)) job->status = 1;
  }}
done:
  free((void*)arg); free(res); free(iw); free(w);
  return 0;
}}

CASADI_SYMBOL_EXPORT int rd_batch(long long n, const double* const* in, const long long* stride,
                                  long long out_size, double* out, int n_threads) {{
  rd_job jobs[64];
  pthread_t threads[64];
  int t, status = 0;
  if (n_threads < 1) n_threads = 1;
  if (n_threads > 64) n_threads = 64;
  if (n_threads > n) n_threads = (int)(n > 0 ? n : 1);
  for (t = 0; t < n_threads; ++t) {{
    jobs[t].start = n * t / n_threads;
    jobs[t].stop = n * (t + 1) / n_threads;
    jobs[t].in = in; jobs[t].stride = stride;
    jobs[t].out_size = out_size; jobs[t].out = out; jobs[t].status = 0;
  }}
  if (n_threads == 1) {{
    rd_worker(&jobs[0]);
    return jobs[0].status;
  }}
  for (t = 0; t < n_threads; ++t)
    if (pthread_create(&threads[t], 0, rd_worker, &jobs[t])) {{ rd_worker(&jobs[t]); threads[t] = 0; }}
  for (t = 0; t < n_threads; ++t) if (threads[t]) pthread_join(threads[t], 0);
  for (t = 0; t < n_threads; ++t) if (jobs[t].status) status = jobs[t].status;
  return status;
}}
"""


@lru_cache(maxsize=None)
def compiler() -> tuple[str, str] | None:
    """``(path, identity)`` of the C compiler (``$CC`` or ``cc``), or ``None`` if there is none."""
    name = os.environ.get("CC", "cc").strip() or "cc"
    path = shutil.which(name)
    if path is None:
        return None
    try:
        ver = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    if ver.returncode != 0:
        return None
    return path, ver.stdout.strip().splitlines()[0] if ver.stdout.strip() else path


def cache_dir() -> Path:
    """The kernel cache: ``$ROBODYN_CACHE_DIR``, else ``$XDG_CACHE_HOME/robodyn``, else ``~/.cache/robodyn``."""
    env = os.environ.get("ROBODYN_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "robodyn"
    return base / "kernels"


def c_source(fn: ca.Function) -> str:
    """C source of ``fn`` with the batch driver appended."""
    cg = ca.CodeGenerator(
        "rd_kernel.c",
        {"with_header": False, "casadi_real": "double", "casadi_int": "long long int", "verbose": False},
    )
    cg.add(fn)
    return cg.dump() + _DRIVER.format(fn=fn.name(), n_in=fn.n_in())


def _machine_tag() -> str:
    return f"{sys.platform}-{platform.machine()}"


def compile_library(fn: ca.Function) -> ctypes.CDLL:
    """Compile (or fetch from the cache) the shared library of ``fn`` and load it."""
    cc = compiler()
    if cc is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    cc_path, cc_id = cc
    src = c_source(fn)
    key = hashlib.sha256(
        "\0".join([src, cc_id, " ".join(CFLAGS), _machine_tag(), ca.__version__]).encode()
    ).hexdigest()[:32]
    folder = cache_dir()
    lib_path = folder / f"{fn.name()}_{key}.so"
    if not lib_path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="build_", dir=folder) as tmp:
            c_file = Path(tmp) / "kernel.c"
            c_file.write_text(src)
            tmp_lib = Path(tmp) / "kernel.so"
            cmd = [cc_path, *CFLAGS, "-o", str(tmp_lib), str(c_file), "-lm"]
            log.info("compiling kernel %s", fn.name())
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
            except (OSError, subprocess.SubprocessError) as exc:
                raise KernelBuildError(f"kernel {fn.name()}: compiler could not run: {exc}") from None
            if proc.returncode != 0:
                raise KernelBuildError(
                    f"kernel {fn.name()}: compilation failed ({cc_path}): {proc.stderr.strip()[:2000]}"
                )
            fd, staged = tempfile.mkstemp(prefix=".staged_", suffix=".so", dir=folder)
            os.close(fd)
            shutil.copyfile(tmp_lib, staged)
            os.replace(staged, lib_path)  # atomic on POSIX: readers see all or nothing
    try:
        return ctypes.CDLL(str(lib_path))
    except OSError as exc:
        raise KernelBuildError(f"kernel {fn.name()}: cannot load {lib_path}: {exc}") from None
