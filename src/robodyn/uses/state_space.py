"""State equations ``ẋ = f(x) + G(x) u`` of a model, in the velocity or the momentum form.

``rd.state_equations(dyn, form=...)`` gives a :class:`StateEquations`: compiled batch kernels
of ``f`` and ``G`` (the registry's ``velocity_state_equations`` / ``momentum_state_equations``,
graphs in :mod:`robodyn.graphs.state`, where the momentum form is derived) and their
``casadi.Function`` for users' own CasADi problems.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, ShapeError

__all__ = ["StateEquations", "state_equations", "FORMS"]

#: the state-equation forms and their kernels
FORMS = {"velocity": "velocity_state_equations", "momentum": "momentum_state_equations"}


def real_array(name: str, value: Any, size: int | None = None, *, where: str) -> np.ndarray:
    """``value`` as a float64 array whose last axis has ``size`` entries (any when ``None``);
    :class:`robodyn.ShapeError` naming ``where`` and ``name`` otherwise."""
    expected = "an array of real numbers" if size is None else f"shape ({size},) or (..., {size})"
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise ShapeError(f"{where}: {name} must have {expected}, got a ragged or non-numeric "
                         f"{type(value).__name__}") from None
    if arr.dtype.kind not in "fiu":
        raise ShapeError(f"{where}: {name} must hold real numbers, got dtype {arr.dtype} of shape {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    if size is not None and (arr.ndim == 0 or arr.shape[-1] != size):
        raise ShapeError(f"{where}: {name} must have {expected}, got {arr.shape}")
    return arr


def check_dynamics(dyn: Any, where: str) -> Any:
    """``dyn`` when it is a model's numeric dynamics (``rd.dynamics(model)``), else an
    :class:`robodyn.ArgumentError` that says how to get one."""
    from robodyn.kernels.dynamics import _KernelSet

    from robodyn.graphs.elastic import ElasticTerms

    if not isinstance(dyn, _KernelSet) or "velocity_state_equations" not in dyn.kernel_names:
        hint = " (call rd.dynamics(model) first)" if hasattr(dyn, "n") or hasattr(dyn, "joints") else ""
        raise ArgumentError(f"{where}: dyn must be the numeric dynamics of a model, rd.dynamics(model), "
                            f"got {type(dyn).__name__}{hint}")
    dims = dyn.terms.dims
    if dims.n_u != dims.n and not isinstance(dyn.terms, ElasticTerms):
        raise ArgumentError(
            f"{where}: {getattr(dyn.model, 'name', 'the model')!r} has n_u = {dims.n_u} inputs for n = {dims.n} "
            "coordinates; the state equations take the inputs as the generalized forces of the "
            "coordinates (or the motor torques of an elastic-joint robot)"
        )
    return dyn


class StateEquations:
    """The state equations ``ẋ = f(x) + G(x) u`` of a model (see :func:`state_equations`).

    Attributes
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        The model's numeric dynamics.
    form : {"velocity", "momentum"}
    n, n_u, n_z : int
        Coordinates, inputs, extension states; the state has ``n_x = 2 n + n_z`` entries.
    layout : tuple of (str, int)
        The state's blocks in order: ``(("q", n), ("qd", n))`` or ``(("q", n), ("p", n))``, then
        ``("z", n_z)`` when the model has extension states.
    """

    def __init__(self, dyn: Any, form: str) -> None:
        self.dyn = dyn
        self.form = form
        self.kernel_name = FORMS[form]
        dims = dyn.terms.dims
        self.n, self.n_u, self.n_z = dims.n, dims.n_u, dims.n_z
        self.n_x = 2 * self.n + self.n_z
        second = "qd" if form == "velocity" else "p"
        self.layout = (("q", self.n), (second, self.n)) + ((("z", self.n_z),) if self.n_z else ())
        self._functions: dict[str, ca.Function] = {}

    def __repr__(self) -> str:
        return f"StateEquations({self.dyn.model!r}, form={self.form!r}, n_x={self.n_x}, n_u={self.n_u})"

    # ------------------------------------------------------------------ numbers
    def evaluate(self, x: Any) -> Any:
        """``(f, G)`` at the states ``x`` ``(..., n_x)`` in one kernel call: a named tuple of
        ``f`` ``(..., n_x)`` and ``G`` ``(..., n_x, n_u)``.

        Raises
        ------
        ShapeError
            ``x`` does not have ``n_x`` entries on its last axis.
        NumericalError
            The mass matrix is singular at a sample (the result would hold inf/NaN).
        """
        return self.dyn.kernel(self.kernel_name)(x)

    def f(self, x: Any) -> np.ndarray:
        """The drift ``f(x)`` ``(..., n_x)``: ẋ at zero input (rad/s, m/s; rad/s², m/s² in the
        velocity form; N·m, N for ṗ in the momentum form)."""
        return self.evaluate(x).f

    def G(self, x: Any) -> np.ndarray:
        """The input matrix ``G(x)`` ``(..., n_x, n_u)`` (constant ``(0; B_u)`` in the momentum form)."""
        return self.evaluate(x).G

    def __call__(self, x: Any, u: Any) -> np.ndarray:
        """``ẋ = f(x) + G(x) u`` ``(..., n_x)``; the batch axes of ``x`` and ``u`` ``(..., n_u)``
        broadcast (inputs in N·m for revolute, N for prismatic joints)."""
        u = real_array("u", u, self.n_u, where="StateEquations")
        x = real_array("x", x, self.n_x, where="StateEquations")
        f, G = self.evaluate(x)
        return f + np.einsum("...ij,...j->...i", G, u)

    # ------------------------------------------------------------------ changes of variables
    def state(self, q: Any, qd: Any, z: Any = None) -> np.ndarray:
        """The state ``x`` ``(..., n_x)`` of positions ``q`` and velocities ``qd`` ``(..., n)``
        (rad, m; rad/s, m/s): ``(q, q̇)`` or ``(q, M(q) q̇)``, then ``z`` ``(..., n_z)``."""
        q = real_array("q", q, self.n, where="StateEquations.state")
        qd = real_array("qd", qd, self.n, where="StateEquations.state")
        second = qd if self.form == "velocity" else np.einsum("...ij,...j->...i", self.dyn.mass_matrix(q), qd)
        parts = list(np.broadcast_arrays(q, second))
        if self.n_z:
            if z is None:
                raise ArgumentError(f"StateEquations.state: the model has {self.n_z} extension states: give z")
            parts.append(np.broadcast_to(real_array("z", z, self.n_z, where="StateEquations.state"),
                                         parts[0].shape[:-1] + (self.n_z,)))
        elif z is not None:
            raise ArgumentError("StateEquations.state: the model has no extension states, z must be None")
        return np.concatenate(parts, axis=-1)

    def velocities(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q̇)`` of states ``x`` ``(..., n_x)`` (q̇ = M(q)⁻¹ p in the momentum form)."""
        x = real_array("x", x, self.n_x, where="StateEquations.velocities")
        q, second = x[..., : self.n], x[..., self.n: 2 * self.n]
        if self.form == "velocity":
            return q, second
        return q, np.linalg.solve(self.dyn.mass_matrix(q), second[..., None])[..., 0]

    # ------------------------------------------------------------------ CasADi
    def function(self, name: str = "xdot") -> ca.Function:
        """A ``casadi.Function`` of the state equations for one's own CasADi problems.

        Parameters
        ----------
        name : {"xdot", "f", "G"}
            ``"xdot"``: ``(x, u) -> f(x) + G(x) u`` ``(n_x, 1)``; ``"f"``: ``x -> f(x)``;
            ``"G"``: ``x -> G(x)`` ``(n_x, n_u)``. Inputs named ``x`` and ``u``.

        Raises
        ------
        ArgumentError
            ``name`` is not one of them.
        """
        if name not in ("xdot", "f", "G"):
            raise ArgumentError(f"StateEquations.function: name must be 'xdot', 'f' or 'G', got {name!r}")
        fn = self._functions.get(name)
        if fn is None:
            kernel = self.dyn.function(self.kernel_name)
            x = ca.SX.sym("x", self.n_x)
            f, G = kernel(x)  # dyn.function gives G in its shape (n_x, n_u)
            if name == "f":
                fn = ca.Function(f"{self.form}_f", [x], [f], ["x"], ["f"])
            elif name == "G":
                fn = ca.Function(f"{self.form}_G", [x], [G], ["x"], ["G"])
            else:
                u = ca.SX.sym("u", self.n_u)
                fn = ca.Function(f"{self.form}_xdot", [x, u], [f + G @ u], ["x", "u"], ["xdot"])
            self._functions[name] = fn
        return fn


