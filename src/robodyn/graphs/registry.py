"""THE kernel registry: every numeric kernel of robodyn, with its named inputs and outputs.

A kernel is one :class:`KernelSpec` in :data:`REGISTRY` plus the graph its ``build`` makes:

* ``inputs`` — signal names of the vocabulary :data:`SIGNALS` (``q``, ``qd``, ``qdd``,
  ``qddd``, ``qdddd``, ``tau``, ``u``, ``tau_m``, ``theta``, ``z``, ``x``, ``t``, ``dt``,
  ``kp``, ``kd``), each with the size rule of the vocabulary unless ``input_sizes`` overrides
  it (``{"x": "2n"}``);
* ``outputs`` — any number of :class:`Output` (name, shape, unit, doc); a shape is a tuple of
  size rules, e.g. ``("n", "n")``, ``()`` for a scalar, ``(4, 4)``;
* ``build(model, *inputs)`` — the SX graph of each output from a
  :class:`robodyn.graphs.joint_space.JointSpaceModel` (rigid-body terms + extensions) and SX
  column symbols of the inputs.

Size rules are ``"n"`` (coordinates), ``"n_u"`` (inputs), ``"n_z"`` (extension states), an
integer multiple of one (``"2n"``) or a plain integer; :class:`robodyn.graphs.terms.Dims` gives
their values for one model. Everything downstream is generic in these: the C driver
(:mod:`robodyn.kernels.build`), the NumPy boundary (:mod:`robodyn.kernels.evaluate`), the
``Dynamics`` methods with their signatures and docstrings (:mod:`robodyn.kernels.dynamics`) and
the closed-form models (:mod:`robodyn.closed_form.numeric`). Kernel, signal and output names are
robodyn's own identifiers, checked here: no user string reaches a graph or generated code.
"""

from __future__ import annotations

import collections
import keyword
import math
import re
import textwrap
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import casadi as ca

from robodyn.graphs.derivatives import forward_dynamics_derivatives, inverse_dynamics_derivatives
from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.spatial import SX
from robodyn.graphs.terms import Dims, ModelTerms

__all__ = [
    "Signal", "SIGNALS", "Output", "KernelSpec", "REGISTRY", "size", "shape", "shape_text",
    "kernel_names", "build_function", "SINGULAR_MASS", "OVERFLOW",
]


# ---------------------------------------------------------------------------- the vocabulary
@dataclass(frozen=True)
class Signal:
    """One signal of the vocabulary: its name, size rule, unit and meaning."""

    name: str
    size: str
    unit: str
    doc: str


SIGNALS: dict[str, Signal] = {s.name: s for s in (
    Signal("q", "n", "rad (R) or m (P)", "Joint positions"),
    Signal("qd", "n", "rad/s or m/s", "Joint velocities"),
    Signal("qdd", "n", "rad/s² or m/s²", "Joint accelerations"),
    Signal("qddd", "n", "rad/s³ or m/s³", "Joint jerks (third derivative of q)"),
    Signal("qdddd", "n", "rad/s⁴ or m/s⁴", "Joint snaps (fourth derivative of q)"),
    Signal("tau", "n", "N·m (R) or N (P)", "Joint torques (forces for prismatic joints)"),
    Signal("u", "n_u", "N·m or N", "Model inputs"),
    Signal("tau_m", "n_u", "N·m", "Motor torques, before the gears"),
    Signal("theta", "n_u", "rad", "Motor positions after the reduction (θ_i = θ_m,i / n_r,i)"),
    Signal("z", "n_z", "rad (R) or m (P)", "Internal states of the extensions (LuGre bristle deflections)"),
    Signal("x", "2n", "rad, m, rad/s, m/s", "State; its layout is documented per kernel"),
    Signal("t", "1", "s", "Time"),
    Signal("dt", "1", "s", "Time step"),
    Signal("kp", "n", "N·m/rad or N/m", "Proportional gains"),
    Signal("kd", "n", "N·m·s/rad or N·s/m", "Derivative gains"),
)}

_RULE = re.compile(r"(\d*)(n|n_u|n_z)")
_TERM = r"\d*(?:n_u|n_z|n)"
#: a sum of sizes such as ``"2n+n_z"`` (each term a multiple of one size; no constants)
_SUM = re.compile(rf"{_TERM}(?:\+{_TERM})+")
_NAME = re.compile(r"[a-z][a-z0-9_]*")
_OUTPUT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def _check_rule(rule: int | str) -> None:
    if isinstance(rule, bool) or not (
        (isinstance(rule, int) and rule >= 0)
        or (isinstance(rule, str) and (rule.isdigit() or _RULE.fullmatch(rule) or _SUM.fullmatch(rule)))
    ):
        raise ValueError(
            f"not a size rule: {rule!r} (an int, 'n', 'n_u', 'n_z', a multiple such as '2n' or a sum "
            "such as '2n+n_z')"
        )


def size(rule: int | str, dims: Dims) -> int:
    """The value of a size rule for a model: ``size("2n", Dims(7, 7))`` is 14,
    ``size("2n+n_z", Dims(7, 7, 7))`` is 21."""
    if isinstance(rule, int):
        return rule
    if rule.isdigit():
        return int(rule)
    if "+" in rule:
        if not _SUM.fullmatch(rule):
            raise ValueError(f"not a size rule: {rule!r}")
        return sum(size(term, dims) for term in rule.split("+"))
    m = _RULE.fullmatch(rule)
    return int(m.group(1) or 1) * getattr(dims, m.group(2))


def shape(rules: Sequence[int | str], dims: Dims) -> tuple[int, ...]:
    """A shape of size rules, evaluated for a model."""
    return tuple(size(r, dims) for r in rules)


def shape_text(rules: Sequence[int | str], *, batch: bool = True) -> str:
    """``("n", "n")`` as ``"(..., n, n)"`` (``"(...)"`` for a scalar)."""
    parts = (["..."] if batch else []) + [str(r) for r in rules]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 and not batch else "") + ")"


