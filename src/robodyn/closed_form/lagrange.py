"""The symbolic dynamic model ``M(q) q̈ + c(q, q̇) + g(q) = u`` by Euler–Lagrange, in SymPy.

:func:`symbolic` turns a :class:`robodyn.Robot` or a :class:`robodyn.LagrangianSystem` into a
:class:`SymbolicModel`.

Notes
-----
Kinetic energy of body *i* with CoM velocity ``v_ci = J_vi(q) q̇`` and angular velocity
``ω_i = J_ωi(q) q̇``: ``T_i = ½ m_i v_ciᵀ v_ci + ½ ω_iᵀ I_i ω_i`` (``I_i`` about the CoM, in the
axes ω is expressed in), so ``T = ½ q̇ᵀ M(q) q̇`` with the Hessian of T in q̇

.. math:: M(q) = \\sum_i m_i J_{vi}^T J_{vi} + J_{ωi}^T R_i I_i R_i^T J_{ωi}.

Christoffel symbols of the first kind ``c_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)``
give ``c_i = Σ_jk c_ijk q̇_j q̇_k`` and the factorization ``S_ij = Σ_k c_ijk q̇_k`` (c = S q̇,
Ṁ − 2S skew-symmetric). ``U = −Σ m_i γᵀ p_ci`` (γ the gravity acceleration) and
``g = (∂U/∂q)ᵀ``.

Every entry is brought to the canonical trigonometric form of :mod:`robodyn.closed_form.trig`
(sums of angles, coefficients collected by the masses) when ``simplify`` is on; for large
robots (PUMA) the raw expressions are kept and :meth:`SymbolicModel.cse` gives a compact
common-subexpression form.
"""

from __future__ import annotations

import functools
import logging
import re
import time
from typing import Any, Mapping, NamedTuple

import sympy as sp

from robodyn.closed_form import trig
from robodyn.closed_form._errors import ClosedFormArgumentError, ModelTypeError, check_flag, check_terms
from robodyn.closed_form.kinematics import SymChain, chain_from_robot, check_params, exact, find_parameter

__all__ = ["SymbolicModel", "symbolic", "derive", "as_symbolic", "CSEForm"]

log = logging.getLogger(__name__)

#: robots with at most this many joints are simplified by default (``simplify="auto"``)
AUTO_SIMPLIFY_MAX_DOF = 4


