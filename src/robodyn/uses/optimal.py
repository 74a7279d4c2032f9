"""Optimal point-to-point motion: minimum time or minimum energy, rest to rest, under torque
(and velocity) bounds — the lecture's last slides, solved numerically by direct transcription.

The problem, with the state ``x = (q, q̇)`` (``(q, θ, q̇, θ̇)`` for elastic joints) and the
model's inputs ``u`` (joint torques; motor torques for elastic joints):

    minimize   T                      (objective="time",   T free)
           or  E = ∫₀ᵀ uᵀu dt         (objective="energy", T given)
    subject to ẋ = f(x, u)  (the compiled forward dynamics)
               x(0) = (q0, 0), x(T) = (qf, 0)       (motors at rest at their static equilibrium)
               |u_i(t)| ≤ τ_max,i,  |q̇_i(t)| ≤ q̇_max,i

Transcription: direct collocation in inverse-dynamics form, so that no M⁻¹ is in the graph.
The grid has N intervals (``grid``) of equal length T/N; the input is constant on each interval
(zero-order hold: what is returned, and what a drive applies); each interval is split into S
collocation segments (``substeps``). On every segment the coordinates are the cubic Hermite
polynomial through the states ``(q, q̇)`` at its two ends (the NLP's variables), and the model's
inverse dynamics (the same CasADi graph as the compiled kernel) must give the held input at the
segment's two Gauss–Legendre points: ``ID(q(t_j), q̇(t_j), q̈(t_j)) = u_k`` (for elastic joints:
zero on the link rows, u_k on the motor rows). That is collocation of order 4 at the nodes, as
accurate as the classical RK4 step, but each segment costs two inverse dynamics (O(n), no mass
matrix to factor) and its exact second derivatives are cheap: IPOPT (shipped with CasADi) runs
with the exact Hessian of the Lagrangian. The derivatives are one segment's (the Jacobian of its
residuals and the Hessian of ``λᵀ r`` in its variables, from CasADi's AD), compiled to C once per
model through the kernel cache and summed into the NLP's sparse matrices by constant index maps;
the residuals themselves stay on CasADi's evaluator. The torque bounds are bounds on the
held inputs themselves — they hold exactly on the returned torques, between the nodes too;
velocity bounds hold at every segment node. ``E = Σ (T/N) ‖u_k‖²`` is exact for the held
inputs. The variables are scaled (velocities by ``|qf − q0|/T0``, inputs by their bounds, T by
its start ``T0``), the residuals by ``h0²/m_ii(q̄)`` into the position error of one segment.
The start is a scaled polynomial (a cubic rest-to-rest motion, uniformly time-scaled into the
torque and velocity limits) with its inverse-dynamics torques. Refinement: the solution is solved
again on a grid twice as fine, warm-started from the first and its multipliers (IPOPT's warm
start; the cold start as the fallback); both durations (or energies) are reported,
their difference measuring the discretization error. Each NLP (one per kernel set, grid and
objective) is built once per process and reused (the starts, the refinement, a sweep of T).

Friction: the exact ``sgn(q̇)`` of Coulomb and Stribeck friction is not differentiable at rest,
so these problems take the smooth variant ``tanh(q̇/ε)`` (``smoothing``, default 1e-3 rad/s).
"""

from __future__ import annotations

import hashlib
import math
import time
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, ShapeError, SolverError, short_repr
from robodyn.uses.along import positive_limits, torque_limits
from robodyn.uses.trajectories import Trajectory, cubic

__all__ = ["optimal_motion", "OptimalMotion", "time_energy_front"]

_RIGID_STEP = 1.5e-2  #: longest collocation segment of the default transcription of a rigid model, s
_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_EARLY_ITER = 300  #: iterations of a barrier strategy before the next one is tried (the last one has max_iter)
#: open-loop deviation of the first grid beyond which its refinement is skipped (rad, rad/s or m, m/s)
_HOPELESS = 1.0
#: the search box of T in minimum time, in units of the start's duration (an optimum at either end is refused)
_T_BOX = (1e-3, 100.0)
#: largest open-loop deviation (rad or m) of a returned motion before it warns (AccuracyWarning)
OPEN_LOOP_TOL = 1e-3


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
        The torque bounds used, N·m or N.
    qd_max : ndarray (n,)
        The velocity bounds used (``inf`` where none), rad/s or m/s: ``qd_max`` when given, else
        the robot's own limits (its URDF's ``velocity``, its DH rows' ``qd_max``).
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
    qd_max: np.ndarray | None = None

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


# ---------------------------------------------------------------------------- the transcription
_GAUSS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)  #: Gauss–Legendre points on [0, 1]


def _hermite(s: float) -> tuple[list[float], list[float], list[float]]:
    """The cubic Hermite basis (q0, h v0, q1, h v1) at s ∈ [0, 1] and its first two derivatives in s."""
    return ([2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2],
            [6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s],
            [12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2])


