"""Canonical trigonometric forms of robot dynamic terms.

Every entry of M(q), c(q, q̇), g(q) of a rigid-body chain is a *trigonometric polynomial* in
the joint angles: a finite sum ``Σ_k A_k cos(k·q) + B_k sin(k·q)`` over integer frequency
vectors ``k``, with coefficients ``A_k``, ``B_k`` that are polynomials in the dynamic
parameters, the prismatic joint variables and the velocities. :class:`TrigPoly` holds that
form; products are turned into sums of angles (``cos a cos b = ½[cos(a−b) + cos(a+b)]`` ...),
so the representation is unique: two expressions are equal iff their coefficients expand to
the same polynomials. This replaces ``sympy.simplify`` (far too slow on these expressions) by
exact, fast, targeted steps, and gives the compact textbook forms (``c12 = cos(q1 + q2)``,
``c(2-1) = cos(q2 − q1)``, LaTeX ``c_{2-1}``) with coefficients collected by the masses.

A frequency vector is normalised so that its last nonzero entry is positive (``cos`` is even,
``sin`` odd), hence ``cos(q2 − q1)`` rather than ``cos(q1 − q2)``, as in the lecture.
"""

from __future__ import annotations

from typing import Callable, Iterable, NamedTuple, Sequence

import sympy as sp

__all__ = [
    "NotTrigPolynomial",
    "TrigPoly",
    "to_trigpoly",
    "canonical",
    "is_zero",
    "compact",
    "Compact",
    "abbreviation",
    "tidy",
]

Key = tuple[int, ...]


class NotTrigPolynomial(ValueError):
    """The expression is not a trigonometric polynomial in the given angles."""


def _normalise(key: Key) -> tuple[Key, int]:
    for v in reversed(key):
        if v > 0:
            return key, 1
        if v < 0:
            return tuple(-x for x in key), -1
    return key, 0


class TrigPoly:
    """``Σ_k A_k cos(k·θ) + B_k sin(k·θ)`` over the angles ``θ`` (coefficients SymPy expressions)."""

    __slots__ = ("angles", "terms")

    def __init__(self, angles: Sequence[sp.Symbol], terms: dict[Key, list[sp.Expr]] | None = None):
        self.angles = tuple(angles)
        self.terms: dict[Key, list[sp.Expr]] = terms if terms is not None else {}

    # -------------------------------------------------------------- construction
    @classmethod
    def constant(cls, angles: Sequence[sp.Symbol], value: sp.Expr) -> "TrigPoly":
        tp = cls(angles)
        if value != 0:
            tp.terms[(0,) * len(tp.angles)] = [value, sp.S.Zero]
        return tp

    def _add(self, key: Key, a: sp.Expr, b: sp.Expr) -> None:
        key, s = _normalise(key)
        if s == 0:
            b = sp.S.Zero
        elif s < 0:
            b = -b
        if a == 0 and b == 0:
            return
        cur = self.terms.get(key)
        if cur is None:
            self.terms[key] = [a, b]
        else:
            cur[0] = cur[0] + a
            cur[1] = cur[1] + b

    # -------------------------------------------------------------- algebra
    def __add__(self, other: "TrigPoly") -> "TrigPoly":
        out = TrigPoly(self.angles, {k: list(v) for k, v in self.terms.items()})
        for k, (a, b) in other.terms.items():
            out._add(k, a, b)
        return out

    def scale(self, factor: sp.Expr) -> "TrigPoly":
        return TrigPoly(self.angles, {k: [a * factor, b * factor] for k, (a, b) in self.terms.items()})

    def __mul__(self, other: "TrigPoly") -> "TrigPoly":
        out = TrigPoly(self.angles)
        zero = (0,) * len(self.angles)
        for k1, (a1, b1) in self.terms.items():
            for k2, (a2, b2) in other.terms.items():
                if k2 == zero:
                    out._add(k1, a1 * a2, b1 * a2)
                    continue
                if k1 == zero:
                    out._add(k2, a1 * a2, a1 * b2)
                    continue
                kp = tuple(x + y for x, y in zip(k1, k2))
                km = tuple(x - y for x, y in zip(k1, k2))
                half = sp.Rational(1, 2)
                out._add(kp, half * (a1 * a2 - b1 * b2), half * (b1 * a2 + a1 * b2))
                out._add(km, half * (a1 * a2 + b1 * b2), half * (b1 * a2 - a1 * b2))
        return out

    def __pow__(self, n: int) -> "TrigPoly":
        result = TrigPoly.constant(self.angles, sp.S.One)
        base = self
        while n:
            if n & 1:
                result = result * base
            n >>= 1
            if n:
                base = base * base
        return result

    def diff(self, x: sp.Symbol) -> "TrigPoly":
        """Derivative with respect to ``x`` (an angle, a coefficient variable, or both)."""
        out = TrigPoly(self.angles)
        j = self.angles.index(x) if x in self.angles else None
        for k, (a, b) in self.terms.items():
            out._add(k, sp.diff(a, x), sp.diff(b, x))
            if j is not None and k[j] != 0:
                out._add(k, k[j] * b, -k[j] * a)
        return out

    def expanded(self) -> "TrigPoly":
        """The same form with every coefficient expanded and zero terms dropped (canonical)."""
        terms = {}
        for k, (a, b) in self.terms.items():
            a, b = sp.expand(a), sp.expand(b)
            if a != 0 or b != 0:
                terms[k] = [a, b]
        return TrigPoly(self.angles, terms)

    def is_zero(self) -> bool:
        return not self.expanded().terms

    # -------------------------------------------------------------- back to SymPy
    def argument(self, key: Key) -> sp.Expr:
        return sp.Add(*[k * t for k, t in zip(key, self.angles)])

    def to_expr(
        self,
        *,
        coef: Callable[[sp.Expr], sp.Expr] | None = None,
        cos: Callable[[Key], sp.Expr] | None = None,
        sin: Callable[[Key], sp.Expr] | None = None,
    ) -> sp.Expr:
        """``Σ coef(A_k) cos_k + coef(B_k) sin_k``; by default SymPy ``cos(k·θ)``, ``sin(k·θ)``."""
        coef = coef or sp.expand
        cos = cos or (lambda k: sp.cos(self.argument(k)))
        sin = sin or (lambda k: sp.sin(self.argument(k)))
        zero = (0,) * len(self.angles)
        parts = []
        for k in sorted(self.terms, key=lambda k: (sum(map(abs, k)), [-abs(x) for x in k])):
            a, b = self.terms[k]
            a, b = coef(a), coef(b)
            if k == zero:
                parts.append(a)
                continue
            if a != 0:
                parts.append(a * cos(k))
            if b != 0:
                parts.append(b * sin(k))
        return sp.Add(*parts)