# ---------------------------------------------------------------------------- kernel specs
@dataclass(frozen=True)
class Output:
    """One named output of a kernel: per-sample ``shape`` (size rules), unit and meaning."""

    name: str
    shape: tuple[int | str, ...]
    unit: str
    doc: str


#: NumericalError causes named in messages (what a non-finite result from finite inputs means)
OVERFLOW = "the computation overflows (or divides by zero) at these inputs: are they too large?"
SINGULAR_MASS = (
    "the mass matrix M(q) is singular at this q (e.g. a joint that moves no mass), or the numbers overflow"
)


@dataclass(frozen=True)
class KernelSpec:
    """How one kernel is called and built (see the module docstring).

    Attributes
    ----------
    name : str
        Method and kernel name (the C function is ``rd_<name>``).
    inputs : tuple of str
        Signal names, in call order.
    outputs : tuple of Output
        One or more; several come back as the NamedTuple :attr:`result_type`.
    build : callable
        ``build(model, *inputs) -> SX or tuple of SX`` (one per output; a 3-axis output as a
        list of matrices along its first axis).
    summary : str
        First docstring line, with the math.
    algorithm : str
        How it is computed (one line; the README's method table).
    notes : str
        More of the docstring (numpydoc "Notes").
    group : {"dynamics", "kinematics"}
        Kinematics kernels need a model with kinematics (a :class:`robodyn.Robot`).
    input_sizes : mapping
        Size rules that replace the vocabulary's for this kernel (``{"x": "2n"}``).
    nonfinite_cause : str
        The likely cause named in a :class:`robodyn.NumericalError`.
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[Output, ...]
    build: Callable[..., Any]
    summary: str
    algorithm: str
    notes: str = ""
    group: str = "dynamics"
    input_sizes: Mapping[str, str] = field(default_factory=dict)
    nonfinite_cause: str = OVERFLOW

    def __post_init__(self) -> None:
        if not _NAME.fullmatch(self.name) or keyword.iskeyword(self.name):
            raise ValueError(f"kernel name {self.name!r} is not a lower-case identifier")
        if not self.inputs or len(set(self.inputs)) != len(self.inputs) or "out" in self.inputs:
            raise ValueError(f"kernel {self.name}: inputs must be distinct signal names, got {self.inputs}")
        unknown = [s for s in self.inputs if s not in SIGNALS]
        if unknown:
            raise ValueError(f"kernel {self.name}: {unknown} not in the signal vocabulary")
        if not self.outputs or len({o.name for o in self.outputs}) != len(self.outputs):
            raise ValueError(f"kernel {self.name}: outputs must have distinct names")
        for o in self.outputs:
            if not _OUTPUT_NAME.fullmatch(o.name) or keyword.iskeyword(o.name) or o.name.startswith("_"):
                raise ValueError(f"kernel {self.name}: output name {o.name!r} is not an identifier")
            for r in o.shape:
                _check_rule(r)
        for r in self.input_sizes.values():
            _check_rule(r)
        if self.group not in ("dynamics", "kinematics"):
            raise ValueError(f"kernel {self.name}: unknown group {self.group!r}")
        if len(self.outputs) > 1:
            typename = "".join(w.capitalize() for w in self.name.split("_"))
            result = collections.namedtuple(typename, [o.name for o in self.outputs], module=__name__)
            result.__doc__ = f"The outputs of ``{self.name}``: " + ", ".join(
                f"``{o.name}`` {shape_text(o.shape)}" for o in self.outputs
            ) + "."
            object.__setattr__(self, "_result_type", result)
        else:
            object.__setattr__(self, "_result_type", None)

    @property
    def result_type(self) -> type | None:
        """The NamedTuple of a kernel with several outputs (fields: the output names), else ``None``."""
        return self._result_type  # type: ignore[attr-defined]

    def input_rule(self, signal: str) -> str:
        """The size rule of input ``signal`` for this kernel."""
        return self.input_sizes.get(signal, SIGNALS[signal].size)

    def input_sizes_for(self, dims: Dims) -> tuple[int, ...]:
        """Per-sample sizes of the inputs, in order, for a model."""
        return tuple(size(self.input_rule(s), dims) for s in self.inputs)

    def output_shapes_for(self, dims: Dims) -> tuple[tuple[int, ...], ...]:
        """Per-sample shapes of the outputs, in order, for a model."""
        return tuple(shape(o.shape, dims) for o in self.outputs)

    def docstring(self) -> str:
        """The numpydoc docstring of the ``Dynamics`` method of this kernel."""
        lines = [self.summary, "", "Parameters", "----------"]
        for s in self.inputs:
            sig = SIGNALS[s]
            lines += [f"{s} : array_like, shape {shape_text([self.input_rule(s)])}", f"    {sig.doc}, {sig.unit}."]
        if self.result_type is None:
            o = self.outputs[0]
            lines += [
                "out : ndarray, optional",
                f"    Preallocated result, shape {shape_text(o.shape)} (the batch shape of the inputs): a",
                "    writeable C-contiguous float64 array, filled and returned.",
                "", "Returns", "-------",
                f"{o.name} : ndarray, shape {shape_text(o.shape)}", f"    {_meaning(o)}",
            ]
        else:
            fields = ", ".join(o.name for o in self.outputs)
            lines += [
                "out : sequence of ndarray, optional",
                f"    Preallocated results, one per output in the order ({fields}) — e.g. the",
                "    result of an earlier call — each a writeable C-contiguous float64 array of its",
                "    output's shape; filled and returned in the result tuple.",
                "", "Returns", "-------",
                f"{self.result_type.__name__}",
                f"    A named tuple ({fields}):",
                "",
            ]
            for o in self.outputs:
                lines += [f"    {o.name} : ndarray, shape {shape_text(o.shape)}", f"        {_meaning(o)}"]
        lines += [
            "", "Raises", "------", "ShapeError",
            "    An argument is not an array of real numbers of its shape, the batch axes do not",
            "    broadcast, or ``out`` does not fit.",
            "NumericalError",
            "    The result of a sample holds inf/NaN although all its inputs are finite (a batch",
            f"    names its first such sample); likely cause: {self.nonfinite_cause}",
        ]
        lines += ["", "Notes", "-----", f"Algorithm: {self.algorithm}."]
        if self.notes:
            lines += ["", self.notes]
        return "\n".join(_wrap(line) for line in lines)


def _meaning(o: Output) -> str:
    return f"{o.doc}, {o.unit}." if o.unit else f"{o.doc}."


def _wrap(line: str, width: int = 96) -> str:
    """A docstring line wrapped at ``width``, continuation lines indented like the first."""
    indent = line[: len(line) - len(line.lstrip())]
    return textwrap.fill(line, width, initial_indent="", subsequent_indent=indent, break_long_words=False,
                         break_on_hyphens=False) if len(line) > width else line


# ---------------------------------------------------------------------------- the kernels
_TAU = "N·m (R) or N (P)"
_FRICTION_NOTE = (
    "Friction takes the exact ``sgn(q̇)`` (``sgn(0) = 0``) unless the kernel set was made with "
    "``smoothing=ε`` (then ``tanh(q̇/ε)``)."
)


_FRICTION_SLOPE_NOTE = (
    "Friction enters {}: with the exact ``sgn`` its jump at ``q̇ = 0`` counts as slope 0; with "
    "``smoothing=ε`` the slope of ``tanh(q̇/ε)``."
)


def _specs() -> list[KernelSpec]:
    def per_joint(name: str, doc: str) -> tuple[Output, ...]:
        return (Output(name, ("n",), _TAU, doc),)

    def matrix(name: str, unit: str, doc: str) -> Output:
        return Output(name, ("n", "n"), unit, doc)

    return [
        KernelSpec(
            "inverse_dynamics", ("q", "qd", "qdd"), per_joint("tau", "Joint torques"),
            lambda m, q, qd, qdd: m.inverse_dynamics(q, qd, qdd),
            "Joint torques ``τ = (M + B_m) q̈ + c + g + τ_f(q̇)`` (Newton–Euler; motors and friction "
            "included when the robot has them).",
            "recursive Newton–Euler, + motor inertia B_m q̈, + friction τ_f(q̇)",
            _FRICTION_NOTE + " The rigid part alone is ``rigid_inverse_dynamics``, the friction "
            "alone ``friction_torque``.",
        ),
        KernelSpec(
            "rigid_inverse_dynamics", ("q", "qd", "qdd"), per_joint("tau", "Joint torques of the rigid bodies"),
            lambda m, q, qd, qdd: m.terms.rigid_torque(q, qd, qdd),
            "Rigid-body joint torques ``τ = M(q) q̈ + c(q, q̇) + g(q)`` (Newton–Euler), without motor "
            "inertia and friction.",
            "recursive Newton–Euler of the rigid bodies",
        ),
        KernelSpec(
            "friction_torque", ("qd",), per_joint("tau_f", "Friction torques"),
            lambda m, qd: m.friction_torque(qd),
            "Joint friction torques ``τ_f(q̇) = F_V q̇ + (F_C + (F_S − F_C) e^{−(q̇/v_s)²}) sgn(q̇)`` "
            "(zero without friction).",
            "the friction terms of the robot (viscous, Coulomb, Stribeck)",
            _FRICTION_NOTE + " ``inverse_dynamics = rigid_inverse_dynamics + B_m q̈ + friction_torque``.",
        ),
        KernelSpec(
            "mass_matrix", ("q",), (matrix("M", "kg·m², kg·m or kg", "Mass matrix M(q) + B_m"),),
            lambda m, q: m.mass_matrix(q),
            "Mass matrix ``M(q) + B_m`` (composite rigid body; motor inertia included), symmetric.",
            "composite rigid body (+ B_m)",
        ),
        KernelSpec(
            "coriolis", ("q", "qd"), per_joint("c", "Coriolis and centrifugal torques"),
            lambda m, q, qd: m.terms.rigid_torque(q, qd, None, gravity=False),
            "Coriolis and centrifugal vector ``c(q, q̇)`` of the rigid bodies.",
            "Newton–Euler with q̈ = 0, g = 0",
        ),
        KernelSpec(
            "gravity", ("q",), per_joint("g", "Gravity torques"),
            lambda m, q: m.terms.rigid_torque(q, None, None),
            "Gravity vector ``g(q) = (∂U/∂q)ᵀ``.",
            "Newton–Euler with q̇ = q̈ = 0",
        ),
        KernelSpec(
            "coriolis_matrix", ("q", "qd"), (matrix("S", "kg·m²/s (per joint kinds)", "Factorization matrix S(q, q̇)"),),
            lambda m, q, qd: m.terms.coriolis_matrix(q, qd),
            "Christoffel factorization ``S(q, q̇)`` with ``c = S q̇`` and ``Ṁ − 2S`` skew-symmetric.",
            "Christoffel symbols by AD of the CRBA graph",
            "The simplified motor inertia B_m is constant and contributes nothing to ``S`` (nor to ``c``); "
            "the rotors of the complete rotor model are bodies of ``M(q)`` and enter both.",
        ),
        KernelSpec(
            "forward_dynamics", ("q", "qd", "tau"), (Output("qdd", ("n",), "rad/s² or m/s²", "Joint accelerations"),),
            lambda m, q, qd, tau: m.forward_dynamics(q, qd, tau),
            "Joint accelerations ``q̈ = (M + B_m)⁻¹ (τ − τ_f(q̇) − c − g)`` (CRBA + LDLᵀ).",
            "CRBA + unrolled LDLᵀ solve (faster here than the articulated-body algorithm, which is kept as a check)",
            _FRICTION_NOTE + " At ``q̇_i = 0`` the exact kernel applies no Coulomb or Stribeck torque "
            "on joint i (stiction is not modelled: a joint at rest accelerates under any net torque); "
            "the smooth variant is continuous there and also zero at ``q̇_i = 0``.",
            nonfinite_cause=SINGULAR_MASS,
        ),
        KernelSpec(
            "kinetic_energy", ("q", "qd"), (Output("T", (), "J", "Kinetic energy"),),
            lambda m, q, qd: m.kinetic_energy(q, qd),
            "Kinetic energy ``T = ½ q̇ᵀ (M + B_m) q̇``.",
            "spatial velocities and inertias of the bodies (+ ½ q̇ᵀ B_m q̇)",
        ),
        KernelSpec(
            "potential_energy", ("q",), (Output("U", (), "J", "Gravitational potential energy"),),
            lambda m, q: m.terms.potential_energy(q),
            "Gravitational potential energy ``U(q)`` (zero at the base origin).",
            "body poses",
        ),
        KernelSpec(
            "motor_mass_matrix", ("q",),
            (matrix("M_m", "kg·m² (motor side)", "Inertia seen in motor coordinates"),),
            lambda m, q: m.motor_side(m.mass_matrix(q), matrix=True),
            "Inertia in motor coordinates ``θ_m = Γ q``: ``Γ⁻ᵀ (M(q) + B_m) Γ⁻¹``; for uncoupled gears "
            "``I_m + m_ii(q)/n_ri²`` on the diagonal and ``m_ij/(n_ri n_rj)`` off it (the lecture's "
            "motor-side model).",
            "CRBA (+ B_m), transformed by the constant Γ⁻¹",
            "Without motors Γ = I (direct drive): the link-side mass matrix.",
        ),
        KernelSpec(
            "motor_inverse_dynamics", ("q", "qd", "qdd"),
            (Output("tau_m", ("n",), "N·m (motor side, before the gears)", "Motor torques"),),
            lambda m, q, qd, qdd: m.motor_side(m.inverse_dynamics(q, qd, qdd), matrix=False),
            "Motor torques before the gears ``τ_m = Γ⁻ᵀ τ`` for the link motion (q, q̇, q̈), friction and "
            "rotor inertia included (``τ = Γᵀ τ_m``).",
            "Newton–Euler (+ B_m q̈ + τ_f), transformed by the constant Γ⁻ᵀ",
            "Without motors Γ = I: the link-side torques.",
        ),
        KernelSpec(
            "inverse_dynamics_derivatives", ("q", "qd", "qdd"),
            (
                matrix("dtau_dq", "τ units per q unit (N·m/rad, N/m, ...)", "∂τ/∂q"),
                matrix("dtau_dqd", "τ units per q̇ unit (N·m·s/rad, N·s/m, ...)", "∂τ/∂q̇ (friction included)"),
                matrix("M", "kg·m², kg·m or kg", "∂τ/∂q̈ = M(q) + B_m"),
            ),
            inverse_dynamics_derivatives,
            "Derivatives of the inverse dynamics ``(∂τ/∂q, ∂τ/∂q̇, M + B_m)`` (as Pinocchio's "
            "``computeRNEADerivatives``).",
            "analytic recursive derivatives of the Newton–Euler algorithm (Carpentier & Mansard 2018; "
            "M from the same passes) for rigid-body chains, reverse-mode AD of the Newton–Euler graph for "
            "the complete rotor model and closed forms",
            _FRICTION_SLOPE_NOTE.format("∂τ/∂q̇"),
        ),
        KernelSpec(
            "forward_dynamics_derivatives", ("q", "qd", "tau"),
            (
                matrix("dqdd_dq", "q̈ units per q unit (1/s²)", "∂q̈/∂q"),
                matrix("dqdd_dqd", "q̈ units per q̇ unit (1/s)", "∂q̈/∂q̇ (friction included)"),
                matrix("M_inv", "1/(kg·m²), ...", "∂q̈/∂τ = (M(q) + B_m)⁻¹"),
            ),
            forward_dynamics_derivatives,
            "Derivatives of the forward dynamics ``(∂q̈/∂q, ∂q̈/∂q̇, (M + B_m)⁻¹)`` (as Pinocchio's "
            "``computeABADerivatives``).",
            "implicit function theorem on the inverse dynamics: −(M + B_m)⁻¹ ∂τ/∂(q, q̇) at q̈ = FD(q, q̇, τ) "
            "(∂τ/∂(q, q̇), M and c + g from the passes of inverse_dynamics_derivatives), one LDLᵀ factorization",
            _FRICTION_SLOPE_NOTE.format("∂q̈/∂q̇"),
            nonfinite_cause=SINGULAR_MASS,
        ),
        KernelSpec(
            "fk", ("q",), (Output("T_base_tool", (4, 4), "m (translation)", "End-effector pose in the base frame"),),
            lambda m, q: m.terms.fk(q),
            "End-effector pose ``T_base_tool`` ``(..., 4, 4)`` (homogeneous matrix).",
            "product of the joint transforms", group="kinematics",
        ),
        KernelSpec(
            "link_poses", ("q",),
            (Output("T_base_link", ("n", 4, 4), "m (translation)", "Pose of every link frame in the base frame"),),
            lambda m, q: m.terms.link_poses(q),
            "Pose of every link frame in the base frame, ``(..., n, 4, 4)``.",
            "products of the joint transforms", group="kinematics",
        ),
        KernelSpec(
            "jacobian", ("q",),
            (Output("J", (6, "n"), "m/rad, 1 (per joint kinds)", "Geometric Jacobian, linear rows first, base frame"),),
            lambda m, q: m.terms.jacobian(q),
            "Geometric Jacobian of the end effector ``(..., 6, n)``: linear rows first, base frame.",
            "joint axes and positions in the base frame", group="kinematics",
        ),
    ]


# ---------------------------------------------------------------------------- state space, operational space
_STATE_NOTE = (
    "State ``x = (q, q̇)`` (velocity form) or ``x̃ = (q, p)``, ``p = (M + B_m) q̇`` (momentum form), "
    "then the extension states z when the model has them; ``u`` are the model inputs (rigid robots: "
    "the joint torques τ). See :mod:`robodyn.graphs.state` for the derivation."
)


def _state_specs(gen: str = _TAU) -> list[KernelSpec]:
    """The state-equation kernels (any model: rigid, closed form, elastic; the builders of
    :mod:`robodyn.graphs.state` tell the model kinds apart)."""
    from robodyn.graphs import state

    x_rule = {"x": "2n+n_z"}
    fx = Output("f", ("2n+n_z",), "rad/s, m/s, rad/s², m/s² (per row)", "Drift f(x) of ẋ = f(x) + G(x) u")
    return [
        KernelSpec(
            "velocity_state_equations", ("x",),
            (fx, Output("G", ("2n+n_z", "n_u"), "ẋ units per input unit", "Input matrix G(x)")),
            state.velocity_state_equations,
            "State equations ``ẋ = f(x) + G(x) u`` with ``x = (q, q̇)``: ``f = (q̇, −M⁻¹ (c + g + τ_f))``, "
            "``G = (0; M⁻¹ B_u)`` (B_u = I for rigid robots, (0; I) for the motors of elastic joints).",
            "CRBA + unrolled LDLᵀ solve (M⁻¹ as the solve of the identity)",
            _STATE_NOTE, input_sizes=x_rule, nonfinite_cause=SINGULAR_MASS,
        ),
        KernelSpec(
            "momentum_state_equations", ("x",),
            (Output("f", ("2n+n_z",), "rad/s, m/s, N·m, N (per row)", "Drift f̃(x̃) of the momentum form"),
             Output("G", ("2n+n_z", "n_u"), "1", "Input matrix G̃ = (0; B_u), constant")),
            state.momentum_state_equations,
            "State equations in the generalized momentum ``x̃ = (q, p = M q̇)``: ``q̇ = M⁻¹ p``, "
            "``ṗ = ½ (∂(q̇ᵀ M q̇)/∂q)ᵀ − g − τ_f + B_u u = Sᵀ q̇ − g − τ_f + B_u u``.",
            "reverse-mode AD of the kinetic energy at fixed q̇, then q̇ = M⁻¹ p (one LDLᵀ solve)",
            _STATE_NOTE, input_sizes=x_rule, nonfinite_cause=SINGULAR_MASS,
        ),
        KernelSpec(
            "state_jacobians", ("x", "u"),
            (Output("A", ("2n+n_z", "2n+n_z"), "1/s, 1/s² (per block)", "∂ẋ/∂x of the velocity form"),
             Output("B", ("2n+n_z", "n_u"), "ẋ units per input unit", "∂ẋ/∂u = G(x)")),
            state.state_jacobians,
            "Jacobians ``A = ∂ẋ/∂x = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`` and ``B = ∂ẋ/∂u = [[0], [M⁻¹ B_u]]`` "
            "of the velocity-form state equations at ``(x, u)``.",
            "rigid robots: the forward-dynamics derivatives (implicit function theorem on the inverse "
            "dynamics, its analytic recursive derivatives for rigid-body chains); elastic joints and extension "
            "states: CasADi AD of f + G u",
            _STATE_NOTE + " " + _FRICTION_SLOPE_NOTE.format("∂q̈/∂q̇"),
            input_sizes=x_rule, nonfinite_cause=SINGULAR_MASS,
        ),
    ]


def _operational_specs() -> list[KernelSpec]:
    from robodyn.graphs.operational import jacobian_derivative

    return [
        KernelSpec(
            "jacobian_derivative", ("q", "qd"),
            (Output("Jdot", (6, "n"), "m/(rad·s), 1/s (per joint kinds)",
                    "Time derivative of the geometric Jacobian, linear rows first, base frame"),),
            jacobian_derivative,
            "Time derivative ``J̇(q, q̇)`` ``(..., 6, n)`` of the geometric Jacobian: the tool's "
            "acceleration is ``J q̈ + J̇ q̇`` (linear rows first, base frame).",
            "forward-mode AD of the Jacobian graph in the direction q̇", group="kinematics",
        ),
    ]


#: every kernel, in the order listed to users (dynamics first, then kinematics)
REGISTRY: dict[str, KernelSpec] = {
    spec.name: spec
    for spec in sorted((*_specs(), *_state_specs(), *_operational_specs()), key=lambda s: s.group != "dynamics")
}

for _spec in REGISTRY.values():  # result types importable by name (results pickle)
    if _spec.result_type is not None:
        globals()[_spec.result_type.__name__] = _spec.result_type
del _spec


def kernel_names(groups: Sequence[str] = ("dynamics", "kinematics")) -> tuple[str, ...]:
    """Names of the registry's kernels of the given groups, in registry order."""
    return tuple(nm for nm, s in REGISTRY.items() if s.group in groups)


