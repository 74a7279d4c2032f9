"""One integration step of a model's closed-loop dynamics as an SX graph (RK4, semi-implicit Euler).

The state is ``x = (q, q̇, z)``: the model's n coordinates and velocities, then the internal
states of its extensions (``n_z`` LuGre bristle deflections, none for most models). For an
elastic-joint robot ``q`` holds the link and the motor positions, so ``x = (q, θ, q̇, θ̇)``.

The torque that drives the model in a step comes from a *control law* compiled into the same
graph (:data:`LAWS`):

``input``
    ``τ = w``, the sampled input of the step (zero-order hold: one value over the whole step).
``pd``
    ``τ = K_p (q_r − q) + K_d (q̇_r − q̇)``, ``w = (q_r, q̇_r)``.
``pd_gravity``
    the same plus the gravity torque ``g(q)`` of the model.
``computed_torque``
    ``τ = (M(q) + B_m)(q̈_r + K_d (q̇_r − q̇) + K_p (q_r − q)) + c + g + τ_f`` (the model's inverse
    dynamics at the commanded acceleration: exact feedback linearization), ``w = (q_r, q̇_r, q̈_r)``.

The feedback laws are evaluated in every stage of a step from the stage's state, as a
continuous-time controller (in RK4 stages 2 and 3 take the reference at ``t + dt/2``, stage 4 at
``t + dt``: the step's ``w`` then holds the three samples). The torque is then clipped to
``[τ_lo, τ_hi]`` (``±inf`` where the model has no limit, or when saturation is off), in every
stage. The step's numeric parameters (``dt``, limits, gains) are inputs of the graph, so one
compiled step serves every gain, step and limit.

Layout of the parameter vector ``p`` (:func:`param_size`): ``dt``, ``τ_lo`` (n_u), ``τ_hi`` (n_u),
then for the feedback laws ``K_p`` (n), ``K_d`` (n).
"""

from __future__ import annotations

from dataclasses import dataclass
import casadi as ca

from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.spatial import SX
from robodyn.graphs.terms import ModelTerms

__all__ = ["LAWS", "METHODS", "StateModel", "param_size", "stage_input_size", "step_input_size",
           "rhs_function", "jacobian_function", "step_function"]

#: the control laws a step can hold
LAWS = ("input", "pd", "pd_gravity", "computed_torque")
#: the fixed-step methods
METHODS = ("rk4", "euler")


class StateModel:
    """The first-order dynamics ``ẋ = f(x, τ)`` of a model's terms, as SX graphs.

    Parameters
    ----------
    terms : ModelTerms
        The terms of a robot, closed-form system or elastic-joint robot.
    smoothing : float or None
        ε of the smooth ``sgn`` of friction terms (``None``: exact).

    Notes
    -----
    Accelerations come from the terms' own ``forward_dynamics`` when they have one (the
    elastic-joint robot: link and motor rows), else from the joint-space model (rigid bodies,
    motors, friction). Extension states ``z`` (``n_z > 0``) append to the state with
    ``ż = friction_state_derivative(q̇, z)``, and the accelerations then depend on ``z``.
    """

    def __init__(self, terms: ModelTerms, *, smoothing: float | None = None) -> None:
        self.terms = terms
        self.model = JointSpaceModel(terms, smoothing=smoothing)
        self.n = terms.dims.n
        self.n_u = terms.dims.n_u
        self.n_z = int(getattr(self.model, "n_z", 0) or 0)
        self.n_x = 2 * self.n + self.n_z

    def split(self, x: SX) -> tuple[SX, SX, SX | None]:
        """``(q, q̇, z)`` of a state column (``z`` is ``None`` without extension states)."""
        n = self.n
        return x[:n], x[n:2 * n], (x[2 * n:] if self.n_z else None)

    def accelerations(self, q: SX, qd: SX, tau: SX, z: SX | None) -> SX:
        """``q̈`` ``(n, 1)`` under the inputs ``tau`` ``(n_u, 1)``."""
        own = getattr(self.terms, "forward_dynamics", None)
        if own is not None:
            return own(q, qd, tau)
        if z is not None:
            return self.model.forward_dynamics(q, qd, tau, z)
        return self.model.forward_dynamics(q, qd, tau)

    def xdot(self, x: SX, tau: SX) -> SX:
        """``ẋ = (q̇, q̈, ż)`` ``(n_x, 1)``."""
        q, qd, z = self.split(x)
        parts = [qd, self.accelerations(q, qd, tau, z)]
        if z is not None:
            parts.append(self.model.friction_state_derivative(qd, z))
        return ca.vertcat(*parts)


def param_size(law: str, sm: StateModel) -> int:
    """Length of the parameter vector ``p`` of a step or right-hand side with this law."""
    return 1 + 2 * sm.n_u + (0 if law == "input" else 2 * sm.n)


def stage_input_size(law: str, sm: StateModel) -> int:
    """Length of the input ``w`` of one stage: τ (n_u), (q_r, q̇_r) or (q_r, q̇_r, q̈_r)."""
    return {"input": sm.n_u, "pd": 2 * sm.n, "pd_gravity": 2 * sm.n, "computed_torque": 3 * sm.n}[law]


def step_input_size(law: str, method: str, sm: StateModel) -> int:
    """Length of the input ``w`` of one step: three stage samples for RK4 with a computed-torque
    reference (at t, t + dt/2, t + dt), else one."""
    k = 3 if (law == "computed_torque" and method == "rk4") else 1
    return k * stage_input_size(law, sm)


