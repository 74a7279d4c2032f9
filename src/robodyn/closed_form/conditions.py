"""Structural conditions: relations among the dynamic parameters under which the model takes
a desired structure (mechanical design for decoupling and static balancing).

Method: each relevant entry is written in canonical form ``Σ_k (A_k cos k·q + B_k sin k·q)``
with ``A_k``, ``B_k`` polynomials in the prismatic variables; the goal requires some of these
coefficients to vanish identically (all of them for "entry ≡ 0", the q-dependent ones for
"constant", those that involve ``q_j``, ``j ≠ i``, for "g_i depends on q_i only"). Each
coefficient is a polynomial in the parameters; factors that are nonzero by nature (masses,
link lengths, g0) are divided out and what remains is returned as a :class:`sympy.Eq`, then
solved (``sympy.solve``) for the CoM parameters where possible. :meth:`ConditionResult.check`
substitutes a solution and verifies the goal symbolically.

Physical constraints (see :class:`ConditionResult`): masses, declared link lengths and g0 are
positive, principal moments nonnegative, CoM offsets of any sign. A relation that cannot hold
under them, or solutions that all force a mass ≤ 0, a moment < 0 or a singular M, make the
result ``possible=False`` with a ``reason``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Sequence

import sympy as sp

from robodyn.errors import RobodynError
from robodyn.closed_form import trig
from robodyn.closed_form._errors import ClosedFormArgumentError, check_flag

__all__ = ["GOALS", "ConditionResult", "Verification", "structural_conditions"]

GOALS = (
    "M_diagonal", "M_constant", "M_entry_zero", "c_zero",
    "gravity_free", "gravity_component_zero", "gravity_decoupled",
)


class Verification(NamedTuple):
    """A solution checked by substitution: whether the goal holds, and the model's structure then."""

    checked: bool
    structure: Any

    def text(self) -> str:
        """``"with it (checked by substitution: yes): M diagonal yes, ..."``."""
        yn = {True: "yes", False: "no"}
        st = self.structure
        return (f"with it (checked by substitution: {yn[self.checked]}): M diagonal {yn[st.M_diagonal]}, "
                f"M constant {yn[st.M_constant]}, c = 0 {yn[st.c_zero]}, g = 0 {yn[st.g_zero]}, "
                f"g decoupled {yn[st.g_decoupled]}")


@dataclass
class ConditionResult:
    """The parameter relations that make ``goal`` hold.

    Attributes
    ----------
    goal : str
    relations : list of sympy.Eq
        All must hold (empty when the goal holds for every parameter value, see ``always``).
    solutions : list of dict
        Solutions of the relations (symbol → expression), from ``sympy.solve``; may be empty.
    always : bool
        The goal holds without any condition.
    possible : bool
        False when the goal cannot be reached by a physical robot: some coefficient can never
        vanish (a nonzero constant, a product of nonzero parameters, a sum of positive terms
        such as ``m1 + m2``), or every solution found is unphysical (see ``reason``).
    coefficients : list of sympy.Expr
        The raw coefficients that must vanish.
    reason : str
        Why the goal is impossible ("" when possible).
    rejected : list of (dict, str)
        Solutions of the relations that are mathematically valid but unphysical, with the
        reason: a mass or link length forced ≤ 0, a principal moment of inertia forced < 0, or
        M(q) forced singular / not positive definite. Physical constraints used: masses > 0,
        link lengths ``l{i}`` (declared nonzero) > 0, ``g0`` > 0, principal moments
        (``I{i}``, ``I{i}xx``, ``I{i}yy``, ``I{i}zz``) and motor inertias ``Bm{i}`` ≥ 0; CoM
        parameters (``lc{i}``, ``c{i}x`` ...) take any sign (a CoM beyond the joint is physical).
    verification : Verification or None
        The first solution substituted and checked, with the model's structure then (computed
        by :func:`structural_conditions` when there is a solution; None otherwise). ``str``
        shows it and computes nothing.
    """

    goal: str
    model: Any
    relations: list
    solutions: list
    always: bool
    possible: bool
    coefficients: list = field(default_factory=list)
    options: dict = field(default_factory=dict)
    reason: str = ""
    rejected: list = field(default_factory=list)
    verification: Any = None

    def substitution(self, solution: int | dict | None = 0) -> dict:
        if isinstance(solution, dict):
            return solution
        if not self.solutions:
            raise RobodynError(f"conditions for {self.goal!r}: no solved form available")
        return self.solutions[solution or 0]

    def apply(self, solution: int | dict | None = 0) -> Any:
        """The model with the solution substituted (a new :class:`SymbolicModel`)."""
        if self.always:
            return self.model
        return self.model.substitute(self.substitution(solution))

    def verify(self, solution: int | dict | None = 0) -> "Verification":
        """Substitute a solution, check the goal symbolically and take the structure of the
        result (the last line of ``str(result)``); computed on each call.

        Raises
        ------
        RobodynError
            If there is no solved form (impossible goal, nothing solved).
        """
        return Verification(self.check(solution), self.apply(solution).structure())

    def check(self, solution: int | dict | None = 0) -> bool:
        """Substitute a solution and verify symbolically that the goal holds."""
        if not self.possible:
            return False
        sub = self.apply(solution)
        coeffs = _coefficients(sub, self.goal, **self.options)
        return all(sp.expand(c) == 0 for c in coeffs)

    def _repr_html_(self) -> str:
        """A notebook shows the text form (escaped)."""
        import html

        return f"<pre>{html.escape(str(self))}</pre>"

    def __str__(self) -> str:
        head = f"{self.model.name}: conditions for {self.goal}"
        if self.options:
            head += " " + ", ".join(f"{k}={v}" for k, v in self.options.items())
        if self.always:
            return head + ": always holds (no condition)"
        if not self.possible:
            lines = [head + f": impossible ({self.reason})"]
            lines += ["  " + sp.sstr(r.lhs) + " = " + sp.sstr(r.rhs) for r in self.relations]
            if not self.relations:
                lines += ["  " + sp.sstr(c) + " = 0" for c in self.coefficients]
            for sol, why in self.rejected[:3]:
                lines.append("  rejected: " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in sol.items()) + f" ({why})")
            return "\n".join(lines)
        lines = [head + ":"] + ["  " + sp.sstr(r.lhs) + " = " + sp.sstr(r.rhs) for r in self.relations]
        for s in self.solutions[:3]:
            lines.append("  solved: " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in s.items()))
        for sol, why in self.rejected[:3]:
            lines.append("  rejected: " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in sol.items()) + f" ({why})")
        if self.verification is not None:
            lines.append("  " + self.verification.text())
        return "\n".join(lines)


