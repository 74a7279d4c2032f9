"""The only NumPy ↔ CasADi boundary: evaluate one kernel on batch-first arrays.

A :class:`Kernel` wraps one ``casadi.Function`` (inputs vectors, any number of dense outputs)
and evaluates it either through the compiled shared library (``backend="compiled"``) or in
CasADi's in-process evaluator (``backend="casadi"``, batched with ``Function.map``). Both
give the same numbers, and both raise :class:`robodyn.NumericalError` when a result holds
inf or NaN although every input of its sample is finite (the compiled driver checks in C;
non-finite inputs propagate to the result, unchecked: garbage in is the caller's choice).
"""

from __future__ import annotations

import ctypes
import functools
import logging
import math
import operator
import os
import sys
import threading
from collections import OrderedDict
from typing import Any, Sequence

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, NumericalError, RobodynError, ShapeError
from robodyn.graphs.registry import OVERFLOW

__all__ = ["Kernel", "default_threads", "check_threads", "MAX_THREADS"]

log = logging.getLogger(__name__)

_PARALLEL_MIN = 2048  # batches smaller than this run on one thread
#: the most threads one batch runs on (the shared driver's RD_MAX_THREADS): a larger ``threads``
#: runs on this many
MAX_THREADS = 64

#: results of at least this many bytes reuse the memory of an earlier result that nothing
#: references any more (fresh memory of that size comes from mmap: a page fault per 4 KiB)
REUSE_BYTES = 1 << 20
#: batch shapes whose reusable results a kernel keeps (two buffers each, the least recently
#: used shape dropped first): a loop that alternates a few batch sizes (a grid and its
#: refinement, a benchmark's cases) reuses memory for each of them
REUSE_SHAPES = 3


def _free_refs() -> int:
    """``sys.getrefcount`` of an array held only by a shelf, seen from the loop of ``_fresh``.

    Measured once, at import; ``_fresh`` also measures it in each call on a probe of its shelf
    (the same loop, so the same tracing) and takes the smaller: a count taken under a tracer
    that reads the frame's variables (a debugger) is one too high, and a buffer the caller
    still holds would pass for free."""
    shelf = [np.empty(1)]
    for a in shelf:
        return sys.getrefcount(a)
    raise AssertionError  # pragma: no cover


_FREE_REFS = _free_refs()


class _Probe:
    """The first entry of each shelf of reusable results: held by the shelf only, never handed
    out, its reference count in the loop of ``Kernel._fresh`` is that of a free buffer."""

    __slots__ = ()


# status codes of the compiled driver (rd_t_single, rd_t_batch of the shared driver; see
# robodyn.kernels.build)
_OK, _FAILED, _NONFINITE = 0, 1, 2


def check_threads(threads: object, *, name: str = "threads") -> int:
    """``threads`` as an ``int`` >= 1, else :class:`robodyn.ArgumentError` naming ``name``."""
    try:
        value = operator.index(threads)  # int or NumPy integer; no float, str or bool
    except TypeError:
        value = None
    if value is None or isinstance(threads, bool) or value < 1:
        raise ArgumentError(f"{name} must be a positive integer (an int >= 1), got {threads!r}")
    return int(value)


def default_threads() -> int:
    """Thread count for large batches: ``$ROBODYN_THREADS``, else the number of CPUs this
    process may run on (its affinity mask: ``taskset``, a container's cpuset), else of the machine.

    Raises
    ------
    ArgumentError
        ``$ROBODYN_THREADS`` is set but is not a positive integer.
    """
    env = os.environ.get("ROBODYN_THREADS")
    if env:
        try:
            value = int(env)
        except ValueError:
            value = 0
        if value < 1:
            raise ArgumentError(f"$ROBODYN_THREADS must be a positive integer (e.g. 2), got {env!r}")
        return value
    if hasattr(os, "sched_getaffinity"):
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except OSError:  # pragma: no cover - an affinity the platform does not report
            pass
    return os.cpu_count() or 1