def state_equations(dyn: Any, form: str = "velocity") -> StateEquations:
    """The state equations ``ẋ = f(x) + G(x) u`` of a model.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        ``rd.dynamics(model)`` of a robot, a Lagrangian system or an elastic-joint robot.
    form : {"velocity", "momentum"}
        ``"velocity"``: ``x = (q, q̇)``, ``f = (q̇, −M⁻¹ (c + g + τ_f))``, ``G = (0; M⁻¹ B_u)``.
        ``"momentum"``: ``x̃ = (q, p)`` with the generalized momentum ``p = M(q) q̇``;
        ``q̇ = M⁻¹ p`` and ``ṗ = ½ (∂(q̇ᵀ M q̇)/∂q)ᵀ − g − τ_f + B_u u``: Lagrange's equation
        ``ṗ = ∂L/∂q + B_u u − τ_f`` (``L = T − U``), equal to ``Sᵀ q̇ − g − τ_f + B_u u`` by
        ``Ṁ = S + Sᵀ`` (``c = S q̇``); so ``f̃ = (M⁻¹ p, ∂T/∂q − g − τ_f)``, ``G̃ = (0; B_u)``.

    Returns
    -------
    StateEquations
        ``f(x)``, ``G(x)``, ``evaluate(x)`` (both), ``se(x, u)`` (ẋ), ``state(q, qd)`` and
        ``velocities(x)`` (the change of variables), ``function("xdot" | "f" | "G")``.

    Notes
    -----
    M includes the rotor inertia B_m. ``u`` are the model inputs: for a robot the joint torques
    τ (N·m for revolute, N for prismatic joints; ``B_u = I``); for an elastic-joint robot
    (coordinates ``(q, θ)``, n = 2N) the N motor torques acting on θ (``B_u = (0; I_N)``), so
    ``x = (q, θ, q̇, θ̇)``. Extension states z (LuGre bristles) follow as ``ż`` rows when the
    model has them. Friction takes the kernels' ``sgn`` (exact, or smooth with
    ``rd.dynamics(model, smoothing=ε)``).

    Raises
    ------
    ArgumentError
        ``dyn`` is not a model's numeric dynamics or ``form`` is not allowed.

    Examples
    --------
    >>> import robodyn as rd
    >>> se = rd.state_equations(rd.dynamics(rd.models.planar_2r()))
    >>> se.f([0.0, 0.0, 0.0, 0.0]).shape, se.G([0.0, 0.0, 0.0, 0.0]).shape
    ((4,), (4, 2))
    """
    check_dynamics(dyn, "state_equations")
    if not isinstance(form, str) or form not in FORMS:
        raise ArgumentError(f"state_equations: form must be 'velocity' or 'momentum', got {form!r}")
    return StateEquations(dyn, form)
