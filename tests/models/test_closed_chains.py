"""The parallelogram arm (robodyn.models.closed_chains) against the lecture's closed form."""

from __future__ import annotations

import pytest
import sympy as sp

from robodyn.errors import DescriptionError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs, same_matrix, syms

cos, sin = sp.cos, sp.sin


def test_parallelogram_textbook():
    sym = rs.symbolic(parallelogram())
    s = syms(sym)
    m1, m2, m3, m4, l1, l2, g0 = (s[k] for k in "m1 m2 m3 m4 l1 l2 g0".split())
    lc1, lc2, lc3, lc4 = (s[f"lc{i}"] for i in range(1, 5))
    I1, I2, I3, I4 = (s[f"I{i}"] for i in range(1, 5))
    q1, q2 = s["q1"], s["q2"]
    c21 = cos(q2 - q1)
    M = sp.Matrix([
        [I1 + m1 * lc1**2 + I3 + m3 * lc3**2 + m4 * l1**2, (m3 * l2 * lc3 - m4 * l1 * lc4) * c21],
        [(m3 * l2 * lc3 - m4 * l1 * lc4) * c21, I2 + m2 * lc2**2 + I4 + m4 * lc4**2 + m3 * l2**2],
    ])
    g = sp.Matrix([g0 * (m1 * lc1 + m3 * lc3 + m4 * l1) * cos(q1), g0 * (m2 * lc2 + m3 * l2 - m4 * lc4) * cos(q2)])
    assert same_matrix(sym.M, M, sym.q)
    assert same_matrix(sym.g, g, sym.q)
    T3 = m3 * (l2**2 * s["qd2"]**2 + lc3**2 * s["qd1"]**2 + 2 * l2 * lc3 * c21 * s["qd1"] * s["qd2"]) / 2 + I3 * s["qd1"]**2 / 2
    assert sp.expand(T3).has(I3)
    assert "c(2-1)" in sym.text() and "c2-1" not in sym.text()
    assert "c_{2-1}" in sym.latex()


def test_parallelogram_numeric_keywords_fold_numbers():
    sys_ = parallelogram(m3=1.0, l2=0.5)
    sym = rs.symbolic(sys_)
    names = {str(p) for p in sym.params}
    assert "m3" not in names and "l2" not in names and "m4" in names
    num = rs.symbolic(parallelogram(), params="numeric")
    assert num.params == ()



@pytest.mark.parametrize("kw, msg", [
    (dict(m5=1.0), "model 'parallelogram': unknown parameter 'm5' (parameters: m1, m2, m3, m4, l1, l2,"),
    (dict(m1="heavy"), "model 'parallelogram': parameter 'm1' must be a finite number, got 'heavy'"),
    (dict(l1=float("nan")), "model 'parallelogram': parameter 'l1' must be a finite number, got nan"),
    (dict(lc1=True), "model 'parallelogram': parameter 'lc1' must be a finite number, got True"),
    (dict(m2=-1.0), "system 'parallelogram' body link2 field 'mass': the mass must be positive, got -1"),
])
def test_parallelogram_parameter_errors(kw, msg):
    with pytest.raises(DescriptionError) as exc:
        parallelogram(**kw)
    assert msg in str(exc.value)
