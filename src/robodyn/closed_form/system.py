"""User-defined Lagrangian systems: generalized coordinates plus body kinematics in them.

This is how closed chains in minimal coordinates (the parallelogram arm, five-bar linkages)
enter robodyn: the user writes, for each body, its CoM position and its orientation (planar
angle, spatial rotation matrix, or angular velocity) as SymPy expressions in the coordinates;
:func:`robodyn.closed_form` then applies Euler–Lagrange exactly as for a serial robot.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import sympy as sp

from robodyn.errors import DescriptionError
from robodyn.closed_form.kinematics import SymBody, SymChain, exact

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


class LagrangianSystem:
    """A mechanical system given by generalized coordinates and the kinematics of its bodies.

    Parameters
    ----------
    q : sequence of sympy.Symbol
        Generalized coordinates (minimal coordinates of a closed chain, for example).
    bodies : sequence of SystemBody or dict
        The bodies (a dict takes the :class:`SystemBody` field names).
    gravity : sequence of 2 or 3, optional
        Gravity acceleration in the world frame (numbers or SymPy, e.g. ``(0, -g0)``); none by
        default.
    name : str
    values : mapping, optional
        Numbers of the parameter symbols, for numeric evaluation (``params="numeric"``, CasADi
        functions, bounds).
    qd : sequence of sympy.Symbol, optional
        Velocity symbols used in ``omega`` expressions; by default ``qd1..qdn`` when the
        coordinates are ``q1..qn``, else ``<name>_d``.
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
        q: Sequence[sp.Symbol],
        bodies: Sequence[SystemBody | Mapping[str, Any]],
        *,
        gravity: Sequence[Any] | None = None,
        name: str = "system",
        values: Mapping[Any, float] | None = None,
        qd: Sequence[sp.Symbol] | None = None,
        potential: Any = None,
        nonzero: Sequence[sp.Symbol] = (),
        latex_names: Mapping[sp.Symbol, str] | None = None,
    ) -> None:
        self.q = tuple(sp.sympify(s) for s in q)
        if not self.q or not all(isinstance(s, sp.Symbol) for s in self.q):
            raise DescriptionError(f"system {name!r}: q must be a non-empty sequence of SymPy symbols")
        if qd is None:
            if all(re.fullmatch(r"q\d+", str(s)) for s in self.q):
                qd = [sp.Symbol("qd" + str(s)[1:], real=True) for s in self.q]
            else:
                qd = [sp.Symbol(f"{s}_d", real=True) for s in self.q]
        self.qd = tuple(qd)
        if len(self.qd) != len(self.q):
            raise DescriptionError(f"system {name!r}: qd must have {len(self.q)} symbols")
        self.bodies = tuple(b if isinstance(b, SystemBody) else SystemBody(**dict(b)) for b in bodies)
        if not self.bodies:
            raise DescriptionError(f"system {name!r}: no bodies")
        self.gravity = None if gravity is None else tuple(sp.sympify(v) for v in gravity)
        self.name = name
        self.values = {self._sym(k): float(v) for k, v in (values or {}).items()}
        self.potential = sp.S.Zero if potential is None else sp.sympify(potential)
        self.nonzero = set(nonzero)
        self.latex_names = dict(latex_names or {})

    @property
    def n(self) -> int:
        return len(self.q)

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
        if isinstance(k, sp.Basic):
            return k
        for s in self.free_parameters():
            if str(s) == str(k):
                return s
        raise DescriptionError(f"system: unknown parameter {k!r}")

    def free_parameters(self) -> tuple[sp.Symbol, ...]:
        """All parameter symbols (not coordinates or velocities)."""
        syms: set = set()
        for b in self.bodies:
            for f in (b.mass, b.com, b.angle, b.omega, b.rotation, b.inertia):
                if f is not None:
                    syms |= sp.Matrix(f).free_symbols if not isinstance(f, (int, float, sp.Expr)) else set(sp.sympify(f).free_symbols)
        if self.gravity is not None:
            for v in self.gravity:
                syms |= v.free_symbols
        syms |= self.potential.free_symbols
        syms -= set(self.q) | set(self.qd)
        return tuple(sorted(syms, key=str))

    def chain(self, *, params: str = "symbolic") -> SymChain:
        """The symbolic bodies (in world axes) for the Euler–Lagrange derivation."""
        if params not in ("symbolic", "numeric"):
            raise ValueError(f"params must be 'symbolic' or 'numeric', got {params!r}")
        n = self.n
        qv, qdv = sp.Matrix(self.q), sp.Matrix(self.qd)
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
        planar_sys = None
        for k, b in enumerate(self.bodies):
            com = [S(v) for v in b.com]
            where = f"system {self.name!r} body {b.name or k + 1}"
            if len(com) == 2:
                planar = True
                com = com + [sp.S.Zero]
            elif len(com) == 3:
                planar = False
            else:
                raise DescriptionError(f"{where}: com must have 2 or 3 entries")
            if planar_sys is None:
                planar_sys = planar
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
                scalar_zero = isinstance(b.inertia, (int, float, sp.Expr)) and sp.sympify(b.inertia) == 0
                I = sp.zeros(3, 3) if scalar_zero else sp.Matrix(b.inertia).applyfunc(S)
                if I.shape != (3, 3):
                    raise DescriptionError(f"{where}: spatial inertia must be 3x3")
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
        """The same system with other parameter values (by name)."""
        vals = dict(self.values)
        for k, v in values.items():
            vals[self._sym(k)] = float(v)
        return LagrangianSystem(
            self.q, self.bodies, gravity=self.gravity, name=self.name, values=vals, qd=self.qd,
            potential=self.potential, nonzero=tuple(self.nonzero), latex_names=self.latex_names,
        )

    def __repr__(self) -> str:
        return f"LagrangianSystem(name={self.name!r}, n={self.n}, bodies={len(self.bodies)})"


def _check_linear(w: Any, J: sp.Matrix, qd: sp.Matrix, where: str) -> None:
    resid = sp.Matrix([w]) if not isinstance(w, sp.MatrixBase) else w
    resid = (resid - (J * qd if J.shape[0] == resid.shape[0] else sp.Matrix([(J * qd)[0]]))).applyfunc(sp.expand)
    if any(e != 0 for e in resid):
        raise DescriptionError(f"{where}: angular velocity must be linear in the velocities {tuple(qd)}")
