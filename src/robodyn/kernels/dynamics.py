"""``rd.dynamics(robot)`` and ``rd.kinematics(robot)``: the robot's kernels, built on demand.

Kernels are generated from :mod:`robodyn.graphs.functions`, compiled on first use and kept
per robot. Set ``backend="casadi"`` (or ``ROBODYN_BACKEND=casadi``) to skip the compiler.
Without a compiler, or without any writable folder for the compiled libraries, ``"auto"``
falls back to CasADi's evaluator after one warning.
"""

from __future__ import annotations

import functools
import logging
import os
import threading
import time
import warnings
import weakref
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, KernelBuildError, KernelCacheWarning
from robodyn.graphs.functions import KERNELS, build_function
from robodyn.kernels import build as _build
from robodyn.model.protocol import register_dynamics
from robodyn.kernels.evaluate import Kernel, check_threads, default_threads

__all__ = ["Dynamics", "Kinematics", "SystemDynamics", "dynamics", "kinematics", "resolve_backend"]

log = logging.getLogger(__name__)

_warned_no_compiler = False
_warned_no_folder: set[str] = set()  # the messages already shown (one warning per cause)
_lock = threading.Lock()

SLOWDOWN = (
    "CasADi's in-process evaluator is used instead: the same results, but about 15-25x slower "
    "per sample in batches and 50-70x slower per single call (Panda, measured 2026-12-14)."
)
SLOWDOWN_NOTE = SLOWDOWN + " Install a C compiler (e.g. gcc) or set CC to one to enable compiled kernels."


_BACKENDS = ("auto", "compiled", "casadi")


def backend_choice(backend: str | None) -> str:
    """The requested backend, ``"auto"``, ``"compiled"`` or ``"casadi"``, from the option or
    ``$ROBODYN_BACKEND`` (case-insensitive); :class:`robodyn.ArgumentError` for anything else."""
    if backend is None:
        env = os.environ.get("ROBODYN_BACKEND")
        if not env:
            return "auto"
        if env.lower() not in _BACKENDS:
            raise ArgumentError(f"$ROBODYN_BACKEND must be 'auto', 'compiled' or 'casadi', got {env!r}")
        return env.lower()
    if not isinstance(backend, str) or backend.lower() not in _BACKENDS:
        raise ArgumentError(f"backend must be 'auto', 'compiled' or 'casadi' (or None), got {backend!r}")
    return backend.lower()


def resolve_backend(backend: str | None) -> str:
    """``"compiled"`` or ``"casadi"`` from an option, ``$ROBODYN_BACKEND`` and the compiler's presence."""
    global _warned_no_compiler
    choice = backend_choice(backend)
    if choice == "casadi":
        return "casadi"
    if _build.compiler() is None:
        if choice == "compiled":
            raise KernelBuildError("backend='compiled' was asked for but no C compiler was found (set CC)")
        with _lock:
            if not _warned_no_compiler:
                _warned_no_compiler = True
                warnings.warn(f"robodyn: no C compiler found. {SLOWDOWN_NOTE}", RuntimeWarning, stacklevel=3)
        return "casadi"
    return "compiled"


