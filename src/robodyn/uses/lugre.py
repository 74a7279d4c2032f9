"""LuGre friction along a motion: the bristle states ``z(t)`` for sampled joint velocities.

Inverse dynamics with LuGre friction needs the bristle deflections ``z`` along the motion:

    ż = q̇(t) − σ0 |q̇(t)| z / g(q̇(t)),   z(t0) = z_ss(q̇(t0)) = sgn(q̇(t0)) g(q̇(t0)) / σ0,

then ``τ = dyn.inverse_dynamics(q, qd, qdd, z)`` sample by sample. :func:`friction_states_along`
integrates it with q̇(t) interpolated linearly between the samples.

Why an implicit integrator: the ODE is stiff. Its rate ``σ0 |q̇| / g(q̇)`` is 1e4 1/s for
σ0 = 1e5 N/m, q̇ = 0.1 m/s, g = 1 N (Canudas de Wit et al., 1995, Table I), so an explicit
method would need steps below ~1e-4 s however slowly q̇ changes. SciPy's ``Radau`` (L-stable,
order 5) takes steps set by the accuracy of the slow motion instead, with the exact Jacobian
``∂ż/∂z`` by CasADi AD of the kernel's graph (``dyn.function("friction_state_derivative")``).
An exact per-joint exponential update (exact for piecewise-constant q̇) would be cheaper but
would be exact for the wrong interpolant; Radau with error control integrates the
piecewise-linear q̇ to the requested tolerance.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, ShapeError, SolverError
from robodyn.extensions.friction import lugre_steady_state

__all__ = ["FrictionStates", "friction_states_along"]


class FrictionStates(NamedTuple):
    """LuGre friction along sampled joint velocities (N samples, n joints)."""

    t: np.ndarray  #: sample times ``(N,)``, s
    z: np.ndarray  #: bristle deflections ``(N, n)``, rad (R) or m (P)
    zd: np.ndarray  #: their rates ``(N, n)``, rad/s or m/s
    tau_f: np.ndarray  #: friction torques ``σ0 z + σ1 ż + σ2 q̇`` ``(N, n)``, N·m (R) or N (P)


def _real(a: Any, what: str) -> np.ndarray:
    if np.iscomplexobj(a) or isinstance(a, (str, bytes)):
        raise ShapeError(f"friction_states_along: {what} must be real numbers, got {type(a).__name__}")
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"friction_states_along: {what} must be an array of real numbers") from None
    if not np.all(np.isfinite(arr)):
        raise ArgumentError(f"friction_states_along: {what} contains NaN or an infinite number")
    return arr


def friction_states_along(
    dyn: Any, t: Any, qd: Any, z0: Any = None, *, rtol: float = 1e-8, atol: float | None = None,
) -> FrictionStates:
    """The LuGre bristle states along sampled joint velocities, from their steady state at ``t[0]``.

    Parameters
    ----------
    dyn : StatefulDynamics
        ``rd.dynamics(robot)`` of a robot with LuGre friction.
    t : array_like, shape (N,)
        Sample times, s, strictly increasing, N ≥ 2.
    qd : array_like, shape (N, n)
        Joint velocities at the samples, rad/s (R) or m/s (P); linear in between.
    z0 : array_like, shape (n,), optional
        Bristle deflections at ``t[0]``, rad or m. Default: the steady state
        ``sgn(q̇) g(q̇)/σ0`` at ``qd[0]`` (zero for a joint at rest).
    rtol : float
        Relative tolerance of the integrator (SciPy ``Radau``), > 0.
    atol : float, optional
        Absolute tolerance, rad or m; default ``1e-6 · min(F_C)/max(σ0)``, a millionth of the
        smallest steady deflection.

    Returns
    -------
    FrictionStates
        ``t``, ``z``, ``zd`` and ``tau_f`` at the samples; ``tau_f`` is
        ``dyn.friction_torque(qd, z)`` (add it to the rigid-body and motor torques, or pass
        ``z`` to ``dyn.inverse_dynamics(q, qd, qdd, z)``).

    Raises
    ------
    ArgumentError
        ``dyn`` is not the dynamics of a robot with LuGre friction, ``t`` is not strictly
        increasing, a value is not finite, or a tolerance is not positive.
    ShapeError
        ``t``, ``qd`` or ``z0`` has the wrong shape.
    SolverError
        The integrator fails.

    Notes
    -----
    The ODE is stiff (rate ``σ0 |q̇|/g``, see the module docstring): SciPy's ``solve_ivp`` with
    ``Radau`` and the exact Jacobian from AD; steps never exceed the smallest sample spacing, so
    no sample of ``qd`` is stepped over.
    """
    from scipy.integrate import solve_ivp

    robot = getattr(dyn, "robot", None)
    fr = getattr(robot, "friction", None)
    if fr is None or getattr(fr, "model", None) != "lugre" or "friction_state_derivative" not in dyn.kernel_names:
        raise ArgumentError(
            f"friction_states_along: dyn must be rd.dynamics(robot) of a robot with LuGre friction "
            f"(with_friction(model='lugre', ...)), got {dyn!r:.120}")
    n = robot.n
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if tol is not None and (isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol > 0
                                or not np.isfinite(tol)):
            raise ArgumentError(f"friction_states_along: {name} must be a positive number, got {tol!r}")
    t = _real(t, "t")
    if t.ndim != 1 or t.shape[0] < 2:
        raise ShapeError(f"friction_states_along: t must have shape (N,) with N >= 2, got {t.shape}")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ArgumentError(f"friction_states_along: t must be strictly increasing (t[{k + 1}] = {t[k + 1]:g} "
                            f"after t[{k}] = {t[k]:g})")
    qd = _real(qd, "qd")
    if qd.shape != (t.shape[0], n):
        raise ShapeError(f"friction_states_along: qd must have shape ({t.shape[0]}, {n}), got {qd.shape}")
    if z0 is None:
        z0 = lugre_steady_state(robot, qd[0]).z
    else:
        z0 = _real(z0, "z0")
        if z0.shape != (n,):
            raise ShapeError(f"friction_states_along: z0 must have shape ({n},), got {z0.shape}")
    if atol is None:
        atol = 1e-6 * float(np.min(np.asarray(fr.coulomb))) / float(np.max(np.asarray(fr.sigma0)))

    f = dyn.function("friction_state_derivative")
    v, zs = ca.SX.sym("qd", n), ca.SX.sym("z", n)
    jac = ca.Function("jac_zd_z", [v, zs], [ca.jacobian(f(v, zs), zs)])
    columns = [qd[:, i] for i in range(n)]

    def qd_at(s: float) -> np.ndarray:
        return np.array([np.interp(s, t, c) for c in columns])

    def rhs(s: float, z: np.ndarray) -> np.ndarray:
        return dyn.friction_state_derivative(qd_at(s), z)

    def jacobian(s: float, z: np.ndarray) -> np.ndarray:
        return np.asarray(jac(qd_at(s), z))

    sol = solve_ivp(rhs, (t[0], t[-1]), z0, method="Radau", t_eval=t, jac=jacobian, rtol=rtol, atol=atol,
                    max_step=float(np.min(np.diff(t))))
    if not sol.success:
        raise SolverError(f"friction_states_along: the Radau integration failed: {sol.message}")
    z = np.ascontiguousarray(sol.y.T)
    return FrictionStates(t, z, dyn.friction_state_derivative(qd, z), dyn.friction_torque(qd, z))
