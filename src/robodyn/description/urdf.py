"""URDF → a robot record: one serial chain ``base`` → ``tip`` out of a URDF tree.

The document is parsed with :mod:`xml.etree.ElementTree`; documents that declare a DTD or an
entity (``<!DOCTYPE``, ``<!ENTITY``) are refused, so no entity is ever expanded and nothing is
fetched. Names read from the file are data only.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robodyn.description.records import Body, Joint, LockedJoint, RobotRecord
from robodyn.description.validate import check_inertia, inertia_problem, warn_description
from robodyn.errors import DescriptionError, short_repr

__all__ = ["read_urdf", "rpy_to_matrix"]

_MOVING = {"revolute": "R", "continuous": "R", "prismatic": "P"}
_KNOWN_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: largest accepted magnitude of an origin coordinate, m (larger values are a units error or
#: garbage, and would overflow when composed)
MAX_LENGTH = 1e6
#: a number as URDF readers (urdfdom) read it: ASCII decimal digits, an optional exponent
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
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
    mimic: tuple[str, float, float] | None  # (leader joint, multiplier, offset)
    dynamics: tuple[float, float] = (0.0, 0.0)  # <dynamics damping friction>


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
            if not _DECIMAL.match(s):  # float() also reads "1_0" (10) and non-ASCII digits
                raise self.error(f"{where}: {short_repr(s)} is not a number (write ASCII decimal digits, e.g. 1.5e-3)")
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

    def check_link(self, L: _Link, *, strict: bool) -> None:
        """Physical checks of a link that becomes part of a chain body."""
        check_inertia(L.mass, L.raw_inertia, f"{self.src}: link {L.name!r}", strict=strict)

    def check_unused_link(self, L: _Link, role: str) -> None:
        """A link outside the model: bad data gives a warning naming it, never an error."""
        problem = inertia_problem(L.mass, L.raw_inertia)
        if problem is not None:
            warn_description(f"{self.src}: link {L.name!r} ({role}, not part of the model): {problem[1]}")

    def dynamics(self, el: ET.Element, where: str) -> tuple[float, float]:
        dyn = el.find("dynamics")
        if dyn is None:
            return (0.0, 0.0)
        out = []
        for key in ("damping", "friction"):
            v = self.number(dyn, key, f"{where}: dynamics", 0.0)
            if v < 0.0:
                raise self.error(f"{where}: dynamics {key} must not be negative, got {v:g}")
            out.append(v)
        return (out[0], out[1])

    def mimic(self, el: ET.Element, where: str) -> tuple[str, float, float] | None:
        m = el.find("mimic")
        if m is None:
            return None
        return (self.attr(m, "joint", f"{where}: mimic"), self.number(m, "multiplier", f"{where}: mimic", 1.0),
                self.number(m, "offset", f"{where}: mimic", 0.0))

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
        dynamics = (0.0, 0.0)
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
            dynamics = self.dynamics(el, where)
        mimic = self.mimic(el, where) if jtype != "fixed" else None
        return _Joint(name, jtype, ends[0], ends[1], _pose(xyz, R), axis, limits, mimic, dynamics)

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


def _motion(J: _Joint, value: float) -> np.ndarray:
    """Pose of a joint's child frame in its joint frame at position ``value``."""
    T = np.eye(4)
    if J.type not in _MOVING or value == 0.0:
        return T
    a = J.axis
    if J.type == "prismatic":
        T[:3, 3] = a * value
        return T
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    T[:3, :3] = np.eye(3) + math.sin(value) * K + (1.0 - math.cos(value)) * (K @ K)
    return T