class SymbolicModel:
    """The closed-form dynamic model ``M(q) q̈ + c(q, q̇) + g(q) = u`` in SymPy.

    Build it with :func:`robodyn.closed_form`. All attributes are SymPy objects; the derived
    ones (``christoffel``, ``c``, ``S``, ``T``) are computed on first access and cached.

    Attributes
    ----------
    name : str
    q, qd, qdd : sympy.Matrix (n, 1)
        Joint variables ``q1..qn``, velocities ``qd1..qdn``, accelerations ``qdd1..qddn``.
    M : sympy.Matrix (n, n)
        Inertia matrix M(q).
    c : sympy.Matrix (n, 1)
        Centrifugal and Coriolis terms c(q, q̇).
    g : sympy.Matrix (n, 1)
        Gravity terms g(q) = (∂U/∂q)ᵀ.
    S : sympy.Matrix (n, n)
        Christoffel factorization, c = S q̇.
    christoffel : sympy.Array (n, n, n)
        ``christoffel[i, j, k] = c_ijk`` (first kind).
    T, U : sympy.Expr
        Kinetic and potential energy.
    params : tuple of sympy.Symbol
        The dynamic parameters that appear in the model (empty for ``params="numeric"``).
    values : dict
        Each parameter symbol → its number (the robot's, or the system's ``values``).
    masses : tuple of sympy.Symbol
        The mass symbols (used to collect terms).
    simplified : bool
        Whether entries are in canonical (simplified) form.
    input_matrix : sympy.ImmutableMatrix (n, n_u)
        How the inputs act on the coordinates: ``M q̈ + c + g = input_matrix · u``. The identity
        for a robot or Lagrangian system (``u = τ``); ``[0; I_N]`` for the 2N model of an
        elastic-joint robot (the motor torques act on θ only). The terms ``M``, ``c``, ``g`` and
        :attr:`tau` are the generalized forces of the n coordinates either way.
    """

    def __init__(
        self,
        *,
        name: str,
        q: tuple[sp.Symbol, ...],
        qd: tuple[sp.Symbol, ...],
        M: sp.Matrix,
        U: sp.Expr,
        values: Mapping[sp.Symbol, float],
        masses: tuple[sp.Symbol, ...] = (),
        latex_names: Mapping[sp.Symbol, str] | None = None,
        nonzero: frozenset = frozenset(),
        simplified: bool = True,
        chain: SymChain | None = None,
        source: Any = None,
        qdd: tuple[sp.Symbol, ...] | None = None,
        input_matrix: sp.Matrix | None = None,
    ) -> None:
        n = len(q)
        self.name = name
        self.n = n
        self.q = sp.Matrix(q)
        self.qd = sp.Matrix(qd)
        if qdd is not None:
            self.qdd = sp.Matrix(qdd)
        else:
            self.qdd = sp.Matrix(sp.symbols(f"qdd1:{n + 1}", real=True)) if all(
                str(s).startswith("q") for s in q) else sp.Matrix([sp.Symbol(f"{s}_dd", real=True) for s in q])
        self.input_matrix = sp.ImmutableMatrix(sp.eye(n) if input_matrix is None else input_matrix)
        self.simplified = bool(simplified)
        self.masses = tuple(masses)
        self.chain = chain
        self.source = source
        self.M = sp.ImmutableMatrix(M)
        self.U = U
        syms = set(self.M.free_symbols) | set(sp.sympify(U).free_symbols)
        self.params = tuple(sorted((s for s in syms if s not in set(q) | set(qd)), key=_param_order))
        self.values = {s: values[s] for s in self.params if s in values}
        self.latex_names = dict(latex_names or {})
        self.nonzero = frozenset(nonzero)

    # ------------------------------------------------------------------ helpers
    @property
    def coordinates(self) -> tuple[sp.Symbol, ...]:
        return tuple(self.q)

    @property
    def velocities(self) -> tuple[sp.Symbol, ...]:
        return tuple(self.qd)

    def simp(self, expr: sp.Expr) -> sp.Expr:
        """Canonical trigonometric form of ``expr`` (identity when the model is not simplified)."""
        if not self.simplified:
            return expr
        return trig.canonical(expr, self.coordinates, self.masses)

    def is_zero(self, expr: sp.Expr) -> bool:
        """Exact test ``expr ≡ 0`` (canonical trigonometric form)."""
        return trig.is_zero(expr, self.coordinates)

    # ------------------------------------------------------------------ derived terms
    @functools.cached_property
    def g(self) -> sp.ImmutableMatrix:
        """Gravity terms g(q) = (∂U/∂q)ᵀ, (n, 1)."""
        return sp.ImmutableMatrix([self.simp(sp.diff(self.U, qi)) for qi in self.q])

    @functools.cached_property
    def _dM(self) -> list[sp.Matrix]:
        """∂M/∂q_k for each k."""
        return [self.M.diff(qk) for qk in self.q]

    @functools.cached_property
    def christoffel(self) -> sp.ImmutableDenseNDimArray:
        """Christoffel symbols of the first kind, ``christoffel[i, j, k] = c_ijk``, (n, n, n)."""
        t0 = time.perf_counter()
        n, dM = self.n, self._dM
        C = [[[sp.S.Zero] * n for _ in range(n)] for _ in range(n)]
        for i in range(n):
            for j in range(n):
                for k in range(j, n):
                    e = sp.Rational(1, 2) * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k])
                    e = self.simp(e)
                    C[i][j][k] = C[i][k][j] = e
            log.info("%s: Christoffel symbols, row %d/%d (%.2f s)", self.name, i + 1, n,
                     time.perf_counter() - t0)
        return sp.ImmutableDenseNDimArray(C, (n, n, n))

    @functools.cached_property
    def c(self) -> sp.ImmutableMatrix:
        """Centrifugal and Coriolis terms ``c_i = Σ_jk c_ijk q̇_j q̇_k``, (n, 1)."""
        C, qd, n = self.christoffel, self.qd, self.n
        out = []
        for i in range(n):
            e = sp.Add(*[C[i, j, k] * qd[j] * qd[k] for j in range(n) for k in range(n)])
            out.append(self.simp(e))
        return sp.ImmutableMatrix(out)

    @functools.cached_property
    def S(self) -> sp.ImmutableMatrix:
        """Christoffel factorization ``S_ij = Σ_k c_ijk q̇_k`` (c = S q̇, Ṁ − 2S skew), (n, n)."""
        C, qd, n = self.christoffel, self.qd, self.n
        return sp.ImmutableMatrix(
            n, n, lambda i, j: self.simp(sp.Add(*[C[i, j, k] * qd[k] for k in range(n)]))
        )

    @functools.cached_property
    def T(self) -> sp.Expr:
        """Kinetic energy ½ q̇ᵀ M(q) q̇."""
        return self.simp((self.qd.T * self.M * self.qd)[0, 0] / 2)

    @functools.cached_property
    def Mdot(self) -> sp.ImmutableMatrix:
        """Ṁ(q, q̇) = Σ_k ∂M/∂q_k q̇_k."""
        n, dM = self.n, self._dM
        return sp.ImmutableMatrix(n, n, lambda i, j: self.simp(sp.Add(*[dM[k][i, j] * self.qd[k] for k in range(n)])))

    @functools.cached_property
    def tau(self) -> sp.ImmutableMatrix:
        """τ = M q̈ + c + g (the inverse dynamics), (n, 1)."""
        return sp.ImmutableMatrix(self.M * self.qdd + self.c + self.g)

    # ------------------------------------------------------------------ operations
    def substitute(self, values: Mapping[Any, Any], *, simplify: bool | None = None) -> "SymbolicModel":
        """A new model with some parameters replaced (symbols or numbers), re-simplified.

        Parameters
        ----------
        values : mapping
            Parameter (symbol or name) → number or SymPy expression.
        simplify : bool, optional
            Canonical form of the result (default: as this model).

        Raises
        ------
        ClosedFormArgumentError
            A key that is not a parameter of this model (it would be ignored), a value that is
            not a number or expression, or a ``simplify`` that is not a bool.
        """
        if not isinstance(values, Mapping):
            raise ClosedFormArgumentError(f"substitute: values must be a mapping parameter -> value, got {type(values).__name__}")
        subs = {}
        for k, v in values.items():
            try:
                subs[find_parameter(k, self.params, "substitute")] = sp.sympify(v)
            except (sp.SympifyError, TypeError):
                raise ClosedFormArgumentError(f"substitute: value of {k} must be a number or a SymPy expression, got {v!r}") from None
        simplify = self.simplified if simplify is None else check_flag(simplify, "simplify", "substitute")
        M = self.M.xreplace(subs)
        U = sp.sympify(self.U).xreplace(subs)
        if simplify:
            M = M.applyfunc(lambda e: trig.canonical(e, self.coordinates, self.masses))
            U = trig.canonical(U, self.coordinates, self.masses)
        vals = {k: v for k, v in self.values.items() if k not in subs}
        masses = tuple(m for m in self.masses if m not in subs)
        return SymbolicModel(
            name=self.name, q=self.coordinates, qd=self.velocities, M=M, U=U, values=vals,
            masses=masses, latex_names=self.latex_names, nonzero=self.nonzero, simplified=simplify,
            chain=None, source=self.source, qdd=tuple(self.qdd), input_matrix=self.input_matrix,
        )

    def numeric_values(self, values: Mapping[Any, float] | None = None) -> dict[sp.Symbol, float]:
        """The parameter values (defaults from :attr:`values`, overridden by ``values``).

        Raises
        ------
        ClosedFormArgumentError
            A key that is not a parameter of this model, or a value that is not a real number.
        """
        out = dict(self.values)
        for k, v in (values or {}).items():
            key = find_parameter(k, self.params, "values")
            try:
                out[key] = float(v)
            except (TypeError, ValueError):
                raise ClosedFormArgumentError(f"values: value of {key} must be a real number, got {v!r}") from None
        return out

    def numeric_kernels(self) -> Any:
        """The terms ``rd.dynamics`` builds this model's kernels from: a
        :class:`robodyn.closed_form.numeric.ClosedFormTerms` at :attr:`values` (with
        ``fingerprint``; see :func:`robodyn.closed_form.numeric.numeric_kernels`).

        Raises
        ------
        RobodynError
            If a parameter has no value.
        """
        from robodyn.closed_form.numeric import numeric_kernels

        return numeric_kernels(self)

    def numeric(self, values: Mapping[Any, float] | None = None) -> Any:
        """Numeric CasADi functions of this model (see :func:`robodyn.closed_form.numeric.numeric_model`)."""
        from robodyn.closed_form.numeric import numeric_model

        return numeric_model(self, values)

    def structure(self) -> Any:
        """Per-entry dependency report of M, c, g (see :mod:`robodyn.closed_form.structure`)."""
        from robodyn.closed_form.structure import structure

        return structure(self)

    def check_properties(self, **kwargs: Any) -> Any:
        """Check the properties of the model (see :mod:`robodyn.closed_form.properties`)."""
        from robodyn.closed_form.properties import check_properties

        return check_properties(self, **kwargs)

    def regressor(self) -> Any:
        """Linear parametrization τ = Y π in the dynamic coefficients (:mod:`robodyn.closed_form.regressor`)."""
        from robodyn.closed_form.regressor import regressor

        return regressor(self)

    def cse(self, *, terms: tuple[str, ...] = ("M", "c", "g")) -> "CSEForm":
        """Common-subexpression form of the chosen terms.

        Parameters
        ----------
        terms : tuple of {"M", "c", "g", "S"}

        Returns
        -------
        CSEForm
            ``(replacements, [M, c, g])`` (a NamedTuple: unpacks as before).

        Raises
        ------
        ClosedFormArgumentError
            An unknown term.
        """
        terms = check_terms(terms, CSE_TERMS, "cse")
        t0 = time.perf_counter()
        mats = [getattr(self, t) for t in terms]
        repl, red = sp.cse([sp.Matrix(m) for m in mats], optimizations=None, order="none")
        log.info("%s: CSE of %s: %d subexpressions (%.2f s)", self.name, "/".join(terms), len(repl),
                 time.perf_counter() - t0)
        return CSEForm(repl, red)

    # ------------------------------------------------------------------ output
    def compact(self, expr: sp.Expr, *, latex: bool = False) -> trig.Compact:
        """``expr`` with abbreviations ``c12 = cos(q1 + q2)`` ... and their legend, a
        :class:`robodyn.closed_form.trig.Compact` ``(expr, legend)``."""
        idx = [str(s)[1:] if str(s).startswith("q") else str(s) for s in self.q]
        return trig.compact(expr, self.coordinates, self.masses, indices=idx, latex=latex)

    def text(self, *, terms: tuple[str, ...] = ("M", "c", "g"), numeric: bool = False) -> str:
        """Plain-text listing of the chosen terms, with abbreviations (``c12``, ``s2``, ...).

        ``terms`` from ``M, c, g, S, christoffel, T, U``; ``numeric`` folds the values in.
        :class:`ClosedFormArgumentError` for an unknown term or a non-bool ``numeric``."""
        from robodyn.closed_form.printing import model_text

        return model_text(self, terms=terms, numeric=numeric)

    def latex(self, *, terms: tuple[str, ...] = ("M", "c", "g"), numeric: bool = False) -> str:
        """LaTeX of the chosen terms (``align*``-ready lines), with ``c_{12}`` abbreviations.

        Arguments and errors as for :meth:`text`."""
        from robodyn.closed_form.printing import model_latex

        return model_latex(self, terms=terms, numeric=numeric)

    def _repr_latex_(self) -> str | None:
        """The model in a notebook: one ``aligned`` block, a line per term (up to 4 joints; larger
        models show their text form, which :meth:`text` prints in full)."""
        if self.n > 4:
            return None
        lines = [ln.strip().rstrip("\\").strip() for ln in self.latex().split("\n") if ln.strip()]
        rows = [ln.replace(" = ", " &= ", 1) if " = " in ln and not ln.startswith("\\text") else "& " + ln
                for ln in lines]
        return "$$\\begin{aligned}" + " \\\\ ".join(rows) + "\\end{aligned}$$"

    def __str__(self) -> str:
        return self.text()

    def __repr__(self) -> str:
        return f"SymbolicModel(name={self.name!r}, n={self.n}, params={len(self.params)}, simplified={self.simplified})"


