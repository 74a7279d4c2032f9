"""Structure of the dynamic model: which entries of M, c, g are zero, constant, or depend on
which joint variables (the "analysis of inertial couplings" and of the gravity term).

For a simplified model the answer is exact (entries are in canonical trigonometric form, so
an entry depends on ``q_j`` iff ``q_j`` appears in it). For a model kept in raw form (large
robots), dependence is decided numerically: the entry is evaluated at random configurations
and random positive parameter values, changing one variable at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["EntryInfo", "Structure", "structure"]


@dataclass(frozen=True)
class EntryInfo:
    """One entry: ``kind`` is ``"zero"``, ``"constant"`` or ``"variable"``; ``depends_on`` the
    joint variables (names) it depends on, ``velocities`` the joint velocities (c only)."""

    name: str
    kind: str
    depends_on: tuple[str, ...] = ()
    velocities: tuple[str, ...] = ()

    @property
    def dependencies(self) -> str:
        """``"q2; qd1, qd2"``: the joint variables, then the velocities (``"-"`` for none)."""
        dep = ", ".join(self.depends_on) or "-"
        return dep + ("; " + ", ".join(self.velocities) if self.velocities else "")

    @property
    def label(self) -> str:
        """Textbook notation: ``m11(q2)``, ``m22``, ``0``."""
        if self.kind == "zero":
            return "0"
        args = self.depends_on + self.velocities
        return f"{self.name}({', '.join(args)})" if args else self.name


@dataclass(frozen=True)
class Structure:
    """Dependency report of M(q), c(q, q̇), g(q).

    Attributes
    ----------
    M : tuple of tuple of EntryInfo (n, n)
    c, g : tuple of EntryInfo (n,)
    M_diagonal, M_constant, c_zero, g_zero, g_decoupled : bool
        M has zero off-diagonal entries; M does not depend on q; c ≡ 0; g ≡ 0; each g_i depends
        on q_i at most.
    exact : bool
        True when decided symbolically, False when decided numerically (raw models).
    """

    name: str
    n: int
    M: tuple[tuple[EntryInfo, ...], ...]
    c: tuple[EntryInfo, ...]
    g: tuple[EntryInfo, ...]
    M_diagonal: bool
    M_constant: bool
    c_zero: bool
    g_zero: bool
    g_decoupled: bool
    exact: bool = True

    def entry(self, name: str) -> EntryInfo:
        """The entry called ``name`` (``"m12"``, ``"c1"``, ``"g2"``)."""
        for e in self.entries():
            if e.name == name:
                return e
        raise KeyError(name)

    def entries(self) -> list[EntryInfo]:
        """All entries in table order: M's upper triangle row by row, then c, then g."""
        out = [self.M[i][j] for i in range(self.n) for j in range(i, self.n)]
        return out + list(self.c) + list(self.g)

    def matrix_labels(self) -> list[list[str]]:
        """M as a grid of labels (``m11(q2)``, ``0``, ``m22``)."""
        return [[self.M[i][j].label if j >= i else self.M[j][i].label for j in range(self.n)]
                for i in range(self.n)]

    def summary(self) -> str:
        """One line: M diagonal / constant, c = 0, g = 0, g decoupled (yes/no each)."""
        yes = {True: "yes", False: "no"}
        return (f"M diagonal: {yes[self.M_diagonal]}; M constant: {yes[self.M_constant]}; "
                f"c = 0: {yes[self.c_zero]}; g = 0: {yes[self.g_zero]}; "
                f"g decoupled (g_i = g_i(q_i)): {yes[self.g_decoupled]}")

    def _repr_html_(self) -> str:
        """A notebook shows the text form (escaped)."""
        import html

        return f"<pre>{html.escape(str(self))}</pre>"

    def __str__(self) -> str:
        labels = self.matrix_labels()
        width = max(len(s) for row in labels for s in row)
        lines = [f"{self.name}: structure of M(q), c(q, qd), g(q)" + ("" if self.exact else " (numeric test)")]
        lines.append("M =")
        for row in labels:
            lines.append("  [ " + "  ".join(s.ljust(width) for s in row) + " ]")
        lines.append(f"{'entry':<8}{'kind':<10}depends on")
        lines += [f"{e.name:<8}{e.kind:<10}{e.dependencies}" for e in self.entries()]
        lines.append(self.summary())
        return "\n".join(lines)


def _exact_info(sym: Any, name: str, e: sp.Expr) -> EntryInfo:
    if e == 0 or sym.is_zero(e):
        return EntryInfo(name, "zero")
    fs = e.free_symbols
    deps = tuple(str(s) for s in sym.q if s in fs)
    vel = tuple(str(s) for s in sym.qd if s in fs)
    return EntryInfo(name, "variable" if deps else "constant", deps, vel)