def _lock_values(P: _Parser, joints: dict[str, _Joint], moving: set[str], lock: dict[str, Any],
                 strict: bool) -> dict[str, float]:
    """The position of every locked joint: the user's value, the mimic law, or 0 clipped into
    the joint's limits. ``moving`` are the joints the model keeps. A mimic of a joint that does
    not exist is an error, or with ``strict=False`` a warning (the mimic is then ignored)."""
    given: dict[str, float] = {}
    for name, value in lock.items():
        if not isinstance(name, str) or name not in joints:
            raise P.error(f"lock: no joint named {short_repr(name)}")
        J = joints[name]
        where = f"lock: joint {name!r}"
        if J.type == "fixed":
            raise P.error(f"{where} is a fixed joint; only movable joints can be locked")
        if J.type not in _MOVING:
            raise P.error(f"{where} is a {J.type} joint: it is locked at its neutral pose and takes no value")
        if isinstance(value, (bool, str, bytes)) or np.iscomplexobj(value):
            raise P.error(f"{where}: the value must be a real number, got {short_repr(value)}")
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            raise P.error(f"{where}: the value must be a real number, got {short_repr(value)}") from None
        if not math.isfinite(v):
            raise P.error(f"{where}: the value must be finite, got {v!r}")
        lo, hi = J.limits[0], J.limits[1]
        if not lo <= v <= hi:
            raise P.error(f"{where}: value {v:g} is outside the joint's limits [{lo:g}, {hi:g}]")
        given[name] = v

    values: dict[str, float] = {}

    def value_of(name: str) -> float:
        path: list[str] = []
        cur = name
        # follow mimic leaders iteratively (a mimic of a mimic ...), then unwind
        while cur not in values:
            J = joints[cur]
            if J.mimic is not None and J.mimic[0] not in joints and cur not in given:
                msg = f"joint {cur!r}: mimics joint {J.mimic[0]!r}, which does not exist"
                if strict:
                    raise P.error(msg)
                warn_description(f"{P.src}: {msg} (the mimic is ignored: strict=False)")
                J = joints[cur] = dataclasses.replace(J, mimic=None)
            if J.mimic is None or cur in given:
                values[cur] = given.get(cur, min(max(0.0, J.limits[0]), J.limits[1]) if J.type in _MOVING else 0.0)
                break
            if cur in path:
                raise P.error(f"joint {cur!r}: the mimic joints form a cycle ({' -> '.join(path + [cur])})")
            path.append(cur)
            leader = J.mimic[0]
            if leader in moving:
                raise P.error(
                    f"joint {cur!r}: mimics joint {leader!r} of the model, so it moves with it; mimic "
                    f"joints are not supported (lock {leader!r}, or choose a chain without {cur!r})"
                )
            cur = leader
        for follower in reversed(path):
            _, mult, off = joints[follower].mimic  # type: ignore[misc]
            values[follower] = mult * values[joints[follower].mimic[0]] + off  # type: ignore[index]
        return values[name]

    for name, J in joints.items():
        if J.type != "fixed" and name not in moving:
            value_of(name)
    for name, v in given.items():
        J = joints[name]
        if J.mimic is not None and J.mimic[0] in moving:
            # holding the follower while its leader moves would drop the coupling
            raise P.error(
                f"lock: joint {name!r} mimics joint {J.mimic[0]!r} of the model (multiplier {J.mimic[1]:g}, "
                f"offset {J.mimic[2]:g}), so it moves with it and cannot be held at {v:g} (lock "
                f"{J.mimic[0]!r} too, or choose a chain without {name!r})"
            )
        if J.mimic is not None and J.mimic[0] in values:
            law = J.mimic[1] * values[J.mimic[0]] + J.mimic[2]
            if abs(law - v) > 1e-12 * max(1.0, abs(law)):
                raise P.error(
                    f"lock: joint {name!r} mimics {J.mimic[0]!r} (multiplier {J.mimic[1]:g}, offset "
                    f"{J.mimic[2]:g}), so its value is {law:g}, not {v:g}"
                )
    return values