_KIND_ORDER = {"m": 0, "l": 1, "d": 2, "c": 3, "I": 4, "B": 5, "g": 6}


def _param_order(s: sp.Symbol) -> tuple:
    name = str(s)
    num = re.findall(r"\d+", name)
    return (_KIND_ORDER.get(name[0], 7), int(num[0]) if num else 0, name)


#: terms that :meth:`SymbolicModel.cse` can take
CSE_TERMS = ("M", "c", "g", "S")


class CSEForm(NamedTuple):
    """Common-subexpression form of some terms: ``replacements`` (symbol, expression) pairs and
    the reduced matrices, in the order of the terms asked for."""

    replacements: list
    exprs: list


# ---------------------------------------------------------------------- derivation
def derive(chain: SymChain, *, simplify: bool = True, source: Any = None) -> SymbolicModel:
    """Euler–Lagrange derivation of M and U from symbolic bodies (see the module docstring)."""
    t0 = time.perf_counter()
    q = chain.q
    n = len(q)
    masses = tuple(chain.masses)
    simp = (lambda e: trig.canonical(e, q, masses)) if simplify else (lambda e: e)
    M = sp.zeros(n, n)
    U = sp.S.Zero
    for bi, b in enumerate(chain.bodies):
        Jv = b.com.jacobian(sp.Matrix(q))
        M += b.mass * (Jv.T * Jv)
        if any(e != 0 for e in b.omega_J) and any(e != 0 for e in b.inertia):
            Jw = b.R.T * b.omega_J if b.R is not None else b.omega_J
            M += Jw.T * b.inertia * Jw
        U -= b.mass * (chain.gravity.T * b.com)[0, 0]
        log.info("%s: body %d/%d kinetic and potential energy (%.2f s)", chain.name, bi + 1,
                 len(chain.bodies), time.perf_counter() - t0)
    if chain.extra_M is not None:
        M += chain.extra_M
    U += chain.extra_U
    if simplify:
        Ms = sp.zeros(n, n)
        for i in range(n):
            for j in range(i, n):
                Ms[i, j] = Ms[j, i] = simp(M[i, j])
        M = Ms
        U = simp(U)
        log.info("%s: M and U simplified (%.2f s)", chain.name, time.perf_counter() - t0)
    else:
        for i in range(n):
            for j in range(i + 1, n):
                M[j, i] = M[i, j]
    return SymbolicModel(
        name=chain.name, q=q, qd=chain.qd, M=M, U=U, values=chain.params, masses=masses,
        latex_names=chain.latex_names, nonzero=frozenset(chain.nonzero), simplified=simplify,
        chain=chain, source=source,
    )