class _KernelSet:
    """Lazily built kernels of one model.

    The model is a :class:`robodyn.Robot` (graphs from :mod:`robodyn.graphs.functions`) or any
    object with ``numeric_kernels() -> (n, fingerprint, {name: factory})`` — a
    :class:`robodyn.LagrangianSystem` or :class:`robodyn.SymbolicModel` — whose factories build
    ``casadi.Function`` objects of the same form.
    """

    _names: tuple[str, ...] = ()

    def __init__(self, model: Any, *, backend: str | None = None, threads: int | None = None) -> None:
        from robodyn.model.robot import Robot

        self.model = model
        # "compiled" asked for: no silent fallback to CasADi when no folder can hold libraries
        self._strict = backend_choice(backend) == "compiled"
        self.backend = resolve_backend(backend)
        if threads is None:
            default_threads()  # a malformed $ROBODYN_THREADS is an error now, not at the first call
        else:
            threads = check_threads(threads)
        self.threads = threads
        self._kernels: dict[str, Kernel] = {}
        self._functions: dict[str, ca.Function] = {}
        self._klock = threading.Lock()  # guards _klocks
        self._klocks: dict[str, threading.Lock] = {}  # one per kernel: build() compiles in parallel
        self._flock = threading.RLock()  # graph construction, one at a time
        if isinstance(model, Robot):
            self.robot = model
            self.n = model.n
            self.fingerprint = model.fingerprint()
            self._factories = {name: (lambda name=name: build_function(model, name)) for name in KERNELS}
        else:
            self.robot = None
            self.n, self.fingerprint, self._factories = model.numeric_kernels()
        self.kernel_names = tuple(nm for nm in KERNELS if nm in self._factories)

    def _check_name(self, name: object) -> str:
        if not isinstance(name, str) or name not in self.kernel_names:
            what = f"{type(self.model).__name__} {getattr(self.model, 'name', '')!r}"
            raise ArgumentError(
                f"no kernel {name!r} for {what}: the kernels are {', '.join(self.kernel_names)}"
            )
        return name

    def function(self, name: str) -> ca.Function:
        """The ``casadi.Function`` of kernel ``name`` (for AD and optimisation).

        Raises
        ------
        ArgumentError
            ``name`` is not one of :attr:`kernel_names` (the message lists them).
        """
        fn = self._functions.get(name)
        if fn is None:
            with self._flock:
                fn = self._functions.get(name)
                if fn is None:
                    fn = self._factories[self._check_name(name)]()
                    self._functions[name] = fn
        return fn

    def kernel(self, name: str) -> Kernel:
        """The evaluator of kernel ``name``, built (compiled or loaded from the cache) on first use.

        Raises
        ------
        ArgumentError
            ``name`` is not one of :attr:`kernel_names` (the message lists them).
        KernelBuildError
            The kernel cannot be compiled or loaded (see :func:`robodyn.kernels.build.kernel_library`).
        """
        k = self._kernels.get(name)
        if k is not None:
            return k
        self._check_name(name)
        with self._klock:
            lock = self._klocks.setdefault(name, threading.Lock())
        with lock:
            k = self._kernels.get(name)
            if k is None:
                t0 = time.perf_counter()
                spec = KERNELS[name]
                shape = spec.shape(self.n)
                args = (name, spec.inputs, (self.n,) * len(spec.inputs), shape)
                libs = self._libraries(name) if self.backend == "compiled" else None
                if libs is not None:
                    k = Kernel(*args, backend="compiled", libs=libs, threads=self.threads)
                else:
                    k = Kernel(*args, backend="casadi", fn=self.function(name), threads=self.threads)
                log.info("kernel %s ready in %.2f s", name, time.perf_counter() - t0)
                self._kernels[name] = k
                method = getattr(type(self), name, None)
                if method is not None:
                    # later calls of dyn.<name>(...) skip one Python frame: a closure with the
                    # method's exact signature and docstring, bound on the instance
                    self.__dict__[name] = functools.update_wrapper(_bound(k), method)
        return k

    def _libraries(self, name: str) -> Any:
        """The loaded library of kernel ``name``, or ``None`` after switching this set to CasADi's
        evaluator because no folder can hold compiled libraries (one warning per process)."""
        try:
            return _build.kernel_library(f"rd_{name}", self.fingerprint, lambda: self.function(name))
        except _build._NoWritableFolder as exc:
            if self._strict:
                raise KernelBuildError(f"backend='compiled' was asked for, but {exc}") from None
            message = f"robodyn: {exc}. {SLOWDOWN} Set ROBODYN_CACHE_DIR to a writable folder."
            with _lock:
                first = str(exc) not in _warned_no_folder
                _warned_no_folder.add(str(exc))
            if first:
                warnings.warn(KernelCacheWarning(message), stacklevel=_build._user_stacklevel())
            self.backend = "casadi"
            return None

    def build(self, names: tuple[str, ...] | None = None, *, workers: int | None = None) -> "_KernelSet":
        """Build (compile or load from the cache) the named kernels, all by default, in parallel.

        Raises
        ------
        ArgumentError
            A name is not one of :attr:`kernel_names`.
        """
        names = self._names if names is None else tuple(self._check_name(nm) for nm in names)
        if self.backend == "compiled":
            missing = [nm for nm in names if not _build.is_cached(f"rd_{nm}", self.fingerprint)]
        else:
            missing = list(names)
        for nm in missing:  # graph construction is Python-bound: do it first, serially
            self.function(nm)
        with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as ex:
            list(ex.map(self.kernel, names))
        return self


