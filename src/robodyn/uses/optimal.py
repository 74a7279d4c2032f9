"""Optimal point-to-point motion: minimum time or minimum energy, rest to rest, under torque
(and velocity) bounds — the lecture's last slides, solved numerically by direct transcription.

The problem, with the state ``x = (q, q̇)`` (``(q, θ, q̇, θ̇)`` for elastic joints) and the
model's inputs ``u`` (joint torques; motor torques for elastic joints):

    minimize   T                      (objective="time",   T free)
           or  E = ∫₀ᵀ uᵀu dt         (objective="energy", T given)
    subject to ẋ = f(x, u)  (the compiled forward dynamics)
               x(0) = (q0, 0), x(T) = (qf, 0)       (motors at rest at their static equilibrium)
               |u_i(t)| ≤ τ_max,i,  |q̇_i(t)| ≤ q̇_max,i

Transcription: multiple shooting on a uniform grid of ``grid`` intervals, the input constant on
each interval (zero-order hold), each interval integrated by RK4 with ``substeps`` steps of the
model's CasADi forward dynamics (the same graph as the compiled kernel), ``E = Σ h ‖u_k‖²``
exactly for the held inputs. Velocity bounds hold at the nodes. IPOPT (shipped with CasADi)
solves it with exact derivatives from CasADi's AD; the start is a scaled polynomial (a cubic
rest-to-rest motion, uniformly time-scaled into the torque limits) with its inverse-dynamics
torques. Refinement: the solution is solved again on a grid twice as fine, warm-started from
the first; both durations (or energies) are reported, their difference measuring the
discretization error.

Friction: the exact ``sgn(q̇)`` of Coulomb and Stribeck friction is not differentiable at rest,
so these problems take the smooth variant ``tanh(q̇/ε)`` (``smoothing``, default 1e-3 rad/s).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, ShapeError, SolverError, short_repr
from robodyn.uses.along import positive_limits, torque_limits
from robodyn.uses.trajectories import Trajectory, cubic

__all__ = ["optimal_motion", "OptimalMotion", "time_energy_front"]

_RIGID_STEP = 5e-3  #: longest RK4 step of the default transcription of a rigid model, s


@dataclass(frozen=True)
class OptimalMotion:
    """The result of :func:`optimal_motion`.

    Attributes
    ----------
    objective : str
        ``"time"`` or ``"energy"``.
    T : float
        Duration, s.
    t : ndarray (N+1,)
        Node times, s.
    q, qd : ndarray (N+1, n)
        Coordinates and velocities at the nodes.
    tau : ndarray (N, n_u)
        The input held on each interval ``[t_k, t_{k+1})`` (N·m or N).
    energy : float
        ``∫ uᵀu dt`` of the held inputs, N²·m²·s.
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations (both grids).
    coarse : float
        The objective on the first grid (the refinement's check).
    solve_time : float
        Wall time, s.
    grid : int
        Intervals of the final grid.
    open_loop_error : float
        The self-check: the held torques simulated open loop by an adaptive integrator (SciPy's
        DOP853, rtol 1e-10) from the start; the largest deviation from the node states, in the
        units of q and q̇ (rad, rad/s or m, m/s).
    starts : tuple
        Minimum time: ``(name, T or None, status)`` of every start tried (the best is the
        result); minimum energy: the one start.
    tau_max : ndarray (n_u,)
        The bounds used.
    """

    objective: str
    T: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    energy: float
    status: str
    iterations: int
    coarse: float
    solve_time: float
    grid: int
    open_loop_error: float
    starts: tuple
    tau_max: np.ndarray

    def saturation(self, *, tol: float = 1e-3) -> list[tuple[int, float, float, int]]:
        """The bang–bang structure: ``(input, t_start, t_end, sign)`` for every stretch of
        intervals where ``|u_i| ≥ (1 − tol) τ_max,i`` (input 0-based, sign ±1)."""
        out = []
        for i in range(self.tau.shape[1]):
            lim = self.tau_max[i]
            if not math.isfinite(lim):
                continue
            for sign in (1, -1):
                at = sign * self.tau[:, i] >= (1.0 - tol) * lim
                edges = np.flatnonzero(np.diff(np.concatenate([[0], at.astype(np.int8), [0]])))
                for a, b in zip(edges[::2], edges[1::2]):
                    out.append((i, float(self.t[a]), float(self.t[b]), sign))
        return sorted(out, key=lambda r: (r[0], r[1]))

    def trajectory(self) -> Trajectory:
        """The node states as a trajectory: cubic Hermite pieces through ``(q, q̇)`` at the nodes."""
        from scipy.interpolate import CubicHermiteSpline, PPoly

        spl = CubicHermiteSpline(self.t, self.q, self.qd)
        return Trajectory(PPoly(spl.c, spl.x, extrapolate=False), t=self.t)

    def __repr__(self) -> str:
        return (f"OptimalMotion(objective={self.objective!r}, T={self.T:.6g} s, energy={self.energy:.6g}, "
                f"grid={self.grid}, status={self.status!r})")


def _vector(value: Any, n: int, what: str) -> np.ndarray:
    if isinstance(value, (str, bytes)) or np.iscomplexobj(value):
        raise ArgumentError(f"{what} must be real numbers, got {short_repr(value)}")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{what} must be real numbers, got {short_repr(value)}") from None
    if a.shape != (n,):
        raise ShapeError(f"{what} must have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{what} must be finite, got {a.tolist()}")
    return a


def _model_parts(dyn: Any, smoothing: float) -> tuple[Any, int, int, Any]:
    """The dynamics to transcribe (smoothed where needed), n coordinates, n_u inputs, elastic model or None."""
    from robodyn.kernels.dynamics import Dynamics, ElasticDynamics, SystemDynamics
    from robodyn.kernels.dynamics import dynamics as make

    if isinstance(dyn, ElasticDynamics):  # (its friction, if any, is static and on the motor side)
        fr = dyn.model.robot.friction
        if fr is not None and (np.any(fr.coulomb > 0.0) or np.any(fr.static > 0.0)) and dyn.smoothing is None:
            dyn = make(dyn.model, backend=dyn.backend, smoothing=smoothing)
        return dyn, dyn.n, dyn.n // 2, dyn.model
    if not isinstance(dyn, (Dynamics, SystemDynamics)):
        raise ArgumentError(f"optimal_motion: dyn must be a model's Dynamics (rd.dynamics(model)), got {type(dyn).__name__}")
    robot = dyn.robot
    fr = robot.friction if robot is not None else None
    if fr is not None and fr.model == "lugre":
        raise ArgumentError(
            f"optimal_motion: robot {robot.name!r} has LuGre friction; its bristle states are not "
            "part of the transcription yet (use static friction for planning)"
        )
    if fr is not None and (np.any(fr.coulomb > 0.0) or np.any(fr.static > 0.0)) and dyn.smoothing is None:
        dyn = make(dyn.model, backend=dyn.backend, smoothing=smoothing)
    return dyn, dyn.n, dyn.n, None


def _rest_state(dyn: Any, elastic: Any, q: np.ndarray) -> np.ndarray:
    """Coordinates at rest for link positions q: θ = q + K⁻¹ g(q) for elastic joints."""
    if elastic is None:
        return q
    N = q.size
    g = dyn.gravity(np.concatenate([q, q]))[:N]
    return np.concatenate([q, q + g / np.asarray(elastic.stiffness, float)])


def _warm_start(dyn: Any, elastic: Any, x0: np.ndarray, xf: np.ndarray, T: float, N: int, n: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """States and held inputs of the cubic rest-to-rest motion in time T (inverse dynamics)."""
    traj = cubic(x0, xf, T, samples=N + 1)
    q, qd, qdd = traj.q, traj.qd, traj.qdd
    if elastic is None:
        U = dyn.inverse_dynamics(q, qd, qdd)
        U = 0.5 * (U[:-1] + U[1:])
    else:
        tau2 = dyn.inverse_dynamics(q, qd, qdd)  # motor rows: the input
        U = 0.5 * (tau2[:-1, nu:] + tau2[1:, nu:])
    X = np.concatenate([q, qd], axis=1)
    return X, U


def _step(dyn: Any, n: int, nu: int, substeps: int) -> ca.Function:
    """One interval: RK4 with ``substeps`` steps of ẋ = (q̇, FD(q, q̇, u)), u held; (x, u, h) -> x⁺."""
    fd = dyn.function("forward_dynamics")
    x = ca.SX.sym("x", 2 * n)
    u = ca.SX.sym("u", nu)
    h = ca.SX.sym("h")

    def f(xx: Any) -> Any:
        return ca.vertcat(xx[n:], fd(xx[:n], xx[n:], u))

    dt = h / substeps
    xx = x
    for _ in range(substeps):
        k1 = f(xx)
        k2 = f(xx + 0.5 * dt * k1)
        k3 = f(xx + 0.5 * dt * k2)
        k4 = f(xx + dt * k3)
        xx = xx + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rd_interval", [x, u, h], [xx])


def _solve(
    step: ca.Function, n: int, nu: int, N: int, x0: np.ndarray, xf: np.ndarray, objective: str, T: float | None,
    L: np.ndarray, V: np.ndarray, X0: np.ndarray, U0: np.ndarray, T0: float, tol: float, max_iter: int,
) -> tuple[dict, str, int, bool]:
    opti = ca.Opti()
    X = opti.variable(2 * n, N + 1)
    U = opti.variable(nu, N)
    if objective == "time":
        Tv = opti.variable()
        opti.subject_to(Tv >= 1e-3 * T0)
        opti.subject_to(Tv <= 100.0 * T0)
        opti.set_initial(Tv, T0)
    else:
        Tv = T
    h = Tv / N
    Xn = step.map(N)(X[:, :-1], U, ca.repmat(h, 1, N) if objective == "time" else h)
    opti.subject_to(X[:, 1:] == Xn)
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[:, -1] == xf)
    for i in range(nu):
        if math.isfinite(L[i]):
            opti.subject_to(opti.bounded(-L[i], U[i, :], L[i]))
    for i in range(n):
        if math.isfinite(V[i]):
            opti.subject_to(opti.bounded(-V[i], X[n + i, :], V[i]))
    energy = h * ca.sumsqr(U)
    opti.minimize(Tv if objective == "time" else energy)
    opti.set_initial(X, X0.T)
    opti.set_initial(U, U0.T)
    opti.solver("ipopt", {"print_time": False, "ipopt.sb": "yes"},
                {"print_level": 0, "tol": tol, "max_iter": int(max_iter), "mu_strategy": "adaptive",
                 "hessian_approximation": "limited-memory"})
    try:
        sol = opti.solve()
        ok = True
        stats = sol.stats()
        val = sol.value
    except RuntimeError:
        ok = False
        stats = opti.stats()
        val = opti.debug.value
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", 0))
    out = {
        "X": np.asarray(val(X), float).reshape(2 * n, N + 1).T,
        "U": np.asarray(val(U), float).reshape(nu, N).T,
        "T": float(val(Tv)) if objective == "time" else float(T),
    }
    out["E"] = out["T"] / N * float(np.sum(out["U"] ** 2))
    return out, status, iters, ok and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def optimal_motion(
    dyn: Any, q0: Any, qf: Any, *, objective: str = "time", T: float | None = None, tau_max: Any = None,
    qd_max: Any = None, grid: int = 40, substeps: int | None = None, refine: bool = True, smoothing: float = 1e-3,
    tol: float = 1e-8, max_iter: int = 3000,
) -> OptimalMotion:
    """The minimum-time or minimum-energy rest-to-rest motion from ``q0`` to ``qf`` (see the module docstring).

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
    q0, qf : array_like (N,)
        Start and goal positions (the link positions of an elastic-joint robot), rad or m.
    objective : {"time", "energy"}
        Minimum time (needs finite torque bounds) or minimum ``∫ uᵀu dt`` in the given ``T``.
    T : float, optional
        Duration for ``"energy"`` (required), s; not allowed for ``"time"`` (it is the result).
    tau_max : float or array_like (n_u,), optional
        Input bounds (default the robot's), N·m or N.
    qd_max : float or array_like (n,), optional
        Velocity bounds at the nodes (default the robot's; for elastic joints on every
        coordinate), rad/s or m/s.
    grid : int
        Intervals of the first grid (≥ 4); the refinement doubles it.
    substeps : int, optional
        RK4 steps per interval (≥ 1). Default: for rigid models steps of at most 5 ms (at least
        2 per interval; h from the first estimate of T); for elastic joints enough to
        resolve the fastest transmission mode, ω = √(k_i (1/B_m,i + 1/m_ii(q0))), with
        ``ω h ≤ 0.5`` per step (h from the first estimate of T) — explicit RK4 diverges when
        the steps are too coarse for a stiff transmission.
    refine : bool
        Solve again on the doubled grid (default).
    smoothing : float
        ε of ``tanh(q̇/ε)`` for Coulomb/Stribeck friction, rad/s or m/s.
    tol, max_iter
        IPOPT's tolerance and iteration limit.

    Returns
    -------
    OptimalMotion

    Raises
    ------
    SolverError
        The start or the goal cannot be held at rest within the bounds (gravity), or IPOPT did
        not converge (the message gives its status and iterations).
    ArgumentError
        Malformed options, ``objective="time"`` without a finite torque bound, ``"energy"``
        without ``T``.
    """
    if objective not in ("time", "energy"):
        raise ArgumentError(f"objective must be 'time' or 'energy', got {objective!r}")
    for val, what, low in ((grid, "grid", 4), (max_iter, "max_iter", 1)) + (
            ((substeps, "substeps", 1),) if substeps is not None else ()):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < low:
            raise ArgumentError(f"{what} must be an integer >= {low}, got {val!r}")
    dyn, n, nu, elastic = _model_parts(dyn, smoothing)
    q0 = _vector(q0, nu if elastic is not None else n, "q0")
    qf = _vector(qf, nu if elastic is not None else n, "qf")
    if objective == "energy":
        if T is None:
            raise ArgumentError("optimal_motion: objective='energy' needs the duration T")
        if isinstance(T, bool) or not isinstance(T, (int, float, np.integer, np.floating)) or not (math.isfinite(T) and T > 0):
            raise ArgumentError(f"T must be a positive number of seconds, got {T!r}")
        T = float(T)
    elif T is not None:
        raise ArgumentError("optimal_motion: T is the result of objective='time'; give it only for 'energy'")
    if elastic is None:
        L = torque_limits(dyn, tau_max)
    else:  # the N motor torques: no default bound
        L = np.full(nu, np.inf) if tau_max is None else positive_limits(tau_max, nu, "tau_max", "N·m or N")
    if objective == "time" and not np.all(np.isfinite(L)):
        raise ArgumentError("optimal_motion: minimum time needs a finite torque bound on every input; give tau_max")
    robot = dyn.robot if elastic is None else elastic.robot
    if qd_max is None:
        V = np.full(n, np.inf) if robot is None else np.asarray(robot.limits.qd_max, float)
        if elastic is not None:
            V = np.concatenate([V, np.full(nu, np.inf)])
    else:
        V = positive_limits(qd_max, n, "qd_max", "rad/s or m/s")

    x0 = np.concatenate([_rest_state(dyn, elastic, q0), np.zeros(n)])
    xf = np.concatenate([_rest_state(dyn, elastic, qf), np.zeros(n)])
    for name, x in (("start", x0), ("goal", xf)):  # at rest there, gravity must be held
        g = dyn.gravity(x[:n])
        g = g if elastic is None else g[:nu]
        bad = np.abs(g) > L * (1.0 + 1e-12)
        if bad.any():
            j = int(np.argmax(np.abs(g) - L))
            raise SolverError(
                f"optimal_motion: the robot cannot rest at the {name}: holding it against gravity needs "
                f"{g[j]:.6g} at input {j + 1}, beyond its bound {L[j]:.6g}"
            )
    # warm start: the cubic, uniformly scaled into the torque bounds (time) or of duration T
    if objective == "time":
        T0 = _scaled_duration(dyn, elastic, x0[:n], xf[:n], L)
    else:
        T0 = T
    t0 = time.perf_counter()
    if substeps is None:
        h0 = T0 / int(grid)
        substeps = max(2, math.ceil(h0 / _RIGID_STEP)) if elastic is None else _elastic_substeps(dyn, elastic, x0[:n], h0)
    step = _step(dyn, n, nu, int(substeps))
    N = int(grid)
    problem = (step, n, nu, x0, xf, objective, T, L, V, tol, max_iter)
    starts = []
    best = None
    for name, X0, U0, Tg in _starts(dyn, elastic, x0, xf, T0, N, n, nu, L, objective, problem):
        res, status, iters, ok = _solve(*_args(problem, N, X0, U0, Tg))
        starts.append((name, res["T"] if ok else None, status, iters))
        key = res["T"] if objective == "time" else res["E"]
        if ok and (best is None or key < best[0]):
            best = (key, res, status)
    iters = sum(st[3] for st in starts)
    if best is None:
        raise SolverError(
            f"optimal_motion: IPOPT did not converge on the grid of {grid} intervals from any start: "
            + "; ".join(f"{nm}: {st} after {it} iterations" for nm, _, st, it in starts)
        )
    coarse, res, status = best
    if refine:
        N2 = 2 * N
        tc = np.linspace(0.0, res["T"], N + 1)
        tf = np.linspace(0.0, res["T"], N2 + 1)
        X1 = np.stack([np.interp(tf, tc, res["X"][:, i]) for i in range(2 * n)], axis=1)
        U1 = np.repeat(res["U"], 2, axis=0)
        res, status, it2, ok = _solve(*_args(problem, N2, X1, U1, res["T"]))
        iters += it2
        if not ok:
            raise SolverError(f"optimal_motion: IPOPT did not converge on the refined grid of {N2} intervals: "
                              f"status {status} after {it2} iterations")
        N = N2
    X, U = res["X"], res["U"]
    t = np.linspace(0.0, res["T"], N + 1)
    err = _open_loop_error(dyn, n, t, X, U)
    return OptimalMotion(objective, res["T"], t, X[:, :n], X[:, n:], U, res["E"], status, iters, coarse,
                         time.perf_counter() - t0, N, err, tuple((nm, T_, st) for nm, T_, st, _ in starts),
                         L.copy())


def _args(problem: tuple, N: int, X0: np.ndarray, U0: np.ndarray, Tg: float) -> tuple:
    step, n, nu, x0, xf, objective, T, L, V, tol, max_iter = problem
    return (step, n, nu, N, x0, xf, objective, T, L, V, X0, np.clip(U0, -L, L), Tg, tol, max_iter)


def _starts(dyn: Any, elastic: Any, x0: np.ndarray, xf: np.ndarray, T0: float, N: int, n: int, nu: int,
            L: np.ndarray, objective: str, problem: tuple) -> Any:
    """The warm starts: the scaled cubic; for minimum time also the scaled quintic and the
    minimum-energy motion in 1.5× the cubic's time (a homotopy from a smoother problem).
    Minimum time is non-convex: simple 2R cases have local optima a single start falls into."""
    X0, U0 = _warm_start(dyn, elastic, x0[:n], xf[:n], T0, N, n, nu)
    yield "cubic", X0, U0, T0
    if objective != "time":
        return
    from robodyn.uses.trajectories import quintic

    Tq = T0 * 1.25  # the quintic's peak velocity is 1.25x the cubic's (1.875 vs 1.5 h/T)
    traj = quintic(x0[:n], xf[:n], Tq, samples=N + 1)
    Xq = np.concatenate([traj.q, traj.qd], axis=1)
    tq = dyn.inverse_dynamics(traj.q, traj.qd, traj.qdd)
    Uq = 0.5 * (tq[:-1] + tq[1:]) if elastic is None else 0.5 * (tq[:-1, nu:] + tq[1:, nu:])
    yield "quintic", Xq, Uq, Tq
    Te = 1.5 * T0
    res, status, _, ok = _solve(*_args(problem[:5] + ("energy", Te) + problem[7:], N, X0, U0, Te))
    if ok:
        yield "minimum energy in 1.5 T0", res["X"], res["U"], Te


def _open_loop_error(dyn: Any, n: int, t: np.ndarray, X: np.ndarray, U: np.ndarray) -> float:
    """Largest deviation of the held torques simulated open loop (DOP853) from the node states."""
    from scipy.integrate import solve_ivp

    fd = dyn.forward_dynamics
    err = 0.0
    x = X[0]
    for k in range(U.shape[0]):  # interval by interval: the input jumps at the nodes
        sol = solve_ivp(lambda tt, xx, k=k: np.concatenate([xx[n:], fd(xx[:n], xx[n:], U[k])]),
                        (t[k], t[k + 1]), x, method="DOP853", rtol=1e-10, atol=1e-12)
        if not sol.success:  # pragma: no cover - the motion was just solved with these inputs
            return math.inf
        x = sol.y[:, -1]
        err = max(err, float(np.max(np.abs(x - X[k + 1]))))
    return err


def time_energy_front(
    dyn: Any, q0: Any, qf: Any, *, tau_max: Any = None, durations: Any = None, count: int = 6, **options: Any,
) -> list[OptimalMotion]:
    """The time–energy Pareto front: the minimum time, then the minimum energy for longer
    durations (default: ``count`` durations from 1.1 to 3 times the minimum time).

    Returns the motions in order of duration (the first is the minimum-time one); each point
    is optimal in energy for its T, and energy decreases with T along the front.
    """
    fastest = optimal_motion(dyn, q0, qf, objective="time", tau_max=tau_max, **options)
    if durations is None:
        durations = fastest.T * np.linspace(1.1, 3.0, max(int(count), 1))
    out = [fastest]
    for T in np.asarray(durations, float):
        out.append(optimal_motion(dyn, q0, qf, objective="energy", T=float(T), tau_max=tau_max, **options))
    return out


def _elastic_substeps(dyn: Any, elastic: Any, q2: np.ndarray, h: float) -> int:
    """RK4 steps per interval of length h that resolve the fastest transmission mode (ω h ≤ 0.5)."""
    N = q2.size // 2
    m = np.diag(dyn.mass_matrix(q2))[:N]
    k = np.asarray(elastic.stiffness, float)
    b = np.asarray(elastic.motor_inertia, float)
    omega = float(np.sqrt(np.max(k * (1.0 / b + 1.0 / m))))
    return max(2, int(math.ceil(omega * h / 0.5)))


def _scaled_duration(dyn: Any, elastic: Any, x0: np.ndarray, xf: np.ndarray, L: np.ndarray) -> float:
    """The duration of the cubic from x0 to xf uniformly scaled into the bounds (a start for T)."""
    if elastic is not None:  # the rigid limit of the links with the motor inertia
        return 1.0
    from robodyn.uses.scaling import min_time_scaling

    s = min_time_scaling(dyn, cubic(x0, xf, 1.0, samples=101), tau_max=L)
    # the cubic's path may be infeasible where another is not: then a plain start of 1 s
    return max(s.k, 1e-2) if s.feasible else 1.0
