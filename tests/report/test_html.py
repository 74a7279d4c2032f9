"""The HTML renderer: one self-contained, well-formed page; formulas as MathML."""

from __future__ import annotations

import base64
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import pytest

from robodyn.report.html import mathml_name
from tests.report._sample import sample_report, tiny_png


@pytest.fixture(scope="module")
def page():
    return sample_report().html()


def _tree(page):
    assert page.startswith("<!DOCTYPE html>\n")
    return ET.fromstring(page.split("\n", 1)[1])  # well-formed XML (raises otherwise)


def test_html_is_well_formed_and_self_contained(page):
    root = _tree(page)
    assert root.tag == "html" and root.find("head/meta").get("charset") == "utf-8"
    # nothing is fetched: no URL of any scheme, no scripts or stylesheets to load
    assert not re.search(r"(https?|ftp)://|//[a-z]", page)
    assert root.find(".//script") is None and root.find(".//link") is None
    for el in root.iter():
        for attr in ("src", "href"):
            if el.get(attr) is not None:
                assert el.get(attr).startswith("data:"), (el.tag, el.get(attr)[:40])

    class Tags(HTMLParser):  # the browser's view: every element opened is closed
        def __init__(self):
            super().__init__()
            self.stack = []

        def handle_starttag(self, tag, attrs):
            assert tag not in ("meta", "br", "img"), f"<{tag}> is not self-closed"
            self.stack.append(tag)

        def handle_startendtag(self, tag, attrs):
            assert tag in ("meta", "br", "img"), tag

        def handle_endtag(self, tag):
            assert self.stack.pop() == tag

    parser = Tags()
    parser.feed(page)
    assert parser.stack == []


def test_html_content(page):
    root = _tree(page)
    assert root.findtext("head/title") == root.findtext("body/h1") == "Pendulum & friends <test>"
    sections = root.findall("body/section")
    assert len(sections) == 2 and sections[0].find("h2") is None
    assert sections[1].findtext("h2") == "Model of a_pendulum | one link"
    p = sections[1].find("p")
    assert "".join(p.itertext()) == "Energy T = ½ m lc² q̇² (SI units).Second line with *stars* and [brackets]."
    assert sections[1].findtext("pre") == "  aligned  text\n    <kept> & verbatim"
    table = sections[1].find("table")
    assert table.findtext("caption") == "State | torque"
    assert [th.text for th in table.iter("th")] == ["joint", "q [rad]", "tau [N·m]"]
    rows = [[td.text or "" for td in tr.iter("td")] for tr in table.find("tbody")]
    assert rows == [["1", "0.3", "-12.5"], ["2", "1", ""]]
    assert [td.get("class") for td in table.find("tbody")[0]] == [None, "num", "num"]
    fig = sections[1].find("figure")
    src = fig.find("img").get("src")
    assert base64.b64decode(src.split(",", 1)[1]) == tiny_png() and fig.findtext("figcaption") == "a one-pixel figure"


def test_formulas_are_presentation_mathml(page):
    root = _tree(page)
    divs = root.findall(".//div[@class='formula']")
    assert len(divs) == 4
    maths = [d.find("math") for d in divs[:3]]
    assert all(m is not None and m.get("display") == "block" for m in maths)
    # T = m1 lc1^2 qd1^2 / 2 with the LaTeX names: l with subscript c1, q-dot with subscript 1
    subs = {(s[0].text, s[1].text) for s in maths[0].iter("msub")}
    assert {("l", "c1"), ("m", "1"), ("q\u0307", "1")} <= subs
    assert maths[0].find("mrow/mi").text == "T" and maths[0].find("mrow/mo").text == "="
    assert "".join(divs[1].find("span").itertext()) == "solved:"
    assert maths[2].find(".//mtable") is not None  # the matrix
    assert divs[3].find("code").text == r"\tau = M(q)\,\ddot{q} + c + g"  # a LaTeX string stays text
    assert "&InvisibleTimes;" not in page and "&#x2062;" in page  # numeric references only (valid XML)


@pytest.mark.parametrize("latex, name", [
    ("l_{c1}", "l_c1"), ("m_{1}", "m_1"), (r"\dot{q}_{2}", "q\u0307_2"), (r"\ddot{q}_{1}", "q\u0308_1"),
    ("I_{c1,zz}", "I_c1,zz"), ("c_{(2q_{2}+q_{3})}", "c_(2q2+q3)"), ("[c]_{1}", "[c]_1"), ("g0", "g0"),
])
def test_mathml_names(latex, name):
    assert mathml_name(latex) == name


def test_html_lists_the_sections_when_there_are_more_than_two():
    from robodyn.report import Report

    r = Report("three")
    for title in ("a <1>", "b", "c"):
        r.section(title).paragraph("x")
    r.section().paragraph("untitled: not listed")
    root = ET.fromstring(r.html().split("\n", 1)[1])
    links = root.findall("body/nav/ol/li/a")
    assert [(a.get("href"), a.text) for a in links] == [("#s1", "a <1>"), ("#s2", "b"), ("#s3", "c")]
    assert [s.get("id") for s in root.findall("body/section")] == ["s1", "s2", "s3", "s4"]
    two = Report("two")
    two.section("a")
    two.section("b")
    assert "<nav>" not in two.html()