class Kernel:
    """One kernel evaluated on NumPy arrays: any number of inputs and outputs.

    Parameters
    ----------
    name : str
        Kernel name (in messages).
    in_names, in_sizes : sequence
        Input signal names and their per-sample sizes (inputs are vectors).
    out_names, out_shapes : sequence
        Output names and their per-sample shapes, e.g. ``(n, n)`` (stored row-major).
    backend : {"compiled", "casadi"}
    fn : casadi.Function, optional
        The kernel's function (required for ``"casadi"``): inputs ``(size, 1)`` columns, dense
        column outputs.
    libs : (ctypes.CDLL, ctypes.PyDLL), optional
        The compiled library (required for ``"compiled"``).
    threads : int, optional
        Threads for large batches (default :func:`default_threads`); a batch runs on at most
        :data:`MAX_THREADS`.
    result_type : type, optional
        NamedTuple class of the results of a kernel with several outputs (default: a tuple).
    nonfinite_cause : str, optional
        The likely cause named in a :class:`robodyn.NumericalError`.
    """

    def __init__(
        self,
        name: str,
        in_names: Sequence[str],
        in_sizes: Sequence[int],
        out_names: Sequence[str],
        out_shapes: Sequence[tuple[int, ...]],
        *,
        backend: str,
        fn: ca.Function | None = None,
        libs: tuple[ctypes.CDLL, ctypes.PyDLL] | None = None,
        threads: int | None = None,
        result_type: type | None = None,
        nonfinite_cause: str = OVERFLOW,
    ) -> None:
        self.fn = fn
        self.name = name
        self.n_in = len(in_names)
        self.in_names = tuple(in_names)
        self.in_size = tuple(int(s) for s in in_sizes)
        self.out_names = tuple(out_names)
        self.out_shapes = tuple(tuple(int(d) for d in s) for s in out_shapes)
        self.n_out = len(self.out_shapes)
        self.out_sizes = tuple(math.prod(s) for s in self.out_shapes)
        #: per-sample shape of the one output (``None`` for a kernel with several)
        self.out_shape = self.out_shapes[0] if self.n_out == 1 else None
        self.result_type = result_type if result_type is not None else tuple
        self.nonfinite_cause = nonfinite_cause
        self.backend = backend
        self.threads = default_threads() if threads is None else check_threads(threads)
        self._mapped: dict[int, ca.Function] = {}
        # reusable large results: per output, batch result shape -> [a _Probe, up to two arrays]
        # (shapes in LRU order)
        self._pool: list[OrderedDict[tuple[int, ...], list[Any]]] = [OrderedDict() for _ in self.out_shapes]
        self._pool_lock = threading.Lock()
        self._fast = None
        self._fast_batch = None
        if backend == "compiled":
            assert libs is not None
            from robodyn.kernels.build import shim  # the shared driver that runs every kernel library

            lib, _ = libs
            self._libs = libs
            driver, pydriver = shim()
            get_table = lib.rd_kernel_table
            get_table.argtypes = []
            get_table.restype = ctypes.c_void_p
            table = get_table()
            self._table = table
            single = driver.rd_t_single
            single.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
            single.restype = ctypes.c_int
            batch = driver.rd_t_batch
            batch.argtypes = [
                ctypes.c_void_p, ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                ctypes.POINTER(ctypes.c_longlong),
            ]
            batch.restype = ctypes.c_int
            self._single = functools.partial(single, table)
            self._batch = functools.partial(batch, table)
            if hasattr(pydriver, "rd_py_call_entry"):
                for nm in ("rd_py_call_entry", "rd_py_batch_entry"):
                    entry = getattr(pydriver, nm)
                    entry.argtypes = [ctypes.c_void_p]
                    entry.restype = ctypes.py_object
                self._fast = pydriver.rd_py_call_entry(table)  # a builtin (METH_FASTCALL): (*inputs, *outputs) -> bool
                self._fast_batch = pydriver.rd_py_batch_entry(table)  # (*inputs, *outputs, n, threads) -> bool
        elif backend == "casadi":
            if fn is None:
                raise ArgumentError("the casadi backend needs the function (fn=)")
        else:
            raise ArgumentError(f"backend must be 'compiled' or 'casadi', got {backend!r}")

    def _result(self, outs: Sequence[np.ndarray]) -> Any:
        """The results of a kernel with several outputs: a :attr:`result_type` (a plain tuple by default)."""
        return tuple(outs) if self.result_type is tuple else self.result_type(*outs)

    # ------------------------------------------------------------------ checks
    def _as_input(self, a: object, k: int) -> np.ndarray:
        size = self.in_size[k]
        expected = f"must have shape ({size},) or (..., {size})"
        try:
            arr = np.asarray(a)
        except (ValueError, TypeError):  # ragged nesting ("inhomogeneous shape"), odd objects
            raise ShapeError(
                f"{self.name}: argument {self.in_names[k]!r} {expected} and hold real numbers, got a "
                f"ragged or non-numeric {type(a).__name__} (rows of different lengths?)"
            ) from None
        if arr.dtype.kind not in "fiu":
            what = "a ragged or non-numeric sequence" if arr.dtype.kind == "O" else "not real numbers"
            raise ShapeError(
                f"{self.name}: argument {self.in_names[k]!r} {expected} and hold real numbers, got dtype "
                f"{arr.dtype} ({what}) of shape {arr.shape}"
            )
        arr = arr.astype(np.float64, copy=False)
        if arr.ndim == 0 or arr.shape[-1] != size:
            raise ShapeError(f"{self.name}: argument {self.in_names[k]!r} {expected}, got {arr.shape}")
        return arr

    # ------------------------------------------------------------------ evaluation
    def __call__(self, *args: object, out: Any = None) -> Any:
        """Evaluate on arrays of shape ``(size_k,)`` or ``(..., size_k)``; batch axes broadcast.

        Returns one array for a kernel with one output, else a :attr:`result_type` tuple of
        arrays, each of shape ``batch + output shape``. ``out`` takes a preallocated result: one
        writeable C-contiguous float64 array, or for several outputs a sequence of such arrays
        (one per output, in order — e.g. an earlier result), filled and returned: the
        zero-copy path (an input that shares memory with ``out`` is read from a copy of it). Without ``out``, a result of 1 MiB or more (:data:`REUSE_BYTES`) may
        take the memory of an earlier result of this kernel that nothing references any more
        (no array, view or tuple holds it): its pages are mapped already, so a large batch does
        not page-fault on every call. A result still referenced is never reused; at most two
        such buffers per output and batch shape are kept, for the last :data:`REUSE_SHAPES`
        shapes.

        Raises
        ------
        ShapeError
            An argument is not an array of real numbers of the right shape, or the batch axes
            do not broadcast, or ``out`` does not fit, or two of its arrays share memory.
        NumericalError
            The result of a sample holds inf/NaN although all its inputs are finite (the first
            such sample of a batch is named, with its inputs).
        """
        fast = self._fast
        if fast is not None and out is None:
            # single sample of float64 C-contiguous vectors: straight to C (checked there)
            if self.n_out == 1:
                res = np.empty(self.out_shape)
                if fast(*args, res):
                    return res
            else:
                outs = [np.empty(s) for s in self.out_shapes]
                if fast(*args, *outs):
                    return self._result(outs)
        if len(args) != self.n_in:
            raise TypeError(f"{self.name}() takes {self.n_in} arrays ({', '.join(self.in_names)})")
        arrays = [self._as_input(a, k) for k, a in enumerate(args)]
        if all(a.ndim == 1 for a in arrays):
            batch_shape: tuple[int, ...] | None = None
        else:
            try:
                batch_shape = tuple(np.broadcast_shapes(*(a.shape[:-1] for a in arrays)))
            except ValueError:
                shapes = ", ".join(f"{nm}{a.shape}" for nm, a in zip(self.in_names, arrays))
                raise ShapeError(f"{self.name}: batch axes do not broadcast: {shapes}") from None
        outs = self._outputs(out, () if batch_shape is None else batch_shape)
        if out is not None and self.backend != "compiled":
            self._separate([], outs)  # the casadi path reads copies of the inputs (DM)
        if batch_shape is None:
            self._eval_single(arrays, outs)
        else:
            self._eval_batch(arrays, batch_shape, outs)
        return outs[0] if self.n_out == 1 else self._result(outs)

    def _outputs(self, out: Any, batch_shape: tuple[int, ...]) -> list[np.ndarray]:
        """The arrays results go to: ``out`` checked, or new ones."""
        shapes = [batch_shape + s for s in self.out_shapes]
        if out is None:
            return [self._fresh(k, s) for k, s in enumerate(shapes)]
        if self.n_out == 1:
            given = [out]
        else:
            if isinstance(out, np.ndarray) or not isinstance(out, Sequence) or len(out) != self.n_out:
                raise ShapeError(
                    f"{self.name}: out must be a sequence of {self.n_out} arrays ({', '.join(self.out_names)}) of "
                    f"shapes {', '.join(map(str, shapes))}, got {type(out).__name__}"
                )
            given = list(out)
        for o, s, nm in zip(given, shapes, self.out_names):
            if (
                not isinstance(o, np.ndarray) or o.shape != s or o.dtype != np.float64
                or not o.flags.c_contiguous or not o.flags.writeable
            ):
                what = "out" if self.n_out == 1 else f"out[{self.out_names.index(nm)}] ({nm})"
                raise ShapeError(f"{self.name}: {what} must be a writeable C-contiguous float64 array of shape {s}")
        return given

    def _separate(self, arrays: list[np.ndarray], outs: Sequence[np.ndarray]) -> list[np.ndarray]:
        """``arrays`` (the inputs) with those that share memory with an output copied, as NumPy's
        ufuncs do (the kernel would otherwise read inputs that it has overwritten: a sample's
        result landing on a later sample's input); outputs that share memory with each other are
        a :class:`robodyn.ShapeError`. (The compiled entries refuse both cases, in C, so this
        runs only when they did, or when they cannot run.)"""
        for i in range(len(outs)):
            for j in range(i + 1, len(outs)):
                if np.may_share_memory(outs[i], outs[j]):  # exact for C-contiguous arrays
                    raise ShapeError(
                        f"{self.name}: out[{i}] ({self.out_names[i]}) and out[{j}] ({self.out_names[j]}) share "
                        f"memory: each output needs an array of its own"
                    )
        return [a.copy() if any(np.may_share_memory(a, o) for o in outs) else a for a in arrays]

    def _fresh(self, k: int, shape: tuple[int, ...]) -> np.ndarray:
        """A result array for output ``k``: for large ones the memory of an earlier result that
        nothing references any more (its pages are mapped already), else a new array."""
        if math.prod(shape) * 8 < REUSE_BYTES:
            return np.empty(shape)
        with self._pool_lock:
            shelves = self._pool[k]
            shelf = shelves.get(shape)
            if shelf is None:
                shelf = shelves[shape] = [_Probe()]
                while len(shelves) > REUSE_SHAPES:
                    shelves.popitem(last=False)  # the least recently used shape's buffers go
            else:
                shelves.move_to_end(shape)
            while True:
                stale = None
                free = -1
                for a in shelf:
                    if free < 0:  # shelf[0], the probe: only the shelf holds it
                        free = min(sys.getrefcount(a), _FREE_REFS)
                        continue
                    if sys.getrefcount(a) <= free:  # only the shelf holds it
                        # as it was made, unless its last holder reshaped it in place, gave it
                        # another dtype or made it read-only: then it is dropped
                        if a.shape == shape and a.dtype == np.float64 and a.flags.writeable and a.flags.c_contiguous:
                            return a
                        stale = id(a)
                        break
                if stale is None:
                    break
                shelf[:] = [b for b in shelf if id(b) != stale]
            a = np.empty(shape)
            if len(shelf) < 3:  # the probe, the current result and the previous one (x = f(x...) loops)
                shelf.append(a)
            return a

    def _eval_single(self, arrays: list[np.ndarray], outs: list[np.ndarray]) -> None:
        if self.backend == "compiled":
            ptrs = [np.ascontiguousarray(a) for a in arrays]
            if self._fast is not None and self._fast(*ptrs, *outs):
                return
            ptrs = self._separate(ptrs, outs)
            status = self._single(_pointers(ptrs), _pointers(outs))
            if status != _OK:
                self._raise_failure(status, ptrs, outs, None, None)
        else:
            vals = self.fn.call([ca.DM(a) for a in arrays])
            for o, v in zip(outs, vals):
                o[...] = np.asarray(v).reshape(o.shape)
            if not all(np.isfinite(o).all() for o in outs) and all(np.isfinite(a).all() for a in arrays):
                self._raise_failure(_NONFINITE, arrays, outs, None, None)

    def _eval_batch(self, arrays: list[np.ndarray], batch_shape: tuple[int, ...], outs: list[np.ndarray]) -> None:
        n_samples = math.prod(batch_shape)
        if n_samples == 0:
            return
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
        outs2 = [o.reshape(n_samples, size) for o, size in zip(outs, self.out_sizes)]  # views
        if self.backend == "compiled":
            threads = min(self.threads, MAX_THREADS) if n_samples >= _PARALLEL_MIN else 1  # a C int
            if self._fast_batch is not None and self._fast_batch(*flat, *outs, n_samples, threads):
                return
            flat = self._separate(flat, outs)
            stride_arr = (ctypes.c_longlong * len(flat))(*strides)
            first_bad = ctypes.c_longlong(-1)
            status = self._batch(
                n_samples, _pointers(flat), stride_arr, _pointers(outs), threads, ctypes.byref(first_bad)
            )
            if status != _OK:
                i = max(0, first_bad.value)
                sample = [f[i] if s else f for f, s in zip(flat, strides)]
                self._raise_failure(status, sample, [o[i] for o in outs2], i, batch_shape)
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
            for o, v in zip(outs2, mapped.call(ins)):
                o[...] = np.asarray(v).T  # (out_size, n_samples) -> (n_samples, out_size)
            bad = np.zeros(n_samples, bool)
            for o in outs2:
                bad |= ~np.isfinite(o).all(axis=1)
            if bad.any():
                for f, s in zip(flat, strides):  # a sample with a non-finite input may propagate it
                    finite = np.isfinite(f).all(axis=-1)
                    bad &= finite if s else bool(finite)
                if bad.any():
                    i = int(np.argmax(bad))
                    sample = [f[i] if s else f for f, s in zip(flat, strides)]
                    self._raise_failure(_NONFINITE, sample, [o[i] for o in outs2], i, batch_shape)

    # ------------------------------------------------------------------ failures
    def _raise_failure(
        self, status: int, sample: Sequence[np.ndarray], outs: Sequence[np.ndarray], index: int | None,
        batch_shape: tuple[int, ...] | None,
    ) -> None:
        """Raise the error of a failed evaluation of one sample (``index`` into the flat batch)."""
        where = ""
        if index is not None and batch_shape is not None:
            at = index if len(batch_shape) == 1 else tuple(int(i) for i in np.unravel_index(index, batch_shape))
            where = f" in sample {at} of a batch of shape {batch_shape}"
        if status != _NONFINITE:
            raise RobodynError(f"{self.name}: the compiled kernel failed (status {status}){where}")
        inputs = ", ".join(f"{nm} = {np.asarray(a).tolist()}" for nm, a in zip(self.in_names, sample))
        parts = []
        for nm, o, shape in zip(self.out_names, outs, self.out_shapes):
            flat = np.asarray(o).reshape(-1)
            bad = np.flatnonzero(~np.isfinite(flat))
            if not len(bad):
                continue
            entries = ", ".join(
                f"[{', '.join(str(int(i)) for i in np.unravel_index(j, shape)) if len(shape) > 1 else j}] = {flat[j]}"
                for j in bad[:4]
            ) + (", ..." if len(bad) > 4 else "")
            parts.append(f"output entries {entries}" if self.n_out == 1 else f"output {nm} entries {entries}")
        raise NumericalError(
            f"{self.name}: non-finite result (inf/NaN) from finite inputs{where}, at {inputs}; "
            f"{'; '.join(parts)}: {self.nonfinite_cause}"
        )


def _pointers(arrays: Sequence[np.ndarray]) -> ctypes.Array:
    """A C array of the data pointers of ``arrays`` (for the ctypes entries)."""
    return (ctypes.c_void_p * len(arrays))(*[a.ctypes.data for a in arrays])
