"""``rd.dynamics(robot)`` and ``rd.kinematics(robot)``: the robot's kernels, built on demand.

The kernels are those of :mod:`robodyn.graphs.registry` (one method each), generated from the
model's terms, compiled on first use and kept per model. Set ``backend="casadi"`` (or ``ROBODYN_BACKEND=casadi``) to skip the compiler.
Without a compiler, or without any writable folder for the compiled libraries, ``"auto"``
falls back to CasADi's evaluator after one warning.
"""

from __future__ import annotations

import collections
import functools
import hashlib
import heapq
import logging
import os
import threading
import time
import warnings
import weakref
from typing import Any

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, KernelBuildError, KernelCacheWarning, user_stacklevel
from robodyn.extensions.base import check_smoothing
from robodyn.graphs.elastic import ElasticTerms
from robodyn.graphs.registry import ELASTIC_REGISTRY, REGISTRY, STATEFUL_REGISTRY, KernelSpec, build_function
from robodyn.graphs.terms import RigidBodyTerms
from robodyn.kernels import build as _build
from robodyn.model.protocol import ClosedFormSource, register_dynamics
from robodyn.kernels.evaluate import Kernel, check_threads, default_threads

__all__ = ["Dynamics", "Kinematics", "SystemDynamics", "ElasticDynamics", "StatefulDynamics", "dynamics", "kinematics", "resolve_backend", "make_kernel"]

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
                warnings.warn(f"robodyn: no C compiler found. {SLOWDOWN_NOTE}", RuntimeWarning,
                              stacklevel=user_stacklevel())  # the user's line, however deep we are
        return "casadi"
    return "compiled"