def _segment(dyn: Any, n: int, nu: int) -> ca.Function:
    """One collocation segment: (q0, v0, q1, v1, u, h, w) -> the scaled residuals (2n,) of the
    inverse dynamics at the two Gauss points of the cubic through (q0, v0) and (q1, v1):
    ``w ∘ (ID(q, q̇, q̈) − B u)`` (B puts the inputs on the last n_u rows: all of them for a
    rigid model, the motor rows of an elastic-joint one)."""
    idf = dyn.function("inverse_dynamics")
    q0, v0, q1, v1 = (ca.SX.sym(nm, n) for nm in ("q0", "v0", "q1", "v1"))
    u = ca.SX.sym("u", nu)
    h = ca.SX.sym("h")
    w = ca.SX.sym("w", n)
    Bu = u if nu == n else ca.vertcat(ca.SX.zeros(n - nu), u)
    res = []
    for s in _GAUSS:
        b, d, dd = _hermite(s)
        q = b[0] * q0 + b[1] * h * v0 + b[2] * q1 + b[3] * h * v1
        qd = (d[0] * q0 + d[1] * h * v0 + d[2] * q1 + d[3] * h * v1) / h
        qdd = (dd[0] * q0 + dd[1] * h * v0 + dd[2] * q1 + dd[3] * h * v1) / h**2
        res.append(w * (idf(q, qd, qdd) - Bu))
    return ca.Function("rd_collocation_segment", [q0, v0, q1, v1, u, h, w], [ca.vertcat(*res)])


#: built NLP solvers per kernel set: {(n, nu, N, S, objective, tol, max_iter, mu_strategy): nlpsol}
_solvers: "weakref.WeakKeyDictionary[Any, dict[tuple, ca.Function]]" = weakref.WeakKeyDictionary()


#: the compiled segment functions per kernel set: {(n, nu): (residual, jacobian, hessian, nz)}
_segment_cache: "weakref.WeakKeyDictionary[Any, dict[tuple, tuple]]" = weakref.WeakKeyDictionary()


def _segment_functions(dyn: Any, n: int, nu: int) -> tuple[ca.Function, ca.Function, ca.Function, int]:
    """One segment of the NLP in its scaled variables ``z = (q0, v0/v_ref, q1, v1/v_ref, u/u_ref, T/T_ref)``
    with the parameters ``(u_ref, w, v_ref, T_ref/M)`` (M segments; for minimum energy ``T/T_ref``
    is held at 1): its residuals (2n), their Jacobian in z (dense, column by column) and the lower
    triangle (row by row) of the Hessian of ``λᵀ r`` in z. SX functions, the two derivatives compiled
    to C once per kernel set (:func:`_native`, through the kernel cache), mapped over the segments and assembled
    into the NLP's sparse Jacobian and Hessian by :func:`_nlp` (CasADi's own derivatives of the
    mapped graph, on its evaluator, cost about 10x more per IPOPT iteration on a 6-joint arm).
    Returns them and ``nz``."""
    per = _segment_cache.setdefault(dyn, {})
    got = per.get((n, nu))
    if got is not None:
        return got
    seg = _segment(dyn, n, nu)
    q0, s0, q1, s1 = (ca.SX.sym(nm, n) for nm in ("q0", "s0", "q1", "s1"))
    us = ca.SX.sym("us", nu)
    ts = ca.SX.sym("ts")
    pp = ca.SX.sym("pp", nu + 2 * n + 1)
    uref, w, vref, hT = pp[:nu], pp[nu:nu + n], pp[nu + n:nu + 2 * n], pp[nu + 2 * n]
    r = seg(q0, s0 * vref, q1, s1 * vref, us * uref, ts * hT, w)
    z = ca.vertcat(q0, s0, q1, s1, us, ts)
    nz = z.numel()
    lam = ca.SX.sym("lam", 2 * n)

    def hessian() -> ca.Function:
        # through the inverse dynamics' own Hessian: r_j = w ∘ (ID(y_j) − B u) with y_j = (q, q̇, q̈)
        # at Gauss point j, linear in the nodes for a given h, so that
        #   ∇²(λᵀr) = Σ_j J_jᵀ ∇²_y φ_j J_j + Σ_k ∂φ_j/∂y_k ∇²y_jk,   φ_j = (λ_j ∘ w)ᵀ ID(y)
        # (2.7x fewer instructions than AD through the whole segment on a 6-joint arm, the same numbers)
        idf = dyn.function("inverse_dynamics")
        y, mu, G = ca.SX.sym("y", 3 * n), ca.SX.sym("mu", n), ca.SX.sym("G", 3 * n)
        Hy, gy = ca.hessian(ca.dot(mu, idf(y[:n], y[n:2 * n], y[2 * n:])), y)
        phi = ca.Function("rd_om_phi", [y, mu], [Hy, gy])
        h, v0, v1 = ts * hT, s0 * vref, s1 * vref
        H = ca.SX.zeros(nz, nz)
        for j, s in enumerate(_GAUSS):
            b, d, dd = _hermite(s)
            yj = ca.vertcat(b[0] * q0 + b[1] * h * v0 + b[2] * q1 + b[3] * h * v1,
                            (d[0] * q0 + d[1] * h * v0 + d[2] * q1 + d[3] * h * v1) / h,
                            (dd[0] * q0 + dd[1] * h * v0 + dd[2] * q1 + dd[3] * h * v1) / h**2)
            Jy = ca.jacobian(yj, z)
            Hyj, gyj = phi(yj, lam[j * n:(j + 1) * n] * w)
            H = H + ca.mtimes([Jy.T, Hyj, Jy]) + ca.substitute(ca.hessian(ca.dot(G, yj), z)[0], G, gyj)
        H = ca.densify(H)
        return ca.Function("rd_om_hessian", [z, pp, lam], [ca.vertcat(*[H[a, b] for a in range(nz) for b in range(a + 1)])])

    # what the libraries compute: the model's graphs (its fingerprint) and this module's code
    code = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
    fp = {nm: hashlib.sha256(f"{dyn.fingerprint}\0{n}\0{nu}\0{nm}\0{code}".encode()).hexdigest()
          for nm in ("rd_om_jacobian", "rd_om_hessian")}
    # the residuals stay on CasADi's evaluator (cheap, and CasADi differentiates them for the
    # multipliers at the end); their derivatives are compiled
    got = (ca.Function("rd_om_residual", [z, pp], [ca.densify(r)]),
           _native(lambda: ca.Function("rd_om_jacobian", [z, pp], [ca.vec(ca.densify(ca.jacobian(r, z)))]),
                   "rd_om_jacobian", fp["rd_om_jacobian"]),
           _native(hessian, "rd_om_hessian", fp["rd_om_hessian"]), nz)
    per[(n, nu)] = got
    return got


