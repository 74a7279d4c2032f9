"""URDF → :class:`robodyn.Robot`: one serial chain ``base`` → ``tip`` out of a URDF tree.

The document is parsed with :mod:`xml.etree.ElementTree`; documents that declare a DTD or an
entity (``<!DOCTYPE``, ``<!ENTITY``) are refused, so no entity is ever expanded and nothing is
fetched. Names read from the file are data only.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robodyn.description.validate import check_inertia
from robodyn.errors import DescriptionError

__all__ = ["robot_from_urdf", "rpy_to_matrix"]

_MOVING = {"revolute": "R", "continuous": "R", "prismatic": "P"}
_KNOWN_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: largest accepted magnitude of an origin coordinate, m (larger values are a units error or
#: garbage, and would overflow when composed)
MAX_LENGTH = 1e6
#: smallest accepted norm of a joint axis before it is normalised
_MIN_AXIS_NORM = 1e-9


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """Rotation matrix of URDF fixed-axis roll-pitch-yaw angles.

    Parameters
    ----------
    rpy : (3,) array
        Roll, pitch, yaw in rad.

    Returns
    -------
    (3, 3) array
        ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``; entries below 1e-15 in magnitude (round-off of
        ``cos(pi/2)``) are set to exactly zero.
    """
    r, p, y = (float(v) for v in rpy)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    R = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    R[np.abs(R) < 1e-15] = 0.0
    return R


def _pose(xyz: Any, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = xyz
    return T


@dataclass
class _Link:
    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # about the CoM, link-frame axes
    raw_inertia: np.ndarray  # as written (inertial-frame axes), for check_inertia


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray | None
    limits: tuple[float, float, float, float]
    mimic: bool


class _Parser:
    """Reads the elements of one URDF document; ``src`` prefixes every error message."""

    def __init__(self, src: str) -> None:
        self.src = src

    def error(self, msg: str) -> DescriptionError:
        return DescriptionError(f"{self.src}: {msg}")

    def attr(self, el: ET.Element, key: str, where: str) -> str:
        v = el.get(key)
        if v is None:
            raise self.error(f"{where}: <{el.tag}> is missing attribute {key!r}")
        return v

    def numbers(self, text: str, count: int, where: str) -> tuple[float, ...]:
        parts = text.split()
        if len(parts) != count:
            raise self.error(f"{where}: expected {count} number{'s' if count > 1 else ''}, got {text!r}")
        out = []
        for s in parts:
            try:
                v = float(s)
            except ValueError:
                raise self.error(f"{where}: {s!r} is not a number") from None
            if not math.isfinite(v):
                raise self.error(f"{where}: {s!r} is NaN or infinite")
            out.append(v)
        return tuple(out)

    def number(self, el: ET.Element, key: str, where: str, default: float | None = None) -> float:
        v = el.get(key)
        if v is None:
            if default is None:
                raise self.error(f"{where}: <{el.tag}> is missing attribute {key!r}")
            return default
        return self.numbers(v, 1, f"{where}: {el.tag} {key}")[0]

    def origin(self, parent_el: ET.Element, where: str) -> tuple[tuple[float, ...], np.ndarray]:
        el = parent_el.find("origin")
        if el is None:
            return (0.0, 0.0, 0.0), np.eye(3)
        xyz = self.numbers(el.get("xyz", "0 0 0"), 3, f"{where}: origin xyz")
        for s, v in zip(el.get("xyz", "0 0 0").split(), xyz):
            if abs(v) > MAX_LENGTH:
                raise self.error(
                    f"{where}: origin xyz: {s!r} is out of range (more than 1e6 m; "
                    "URDF lengths are in metres)"
                )
        rpy = self.numbers(el.get("rpy", "0 0 0"), 3, f"{where}: origin rpy")
        return xyz, rpy_to_matrix(rpy)

    def link(self, el: ET.Element) -> _Link:
        name = el.get("name")
        if name is None:
            raise self.error("<link> is missing attribute 'name'")
        where = f"link {name!r}"
        inertial = el.find("inertial")
        if inertial is None:
            return _Link(name, 0.0, np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3)))
        mass_el = inertial.find("mass")
        if mass_el is None:
            raise self.error(f"{where}: <inertial> has no <mass>")
        mass = self.number(mass_el, "value", f"{where}: inertial")
        in_el = inertial.find("inertia")
        if in_el is None:
            raise self.error(f"{where}: <inertial> has no <inertia>")
        ixx, ixy, ixz, iyy, iyz, izz = (
            self.number(in_el, k, f"{where}: inertial") for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        # the physical checks (check_inertia) run later, only on the links that enter the model
        xyz, R = self.origin(inertial, f"{where}: inertial")
        I_link = R @ I @ R.T
        return _Link(name, mass, np.array(xyz), 0.5 * (I_link + I_link.T), I)

    def check_link(self, L: _Link) -> None:
        """Physical checks of a link that becomes part of a chain body."""
        check_inertia(L.mass, L.raw_inertia, f"{self.src}: link {L.name!r}", allow_massless=True)

    def joint(self, el: ET.Element) -> _Joint:
        name = el.get("name")
        if name is None:
            raise self.error("<joint> is missing attribute 'name'")
        where = f"joint {name!r}"
        jtype = self.attr(el, "type", where)
        if jtype not in _KNOWN_TYPES:
            raise self.error(
                f"{where}: unknown joint type {jtype!r} (expected one of {', '.join(_KNOWN_TYPES)})"
            )
        ends = []
        for tag in ("parent", "child"):
            e = el.find(tag)
            if e is None:
                raise self.error(f"{where}: missing <{tag}>")
            ends.append(self.attr(e, "link", where))
        xyz, R = self.origin(el, where)
        axis = None
        limits = (-math.inf, math.inf, math.inf, math.inf)
        if jtype in _MOVING:
            ax_el = el.find("axis")
            ax = np.array((1.0, 0.0, 0.0)) if ax_el is None else np.array(
                self.numbers(self.attr(ax_el, "xyz", where), 3, f"{where}: axis xyz")
            )
            if not ax.any():
                raise self.error(f"{where}: axis xyz is the zero vector")
            big = float(np.max(np.abs(ax)))
            norm = big * float(np.linalg.norm(ax / big))  # no underflow for tiny components
            if norm < _MIN_AXIS_NORM:
                raise self.error(f"{where}: axis xyz is too small to normalise (norm {norm:.3g})")
            axis = ax if norm == 1.0 else ax / norm
            limits = self.limits(el, jtype, where)
        return _Joint(name, jtype, ends[0], ends[1], _pose(xyz, R), axis, limits, el.find("mimic") is not None)

    def limits(self, el: ET.Element, jtype: str, where: str) -> tuple[float, float, float, float]:
        lim = el.find("limit")
        if lim is None:
            return (-math.inf, math.inf, math.inf, math.inf)
        if jtype == "continuous":
            lo, hi = -math.inf, math.inf
        else:
            lo = self.number(lim, "lower", where, -math.inf)
            hi = self.number(lim, "upper", where, math.inf)
            if lo > hi:
                raise self.error(f"{where}: limit lower {lo:g} is greater than upper {hi:g}")
        vel = self.number(lim, "velocity", where, 0.0)
        eff = self.number(lim, "effort", where, 0.0)
        for key, v in (("velocity", vel), ("effort", eff)):
            if v < 0.0:
                raise self.error(f"{where}: limit {key} must not be negative, got {v:g}")
        return (lo, hi, vel if vel > 0.0 else math.inf, eff if eff > 0.0 else math.inf)


def _read_source(path_or_xml: Any) -> tuple[str | bytes, str]:
    """Return the document (text or bytes) and the name used in error messages.

    Bytes are a document. A string is XML text when it starts with ``<`` after blanks and a
    byte-order mark; any other string is a path, unless it cannot be one: a string with a NUL
    character or too long for a path, or a string of several lines that names no file, is
    refused as "neither XML text nor a file path" (rather than "file not found").
    """
    from robodyn.description.load import is_xml_text, path_problem, read_file

    if isinstance(path_or_xml, (bytes, bytearray, memoryview)):
        return bytes(path_or_xml), "URDF"
    if isinstance(path_or_xml, str):
        if is_xml_text(path_or_xml):
            return path_or_xml, "URDF"
        why = path_problem(path_or_xml)
        if why is None and ("\n" in path_or_xml or "\r" in path_or_xml) and not os.path.lexists(path_or_xml):
            why = "it has several lines and names no file"
        if why is not None:
            first = path_or_xml.lstrip().lstrip("\ufeff")[:1]
            raise DescriptionError(
                f"URDF: got a string that is neither XML text (it starts with {first!r}, not '<') "
                f"nor a file path ({why})"
            )
    elif not isinstance(path_or_xml, os.PathLike):
        raise DescriptionError(
            f"URDF: expected a file path or an XML string, got {type(path_or_xml).__name__}"
        )
    raw = read_file(path_or_xml, "URDF")
    return raw, os.fsdecode(os.fspath(path_or_xml))


#: deepest nesting of elements accepted (a URDF needs 4: robot, link, inertial, inertia)
_XML_MAX_DEPTH = 1000
_XML_BOMS = (
    (b"\x00\x00\xfe\xff", "utf-32-be"),
    (b"\xff\xfe\x00\x00", "utf-32-le"),
    (b"\xef\xbb\xbf", "utf-8"),
    (b"\xfe\xff", "utf-16-be"),
    (b"\xff\xfe", "utf-16-le"),
)
_XML_DECL = re.compile(
    r"""\A\s*<\?xml\s+version\s*=\s*(["'])[^"'<>]{0,20}\1\s+encoding\s*=\s*(["'])([^"'<>]{0,200})\2"""
)
_ENC_NAME = re.compile(r"[A-Za-z][A-Za-z0-9._-]{0,63}\Z")


class _Refused(Exception):
    """Raised inside the expat callbacks: a construct that robodyn does not read."""


def _width(codec: str) -> str:
    """``"utf-16"``, ``"utf-32"`` or ``""`` (a byte-wide encoding) for a codec name."""
    return "utf-16" if codec.startswith("utf-16") or codec.startswith("utf_16") else (
        "utf-32" if codec.startswith("utf-32") or codec.startswith("utf_32") else ""
    )


def _xml_codec(name: str, src: str) -> Any:
    """The :class:`codecs.CodecInfo` of the encoding named in an XML declaration."""
    import codecs

    from robodyn.description.load import short_repr

    if not _ENC_NAME.match(name):
        raise DescriptionError(f"{src}: invalid encoding name {short_repr(name)} in the XML declaration")
    info = None
    for candidate in (name, name.replace("-", "").replace("_", "")):  # IANA "Latin-9" is Python's "latin9"
        try:
            info = codecs.lookup(candidate)
            break
        except LookupError:
            continue
    if info is None:
        raise DescriptionError(f"{src}: unknown encoding {name!r} in the XML declaration (use UTF-8)")
    if not getattr(info, "_is_text_encoding", True):
        raise DescriptionError(f"{src}: {name!r} in the XML declaration is not a text encoding (use UTF-8)")
    return info


def _ascii_transparent(info: Any) -> bool:
    """Whether every byte below 0x80 decodes to its ASCII character in codec ``info``.

    True for UTF-8, the ISO-8859 and Windows code pages, Shift_JIS, EUC-JP, GB2312...; false for
    UTF-7, HZ, EBCDIC code pages, ``unicode_escape``, ``punycode``: encodings in which plain ASCII
    bytes may stand for other characters (markup hidden in them), or in which the declaration
    that was just read cannot have been written.
    """
    ascii_bytes = bytes(range(128))
    try:
        text, _ = info.decode(ascii_bytes)
    except Exception:  # noqa: BLE001 - any codec failure means "no"
        return False
    return bool(text == ascii_bytes.decode("ascii"))


def _decode_xml(raw: bytes, src: str) -> str:
    """The text of an XML document given as bytes, decoded as XML says (spec appendix F).

    A byte-order mark (UTF-8, UTF-16, UTF-32) or the first bytes of ``<`` in UTF-16/UTF-32 give
    the width; the ``encoding=`` of the XML declaration then names the codec (any text encoding
    Python knows in which the declaration can be written); without a declaration the document
    is UTF-8. Every mismatch or decoding failure is a DescriptionError naming the encoding.
    """
    bom, family = b"", ""
    for mark, codec in _XML_BOMS:
        if raw.startswith(mark):
            bom, family = mark, codec
            break
    else:
        b = raw[:4]
        if len(b) == 4 and b[:3] == b"\0\0\0" and b[3]:
            family = "utf-32-be"
        elif len(b) == 4 and b[1:] == b"\0\0\0" and b[0]:
            family = "utf-32-le"
        elif len(b) >= 2 and not b[0] and b[1]:
            family = "utf-16-be"
        elif len(b) >= 2 and b[0] and not b[1]:
            family = "utf-16-le"
    body = raw[len(bom):]
    width = _width(family)
    head = body[:4096]
    if width:
        unit = 2 if width == "utf-16" else 4
        head_text = head[: len(head) - len(head) % unit].decode(family, "replace")
    else:
        head_text = head.decode("latin-1")
    m = _XML_DECL.match(head_text)
    codec = family or "utf-8"
    label = codec.upper()
    if m is not None:
        name = m.group(3)
        info = _xml_codec(name, src)
        declared = _width(info.name)
        if width or declared:
            if declared != width:
                actual = width.upper() if width else "byte-oriented (ASCII-compatible)"
                raise DescriptionError(
                    f"{src}: the XML declaration says encoding {name!r}, but the document is {actual} text"
                )
        else:
            if bom and info.name != "utf-8":
                raise DescriptionError(
                    f"{src}: the document starts with a UTF-8 byte-order mark but declares encoding {name!r}"
                )
            if not _ascii_transparent(info):
                raise DescriptionError(
                    f"{src}: unsupported encoding {name!r} in the XML declaration (its ASCII bytes "
                    "do not all stand for ASCII characters; use UTF-8)"
                )
            codec, label = info.name, name
    try:
        return body.decode(codec)
    except UnicodeDecodeError as exc:
        hint = ""
        if m is None and not width:
            hint = '; declare the encoding, e.g. <?xml version="1.0" encoding="ISO-8859-1"?>'
        raise DescriptionError(
            f"{src}: not valid {label} text (byte 0x{body[exc.start]:02x} at offset "
            f"{exc.start + len(bom)}: {exc.reason}){hint}"
        ) from None
    except (UnicodeError, LookupError, ValueError) as exc:
        raise DescriptionError(f"{src}: cannot decode the document as {label} ({exc})") from None


def _parse_document(text: str | bytes, src: str) -> ET.Element:
    """The root ``<robot>`` element of a URDF document.

    The tree is built by an expat parser whose handlers refuse a document type declaration and
    any entity declaration as soon as the parser meets one, in whatever encoding the document
    is written (see :func:`_decode_xml`), so no entity is expanded and nothing is fetched.
    Leading blanks (and a byte-order mark) before the XML declaration are tolerated; error
    positions count lines and columns of the text as given.
    """
    from xml.parsers import expat

    if isinstance(text, (bytes, bytearray)):
        text = _decode_xml(bytes(text), src)
    if text.startswith("\ufeff"):
        text = text[1:]
    body = text.lstrip()
    prefix = text[: len(text) - len(body)]

    parser = expat.ParserCreate(None, "}")  # "{uri}tag" names, as ElementTree makes them
    builder = ET.TreeBuilder()
    depth = 0

    def fix(name: str) -> str:
        return "{" + name if "}" in name else name

    def start(tag: str, attrs: dict[str, str]) -> None:
        nonlocal depth
        depth += 1
        if depth > _XML_MAX_DEPTH:
            raise _Refused(f"elements nested more than {_XML_MAX_DEPTH} levels deep")
        builder.start(fix(tag), {fix(k): v for k, v in attrs.items()})

    def end(tag: str) -> None:
        nonlocal depth
        depth -= 1
        builder.end(fix(tag))

    def refuse(token: str) -> Any:
        def handler(*_: Any) -> None:
            raise _Refused(f"document type declarations and entities are not allowed (found {token!r})")

        return handler

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = builder.data
    parser.StartDoctypeDeclHandler = refuse("<!DOCTYPE")
    parser.EntityDeclHandler = refuse("<!ENTITY")
    parser.UnparsedEntityDeclHandler = refuse("<!ENTITY")
    parser.ExternalEntityRefHandler = refuse("<!ENTITY")
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.buffer_text = True
    try:
        parser.Parse(body, True)
    except _Refused as exc:
        raise DescriptionError(f"{src}: {exc}") from None
    except UnicodeEncodeError as exc:  # a lone surrogate in a Python string
        line = body.count("\n", 0, exc.start) + 1 + prefix.count("\n")
        raise DescriptionError(
            f"{src}: the text holds U+{ord(body[exc.start]):04X} (a lone surrogate, not a character) "
            f"on line {line}"
        ) from None
    except expat.ExpatError as exc:
        # a declaration where expat does not expect one (inside an element) is a syntax error to
        # it: report it as the refused declaration when the error points at one
        lines = body.split("\n")
        at = lines[exc.lineno - 1] if exc.lineno <= len(lines) else ""
        where = at[max(0, exc.offset - 2): exc.offset + 9].upper()
        for token in ("<!DOCTYPE", "<!ENTITY"):
            if token in where:
                raise DescriptionError(
                    f"{src}: document type declarations and entities are not allowed (found {token!r})"
                ) from None
        line, col = exc.lineno, exc.offset
        if line == 1:
            col += len(prefix) - (prefix.rfind("\n") + 1)
        line += prefix.count("\n")
        reason = expat.errors.messages.get(exc.code) or re.sub(r": line \d+, column \d+$", "", str(exc))
        raise DescriptionError(f"{src}: malformed XML at line {line}, column {col}: {reason}") from None
    root = builder.close()
    if root.tag != "robot":
        from robodyn.description.load import short_repr

        shown = f"<{root.tag}>" if root.tag.isprintable() and len(root.tag) <= 80 else short_repr(root.tag)
        raise DescriptionError(f"{src}: root element is {shown}, expected <robot>")
    return root


def robot_from_urdf(path_or_xml: Any, *, base: str | None = None, tip: str | None = None) -> Any:
    """A :class:`robodyn.Robot` from one chain of a URDF robot.

    Parameters
    ----------
    path_or_xml : str or os.PathLike or bytes
        A path to a ``.urdf`` file, or the XML text itself (a string starting with ``<``).
    base : str, optional
        Name of the base link (its frame is ``F_0``). Default: the root link of the tree.
    tip : str, optional
        Name of the tip link (its frame is the end effector). Default: the unique leaf of the
        tree below ``base`` once every branch without a moving joint has been pruned; when
        several leaves remain, a :class:`robodyn.DescriptionError` lists them.

    Returns
    -------
    Robot
        One joint per moving (revolute, continuous, prismatic) joint on the path base → tip, in
        order; ``source="urdf"``, gravity ``(0, 0, -9.81)``.

    Raises
    ------
    DescriptionError
        On malformed XML, a DTD or entity declaration, a missing or non-numeric attribute, NaN or
        infinite numbers, an unknown joint type, a joint naming a missing link, duplicate names,
        a link with two parents, a missing base or tip, a tip not below the base, physically
        impossible inertial data of a link that enters the model, an origin coordinate beyond
        1e6 m, a joint axis too small to normalise, mimic/floating/planar joints on the chain, or
        no moving joint. A missing file, a directory or an empty path is an error too.
        The message names the file (when a path was given), the link or joint and the field.

    Notes
    -----
    * Body frame ``F_i`` is the child link frame of moving joint *i*; its placement is the pose
      of the joint frame in ``F_{i-1}``, i.e. the product of the origins of any fixed joints in
      between with the moving joint's own origin. Joint axes are normalised; the default axis is
      ``(1, 0, 0)``. URDF ``rpy`` is fixed-axis: ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
    * Inertial data: the ``<inertial>`` origin places the centre of mass and rotates the
      inertia tensor into the link frame (``I_link = R I Rᵀ``). Links without ``<inertial>`` are
      massless.
    * Fixed joints are merged, as Pinocchio does: every link rigidly attached (through fixed
      joints only) to a chain body — on the chain, in a side branch, or below the tip — adds its
      mass to that body. Links before the first moving joint belong to the fixed base and are
      ignored. When the tip is reached through fixed joints after the last moving joint, ``T_tip``
      is the tip link's pose in the last body frame.
    * Every number in the file is parsed and checked for syntax (and NaN/inf) wherever it is,
      but the physical checks of inertial data (mass sign, symmetric positive semi-definite
      inertia, triangle inequality) run only on the links merged into a chain body: a bad link
      in the ignored fixed base or in a dropped branch does not block loading.
    * A ``<robot>`` without ``name`` is named after the file stem (``"robot"`` for XML text).
    * Movable side branches off the chain (e.g. the Panda fingers when ``tip="panda_hand"``)
      are *dropped* together with everything below them; their mass is not part of the robot.
      (Pinocchio's ``buildReducedModel`` instead locks such joints and keeps their mass.)
    * Limits: ``lower``/``upper`` → ``q_min``/``q_max`` (missing: unbounded; continuous joints:
      ``±inf``), ``velocity`` → ``qd_max``, ``effort`` → ``tau_max`` (missing or 0: ``inf``).
    """
    from robodyn.model.robot import Body, Joint, Robot

    text, src = _read_source(path_or_xml)
    root = _parse_document(text, src)
    P = _Parser(src)
    rname = root.get("name")
    if rname is None:  # Pinocchio accepts a nameless <robot>; so do we
        rname = Path(src).stem if src != "URDF" else "robot"

    links: dict[str, _Link] = {}
    for el in root.findall("link"):
        L = P.link(el)
        if L.name in links:
            raise P.error(f"duplicate link name {L.name!r}")
        links[L.name] = L
    joints: dict[str, _Joint] = {}
    parent_joint: dict[str, _Joint] = {}
    children: dict[str, list[_Joint]] = {name: [] for name in links}
    for el in root.findall("joint"):
        J = P.joint(el)
        if J.name in joints:
            raise P.error(f"duplicate joint name {J.name!r}")
        for role, lname in (("parent", J.parent), ("child", J.child)):
            if lname not in links:
                raise P.error(f"joint {J.name!r}: {role} link {lname!r} does not exist")
        if J.child in parent_joint:
            raise P.error(
                f"link {J.child!r} has two parents (joints {parent_joint[J.child].name!r} and {J.name!r})"
            )
        joints[J.name] = J
        parent_joint[J.child] = J
        children[J.parent].append(J)
    if not links:
        raise P.error("no <link> elements")

    # every link must reach a root (no cycles)
    for name in links:
        seen = {name}
        cur = name
        while cur in parent_joint:
            cur = parent_joint[cur].parent
            if cur in seen:
                raise P.error(f"the joints form a cycle through link {cur!r}")
            seen.add(cur)

    if base is None:
        roots = [name for name in links if name not in parent_joint]
        if len(roots) != 1:
            raise P.error(f"several root links ({', '.join(map(repr, roots))}); pass base= (--base on the command line)")
        base = roots[0]
    elif base not in links:
        raise P.error(f"base link {base!r} not found")
    if tip is None:
        tip = _default_tip(P, base, children)
    elif tip not in links:
        raise P.error(f"tip link {tip!r} not found")

    # the chain, tip up to base
    chain: list[_Joint] = []
    cur = tip
    while cur != base:
        if cur not in parent_joint:
            raise P.error(f"no chain connects base {base!r} to tip {tip!r}")
        chain.append(parent_joint[cur])
        cur = parent_joint[cur].parent
    chain.reverse()
    on_chain = {J.name for J in chain}

    for J in chain:
        if J.type in ("floating", "planar"):
            raise P.error(f"joint {J.name!r}: {J.type} joints are not supported")
        if J.mimic and J.type != "fixed":
            raise P.error(f"joint {J.name!r}: mimic joints are not supported")
    if not any(J.type in _MOVING for J in chain):
        raise P.error(f"no moving joint between base {base!r} and tip {tip!r}")

    rj: list[Any] = []
    bodies: list[Any] = []
    link_names: list[str] = []
    zero = Body(0.0, np.zeros(3), np.zeros((3, 3)))

    def attach(body: Any, lname: str, T: np.ndarray) -> Any:
        """Add link ``lname`` (pose ``T`` in the body frame) and its fixed-only subtrees."""
        L = links[lname]
        P.check_link(L)
        if L.mass > 0.0:
            part = Body(L.mass, L.com, L.inertia).transformed(T)
            body = part if body.mass == 0.0 else body.combined(part)
        for J in children[lname]:
            if J.name in on_chain or J.type != "fixed":
                continue  # chain joints are handled by the walk; movable side branches are dropped
            body = attach(body, J.child, T @ J.origin)
        return body

    T_cur = np.eye(4)  # pose of the current chain link in the current body frame (F_0 at first)
    for J in chain:
        if J.type == "fixed":
            T_cur = T_cur @ J.origin
            if bodies:
                bodies[-1] = attach(bodies[-1], J.child, T_cur)
            continue
        q_min, q_max, qd_max, tau_max = J.limits
        rj.append(Joint(J.name, _MOVING[J.type], J.axis, T_cur @ J.origin, q_min, q_max, qd_max, tau_max))
        T_cur = np.eye(4)
        bodies.append(attach(zero, J.child, T_cur))
        link_names.append(J.child)

    return Robot(
        name=rname,
        joints=tuple(rj),
        bodies=tuple(bodies),
        gravity=np.array([0.0, 0.0, -9.81]),
        link_names=tuple(link_names),
        link_frames=tuple(np.eye(4) for _ in rj),
        T_tip=T_cur,
        base_name=base,
        tip_name=tip,
        source="urdf",
    )


def _default_tip(P: _Parser, base: str, children: dict[str, list[_Joint]]) -> str:
    """The unique leaf below ``base`` after pruning branches without a moving joint."""
    memo: dict[str, bool] = {}

    def movable_below(lname: str) -> bool:
        if lname not in memo:
            memo[lname] = any(J.type != "fixed" or movable_below(J.child) for J in children[lname])
        return memo[lname]

    def kept(lname: str) -> list[str]:
        return [J.child for J in children[lname] if J.type != "fixed" or movable_below(J.child)]

    leaves: list[str] = []
    stack = [base]
    while stack:
        lname = stack.pop()
        nxt = kept(lname)
        if not nxt:
            leaves.append(lname)
        stack.extend(reversed(nxt))
    if len(leaves) > 1:
        raise P.error(
            f"the tree below base {base!r} has several tip candidates "
            f"({', '.join(map(repr, leaves))}); pass tip= (--tip on the command line)"
        )
    return leaves[0]