def _parts(expr: sp.Expr, q: Sequence[sp.Symbol]) -> list[tuple[tuple[int, ...], tuple[int, ...], sp.Expr]]:
    """``(frequency, monomial exponents in q, coefficient)`` of a canonical form."""
    tp = trig.to_trigpoly(expr, q).expanded()
    out = []
    for key, (a, b) in tp.terms.items():
        for which, c in ((0, a), (1, b)):
            if c == 0:
                continue
            poly = sp.Poly(c, *q)
            for monom, coef in poly.terms():
                out.append((key, monom, sp.expand(coef)))
    return out


def _targets(sym: Any, goal: str, entry: Any = None, component: Any = None) -> list[tuple[sp.Expr, str, int | None]]:
    """``(expression, mode, index)``: mode "all", "q", or "others" (depends on q_j, j != index)."""
    n = sym.n
    if goal == "M_diagonal":
        return [(sym.M[i, j], "all", None) for i in range(n) for j in range(i + 1, n)]
    if goal == "M_constant":
        return [(sym.M[i, j], "q", None) for i in range(n) for j in range(i, n)]
    if goal == "M_entry_zero":
        i, j = entry
        return [(sym.M[i, j], "all", None)]
    if goal == "c_zero":
        return [(sym.c[i], "all", None) for i in range(n)]
    if goal == "gravity_free":
        return [(sym.g[i], "all", None) for i in range(n)]
    if goal == "gravity_component_zero":
        return [(sym.g[component], "all", None)]
    if goal == "gravity_decoupled":
        return [(sym.g[i], "others", i) for i in range(n)]
    raise ClosedFormArgumentError(f"unknown goal {goal!r} (expected one of {', '.join(GOALS)})")


def _index(value: Any, n: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, sp.Integer)) and not (
            hasattr(value, "__index__") and not isinstance(value, float)):
        raise ClosedFormArgumentError(f"structural_conditions: {what} must be an integer in 0..{n - 1}, got {value!r}")
    v = int(value)
    if not 0 <= v < n:
        raise ClosedFormArgumentError(f"structural_conditions: {what} must be in 0..{n - 1} (0-based), got {v}")
    return v


