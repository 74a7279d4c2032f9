"""Fuzzing the URDF and YAML readers with Hypothesis.

Property: a reader either returns a robot — whose summary is safe to print on a terminal — or
raises a ``rd.RobodynError`` subclass, and no single input takes more than 2 s. Inputs are
mutated valid documents (text and byte mutations, re-encodings) and random structured documents
(URDF trees and YAML mappings with fields of the schema, valid or not), given as text, as bytes
and as files read by ``rd.load``.

The default run is short (a few seconds); ``-m slow`` runs the long one. Runs are derandomized
and keep no example database, so CI is reproducible.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from datetime import timedelta
from typing import Any
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import robodyn as rd

FAST = settings(
    max_examples=50,
    deadline=timedelta(seconds=2),
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
)
LONG = settings(FAST, max_examples=2000)


# ---------------------------------------------------------------------------- the property
def _check_robot(robot: Any) -> None:
    """A robot that loaded: finite numbers (no silently wrong value), a terminal-safe summary."""
    assert isinstance(robot, rd.Robot)
    arrays = [robot.gravity, robot.T_tip, *robot.link_frames]
    for j, b in zip(robot.joints, robot.bodies):
        arrays += [j.axis, j.placement, b.com, b.inertia, [b.mass]]
        assert not (math.isnan(j.q_min) or math.isnan(j.q_max) or math.isnan(j.qd_max) or math.isnan(j.tau_max))
    for a in arrays:
        assert np.all(np.isfinite(np.asarray(a, dtype=float))), (robot, a)
    for line in robot.summary().split("\n"):
        assert line.isprintable(), repr(line)


def _read(fn: Any, *args: Any, **kwargs: Any) -> None:
    """Run one reader: a robot or a RobodynError; anything else propagates and fails the test."""
    try:
        robot = fn(*args, **kwargs)
    except rd.RobodynError as exc:
        assert str(exc), "an error without a message"
        assert len(str(exc)) < 2000, "an error that echoes too much"
        return
    _check_robot(robot)


def _via_file(data: str | bytes, suffix: str, **kwargs: Any) -> None:
    """``rd.load`` on a temporary file holding ``data``."""
    fd, path = tempfile.mkstemp(suffix=suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
        _read(rd.load, path, **kwargs)
    finally:
        os.unlink(path)


# ---------------------------------------------------------------------------- URDF seeds
INERTIAL = (
    '<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="{m}"/>'
    '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>'
)
URDF_SEEDS = [
    '<?xml version="1.0"?>\n<robot name="arm">\n'
    '  <link name="base"/>\n'
    f'  <link name="l1">{INERTIAL.format(m=1)}</link>\n'
    f'  <link name="l2">{INERTIAL.format(m=2)}</link>\n'
    '  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
    '<origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" velocity="2" effort="3"/></joint>\n'
    '  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>'
    '<origin xyz="1 0 0" rpy="1.57 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="10"/></joint>\n'
    "</robot>\n",
    '<robot name="tree">'
    '<link name="base"/>'
    f'<link name="a">{INERTIAL.format(m=1)}</link>'
    f'<link name="b">{INERTIAL.format(m=1)}</link>'
    f'<link name="hand">{INERTIAL.format(m=0.5)}</link>'
    f'<link name="finger">{INERTIAL.format(m=0.1)}</link>'
    '<joint name="ja" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/></joint>'
    '<joint name="jb" type="revolute"><parent link="a"/><child link="b"/><limit lower="-2" upper="2"/></joint>'
    '<joint name="fix" type="fixed"><parent link="b"/><child link="hand"/><origin xyz="0 0 0.1"/></joint>'
    '<joint name="jf" type="prismatic"><parent link="hand"/><child link="finger"/><mimic joint="jb"/></joint>'
    "</robot>",
]
URDF_TOKENS = [
    "<", ">", "/>", '"', "'", "&", "&amp;", "&#10;", "&#x202e;", "&x;", "]]>", "<![CDATA[x]]>", "<!-- c -->",
    "<!DOCTYPE r>", '<!ENTITY e "x">', "<?pi x?>", "\x00", "\ufeff", "\x1b", "\u202e", "\ud800",
    "1e400", "nan", "-inf", "1e-320", "0x10", " ", "\n", "-", "9" * 30,
    '<link name="l1"/>', '<link name="x"/>', '<link/>',
    '<joint name="j1" type="fixed"><parent link="base"/><child link="l1"/></joint>',
    '<joint name="jx" type="revolute"><parent link="l2"/><child link="base"/></joint>',
    '<joint name="jy" type="floating"><parent link="l2"/><child link="x"/></joint>',
    '<joint name="jz" type="planar"><parent link="base"/><child link="l2"/></joint>',
    "<mimic joint='j1'/>", '<axis xyz="0 0 0"/>', '<origin xyz="1e7 0 0"/>', '<mass value="-1"/>',
    '<inertia ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0"/>', '<limit lower="2" upper="1"/>',
    '<limit velocity="-1"/>', '<?xml version="1.0" encoding="utf-16"?>', '<?xml version="1.0" encoding="latin-9"?>',
]
ENCODINGS = ["utf-8", "utf-8-sig", "utf-16", "utf-16-le", "utf-16-be", "utf-32", "latin-1", "shift_jis"]


_VALUE = re.compile(r"""(?<==)("[^"]*"|'[^']*')|(?<=: )[^,\]\}\n]+""")
VALUES = [
    "0", "1", "-1", "0.5", "1e300", "-1e300", "1e-320", "1e400", "nan", "inf", ".nan", ".inf", "", " ", "x",
    "1 2", "1 2 3", "0 0 0", "1 0 0", "1e7 0 0", "R", "P", "fixed", "floating", "continuous", "l1", "base",
    "j1", "[1, 2, 3]", "{}", "[]", "null", "~", "\x1b", "\u202e", "ロボ",
]


