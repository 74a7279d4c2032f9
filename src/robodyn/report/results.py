"""robodyn's results as report sections: a symbolic model's listing (formulas), a structure
table, structural conditions. Each function takes results that are already computed and only
lays them out (nothing here derives, solves or evaluates)."""

from __future__ import annotations

from typing import Any

from robodyn.report.document import Section

__all__ = ["add_listing", "add_structure", "add_conditions", "structure_title", "conditions_title"]


def add_listing(section: Section, listing: Any) -> Section:
    """Append a model listing (:func:`robodyn.closed_form.printing.model_listing`) to ``section``:
    the head line and the parameters as paragraphs, each term's heading, its entries as formulas
    (``m11 = ...`` with LaTeX names for HTML and Markdown), and the abbreviations."""
    import sympy as sp

    section.paragraph(listing.head)
    if listing.parameters:
        section.paragraph("parameters: " + ", ".join(str(p) for p in listing.parameters))
    for title, entries in listing.groups:
        section.paragraph(title + ":")
        for e in entries:
            lhs = sp.Symbol(e.name)
            section.formula(e.expr, lhs=lhs, names={**listing.latex_names, lhs: e.latex_name})
    if listing.legend:
        section.paragraph(listing.legend_text())
    return section


def structure_title(st: Any) -> str:
    """``"<name>: structure of M(q), c(q, qd), g(q)"`` (and whether it was a numeric test)."""
    return f"{st.name}: structure of M(q), c(q, qd), g(q)" + ("" if st.exact else " (numeric test)")


def add_structure(section: Section, st: Any) -> Section:
    """Append a :class:`robodyn.closed_form.structure.Structure` to ``section``: the M pattern,
    the table of entries (kind, dependencies) and the summary line (title it with
    :func:`structure_title`)."""
    labels = st.matrix_labels()
    width = max(len(s) for row in labels for s in row)
    section.preformatted("M =\n" + "\n".join("  [ " + "  ".join(s.ljust(width) for s in row) + " ]" for row in labels))
    section.table(("entry", "kind", "depends on"), [(e.name, e.kind, e.dependencies) for e in st.entries()])
    section.paragraph(st.summary())
    return section


def conditions_title(res: Any) -> str:
    """``"<name>: conditions for <goal>"`` (with the goal's options)."""
    head = f"{res.model.name}: conditions for {res.goal}"
    if res.options:
        head += " " + ", ".join(f"{k}={v}" for k, v in res.options.items())
    return head


def add_conditions(section: Section, res: Any) -> Section:
    """Append a :class:`robodyn.closed_form.conditions.ConditionResult` to ``section`` (title it
    with :func:`conditions_title`): whether it always holds or is impossible, the relations and
    solutions as formulas, rejected solutions, and the result's ``verification`` (the solution
    checked by substitution) when it has one."""
    import sympy as sp

    names = dict(getattr(res.model, "latex_names", {}))
    if res.always:
        section.paragraph("always holds (no condition)")
        return section
    if not res.possible:
        section.paragraph(f"impossible ({res.reason})")
    for r in res.relations:
        section.formula(sp.Eq(r.lhs, r.rhs, evaluate=False), names=names)
    if not res.possible and not res.relations:
        for c in res.coefficients:
            section.formula(sp.Eq(c, 0, evaluate=False), names=names)
    for sol in res.solutions[:3] if res.possible else ():
        for k, v in sol.items():
            section.formula(sp.Eq(k, v, evaluate=False), names=names, label="solved:")
    for sol, why in res.rejected[:3]:
        section.paragraph("rejected: " + ", ".join(f"{k} = {sp.sstr(v)}" for k, v in sol.items()) + f" ({why})")
    if res.verification is not None:
        section.paragraph(res.verification.text())
    return section