class _KernelSet:
    """Lazily built kernels of one model, the kernels of :data:`robodyn.graphs.registry.REGISTRY`.

    The model is a :class:`robodyn.Robot` (terms from :class:`robodyn.graphs.terms.RigidBodyTerms`)
    or any object with ``numeric_kernels()`` returning its terms (:class:`robodyn.graphs.terms.ModelTerms`)
    — a :class:`robodyn.LagrangianSystem` or :class:`robodyn.SymbolicModel`, whose closed form
    gives them (:mod:`robodyn.closed_form.numeric`). The same registry builders make the graphs
    of both.
    """

    _groups: tuple[str, ...] = ()
    #: the kernel specs of this kind of model (the elastic-joint robot has its own)
    _registry: dict[str, KernelSpec] = REGISTRY

    def __init__(
        self, model: Any, *, backend: str | None = None, threads: int | None = None,
        smoothing: float | None = None, terms: Any = None,
    ) -> None:
        from robodyn.model.elastic import ElasticJointRobot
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
        #: ε of the smooth sgn(q̇) of non-smooth extension terms (None: exact sgn)
        self.smoothing = check_smoothing(smoothing)
        self._kernels: dict[str, Kernel] = {}
        self._functions: dict[str, ca.Function] = {}  # flat outputs: compiled
        self._natural: dict[str, ca.Function] = {}  # natural shapes: dyn.function
        self._klock = threading.Lock()  # guards _klocks
        self._klocks: dict[str, threading.Lock] = {}  # one per kernel: build() compiles in parallel
        self._flock = threading.RLock()  # graph construction, one at a time
        self.robot = model if isinstance(model, Robot) else None
        if terms is None:
            if self.robot is not None:
                terms = RigidBodyTerms(model)
            elif isinstance(model, ElasticJointRobot):
                terms = ElasticTerms(model)
            else:
                terms = model.numeric_kernels()
        #: the model's terms, from which every kernel's graph is built
        self.terms = terms
        self.n = terms.dims.n
        self.fingerprint = terms.fingerprint
        if self.smoothing is not None:  # other graphs: another cache key
            self.fingerprint = hashlib.sha256(f"{terms.fingerprint}\0smoothing={self.smoothing!r}".encode()).hexdigest()
        self.kernel_names = tuple(nm for nm, spec in self._registry.items() if terms.kinematics or spec.group != "kinematics")

    def _check_name(self, name: object) -> str:
        if not isinstance(name, str) or name not in self.kernel_names:
            what = f"{type(self.model).__name__} {getattr(self.model, 'name', '')!r}"
            raise ArgumentError(
                f"no kernel {name!r} for {what}: the kernels are {', '.join(self.kernel_names)}"
            )
        return name

    def function(self, name: str) -> ca.Function:
        """The ``casadi.Function`` of kernel ``name`` (for AD and optimisation), outputs in their
        natural shapes.

        Inputs are ``(size, 1)`` columns named after their signals; outputs are named after the
        kernel's outputs: vectors ``(n, 1)``, scalars ``(1, 1)``, matrices in their shape (``M``
        ``(n, n)``, ``T_base_tool`` ``(4, 4)``, ``J`` ``(6, n)``, as the NumPy methods return
        them). An output with three axes (``link_poses``, ``(n, 4, 4)``) is its matrices stacked
        vertically, ``(n·4, 4)``. Friction in it is smoothed when this kernel set was made with
        ``smoothing=ε``.

        Raises
        ------
        ArgumentError
            ``name`` is not one of :attr:`kernel_names` (the message lists them).
        """
        fn = self._natural.get(name)
        if fn is None:
            flat = self._flat_function(name)
            spec = self._registry[name]
            shapes = spec.output_shapes_for(self.terms.dims)
            if all(len(sh) <= 1 for sh in shapes):
                fn = flat  # vectors and scalars: already in their shape
            else:
                ins = [ca.SX.sym(flat.name_in(k), flat.size1_in(k)) for k in range(flat.n_in())]
                outs = flat(*ins)
                outs = [outs] if flat.n_out() == 1 else list(outs)
                shaped = []
                for o, sh in zip(outs, shapes):
                    if len(sh) == 2:
                        o = ca.reshape(o, sh[1], sh[0]).T  # row-major column -> matrix
                    elif len(sh) == 3:
                        o = ca.vertcat(*[ca.reshape(o[k * sh[1] * sh[2]:(k + 1) * sh[1] * sh[2]], sh[2], sh[1]).T
                                         for k in range(sh[0])])
                    shaped.append(o)
                fn = ca.Function(flat.name(), ins, shaped, flat.name_in(), flat.name_out())
            self._natural[name] = fn
        return fn

    def _flat_function(self, name: str) -> ca.Function:
        """The kernel's function with every output a dense column (row-major): what is compiled."""
        fn = self._functions.get(name)
        if fn is None:
            with self._flock:
                fn = self._functions.get(name)
                if fn is None:
                    fn = build_function(self.terms, self._registry[self._check_name(name)], smoothing=self.smoothing)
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
                spec = self._registry[name]
                libs = self._libraries(name) if self.backend == "compiled" else None
                fn = None if libs is not None else self._flat_function(name)
                k = make_kernel(spec, self.terms.dims, libs=libs, fn=fn, threads=self.threads)
                log.info("kernel %s ready in %.2f s", name, time.perf_counter() - t0)
                self._kernels[name] = k
                method = getattr(type(self), name, None)
                if method is not None and k._fast is not None:
                    # later calls of dyn.<name>(...) skip one Python frame: a closure with the
                    # method's signature (less self) and docstring, set on the instance
                    call = functools.update_wrapper(_fast_call(spec, k), method)
                    del call.__wrapped__  # its own signature is the bound method's
                    self.__dict__[name] = call
        return k

    def _libraries(self, name: str) -> Any:
        """The loaded library of kernel ``name``, or ``None`` after switching this set to CasADi's
        evaluator because no folder can hold compiled libraries (one warning per process)."""
        try:
            return _build.kernel_library(f"rd_{name}", self.fingerprint, lambda: self._flat_function(name))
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
        """Build (compile or load from the cache) the named kernels, by default those of this
        object's methods, in parallel.

        The graphs (Python, one at a time) are built on this thread while the compilers run:
        each kernel goes to the ``workers`` compiling threads (default: the CPU count) as soon as
        its graph exists, and a free thread takes the largest kernel waiting (the last one to
        finish is then a small one, not a derivative kernel started when the others are done).

        Raises
        ------
        ArgumentError
            A name is not one of :attr:`kernel_names`.
        """
        if names is None:
            names = tuple(nm for nm in self.kernel_names if self._registry[nm].group in self._groups)
        else:
            names = tuple(self._check_name(nm) for nm in names)
        if workers is not None:
            workers = check_threads(workers, name="workers")
        if self.backend == "compiled":
            missing = [nm for nm in names if nm not in self._kernels and not _build.is_cached(f"rd_{nm}", self.fingerprint)]
        else:
            missing = [nm for nm in names if nm not in self._kernels]
        missing_set = set(missing)
        ready = [nm for nm in names if nm not in missing_set]
        # the graphs of the kernels that usually take longest to compile first (a hint: every
        # order gives the same libraries), so that they do not start when the others are done
        hint = {nm: k for k, nm in enumerate(_BUILD_FIRST)}
        missing.sort(key=lambda nm: hint.get(nm, len(hint)))
        shim_thread = None
        if self.backend == "compiled" and missing:
            # the shared driver compiles beside the first graphs (kernel() waits for it)
            shim_thread = threading.Thread(target=_shim_or_nothing, name="robodyn-build-shim", daemon=True)
            shim_thread.start()
        waiting: list[tuple[int, int, str]] = []  # (-instructions, order, name): a heap
        sources: dict[str, Any] = {}     # name -> its generated C (compiled libraries only)
        followers: dict[str, list[str]] = {}  # content -> kernels of the same code, waiting for it
        done_content: set[str] = set()   # contents compiled in this build
        cond = threading.Condition()
        state: dict[str, Any] = {"produced": False, "error": None}

        def make(nm: str) -> None:
            """The library of kernel ``nm`` from its generated source (then loaded by kernel())."""
            src = sources.get(nm)
            if src is not None:
                try:
                    _build.compile_source(src)
                except _build._NoWritableFolder:
                    pass  # kernel() falls back to CasADi's evaluator (one warning)
            self.kernel(nm)

        def compile_loop() -> None:
            while True:
                with cond:
                    while not waiting and not state["produced"] and state["error"] is None:
                        cond.wait()
                    if state["error"] is not None or not waiting:
                        return
                    _, _, nm = heapq.heappop(waiting)
                try:
                    make(nm)
                    src = sources.get(nm)
                    if src is not None:  # then the kernels of the same code: their copies
                        with cond:
                            done_content.add(src.content)
                            same = followers.pop(src.content, [])
                        for other in same:
                            make(other)
                except BaseException as exc:  # noqa: BLE001 - re-raised on the calling thread
                    with cond:
                        if state["error"] is None:
                            state["error"] = exc
                        cond.notify_all()
                    return

        n_workers = min(workers or os.cpu_count() or 1, max(1, len(missing)))
        threads = [threading.Thread(target=compile_loop, name=f"robodyn-build-{k}", daemon=True) for k in range(n_workers)]
        for t in threads:
            t.start()
        try:
            # graph construction and code generation are Python-bound: here, one at a time,
            # while the compiler processes run
            for order, nm in enumerate(missing):
                fn = self._flat_function(nm)
                src = None
                if self.backend == "compiled":
                    src = _build.kernel_source(f"rd_{nm}", self.fingerprint, lambda fn=fn: fn)
                with cond:
                    if state["error"] is not None:
                        break
                    if src is not None:
                        sources[nm] = src
                        if src.content in followers and src.content not in done_content:
                            followers[src.content].append(nm)  # its code is being compiled: copied after
                            continue
                        if src.content not in done_content:
                            followers[src.content] = []
                    heapq.heappush(waiting, (-fn.n_instructions(), order, nm))
                    cond.notify()
        except BaseException as exc:  # noqa: BLE001
            with cond:
                if state["error"] is None:
                    state["error"] = exc
        finally:
            with cond:
                state["produced"] = True
                cond.notify_all()
            for t in threads:
                t.join()
        if shim_thread is not None:
            shim_thread.join()
        if state["error"] is not None:
            raise state["error"]
        for nm in missing:  # a follower left behind by a failed leader (not reached: errors raise)
            if nm not in self._kernels:
                self.kernel(nm)
        for nm in ready:  # cached (or built already): loading is quick
            self.kernel(nm)
        return self