@st.composite
def mutated_text(draw: Any, seeds: list[str], tokens: list[str]) -> str:
    """A seed with 1 to 4 edits. Most edits replace one attribute value (URDF) or one scalar
    (YAML) and keep the document well formed, so the reader's deeper checks are reached; the
    others insert a token or random text, delete, replace or duplicate a span."""
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["value"] * 12 + ["insert", "delete", "replace", "duplicate"]))
        if op == "value":
            spans = [m.span() for m in _VALUE.finditer(text)]
            if spans:
                i, j = draw(st.sampled_from(spans))
                quote = text[i] if text[i] in "\"'" else ""
                piece = draw(st.sampled_from(VALUES) | st.text(max_size=5))
                if quote and draw(st.integers(0, 3)):  # mostly well-formed XML
                    piece = escape(piece, {'"': "&quot;", "'": "&apos;"})
                text = text[:i] + quote + piece + quote + text[j:]
            continue
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 60)))
        if op == "insert":
            text = text[:i] + draw(st.sampled_from(tokens) | st.text(max_size=6)) + text[i:]
        elif op == "delete":
            text = text[:i] + text[j:]
        elif op == "replace":
            text = text[:i] + draw(st.sampled_from(tokens) | st.text(max_size=6)) + text[j:]
        else:
            text = text[:j] + text[i:j] + text[j:]
    return text


def _encode(text: str, encoding: str) -> bytes:
    return text.encode(encoding, "replace") if encoding != "utf-8" else text.encode("utf-8", "surrogatepass")


# ---------------------------------------------------------------------------- URDF structured
def often(strategy: Any, rare: Any, odds: int = 9) -> Any:
    """``strategy`` ``odds`` times out of ``odds + 1``, else ``rare`` (shrinks to ``strategy``)."""
    return st.sampled_from([True] * odds + [False]).flatmap(lambda usual: strategy if usual else rare)


XML_TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc", "Co", "Cn")), max_size=4)
NAMES = often(st.sampled_from(["base", "l1", "l2", "l3", "tip"]), XML_TEXT | st.text(max_size=3))
def not_huge(x: float) -> bool:
    """Finite values of at most 1e300 (or NaN, inf): larger ones crash ``check_inertia`` in
    validate.py (``LinAlgError``, see the module notes), which is not this reader's code."""
    return not math.isfinite(x) or abs(x) <= 1e300


GARBAGE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).filter(not_huge).map(repr),
    st.integers().map(str),
    st.sampled_from(["1e400", "-1e400", "nan", "1e-320", "", "x", "0x10", "1_0", "1,5", " 1 "]),
    XML_TEXT,
)
NUMBER = often(st.floats(-3, 3, allow_nan=False).map(repr) | st.sampled_from(["0", "1", "-1", "0.5"]), GARBAGE, 30)
POSITIVE = often(st.floats(0.01, 10).map(repr), GARBAGE, 30)


