"""robodyn's results laid out as report sections (robodyn.report.results)."""

from __future__ import annotations

import sympy as sp

from robodyn import models
from robodyn.closed_form.printing import model_listing
from robodyn.models.closed_chains import parallelogram
from robodyn.report import Formula, Paragraph, Preformatted, Report, Table
from robodyn.report.results import add_conditions, add_listing, add_structure, conditions_title, structure_title
from tests.closed_form._helpers import rs


def test_listing_as_formulas_reads_like_the_models_text():
    sym = rs.symbolic(models.planar_2r())
    r = Report("r")
    add_listing(r.section("closed form"), model_listing(sym))
    blocks = r.sections[0].blocks
    assert [type(b) for b in blocks[:3]] == [Paragraph, Paragraph, Paragraph]
    formulas = [b for b in blocks if isinstance(b, Formula)]
    assert len(formulas) == 3 + 2 + 2  # m11, m12, m22, c[1], c[2], g[1], g[2]
    # the text lines are those of sym.text(), indented like a section
    expected = ["  " + line for line in sym.text().split("\n")]
    assert r.text().split("\n")[3:] == expected
    m11 = formulas[0]
    assert m11.lhs == sp.Symbol("m11") and m11.names[m11.lhs] == "m_{11}"
    assert m11.latex().startswith("m_{11} = I_{1} + I_{2} + l_{c1}^{2} m_{1}")
    c1 = formulas[3]  # the vector entry c[1] and the abbreviation c1 = cos(q1) do not collide in LaTeX
    assert c1.latex().startswith(r"[c]_{1} = - l_{1} l_{c2} m_{2} \dot{q}_{2} s_{2}")
    assert "c_{12}" in formulas[5].latex()


def test_structure_section():
    st = rs.symbolic(models.planar_2r()).structure()
    r = Report("r")
    section = add_structure(r.section(structure_title(st)), st)
    assert section.title == "planar_2r: structure of M(q), c(q, qd), g(q)"
    pre, table, summary = section.blocks
    assert isinstance(pre, Preformatted) and pre.text == "M =\n  [ m11(q2)  m12(q2) ]\n  [ m12(q2)  m22     ]"
    assert isinstance(table, Table) and table.header == ("entry", "kind", "depends on")
    assert table.rows[3] == ("c1", "variable", "q2; qd1, qd2") and len(table.rows) == 7
    assert summary.text == st.summary()
    raw = rs.symbolic(models.planar_2r(), simplify=False).structure()
    assert structure_title(raw).endswith("(numeric test)")


def test_conditions_sections():
    psym = rs.symbolic(parallelogram())
    res = rs.structural_conditions(psym, "M_diagonal")
    ver = res.verification  # computed with the result, shown by str() and the report
    assert ver.checked and ver.structure.M_diagonal and ver.text() in str(res)
    assert res.verify() == (ver.checked, res.verify().structure) and res.verify().text() == ver.text()
    r = Report("r")
    section = add_conditions(r.section(conditions_title(res)), res)
    assert section.title == "parallelogram: conditions for M_diagonal"
    texts = [b.text() if isinstance(b, Formula) else b.text for b in section.blocks]
    assert texts == ["l1*lc4*m4 = l2*lc3*m3", "solved: lc3 = l1*lc4*m4/(l2*m3)", ver.text()]
    assert section.blocks[1].latex() == r"l_{c3} = \frac{l_{1} l_{c4} m_{4}}{l_{2} m_{3}}"
    always = rs.structural_conditions(psym, "gravity_decoupled")
    s2 = add_conditions(r.section(conditions_title(always)), always)
    assert [b.text for b in s2.blocks] == ["always holds (no condition)"]
    never = rs.structural_conditions(rs.symbolic(models.cartesian_2p()), "gravity_free")
    s3 = add_conditions(r.section(conditions_title(never)), never)
    assert s3.blocks[0].text == "impossible (m1 + m2 is always positive, so it cannot vanish)"
    comp = rs.structural_conditions(rs.symbolic(models.planar_2r()), "gravity_component_zero", component=1)
    assert conditions_title(comp) == "planar_2r: conditions for gravity_component_zero component=1"