class _Probe:
    """Numeric dependence test for raw (unsimplified) expressions: all entries in one CasADi
    function, evaluated at random points, changing one variable at a time."""

    def __init__(self, sym: Any, exprs: list, seed: int = 0, n_points: int = 3):
        import casadi as ca

        from robodyn.closed_form.numeric import to_sx

        rng = np.random.default_rng(seed)
        n = sym.n
        self.vars = list(sym.q) + list(sym.qd)
        x = ca.SX.sym("x", 2 * n)
        table = {v: x[i] for i, v in enumerate(self.vars)}
        for p in sym.params:
            table[p] = (abs(sym.values.get(p, 1.0)) or 1.0) * rng.uniform(0.5, 1.5)
        f = ca.Function("probe", [x], [to_sx(list(exprs), table)])
        pts = [rng.uniform(-np.pi, np.pi, 2 * n) for _ in range(n_points)]
        deltas = [rng.uniform(0.3, 1.0, 2 * n) for _ in range(n_points)]
        self.base = np.stack([np.asarray(f(p), float).ravel() for p in pts])  # (P, E)
        self.moved = np.empty((2 * n,) + self.base.shape)
        for j in range(2 * n):
            for k, (p, d) in enumerate(zip(pts, deltas)):
                y = p.copy()
                y[j] += d[j]
                self.moved[j, k] = np.asarray(f(y), float).ravel()
        self.n = n
        self.scale = np.zeros(self.base.shape[1])

    def set_group(self, idx: list[int]) -> None:
        """Tolerances relative to the largest value of a group of entries (M, c or g): absolute
        ones called the entries of a small (mm, mg) robot zero or constant."""
        self.scale[idx] = max(float(np.max(np.abs(self.base[:, idx]))), float(np.max(np.abs(self.moved[:, :, idx]))))

    def info(self, idx: int, name: str) -> EntryInfo:
        b = self.base[:, idx]
        scale = self.scale[idx]
        if np.all(np.abs(b) <= 1e-10 * scale) and np.all(np.abs(self.moved[:, :, idx]) <= 1e-10 * scale):
            return EntryInfo(name, "zero")
        changed = [j for j in range(2 * self.n)
                   if np.any(np.abs(self.moved[j, :, idx] - b) > 1e-9 * scale)]
        qdeps = tuple(str(self.vars[j]) for j in changed if j < self.n)
        vdeps = tuple(str(self.vars[j]) for j in changed if j >= self.n)
        return EntryInfo(name, "variable" if qdeps else "constant", qdeps, vdeps)


def structure(sym: Any) -> Structure:
    """The dependency report of a symbolic model (see :class:`Structure`).

    Parameters
    ----------
    sym : SymbolicModel or Robot or LagrangianSystem
        A robot or system is derived first (``rd.symbolic(model)``).

    Returns
    -------
    Structure

    Raises
    ------
    ModelTypeError
        ``sym`` is not a model.
    """
    from robodyn.closed_form.lagrange import as_symbolic

    sym = as_symbolic(sym, "structure")
    n = sym.n
    if sym.simplified:
        info = lambda name, e: _exact_info(sym, name, e)  # noqa: E731
    else:
        names, exprs = [], []
        for i in range(n):
            for j in range(i, n):
                names.append(f"m{i + 1}{j + 1}")
                exprs.append(sym.M[i, j])
        names += [f"c{i + 1}" for i in range(n)] + [f"g{i + 1}" for i in range(n)]
        exprs += list(sym.c) + list(sym.g)
        probe = _Probe(sym, exprs)
        nm = n * (n + 1) // 2
        for group in (range(nm), range(nm, nm + n), range(nm + n, nm + 2 * n)):
            probe.set_group(list(group))
        index = {nm: k for k, nm in enumerate(names)}
        info = lambda name, e: probe.info(index[name], name)  # noqa: E731
    M = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            M[i][j] = M[j][i] = info(f"m{i + 1}{j + 1}", sym.M[i, j])
    c = tuple(info(f"c{i + 1}", sym.c[i]) for i in range(n))
    g = tuple(info(f"g{i + 1}", sym.g[i]) for i in range(n))
    qn = [str(s) for s in sym.q]
    return Structure(
        name=sym.name, n=n, M=tuple(tuple(r) for r in M), c=c, g=g,
        M_diagonal=all(M[i][j].kind == "zero" for i in range(n) for j in range(i + 1, n)),
        M_constant=all(M[i][j].kind != "variable" for i in range(n) for j in range(n)),
        c_zero=all(e.kind == "zero" for e in c),
        g_zero=all(e.kind == "zero" for e in g),
        g_decoupled=all(set(e.depends_on) <= {qn[i]} for i, e in enumerate(g)),
        exact=bool(sym.simplified),
    )
