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
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from functools import lru_cache
from typing import Callable
from pathlib import Path

import casadi as ca

from robodyn.errors import KernelBuildError

__all__ = ["compiler", "cache_dir", "c_source", "compile_library", "load_library", "library_path", "CFLAGS"]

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

#ifdef RD_WITH_PYTHON
/* Single call straight from Python objects (buffer protocol): no pointer extraction in Python.
   Returns 0 on success, -1 when an argument is not a C-contiguous float64 buffer of the right
   size (the caller then takes the general path). Called with the GIL held (ctypes.PyDLL). */
static int rd_buf(PyObject* o, Py_buffer* b, Py_ssize_t n, int out) {{
  if (PyObject_GetBuffer(o, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (out ? PyBUF_WRITABLE : 0))) {{
    PyErr_Clear(); return -1;
  }}
  if ((!out && b->ndim != 1) || b->len != n * (Py_ssize_t)sizeof(double) || !b->format
      || b->format[0] != 'd' || b->format[1] != 0) {{ PyBuffer_Release(b); return -1; }}
  return 0;
}}

CASADI_SYMBOL_EXPORT int rd_single(const double* a0, const double* a1, const double* a2, double* out);

static int rd_single_objects(PyObject* const* objs, PyObject* o) {{
  static const Py_ssize_t size[3] = {{{sizes}}};
  Py_buffer b[4];
  const double* p[3] = {{0, 0, 0}};
  int k, got = 0, status = -1;
  for (k = 0; k < RD_NIN; ++k) {{
    if (rd_buf(objs[k], &b[k], size[k], 0)) goto done;
    p[k] = (const double*)b[k].buf; got = k + 1;
  }}
  if (rd_buf(o, &b[3], {out_size}, 1)) goto done;
  status = rd_single(p[0], p[1], p[2], (double*)b[3].buf);
  PyBuffer_Release(&b[3]);
done:
  for (k = 0; k < got; ++k) PyBuffer_Release(&b[k]);
  return status;
}}