# ---------------------------------------------------------------------------- graphs -> functions
def _flat(x: Any) -> SX:
    """An output graph as one dense column: matrices row by row, lists of matrices one after another."""
    if isinstance(x, (list, tuple)):
        return ca.vertcat(*[_flat(e) for e in x])
    x = SX(x)
    return ca.densify(ca.reshape(x.T, x.numel(), 1))


def build_function(terms: ModelTerms, spec: KernelSpec | str, *, smoothing: float | None = None) -> ca.Function:
    """The ``casadi.Function`` ``rd_<name>`` of one kernel for a model's terms.

    Inputs are ``(size, 1)`` SX columns named after their signals; outputs are dense columns
    (row-major flattening) named after the spec's outputs, with common subexpressions shared
    across them.

    Parameters
    ----------
    terms : ModelTerms
    spec : KernelSpec or str
        A registry entry or its name.
    smoothing : float or None
        ε of the smooth ``sgn`` (``None``: exact).
    """
    spec = REGISTRY[spec] if isinstance(spec, str) else spec
    if spec.group == "kinematics" and not terms.kinematics:
        raise ValueError(f"kernel {spec.name} needs a model with kinematics")
    model = JointSpaceModel(terms, smoothing=smoothing)
    dims = terms.dims
    syms = [SX.sym(s, n) for s, n in zip(spec.inputs, spec.input_sizes_for(dims))]
    built = spec.build(model, *syms)
    outs = [built] if len(spec.outputs) == 1 else list(built)
    flat = [_flat(o) for o in outs]
    for f, o, shp in zip(flat, spec.outputs, spec.output_shapes_for(dims)):
        if f.numel() != math.prod(shp):  # pragma: no cover - a registry bug
            raise ValueError(f"kernel {spec.name}: output {o.name} has {f.numel()} entries, not {shp}")
    if hasattr(ca, "cse"):
        flat = ca.cse(flat)
    return ca.Function(f"rd_{spec.name}", syms, flat, list(spec.inputs), [o.name for o in spec.outputs])


