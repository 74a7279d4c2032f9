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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import sympy as sp

from robodyn.errors import RobodynError
from robodyn.closed_form import trig

__all__ = ["GOALS", "ConditionResult", "structural_conditions"]

GOALS = (
    "M_diagonal", "M_constant", "M_entry_zero", "c_zero",
    "gravity_free", "gravity_component_zero", "gravity_decoupled",
)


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
        False when some coefficient can never vanish (a nonzero constant or a product of
        nonzero parameters).
    coefficients : list of sympy.Expr
        The raw coefficients that must vanish.
    """

    goal: str
    model: Any
    relations: list
    solutions: list
    always: bool
    possible: bool
    coefficients: list = field(default_factory=list)
    options: dict = field(default_factory=dict)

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

    def check(self, solution: int | dict | None = 0) -> bool:
        """Substitute a solution and verify symbolically that the goal holds."""
        if not self.possible:
            return False
        sub = self.apply(solution)
        coeffs = _coefficients(sub, self.goal, **self.options)
        return all(sp.expand(c) == 0 for c in coeffs)

    def __str__(self) -> str:
        head = f"{self.model.name}: conditions for {self.goal}"
        if self.options:
            head += " " + ", ".join(f"{k}={v}" for k, v in self.options.items())
        if self.always:
            return head + ": always holds (no condition)"
        if not self.possible:
            return head + ": impossible (a coefficient can never vanish)\n  " + "\n  ".join(
                sp.sstr(c) + " = 0" for c in self.coefficients)
        lines = [head + ":"] + ["  " + sp.sstr(r.lhs) + " = " + sp.sstr(r.rhs) for r in self.relations]
        for s in self.solutions[:3]:
            lines.append("  solved: " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in s.items()))
        if self.solutions:
            st = self.apply().structure()
            yn = {True: "yes", False: "no"}
            lines.append(
                f"  with it (checked by substitution: {yn[self.check()]}): M diagonal {yn[st.M_diagonal]}, "
                f"M constant {yn[st.M_constant]}, c = 0 {yn[st.c_zero]}, g = 0 {yn[st.g_zero]}, "
                f"g decoupled {yn[st.g_decoupled]}"
            )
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
        if entry is None:
            raise ValueError("goal 'M_entry_zero' needs entry=(i, j) (0-based)")
        i, j = entry
        return [(sym.M[i, j], "all", None)]
    if goal == "c_zero":
        return [(sym.c[i], "all", None) for i in range(n)]
    if goal == "gravity_free":
        return [(sym.g[i], "all", None) for i in range(n)]
    if goal == "gravity_component_zero":
        if component is None:
            raise ValueError("goal 'gravity_component_zero' needs component=i (0-based)")
        return [(sym.g[int(component)], "all", None)]
    if goal == "gravity_decoupled":
        return [(sym.g[i], "others", i) for i in range(n)]
    raise ValueError(f"unknown goal {goal!r} (expected one of {', '.join(GOALS)})")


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
    sym : SymbolicModel
        A model with symbolic parameters (``rd.symbolic(..., params="symbolic")``).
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
    if goal not in GOALS:
        raise ValueError(f"unknown goal {goal!r} (expected one of {', '.join(GOALS)})")
    if not sym.simplified:
        sym = sym.substitute({}, simplify=True)
    options = {}
    if entry is not None:
        options["entry"] = tuple(entry)
    if component is not None:
        options["component"] = int(component)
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
    if solve and possible and essentials:
        unknowns = sorted(set().union(*(e.free_symbols for e in essentials)), key=_unknown_order)
        unknowns = [u for u in unknowns if u not in nonzero] or unknowns
        try:
            solutions = sp.solve(essentials, unknowns, dict=True)
        except (NotImplementedError, ValueError):  # pragma: no cover - depends on SymPy
            solutions = []
    return ConditionResult(goal, sym, relations, solutions, False, possible, coeffs, options)