def read_urdf(
    path_or_xml: Any,
    *,
    base: str | None = None,
    tip: str | None = None,
    lock: dict[str, float] | None = None,
    friction: bool = False,
    strict: bool = True,
) -> Any:
    """The record of one chain of a URDF robot (:meth:`robodyn.Robot.from_urdf` builds the model).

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
    lock : dict of str to float, optional
        Positions (rad or m) of joints to hold fixed. Every movable joint that is not on the
        chain base → tip (side branches such as gripper fingers, joints beyond the tip, joints
        above the base) is locked anyway, by default at 0 clipped into its limits; a joint on
        the chain named here is locked too and leaves the model. A mimic joint follows its
        leader's lock value.
    friction : bool
        ``True``: the chain joints' ``<dynamics damping friction>`` become viscous and Coulomb
        friction (``robot.friction``). ``False`` (default, as Pinocchio's algorithms): they are
        kept in ``robot.declared_friction`` and shown by ``summary()``, not applied.
    strict : bool
        ``True`` (default): a link that enters the model with physically impossible inertial
        data (not positive semi-definite, triangle inequality violated, zero mass with
        inertia) is an error. ``False``: accepted with one :class:`robodyn.DescriptionWarning`
        per link. NaN, infinities and negative masses are always errors.

    Returns
    -------
    RobotRecord
        One joint per moving joint on the path base → tip, in order; ``source="urdf"``;
        ``locked`` lists the locked joints with their values and merged masses.

    Raises
    ------
    DescriptionError
        On malformed XML, a DTD or entity declaration, a missing or non-numeric attribute, NaN or
        infinite numbers, an unknown joint type, a joint naming a missing link, duplicate names,
        a link with two parents, a cycle, a missing base or tip, a tip not below the base,
        physically impossible inertial data of a link that enters the model (``strict``), an
        origin coordinate beyond 1e6 m, a joint axis too small to normalise, mimic, floating or
        planar joints that the model would have to move, a bad ``lock`` entry (unknown or fixed
        joint, value not a finite number or outside the joint's limits, a mimic joint's value
        that contradicts its leader), or no moving joint. The message names the file (when a
        path was given), the link or joint and the field.

    Warns
    -----
    DescriptionWarning
        For bad inertial data on a link outside the model (the fixed base, an unused tree), and
        with ``strict=False`` for each accepted non-physical link.

    Notes
    -----
    * Body frame ``F_i`` is the child link frame of moving joint *i*; its placement is the pose
      of the joint frame in ``F_{i-1}``, i.e. the product of the origins of fixed and locked
      joints in between with the moving joint's own origin. Joint axes are normalised; the
      default axis is ``(1, 0, 0)``. URDF ``rpy`` is fixed-axis: ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
    * Inertial data: the ``<inertial>`` origin places the centre of mass and rotates the
      inertia tensor into the link frame (``I_link = R I Rᵀ``). Links without ``<inertial>`` are
      massless.
    * Fixed and locked joints are merged exactly as Pinocchio's ``buildReducedModel`` does:
      every link rigidly attached to a chain body at the lock values — on the chain, in a side
      branch, or below the tip — adds its mass to that body. Links of the fixed base (before
      the first moving joint, above ``base``, or off it) do not enter the dynamics; their data
      are checked with warnings only.
    * A ``base`` that is not the root is held in place with the joints above it at their lock
      values: ``robot.gravity`` is ``(0, 0, -9.81)`` of the root frame rotated into the base.
    * A ``<robot>`` without ``name`` is named after the file stem (``"robot"`` for XML text).
    * Limits: ``lower``/``upper`` → ``q_min``/``q_max`` (missing: unbounded; continuous joints:
      ``±inf``), ``velocity`` → ``qd_max``, ``effort`` → ``tau_max`` (missing or 0: ``inf``).
    """
    if lock is None:
        lock = {}
    elif not isinstance(lock, dict):
        raise DescriptionError(f"lock: expected a dict of joint names to positions, got {type(lock).__name__}")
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

    # every link must hang from a root: links not reached from one lie on a cycle
    roots = [name for name in links if name not in parent_joint]
    reached = set(roots)
    stack = list(roots)
    while stack:
        for J in children[stack.pop()]:
            reached.add(J.child)
            stack.append(J.child)
    if len(reached) != len(links):
        first = next(name for name in links if name not in reached)
        raise P.error(f"the joints form a cycle through link {first!r}")

    if base is None:
        if len(roots) != 1:
            raise P.error(f"several root links ({', '.join(map(repr, roots))}); pass base= (--base on the command line)")
        base = roots[0]
    elif not isinstance(base, str) or base not in links:
        raise P.error(f"base link {short_repr(base)} not found")
    if tip is None:
        tip = _default_tip(P, base, children)
    elif not isinstance(tip, str) or tip not in links:
        raise P.error(f"tip link {short_repr(tip)} not found")

    # the chain, tip up to base
    chain: list[_Joint] = []
    cur = tip
    while cur != base:
        if cur not in parent_joint:
            raise P.error(f"no chain connects base {base!r} to tip {tip!r}")
        chain.append(parent_joint[cur])
        cur = parent_joint[cur].parent
    chain.reverse()
    moving = [J for J in chain if J.type != "fixed" and J.name not in lock]
    moving_names = {J.name for J in moving}
    for k, J in enumerate(moving):
        if J.type in ("floating", "planar"):
            raise P.error(f"joint {J.name!r}: {J.type} joints are not supported")
        if J.mimic is None:
            continue
        leader = J.mimic[0]
        if leader not in joints:  # as off the chain: an error, or the mimic ignored (strict=False)
            msg = f"joint {J.name!r}: mimics joint {leader!r}, which does not exist"
            if strict:
                raise P.error(msg)
            warn_description(f"{P.src}: {msg} (the mimic is ignored: strict=False)")
            moving[k] = joints[J.name] = dataclasses.replace(J, mimic=None)
            continue
        also = f" and {leader!r}" if leader in {M.name for M in moving} else ""
        raise P.error(
            f"joint {J.name!r}: mimic joints are not supported (it follows joint {leader!r}: lock "
            f"{J.name!r}{also}, or choose a chain without {J.name!r})"
        )
    if not moving:
        raise P.error(f"no moving joint between base {base!r} and tip {tip!r}")
    values = _lock_values(P, joints, moving_names, lock, strict)
    index = {J.name: k for k, J in enumerate(moving)}

    # one walk of the whole tree from its root: each link joins a body (-1: the fixed base) at
    # its pose in that body's frame, fixed and locked joints merging their child into the body
    top = base
    while top in parent_joint:
        top = parent_joint[top].parent
    parts: list[list[Body]] = [[] for _ in moving]
    placements: list[np.ndarray] = [np.eye(4)] * len(moving)
    body_of: dict[str, int] = {}
    poses: dict[str, np.ndarray] = {}
    T_root_base = np.eye(4)
    order: list[str] = []
    walk: list[tuple[str, int, np.ndarray]] = [(top, -1, np.eye(4))]
    while walk:
        lname, body, T = walk.pop()
        if lname == base:
            T_root_base, T = T, np.eye(4)
        order.append(lname)
        L = links[lname]
        body_of[lname], poses[lname] = body, T
        if body >= 0:
            P.check_link(L, strict=strict)
            if L.mass > 0.0 or np.any(L.inertia):
                parts[body].append(Body(L.mass, L.com, L.inertia).transformed(T))
        else:
            P.check_unused_link(L, "fixed base")
        for J in children[lname]:
            if J.name in moving_names:
                k = index[J.name]
                placements[k] = T @ J.origin
                walk.append((J.child, k, np.eye(4)))
            else:
                walk.append((J.child, body, T @ J.origin @ _motion(J, values.get(J.name, 0.0))))
    for lname, L in links.items():
        if lname not in body_of:
            P.check_unused_link(L, "another tree of the file")
    # mass merged through each locked joint: its child's subtree, up to the next model joint
    beyond: dict[str, float] = {}
    for lname in reversed(order):
        beyond[lname] = links[lname].mass + sum(
            beyond[J.child] for J in children[lname] if J.name not in moving_names
        )

    zero = Body(0.0, np.zeros(3), np.zeros((3, 3)))
    bodies = []
    for k, group in enumerate(parts):
        b = zero
        for part in group:
            b = part if (b.mass == 0.0 and not np.any(b.inertia)) else b.combined(part)
        bodies.append(b)
    rj = []
    for k, J in enumerate(moving):
        q_min, q_max, qd_max, tau_max = J.limits
        rj.append(Joint(J.name, _MOVING[J.type], J.axis, placements[k], q_min, q_max, qd_max, tau_max))
    link_names = tuple(J.child for J in moving)
    locked = tuple(
        LockedJoint(
            name, _MOVING.get(J.type, J.type), values.get(name, 0.0),
            link_names[body_of[J.parent]] if body_of.get(J.parent, -1) >= 0 else None,
            beyond.get(J.child, 0.0),
        )
        for name, J in joints.items()
        if J.type != "fixed" and name not in moving_names
    )
    declared = tuple(J.dynamics for J in moving)
    g = T_root_base[:3, :3].T @ np.array([0.0, 0.0, -9.81])
    g[np.abs(g) < 1e-15] = 0.0
    return RobotRecord(
        name=rname,
        joints=tuple(rj),
        bodies=tuple(bodies),
        gravity=g,
        link_names=link_names,
        link_frames=tuple(np.eye(4) for _ in rj),
        T_tip=poses[tip],
        base_name=base,
        tip_name=tip,
        source="urdf",
        strict=strict,
        locked=locked,
        declared_friction=declared,
        friction=({"viscous": [d[0] for d in declared], "coulomb": [d[1] for d in declared]}
                  if friction and any(d != (0.0, 0.0) for d in declared) else None),
        origin=src,
    )


def _default_tip(P: _Parser, base: str, children: dict[str, list[_Joint]]) -> str:
    """The unique leaf below ``base`` after pruning branches without a moving joint."""
    # post-order without recursion: whether a movable joint lies below each link
    order: list[str] = []
    stack = [base]
    while stack:
        lname = stack.pop()
        order.append(lname)
        stack.extend(J.child for J in children[lname])
    movable_below: dict[str, bool] = {}
    for lname in reversed(order):
        movable_below[lname] = any(J.type != "fixed" or movable_below[J.child] for J in children[lname])

    leaves: list[str] = []
    stack = [base]
    while stack:
        lname = stack.pop()
        nxt = [J.child for J in children[lname] if J.type != "fixed" or movable_below[J.child]]
        if not nxt:
            leaves.append(lname)
        stack.extend(reversed(nxt))
    if len(leaves) > 1:
        shown = ", ".join(map(repr, leaves[:10])) + (f", ... ({len(leaves)} in all)" if len(leaves) > 10 else "")
        raise P.error(
            f"the tree below base {base!r} has several tip candidates "
            f"({shown}); pass tip= (--tip on the command line)"
        )
    return leaves[0]
