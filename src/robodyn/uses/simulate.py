"""``rd.simulate``: the motion of a model under given torques or a controller (direct dynamics).

Fixed-step methods (``"rk4"``, ``"euler"``: semi-implicit Euler) run as a compiled C loop over
the steps (:mod:`robodyn.kernels.rollout`), batches of runs across threads; the adaptive and
stiff methods are SciPy's ``solve_ivp`` (``"rk45"``, ``"dop853"``, ``"radau"``, ``"bdf"``) on
the compiled closed-loop right-hand side, with its exact Jacobian (AD) for the implicit ones.
robodyn writes no adaptive integrator of its own.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from robodyn.errors import ArgumentError, NumericalError, ShapeError, SimulationError
from robodyn.kernels.evaluate import check_threads, default_threads
from robodyn.kernels.rollout import StepKernels
from robodyn.uses.controllers import ComputedTorque, Controller

__all__ = ["simulate", "SimulationResult", "SolverStats", "METHODS"]

FIXED = ("rk4", "euler")
ADAPTIVE = {"rk45": "RK45", "dop853": "DOP853", "radau": "Radau", "bdf": "BDF"}
METHODS = FIXED + tuple(ADAPTIVE)
#: default tolerances of the adaptive methods
RTOL, ATOL = 1e-8, 1e-10
#: a compiled run shows progress when it has at least this many steps × runs
_PROGRESS_MIN = 200_000
_CHUNKS = 50
#: a compiled call takes at most this many steps × runs (or 1/_CHUNKS of the run): Ctrl-C and the
#: progress bar are seen only between calls
_CHUNK_WORK = 1_000_000


@dataclass(frozen=True)
class SolverStats:
    """How a simulation was computed.

    Attributes
    ----------
    method : str
    dt : float
        Output (and, for fixed-step methods, integration) step, s.
    n_steps : int
        Steps of the output grid per run.
    n_runs : int
    compiled : bool
        Whether the fixed-step loop ran in C (False: a Python controller, or CasADi's evaluator).
    nfev, njev, nlu : tuple of int
        Per run: right-hand-side evaluations, Jacobian evaluations and LU factorizations
        (SciPy's counts for the adaptive methods; ``nfev`` is 4 or 1 per step for RK4/Euler).
    wall_time : float
        Seconds spent integrating (without building kernels and the energies afterwards).
    """

    method: str
    dt: float
    n_steps: int
    n_runs: int
    compiled: bool
    nfev: tuple[int, ...]
    njev: tuple[int, ...]
    nlu: tuple[int, ...]
    wall_time: float


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Samples of a simulated motion on the grid ``t = 0, dt, …, t_final``.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times, s.
    q, qd : ndarray, shape (..., N, n)
        Coordinates (rad or m) and velocities (rad/s or m/s); the batch axes ``...`` are those
        of the initial states (none for one run). For an elastic-joint robot the n = 2N
        coordinates are the link positions, then the motor ones.
    tau : ndarray, shape (..., N, n_u)
        Applied inputs (after saturation), N·m (R) or N (P): the torque acting at each sample.
    z : ndarray, shape (..., N, n_z)
        Internal states of the extensions (LuGre bristles; ``n_z = 0`` for most models).
    stats : SolverStats
    qdd : ndarray, shape (..., N, n)
        Accelerations (rad/s² or m/s²) at the samples under the applied inputs; computed from
        the batch kernels on first access (not part of the simulation's cost), NaN where a
        failed run's samples are not finite.
    kinetic_energy, potential_energy, energy : ndarray, shape (..., N)
        J, on first access likewise.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    z: np.ndarray
    stats: SolverStats = field(repr=False)
    dynamics: Any = field(repr=False, default=None)
    partial: bool = field(repr=False, default=False)

    def _derived(self) -> dict[str, np.ndarray]:
        cache = self.__dict__.get("_derived_cache")
        if cache is None:
            dyn, q, qd, tau, z = self.dynamics, self.q, self.qd, self.tau, self.z
            try:
                qdd = dyn.forward_dynamics(q, qd, tau, z) if z.shape[-1] else dyn.forward_dynamics(q, qd, tau)
                T = dyn.kinetic_energy(q, qd)
                U = dyn.potential_energy(q)
            except NumericalError:
                if not self.partial:
                    raise
                qdd = np.full(q.shape, np.nan)  # the last samples of a failed run: no finite accelerations
                T = np.full(q.shape[:-1], np.nan)
                U = np.full(q.shape[:-1], np.nan)
            for a in (qdd, T, U):
                a.setflags(write=False)
            cache = {"qdd": qdd, "T": T, "U": U}
            self.__dict__["_derived_cache"] = cache  # frozen: set once, bypassing __setattr__
        return cache

    @property
    def qdd(self) -> np.ndarray:
        """Accelerations at the samples ``(..., N, n)`` (see the class docstring)."""
        return self._derived()["qdd"]

    @property
    def kinetic_energy(self) -> np.ndarray:
        """Kinetic energy ``(..., N)``, J."""
        return self._derived()["T"]

    @property
    def potential_energy(self) -> np.ndarray:
        """Potential energy ``(..., N)``, J."""
        return self._derived()["U"]

    @property
    def energy(self) -> np.ndarray:
        """Total energy ``T + U`` ``(..., N)``, J."""
        return self.kinetic_energy + self.potential_energy

    def __repr__(self) -> str:
        return (f"SimulationResult({self.stats.method}, {len(self.t)} samples, t_final = {self.t[-1]:g} s, "
                f"batch {self.q.shape[:-2]}, n = {self.q.shape[-1]})")


# ---------------------------------------------------------------------------- argument checks
def _scalar(value: Any, name: str, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ArgumentError(f"simulate: {name} must be a real number, got {type(value).__name__} {value!r:.60}")
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0):
        raise ArgumentError(f"simulate: {name} must be finite and > 0, got {value!r}")
    return v


def _states(value: Any, size: int, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise ShapeError(f"simulate: {name} must have shape ({size},) or (B, {size}), got a ragged or "
                         f"non-numeric {type(value).__name__}") from None
    if arr.dtype.kind not in "fiu":
        raise ShapeError(f"simulate: {name} must have shape ({size},) or (B, {size}) and hold real numbers, "
                         f"got dtype {arr.dtype} of shape {arr.shape}")
    arr = arr.astype(np.float64)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise ShapeError(f"simulate: {name} must have shape ({size},) or (B, {size}), got {arr.shape}")
    if not np.isfinite(arr).all():
        i = np.argwhere(~np.isfinite(arr))[0]
        raise ArgumentError(f"simulate: {name} holds {arr[tuple(i)]} at index {tuple(int(k) for k in i)}; "
                            "initial states must be finite")
    return arr


def _limits(model: Any, n_u: int) -> np.ndarray:
    """``tau_max`` ``(n_u,)`` of the model's inputs (``inf`` where unlimited)."""
    robot = model if hasattr(model, "limits") else getattr(model, "robot", None)
    lim = getattr(getattr(robot, "limits", None), "tau_max", None)
    if lim is None or np.shape(lim) != (n_u,):
        return np.full(n_u, np.inf)
    return np.abs(np.asarray(lim, float))


def _batch_of(arrays: list[np.ndarray], tails: list[int]) -> tuple[int, ...]:
    shapes = [a.shape[: a.ndim - t] for a, t in zip(arrays, tails)]
    try:
        return tuple(np.broadcast_shapes(*shapes))
    except ValueError:
        raise ShapeError("simulate: the batch axes of q0, qd0, z0 and torque do not broadcast: "
                         + ", ".join(str(s) for s in shapes)) from None


def _torque_samples(torque: Any, n_steps: int, n_u: int, t: np.ndarray) -> tuple[np.ndarray, int]:
    """Torque samples ``(..., N + 1 or 1, n_u)`` and the number of their trailing axes (1 or 2)."""
    const = False
    if torque is None:
        return np.zeros((1, n_u)), 2
    if callable(torque):
        rows = []
        for tk in t:
            v = np.asarray(torque(float(tk)))
            if v.dtype.kind not in "fiu" or v.ndim == 0 or v.shape[-1] != n_u:
                raise ShapeError(f"simulate: torque(t) must return an array of shape ({n_u},) or (..., {n_u}) "
                                 f"of real numbers, got {v.dtype} {v.shape} at t = {tk:g} s")
            rows.append(v.astype(np.float64))
        try:
            arr = np.stack(np.broadcast_arrays(*rows), axis=-2)
        except ValueError:
            raise ShapeError("simulate: torque(t) returned arrays of different shapes") from None
        tails = 2
    else:
        try:
            arr = np.asarray(torque)
        except (TypeError, ValueError):
            arr = np.asarray(None)
        if arr.dtype.kind not in "fiu" or arr.ndim == 0 or arr.shape[-1] != n_u:
            raise ShapeError(
                f"simulate: torque must be None, a function of t, an array of shape ({n_u},) (constant), "
                f"({n_steps}, {n_u}) (one row per step, held over the step) or (B, {n_steps}, {n_u}); got "
                f"{type(torque).__name__} of shape {getattr(arr, 'shape', None)} and dtype {arr.dtype}"
            )
        arr = arr.astype(np.float64)
        if arr.ndim == 1:
            arr, tails = arr[None, :], 2
            const = True
        else:
            if arr.shape[-2] not in (n_steps, n_steps + 1):
                raise ShapeError(
                    f"simulate: torque samples must have {n_steps} rows (one per step of dt up to t_final; "
                    f"{n_steps + 1} with the value at t_final), shape ({n_steps}, {n_u}) or (B, {n_steps}, {n_u}), "
                    f"got {arr.shape}"
                )
            tails = 2
    if not np.isfinite(arr).all():
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ArgumentError(f"simulate: torque holds {arr[idx]} at index {idx}; torques must be finite")
    if not const and arr.shape[-2] == n_steps:
        arr = np.concatenate([arr, arr[..., -1:, :]], axis=-2)  # the last sample, held to t_final
    return arr, tails


# ---------------------------------------------------------------------------- simulate
def simulate(
    dyn: Any, q0: Any, qd0: Any, t_final: float, *, torque: Any = None, controller: Any = None,
    dt: float = 1e-3, method: str = "rk4", rtol: float | None = None, atol: float | None = None,
    saturate: bool = True, z0: Any = None, progress: bool | None = None, threads: int | None = None,
) -> SimulationResult:
    """Simulate the model of ``dyn`` from ``(q0, q̇0)`` over ``[0, t_final]``.

    ``M(q) q̈ + c + g (+ B_m q̈ + τ_f) = τ`` (for an elastic-joint robot its 2N equations) is
    integrated with ``τ`` from ``torque`` or ``controller``; the result holds the samples on the
    grid ``t = 0, dt, …, t_final``.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        ``rd.dynamics(model)``.
    q0, qd0 : array_like, shape (n,) or (B, n)
        Initial coordinates (rad or m) and velocities (rad/s or m/s); a batch ``(B, n)`` (or any
        batch axes) simulates B runs at once, size-1 axes broadcast.
    t_final : float
        Duration, s, a whole multiple of ``dt``.
    torque : None, array_like or callable, optional
        Inputs, N·m (R) or N (P), ``n_u`` per sample: ``None`` (zero), ``(n_u,)`` constant,
        ``(N_steps, n_u)`` one row per step (``N_steps = t_final / dt``; ``N_steps + 1`` rows give
        the value at ``t_final`` too), ``(B, N_steps, n_u)`` per run, or a function ``torque(t)``
        returning ``(n_u,)`` or ``(B, n_u)``, sampled on the grid. Every such input is held
        constant over its step (zero-order hold), for every method.
    controller : Controller or callable, optional
        ``rd.controllers.PD``, ``PDGravity`` or ``ComputedTorque`` (compiled into the loop), or a
        Python function ``controller(t, q, qd) -> tau`` (q, qd of the batch shape of the
        runs, ``tau`` ``(..., n_u)``): called in every stage of every step (4 calls per RK4 step,
        the whole batch at once), much slower than a built-in controller. Both kinds are
        continuous-time laws, evaluated at each stage's state. Not together with ``torque``.
    dt : float, optional
        Step, s (default 1 ms): the integration step of ``"rk4"``/``"euler"``, the output grid of
        the adaptive methods.
    method : {"rk4", "euler", "rk45", "dop853", "radau", "bdf"}, optional
        ``"rk4"`` (classical Runge–Kutta) and ``"euler"`` (semi-implicit: ``q̇⁺ = q̇ +
        dt q̈``, ``q⁺ = q + dt q̇⁺``; symplectic only where M(q) is constant: on the 2R its energy
        error grows with time) run compiled; the others are ``scipy.integrate.solve_ivp``
        (``"radau"``, ``"bdf"`` with the exact Jacobian of the closed loop, except for a Python
        controller, whose Jacobian SciPy estimates by finite differences); batches loop over runs.
    rtol, atol : float, optional
        Tolerances of the adaptive methods (default 1e-8 and 1e-10); not allowed with the
        fixed-step ones.
    saturate : bool, optional
        Clip every applied torque to ``±tau_max`` of the robot (where finite; elastic robots: the
        links' limits on the motor torques), inside the loop. The recorded ``tau`` is the
        clipped one.
    z0 : array_like, shape (n_z,) or (B, n_z), optional
        Initial extension states (LuGre bristle deflections, m or rad); zero by default. Only
        for models with such states.
    progress : bool, optional
        Show a progress bar (tqdm, on stderr): ``None`` (default) for long runs when stderr is a
        terminal, ``True`` always, ``False`` never.
    threads : int, optional
        Threads for a batch of runs in the compiled loop (default: those of ``dyn``, else
        ``$ROBODYN_THREADS`` or the CPU count).

    Returns
    -------
    SimulationResult
        ``t`` ``(N,)``; ``q``, ``qd``, ``qdd`` ``(..., N, n)``; ``tau`` ``(..., N, n_u)``;
        ``kinetic_energy``, ``potential_energy`` ``(..., N)``; ``z``; ``stats``. ``qdd`` and the
        energies are computed afterwards by the batch kernels from the states and applied torques.

    Raises
    ------
    ArgumentError
        An option has a value that is not allowed (unknown method, ``t_final`` not a multiple
        of ``dt``, non-finite initial states or torques, both ``torque`` and ``controller``, ...).
    ShapeError
        ``q0``, ``qd0``, ``z0``, ``torque`` or a controller's output have the wrong shape.
    SimulationError
        A run's state (or torque) turned non-finite, or the solver failed: the message names
        the time and the run; ``.result`` holds the samples up to the last good one (all runs),
        ``.time`` and ``.run`` the failure.

    Examples
    --------
    >>> import numpy as np, robodyn as rd
    >>> dyn = rd.dynamics(rd.models.pendulum())
    >>> res = rd.simulate(dyn, [0.5], [0.0], 1.0, dt=0.01)
    >>> res.q.shape, float(res.t[-1])
    ((101, 1), 1.0)
    """
    if not hasattr(dyn, "terms") or not hasattr(dyn, "kernel"):
        raise ArgumentError(f"simulate: dyn must be the numeric dynamics of a model (rd.dynamics(model)), "
                            f"got {type(dyn).__name__} {dyn!r:.60}")
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise ArgumentError(f"simulate: method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
    method = method.lower()
    t_final = _scalar(t_final, "t_final")
    dt = _scalar(dt, "dt")
    ratio = t_final / dt
    if not math.isfinite(ratio) or ratio > 2.0 ** 53:  # no step count a float can hold exactly
        raise ArgumentError(f"simulate: t_final / dt = {t_final!r} s / {dt!r} s is too many steps to take")
    n_steps = int(round(ratio))
    if n_steps < 1 or abs(n_steps * dt - t_final) > 1e-9 * t_final:
        raise ArgumentError(f"simulate: t_final = {t_final!r} s must be a whole multiple (>= 1) of dt = {dt!r} s")
    if method in FIXED:
        if rtol is not None or atol is not None:
            raise ArgumentError(f"simulate: rtol and atol apply to the adaptive methods "
                                f"({', '.join(ADAPTIVE)}), not to method={method!r}")
    else:
        rtol = RTOL if rtol is None else _scalar(rtol, "rtol")
        atol = ATOL if atol is None else _scalar(atol, "atol")
    if not isinstance(saturate, (bool, np.bool_)):
        raise ArgumentError(f"simulate: saturate must be True or False, got {saturate!r}")
    if progress is not None and not isinstance(progress, (bool, np.bool_)):
        raise ArgumentError(f"simulate: progress must be True, False or None, got {progress!r}")
    threads = (dyn.threads or default_threads()) if threads is None else check_threads(threads, name="simulate: threads")
    if torque is not None and controller is not None:
        raise ArgumentError("simulate: give torque or controller, not both")

    kind = "python" if (controller is not None and not isinstance(controller, Controller)) else None
    if controller is not None and kind is None and not isinstance(controller, Controller):  # pragma: no cover
        raise ArgumentError("simulate: unknown controller")
    if kind == "python" and not callable(controller):
        raise ArgumentError(f"simulate: controller must be rd.controllers.PD/PDGravity/ComputedTorque or a "
                            f"function (t, q, qd) -> tau, got {type(controller).__name__}")
    law = controller.law if isinstance(controller, Controller) else "input"
    sk = _step_kernels(dyn, law)
    n, n_u, n_z, n_x = sk.sm.n, sk.n_u, sk.sm.n_z, sk.n_x
    if isinstance(controller, Controller) and n_u != n:
        raise ArgumentError(
            f"simulate: the built-in controllers need one input per coordinate; {type(dyn.model).__name__} "
            f"{getattr(dyn.model, 'name', '')!r} has n = {n} coordinates and {n_u} inputs (give torque= or a "
            "Python controller(t, q, qd) -> tau)"
        )
    try:
        t = np.arange(n_steps + 1) * dt
    except (ValueError, MemoryError):  # e.g. 1e12 steps: the samples do not fit in memory
        raise ArgumentError(f"simulate: t_final / dt = {n_steps} steps: too many samples to hold in memory "
                            f"(t_final = {t_final!r} s, dt = {dt!r} s)") from None
    t[-1] = t_final

    q0a = _states(q0, n, "q0")
    qd0a = _states(qd0, n, "qd0")
    if z0 is None:
        z0a = np.zeros(n_z)
    else:
        if n_z == 0:
            raise ArgumentError(f"simulate: z0 is only for models with extension states; "
                                f"{getattr(dyn.model, 'name', 'this model')!r} has none")
        z0a = _states(z0, n_z, "z0")
    arrays, tails = [q0a, qd0a, z0a], [1, 1, 1]
    W = None
    if law == "input" and kind is None:
        W, tt = _torque_samples(torque, n_steps, n_u, t)
        arrays.append(W)
        tails.append(tt)
    batch = _batch_of(arrays, tails)
    B = math.prod(batch) if batch else 1
    x0 = np.empty((B, n_x))
    x0[:, :n] = np.broadcast_to(q0a, batch + (n,)).reshape(B, n)
    x0[:, n:2 * n] = np.broadcast_to(qd0a, batch + (n,)).reshape(B, n)
    x0[:, 2 * n:] = np.broadcast_to(z0a, batch + (n_z,)).reshape(B, n_z)

    tau_max = _limits(dyn.model, n_u) if saturate else np.full(n_u, np.inf)
    P = [np.array([dt]), -tau_max, tau_max]
    sampler = None
    if isinstance(controller, Controller):
        gains = controller.resolve(n)
        P += [gains["kp"], gains["kd"]]
        if law == "computed_torque":
            ref_t = gains["t"]
            if ref_t[0] > 1e-12 * t_final or ref_t[-1] < t_final * (1 - 1e-12):
                raise ArgumentError(
                    f"ComputedTorque: the reference spans [{ref_t[0]:g}, {ref_t[-1]:g}] s; it must cover "
                    f"the simulated [0, {t_final:g}] s"
                )
            sampler = ComputedTorque.sampler(gains)
            if method == "rk4":
                W = np.concatenate([sampler(t), sampler(t + 0.5 * dt), sampler(t + dt)], axis=-1)[None]
                W[0, -1, 3 * n:] = np.concatenate([W[0, -1, :3 * n]] * 2)  # the record at t_final
            else:
                W = sampler(t)[None]
        else:
            W = np.concatenate([gains["q_ref"], gains["qd_ref"]])[None, None]
    elif W is not None:
        if W.ndim == 2 or all(d == 1 for d in W.shape[:-2]):
            W = W.reshape((1,) + W.shape[-2:])  # shared by every run (stride 0)
        else:
            W = np.broadcast_to(W, batch + W.shape[-2:]).reshape((B,) + W.shape[-2:])
        W = np.ascontiguousarray(W)
    P = np.ascontiguousarray(np.concatenate(P))
    if isinstance(controller, Controller) and method in FIXED:
        _check_explicit_step(dyn, law, gains, x0[:, :n], dt, method)
    show = _progress_wanted(progress, B * n_steps)

    if method in FIXED and kind is None:
        sk.loop_kernel(method)  # built (or loaded) before the clock starts
    elif method in FIXED:
        sk.rhs()
    else:
        sk.rhs()
        if ADAPTIVE[method] in ("Radau", "BDF") and kind is None:
            sk.jacobian()
    t0 = _time.perf_counter()
    if method in FIXED:
        if kind == "python":
            X, TAU, fail, nfev = _fixed_python(sk, method, controller, x0, P, t, batch, show)
            compiled = False
        else:
            X, TAU, fail = _fixed_compiled(sk, method, x0, np.ascontiguousarray(W), P, n_steps, threads, show)
            compiled = sk.loop_kernel(method).backend == "compiled"
            nfev = (n_steps * (4 if method == "rk4" else 1),) * B
        njev = nlu = (0,) * B
    else:
        X, TAU, fail, (nfev, njev, nlu) = _adaptive(
            sk, ADAPTIVE[method], law, kind, controller, sampler, W, x0, P, t, batch, rtol, atol, show)
        compiled = False
    wall = _time.perf_counter() - t0
    stats = SolverStats(method, dt, n_steps, B, compiled, tuple(nfev), tuple(njev), tuple(nlu), wall)

    if fail is None:
        fail = _bristle_bound_failure(dyn, X, x0, n, n_z)
    if fail is not None:
        k_good, run, why = fail
        cut = tuple(a[:, :k_good + 1] for a in X) if isinstance(X, tuple) else X[:, :k_good + 1]
        partial = _result(dyn, sk, t[:k_good + 1], cut, TAU[:, :k_good + 1], batch, stats, partial=True)
        at = run if not batch else (run if len(batch) == 1 else tuple(int(i) for i in np.unravel_index(run, batch)))
        t_bad = float(t[min(k_good + 1, n_steps)])
        where = f"run {at} of a batch of shape {batch}" if batch else "the run"
        raise SimulationError(
            f"simulate ({method}): {where} {why} at t = {t_bad:g} s (last finite sample at t = {t[k_good]:g} s); "
            f"the samples up to it are on this error's .result",
            result=partial, time=t_bad, run=(at if batch else None),
        )
    return _result(dyn, sk, t, X, TAU, batch, stats)


#: |h λ| of the fastest closed-loop mode an explicit step keeps stable (RK4: its stability region
#: reaches 2.78 on the negative real axis; semi-implicit Euler: 2 for a damped mode)
_STABLE_H_LAMBDA = {"rk4": 2.78, "euler": 2.0}


def _check_explicit_step(dyn: Any, law: str, gains: dict, q0: np.ndarray, dt: float, method: str) -> None:
    """Refuse a fixed step too long for the linear part of a built-in controller's closed loop.

    The loop ``ẍ = −M⁻¹(K_p e + K_d ė)`` (computed torque: ``ë = −K_p e − K_d ė``) at the initial
    states; beyond the method's stability limit an unsaturated run blows up (a SimulationError)
    but a saturated one stays finite and chatters: a wrong run, not a failed one. Checked at
    ``q0`` only (M(q) changes along the motion).
    """
    n = q0.shape[1]
    kp, kd = np.diag(gains["kp"]), np.diag(gains["kd"])
    if law == "computed_torque":
        Minv = np.eye(n)[None]
    else:
        Minv = np.linalg.inv(dyn.mass_matrix(q0).reshape(-1, n, n))
    A = np.zeros((Minv.shape[0], 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Minv @ kp
    A[:, n:, n:] = -Minv @ kd
    lam = np.max(np.abs(np.linalg.eigvals(A)), axis=1)  # (B,)
    r = int(np.argmax(lam))
    limit = _STABLE_H_LAMBDA[method]
    if lam[r] * dt > limit:
        raise ArgumentError(
            f"simulate ({method}): dt = {dt:g} s is too long for the closed loop of {type(dyn.model).__name__}"
            f" under these gains: its fastest mode at q0 (run {r}) has |λ| = {lam[r]:.4g} 1/s, and {method} "
            f"is stable for dt |λ| <= {limit:g}, dt <= {limit / lam[r]:.3g} s (a saturated run would chatter, "
            "finite and wrong); take a smaller dt or method='radau' or 'bdf'"
        )


def _bristle_bound_failure(dyn: Any, X: Any, x0: np.ndarray, n: int, n_z: int) -> tuple[int, int, str] | None:
    """The first sample that leaves the LuGre invariant set, as ``(last good sample, run, why)``.

    The exact bristle flow keeps ``|z_i| ≤ max(|z_i(0)|, F_S,i/σ0,i)`` (``d(z²)/dt < 0`` wherever
    ``|z| > g(q̇)/σ0``, Canudas de Wit et al. 1995); an explicit step too long for the stiff
    ``ż`` (rate ``σ0 |q̇| / g``) leaves it while staying finite: a wrong run, not a slow one.
    """
    robot = getattr(dyn, "robot", None)
    fr = getattr(robot, "friction", None)
    if n_z == 0 or fr is None or fr.model != "lugre":
        return None
    Z = X[2] if isinstance(X, tuple) else X[..., 2 * n:]
    bound = np.maximum(np.abs(x0[:, 2 * n:]), np.asarray(fr.static) / np.asarray(fr.sigma0))  # (B, n_z)
    out = np.abs(Z) > 1.01 * bound[:, None, :]
    if not out.any():
        return None
    runs, ks = np.nonzero(out.any(axis=2))
    i = int(np.argmin(ks))
    k, run = int(ks[i]), int(runs[i])
    j = int(np.argmax(out[run, k]))
    return (k - 1, run, f"left the LuGre bound |z| <= max(|z0|, F_S/σ0) = {bound[run, j]:.3g} of joint {j + 1} "
            f"(|z| = {abs(float(Z[run, k, j])):.3g}): the step is too long for the stiff bristle dynamics "
            "(rate σ0 |q̇| / g(q̇)); use a smaller dt or method='radau' or 'bdf'")


def _step_kernels(dyn: Any, law: str) -> StepKernels:
    """The step kernels of ``dyn`` and ``law``, kept on the dynamics object."""
    store = dyn.__dict__.setdefault("_simulation_kernels", {})
    sk = store.get(law)
    if sk is None:
        sk = store[law] = StepKernels(dyn, law)
    return sk


def _progress_wanted(progress: bool | None, work: int) -> bool | None:
    """``True``/``False``, or ``None``: tqdm decides (shown only on a terminal)."""
    if progress is None:
        return None if work >= _PROGRESS_MIN else False
    return bool(progress)


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or closed
        return False


class _NoBar:
    """The progress bar when none is shown (tqdm is not imported: its first import takes
    ~40 ms, more than a 10 s simulation of the Panda)."""

    def __enter__(self) -> _NoBar:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def update(self, n: int = 1) -> None:
        return None


def _bar(show: bool | None, total: int, desc: str) -> Any:
    if show is False or (show is None and not _is_terminal(sys.stderr)):  # tqdm would show nothing
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="step", disable=(not show) if show is not None else None,
                file=sys.stderr, leave=False)


# ---------------------------------------------------------------------------- the three paths
def _first_failure(done: np.ndarray) -> tuple[int, int] | None:
    bad = np.flatnonzero(done >= 0)
    if not len(bad):
        return None
    steps = done[bad]
    r = int(bad[np.argmin(steps)])
    return int(done[r]), r


def _fixed_compiled(sk: StepKernels, method: str, x0: np.ndarray, W: np.ndarray, P: np.ndarray, n_steps: int,
                    threads: int, show: bool | None) -> tuple[tuple[np.ndarray, ...], np.ndarray, Any]:
    """The compiled loop: it writes the result's arrays q, q̇, z and τ itself (no copies)."""
    B, n_x = x0.shape
    n, n_z = sk.sm.n, sk.sm.n_z
    Q, QD, Z = np.empty((B, n_steps + 1, n)), np.empty((B, n_steps + 1, n)), np.empty((B, n_steps + 1, n_z))
    TAU = np.empty((B, n_steps + 1, sk.n_u))
    Q[:, 0], QD[:, 0], Z[:, 0] = x0[:, :n], x0[:, n:2 * n], x0[:, 2 * n:]
    done = np.full(B, -1, dtype=np.int64)
    sk.loop_kernel(method)  # built before the clock of the progress bar starts
    chunk = max(1, min(-(-n_steps // _CHUNKS), _CHUNK_WORK // B))  # with or without a bar: Ctrl-C
    with _bar(show, n_steps, f"simulate ({method})") as bar:
        k = 0
        while k < n_steps:
            stop = min(n_steps, k + chunk)
            sk.rollout(method, (Q, QD, Z), TAU, W, P, done, k, stop, final=stop == n_steps, threads=min(threads, B))
            bar.update(stop - k)
            k = stop
            if (done >= 0).all():
                break
    first = _first_failure(done)
    X = (Q, QD, Z)
    if first is None:
        return X, TAU, None
    k_bad, r = first
    if k_bad >= n_steps:  # the torque at the final state
        return X, TAU, (n_steps - 1, r, "turned non-finite (its torque)")
    return X, TAU, (k_bad, r, "turned non-finite (inf or NaN state)")


def _call_controller(controller: Callable, tk: float, x: np.ndarray, n: int, n_u: int, batch: tuple[int, ...]) -> np.ndarray:
    B = x.shape[0]
    q = x[:, :n].reshape(batch + (n,))
    qd = x[:, n:2 * n].reshape(batch + (n,))
    tau = np.asarray(controller(tk, q.copy(), qd.copy()))
    if tau.dtype.kind not in "fiu" or tau.ndim == 0 or tau.shape[-1] != n_u:
        raise ShapeError(f"simulate: controller(t, q, qd) must return an array of shape {batch + (n_u,)} "
                         f"(or broadcastable to it) of real numbers, got {tau.dtype} {tau.shape} at t = {tk:g} s")
    try:
        return np.ascontiguousarray(np.broadcast_to(tau.astype(np.float64), batch + (n_u,)).reshape(B, n_u))
    except ValueError:
        raise ShapeError(f"simulate: controller(t, q, qd) returned shape {tau.shape}, expected {batch + (n_u,)}") from None


class _Stop(Exception):
    def __init__(self, k: int, run: int, why: str) -> None:
        super().__init__(why)
        self.k, self.run, self.why = k, run, why


def _rhs_checked(rhs: Any, x: np.ndarray, w: np.ndarray, P: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    bad_w = ~np.isfinite(w).all(axis=1)
    if bad_w.any():
        raise _Stop(k, int(np.argmax(bad_w)), "got a non-finite torque from the controller")
    try:
        out = rhs(x, w, P)
    except NumericalError as exc:
        raise _Stop(k, _sample_of(exc), "turned non-finite (the dynamics gave inf/NaN)") from None
    bad = ~np.isfinite(out.xdot).all(axis=1)
    if bad.any():
        raise _Stop(k, int(np.argmax(bad)), "turned non-finite (inf or NaN state)")
    return out.xdot, out.tau


def _sample_of(exc: Exception) -> int:
    import re

    m = re.search(r"in sample (\d+)", str(exc))
    return int(m.group(1)) if m else 0


def _fixed_python(sk: StepKernels, method: str, controller: Callable, x0: np.ndarray, P: np.ndarray, t: np.ndarray,
                  batch: tuple[int, ...], show: bool | None) -> Any:
    """The fixed-step methods with a Python controller: one batched kernel call per stage."""
    rhs = sk.rhs()
    n, n_u = sk.sm.n, sk.n_u
    B, n_x = x0.shape
    N = len(t) - 1
    dt = float(P[0])
    X = np.full((B, N + 1, n_x), np.nan)
    TAU = np.full((B, N + 1, n_u), np.nan)
    X[:, 0] = x0

    def f(tk: float, x: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        return _rhs_checked(rhs, x, _call_controller(controller, tk, x, n, n_u, batch), P, k)

    fail = None
    with _bar(show, N, f"simulate ({method}, Python controller)") as bar:
        try:
            for k in range(N):
                x, tk = X[:, k], float(t[k])
                k1, TAU[:, k] = f(tk, x, k)
                if method == "rk4":
                    k2, _ = f(tk + 0.5 * dt, x + 0.5 * dt * k1, k)
                    k3, _ = f(tk + 0.5 * dt, x + 0.5 * dt * k2, k)
                    k4, _ = f(tk + dt, x + dt * k3, k)
                    xn = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                else:
                    xn = np.empty_like(x)
                    xn[:, n:2 * n] = x[:, n:2 * n] + dt * k1[:, n:2 * n]
                    xn[:, :n] = x[:, :n] + dt * xn[:, n:2 * n]
                    xn[:, 2 * n:] = x[:, 2 * n:] + dt * k1[:, 2 * n:]
                bad = ~np.isfinite(xn).all(axis=1)
                if bad.any():
                    raise _Stop(k, int(np.argmax(bad)), "turned non-finite (inf or NaN state)")
                X[:, k + 1] = xn
                if k % 100 == 0:
                    bar.update(min(100, N - k))
            _, TAU[:, N] = f(float(t[N]), X[:, N], N)
        except _Stop as stop:
            fail = (min(stop.k, N - 1), stop.run, stop.why)
    nfev = (N * (4 if method == "rk4" else 1),) * B
    return X, TAU, fail, nfev


def _segments(W: np.ndarray) -> list[tuple[int, int]]:
    """Ranges ``[a, b]`` of steps over which the held input of a run does not change."""
    N = W.shape[0] - 1
    if W.shape[0] == 1:
        return [(0, None)]  # constant: one segment (end filled in by the caller)
    change = np.flatnonzero(np.any(W[1:N] != W[:N - 1], axis=1)) + 1 if N > 1 else np.array([], int)
    edges = [0, *change.tolist(), N]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:])]


def _adaptive(sk: StepKernels, scipy_method: str, law: str, kind: Any, controller: Any, sampler: Any, W: Any,
              x0: np.ndarray, P: np.ndarray, t: np.ndarray, batch: tuple[int, ...], rtol: float, atol: float,
              show: bool | None) -> Any:
    """SciPy's solve_ivp on the compiled right-hand side, run by run."""
    from scipy.integrate import solve_ivp

    rhs = sk.rhs()
    implicit = scipy_method in ("Radau", "BDF")
    jac_k = sk.jacobian() if implicit and kind != "python" else None
    n, n_u = sk.sm.n, sk.n_u
    B, n_x = x0.shape
    N = len(t) - 1
    X = np.full((B, N + 1, n_x), np.nan)
    TAU = np.full((B, N + 1, n_u), np.nan)
    X[:, 0] = x0
    nfev, njev, nlu = [0] * B, [0] * B, [0] * B
    fail = None
    with _bar(show, B * N, f"simulate ({scipy_method.lower()})") as bar:
        for r in range(B):
            def w_of(tt: float, x: np.ndarray, seg_w: np.ndarray | None) -> np.ndarray:
                if kind == "python":
                    return _call_controller(controller, tt, x[None], n, n_u, ())[0]
                if sampler is not None:
                    return sampler(tt)[0]
                return seg_w

            if kind == "python" or sampler is not None:
                Wr = None
                segs = [(0, N)]
            elif law != "input":  # PD laws: the constant set-point
                Wr = W[0]
                segs = [(0, N)]
            else:
                Wr = W[r if W.shape[0] > 1 else 0]
                segs = [(a, N if b is None else b) for a, b in _segments(Wr)]
            trouble: list[str] = []
            try:
                for a, b in segs:
                    seg_w = None if Wr is None else np.ascontiguousarray(Wr[min(a, Wr.shape[0] - 1)])

                    def fun(tt: float, x: np.ndarray, seg_w: Any = seg_w) -> np.ndarray:
                        # a non-finite derivative is returned as NaN: the solver rejects the step,
                        # shrinks it and stops with the samples it reached
                        w = w_of(tt, x, seg_w)
                        if not np.isfinite(w).all():
                            trouble.append("got a non-finite torque from the controller")
                            return np.full(n_x, np.nan)
                        try:
                            return rhs(x, w, P).xdot
                        except NumericalError:
                            trouble.append("turned non-finite (the dynamics gave inf/NaN)")
                            return np.full(n_x, np.nan)

                    jac = None
                    if jac_k is not None:
                        def jac(tt: float, x: np.ndarray, seg_w: Any = seg_w) -> np.ndarray:
                            return jac_k(x, w_of(tt, x, seg_w), P)

                    options = {} if jac is None else {"jac": jac}
                    # a non-finite derivative at the segment's first state: SciPy's first step
                    # would be NaN (RK45/DOP853 then loop forever) or its LU refuses the matrix
                    if not np.isfinite(fun(float(t[a]), X[r, a])).all():
                        raise _Stop(a, r, trouble[-1] if trouble else "turned non-finite (inf or NaN state)")
                    with np.errstate(all="ignore"):  # a blow-up is reported as a SimulationError
                        try:
                            sol = solve_ivp(fun, (t[a], t[b]), X[r, a], method=scipy_method, t_eval=t[a:b + 1],
                                            rtol=rtol, atol=atol, **options)
                        except ValueError:  # BDF's and Radau's LU of a matrix with inf/NaN
                            if not trouble:
                                raise
                            # SciPy returns nothing: the segment's samples are lost, the run stops at its start
                            raise _Stop(a, r, trouble[-1]) from None
                    nfev[r] += sol.nfev
                    njev[r] += sol.njev
                    nlu[r] += sol.nlu
                    y = np.asarray(sol.y, dtype=float).reshape(n_x, -1)  # (n_x, 0) when no sample was reached
                    got = y.shape[1]
                    finite = np.isfinite(y).all(axis=0)
                    if not finite.all():
                        got = int(np.argmin(finite))
                        trouble.append("turned non-finite (inf or NaN state)")
                    X[r, a:a + got] = y[:, :got].T
                    if sol.status != 0 or got != b - a + 1:
                        why = trouble[-1] if trouble else f"could not go on: the solver failed ({sol.message})"
                        raise _Stop(max(a, a + got - 1), r, why)
                    bar.update(b - a)
                # the applied torques on the grid: one batched call (a Python controller: per sample)
                if kind == "python":
                    for k in range(N + 1):
                        TAU[r, k] = rhs(X[r, k], w_of(float(t[k]), X[r, k], None), P).tau
                else:
                    Wg = sampler(t) if sampler is not None else Wr[np.minimum(np.arange(N + 1), Wr.shape[0] - 1)]
                    TAU[r] = rhs(np.ascontiguousarray(X[r]), np.ascontiguousarray(Wg), P).tau
            except _Stop as stop:
                k_good = max(0, stop.k)
                for k in range(k_good + 1):
                    if np.isfinite(X[r, k]).all():
                        seg_w = None if Wr is None else np.ascontiguousarray(Wr[min(k, Wr.shape[0] - 1)])
                        try:
                            TAU[r, k] = rhs(X[r, k], w_of(float(t[k]), X[r, k], seg_w), P).tau
                        except NumericalError:
                            pass
                fail = (k_good, r, stop.why)
                break
    return X, TAU, fail, (nfev, njev, nlu)


# ---------------------------------------------------------------------------- results
def _result(dyn: Any, sk: StepKernels, t: np.ndarray, X: Any, TAU: np.ndarray, batch: tuple[int, ...],
            stats: SolverStats, *, partial: bool = False) -> SimulationResult:
    """The result from the states (one array ``(B, N, n_x)`` or the arrays ``(Q, QD, Z)``) and torques."""
    n = sk.sm.n
    if isinstance(X, tuple):  # written by the compiled loop: already the result's arrays
        q, qd, z = (np.ascontiguousarray(a) for a in X)
    else:
        q = np.ascontiguousarray(X[..., :n])
        qd = np.ascontiguousarray(X[..., n:2 * n])
        z = np.ascontiguousarray(X[..., 2 * n:])
    tau = np.ascontiguousarray(TAU)

    def shaped(a: np.ndarray) -> np.ndarray:
        return a.reshape(batch + a.shape[1:])

    return SimulationResult(np.array(t), shaped(q), shaped(qd), shaped(tau), shaped(z), stats, dyn, partial)