# ---------------------------------------------------------------------------- elastic joints
def _elastic_specs() -> list[KernelSpec]:
    """The kernels of an :class:`robodyn.ElasticJointRobot`: n = 2N coordinates ``(q, θ)``,
    n_u = N motor torques (the builds call :class:`robodyn.graphs.elastic.ElasticTerms`)."""
    gen = "N·m or N (per coordinate kind)"
    notes = ("Coordinates ``(q, θ)``: the N link positions, then the N motor positions after the "
             "reduction (θ_i = θ_m,i / n_r,i); rows and columns of every output follow that order.")

    def vec(name: str, doc: str) -> tuple[Output, ...]:
        return (Output(name, ("n",), gen, doc),)

    return [
        KernelSpec(
            "mass_matrix", ("q",), (Output("M", ("n", "n"), "kg·m², kg·m or kg", "Mass matrix blockdiag(M(q), B_m)"),),
            lambda m, q: m.terms.mass_matrix(q),
            "Mass matrix ``blockdiag(M(q), B_m)`` of the 2N coordinates (links, then motors), symmetric.",
            "composite rigid body for M(q), the constant diagonal B_m", notes,
        ),
        KernelSpec(
            "coriolis", ("q", "qd"), vec("c", "Coriolis and centrifugal torques (zero on the motor rows)"),
            lambda m, q, qd: m.terms.coriolis(q, qd),
            "Coriolis and centrifugal vector ``(c(q, q̇), 0)`` of the 2N coordinates.",
            "Newton–Euler of the links with q̈ = 0, g = 0", notes,
        ),
        KernelSpec(
            "gravity", ("q",), vec("g", "Gravity torques (zero on the motor rows)"),
            lambda m, q: m.terms.gravity(q),
            "Gravity vector ``(g(q), 0)`` of the 2N coordinates; the elastic torque is NOT included "
            "(it is ``elastic_torque``).",
            "Newton–Euler of the links with q̇ = q̈ = 0",
            notes + " ``gravity + elastic_torque`` at ``q̇ = θ̇ = 0`` is ``(∂U/∂(q, θ))ᵀ`` of "
            "``potential_energy``.",
        ),
        KernelSpec(
            "elastic_torque", ("q", "qd"),
            vec("tau_e", "Elastic (and damping) torques of the transmissions"),
            lambda m, q, qd: m.terms.elastic_torque(q, qd),
            "Transmission torques ``(e, −e)``, ``e = K (q − θ) + D (q̇ − θ̇)``, of the 2N coordinates.",
            "diagonal K and D",
            notes,
        ),
        KernelSpec(
            "friction_torque", ("qd",), vec("tau_f", "Friction torques (zero on the link rows)"),
            lambda m, qd: m.terms.friction_torque(qd, smoothing=m.smoothing),
            "Friction torques ``(0, τ_f(θ̇))`` of the 2N coordinates: the robot's friction acts on the "
            "motors (zero without friction).",
            "the friction terms of the robot (viscous, Coulomb, Stribeck) at the motor velocities θ̇",
            notes + " " + _FRICTION_NOTE + " The friction of the robot given to "
            ":class:`robodyn.ElasticJointRobot` is that of the motor side (bearings, gears: before "
            "the spring), so that the rigid limit K → ∞ is the robot with that friction.",
        ),
        KernelSpec(
            "coriolis_matrix", ("q", "qd"),
            (Output("S", ("n", "n"), "kg·m²/s (per joint kinds)", "Factorization matrix blockdiag(S(q, q̇), 0)"),),
            lambda m, q, qd: m.terms.coriolis_matrix(q, qd),
            "Christoffel factorization ``blockdiag(S(q, q̇), 0)`` with ``c = S q̇`` and ``Ṁ − 2S`` skew-symmetric.",
            "Christoffel symbols by AD of the links' CRBA graph", notes,
        ),
        KernelSpec(
            "inverse_dynamics", ("q", "qd", "qdd"),
            vec("tau", "Generalized forces of the 2N coordinates"),
            lambda m, q, qd, qdd: m.terms.inverse_dynamics(q, qd, qdd, smoothing=m.smoothing),
            "Generalized forces ``blockdiag(M(q), B_m) q̈ + (c, 0) + (g, 0) + (e, −e) + (0, τ_f(θ̇))`` "
            "of the 2N coordinates, ``e = K (q − θ) + D (q̇ − θ̇)``, ``τ_f`` the robot's friction at "
            "the motor velocities; along a motion of the model the link rows are zero and the motor "
            "rows are the motor torques τ.",
            "Newton–Euler of the links, + B_m θ̈, + the transmission torques, + the motor-side friction",
            notes + " A trajectory ``(q, θ)`` whose link rows are not zero is not a motion of the "
            "model: no input acts on the links.",
        ),
        KernelSpec(
            "forward_dynamics", ("q", "qd", "tau"),
            (Output("qdd", ("n",), "rad/s² or m/s²", "Accelerations of the 2N coordinates"),),
            lambda m, q, qd, tau: m.terms.forward_dynamics(q, qd, tau, smoothing=m.smoothing),
            "Accelerations ``q̈ = M(q)⁻¹ (−c − g − e)``, ``θ̈ = B_m⁻¹ (τ + e − τ_f(θ̇))`` of the 2N "
            "coordinates under the N motor torques ``tau`` (``e = K (q − θ) + D (q̇ − θ̇)``, ``τ_f`` "
            "the robot's friction at the motor velocities).",
            "CRBA + unrolled LDLᵀ solve for the links, B_m⁻¹ for the motors",
            notes + " ``tau`` has N = n_u entries: the motor torques after the reduction, acting on θ.",
            input_sizes={"tau": "n_u"},
            nonfinite_cause=SINGULAR_MASS,
        ),
        KernelSpec(
            "kinetic_energy", ("q", "qd"), (Output("T", (), "J", "Kinetic energy"),),
            lambda m, q, qd: m.terms.kinetic_energy(q, qd),
            "Kinetic energy ``T = ½ q̇ᵀ M(q) q̇ + ½ θ̇ᵀ B_m θ̇``.",
            "spatial velocities and inertias of the bodies, + ½ θ̇ᵀ B_m θ̇", notes,
        ),
        KernelSpec(
            "potential_energy", ("q",), (Output("U", (), "J", "Gravitational and elastic potential energy"),),
            lambda m, q: m.terms.potential_energy(q),
            "Potential energy ``U = U_g(q) + ½ (q − θ)ᵀ K (q − θ)`` (U_g zero at the base origin).",
            "body poses, + the spring energy", notes,
        ),
        KernelSpec(
            "link_inverse_dynamics", ("q", "qd", "qdd", "qddd", "qdddd"),
            (
                Output("theta", ("n_u",), "rad (R) or m (P)", "Motor positions after the reduction"),
                Output("thetad", ("n_u",), "rad/s or m/s", "Motor velocities"),
                Output("thetadd", ("n_u",), "rad/s² or m/s²", "Motor accelerations"),
                Output("tau", ("n_u",), _TAU, "Motor torques after the reduction"),
            ),
            lambda m, q, qd, qdd, qddd, qdddd: m.terms.link_inverse_dynamics(
                q, qd, qdd, qddd, qdddd, smoothing=m.smoothing),
            "Inverse dynamics along a smooth link trajectory (the model is flat in q): from the N link "
            "positions and their first four time derivatives, ``θ = q + K⁻¹ τ_r`` with "
            "``τ_r = M(q) q̈ + c(q, q̇) + g(q)``, its derivatives ``θ̇``, ``θ̈`` and the motor torques "
            "``τ = B_m θ̈ + τ_r + τ_f(θ̇)`` (``τ_f`` the robot's friction, motor side).",
            "Newton–Euler of the links for τ_r; τ̇_r and τ̈_r by forward-mode AD (casadi.jtimes) of that "
            "graph along the jet (q̇, q̈, q⃛, q⁗), exact",
            "Every input and output has N = n_u entries (links, respectively motors): ``(q, θ)`` with "
            "``θ = theta`` and ``(q̇, θ̇)`` with ``θ̇ = thetad`` is the state of the 2N model from which "
            "``forward_dynamics`` driven by ``tau`` reproduces the link trajectory. Only for a model "
            "without transmission damping: with D ≠ 0 the motor position solves the ODE "
            "``K (θ − q) + D (θ̇ − q̇) = τ_r`` and is not a function of the jet, and the kernel is "
            "refused (:class:`robodyn.ArgumentError`).",
            input_sizes={"q": "n_u", "qd": "n_u", "qdd": "n_u", "qddd": "n_u", "qdddd": "n_u"},
        ),
    ]