#: the C entry points CasADi's ``external`` loads, around robodyn's scalar code of one function
_EXTERNAL_ENTRY = r"""
{sparsity}
CASADI_SYMBOL_EXPORT casadi_int {fn}_n_in(void) {{ return {n_in}; }}
CASADI_SYMBOL_EXPORT casadi_int {fn}_n_out(void) {{ return {n_out}; }}
CASADI_SYMBOL_EXPORT const casadi_int* {fn}_sparsity_in(casadi_int i) {{
  switch (i) {{ {cases_in} default: return 0; }}
}}
CASADI_SYMBOL_EXPORT const casadi_int* {fn}_sparsity_out(casadi_int i) {{
  switch (i) {{ {cases_out} default: return 0; }}
}}
CASADI_SYMBOL_EXPORT int {fn}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {{
  *sz_arg = {n_in}; *sz_res = {n_out}; *sz_iw = 0; *sz_w = {n_w};
  return 0;
}}
/* an input CasADi passes as NULL is zero; an output it passes as NULL is not wanted */
CASADI_SYMBOL_EXPORT int {fn}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {{
  static const long long in_size[{n_in}] = {{ {in_sizes} }};
  static const long long out_size[{n_out}] = {{ {out_sizes} }};
  const double* ip[{n_in}];
  double* op[{n_out}];
  double* free_w = w;
  long long k, i;
  (void)iw; (void)mem;
  for (k = 0; k < {n_in}; ++k) {{
    if (arg[k]) {{ ip[k] = arg[k]; }} else {{ for (i = 0; i < in_size[k]; ++i) free_w[i] = 0.0; ip[k] = free_w; free_w += in_size[k]; }}
  }}
  for (k = 0; k < {n_out}; ++k) {{
    if (res[k]) {{ op[k] = res[k]; }} else {{ op[k] = free_w; free_w += out_size[k]; }}
  }}
  rd_scalar(ip, op);
  return 0;
}}
"""


def _native(make: Any, name: str, fingerprint: str) -> ca.Function:
    """The SX function ``make()`` (dense column inputs and outputs) compiled to C and loaded as a
    CasADi ``external``, through the kernel cache (its folder, integrity records, ``robodyn cache
    clear``; ``fingerprint`` names what it computes, so a cached library is loaded without
    building the function); ``make()`` itself, on CasADi's evaluator, when there is no C
    compiler, no writable folder or an operation robodyn's code generator does not know."""
    from robodyn.errors import KernelBuildError
    from robodyn.kernels import build as _build

    if _build.compiler() is None:
        return make()
    try:
        path, _ = _build.find_library(name, fingerprint)  # a damaged copy is rebuilt below
        if path is None:
            fn = make()
            src = _external_source(fn)
            if src is None:
                return fn
            path = _build.compile_source(_build.library_source(name, fingerprint, src))
        return ca.external(name, str(path))
    except (KernelBuildError, OSError, RuntimeError) as exc:
        import logging

        logging.getLogger(__name__).info("optimal_motion: %s stays on CasADi's evaluator (%s)", name, exc)
        return make()


def _external_source(fn: ca.Function) -> str | None:
    """C source of ``fn`` with CasADi's external entry points (robodyn's scalar code), or None."""
    from robodyn.kernels import simd as _simd

    scalar = _simd.scalar_source(fn)
    name = fn.name()
    ins = [fn.sparsity_in(k) for k in range(fn.n_in())]
    outs = [fn.sparsity_out(k) for k in range(fn.n_out())]
    if scalar is None or not all(s.is_dense() and s.size2() == 1 for s in ins + outs):
        return None
    sp = []
    for what, sps in (("i", ins), ("o", outs)):
        for k, s in enumerate(sps):
            m = s.size1()
            sp.append(f"static const casadi_int {name}_sp_{what}{k}[] = {{{m}, 1, 0, {m}"
                      + "".join(f", {r}" for r in range(m)) + "};")
    entry = _EXTERNAL_ENTRY.format(
        fn=name, n_in=len(ins), n_out=len(outs), sparsity="\n".join(sp),
        cases_in=" ".join(f"case {k}: return {name}_sp_i{k};" for k in range(len(ins))),
        cases_out=" ".join(f"case {k}: return {name}_sp_o{k};" for k in range(len(outs))),
        n_w=sum(s.size1() for s in ins + outs),
        in_sizes=", ".join(str(s.size1()) for s in ins), out_sizes=", ".join(str(s.size1()) for s in outs))
    return "\n".join([_simd.SCALAR_MATH, scalar, entry])