#: registry kernels whose compilation usually takes longest (Panda, compiler seconds: 1.0-1.6
#: for the first four, 0.7-0.8 for the next three), built first by :meth:`_KernelSet.build`
_BUILD_FIRST = (
    "coriolis_matrix", "state_jacobians", "forward_dynamics_derivatives", "inverse_dynamics_derivatives",
    "forward_dynamics", "velocity_state_equations", "momentum_state_equations",
)


def _shim_or_nothing() -> None:
    """Build (or load) the shared driver; an error shows again where a kernel needs it."""
    try:
        _build.shim()
    except KernelBuildError:
        pass


def make_kernel(
    spec: KernelSpec, dims: Any, *, libs: Any = None, fn: ca.Function | None = None, threads: int | None = None
) -> Kernel:
    """The evaluator of one kernel spec for a model of sizes ``dims``: compiled when ``libs``
    (the loaded library) is given, else on CasADi's evaluator with ``fn``."""
    return Kernel(
        spec.name, spec.inputs, spec.input_sizes_for(dims), [o.name for o in spec.outputs],
        spec.output_shapes_for(dims), backend="compiled" if libs is not None else "casadi", libs=libs, fn=fn,
        threads=threads, result_type=spec.result_type, nonfinite_cause=spec.nonfinite_cause,
    )