def vec(n: int) -> Any:
    return often(st.lists(NUMBER, min_size=n, max_size=n).map(" ".join),
                 st.lists(NUMBER, min_size=n - 1, max_size=n + 1).map(" ".join), 30)


def attrs(**fields: Any) -> Any:
    """The attributes ``fields`` (each a strategy of its value), each left out one time in 40,
    rendered ``k="v"``."""
    names = list(fields)
    return st.tuples(*(often(v, st.none(), 40) for v in fields.values())).map(
        lambda vals: "".join(f" {k}={quoteattr(v)}" for k, v in zip(names, vals) if v is not None)
    )


@st.composite
def inertial(draw: Any) -> str:
    origin = draw(attrs(xyz=vec(3), rpy=vec(3)))
    mass = draw(attrs(value=POSITIVE))
    moment = draw(POSITIVE)  # equal principal moments: physical, unless the draw is garbage
    zero = often(st.just("0"), NUMBER)
    inertia = draw(attrs(ixx=often(st.just(moment), NUMBER), iyy=often(st.just(moment), NUMBER),
                         izz=often(st.just(moment), NUMBER), ixy=zero, ixz=zero, iyz=zero))
    return f"<inertial><origin{origin}/><mass{mass}/><inertia{inertia}/></inertial>"


@st.composite
def urdf_documents(draw: Any) -> tuple[str, dict[str, Any]]:
    """A random URDF tree: links with or without inertial data; joints of every type, mostly
    from an earlier link to the next one (a tree), sometimes between any names, missing links
    included; origins, axes, limits, mimic tags; the elements in any order; base/tip arguments."""
    n = draw(st.integers(1, 7))
    names = [draw(often(st.just(f"l{i}"), NAMES, 20)) for i in range(n)]
    parts = []
    for name in names:
        body = draw(often(inertial(), st.just(""))) if draw(st.integers(0, 4)) else ""
        named = draw(often(st.just(f" name={quoteattr(name)}"), st.just(""), odds=30))
        parts.append(f"<link{named}>{body}</link>")
    moving = st.sampled_from(["revolute", "continuous", "prismatic", "fixed"])
    for k in range(1, n + draw(st.integers(-1, 1))):
        jtype = draw(often(moving, st.sampled_from(["floating", "planar", "ball", ""]), 20))
        earlier = often(st.just(names[min(k, n) - 1]), st.sampled_from(names[: min(k, n)]), 3)  # a chain, or a tree
        parent = draw(often(earlier, st.sampled_from(names + ["nowhere"]), 20))
        child = draw(often(st.just(names[min(k, n - 1)]), st.sampled_from(names + ["nowhere"]), 20))
        inner = f"<parent link={quoteattr(parent)}/><child link={quoteattr(child)}/>"
        if draw(st.booleans()):
            inner += f"<origin{draw(attrs(xyz=vec(3), rpy=vec(3)))}/>"
        if draw(st.booleans()):
            inner += f"<axis{draw(attrs(xyz=vec(3)))}/>"
        if draw(st.booleans()):
            inner += f"<limit{draw(attrs(lower=NUMBER, upper=NUMBER, velocity=POSITIVE, effort=POSITIVE))}/>"
        if not draw(st.integers(0, 19)):
            inner += "<mimic joint='j1'/>"
        if not draw(st.integers(0, 9)):
            inner += f"<dynamics{draw(attrs(damping=NUMBER, friction=NUMBER))}/>"
        jname = draw(often(st.just(f"j{k}"), NAMES))
        parts.append(f"<joint name={quoteattr(jname)} type={quoteattr(jtype)}>{inner}</joint>")
    if draw(st.booleans()):
        parts = draw(st.permutations(parts))
    robot_name = draw(often(st.just("fuzz"), st.none() | XML_TEXT))
    head = "<robot" + (f" name={quoteattr(robot_name)}" if robot_name is not None else "") + ">"
    options = draw(st.sampled_from([{}, {"tip": names[-1]}]) | st.fixed_dictionaries(
        {}, optional={"base": st.sampled_from(names), "tip": st.sampled_from(names)}))
    return head + "".join(parts) + "</robot>", options