def _segment_indices(n: int, nu: int, N: int, S: int) -> np.ndarray:
    """(M, nz): the NLP variables of each segment's z (see :func:`_segment_functions`), T/T_ref
    as the last variable (there for minimum time only)."""
    M = N * S
    k = np.arange(M)[:, None]
    i, j = np.arange(n)[None, :], np.arange(nu)[None, :]
    nv = n * (M + 1)
    return np.concatenate([k * n + i, nv + k * n + i, (k + 1) * n + i, nv + (k + 1) * n + i,
                           2 * nv + (k // S) * nu + j, np.full((M, 1), 2 * nv + N * nu)], axis=1)


def _nlp(dyn: Any, n: int, nu: int, N: int, S: int, objective: str, tol: float, max_iter: int,
         mu: str = "adaptive") -> ca.Function:
    """The NLP of N held inputs, S collocation segments each, built once per kernel set and shape.

    Variables ``(Q (n, NS+1), V/v_ref (n, NS+1), U/u_ref (n_u, N) [, T/T_ref])``, parameters
    ``(u_ref (n_u), w (n), v_ref (n), T_ref, E_ref)``: ``T_ref`` is the duration for minimum energy
    and the scale of T for minimum time. The constraints' Jacobian and the Lagrangian's Hessian
    are the segments' own (:func:`_segment_functions`) summed into place by constant index maps.
    """
    key = (n, nu, N, S, objective, float(tol), int(max_iter), mu)
    per = _solvers.setdefault(dyn, {})
    solver = per.get(key)
    if solver is not None:
        return solver
    free_T = objective == "time"
    M = N * S
    fr, fj, fh, nz = _segment_functions(dyn, n, nu)
    idx = _segment_indices(n, nu, N, S)
    nx = 2 * n * (M + 1) + N * nu + (1 if free_T else 0)
    ng = 2 * n * M
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", nu + 2 * n + 2)
    uref, Tref, Eref = p[:nu], p[nu + 2 * n], p[nu + 2 * n + 1]
    pp = ca.vertcat(p[:nu + 2 * n], Tref / M)
    Z = ca.vertcat(ca.reshape(x[idx[:, :-1].ravel().tolist()], nz - 1, M),
                   ca.repmat(x[nx - 1] if free_T else ca.MX(ca.DM(1.0)), 1, M))
    g = ca.vec(fr.map(M)(Z, pp))
    # the Jacobian: segment m's rows 2n m + r, its z's columns; no place twice (for minimum
    # energy the last column of z, T/T_ref held at 1, is left out)
    rows = np.broadcast_to(2 * n * np.arange(M)[:, None, None] + np.arange(2 * n)[None, None, :], (M, nz, 2 * n))
    cols = np.broadcast_to(idx[:, :, None], rows.shape)  # (M, nz, 2n): the order of the mapped output
    keep = np.ones(rows.shape, bool) if free_T else np.broadcast_to(np.arange(nz)[None, :, None] < nz - 1, rows.shape)
    src = np.flatnonzero(keep.ravel())
    jsp, jperm = _csc(ng, nx, rows.ravel()[src], cols.ravel()[src])
    J = ca.sparsity_cast(ca.vec(fj.map(M)(Z, pp))[src[jperm].tolist()], jsp)
    # the Hessian (upper triangle): every segment's lower triangle summed into place
    a, b = np.tril_indices(nz)
    ga, gb = idx[:, a], idx[:, b]  # (M, ntri), row by row like the segment's output
    keep = np.ones(ga.shape, bool) if free_T else np.broadcast_to((a < nz - 1) & (b < nz - 1), ga.shape)
    src = np.flatnonzero(keep.ravel())
    hr, hc = np.minimum(ga, gb).ravel()[src], np.maximum(ga, gb).ravel()[src]
    hsp, hsum = _csc_sum(nx, nx, hr, hc, src, ga.size)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    H = ca.sparsity_cast(ca.mtimes(hsum, ca.vec(fh.map(M)(Z, pp, ca.reshape(lam_g, 2 * n, M)))), hsp)
    if free_T:
        f = x[nx - 1]
    else:
        ui = 2 * n * (M + 1) + np.arange(N * nu)
        U = ca.reshape(x[ui.tolist()], nu, N) * ca.repmat(uref, 1, N)
        f = (Tref / N) * ca.sumsqr(U) / Eref
        d = ca.repmat(2.0 * (Tref / N) * uref**2 / Eref, N, 1) * lam_f  # f's Hessian: diagonal in U
        H = H + ca.diag(ca.vertcat(ca.MX(2 * n * (M + 1), 1), d))  # structural zeros off U
    jac_g = ca.Function("rd_om_jac_g", [x, p], [g, J], ["x", "p"], ["g", "jac_g_x"])
    hess = ca.Function("rd_om_hess_lag", [x, p, lam_f, lam_g], [H], ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
    opts = {"print_time": False, "ipopt.sb": "yes", "ipopt.print_level": 0, "ipopt.tol": tol,
            "ipopt.max_iter": int(max_iter), "ipopt.mu_strategy": mu,
            # a stalled dual infeasibility (the free wrist of a 6-joint arm) ends at IPOPT's
            # acceptable level (1e-6) after 5 such iterations instead of 15
            "ipopt.acceptable_iter": 5, "jac_g": jac_g, "hess_lag": hess}
    if mu == "warm":  # from a solution and its multipliers: a small barrier, no push off the bounds
        opts.update({"ipopt.mu_strategy": "monotone", "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
                     "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                     "ipopt.warm_start_slack_bound_push": 1e-9, "ipopt.warm_start_bound_frac": 1e-9,
                     "ipopt.warm_start_slack_bound_frac": 1e-9})
    solver = ca.nlpsol("rd_optimal_motion", "ipopt", {"x": x, "p": p, "f": f, "g": g}, opts)
    per[key] = solver
    return solver


def _csc(nrow: int, ncol: int, rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, np.ndarray]:
    """The sparsity of distinct places (rows, cols) and the permutation that puts them in its nonzero order."""
    order = np.lexsort((rows, cols))
    colind = np.searchsorted(cols[order], np.arange(ncol + 1))
    return ca.Sparsity(nrow, ncol, colind.tolist(), rows[order].tolist()), order


def _csc_sum(nrow: int, ncol: int, rows: np.ndarray, cols: np.ndarray, src: np.ndarray,
             n_src: int) -> tuple[ca.Sparsity, ca.DM]:
    """The sparsity of the places (rows, cols), repeated ones summed, and the 0/1 matrix that sums
    the entries ``src`` of a vector of ``n_src`` into its nonzeros."""
    key = cols.astype(np.int64) * nrow + rows
    uniq, which = np.unique(key, return_inverse=True)  # sorted by column, then row: CSC order
    ur, uc = uniq % nrow, uniq // nrow
    colind = np.searchsorted(uc, np.arange(ncol + 1))
    sp = ca.Sparsity(nrow, ncol, colind.tolist(), ur.tolist())
    A = ca.DM(ca.Sparsity.triplet(uniq.size, n_src, which.ravel().tolist(), src.tolist()), 1.0)
    return sp, A


def _solve(
    dyn: Any, n: int, nu: int, N: int, S: int, x0: np.ndarray, xf: np.ndarray, objective: str, T: float | None,
    L: np.ndarray, V: np.ndarray, X0: np.ndarray, U0: np.ndarray, T0: float, tol: float, max_iter: int,
    warm: dict | None = None,
) -> tuple[dict, str, int, bool]:
    """Solve on N intervals of S segments from the guess (X0 at the NS + 1 segment nodes, U0, T0);
    ``warm``: the multipliers of the guess (``lam_x``, ``lam_g``) in the scaling of ``Tref``, for
    IPOPT's warm start (the refinement)."""
    M = N * S
    Tref = T0 if objective == "time" else float(T)
    if warm is not None and objective == "time":
        Tref = warm["Tref"]
    dq = np.maximum(np.abs(xf[:n] - x0[:n]), 1e-2)
    vref = dq / Tref
    m = np.diag(dyn.mass_matrix(0.5 * (x0[:n] + xf[:n])))
    w = (Tref / M) ** 2 / m  # residuals in N·m -> rad (or m): the position error of one segment
    U0 = np.clip(U0, -L, L)
    uref = np.where(np.isfinite(L), L, np.maximum(np.max(np.abs(U0), axis=0), 1.0))  # the inputs' scale
    Eref = Tref * float(np.sum(uref**2))
    p = np.concatenate([uref, w, vref, [Tref, Eref]])
    w0 = [X0[:, :n].ravel(), (X0[:, n:] / vref).ravel(), (U0 / uref).ravel()]
    lb = [np.full((M + 1, n), -np.inf), np.tile(-V / vref, (M + 1, 1)), np.tile(-L / uref, N)]
    ub = [np.full((M + 1, n), np.inf), np.tile(V / vref, (M + 1, 1)), np.tile(L / uref, N)]
    for b in (lb, ub):  # rest to rest
        b[0][0], b[0][-1] = x0[:n], xf[:n]
        b[1][0], b[1][-1] = 0.0, 0.0
    if objective == "time":
        w0.append([T0 / Tref])
        lb.append([_T_BOX[0]])
        ub.append([_T_BOX[1]])
    args = {"x0": np.concatenate([np.ravel(a) for a in w0]), "p": p, "lbg": 0.0, "ubg": 0.0,
            "lbx": np.concatenate([np.ravel(a) for a in lb]), "ubx": np.concatenate([np.ravel(a) for a in ub])}
    iters = 0
    # the adaptive barrier is faster on rigid models, the monotone one more robust on the stiff
    # elastic-joint ones (measured: the 2R's refinement fails with the adaptive one); each is the
    # other's fallback
    modes = ("adaptive", "monotone") if n == nu else ("monotone", "adaptive")
    if warm is not None:
        modes = ("warm",) + modes
    for k, mu in enumerate(modes):
        # every mode but the last stops early (these problems converge in 10-150 iterations when
        # the mode suits them; measured: the 3R's third start, 3000 adaptive iterations, then 51
        # monotone ones); the last one has max_iter
        cap = max_iter if k == len(modes) - 1 else min(max_iter, _EARLY_ITER)
        solver = _nlp(dyn, n, nu, N, S, objective, tol, cap, mu)
        if mu == "warm":
            r = solver(**args, lam_x0=warm["lam_x"], lam_g0=warm["lam_g"])
        else:
            r = solver(**args)
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iters += int(stats.get("iter_count", 0))
        if status in _CONVERGED and stats.get("success", False):
            break
    z = np.asarray(r["x"], float).ravel()
    k = n * (M + 1)
    Xq = z[:k].reshape(M + 1, n)
    Xv = z[k:2 * k].reshape(M + 1, n) * vref
    U = np.clip(z[2 * k:2 * k + N * nu].reshape(N, nu) * uref, -L, L)  # IPOPT's last point honours the bounds to rounding
    Tf = float(z[-1] * Tref) if objective == "time" else float(T)
    out = {"X": np.concatenate([Xq, Xv], axis=1), "U": U, "T": Tf, "S": S, "Tref": Tref,
           "lam_x": np.asarray(r["lam_x"], float).ravel(), "lam_g": np.asarray(r["lam_g"], float).ravel()}
    out["E"] = Tf / N * float(np.sum(U**2))
    ok = bool(stats.get("success", False)) and status in _CONVERGED
    if ok and objective == "time" and not (_T_BOX[0] * (1 + 1e-4) < z[-1] < _T_BOX[1] * (1 - 1e-4)):
        # T at an end of its search box is the box's answer, not the problem's
        status, ok = f"T_at_its_search_bound ({Tf:.6g} s, {z[-1]:g} times the start's {Tref:.6g} s)", False
    return out, status, iters, ok and math.isfinite(Tf) and bool(np.all(np.isfinite(z)))


def _finer_multipliers(res: dict, n: int, nu: int, N: int, S: int) -> dict:
    """The multipliers of a solution on N intervals carried to 2N (same S, same scaling): the
    residuals' weights fall 4x and their Gauss weights 2x, so a segment's multipliers double on
    both its halves; a bound on a held input or a node speed takes half its multiplier per half."""
    M = N * S
    lx, lg = res["lam_x"], res["lam_g"]
    k = n * (M + 1)
    Q, Vs = lx[:k].reshape(M + 1, n), lx[k:2 * k].reshape(M + 1, n)
    Us = lx[2 * k:2 * k + N * nu].reshape(N, nu)
    Q2 = np.zeros((2 * M + 1, n))
    Q2[0], Q2[-1] = Q[0], Q[-1]  # fixed ends
    V2 = np.zeros((2 * M + 1, n))
    V2[::2] = 0.5 * Vs
    V2[1::2] = 0.25 * (Vs[:-1] + Vs[1:])
    V2[0], V2[-1] = Vs[0], Vs[-1]
    U2 = 0.5 * np.repeat(Us, 2, axis=0)
    lam_x = np.concatenate([Q2.ravel(), V2.ravel(), U2.ravel(), lx[2 * k + N * nu:]])
    lam_g = 2.0 * np.repeat(lg.reshape(M, 2 * n), 2, axis=0).ravel()
    return {"lam_x": lam_x, "lam_g": lam_g, "Tref": res["Tref"]}


def _resample(res: dict, M2: int, n: int) -> np.ndarray:
    """The states of a solution at M2 + 1 equally spaced segment nodes (its cubic Hermite pieces)."""
    from scipy.interpolate import CubicHermiteSpline

    X = res["X"]
    tc = np.linspace(0.0, res["T"], X.shape[0])
    tf = np.linspace(0.0, res["T"], M2 + 1)
    spl = CubicHermiteSpline(tc, X[:, :n], X[:, n:])
    return np.concatenate([spl(tf), spl(tf, 1)], axis=1)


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
        Collocation segments per interval (≥ 1). Default: for rigid models segments of at most
        15 ms (at least 2 per interval; h from the first estimate of T); for elastic joints enough
        to resolve the fastest transmission mode, ω = √(k_i (1/B_m,i + 1/m_ii(q0))), with
        ``ω h ≤ 0.5`` per segment (h from the first estimate of T): the collocation is A-stable,
        but a stiff transmission's oscillation is only followed accurately when resolved.
    refine : bool
        Solve again on the doubled grid (default), warm-started from the first. Skipped, with the
        ``AccuracyWarning`` saying so, when the first grid's open-loop error is above 1 (rad,
        rad/s or m, m/s): one refinement (order 4, errors about 16x smaller) cannot rescue it.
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

    Warns
    -----
    AccuracyWarning
        The self-check failed: the held torques simulated open loop leave the returned motion by
        more than ``OPEN_LOOP_TOL`` (1e-3 rad, rad/s or m, m/s); the grid does not resolve the
        motion, typically a light joint with no velocity bound (give ``qd_max``, or more
        ``substeps``). The result is still returned, with its ``open_loop_error``.
    """
    if objective not in ("time", "energy"):
        raise ArgumentError(f"objective must be 'time' or 'energy', got {objective!r}")
    for val, what, low in ((grid, "grid", 4), (max_iter, "max_iter", 1)) + (
            ((substeps, "substeps", 1),) if substeps is not None else ()):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < low:
            raise ArgumentError(f"{what} must be an integer >= {low}, got {val!r}")
    if (isinstance(tol, (bool, np.bool_)) or not isinstance(tol, (int, float, np.integer, np.floating))
            or not (math.isfinite(tol) and tol > 0)):
        raise ArgumentError(f"tol (IPOPT's tolerance) must be a positive finite number, got {tol!r}")
    from robodyn.extensions.base import check_smoothing

    if smoothing is None or check_smoothing(smoothing) is None:  # checked even where no friction uses it
        raise ArgumentError(f"smoothing must be a positive finite number (rad/s or m/s), got {smoothing!r}")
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
    if objective == "time" and np.array_equal(q0, qf):
        raise ArgumentError(f"optimal_motion: the start equals the goal ({q0.tolist()}): the minimum time is 0, "
                            "there is no motion to optimize")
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
        T0 = _scaled_duration(dyn, elastic, x0[:n], xf[:n], L, V)
    else:
        T0 = T
    t0 = time.perf_counter()
    if substeps is None:
        h0 = T0 / int(grid)
        substeps = max(2, math.ceil(h0 / _RIGID_STEP)) if elastic is None else _elastic_substeps(dyn, elastic, x0[:n], h0)
    S = int(substeps)
    N = int(grid)
    problem = (dyn, n, nu, x0, xf, objective, T, L, V, tol, max_iter)
    starts = []
    best = None
    for k, (name, X0, U0, Tg) in enumerate(_starts(dyn, elastic, x0, xf, T0, N, S, n, nu, objective, problem)):
        # the first start has max_iter; the others are alternatives, worth it when they come
        # cheap: at most _EARLY_ITER iterations per barrier strategy
        pr = problem if k == 0 else problem[:-1] + (min(max_iter, _EARLY_ITER),)
        res, status, iters, ok = _solve(*_args(pr, N, S, X0, U0, Tg))
        starts.append((name, float(res["T"]) if ok else None, status, iters))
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
    err = None
    if refine:
        # a first grid whose motion the held torques leave by more than _HOPELESS cannot be
        # rescued by one refinement (order 4: about 16x smaller errors): skipped, and said so
        err_c = _open_loop_error(dyn, n, np.linspace(0.0, res["T"], N + 1), res["X"][::S], res["U"])
        if err_c > _HOPELESS:
            err = err_c
    if refine and err is None:
        N2 = 2 * N
        X1 = _resample(res, N2 * S, n)
        U1 = np.repeat(res["U"], 2, axis=0)
        res, status, it2, ok = _solve(*_args(problem, N2, S, X1, U1, res["T"]), warm=_finer_multipliers(res, n, nu, N, S))
        iters += it2
        if not ok:
            raise SolverError(f"optimal_motion: IPOPT did not converge on the refined grid of {N2} intervals: "
                              f"status {status} after {it2} iterations")
        N = N2
    X = res["X"][::S]  # the interval nodes
    U = res["U"]
    t = np.linspace(0.0, res["T"], N + 1)
    skipped = err is not None
    if not skipped:
        err = _open_loop_error(dyn, n, t, X, U)
    if not err <= OPEN_LOOP_TOL:
        import warnings

        from robodyn.errors import AccuracyWarning, user_stacklevel

        peak = np.max(np.abs(X[:, n:]), axis=0)
        fast = int(np.argmax(peak))
        warnings.warn(
            f"optimal_motion: the held torques, simulated open loop, leave the returned motion by "
            f"{err:.3g} (rad, rad/s or m, m/s), more than {OPEN_LOOP_TOL:g}: the collocation grid does not resolve "
            f"this motion (coordinate {fast + 1} reaches {peak[fast]:.4g} rad/s or m/s). "
            f"Bound the velocities (qd_max=, e.g. the drives' limits: a light, unbounded joint makes the "
            f"problem ill-posed) or give more collocation segments (substeps={2 * S} or more)"
            + (f". The refinement was skipped: on the first grid of {N} intervals the error is already above "
               f"{_HOPELESS:g}, which a grid twice as fine cannot bring under {OPEN_LOOP_TOL:g}" if skipped else ""),
            AccuracyWarning, stacklevel=user_stacklevel())
    return OptimalMotion(objective, res["T"], t, X[:, :n], X[:, n:], U, res["E"], status, iters, coarse,
                         time.perf_counter() - t0, N, err, tuple((nm, T_, st) for nm, T_, st, _ in starts),
                         L.copy(), V.copy())


def _args(problem: tuple, N: int, S: int, X0: np.ndarray, U0: np.ndarray, Tg: float) -> tuple:
    dyn, n, nu, x0, xf, objective, T, L, V, tol, max_iter = problem
    return (dyn, n, nu, N, S, x0, xf, objective, T, L, V, X0, U0, Tg, tol, max_iter)


def _guess(dyn: Any, elastic: Any, traj: Any, N: int, S: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """States at the N S + 1 segment nodes of a trajectory sampled there, and the inputs of its
    inverse dynamics averaged over each of the N intervals."""
    tau = dyn.inverse_dynamics(traj.q, traj.qd, traj.qdd)
    tau = tau if elastic is None else tau[:, -nu:]
    mid = 0.5 * (tau[:-1] + tau[1:])
    return np.concatenate([traj.q, traj.qd], axis=1), mid.reshape(N, S, nu).mean(axis=1)


def _starts(dyn: Any, elastic: Any, x0: np.ndarray, xf: np.ndarray, T0: float, N: int, S: int, n: int, nu: int,
            objective: str, problem: tuple) -> Any:
    """The warm starts: the scaled cubic; for minimum time also the scaled quintic and the
    minimum-energy motion in 1.5× the cubic's time (a homotopy from a smoother problem).
    Minimum time is non-convex: simple 2R cases have local optima a single start falls into."""
    from robodyn.uses.trajectories import quintic

    X0, U0 = _guess(dyn, elastic, cubic(x0[:n], xf[:n], T0, samples=N * S + 1), N, S, nu)
    yield "cubic", X0, U0, T0
    if objective != "time":
        return
    Tq = T0 * 1.25  # the quintic's peak velocity is 1.25x the cubic's (1.875 vs 1.5 h/T)
    Xq, Uq = _guess(dyn, elastic, quintic(x0[:n], xf[:n], Tq, samples=N * S + 1), N, S, nu)
    yield "quintic", Xq, Uq, Tq
    Te = 1.5 * T0
    # a start is worth it only when it comes cheap: at most _EARLY_ITER iterations per barrier
    # strategy (the PUMA without a velocity bound: 2480 iterations, then infeasible)
    smooth = problem[:5] + ("energy", Te) + problem[7:-1] + (min(problem[-1], _EARLY_ITER),)
    res, status, _, ok = _solve(*_args(smooth, N, S, X0, U0, Te))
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

    Parameters
    ----------
    dyn, q0, qf, tau_max, **options
        As for :func:`optimal_motion` (``tau_max`` in N·m or N).
    durations : array_like, optional
        Durations for the minimum-energy motions, s, each longer than the minimum time (in any
        order: they are sorted).
    count : int
        Number of default durations (≥ 1) when ``durations`` is not given.

    Returns
    -------
    list of OptimalMotion
        In order of duration, the first the minimum-time one; each point is optimal in energy for
        its T and energy falls strictly with T. A duration whose minimum energy is not below that
        of a shorter point on the front is dominated (holding against gravity at the start or the
        goal costs energy the longer the motion lasts) and is left out, with a ``UserWarning``
        naming it.

    Raises
    ------
    ArgumentError
        ``count`` not an integer ≥ 1; ``durations`` empty, not finite or not longer than the
        minimum time.
    """
    if durations is None and (isinstance(count, (bool, np.bool_)) or not isinstance(count, (int, np.integer))
                              or count < 1):
        raise ArgumentError(f"time_energy_front: count must be an integer >= 1, got {count!r}")
    if durations is not None:
        try:
            D = np.array(durations, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ArgumentError(f"time_energy_front: durations must be numbers of seconds, got "
                                f"{short_repr(durations)}") from None
        if D.size == 0 or not np.all(np.isfinite(D)) or not np.all(D > 0.0):
            raise ArgumentError(f"time_energy_front: durations must be positive finite seconds, got {short_repr(D.tolist())}")
    fastest = optimal_motion(dyn, q0, qf, objective="time", tau_max=tau_max, **options)
    if durations is None:
        D = fastest.T * np.linspace(1.1, 3.0, int(count))
    D = np.sort(D)
    if D[0] <= fastest.T:
        raise ArgumentError(f"time_energy_front: durations must be longer than the minimum time "
                            f"{fastest.T:.6g} s, got {D[0]:.6g} s")
    out = [fastest]
    dominated = []
    for T in D:
        m = optimal_motion(dyn, q0, qf, objective="energy", T=float(T), tau_max=tau_max, **options)
        if m.energy < out[-1].energy:
            out.append(m)
        else:
            dominated.append((float(T), m.energy))
    if dominated:
        import warnings

        from robodyn.errors import user_stacklevel

        warnings.warn(
            "time_energy_front: left out as dominated (no less energy than a shorter motion on the front; "
            "holding against gravity costs energy over time): "
            + ", ".join(f"T = {T:.6g} s with {E:.6g} N²·m²·s" for T, E in dominated),
            UserWarning, stacklevel=user_stacklevel())
    return out


def _elastic_substeps(dyn: Any, elastic: Any, q2: np.ndarray, h: float) -> int:
    """Collocation segments per interval of length h that resolve the fastest transmission mode (ω h ≤ 0.5)."""
    N = q2.size // 2
    m = np.diag(dyn.mass_matrix(q2))[:N]
    k = np.asarray(elastic.stiffness, float)
    b = np.asarray(elastic.motor_inertia, float)
    omega = float(np.sqrt(np.max(k * (1.0 / b + 1.0 / m))))
    return max(2, int(math.ceil(omega * h / 0.5)))


def _scaled_duration(dyn: Any, elastic: Any, x0: np.ndarray, xf: np.ndarray, L: np.ndarray, V: np.ndarray) -> float:
    """The duration of the cubic from x0 to xf uniformly scaled into the torque and velocity
    bounds (a start for T; the cubic's peak speed is 1.5 |Δq|/T)."""
    if elastic is not None:  # the rigid limit of the links with the motor inertia
        return 1.0
    from robodyn.uses.scaling import min_time_scaling

    s = min_time_scaling(dyn, cubic(x0, xf, 1.0, samples=101), tau_max=L)
    with np.errstate(divide="ignore", invalid="ignore"):
        Tv = float(np.max(np.where(np.isfinite(V), 1.5 * np.abs(xf - x0) / V, 0.0)))
    # the cubic's path may be infeasible where another is not: then a plain start of 1 s
    # (no floor for a feasible cubic: T's search box is 1e-3 to 100 times this start, and a floor
    # made the box's lower end the answer of a tiny motion: 1e-5 s for a 1e-12 m step of 1.4e-6 s)
    T = max(s.k, Tv) if s.feasible else max(1.0, Tv)
    return T if T > 0.0 else 1e-2
