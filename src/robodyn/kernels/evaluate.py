"""The only NumPy ↔ CasADi boundary: evaluate one kernel on batch-first arrays.

A :class:`Kernel` wraps one ``casadi.Function`` (inputs ``(n,)`` vectors, one dense output)
and evaluates it either through the compiled shared library (``backend="compiled"``) or in
CasADi's in-process evaluator (``backend="casadi"``, batched with ``Function.map``). Both
give the same numbers.
"""

from __future__ import annotations

import ctypes
import logging
import math
import os
from typing import Sequence

import casadi as ca
import numpy as np

from robodyn.errors import ShapeError

__all__ = ["Kernel", "default_threads"]

log = logging.getLogger(__name__)

_PARALLEL_MIN = 2048  # batches smaller than this run on one thread


def default_threads() -> int:
    """Thread count for large batches: ``$ROBODYN_THREADS``, else the number of CPUs."""
    env = os.environ.get("ROBODYN_THREADS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            pass
    return os.cpu_count() or 1


class Kernel:
    """One kernel evaluated on NumPy arrays.

    Parameters
    ----------
    fn : casadi.Function
        Inputs are ``(n, 1)`` column vectors named after signals; one dense output.
    out_shape : tuple of int
        Per-sample output shape, e.g. ``(n, n)`` (the output is row-major).
    backend : {"compiled", "casadi"}
    lib : ctypes.CDLL, optional
        The compiled library (required for ``"compiled"``).
    threads : int, optional
        Threads for large batches (default :func:`default_threads`).
    """

    def __init__(
        self,
        name: str,
        in_names: Sequence[str],
        in_sizes: Sequence[int],
        out_shape: tuple[int, ...],
        *,
        backend: str,
        fn: ca.Function | None = None,
        libs: tuple[ctypes.CDLL, ctypes.PyDLL] | None = None,
        threads: int | None = None,
    ) -> None:
        self.fn = fn
        self.name = name
        self.n_in = len(in_names)
        self.in_names = tuple(in_names)
        self.in_size = tuple(int(s) for s in in_sizes)
        self.out_shape = tuple(out_shape)
        self.out_size = int(np.prod(out_shape)) if out_shape else 1
        self.backend = backend
        self.threads = default_threads() if threads is None else max(1, int(threads))
        self._mapped: dict[int, ca.Function] = {}
        self._fast = None
        self._fast_batch = None
        if backend == "compiled":
            assert libs is not None
            lib, pylib = libs
            self._libs = libs
            single = lib.rd_single
            single.argtypes = [ctypes.c_void_p] * 4
            single.restype = ctypes.c_int
            batch = lib.rd_batch
            batch.argtypes = [
                ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong,
                ctypes.c_void_p, ctypes.c_int,
            ]
            batch.restype = ctypes.c_int
            self._single = single
            self._batch = batch
            if hasattr(pylib, "rd_py_function"):
                make = pylib.rd_py_function
                make.argtypes = []
                make.restype = ctypes.py_object
                self._fast = make()  # a builtin (METH_FASTCALL) taking (*inputs, out) -> bool
                make_batch = pylib.rd_py_batch_function
                make_batch.argtypes = []
                make_batch.restype = ctypes.py_object
                self._fast_batch = make_batch()  # (*inputs, out, n, threads) -> bool
        elif backend == "casadi":
            if fn is None:
                raise ValueError("the casadi backend needs the function")
        else:
            raise ValueError(f"unknown backend {backend!r}")

    # ------------------------------------------------------------------ checks
    def _as_input(self, a: object, k: int) -> np.ndarray:
        arr = np.asarray(a)
        if arr.dtype.kind not in "fiu":
            raise ShapeError(
                f"{self.name}: argument {self.in_names[k]!r} must hold real numbers, got dtype {arr.dtype}"
            )
        arr = arr.astype(np.float64, copy=False)
        size = self.in_size[k]
        if arr.ndim == 0 or arr.shape[-1] != size:
            raise ShapeError(
                f"{self.name}: argument {self.in_names[k]!r} must have shape ({size},) or (..., {size}), "
                f"got {arr.shape}"
            )
        return arr

    # ------------------------------------------------------------------ evaluation
    def __call__(self, *args: object, out: np.ndarray | None = None) -> np.ndarray:
        """Evaluate on arrays of shape ``(n_k,)`` or ``(..., n_k)``; batch axes broadcast."""
        fast = self._fast
        if fast is not None and out is None:
            # single sample of float64 C-contiguous vectors: straight to C (checked there)
            res = np.empty(self.out_shape)
            if fast(*args, res):
                return res
        if len(args) != self.n_in:
            raise TypeError(f"{self.name}() takes {self.n_in} arrays ({', '.join(self.in_names)})")
        arrays = [self._as_input(a, k) for k, a in enumerate(args)]
        if all(a.ndim == 1 for a in arrays):
            return self._eval_single(arrays, out)
        try:
            batch_shape = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        except ValueError:
            shapes = ", ".join(f"{nm}{a.shape}" for nm, a in zip(self.in_names, arrays))
            raise ShapeError(f"{self.name}: batch axes do not broadcast: {shapes}") from None
        return self._eval_batch(arrays, batch_shape, out)

    def _check_out(self, out: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
        if out is None:
            return np.empty(shape)
        if (
            not isinstance(out, np.ndarray) or out.shape != shape or out.dtype != np.float64
            or not out.flags.c_contiguous or not out.flags.writeable
        ):
            raise ShapeError(f"{self.name}: out must be a writeable C-contiguous float64 array of shape {shape}")
        return out

    def _eval_single(self, arrays: list[np.ndarray], out: np.ndarray | None) -> np.ndarray:
        res = self._check_out(out, self.out_shape)
        if self.backend == "compiled":
            ptrs = [np.ascontiguousarray(a) for a in arrays]
            if self._fast is not None and self._fast(*ptrs, res):
                return res
            p = [a.ctypes.data for a in ptrs] + [None] * (3 - len(ptrs))
            self._single(p[0], p[1], p[2], res.ctypes.data)
        else:
            val = self.fn.call([ca.DM(a) for a in arrays])[0]
            res[...] = np.asarray(val).reshape(self.out_shape)
        return res

    def _eval_batch(
        self, arrays: list[np.ndarray], batch_shape: tuple[int, ...], out: np.ndarray | None
    ) -> np.ndarray:
        batch_shape = tuple(batch_shape)
        n_samples = math.prod(batch_shape)
        res = self._check_out(out, batch_shape + self.out_shape)
        if n_samples == 0:
            return res
        flat = []
        strides = []
        for a, size in zip(arrays, self.in_size):
            if a.ndim == 1:
                flat.append(np.ascontiguousarray(a))
                strides.append(0)  # broadcast one sample to every sample
            elif a.shape[:-1] == batch_shape:
                flat.append(np.ascontiguousarray(a).reshape(n_samples, size))  # a view when contiguous
                strides.append(size)
            else:
                b = np.broadcast_to(a, batch_shape + (size,)).reshape(n_samples, size)
                flat.append(np.ascontiguousarray(b))
                strides.append(size)
        if self.backend == "compiled":
            threads = self.threads if n_samples >= _PARALLEL_MIN else 1
            if self._fast_batch is not None and self._fast_batch(*flat, res, n_samples, threads):
                return res
            ptr_arr = (ctypes.c_void_p * max(1, len(flat)))(*[f.ctypes.data for f in flat])
            stride_arr = (ctypes.c_longlong * max(1, len(flat)))(*strides)
            status = self._batch(n_samples, ptr_arr, stride_arr, self.out_size, res.ctypes.data, threads)
            if status:
                log.warning("kernel %s reported status %d", self.name, status)
        else:
            mapped = self._mapped.get(n_samples)
            if mapped is None:
                mapped = self.fn.map(n_samples, "serial")
                if len(self._mapped) < 8:
                    self._mapped[n_samples] = mapped
            ins = [
                ca.DM(np.broadcast_to(f, (n_samples, f.shape[-1])).T) if s == 0 else ca.DM(f.T)
                for f, s in zip(flat, strides)
            ]
            val = np.asarray(mapped.call(ins)[0])  # (out_size, n_samples)
            res.reshape(n_samples, self.out_size)[...] = val.T
        return res