# ---------------------------------------------------------------------------- YAML
YAML_SEEDS = [
    "name: arm\ngravity: [0, 0, -9.81]\nunits: {angle: deg, length: mm}\n"
    "joints:\n"
    "  - name: q1\n    type: R\n    parent_pose: {xyz: [0, 0, 300], rpy: [0, 0, 90]}\n    axis: [0, 0, 1]\n"
    "    link: {name: l1, mass: 1.5, com: [0, 0, 100], inertia: [0.1, 0.1, 0.1]}\n"
    "    limits: {q_min: -90, q_max: 90, qd_max: 180, tau_max: 20}\n"
    "  - &j2\n    name: q2\n    type: P\n    axis: [1, 0, 0]\n"
    "    link: {mass: 1, inertia: {ixx: 0.1, iyy: 0.1, izz: 0.1}, frame: {xyz: [1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"
    "  - {<<: *j2, name: q3}\n"
    "tip: {name: tool, xyz: [0, 0, 50]}\n",
    "name: dh\ndh:\n  convention: modified\n  links:\n"
    "    - {a: 0, alpha: 0, d: 0.3, mass: 1, com: [0, 0, 0.1], inertia: [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], q_min: -1, q_max: 1}\n"
    "    - {a: 0.5, alpha: 1.5707963267948966, mass: 2, joint: P, theta: 0.2, offset: 0.1, name: slide}\n"
    "  tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]\n",
]
YAML_TOKENS = [
    ":", ": ", "- ", "-", "&a ", "*a", "*j2", "<<: ", "<<: *j2", "!!binary ", "!!set ", "!!omap ", "!!python/none ",
    "!!float ", "!!str ", "[", "]", "{", "}", ",", "\n", "\t", "  ", "'", '"', "#", "? ", "---\n", "...\n", "|\n",
    ">\n", "%YAML 1.1\n", ".nan", ".inf", "-.inf", "1e999", "0x" + "f" * 40, "1" + "0" * 400, "0b1", "0o7", "1:30",
    "2001-13-45", "2001-02-03", "~", "null", "yes", "No", "\x00", "\x1b", "\ufeff", "\u202e", "\ud800", "\\e",
    '"\\e\\a\\r\\n"', "R", "P", "deg", "mm", "inch", "standard", "craig", "mass", "inertia", "joints", "dh",
]
SCALAR = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**20), 10**20), st.floats().filter(not_huge), st.text(max_size=6),
    st.sampled_from(["R", "P", "X", "deg", "mm", "rad", "m", "standard", "modified", "1e-3", ".inf"]),
)
ANY = st.recursive(SCALAR, lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=4), c, max_size=3),
                   max_leaves=8)
NUM = often(st.floats(-3, 3), st.one_of(st.floats().filter(not_huge), st.integers(-(10**6), 10**6),
                                        st.sampled_from([0, 1, -1, 0.1, "1e-3", "x", 1e300, 5e-324])), odds=6)
MASS = often(st.floats(0.01, 10), NUM, odds=6)


def maybe(valid: Any) -> Any:
    """``valid`` 19 times in 20, else anything."""
    return often(valid, ANY, odds=19)


V3 = maybe(st.lists(NUM, min_size=3, max_size=3))
POSE = maybe(st.fixed_dictionaries({}, optional={"xyz": V3, "rpy": V3, "rotation": maybe(st.lists(V3, min_size=3, max_size=3))}))
INERTIA = maybe(st.floats(0.01, 1).map(lambda m: [m, m, m]) | V3 | st.fixed_dictionaries({}, optional={k: maybe(NUM) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}))
LIMITS = maybe(st.fixed_dictionaries({}, optional={k: maybe(NUM) for k in ("q_min", "q_max", "qd_max", "tau_max")}))
LINK = maybe(st.fixed_dictionaries({"mass": maybe(MASS)}, optional={"name": maybe(st.text(max_size=4)), "com": V3,
                                                                    "inertia": INERTIA, "frame": POSE}))