# ---------------------------------------------------------------------------- methods from the registry
# The methods of Dynamics, Kinematics and SystemDynamics are made from the registry: one per
# kernel, with the kernel's inputs as parameters (keywords work), ``out=`` and the docstring of
# its spec. The code is generated from registry identifiers only (checked there: lower-case
# names of the signal vocabulary), so that the signature is a real one and the per-call cost
# stays one Python frame.

def _compile(source: str, name: str, namespace: dict[str, Any]) -> Any:
    exec(compile(source, f"<robodyn.kernels.dynamics: {name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]


def _method(spec: KernelSpec) -> Any:
    """The method ``dyn.<kernel>(*inputs, out=None)`` of one registry kernel."""
    params = ", ".join(spec.inputs)
    source = (
        f"def {spec.name}(self, {params}, *, out=None):\n"
        f"    return self.kernel({spec.name!r})({params}, out=out)\n"
    )
    method = _compile(source, spec.name, {})
    method.__doc__ = spec.docstring()
    method.__module__ = __name__
    return method


@functools.lru_cache(maxsize=None)
def _fast_call_maker(inputs: tuple[str, ...], n_out: int) -> Any:
    """A maker of fast closures for kernels of these inputs and number of outputs."""
    params = ", ".join(inputs)
    results = ", ".join(f"r{k}" for k in range(n_out))
    shapes = ", ".join(f"s{k}" for k in range(n_out))
    empties = "; ".join(f"r{k} = empty(s{k})" for k in range(n_out))
    ret = "r0" if n_out == 1 else f"result({results})"
    source = (
        f"def make(k, fast, empty, shapes, result):\n"
        f"    {shapes}, = shapes\n"
        f"    def call({params}, *, out=None):\n"
        f"        if out is None:\n"
        f"            {empties}\n"
        f"            if fast({params}, {results}):\n"
        f"                return {ret}\n"
        f"        return k({params}, out=out)\n"
        f"    return call\n"
    )
    return _compile(source, "make", {})


def _fast_call(spec: KernelSpec, k: Kernel) -> Any:
    """A closure for a compiled kernel: straight to its C entry for single samples of float64
    C-contiguous vectors, else through :class:`Kernel` (checks, batches, errors)."""
    make = _fast_call_maker(spec.inputs, k.n_out)
    return make(k, k._fast, np.empty, k.out_shapes, k.result_type)


def _install_methods(cls: type, group: str, registry: dict[str, KernelSpec] = REGISTRY) -> None:
    for spec in registry.values():
        if spec.group == group:
            setattr(cls, spec.name, _method(spec))


class _DynamicsMethods:
    """The dynamic-model methods shared by robots and Lagrangian systems (made from the registry)."""

    kernel: Any


class Kinematics(_KernelSet):
    """Forward kinematics and the geometric Jacobian of a robot (see ``rd.kinematics``).

    Its methods are the kinematics kernels of the registry: ``fk``, ``link_poses``, ``jacobian``.
    """

    _groups = ("kinematics",)


class Dynamics(Kinematics, _DynamicsMethods):
    """The numeric dynamic model ``(M(q) + B_m) q̈ + c(q, q̇) + g(q) + τ_f(q̇) = τ`` of a robot.

    One method per kernel of the registry (:data:`robodyn.graphs.registry.REGISTRY`), each taking
    batch-first arrays: ``q``, ``qd``, ``qdd``, ``tau`` of shape ``(n,)`` or ``(..., n)``; batch
    axes broadcast (a single ``q`` against many ``qd``). Unbatched input gives unbatched output;
    ``out=`` takes a preallocated C-contiguous float64 result (for kernels with several outputs,
    one array per output). Kernels with several outputs return a named tuple of arrays. Motor
    inertia ``B_m`` and friction ``τ_f`` are included where the robot has them in
    ``inverse_dynamics``, ``mass_matrix``, ``forward_dynamics``, ``kinetic_energy`` and the
    derivatives; ``rigid_inverse_dynamics``, ``coriolis``, ``gravity``, ``coriolis_matrix`` are the
    rigid-body terms and ``friction_torque`` the friction alone. Friction takes the exact
    ``sgn(q̇)`` unless ``smoothing=ε`` was given (``tanh(q̇/ε)``).

    Every method raises :class:`robodyn.ShapeError` for arrays of the wrong shape (ragged,
    complex and object input included) and :class:`robodyn.NumericalError` when its result
    holds inf or NaN although every input of the sample is finite (e.g. forward dynamics with
    a singular mass matrix; a batch names its first such sample). Non-finite inputs propagate
    to the result without an error. After an error the contents of ``out=`` are unspecified.
    """

    _groups = ("dynamics", "kinematics")

    def __repr__(self) -> str:
        return f"Dynamics({self.model!r}, backend={self.backend!r})"


class StatefulDynamics(Dynamics):
    """The numeric dynamics of a robot with LuGre friction: the state is ``(q, q̇, z)``, ``z`` the
    bristle deflections (``n_z = n``, rad or m; ``robot.state_layout``).

    The methods of :class:`Dynamics`, from :data:`robodyn.graphs.registry.STATEFUL_REGISTRY`:
    every kernel whose value depends on the friction takes ``z`` as its last input —
    ``inverse_dynamics(q, qd, qdd, z)``, ``friction_torque(qd, z)``, ``forward_dynamics(q, qd,
    tau, z)``, ``motor_inverse_dynamics(q, qd, qdd, z)`` and the two derivative kernels
    (derivatives in ``q`` and ``q̇`` at fixed ``z``) — and ``friction_state_derivative(qd, z)``
    gives ``ż``. The other kernels are those of :class:`Dynamics`. ``z`` has the batch rules of
    the other inputs. The LuGre terms are the same with and without ``smoothing=`` (``|q̇|`` is
    kept exact).
    """

    _registry = STATEFUL_REGISTRY

    def __repr__(self) -> str:
        return f"StatefulDynamics({self.model!r}, backend={self.backend!r})"


class SystemDynamics(_KernelSet, _DynamicsMethods):
    """Numeric kernels of a Lagrangian system or symbolic model: the methods of
    :class:`Dynamics` without the kinematics (the model has no end effector), computed by the
    same registry builders from the terms of its closed form."""

    _groups = ("dynamics",)

    def __repr__(self) -> str:
        return f"SystemDynamics({self.model!r}, backend={self.backend!r})"


class ElasticDynamics(_KernelSet):
    """Numeric kernels of an :class:`robodyn.ElasticJointRobot`: n = 2N coordinates ``(q, θ)``
    (links, then motors after the reduction), N motor-torque inputs.

    Its methods are the kernels of :data:`robodyn.graphs.registry.ELASTIC_REGISTRY`:
    ``mass_matrix`` ``blockdiag(M(q), B_m)``, ``coriolis`` ``(c, 0)``, ``gravity`` ``(g, 0)``
    (gravity only), ``elastic_torque`` ``(e, −e)`` with ``e = K (q − θ) + D (q̇ − θ̇)``,
    ``coriolis_matrix``, ``inverse_dynamics`` (generalized forces of the 2N coordinates: the
    sum of the four), ``forward_dynamics(q, qd, tau)`` with ``q``, ``qd`` of size 2N and ``tau``
    of size N, ``kinetic_energy`` (with ``½ θ̇ᵀ B_m θ̇``) and ``potential_energy`` (with
    ``½ (q − θ)ᵀ K (q − θ)``), and ``link_inverse_dynamics(q, qd, qdd, qddd, qdddd)`` (N-sized
    inputs: the link trajectory's jet → ``(theta, thetad, thetadd, tau)``; only without damping,
    else an :class:`robodyn.ArgumentError`). Shapes, batches, ``out=`` and errors as for
    :class:`Dynamics`. No kinematics kernels: take ``rd.kinematics(elastic.robot)`` with the link positions.
    """

    _groups = ("dynamics",)
    _registry = ELASTIC_REGISTRY

    def __init__(self, model: Any, **options: Any) -> None:
        super().__init__(model, **options)
        if model.has_damping:  # not listed (build() builds them all), refused by name below
            self.kernel_names = tuple(nm for nm in self.kernel_names if nm != "link_inverse_dynamics")

    def _check_name(self, name: object) -> str:
        if name == "link_inverse_dynamics" and self.model.has_damping:
            from robodyn.graphs.elastic import damped_refusal

            raise ArgumentError(damped_refusal(self.model))
        return super()._check_name(name)

    def __repr__(self) -> str:
        return f"ElasticDynamics({self.model!r}, backend={self.backend!r})"


_install_methods(Kinematics, "kinematics")
_install_methods(_DynamicsMethods, "dynamics")
_install_methods(ElasticDynamics, "dynamics", ELASTIC_REGISTRY)
_install_methods(StatefulDynamics, "dynamics", STATEFUL_REGISTRY)


# The objects of rd.dynamics/rd.kinematics, per model and options. A kernel set holds its model
# (dyn.model), so the cache holds the sets only weakly (a strong value would keep every model
# ever passed alive: a WeakKeyDictionary whose values refer to their keys never frees) and
# keeps the most recently used ones alive in a small LRU, so that ``rd.dynamics(robot)`` in a
# loop finds the same object instead of loading the kernels again.
_cache: "weakref.WeakKeyDictionary[Any, dict[tuple, weakref.ref[_KernelSet]]]" = weakref.WeakKeyDictionary()
_recent: "collections.OrderedDict[int, _KernelSet]" = collections.OrderedDict()
_RECENT = 16


def _cached(cls: type, robot: Any, backend: str | None, threads: int | None, smoothing: float | None = None) -> Any:
    from robodyn.model.elastic import ElasticJointRobot
    from robodyn.model.robot import Robot

    if isinstance(robot, Robot):
        if cls is Dynamics and robot.friction is not None and robot.friction.n_z:
            cls = StatefulDynamics
    else:
        if cls is Dynamics and isinstance(robot, ElasticJointRobot):
            cls = ElasticDynamics
        elif cls is Dynamics and isinstance(robot, ClosedFormSource):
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
    smoothing = check_smoothing(smoothing)
    per_robot = _cache.setdefault(robot, {})
    key = (cls, choice, resolve_backend(choice), threads, smoothing)
    ref = per_robot.get(key)
    obj = ref() if ref is not None else None
    if obj is None:
        obj = cls(robot, backend=choice, threads=threads, smoothing=smoothing)
        per_robot[key] = weakref.ref(obj)
    _recent[id(obj)] = obj
    _recent.move_to_end(id(obj))
    while len(_recent) > _RECENT:
        _recent.popitem(last=False)
    return obj


def dynamics(
    robot: Any, *, backend: str | None = None, threads: int | None = None, smoothing: float | None = None
) -> Dynamics:
    """The numeric dynamics of ``robot`` (cached per robot and options).

    Parameters
    ----------
    robot : Robot, LagrangianSystem, SymbolicModel or ElasticJointRobot
        A Lagrangian system (e.g. the parallelogram) or symbolic model gets the same kernels
        from its closed form (:class:`SystemDynamics`: no kinematics); an elastic-joint robot
        gets the kernels of its 2N coordinates (:class:`ElasticDynamics`).
    backend : {"auto", "compiled", "casadi"}, optional
        ``auto`` (default: ``$ROBODYN_BACKEND``, else auto) compiles with the system C compiler
        when there is one and a folder can hold the libraries, else uses CasADi's evaluator
        after one warning; ``compiled`` raises instead of falling back.
    threads : int, optional
        Threads (>= 1) used for batches of 2048 samples and more (default ``$ROBODYN_THREADS``
        or the CPU count).
    smoothing : float, optional
        ε > 0 (rad/s or m/s): every kernel replaces ``sgn(q̇)`` in the non-smooth friction terms
        (Coulomb, Stribeck) by ``tanh(q̇/ε)``, smooth for AD and IPOPT (``dyn.function(name)``).
        ``None`` (default): the exact ``sgn``. No effect on a model without such terms.

    Returns
    -------
    Dynamics, StatefulDynamics, SystemDynamics or ElasticDynamics
        The same object for the same model and options; a robot with LuGre friction gets a
        :class:`StatefulDynamics` (kernels with the bristle states ``z``).

    Raises
    ------
    ArgumentError
        ``robot`` is not a model, or ``backend``/``threads``/``smoothing`` (or the environment
        variables) have values that are not allowed.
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
    >>> d = dyn.inverse_dynamics_derivatives([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    >>> d.dtau_dq.shape, d.M.shape
    ((2, 2), (2, 2))
    """
    return _cached(Dynamics, robot, backend, threads, smoothing)


def kinematics(robot: Any, *, backend: str | None = None, threads: int | None = None) -> Kinematics:
    """Forward kinematics and Jacobian kernels of ``robot`` (cached per robot).

    Parameters, errors and warnings as for :func:`dynamics`; ``robot`` must be a
    :class:`robodyn.Robot`.
    """
    return _cached(Kinematics, robot, backend, threads)


register_dynamics(dynamics)  # robot.dynamics() reaches the kernels without model/ importing them
