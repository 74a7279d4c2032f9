"""User-defined Lagrangian systems: generalized coordinates plus body kinematics in them.

This is how closed chains in minimal coordinates (the parallelogram arm, five-bar linkages)
enter robodyn: the user writes, for each body, its CoM position and its orientation (planar
angle, spatial rotation matrix, or angular velocity) as SymPy expressions in the coordinates;
:func:`robodyn.closed_form` then applies Euler–Lagrange exactly as for a serial robot.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import sympy as sp

from robodyn.errors import DescriptionError
from robodyn.closed_form import trig
from robodyn.closed_form.kinematics import SymBody, SymChain, check_params, exact, find_parameter

__all__ = ["SystemBody", "LagrangianSystem", "auto_latex"]


def auto_latex(s: sp.Symbol) -> str:
    """LaTeX name of a parameter symbol: ``lc1 → l_{c1}``, ``m1 → m_{1}``, ``I1zz → I_{1,zz}``."""
    name = str(s)
    m = re.fullmatch(r"(lc|Ic|[A-Za-z]+?)(\d+)([a-z]*)", name)
    if not m:
        return sp.latex(s)
    base, num, rest = m.groups()
    if base in ("lc", "Ic"):
        return f"{base[0]}_{{c{num}{',' + rest if rest else ''}}}"
    return f"{base}_{{{num}{',' + rest if rest else ''}}}"


@dataclass(frozen=True)
class SystemBody:
    """One rigid body of a :class:`LagrangianSystem`.

    Parameters
    ----------
    mass : sympy.Expr or float
        Mass, kg.
    com : sequence of 2 or 3 sympy.Expr
        Centre of mass in the world frame as a function of the coordinates q (2 entries: a
        planar system in the x-y plane).
    angle : sympy.Expr, optional
        Planar bodies: orientation angle θ(q) in the plane, so ω = dθ/dt.
    omega : sympy.Expr or sequence of 3, optional
        Angular velocity in terms of q and q̇ (scalar for planar, world-frame 3-vector for
        spatial bodies); must be linear in q̇.
    rotation : 3x3 sympy.Matrix, optional
        Spatial bodies: rotation of the body axes in the world frame, R(q); ω follows from
        [ω]× = Ṙ Rᵀ and ``inertia`` is then in body axes.
    inertia : sympy.Expr or 3x3
        Inertia about the CoM: the scalar moment about the plane normal for planar bodies; a
        3x3 tensor in world axes (body axes when ``rotation`` is given) for spatial ones.
    name : str
    """

    mass: Any
    com: Any
    angle: Any = None
    omega: Any = None
    rotation: Any = None
    inertia: Any = 0
    name: str = ""


_FIELDS = ("mass", "com", "angle", "omega", "rotation", "inertia", "name")
_DEFAULTS = {"angle": None, "omega": None, "rotation": None, "inertia": 0, "name": ""}


class LagrangianSystem:
    """A mechanical system given by generalized coordinates and the kinematics of its bodies.

    Parameters
    ----------
    q : sequence of sympy.Symbol or str
        Generalized coordinates (minimal coordinates of a closed chain, for example). A name
        becomes a real symbol; any symbol of that name in the body expressions (whatever its
        assumptions, e.g. ``Symbol("q1")``) is taken to be that coordinate. Names must be
        distinct.
    bodies : sequence of SystemBody or dict
        The bodies (a dict takes the :class:`SystemBody` field names).
    gravity : sequence of 2 or 3, optional
        Gravity acceleration in the world frame (numbers or SymPy, e.g. ``(0, -g0)``); none by
        default.
    name : str
    values : mapping, optional
        Numbers of the parameters (keys: symbols or their names), for numeric evaluation
        (``params="numeric"``, CasADi functions, ``rd.dynamics``, bounds).

    Raises
    ------
    DescriptionError
        Naming the system, body and field: a malformed field (CoM not a 2- or 3-vector, planar
        ``omega`` not a scalar, gravity not 2 or 3 entries, a planar body with a 3x3 inertia, a
        spatial one with a nonzero scalar inertia, an unknown body field), a CoM, angle or
        rotation depending on q̇, a mass depending on q (or a nonpositive numeric mass), a
        rotation that is not orthonormal, duplicate coordinates, an unknown parameter name in
        ``values``.
    qd : sequence of sympy.Symbol or str, optional
        Velocity symbols used in ``omega`` expressions; by default ``qd1..qdn`` when the
        coordinates are ``q1..qn``, else ``<name>_d`` (real symbols, matched by name like q).
    potential : sympy.Expr, optional
        Additional potential energy U(q) (springs, ...), J.
    nonzero : sequence of sympy.Symbol, optional
        Parameters known to be nonzero (lengths, ...; masses and gravity symbols are), used to
        simplify structural conditions.
    latex_names : mapping, optional
        LaTeX names of symbols (automatic ``l_{c1}``, ``m_{1}`` otherwise).

    Examples
    --------
    >>> import sympy as sp
    >>> from robodyn.closed_form import LagrangianSystem, symbolic
    >>> q1 = sp.Symbol("q1", real=True)
    >>> m, l, g0 = sp.symbols("m l g0", positive=True)
    >>> pend = LagrangianSystem([q1], [dict(mass=m, com=(l * sp.cos(q1), l * sp.sin(q1)),
    ...                         angle=q1)], gravity=(0, -g0))
    >>> symbolic(pend).g[0]
    g0*l*m*cos(q1)
    """

    def __init__(
        self,
        q: Sequence[sp.Symbol | str],
        bodies: Sequence[SystemBody | Mapping[str, Any]],
        *,
        gravity: Sequence[Any] | None = None,
        name: str = "system",
        values: Mapping[Any, float] | None = None,
        qd: Sequence[sp.Symbol | str] | None = None,
        potential: Any = None,
        nonzero: Sequence[sp.Symbol] = (),
        latex_names: Mapping[sp.Symbol, str] | None = None,
    ) -> None:
        self.name = name
        where = f"system {name!r}"
        self.q = self._coordinates(q, "q")
        if qd is None:
            if all(re.fullmatch(r"q\d+", str(s)) for s in self.q):
                qd = ["qd" + str(s)[1:] for s in self.q]
            else:
                qd = [f"{s}_d" for s in self.q]
        self.qd = self._coordinates(qd, "qd")
        if len(self.qd) != len(self.q):
            raise DescriptionError(f"{where}: qd must have {len(self.q)} symbols, got {len(self.qd)}")
        clash = {str(s) for s in self.q} & {str(s) for s in self.qd}
        if clash:
            raise DescriptionError(f"{where}: {', '.join(sorted(clash))} is both a coordinate and a velocity")
        # every symbol named like a coordinate or velocity is that coordinate (strings, other
        # assumptions: Symbol("q1") and Symbol("q1", real=True) are the same variable here)
        self._rename = {s.name: s for s in self.q + self.qd}
        self.potential = sp.S.Zero if potential is None else self._expr(potential, f"{where} field 'potential'")
        if self.potential.free_symbols & set(self.qd):
            raise DescriptionError(f"{where} field 'potential': U(q) must not depend on the velocities")
        self.bodies = tuple(self._body(k, b) for k, b in enumerate(bodies))
        if not self.bodies:
            raise DescriptionError(f"{where}: no bodies")
        self.gravity = None
        if gravity is not None:
            gv = self._vector(gravity, f"{where} field 'gravity'", (2, 3))
            if any(e.free_symbols & (set(self.q) | set(self.qd)) for e in gv):
                raise DescriptionError(f"{where} field 'gravity': must not depend on q or qd")
            self.gravity = gv
        self.nonzero = {self._expr(s, f"{where} field 'nonzero'") for s in nonzero}
        self.latex_names = dict(latex_names or {})
        self.values: dict[sp.Symbol, float] = {}
        for k, v in (values or {}).items():
            sk = self._sym(k)
            try:
                self.values[sk] = float(v)
            except (TypeError, ValueError):
                raise DescriptionError(f"{where}: value of parameter {str(sk)!r} must be a number, got {v!r}") from None
        self._symbolic_cache: Any = None

    # ------------------------------------------------------------------ validation
    def _coordinates(self, seq: Any, field_name: str) -> tuple[sp.Symbol, ...]:
        where = f"system {self.name!r} field {field_name!r}"
        if isinstance(seq, (str, sp.Basic)) or not isinstance(seq, Sequence):
            seq = [seq] if isinstance(seq, (str, sp.Symbol)) else seq
        try:
            items = list(seq)
        except TypeError:
            raise DescriptionError(f"{where}: expected a sequence of SymPy symbols or names, got {seq!r}") from None
        out = []
        for s in items:
            if isinstance(s, str):
                if not s.isidentifier():
                    raise DescriptionError(f"{where}: {s!r} is not a valid symbol name")
                s = sp.Symbol(s, real=True)
            if not isinstance(s, sp.Symbol):
                raise DescriptionError(f"{where}: expected SymPy symbols or names, got {s!r}")
            out.append(s)
        if not out:
            raise DescriptionError(f"{where}: must be a non-empty sequence of SymPy symbols")
        names = [s.name for s in out]
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        if dup:
            raise DescriptionError(f"{where}: duplicate coordinate {', '.join(dup)}")
        return tuple(out)

    def _expr(self, e: Any, where: str) -> sp.Expr:
        try:
            x = sp.sympify(e)
        except (sp.SympifyError, TypeError, ValueError):
            raise DescriptionError(f"{where}: not a SymPy expression: {e!r}") from None
        if isinstance(x, sp.MatrixBase) or not isinstance(x, sp.Expr):
            raise DescriptionError(f"{where}: expected a scalar expression, got {e!r}")
        rep = {s: self._rename[s.name] for s in x.free_symbols
               if isinstance(s, sp.Symbol) and s.name in self._rename and s != self._rename[s.name]}
        return x.xreplace(rep) if rep else x

    def _vector(self, e: Any, where: str, sizes: tuple[int, ...]) -> tuple[sp.Expr, ...]:
        if isinstance(e, sp.MatrixBase):
            if 1 not in e.shape:
                raise DescriptionError(f"{where}: expected a vector of {' or '.join(map(str, sizes))} entries, got a {e.shape[0]}x{e.shape[1]} matrix")
            items = list(e)
        elif isinstance(e, (str, sp.Basic)) or not hasattr(e, "__iter__"):
            raise DescriptionError(f"{where}: expected a sequence of {' or '.join(map(str, sizes))} expressions, got {e!r}")
        else:
            items = list(e)
        if len(items) not in sizes:
            raise DescriptionError(f"{where}: expected {' or '.join(map(str, sizes))} entries, got {len(items)}")
        return tuple(self._expr(x, where) for x in items)

    def _matrix(self, e: Any, where: str) -> sp.ImmutableMatrix:
        try:
            A = sp.Matrix(e)
        except (TypeError, ValueError, sp.SympifyError):
            raise DescriptionError(f"{where}: expected a 3x3 matrix, got {e!r}") from None
        if A.shape != (3, 3):
            raise DescriptionError(f"{where}: expected a 3x3 matrix, got shape {A.shape[0]}x{A.shape[1]}")
        return sp.ImmutableMatrix(3, 3, [self._expr(x, where) for x in A])

    def _body(self, k: int, b: Any) -> SystemBody:
        label = (b.name if isinstance(b, SystemBody) else (dict(b).get("name") if isinstance(b, Mapping) else None)) or k + 1
        where = f"system {self.name!r} body {label}"
        if isinstance(b, SystemBody):
            fields = {f: getattr(b, f) for f in _FIELDS}
        elif isinstance(b, Mapping):
            unknown = [str(f) for f in b if f not in _FIELDS]
            if unknown:
                raise DescriptionError(f"{where}: unknown field {unknown[0]!r} (fields: {', '.join(_FIELDS)})")
            if "mass" not in b or "com" not in b:
                raise DescriptionError(f"{where}: fields 'mass' and 'com' are required")
            fields = {f: (b[f] if f in b else _DEFAULTS[f]) for f in _FIELDS}
        else:
            raise DescriptionError(f"{where}: expected a SystemBody or a dict, got {type(b).__name__}")
        F = lambda f: f"{where} field {f!r}"  # noqa: E731
        qs, qds = set(self.q), set(self.qd)
        mass = self._expr(fields["mass"], F("mass"))
        if mass.free_symbols & (qs | qds):
            raise DescriptionError(f"{F('mass')}: the mass must not depend on q or qd, got {mass}")
        if mass.is_number and not mass.is_positive:
            raise DescriptionError(f"{F('mass')}: the mass must be positive, got {mass}")
        com = self._vector(fields["com"], F("com"), (2, 3))
        if any(e.free_symbols & qds for e in com):
            raise DescriptionError(f"{F('com')}: the CoM position must depend on q only, not on the velocities qd")
        planar = len(com) == 2
        angle = omega = rotation = None
        if fields["angle"] is not None:
            if not planar:
                raise DescriptionError(f"{F('angle')}: only planar bodies (2-entry com) take an angle; use rotation or omega")
            angle = self._expr(fields["angle"], F("angle"))
            if angle.free_symbols & qds:
                raise DescriptionError(f"{F('angle')}: the angle must depend on q only, not on qd")
        if fields["omega"] is not None:
            if planar:
                if isinstance(fields["omega"], (sp.MatrixBase, list, tuple)):
                    raise DescriptionError(f"{F('omega')}: a planar body takes a scalar angular velocity, got {fields['omega']!r}")
                omega = self._expr(fields["omega"], F("omega"))
            else:
                omega = self._vector(fields["omega"], F("omega"), (3,))
        if fields["rotation"] is not None:
            if planar:
                raise DescriptionError(f"{F('rotation')}: only spatial bodies (3-entry com) take a rotation; use angle")
            rotation = self._matrix(fields["rotation"], F("rotation"))
            if rotation.free_symbols & qds:
                raise DescriptionError(f"{F('rotation')}: the rotation must depend on q only, not on qd")
            E = rotation.T * rotation - sp.eye(3)
            if not all(trig.is_zero(e, self.q) for e in E) or not trig.is_zero(rotation.det() - 1, self.q):
                raise DescriptionError(f"{F('rotation')}: not a rotation matrix (R^T R = I, det R = 1 must hold for all q)")
        if sum(x is not None for x in (angle, omega, rotation)) > 1:
            raise DescriptionError(f"{where}: give at most one of angle, omega, rotation")
        inertia = fields["inertia"]
        if planar:
            if isinstance(inertia, (sp.MatrixBase, list, tuple)) or getattr(inertia, "ndim", 0):
                raise DescriptionError(f"{F('inertia')}: a planar body takes a scalar moment of inertia (about the plane normal), got {inertia!r}")
            inertia = self._expr(inertia, F("inertia"))
        else:
            scalar = not isinstance(inertia, (sp.MatrixBase, list, tuple)) and not getattr(inertia, "ndim", 0)
            if scalar and sp.sympify(inertia) == 0:
                inertia = sp.S.Zero
            elif scalar:
                raise DescriptionError(f"{F('inertia')}: a spatial body takes a 3x3 inertia tensor, got the scalar {inertia!r}")
            else:
                inertia = self._matrix(inertia, F("inertia"))
        if sp.sympify(inertia).free_symbols & qds:
            raise DescriptionError(f"{F('inertia')}: the inertia must not depend on qd")
        return SystemBody(mass=mass, com=com, angle=angle, omega=omega, rotation=rotation, inertia=inertia,
                          name=str(fields["name"] or ""))

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the generalized coordinates (model protocol)."""
        return tuple(str(s) for s in self.q)

    @property
    def inputs(self) -> tuple[str, ...]:
        """Names of the inputs: one generalized force per coordinate (model protocol)."""
        return tuple(f"u_{s}" for s in self.q)

    @property
    def state_layout(self) -> tuple[tuple[str, int], ...]:
        """The state ``x = (q, q̇)`` (model protocol)."""
        return (("q", self.n), ("qd", self.n))

    def fingerprint(self) -> str:
        """SHA-256 of everything its kernels are computed from (model protocol; derives the closed
        form on first use, as the kernels do)."""
        return self.numeric_kernels().fingerprint

    def summary(self) -> str:
        """A human-readable summary: coordinates, bodies (masses with their values), gravity."""
        coords = ", ".join(str(s) for s in self.q)
        lines = [f"{self.name}: {self.n} generalized coordinates ({coords}), {len(self.bodies)} bodies, "
                 "Lagrangian system (minimal coordinates)"]
        if self.gravity is not None:
            lines.append(f"  gravity ({', '.join(sp.sstr(g) for g in self.gravity)})")
        lines.append(f"  {'#':>2}  {'body':<10} {'mass':<10} {'value kg':>9}  CoM position")
        for i, b in enumerate(self.bodies):
            m = sp.sympify(b.mass)
            val = m.subs(self.values) if self.values else m
            vs = f"{float(val):.4g}" if val.is_number else "-"
            com = ", ".join(sp.sstr(c) for c in b.com)
            lines.append(f"  {i + 1:>2}  {(b.name or f'body{i + 1}')[:10]:<10} {sp.sstr(m):<10} {vs:>9}  ({com})")
        return "\n".join(lines)

    def _sym(self, k: Any) -> sp.Symbol:
        """The parameter symbol of a name or symbol (matched by name)."""
        return find_parameter(k, self.free_parameters(), f"system {self.name!r}", DescriptionError)

    def free_parameters(self) -> tuple[sp.Symbol, ...]:
        """All parameter symbols (not coordinates or velocities)."""
        syms: set = set()
        for b in self.bodies:
            for f in (b.mass, b.com, b.angle, b.omega, b.rotation, b.inertia):
                if f is None:
                    continue
                items = f if isinstance(f, tuple) else [f]
                for e in items:
                    syms |= sp.sympify(e).free_symbols
        if self.gravity is not None:
            for v in self.gravity:
                syms |= v.free_symbols
        syms |= self.potential.free_symbols
        syms -= set(self.q) | set(self.qd)
        return tuple(sorted(syms, key=str))

    def chain(self, *, params: str = "symbolic") -> SymChain:
        """The symbolic bodies (in world axes) for the Euler–Lagrange derivation."""
        check_params(params, f"system {self.name!r}")
        n = self.n
        qdv = sp.Matrix(self.qd)
        subs = {}
        if params == "numeric":
            missing = [s for s in self.free_parameters() if s not in self.values]
            if missing:
                raise DescriptionError(
                    f"system {self.name!r}: no values for {', '.join(map(str, missing))} (params='numeric')"
                )
            subs = {s: exact(v) for s, v in self.values.items()}

        def S(e: Any) -> Any:
            return sp.sympify(e).xreplace(subs) if subs else sp.sympify(e)

        bodies = []
        for k, b in enumerate(self.bodies):
            com = [S(v) for v in b.com]
            where = f"system {self.name!r} body {b.name or k + 1}"
            planar = len(com) == 2
            if planar:
                com = com + [sp.S.Zero]
            R = None
            if planar:
                if b.angle is not None:
                    wrow = sp.Matrix([[sp.diff(S(b.angle), qi) for qi in self.q]])
                elif b.omega is not None:
                    w = S(b.omega)
                    wrow = sp.Matrix([[sp.diff(w, v) for v in self.qd]])
                    _check_linear(w, wrow, qdv, where)
                else:
                    wrow = sp.zeros(1, n)
                J = sp.zeros(2, n).col_join(wrow)
                I = sp.diag(0, 0, S(b.inertia))
            else:
                if b.rotation is not None:
                    R = sp.Matrix(b.rotation).applyfunc(S)
                    J = sp.zeros(3, n)
                    for j, qj in enumerate(self.q):
                        W = R.diff(qj) * R.T
                        J[:, j] = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
                elif b.omega is not None:
                    w = sp.Matrix(b.omega).applyfunc(S)
                    J = w.jacobian(qdv)
                    _check_linear(w, J, qdv, where)
                else:
                    J = sp.zeros(3, n)
                scalar_zero = not isinstance(b.inertia, sp.MatrixBase)
                I = sp.zeros(3, 3) if scalar_zero else sp.Matrix(b.inertia).applyfunc(S)
            bodies.append(SymBody(S(b.mass), sp.Matrix(com), J, I, R, name=b.name or f"body{k + 1}"))
        grav = sp.zeros(3, 1)
        if self.gravity is not None:
            gv = [S(v) for v in self.gravity]
            if len(gv) == 2:
                gv.append(sp.S.Zero)
            grav = sp.Matrix(gv)
        masses = [b.mass for b in bodies if isinstance(b.mass, sp.Symbol)]
        nonzero = set(masses) | set(grav.free_symbols) | set(self.nonzero)
        names = {s: self.latex_names.get(s, auto_latex(s)) for s in self.free_parameters()}
        return SymChain(
            name=self.name, q=self.q, qd=self.qd, bodies=bodies, gravity=grav,
            params=dict(self.values) if params == "symbolic" else {}, masses=masses,
            latex_names=names, nonzero=nonzero, extra_U=S(self.potential), serial=False,
        )

    def with_values(self, **values: float) -> "LagrangianSystem":
        """The same system with other parameter values (by name).

        Raises
        ------
        DescriptionError
            An unknown parameter name, or a value that is not a real number.
        """
        vals = dict(self.values)
        for k, v in values.items():
            key = self._sym(k)
            try:
                vals[key] = float(v)
            except (TypeError, ValueError):
                raise DescriptionError(f"system {self.name!r}: value of parameter {k!r} must be a number, got {v!r}") from None
        return LagrangianSystem(
            self.q, self.bodies, gravity=self.gravity, name=self.name, values=vals, qd=self.qd,
            potential=self.potential, nonzero=tuple(self.nonzero), latex_names=self.latex_names,
        )

    def symbolic(self) -> Any:
        """``rd.symbolic(self)``, derived once and cached on this system."""
        if self._symbolic_cache is None:
            from robodyn.closed_form.lagrange import symbolic

            self._symbolic_cache = symbolic(self)
        return self._symbolic_cache

    def numeric_kernels(self) -> Any:
        """The terms ``rd.dynamics`` builds this system's kernels from: a
        :class:`robodyn.closed_form.numeric.ClosedFormTerms` of the closed form at :attr:`values`
        (with ``fingerprint``; see :func:`robodyn.closed_form.numeric.numeric_kernels`).

        Raises
        ------
        RobodynError
            If a parameter has no value.
        """
        return self.symbolic().numeric_kernels()

    def __repr__(self) -> str:
        return f"LagrangianSystem(name={self.name!r}, n={self.n}, bodies={len(self.bodies)})"


def _check_linear(w: Any, J: sp.Matrix, qd: sp.Matrix, where: str) -> None:
    resid = sp.Matrix([w]) if not isinstance(w, sp.MatrixBase) else w
    resid = (resid - (J * qd if J.shape[0] == resid.shape[0] else sp.Matrix([(J * qd)[0]]))).applyfunc(sp.expand)
    if any(e != 0 for e in resid):
        raise DescriptionError(f"{where}: angular velocity must be linear in the velocities {tuple(qd)}")