# ---------------------------------------------------------------------- conversion
def _linear_argument(arg: sp.Expr, angles: Sequence[sp.Symbol]) -> tuple[Key, sp.Expr]:
    arg = sp.expand(arg)
    key = []
    for t in angles:
        k = sp.diff(arg, t)
        if k.free_symbols & set(angles) or not k.is_Integer:
            raise NotTrigPolynomial(f"argument {arg} is not an integer combination of {angles}")
        key.append(int(k))
    phase = sp.expand(arg - sum(k * t for k, t in zip(key, angles)))
    if phase.free_symbols & set(angles):
        raise NotTrigPolynomial(f"argument {arg} is not linear in {angles}")
    return tuple(key), phase


def to_trigpoly(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> TrigPoly:
    """Convert ``expr`` to a :class:`TrigPoly` over ``angles``.

    Sums, products and nonnegative integer powers of ``sin``/``cos`` of integer combinations of
    the angles (plus constant phases) are converted; any subexpression without trigonometric
    functions of the angles is kept as a coefficient.

    Raises
    ------
    NotTrigPolynomial
        If a trigonometric function of the angles appears in another form (``tan``, a division,
        a fractional frequency, ...).
    """
    angles = tuple(angles)
    aset = set(angles)
    cache: dict[sp.Expr, TrigPoly] = {}

    def has_trig(e: sp.Expr) -> bool:
        if not (e.free_symbols & aset):
            return False
        for f in e.atoms(sp.Function):
            if f.free_symbols & aset:
                return True
        return False

    def walk(e: sp.Expr) -> TrigPoly:
        hit = cache.get(e)
        if hit is not None:
            return hit
        if not has_trig(e):
            out = TrigPoly.constant(angles, e)
        elif e.is_Add:
            out = TrigPoly(angles)
            plain = []
            for a in e.args:
                if has_trig(a):
                    out = out + walk(a)
                else:
                    plain.append(a)
            if plain:
                out = out + TrigPoly.constant(angles, sp.Add(*plain))
        elif e.is_Mul:
            plain = []
            out = None
            for a in e.args:
                if has_trig(a):
                    w = walk(a)
                    out = w if out is None else out * w
                else:
                    plain.append(a)
            out = out.scale(sp.Mul(*plain)) if plain else out
        elif e.is_Pow:
            base, ex = e.args
            if not (ex.is_Integer and ex >= 0) or has_trig(ex):
                raise NotTrigPolynomial(f"{e} is not a polynomial power")
            out = walk(base) ** int(ex)
        elif isinstance(e, (sp.cos, sp.sin)):
            key, phase = _linear_argument(e.args[0], angles)
            out = TrigPoly(angles)
            cp, sp_ = sp.cos(phase), sp.sin(phase)
            if isinstance(e, sp.cos):  # cos(x + φ) = cos φ cos x − sin φ sin x
                out._add(key, cp, -sp_)
            else:  # sin(x + φ) = sin φ cos x + cos φ sin x
                out._add(key, sp_, cp)
        else:
            raise NotTrigPolynomial(f"cannot convert {type(e).__name__} {e}")
        cache[e] = out
        return out

    return walk(sp.sympify(expr))


# ---------------------------------------------------------------------- tidy output
def tidy(c: sp.Expr, groups: Sequence[sp.Symbol] = ()) -> sp.Expr:
    """Expand ``c``, pull common factors out, and collect the rest by the ``groups`` symbols."""
    c = sp.expand(c)
    if c == 0 or not c.is_Add:
        return c
    f = sp.factor_terms(c)
    if f.is_Mul:
        factors = [sp.collect(a, list(groups)) if a.is_Add else a for a in f.args]
        return sp.Mul(*factors)
    return sp.collect(c, list(groups)) if groups else c


def canonical(
    expr: sp.Expr,
    angles: Sequence[sp.Symbol],
    groups: Sequence[sp.Symbol] = (),
    *,
    fallback: bool = True,
) -> sp.Expr:
    """The canonical compact form of ``expr`` (see the module docstring).

    Falls back to ``sympy.trigsimp`` of the expanded expression when ``expr`` is not a
    trigonometric polynomial in ``angles`` (and ``fallback`` is true).
    """
    try:
        tp = to_trigpoly(expr, angles).expanded()
    except NotTrigPolynomial:
        if not fallback:
            raise
        return sp.trigsimp(sp.expand(expr))
    return tp.to_expr(coef=lambda c: tidy(c, groups))


def is_zero(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> bool:
    """Exact test ``expr ≡ 0`` (canonical trig form; ``sympy.simplify`` as a fallback)."""
    try:
        return to_trigpoly(expr, angles).is_zero()
    except NotTrigPolynomial:
        return sp.simplify(expr) == 0


def abbreviation(key: Key, indices: Sequence[str], kind: str = "c", *, latex: bool = False) -> str:
    """Name of ``cos(k·q)`` / ``sin(k·q)``: ``c2``, ``c12``, ``s(2-1)``, ``c(2q2+q3)`` in text;
    ``c_{2}``, ``c_{12}``, ``s_{2-1}``, ``c_{(2q_{2}+q_{3})}`` in LaTeX."""
    pos = [(k, i) for k, i in zip(key, indices) if k > 0]
    neg = [(k, i) for k, i in zip(key, indices) if k < 0]
    sep = "," if any(len(i) > 1 for i in indices) else ""
    if all(abs(k) == 1 for k, _ in pos + neg):
        body = sep.join(i for _, i in pos)
        if neg:
            body += "-" + "-".join(i for _, i in neg)
            # plain text: parentheses, so that c(2-1)*x cannot be read as c2 - 1*x
            return f"{kind}_{{{body}}}" if latex else f"{kind}({body})"
        return f"{kind}_{{{body}}}" if latex else f"{kind}{body}"
    terms = []
    for k, i in pos + neg:
        qi = f"q_{{{i}}}" if latex else f"q{i}"
        mag = "" if abs(k) == 1 else str(abs(k))
        sign = "-" if k < 0 else ("+" if terms else "")
        terms.append(f"{sign}{mag}{qi}")
    body = "".join(terms)
    return f"{kind}_{{({body})}}" if latex else f"{kind}({body})"


class Compact(NamedTuple):
    """An expression with abbreviations: ``expr`` in the abbreviation symbols (``c12``) and
    ``legend``, the map abbreviation symbol → ``cos(...)``/``sin(...)``."""

    expr: sp.Expr
    legend: dict


def compact(
    expr: sp.Expr,
    angles: Sequence[sp.Symbol],
    groups: Sequence[sp.Symbol] = (),
    *,
    indices: Sequence[str] | None = None,
    latex: bool = False,
) -> Compact:
    """``expr`` with ``cos``/``sin`` of angle sums replaced by abbreviation symbols.

    Returns the compact expression and the map abbreviation symbol → ``cos(...)``/``sin(...)``
    (a :class:`Compact`, which unpacks as that pair). Terms are collected by ``groups`` (the masses) so that ``m2*(l1**2 + 2*l1*lc2*c2 + ...)``
    appears as in the textbooks.
    """
    if indices is None:
        indices = [str(i + 1) for i in range(len(angles))]
    try:
        tp = to_trigpoly(expr, angles).expanded()
    except NotTrigPolynomial:
        return Compact(expr, {})
    legend: dict[sp.Symbol, sp.Expr] = {}

    def make(kind: str) -> Callable[[Key], sp.Expr]:
        def f(k: Key) -> sp.Expr:
            s = sp.Symbol(abbreviation(k, indices, kind, latex=latex), real=True)
            legend[s] = (sp.cos if kind == "c" else sp.sin)(tp.argument(k), evaluate=False)
            return s

        return f

    out = tp.to_expr(coef=lambda c: c, cos=make("c"), sin=make("s"))
    out = sp.expand(out)
    if groups and out.is_Add:
        out = sp.collect(out, list(groups), func=lambda c: tidy(c))
        out = sp.factor_terms(out)
    else:
        out = tidy(out)
    return Compact(out, legend)


def dependence(expr: sp.Expr, variables: Iterable[sp.Symbol]) -> tuple[sp.Symbol, ...]:
    """The ``variables`` that ``expr`` (in canonical form) depends on, in the given order."""
    fs = expr.free_symbols
    return tuple(v for v in variables if v in fs)