def symbolic(
    robot_or_system: Any,
    *,
    params: str = "symbolic",
    simplify: bool | str = "auto",
) -> SymbolicModel:
    """The symbolic dynamic model of a robot or Lagrangian system, by Euler–Lagrange.

    Parameters
    ----------
    robot_or_system : Robot or LagrangianSystem or ElasticJointRobot or SymbolicModel
        A serial :class:`robodyn.Robot`, or a :class:`robodyn.LagrangianSystem` (closed chains in
        minimal coordinates, e.g. ``robodyn.models.parallelogram()``), or an
        :class:`robodyn.ElasticJointRobot` (the model of its 2N coordinates ``(q, θ)``, see
        :func:`robodyn.closed_form.elastic.elastic_symbolic`; stiffness ``K1..`` and reflected
        rotor inertia ``Bm1..`` as symbols, and the input map :attr:`SymbolicModel.input_matrix`
        ``[0; I]``).
    params : {"symbolic", "numeric"}
        ``"symbolic"``: dynamic parameters as symbols (``m1``, ``l1``, ``lc1``, ``I1``, ``g0``,
        ...; see :mod:`robodyn.closed_form.kinematics` for the naming), their numbers in
        ``values``; ``"numeric"``: the numbers folded in, as exact rationals.
    simplify : bool or "auto"
        Bring every entry to the canonical trigonometric form (``"auto"``: for robots with at
        most 4 joints). Without it the raw expressions are kept (use :meth:`SymbolicModel.cse`).
        A SymbolicModel given with ``True``/``False`` is brought to that form.

    Returns
    -------
    SymbolicModel

    Raises
    ------
    ModelTypeError
        ``robot_or_system`` is not a Robot, LagrangianSystem, ElasticJointRobot or SymbolicModel
        (an :class:`robodyn.ArgumentError`, also a ``TypeError``).
    ClosedFormArgumentError
        ``params`` or ``simplify`` has a value that is not allowed, ``params="numeric"``
        for a SymbolicModel with parameters that have no value, or an elastic-joint robot with
        transmission damping (not part of a Lagrangian; refused rather than dropped).
    DescriptionError
        A LagrangianSystem whose body kinematics cannot be derived (e.g. an angular velocity
        not linear in q̇), or ``params="numeric"`` with parameters that have no value.

    Examples
    --------
    >>> from robodyn.closed_form import symbolic
    >>> from robodyn.models import planar_2r
    >>> sym = symbolic(planar_2r())
    >>> sym.M[1, 1]
    I2 + lc2**2*m2
    """
    from robodyn.closed_form.system import LagrangianSystem

    check_params(params, "symbolic")
    if not (isinstance(simplify, bool) or simplify == "auto"):
        raise ClosedFormArgumentError(f"symbolic: simplify must be True, False or 'auto', got {simplify!r}")
    if isinstance(robot_or_system, SymbolicModel):
        sym = robot_or_system
        missing = [str(p) for p in sym.params if p not in sym.values]
        if params == "numeric" and missing:
            raise ClosedFormArgumentError(f"symbolic: params='numeric' needs a value for every parameter of "
                                          f"{sym.name!r}; none for {', '.join(missing)}")
        if params == "numeric" and sym.values:
            sym = sym.substitute({k: exact(v) for k, v in sym.values.items()},
                                 simplify=None if simplify == "auto" else simplify)
        elif simplify != "auto" and simplify != sym.simplified:
            sym = sym.substitute({}, simplify=simplify)
        return sym
    from robodyn.model.elastic import ElasticJointRobot

    if isinstance(robot_or_system, ElasticJointRobot):
        from robodyn.closed_form.elastic import elastic_symbolic

        return elastic_symbolic(robot_or_system, params=params, simplify=simplify)
    if isinstance(robot_or_system, LagrangianSystem):
        chain = robot_or_system.chain(params=params)
    else:
        from robodyn.model.robot import Robot

        if not isinstance(robot_or_system, Robot):
            raise ModelTypeError(
                f"symbolic: expected a Robot, LagrangianSystem or SymbolicModel, got {type(robot_or_system).__name__}"
            )
        chain = chain_from_robot(robot_or_system, params=params)
    if simplify == "auto":
        simplify = len(chain.q) <= AUTO_SIMPLIFY_MAX_DOF
    log.info("%s: deriving the symbolic model (n=%d, params=%s, simplify=%s)", chain.name,
             len(chain.q), params, simplify)
    return derive(chain, simplify=bool(simplify), source=robot_or_system)


def as_symbolic(model: Any, who: str) -> SymbolicModel:
    """``model`` itself if it is a :class:`SymbolicModel`, else ``symbolic(model)`` for a
    Robot or LagrangianSystem.

    Raises
    ------
    ModelTypeError
        For anything else (``who`` names the caller in the message).
    """
    if isinstance(model, SymbolicModel):
        return model
    from robodyn.closed_form.system import LagrangianSystem
    from robodyn.model.robot import Robot

    from robodyn.model.elastic import ElasticJointRobot

    if isinstance(model, (Robot, LagrangianSystem, ElasticJointRobot)):
        return symbolic(model)
    raise ModelTypeError(f"{who}: expected a SymbolicModel, Robot or LagrangianSystem, got {type(model).__name__}")