#: the kernels of an elastic-joint robot (:class:`robodyn.ElasticJointRobot`): the names of the
#: rigid kernels they correspond to, for the 2N coordinates ``(q, θ)`` and the N inputs
ELASTIC_REGISTRY: dict[str, KernelSpec] = {spec.name: spec for spec in _elastic_specs()}
__all__ += ["ELASTIC_REGISTRY"]

for _spec in ELASTIC_REGISTRY.values():  # result types importable by name (results pickle)
    if _spec.result_type is not None:
        globals()[_spec.result_type.__name__] = _spec.result_type
del _spec


# ---------------------------------------------------------------------------- extension states
_STATE_NOTE = (
    "The robot has LuGre friction: ``z`` (the last input) holds the bristle deflection of every "
    "joint, rad (R) or m (P), and the friction torque is ``σ0 z + σ1 ż + σ2 q̇`` with "
    "``ż = q̇ − σ0 |q̇| z / g(q̇)``, ``g(q̇) = F_C + (F_S − F_C) e^{−(q̇/v_s)²}``."
)


def _stateful_specs() -> list[KernelSpec]:
    """The kernels of a robot whose extensions have internal states (``n_z > 0``, LuGre friction):
    those of :data:`REGISTRY`, with ``z`` as the last input of every kernel whose value depends on
    the friction, plus ``friction_state_derivative``; the others are the same entries."""
    import dataclasses

    def with_z(spec: KernelSpec, build: Callable[..., Any], summary: str, notes: str) -> KernelSpec:
        new = dataclasses.replace(spec, inputs=spec.inputs + ("z",), build=build, summary=summary,
                                  notes=_STATE_NOTE + " " + notes)
        object.__setattr__(new, "_result_type", spec.result_type)  # one result type per name (pickling)
        return new

    at_z = " Derivatives are at fixed ``z`` (the state is an input): friction enters through " \
           "``∂(σ1 ż + σ2 q̇)/∂q̇ = σ1 (1 − σ0 z ∂(|q̇|/g)/∂q̇) + σ2``; ``∂τ/∂z`` is ``σ0 + σ1 ∂ż/∂z`` " \
           "(by AD of ``dyn.function('inverse_dynamics')``)."
    R = REGISTRY
    changed = {
        "inverse_dynamics": with_z(
            R["inverse_dynamics"], lambda m, q, qd, qdd, z: m.inverse_dynamics(q, qd, qdd, z),
            "Joint torques ``τ = (M + B_m) q̈ + c + g + τ_f(q̇, z)`` (Newton–Euler; motors included when "
            "the robot has them; LuGre friction at the bristle state z).",
            "The rigid part alone is ``rigid_inverse_dynamics``, the friction alone ``friction_torque``."),
        "friction_torque": with_z(
            R["friction_torque"], lambda m, qd, z: m.friction_torque(qd, z),
            "LuGre friction torques ``τ_f(q̇, z) = σ0 z + σ1 ż + σ2 q̇``.",
            "``inverse_dynamics = rigid_inverse_dynamics + B_m q̈ + friction_torque``."),
        "forward_dynamics": with_z(
            R["forward_dynamics"], lambda m, q, qd, tau, z: m.forward_dynamics(q, qd, tau, z),
            "Joint accelerations ``q̈ = (M + B_m)⁻¹ (τ − τ_f(q̇, z) − c − g)`` (CRBA + LDLᵀ), LuGre "
            "friction at the bristle state z.",
            "With ``friction_state_derivative`` it gives the state equations of ``(q, q̇, z)`` "
            "(``robot.state_layout``)."),
        "motor_inverse_dynamics": with_z(
            R["motor_inverse_dynamics"],
            lambda m, q, qd, qdd, z: m.motor_side(m.inverse_dynamics(q, qd, qdd, z), matrix=False),
            "Motor torques before the gears ``τ_m = Γ⁻ᵀ τ`` for the link motion (q, q̇, q̈), LuGre "
            "friction at the bristle state z and rotor inertia included (``τ = Γᵀ τ_m``).",
            "Without motors Γ = I: the link-side torques."),
        "inverse_dynamics_derivatives": with_z(
            R["inverse_dynamics_derivatives"],
            lambda m, q, qd, qdd, z: inverse_dynamics_derivatives(m.with_state(z), q, qd, qdd),
            "Derivatives of the inverse dynamics ``(∂τ/∂q, ∂τ/∂q̇, M + B_m)`` at fixed bristle state z "
            "(as Pinocchio's ``computeRNEADerivatives``).", at_z),
        "forward_dynamics_derivatives": with_z(
            R["forward_dynamics_derivatives"],
            lambda m, q, qd, tau, z: forward_dynamics_derivatives(m.with_state(z), q, qd, tau),
            "Derivatives of the forward dynamics ``(∂q̈/∂q, ∂q̈/∂q̇, (M + B_m)⁻¹)`` at fixed bristle "
            "state z (as Pinocchio's ``computeABADerivatives``).", at_z),
    }
    state = KernelSpec(
        "friction_state_derivative", ("qd", "z"),
        (Output("zd", ("n_z",), "rad/s (R) or m/s (P)", "Rates of the bristle deflections"),),
        lambda m, qd, z: m.friction_state_derivative(qd, z),
        "LuGre bristle dynamics ``ż = q̇ − σ0 |q̇| z / g(q̇)``, ``g(q̇) = F_C + (F_S − F_C) "
        "e^{−(q̇/v_s)²}``, per joint.",
        "the LuGre state equation of every joint",
        "Its steady state at constant q̇ is ``z = sgn(q̇) g(q̇)/σ0`` (``rd.lugre_steady_state``). "
        "Stiff for large σ0 (rate ``σ0 |q̇|/g``): integrate with an implicit method. ``|q̇|`` is kept "
        "exact (Lipschitz; ``smoothing=`` does not change it).",
    )
    specs: list[KernelSpec] = []
    for name, spec in R.items():
        specs.append(changed.get(name, spec))
        if name == "friction_torque":
            specs.append(state)
    return specs