/* kernel(a0, ..., out) -> True when evaluated, False when the arguments need the general path */
static PyObject* rd_py_call(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {{
  (void)self;
  if (nargs != RD_NIN + 1) {{ Py_RETURN_FALSE; }}
  if (rd_single_objects(args, args[RD_NIN]) == 0) {{ Py_RETURN_TRUE; }}
  Py_RETURN_FALSE;
}}

static PyMethodDef rd_py_def = {{"rd_call", (PyCFunction)(void (*)(void))rd_py_call, METH_FASTCALL,
                                 "robodyn kernel single call"}};

/* A Python callable for the single-call path (obtained once through ctypes.PyDLL). */
CASADI_SYMBOL_EXPORT PyObject* rd_py_function(void) {{ return PyCFunction_New(&rd_py_def, NULL); }}

CASADI_SYMBOL_EXPORT int rd_batch(long long n, const double* const* in, const long long* stride,
                                  long long out_size, double* out, int n_threads);

/* batch(a0, ..., out, n, threads) -> True when evaluated, False otherwise. Each input is a
   C-contiguous float64 buffer of one sample (broadcast) or of n samples; the GIL is released
   while the samples are evaluated. */
static PyObject* rd_py_batch(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {{
  static const Py_ssize_t size[3] = {{{sizes}}};
  Py_buffer b[4];
  const double* p[3] = {{0, 0, 0}};
  long long stride[3] = {{0, 0, 0}};
  long long n;
  int k, got = 0, ok = 0, threads, status = 0;
  (void)self;
  if (nargs != RD_NIN + 3) {{ Py_RETURN_FALSE; }}
  n = PyLong_AsLongLong(args[RD_NIN + 1]);
  threads = (int)PyLong_AsLong(args[RD_NIN + 2]);
  if (PyErr_Occurred()) {{ PyErr_Clear(); Py_RETURN_FALSE; }}
  for (k = 0; k < RD_NIN; ++k) {{
    if (PyObject_GetBuffer(args[k], &b[k], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT)) {{ PyErr_Clear(); goto done; }}
    got = k + 1;
    if (!b[k].format || b[k].format[0] != 'd' || b[k].format[1] != 0) goto done;
    if (b[k].len == size[k] * (Py_ssize_t)sizeof(double)) stride[k] = 0;
    else if (b[k].len == n * size[k] * (Py_ssize_t)sizeof(double)) stride[k] = size[k];
    else goto done;
    p[k] = (const double*)b[k].buf;
  }}
  if (rd_buf(args[RD_NIN], &b[3], n * {out_size}, 1)) goto done;
  Py_BEGIN_ALLOW_THREADS
  status = rd_batch(n, p, stride, {out_size}, (double*)b[3].buf, threads);
  Py_END_ALLOW_THREADS
  PyBuffer_Release(&b[3]);
  ok = 1;
done:
  for (k = 0; k < got; ++k) PyBuffer_Release(&b[k]);
  if (!ok) {{ Py_RETURN_FALSE; }}
  if (status) {{ PyErr_SetString(PyExc_RuntimeError, "robodyn kernel failed"); return NULL; }}
  Py_RETURN_TRUE;
}}

static PyMethodDef rd_py_batch_def = {{"rd_batch", (PyCFunction)(void (*)(void))rd_py_batch, METH_FASTCALL,
                                       "robodyn kernel batch call"}};

CASADI_SYMBOL_EXPORT PyObject* rd_py_batch_function(void) {{ return PyCFunction_New(&rd_py_batch_def, NULL); }}
#endif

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


def c_source(fn: ca.Function) -> str:
    """C source of ``fn`` with the batch driver appended."""
    cg = ca.CodeGenerator(
        "rd_kernel.c",
        {"with_header": False, "casadi_real": "double", "casadi_int": "long long int", "verbose": False},
    )
    cg.add(fn)
    sizes = [fn.size1_in(k) for k in range(fn.n_in())] + [0] * (3 - fn.n_in())
    driver = _DRIVER.format(
        fn=fn.name(), n_in=fn.n_in(), sizes=", ".join(str(s) for s in sizes), out_size=fn.nnz_out(0)
    )
    header = "#ifdef RD_WITH_PYTHON\n#define PY_SSIZE_T_CLEAN\n#include <Python.h>\n#endif\n"
    return header + cg.dump() + driver


@lru_cache(maxsize=None)
def python_include() -> str | None:
    """The folder holding ``Python.h`` (enables the fast single-call entry), or ``None``."""
    inc = sysconfig.get_paths().get("include")
    return inc if inc and (Path(inc) / "Python.h").exists() else None


def _machine_tag() -> str:
    return f"{sys.platform}-{platform.machine()}"


@lru_cache(maxsize=None)
def code_version() -> str:
    """Hash of the robodyn sources that shape generated code (graphs and this driver)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in sorted((root / "graphs").glob("*.py")) + [root / "model" / "robot.py", Path(__file__).resolve()]:
        h.update(path.read_bytes())
    return h.hexdigest()


_LARGE_SOURCE = 150_000  # characters; larger kernels compile at -O1 (4x faster to build, ~same speed)


def _flags(source_size: int = 0) -> list[str]:
    flags = list(CFLAGS)
    if source_size > _LARGE_SOURCE:
        flags[flags.index("-O2")] = "-O1"
    py_inc = python_include()
    if py_inc is not None:
        flags += ["-DRD_WITH_PYTHON", "-I" + py_inc]
    return flags


def library_path(name: str, fingerprint: str) -> Path:
    """Cache path of kernel ``name`` for a robot with the given content fingerprint."""
    cc = compiler()
    cc_id = cc[1] if cc else "none"
    key = hashlib.sha256(
        "\0".join(
            [name, fingerprint, code_version(), cc_id, " ".join(_flags()), _machine_tag(), sys.version,
             ca.__version__]
        ).encode()
    ).hexdigest()[:32]
    return cache_dir() / f"{name}_{key}.so"


def compile_library(name: str, fingerprint: str, make_function: Callable[[], ca.Function]) -> Path:
    """Path of the compiled library of kernel ``name``: from the cache, or generated and compiled.

    ``make_function`` builds the ``casadi.Function`` only when the cache misses.
    """
    cc = compiler()
    if cc is None:
        raise KernelBuildError("no C compiler found (set CC or install gcc)")
    cc_cmd = shlex.split(cc[0])
    lib_path = library_path(name, fingerprint)
    if lib_path.exists():
        return lib_path
    fn = make_function()
    src = c_source(fn)
    folder = lib_path.parent
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="build_", dir=folder) as tmp:
        c_file = Path(tmp) / "kernel.c"
        c_file.write_text(src)
        tmp_lib = Path(tmp) / "kernel.so"
        # fixed relative file names, run inside the build folder: no path reaches the command line
        cmd = [*cc_cmd, *_flags(len(src)), "-o", "kernel.so", "kernel.c", "-lm"]
        log.info("compiling kernel %s", fn.name())
        try:
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=600, check=False)
        except (OSError, subprocess.SubprocessError) as exc:
            raise KernelBuildError(f"kernel {fn.name()}: compiler could not run: {exc}") from None
        if proc.returncode != 0:
            raise KernelBuildError(
                f"kernel {fn.name()}: compilation failed ({cc[0]}): {proc.stderr.strip()[:2000]}"
            )
        fd, staged = tempfile.mkstemp(prefix=".staged_", suffix=".so", dir=folder)
        os.close(fd)
        shutil.copyfile(tmp_lib, staged)
        os.replace(staged, lib_path)  # atomic on POSIX: readers see all or nothing
    return lib_path


def load_library(path: Path) -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    """Load a kernel library twice: without the GIL (batches) and with it (Python-object entry)."""
    try:
        return ctypes.CDLL(str(path)), ctypes.PyDLL(str(path))
    except OSError as exc:
        raise KernelBuildError(f"cannot load kernel library {path}: {exc}") from None
