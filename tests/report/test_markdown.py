"""The Markdown renderer."""

from __future__ import annotations

import base64

from robodyn.report.markdown import escape
from tests.report._sample import sample_report, tiny_png


def test_markdown_content():
    md = sample_report().markdown()
    parts = md.split("\n\n")
    assert parts[0] == r"# Pendulum & friends \<test\>"
    assert parts[1] == "An untitled section: no heading, no indent."
    assert parts[2] == r"## Model of a\_pendulum \| one link"
    assert parts[3] == "Energy T = ½ m lc² q̇² (SI units).  \nSecond line with \\*stars\\* and \\[brackets\\]."
    assert parts[4] == "```text\n  aligned  text\n    <kept> & verbatim\n```"
    assert parts[5] == r"*State \| torque*"
    assert parts[6] == "\n".join([r"| joint | q \[rad\] | tau \[N·m\] |", "|---|---:|---:|",
                                  "| 1 | 0.3 | -12.5 |", "| 2 | 1 |  |"])
    assert parts[7] == "$$\nT = \\frac{l_{c1}^{2} m_{1} \\dot{q}_{1}^{2}}{2}\n$$"
    assert parts[8] == "solved:" and parts[9] == "$$\ng_{1} = 9.81 l_{c1} m_{1} \\cos{\\left(q_{1} \\right)}\n$$"
    assert parts[10].startswith("$$\nM = \\left[\\begin{matrix}m_{1} & 0")
    assert parts[11] == "$$\n\\tau = M(q)\\,\\ddot{q} + c + g\n$$"
    alt, _, rest = parts[12].partition("](data:image/png;base64,")
    assert alt == "![a one-pixel figure" and base64.b64decode(rest[:-1]) == tiny_png()
    assert md.endswith(")\n") and len(parts) == 13


def test_escape_and_fences():
    assert escape("a_b*c [d] |e| #f `g` <h> $i$ \\") == r"a\_b\*c \[d\] \|e\| \#f \`g\` \<h\> \$i\$ \\"
    from robodyn.report import Report

    r = Report("t")
    r.section("s").preformatted("```python\nx = 1\n```")
    assert "````text\n```python\nx = 1\n```\n````" in r.markdown()