def _bound(k: Kernel) -> Any:
    """A fast callable for kernel ``k`` with the signature of its method (``out=`` included)."""
    fast, shape = k._fast, k.out_shape
    names = k.in_names
    if fast is None:
        return k
    if names == ("q",):
        def call1(q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
            if out is None:
                res = np.empty(shape)
                if fast(q, res):
                    return res
            return k(q, out=out)
        return call1
    if names == ("q", "qd"):
        def call2(q: Any, qd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
            if out is None:
                res = np.empty(shape)
                if fast(q, qd, res):
                    return res
            return k(q, qd, out=out)
        return call2
    if names == ("q", "qd", "qdd"):
        def call3(q: Any, qd: Any, qdd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
            if out is None:
                res = np.empty(shape)
                if fast(q, qd, qdd, res):
                    return res
            return k(q, qd, qdd, out=out)
        return call3
    if names == ("q", "qd", "tau"):
        def call3t(q: Any, qd: Any, tau: Any, *, out: np.ndarray | None = None) -> np.ndarray:
            if out is None:
                res = np.empty(shape)
                if fast(q, qd, tau, res):
                    return res
            return k(q, qd, tau, out=out)
        return call3t
    return k


class _DynamicsMethods:
    """The dynamic-model methods shared by robots and Lagrangian systems."""

    kernel: Any

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Joint torques ``τ = (M + B_m) q̈ + c + g + τ_friction`` (Newton–Euler), ``(..., n)``."""
        return self.kernel("inverse_dynamics")(q, qd, qdd, out=out)

    def mass_matrix(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Mass matrix ``M(q) (+ B_m)`` (composite rigid body), ``(..., n, n)``."""
        return self.kernel("mass_matrix")(q, out=out)

    def coriolis(self, q: Any, qd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Coriolis and centrifugal vector ``c(q, q̇)``, ``(..., n)``."""
        return self.kernel("coriolis")(q, qd, out=out)

    def coriolis_matrix(self, q: Any, qd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Christoffel factorization ``S(q, q̇)`` with ``c = S q̇``, ``(..., n, n)``."""
        return self.kernel("coriolis_matrix")(q, qd, out=out)

    def gravity(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Gravity vector ``g(q) = (∂U/∂q)ᵀ``, ``(..., n)``."""
        return self.kernel("gravity")(q, out=out)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations ``q̈ = (M + B_m)⁻¹ (τ − τ_friction − c − g)`` (CRBA + LDLᵀ), ``(..., n)``."""
        return self.kernel("forward_dynamics")(q, qd, tau, out=out)

    def kinetic_energy(self, q: Any, qd: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Kinetic energy ``T = ½ q̇ᵀ M q̇``, ``(...)``."""
        return self.kernel("kinetic_energy")(q, qd, out=out)

    def potential_energy(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Gravitational potential energy ``U(q)`` (zero at the base origin), ``(...)``."""
        return self.kernel("potential_energy")(q, out=out)


class Kinematics(_KernelSet):
    """Forward kinematics and the geometric Jacobian of a robot (see ``rd.kinematics``)."""

    _names = ("fk", "link_poses", "jacobian")

    def fk(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """End-effector pose ``T_base_tip`` ``(..., 4, 4)`` for ``q`` ``(..., n)``."""
        return self.kernel("fk")(q, out=out)

    def link_poses(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Pose of every link frame in the base frame, ``(..., n, 4, 4)``."""
        return self.kernel("link_poses")(q, out=out)

    def jacobian(self, q: Any, *, out: np.ndarray | None = None) -> np.ndarray:
        """Geometric Jacobian of the end effector ``(..., 6, n)``: linear rows first, base frame."""
        return self.kernel("jacobian")(q, out=out)


class Dynamics(Kinematics, _DynamicsMethods):
    """The numeric dynamic model ``M(q) q̈ + c(q, q̇) + g(q) = τ`` of a robot.

    Every method takes batch-first arrays: ``q``, ``qd``, ``qdd``, ``tau`` of shape ``(n,)`` or
    ``(..., n)``; batch axes broadcast (a single ``q`` against many ``qd``). Unbatched input
    gives unbatched output; ``out=`` takes a preallocated C-contiguous float64 result. Terms
    from motors (``B_m``) and friction are included when the robot has them (``coriolis``,
    ``gravity``, ``coriolis_matrix`` are the rigid-body terms).

    Every method raises :class:`robodyn.ShapeError` for arrays of the wrong shape (ragged,
    complex and object input included) and :class:`robodyn.NumericalError` when its result
    holds inf or NaN although every input of the sample is finite (e.g. forward dynamics with
    a singular mass matrix; a batch names its first such sample). Non-finite inputs propagate
    to the result without an error. After an error the contents of ``out=`` are unspecified.
    """

    _names = (
        "inverse_dynamics", "mass_matrix", "coriolis", "gravity", "coriolis_matrix",
        "forward_dynamics", "kinetic_energy", "potential_energy", "fk", "link_poses", "jacobian",
    )

    def __repr__(self) -> str:
        return f"Dynamics({self.model!r}, backend={self.backend!r})"


class SystemDynamics(_KernelSet, _DynamicsMethods):
    """Numeric kernels of a Lagrangian system or symbolic model: the methods of
    :class:`Dynamics` without the kinematics (the model has no end effector)."""

    _names = (
        "inverse_dynamics", "mass_matrix", "coriolis", "gravity", "coriolis_matrix",
        "forward_dynamics", "kinetic_energy", "potential_energy",
    )

    def __repr__(self) -> str:
        return f"SystemDynamics({self.model!r}, backend={self.backend!r})"


_cache: "weakref.WeakKeyDictionary[Any, dict[tuple, _KernelSet]]" = weakref.WeakKeyDictionary()


def _cached(cls: type, robot: Any, backend: str | None, threads: int | None) -> Any:
    from robodyn.model.robot import Robot

    if not isinstance(robot, Robot):
        if cls is Dynamics and hasattr(robot, "numeric_kernels"):
            cls = SystemDynamics
        else:
            what = "a robodyn.Robot" if cls is Kinematics else "a robodyn.Robot, LagrangianSystem or SymbolicModel"
            hint = " (load one first, e.g. rd.load(...) or rd.models.planar_2r())" if isinstance(robot, (str, os.PathLike)) else ""
            raise ArgumentError(
                f"{cls.__name__.lower()}(robot): robot must be {what}, got {type(robot).__name__} {robot!r:.80}{hint}"
            )
    choice = backend_choice(backend)
    if threads is not None:
        threads = check_threads(threads)
    per_robot = _cache.setdefault(robot, {})
    key = (cls, choice, resolve_backend(choice), threads)
    obj = per_robot.get(key)
    if obj is None:
        obj = cls(robot, backend=choice, threads=threads)
        per_robot[key] = obj
    return obj


def dynamics(robot: Any, *, backend: str | None = None, threads: int | None = None) -> Dynamics:
    """The numeric dynamics of ``robot`` (cached per robot).

    Parameters
    ----------
    robot : Robot, LagrangianSystem or SymbolicModel
        A Lagrangian system (e.g. the parallelogram) or symbolic model gets the same kernels
        from its closed form (:class:`SystemDynamics`: no kinematics).
    backend : {"auto", "compiled", "casadi"}, optional
        ``auto`` (default: ``$ROBODYN_BACKEND``, else auto) compiles with the system C compiler
        when there is one and a folder can hold the libraries, else uses CasADi's evaluator
        after one warning; ``compiled`` raises instead of falling back.
    threads : int, optional
        Threads (>= 1) used for batches of 2048 samples and more (default ``$ROBODYN_THREADS``
        or the CPU count).

    Returns
    -------
    Dynamics or SystemDynamics
        The same object for the same model and options.

    Raises
    ------
    ArgumentError
        ``robot`` is not a model, or ``backend``/``threads`` (or their environment variables)
        have values that are not allowed.
    KernelBuildError
        ``backend="compiled"`` without a C compiler; later, from the methods, when a kernel
        cannot be compiled or loaded.

    Warns
    -----
    KernelCacheWarning
        From the methods (first use of a kernel): a damaged cached library was rebuilt, or the
        cache folder cannot be written (a private temporary folder, or CasADi's evaluator, is
        used instead).

    Examples
    --------
    >>> import robodyn as rd
    >>> dyn = rd.dynamics(rd.models.planar_2r())
    >>> dyn.mass_matrix([0.0, 0.0]).shape
    (2, 2)
    """
    return _cached(Dynamics, robot, backend, threads)


def kinematics(robot: Any, *, backend: str | None = None, threads: int | None = None) -> Kinematics:
    """Forward kinematics and Jacobian kernels of ``robot`` (cached per robot).

    Parameters, errors and warnings as for :func:`dynamics`; ``robot`` must be a
    :class:`robodyn.Robot`.
    """
    return _cached(Kinematics, robot, backend, threads)


register_dynamics(dynamics)  # robot.dynamics() reaches the kernels without model/ importing them