def _options(sym: Any, goal: str, entry: Any, component: Any) -> dict:
    """Validated goal options (0-based indices)."""
    if not isinstance(goal, str) or goal not in GOALS:
        raise ClosedFormArgumentError(f"unknown goal {goal!r} (expected one of {', '.join(GOALS)})")
    n = sym.n
    if entry is not None and goal != "M_entry_zero":
        raise ClosedFormArgumentError(f"structural_conditions: entry= applies to goal 'M_entry_zero' only, not {goal!r}")
    if component is not None and goal != "gravity_component_zero":
        raise ClosedFormArgumentError(
            f"structural_conditions: component= applies to goal 'gravity_component_zero' only, not {goal!r}")
    options: dict = {}
    if goal == "M_entry_zero":
        if entry is None:
            raise ClosedFormArgumentError("goal 'M_entry_zero' needs entry=(i, j) (0-based)")
        if isinstance(entry, (str, bytes)) or not hasattr(entry, "__len__") or len(entry) != 2:
            raise ClosedFormArgumentError(f"structural_conditions: entry must be a pair (i, j) of 0-based indices, got {entry!r}")
        options["entry"] = (_index(entry[0], n, "entry[0]"), _index(entry[1], n, "entry[1]"))
    if goal == "gravity_component_zero":
        if component is None:
            raise ClosedFormArgumentError("goal 'gravity_component_zero' needs component=i (0-based)")
        options["component"] = _index(component, n, "component")
    return options


def _coefficients(sym: Any, goal: str, entry: Any = None, component: Any = None) -> list[sp.Expr]:
    q = list(sym.q) + (list(sym.qd) if goal == "c_zero" else [])
    out = []
    for expr, mode, idx in _targets(sym, goal, entry, component):
        if expr == 0:
            continue
        for key, monom, coef in _parts(expr, q):
            if mode == "all":
                bad = True
            elif mode == "q":
                bad = any(key) or any(monom[: sym.n])
            else:
                bad = any(k for j, k in enumerate(key) if j != idx) or any(
                    e for j, e in enumerate(monom[: sym.n]) if j != idx)
            if bad and coef != 0:
                out.append(coef)
    return out


def _essential(coef: sp.Expr, nonzero: frozenset) -> sp.Expr | None:
    """The factor of ``coef`` that can vanish (nonzero parameters and numbers divided out);
    None when nothing can vanish."""
    _, factors = sp.factor_list(coef)
    keep = []
    for base, mult in factors:
        if base.is_number:
            continue
        if base in nonzero or (base.is_Symbol and base.is_nonzero):
            continue
        keep.append(base)
    if not keep:
        return None
    return sp.Mul(*keep)


def _as_eq(e: sp.Expr) -> sp.Eq:
    e = sp.expand(e)
    terms = e.args if e.is_Add else (e,)
    pos = [t for t in terms if not t.could_extract_minus_sign()]
    neg = [-t for t in terms if t.could_extract_minus_sign()]
    if not pos:
        pos, neg = neg, []
    return sp.Eq(sp.Add(*pos), sp.Add(*neg), evaluate=False)


def _unknown_order(s: sp.Symbol) -> tuple:
    name = str(s)
    if name.startswith("lc") or (name.startswith("c") and name[1:2].isdigit()):
        return (0, name)
    if name.startswith("I"):
        return (1, name)
    if name.startswith("m"):
        return (3, name)
    return (2, name)