#: the kernels of a robot with extension states (LuGre friction): ``z`` is the last input of
#: ``inverse_dynamics``, ``friction_torque``, ``forward_dynamics``, ``motor_inverse_dynamics`` and
#: the two derivative kernels; ``friction_state_derivative(qd, z)`` is added; the rest as in REGISTRY
STATEFUL_REGISTRY: dict[str, KernelSpec] = {spec.name: spec for spec in _stateful_specs()}
__all__ += ["STATEFUL_REGISTRY"]


# ---------------------------------------------------------------------------- elastic joints: state space
def _elastic_state_specs() -> list[KernelSpec]:
    """The state-equation and derivative kernels of an elastic-joint robot (2N coordinates)."""
    from robodyn.graphs import state

    gen = "N·m or N (per coordinate kind)"
    notes = "Coordinates ``(q, θ)``, links then motors; ``tau`` are the N motor torques."
    return [*_state_specs(), KernelSpec(
        "inverse_dynamics_derivatives", ("q", "qd", "qdd"),
        (Output("dtau_dq", ("n", "n"), f"{gen} per rad or m", "∂τ/∂(q, θ)"),
         Output("dtau_dqd", ("n", "n"), f"{gen} per rad/s or m/s", "∂τ/∂(q̇, θ̇) (transmission damping)"),
         Output("M", ("n", "n"), "kg·m², kg·m or kg", "∂τ/∂q̈ = blockdiag(M(q), B_m)")),
        state.elastic_inverse_dynamics_derivatives,
        "Derivatives ``(∂τ/∂q, ∂τ/∂q̇, blockdiag(M, B_m))`` of the 2N generalized forces "
        "``inverse_dynamics``.",
        "analytic recursive derivatives of the links' Newton–Euler algorithm, CasADi AD of the transmission "
        "and friction torques", notes,
    ), KernelSpec(
        "forward_dynamics_derivatives", ("q", "qd", "tau"),
        (Output("dqdd_dq", ("n", "n"), "1/s²", "∂q̈/∂(q, θ)"),
         Output("dqdd_dqd", ("n", "n"), "1/s", "∂q̈/∂(q̇, θ̇)"),
         Output("dqdd_dtau", ("n", "n_u"), "1/(kg·m²), ...", "∂q̈/∂τ = (0; B_m⁻¹)")),
        state.elastic_forward_dynamics_derivatives,
        "Derivatives ``(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)`` of the 2N accelerations ``forward_dynamics`` under "
        "the N motor torques.",
        "implicit function theorem on the link rows (analytic link derivatives at q̈, one LDLᵀ), CasADi AD "
        "of the motor rows", notes,
        input_sizes={"tau": "n_u"}, nonfinite_cause=SINGULAR_MASS,
    )]


ELASTIC_REGISTRY.update({spec.name: spec for spec in _elastic_state_specs()})
