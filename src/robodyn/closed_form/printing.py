"""Plain-text and LaTeX output of a :class:`robodyn.closed_form.SymbolicModel`.

Angle sums are abbreviated as in the textbooks: ``c2 = cos(q2)``, ``s12 = sin(q1 + q2)``,
``c(2-1) = cos(q2 − q1)`` (LaTeX ``c_{12}``, ``c_{2-1}``); coefficients are collected by the masses.
Models that are not simplified (large robots) are printed in common-subexpression form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from robodyn.closed_form._errors import ClosedFormArgumentError, check_flag, check_terms

__all__ = ["model_text", "model_latex", "model_listing", "Listing", "ListingEntry", "entries", "TERMS"]

#: the terms that can be printed
TERMS = ("M", "c", "g", "S", "christoffel", "T", "U")


def entries(sym: Any, term: str) -> list[tuple[str, str, sp.Expr]]:
    """``(text name, latex name, expression)`` of the entries of one term."""
    n = sym.n
    if term == "M":
        return [(f"m{i + 1}{j + 1}", f"m_{{{i + 1}{j + 1}}}", sym.M[i, j]) for i in range(n) for j in range(i, n)]
    if term == "S":
        return [(f"S[{i + 1},{j + 1}]", f"S_{{{i + 1}{j + 1}}}", sym.S[i, j]) for i in range(n) for j in range(n)]
    if term in ("c", "g"):
        mat = getattr(sym, term)
        # c[i], g[i] ([c]_{i} in LaTeX): "c1" (c_{1}) is the abbreviation of cos(q1)
        return [(f"{term}[{i + 1}]", f"[{term}]_{{{i + 1}}}", mat[i]) for i in range(n)]
    if term == "christoffel":
        C = sym.christoffel
        return [(f"c[{i + 1},{j + 1},{k + 1}]", f"c_{{{i + 1}{j + 1}{k + 1}}}", C[i, j, k])
                for i in range(n) for j in range(n) for k in range(j, n) if C[i, j, k] != 0]
    if term in ("T", "U"):
        return [(term, term, getattr(sym, term))]
    raise ClosedFormArgumentError(f"unknown term {term!r} (expected one of {', '.join(TERMS)})")


def _numeric(sym: Any, e: sp.Expr) -> sp.Expr:
    vals = {k: sp.Float(v, 6) for k, v in sym.values.items()}
    return sp.N(sp.sympify(e).xreplace(vals), 6)


def _latex_names(sym: Any) -> dict:
    names = dict(sym.latex_names)
    for i, (qd, qdd) in enumerate(zip(sym.qd, sym.qdd)):
        names[qd] = rf"\dot{{q}}_{{{i + 1}}}"
        names[qdd] = rf"\ddot{{q}}_{{{i + 1}}}"
        names[sym.q[i]] = f"q_{{{i + 1}}}"
    return names


#: headings of the terms in listings
TITLES = {"M": "M(q) (symmetric; upper triangle)", "c": "c(q, qd)", "g": "g(q)", "S": "S(q, qd)",
          "christoffel": "Christoffel symbols c_ijk (nonzero, j <= k)", "T": "kinetic energy", "U": "potential energy"}


@dataclass(frozen=True)
class ListingEntry:
    """One entry of a listing: its text name (``m11``, ``c[1]``), LaTeX name (``m_{11}``) and
    compact expression (in the abbreviation symbols ``c12``, ...)."""

    name: str
    latex_name: str
    expr: sp.Expr


@dataclass(frozen=True)
class Listing:
    """A simplified model laid out for printing: what :func:`model_text` prints, as data.

    Attributes
    ----------
    head : str
        ``"<name>: M(q) qdd + c(q, qd) + g(q) = u   (n = <n>)"``.
    parameters : tuple of sympy.Symbol
        The parameters (empty with ``numeric``).
    groups : tuple of (str, tuple of ListingEntry)
        Each term's heading and entries.
    legend : tuple of (sympy.Symbol, sympy.Expr)
        The abbreviations used (``c12`` → ``cos(q1 + q2)``), shortest first.
    latex_names : dict
        LaTeX names of every symbol in the entries (parameters, q, q̇, q̈, abbreviations).
    """

    head: str
    parameters: tuple
    groups: tuple
    legend: tuple
    latex_names: dict

    def legend_text(self) -> str:
        """``"where c1 = cos(q1), ..."`` ("" without abbreviations)."""
        return "where " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in self.legend) if self.legend else ""


def model_listing(sym: Any, *, terms: tuple[str, ...] = ("M", "c", "g"), numeric: bool = False,
                  who: str = "listing") -> Listing:
    """The entries of the chosen terms of a simplified model, with abbreviations (see :class:`Listing`).

    Raises
    ------
    ClosedFormArgumentError
        An unknown term, a non-bool ``numeric``, or a model that is not simplified (large models
        are listed in common-subexpression form by :func:`model_text`).
    """
    terms = check_terms(terms, TERMS, who)
    check_flag(numeric, "numeric", who)
    if not sym.simplified:
        raise ClosedFormArgumentError(f"{who}: {sym.name!r} is not simplified; list it with sym.text() (CSE form)")
    head = f"{sym.name}: M(q) qdd + c(q, qd) + g(q) = u   (n = {sym.n})"
    legend: dict[sp.Symbol, sp.Expr] = {}
    groups = []
    for term in terms:
        out = []
        for name, latex_name, e in entries(sym, term):
            if numeric:
                e = sym.simp(sp.nsimplify(e.xreplace({k: sp.Rational(repr(v)) for k, v in sym.values.items()})))
            ce, leg = sym.compact(e)
            legend.update(leg)
            if numeric:
                ce = sp.N(ce, 6)
            out.append(ListingEntry(name, latex_name, ce))
        groups.append((TITLES.get(term, term), tuple(out)))
    items = tuple(sorted(legend.items(), key=lambda kv: (len(str(kv[0])), str(kv[0]))))
    names = _latex_names(sym)
    for k, v in items:  # the LaTeX name of each abbreviation: c12 -> c_{12}
        names[k] = str(sym.compact(v, latex=True).expr)
    return Listing(head, () if numeric else tuple(sym.params), tuple(groups), items, names)


def model_text(sym: Any, *, terms: tuple[str, ...] = ("M", "c", "g"), numeric: bool = False) -> str:
    """The model as plain text (one line per entry, a legend of abbreviations at the end)."""
    terms = check_terms(terms, TERMS, "text")
    check_flag(numeric, "numeric", "text")
    if not sym.simplified:
        lines = [f"{sym.name}: M(q) qdd + c(q, qd) + g(q) = u   (n = {sym.n})"]
        if sym.params and not numeric:
            lines.append("parameters: " + ", ".join(str(p) for p in sym.params))
        return "\n".join(lines + [_cse_text(sym, terms, numeric)])
    listing = model_listing(sym, terms=terms, numeric=numeric, who="text")
    lines = [listing.head]
    if listing.parameters:
        lines.append("parameters: " + ", ".join(str(p) for p in listing.parameters))
    for title, items in listing.groups:
        lines.append(title + ":")
        lines += [f"  {e.name} = {sp.sstr(e.expr)}" for e in items]
    if listing.legend:
        lines.append(listing.legend_text())
    return "\n".join(lines)


def _cse_text(sym: Any, terms: tuple[str, ...], numeric: bool) -> str:
    terms = tuple(t for t in terms if t in ("M", "c", "g")) or ("M", "c", "g")
    repl, red = sym.cse(terms=terms)
    out = [f"(common-subexpression form, {len(repl)} subexpressions)"]
    for s, e in repl:
        out.append(f"  {s} = {sp.sstr(_numeric(sym, e) if numeric else e)}")
    for term, mat in zip(terms, red):
        out.append(f"{term}:")
        for idx in range(mat.rows):
            for jdx in range(mat.cols):
                if term == "M" and jdx < idx:
                    continue
                name = f"m{idx + 1}{jdx + 1}" if term == "M" else f"{term}[{idx + 1}]"
                e = mat[idx, jdx]
                out.append(f"  {name} = {sp.sstr(_numeric(sym, e) if numeric else e)}")
    return "\n".join(out)


def model_latex(sym: Any, *, terms: tuple[str, ...] = ("M", "c", "g"), numeric: bool = False) -> str:
    """The model as LaTeX: ``M = \\begin{pmatrix}...`` lines, and the abbreviations used."""
    terms = check_terms(terms, TERMS, "latex")
    check_flag(numeric, "numeric", "latex")
    names = _latex_names(sym)
    lines = []
    legend: dict[sp.Symbol, sp.Expr] = {}

    def conv(e: sp.Expr) -> sp.Expr:
        if numeric:
            e = sym.simp(e.xreplace({k: sp.Rational(repr(v)) for k, v in sym.values.items()}))
        if not sym.simplified:
            return sp.N(e, 6) if numeric else e
        ce, leg = sym.compact(e, latex=True)
        legend.update(leg)
        return sp.N(ce, 6) if numeric else ce

    for term in terms:
        if term == "M":
            mat = sp.Matrix(sym.n, sym.n, lambda i, j: conv(sym.M[i, j]) if j >= i else sp.Symbol(r"\mathrm{sym}"))
            lines.append("M(q) = " + sp.latex(mat, symbol_names=names))
        elif term in ("c", "g"):
            mat = sp.Matrix([conv(e) for e in getattr(sym, term)])
            lhs = "c(q, \\dot{q})" if term == "c" else "g(q)"
            lines.append(f"{lhs} = " + sp.latex(mat, symbol_names=names))
        elif term == "S":
            mat = sp.Matrix(sym.n, sym.n, lambda i, j: conv(sym.S[i, j]))
            lines.append("S(q, \\dot{q}) = " + sp.latex(mat, symbol_names=names))
        else:
            for _, lname, e in entries(sym, term):
                lines.append(f"{lname} = " + sp.latex(conv(e), symbol_names=names))
    if legend:
        items = sorted(legend.items(), key=lambda kv: (len(str(kv[0])), str(kv[0])))
        lines.append(r"\text{where } " + ",\\; ".join(
            f"{k} = {sp.latex(v, symbol_names=names)}" for k, v in items))
    return " \\\\\n".join(lines)