@dataclass(frozen=True)
class _Params:
    dt: SX
    lo: SX
    hi: SX
    kp: SX | None
    kd: SX | None


def _params(law: str, sm: StateModel, p: SX) -> _Params:
    nu, n = sm.n_u, sm.n
    lo, hi = p[1:1 + nu], p[1 + nu:1 + 2 * nu]
    if law == "input":
        return _Params(p[0], lo, hi, None, None)
    o = 1 + 2 * nu
    return _Params(p[0], lo, hi, p[o:o + n], p[o + n:o + 2 * n])


def control_torque(law: str, sm: StateModel, x: SX, w: SX, par: _Params) -> SX:
    """The (saturated) torque ``(n_u, 1)`` of a control law at state ``x`` and stage input ``w``."""
    if law not in LAWS:
        raise ValueError(f"unknown control law {law!r}")
    q, qd, z = sm.split(x)
    n = sm.n
    if law == "input":
        tau = w
    elif law in ("pd", "pd_gravity"):
        tau = par.kp * (w[:n] - q) + par.kd * (w[n:2 * n] - qd)
        if law == "pd_gravity":
            tau = tau + sm.terms.rigid_torque(q, None, None)
    else:
        v = w[2 * n:3 * n] + par.kd * (w[n:2 * n] - qd) + par.kp * (w[:n] - q)
        tau = sm.model.inverse_dynamics(q, qd, v) if z is None else sm.model.inverse_dynamics(q, qd, v, z)
    return ca.fmin(ca.fmax(tau, par.lo), par.hi)


def _closed_loop(law: str, sm: StateModel, x: SX, w: SX, par: _Params) -> tuple[SX, SX]:
    tau = control_torque(law, sm, x, w, par)
    return sm.xdot(x, tau), tau


def _cse(outs: list[SX]) -> list[SX]:
    return ca.cse(outs) if hasattr(ca, "cse") else outs


def rhs_function(sm: StateModel, law: str, name: str = "rd_rhs") -> ca.Function:
    """``name(x, w, p) -> (xdot, tau)``: the closed-loop right-hand side with one stage input."""
    x = SX.sym("x", sm.n_x)
    w = SX.sym("w", stage_input_size(law, sm))
    p = SX.sym("p", param_size(law, sm))
    xdot, tau = _closed_loop(law, sm, x, w, _params(law, sm, p))
    return ca.Function(name, [x, w, p], _cse([xdot, tau]), ["x", "w", "p"], ["xdot", "tau"])


def jacobian_function(sm: StateModel, law: str, name: str = "rd_rhs_jacobian") -> ca.Function:
    """``name(x, w, p) -> J``: ``∂ẋ/∂x`` ``(n_x, n_x)`` of the closed-loop right-hand side (by AD,
    controller and saturation included; row-major flattened)."""
    x = SX.sym("x", sm.n_x)
    w = SX.sym("w", stage_input_size(law, sm))
    p = SX.sym("p", param_size(law, sm))
    xdot, _ = _closed_loop(law, sm, x, w, _params(law, sm, p))
    J = ca.jacobian(xdot, x)
    flat = ca.densify(ca.reshape(J.T, J.numel(), 1))
    return ca.Function(name, [x, w, p], _cse([flat]), ["x", "w", "p"], ["J"])


def step_function(sm: StateModel, law: str, method: str, name: str = "rd_step") -> ca.Function:
    """``name(x, w, p) -> (x_next, tau)``: one step of ``method`` from ``x`` over ``dt = p[0]``.

    ``tau`` is the torque applied at the start of the step (the first stage), saturated.

    RK4: ``k1 = f(x, w0)``, ``k2 = f(x + dt/2 k1, w½)``, ``k3 = f(x + dt/2 k2, w½)``,
    ``k4 = f(x + dt k3, w1)``, ``x⁺ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`` (``w0 = w½ = w1 = w``
    unless the step holds three reference samples). Semi-implicit Euler (symplectic only for a
    constant M: in q, q̇ it is not, when M depends on q):
    ``q̇⁺ = q̇ + dt q̈(q, q̇)``, ``q⁺ = q + dt q̇⁺``, ``z⁺ = z + dt ż(q̇, z)``.
    """
    if method not in METHODS:
        raise ValueError(f"unknown fixed-step method {method!r}")
    x = SX.sym("x", sm.n_x)
    w = SX.sym("w", step_input_size(law, method, sm))
    p = SX.sym("p", param_size(law, sm))
    par = _params(law, sm, p)
    dt = par.dt
    ns = stage_input_size(law, sm)
    if method == "rk4":
        if w.numel() == 3 * ns:
            w0, wh, w1 = w[:ns], w[ns:2 * ns], w[2 * ns:]
        else:
            w0 = wh = w1 = w
        k1, tau = _closed_loop(law, sm, x, w0, par)
        k2, _ = _closed_loop(law, sm, x + 0.5 * dt * k1, wh, par)
        k3, _ = _closed_loop(law, sm, x + 0.5 * dt * k2, wh, par)
        k4, _ = _closed_loop(law, sm, x + dt * k3, w1, par)
        x_next = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    else:
        n = sm.n
        f, tau = _closed_loop(law, sm, x, w, par)
        q, qd, z = sm.split(x)
        qd_next = qd + dt * f[n:2 * n]
        parts = [q + dt * qd_next, qd_next]
        if z is not None:
            parts.append(z + dt * f[2 * n:])
        x_next = ca.vertcat(*parts)
    return ca.Function(name, [x, w, p], _cse([x_next, tau]), ["x", "w", "p"], ["x_next", "tau"])