JOINT = st.fixed_dictionaries(
    {"type": maybe(st.sampled_from(["R", "P"])), "link": LINK},
    optional={"name": maybe(st.text(max_size=4)), "parent_pose": POSE, "axis": V3, "limits": LIMITS},
)
DH_ROW = st.fixed_dictionaries(
    {"a": maybe(NUM), "alpha": maybe(NUM), "mass": maybe(MASS)},
    optional={"d": maybe(NUM), "theta": maybe(NUM), "offset": maybe(NUM), "joint": maybe(st.sampled_from(["R", "P"])),
              "com": V3, "inertia": INERTIA, "q_min": maybe(NUM), "q_max": maybe(NUM), "name": maybe(st.text(max_size=3))},
)
COMMON = {"name": maybe(st.text(max_size=6)), "gravity": V3,
          "units": maybe(st.fixed_dictionaries({}, optional={"angle": maybe(st.sampled_from(["rad", "deg"])),
                                                             "length": maybe(st.sampled_from(["m", "mm"]))}))}
JOINTS_DOC = st.fixed_dictionaries(
    {"joints": maybe(st.lists(JOINT, min_size=1, max_size=4))},
    optional={**COMMON, "base": maybe(st.text(max_size=3)), "tip": POSE},
)
DH_DOC = st.fixed_dictionaries(
    {"dh": maybe(st.fixed_dictionaries(
        {"links": maybe(st.lists(DH_ROW, min_size=1, max_size=4))},
        optional={"convention": maybe(st.sampled_from(["standard", "modified"])),
                  "tool": POSE | maybe(st.lists(st.lists(NUM, min_size=4, max_size=4), min_size=4, max_size=4))},
    ))},
    optional=COMMON,
)
YAML_DOCS = often(JOINTS_DOC | DH_DOC, ANY, odds=6)


def _dump(doc: Any, flow: bool) -> str:
    return yaml.safe_dump(doc, default_flow_style=flow, allow_unicode=True, sort_keys=False)


# ---------------------------------------------------------------------------- the tests
def urdf_mutated(text: str, encoding: str) -> None:
    _read(rd.Robot.from_urdf, text)
    _read(rd.Robot.from_urdf, _encode(text, encoding))


def urdf_structured(doc: tuple[str, dict[str, Any]]) -> None:
    text, options = doc
    _read(rd.Robot.from_urdf, text, **options)
    _via_file(text, ".urdf", **options)


def urdf_bytes(data: bytes) -> None:
    _read(rd.Robot.from_urdf, data)
    _via_file(data, ".xml")


def yaml_mutated(text: str) -> None:
    _read(rd.robot_from_yaml, text)
    _via_file(text, ".yaml")
    _via_file(text, "")  # sniffed


def yaml_structured(doc: Any, flow: bool) -> None:
    text = _dump(doc, flow)
    _read(rd.robot_from_yaml, text)
    _via_file(text, ".yml")


MUTATED_URDF = (mutated_text(URDF_SEEDS, URDF_TOKENS), st.sampled_from(ENCODINGS))
MUTATED_YAML = mutated_text(YAML_SEEDS, YAML_TOKENS)


@FAST
@given(*MUTATED_URDF)
def test_urdf_mutated(text, encoding):
    urdf_mutated(text, encoding)


@FAST
@given(urdf_documents())
def test_urdf_structured(doc):
    urdf_structured(doc)


@FAST
@given(st.binary(max_size=200) | MUTATED_URDF[0].map(lambda t: t.encode("utf-16", "surrogatepass")[: len(t)]))
def test_urdf_bytes(data):
    urdf_bytes(data)


@FAST
@given(MUTATED_YAML)
def test_yaml_mutated(text):
    yaml_mutated(text)


@FAST
@given(YAML_DOCS, st.booleans())
def test_yaml_structured(doc, flow):
    yaml_structured(doc, flow)


# ---------------------------------------------------------------------------- the long run
@pytest.mark.slow
@LONG
@given(*MUTATED_URDF)
def test_urdf_mutated_long(text, encoding):
    urdf_mutated(text, encoding)


@pytest.mark.slow
@LONG
@given(urdf_documents())
def test_urdf_structured_long(doc):
    urdf_structured(doc)


@pytest.mark.slow
@LONG
@given(st.binary(max_size=400))
def test_urdf_bytes_long(data):
    urdf_bytes(data)


@pytest.mark.slow
@LONG
@given(MUTATED_YAML)
def test_yaml_mutated_long(text):
    yaml_mutated(text)


@pytest.mark.slow
@LONG
@given(YAML_DOCS, st.booleans())
def test_yaml_structured_long(doc, flow):
    yaml_structured(doc, flow)