def structural_conditions(
    sym: Any,
    goal: str,
    *,
    entry: tuple[int, int] | None = None,
    component: int | None = None,
    solve: bool = True,
) -> ConditionResult:
    """Relations among the dynamic parameters under which ``goal`` holds.

    Parameters
    ----------
    sym : SymbolicModel or Robot or LagrangianSystem
        A model with symbolic parameters (``rd.symbolic(..., params="symbolic")``); a robot or
        system is derived first.
    goal : {"M_diagonal", "M_constant", "M_entry_zero", "c_zero", "gravity_free", "gravity_component_zero", "gravity_decoupled"}
        The desired structure.
    entry : (int, int), optional
        For ``"M_entry_zero"``: the entry (0-based, as in ``sym.M[i, j]``).
    component : int, optional
        For ``"gravity_component_zero"``: the component (0-based).
    solve : bool
        Also solve the relations (for the CoM parameters first).

    Returns
    -------
    ConditionResult

    Raises
    ------
    ClosedFormArgumentError
        An unknown goal, ``entry``/``component`` missing, out of range or given with another
        goal, a ``solve`` that is not a bool (an :class:`robodyn.ArgumentError`, also a
        ``ValueError``).
    ModelTypeError
        ``sym`` is not a model.

    Examples
    --------
    >>> from robodyn.closed_form import structural_conditions, symbolic
    >>> from robodyn.models.closed_chains import parallelogram
    >>> res = structural_conditions(symbolic(parallelogram()), "M_diagonal")
    >>> print(res.relations[0].lhs - res.relations[0].rhs)
    l1*lc4*m4 - l2*lc3*m3
    >>> res.check()
    True
    """
    from robodyn.closed_form.lagrange import as_symbolic

    sym = as_symbolic(sym, "structural_conditions")
    options = _options(sym, goal, entry, component)
    check_flag(solve, "solve", "structural_conditions")
    if not sym.simplified:
        sym = sym.substitute({}, simplify=True)
    coeffs = _coefficients(sym, goal, **options)
    if not coeffs:
        return ConditionResult(goal, sym, [], [], True, True, [], options)
    nonzero = frozenset(sym.nonzero)
    essentials = []
    possible = True
    for c in coeffs:
        e = _essential(c, nonzero)
        if e is None:
            possible = False
            continue
        if not any(sp.expand(e - f) == 0 or sp.expand(e + f) == 0 for f in essentials):
            essentials.append(e)
    relations = [_as_eq(e) for e in essentials]
    solutions: list = []
    reason = "" if possible else "a coefficient can never vanish"
    phys = _Physical(sym)
    if possible:
        for e in essentials:
            why = phys.definite(e)
            if why:
                possible, reason = False, f"{sp.sstr(e)} {why}, so it cannot vanish"
                break
    rejected: list = []
    if solve and possible and essentials:
        unknowns = sorted(set().union(*(e.free_symbols for e in essentials)), key=_unknown_order)
        unknowns = [u for u in unknowns if u not in nonzero] or unknowns
        try:
            solutions = sp.solve(essentials, unknowns, dict=True)
        except (NotImplementedError, ValueError):  # pragma: no cover - depends on SymPy
            solutions = []
        kept = []
        for sol in solutions:
            why = phys.solution(sol)
            if why:
                rejected.append((sol, why))
            else:
                kept.append(sol)
        solutions = kept
        if rejected and not kept:
            possible = False
            reason = "every solution is unphysical: " + "; ".join(w for _, w in rejected[:3])
    result = ConditionResult(goal, sym, relations, solutions, False, possible, coeffs, options, reason, rejected)
    if possible and solutions:
        result.verification = result.verify()
    return result


_MOMENT = re.compile(r"I\d+(xx|yy|zz)?|Bm\d+")
_LENGTH = re.compile(r"l\d+")
_MASS = re.compile(r"m\d+")


class _Physical:
    """Sign constraints of physical parameters, as SymPy assumptions on stand-in symbols:
    masses, declared-nonzero link lengths ``l{i}`` and ``g0`` positive; principal moments and
    motor inertias nonnegative; everything else (CoM offsets, products of inertia) real."""

    def __init__(self, sym: Any) -> None:
        self.sym = sym
        masses = set(sym.masses)
        self.kind: dict = {}
        for p in sym.params:
            name = str(p)
            if p in masses or _MASS.fullmatch(name) or name == "g0" or (
                    _LENGTH.fullmatch(name) and p in sym.nonzero) or p.is_positive:
                self.kind[p] = "positive"
            elif _MOMENT.fullmatch(name) or p.is_nonnegative:
                self.kind[p] = "nonnegative"
        self.dummy = {p: sp.Dummy(str(p), positive=True) if k == "positive" else sp.Dummy(str(p), nonnegative=True)
                      for p, k in self.kind.items()}
        # the other parameters: real stand-ins (user symbols may lack the assumption)
        for p in sym.params:
            if p not in self.dummy:
                self.dummy[p] = sp.Dummy(str(p), real=True)

    def _d(self, e: sp.Expr) -> sp.Expr:
        return sp.sympify(e).xreplace(self.dummy)

    def definite(self, e: sp.Expr) -> str:
        """"is always positive" / "is always negative" under the constraints, else ""."""
        d = sp.factor(self._d(e))
        if d.is_positive:
            return "is always positive"
        if d.is_negative:
            return "is always negative"
        return ""

    def solution(self, sol: dict) -> str:
        """Why the solution is unphysical ("" when nothing forbids it)."""
        for k, v in sol.items():
            kind = self.kind.get(k)
            d = sp.factor(self._d(v))
            if kind == "positive" and d.is_nonpositive:
                return f"forces {k} = {sp.sstr(v)} <= 0"
            if kind == "nonnegative" and d.is_negative:
                return f"forces the moment of inertia {k} = {sp.sstr(v)} < 0"
        sub = self.sym.M.xreplace(sol)
        n = self.sym.n
        for i in range(n):
            e = sub[i, i]
            if trig.is_zero(e, self.sym.coordinates):
                return f"makes M singular (m{i + 1}{i + 1} = 0)"
            if sp.factor(self._d(sp.expand(e))).is_nonpositive:
                return f"makes m{i + 1}{i + 1} <= 0 (M not positive definite)"
        if n <= 3:
            det = sub.det(method="berkowitz")
            if trig.is_zero(det, self.sym.coordinates):
                return "makes M singular (det M = 0)"
        return ""
