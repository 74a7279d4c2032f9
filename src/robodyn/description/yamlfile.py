"""robodyn's own YAML robot format (see ``docs/yaml-format.md``): reader and writer.

Two forms: a Denavit–Hartenberg table (``dh:``) or a list of joints with explicit placements
(``joints:``). Degrees and millimetres are allowed in the file and converted to SI at load time.
:func:`robot_to_yaml` writes a file that reads back to a bit-identical robot.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from robodyn.description.records import Body, Joint, RobotRecord
from robodyn.description.validate import check_inertia, check_rotation, quiet_validation
from robodyn.errors import DescriptionError, short_repr

__all__ = ["read_yaml", "robot_to_yaml", "save_yaml"]

_TOP_KEYS = ("name", "gravity", "units", "dh", "joints", "base", "tip", "motors", "friction", "elastic")
_ELASTIC_KEYS = ("stiffness", "motor_inertia", "damping", "name")
_MOTOR_KEYS = ("inertia", "ratio", "coupling", "model", "rotor_mass", "rotor_transverse_inertia", "rotor_frames")
_FRICTION_KEYS = ("viscous", "coulomb", "static", "stribeck_velocity")
_LUGRE_KEYS = ("sigma0", "sigma1")  # with ``model: lugre``
_DH_KEYS = ("convention", "links", "tool", "tip_pose", "base_name", "tip_name")
_DH_LINK_KEYS = (
    "a", "alpha", "d", "theta", "joint", "offset", "mass", "com", "inertia",
    "q_min", "q_max", "qd_max", "tau_max", "name",
)
_JOINT_KEYS = ("name", "type", "parent_pose", "axis", "link", "limits")
_LINK_KEYS = ("name", "mass", "com", "inertia", "frame")
_LIMIT_KEYS = ("q_min", "q_max", "qd_max", "tau_max")
_POSE_KEYS = ("xyz", "rpy", "rotation")
_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
_ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
_LENGTH = {"m": 1.0, "mm": 1e-3}
_MIN_AXIS_NORM = 1e-9
_MAX_LENGTH = 1e6  # m; larger lengths are a units error (and overflow when composed)
#: deepest nesting of collections accepted (a robot file needs 7)
MAX_DEPTH = 100
#: most nodes that aliases may stand for in one document, in total (each ``*name`` counts the
#: nodes of what it repeats, aliases inside included): a "billion laughs" stops here
MAX_ALIAS_NODES = 100_000


def _anchor(name: str) -> str:
    """An anchor name for a message, cut to 40 characters."""
    return name if len(name) <= 40 else name[:39] + "…"


class _TooDeep(yaml.YAMLError):
    """Collections nested more than :data:`MAX_DEPTH` levels."""


class _Rules:
    """What robodyn adds to ``yaml.SafeLoader`` (a mixin placed before the PyYAML classes).

    Refuses duplicate keys in a mapping (PyYAML keeps the last one), collections nested more
    than :data:`MAX_DEPTH` levels, recursive aliases and aliases that expand to more than
    :data:`MAX_ALIAS_NODES` nodes (counted while composing, before anything is built), and turns
    the errors of value constructors (a date that does not exist, an integer too long to read)
    into YAML errors with their position.
    """

    def _start_rules(self) -> None:
        self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> number of nodes once its aliases are expanded
        self._alias_nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            target = self.anchors.get(event.anchor)
            if target is not None:  # (an undefined alias is reported by the base class)
                size = self._sizes.get(id(target))
                if size is None:
                    raise yaml.composer.ComposerError(
                        None, None,
                        f"alias *{_anchor(event.anchor)} is used inside the node it names "
                        "(a recursive structure)",
                        event.start_mark,
                    )
                self._alias_nodes += size
                if self._alias_nodes > MAX_ALIAS_NODES:
                    raise yaml.composer.ComposerError(
                        None, None,
                        f"aliases expand to more than {MAX_ALIAS_NODES} nodes (at alias "
                        f"*{_anchor(event.anchor)})",
                        event.start_mark,
                    )
            return super().compose_node(parent, index)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _TooDeep("nested too deeply")
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._sizes[id(c)] for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._sizes[id(k)] + self._sizes[id(v)] for k, v in node.value)
        else:
            size = 1
        self._sizes[id(node)] = size
        return node

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except yaml.YAMLError:
            raise
        except (ValueError, ArithmeticError, TypeError) as exc:
            what = f" {short_repr(node.value)}" if isinstance(node, yaml.ScalarNode) else ""
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read the value{what} ({str(exc)[:200]})", node.start_mark
            ) from None

    def construct_yaml_int(self, node: Any) -> Any:
        try:
            return super().construct_yaml_int(node)
        except ValueError as exc:
            if "limit" not in str(exc):
                raise
            raise yaml.constructor.ConstructorError(
                None, None, f"integer of {len(node.value)} characters is too long to read", node.start_mark
            ) from None

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<' merges may be overridden, as YAML says
                key = self.construct_object(key_node, deep=deep)
                try:
                    dup = key in seen  # (a set key passes here: ``in`` hashes it as a frozenset)
                    seen.add(key)
                except TypeError:
                    continue  # unhashable: the base class reports it
                if dup:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {short_repr(key)}", key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


class _StrictLoader(_Rules, yaml.SafeLoader):
    """``yaml.SafeLoader`` (pure Python) with :class:`_Rules`."""

    def __init__(self, stream: Any) -> None:
        yaml.SafeLoader.__init__(self, stream)
        self._start_rules()


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_yaml_int)


def _parse_yaml(text: str) -> Any:
    """The plain data of one YAML document, read by :class:`_StrictLoader`.

    Always PyYAML's pure-Python parser, never libyaml's (``CSafeLoader``), although that is
    faster: the two disagree on many corner cases (tabs inside plain scalars, ``\\x85`` and
    U+2028 line breaks, a byte-order mark inside the text, ``?`` in flow collections), so a file
    would read differently, or not at all, depending on how PyYAML was built.
    """
    return yaml.load(text, Loader=_StrictLoader)


def _type_name(v: Any) -> str:
    """The YAML-ish name of the type of a parsed value, for messages."""
    if v is None:
        return "null"
    return {dict: "mapping", list: "list", str: "string", bool: "boolean"}.get(type(v), type(v).__name__)


class _Reader:
    """Typed access to the plain data of one document; ``src`` prefixes every error message."""

    def __init__(self, src: str) -> None:
        self.src = src
        self.angle = 1.0
        self.length = 1.0

    def error(self, where: str, msg: str) -> DescriptionError:
        return DescriptionError(f"{self.src}: {where}: {msg}" if where else f"{self.src}: {msg}")

    def mapping(self, v: Any, where: str, allowed: tuple[str, ...]) -> Mapping[str, Any]:
        if not isinstance(v, Mapping):
            raise self.error(where, f"expected a mapping, got {_type_name(v)}")
        for k in v:
            if k not in allowed:
                raise self.error(where, f"unknown field {short_repr(k)}")
        return v

    def number(self, v: Any, where: str, field: str, *, finite: bool = True) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise self.error(where, f"field {field!r} must be a number, got {short_repr(v)}")
        try:
            x = float(v)
        except ValueError:
            raise self.error(where, f"field {field!r} must be a number, got {short_repr(v)}") from None
        except OverflowError:
            raise self.error(where, f"field {field!r} is too large to be a float") from None
        if math.isnan(x) or (finite and math.isinf(x)):
            raise self.error(where, f"field {field!r} is NaN or infinite")
        return x

    def vector(self, v: Any, n: int, where: str, field: str) -> np.ndarray:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise self.error(where, f"field {field!r} must be a list of {n} numbers, got {short_repr(v)}")
        return np.array([self.number(x, where, field) for x in v])

    def lengths(self, v: Any, n: int, where: str, field: str) -> np.ndarray:
        """A list of ``n`` lengths in file units → m, each at most 1e6 m in magnitude."""
        x = (self.vector(v, n, where, field) if n else np.array([self.number(v, where, field)])) * self.length
        if np.any(np.abs(x) > _MAX_LENGTH):
            big = float(np.max(np.abs(x)))
            raise self.error(where, f"field {field!r}: {big:g} m is out of range (more than 1e6 m; wrong units?)")
        return x

    def length_(self, v: Any, where: str, field: str) -> float:
        return float(self.lengths(v, 0, where, field)[0])

    def matrix(self, v: Any, n: int, where: str, field: str) -> np.ndarray:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise self.error(where, f"field {field!r} must be a {n}x{n} matrix (list of rows)")
        return np.array([self.vector(row, n, where, field) for row in v])

    def string(self, v: Any, where: str, field: str) -> str:
        if not isinstance(v, str):
            raise self.error(where, f"field {field!r} must be a string, got {short_repr(v)}")
        return v

    def pose(self, v: Any, where: str) -> np.ndarray:
        """``{xyz, rpy}`` or ``{xyz, rotation}`` (lengths and angles in file units) → 4x4."""
        from robodyn.description.urdf import rpy_to_matrix

        m = self.mapping(v, where, _POSE_KEYS)
        if "rpy" in m and "rotation" in m:
            raise self.error(where, "give either 'rpy' or 'rotation', not both")
        T = np.eye(4)
        if "xyz" in m:
            T[:3, 3] = self.lengths(m["xyz"], 3, where, "xyz")
        if "rpy" in m:
            T[:3, :3] = rpy_to_matrix(self.vector(m["rpy"], 3, where, "rpy") * self.angle)
        elif "rotation" in m:
            R = self.matrix(m["rotation"], 3, where, "rotation")
            check_rotation(R, f"{self.src}: {where}: rotation")
            T[:3, :3] = R
        return T

    def inertia(self, v: Any, where: str) -> np.ndarray:
        if isinstance(v, Mapping):
            m = self.mapping(v, f"{where}: inertia", _INERTIA_KEYS)
            g = {k: self.number(m.get(k, 0.0), where, f"inertia.{k}") for k in _INERTIA_KEYS}
            return np.array(
                [
                    [g["ixx"], g["ixy"], g["ixz"]],
                    [g["ixy"], g["iyy"], g["iyz"]],
                    [g["ixz"], g["iyz"], g["izz"]],
                ]
            )
        if isinstance(v, (list, tuple)) and len(v) == 3 and not isinstance(v[0], (list, tuple)):
            return np.diag(self.vector(v, 3, where, "inertia"))
        if isinstance(v, (list, tuple)) and len(v) == 3:
            return self.matrix(v, 3, where, "inertia")
        raise self.error(
            where, "field 'inertia' must be a 3x3 matrix, 3 diagonal values or a mapping ixx..iyz"
        )

    def limit(self, v: Any, where: str, field: str, jtype: str) -> float:
        x = self.number(v, where, field, finite=False)
        if field == "tau_max":
            return x
        return x * (self.angle if jtype == "R" else self.length)


_WIDE_BOMS = ((b"\x00\x00\xfe\xff", "UTF-32"), (b"\xff\xfe\x00\x00", "UTF-32"), (b"\xfe\xff", "UTF-16"), (b"\xff\xfe", "UTF-16"))


def _is_path(s: str) -> bool:
    """Whether a string passed to :func:`read_yaml` names a file rather than holding YAML.

    One line (no line break), possible as a path, and either ending in ``.yaml``/``.yml`` or
    naming something that exists (a file, a directory, a pipe, a dangling link: the reader then
    says what is wrong with it).
    """
    from robodyn.description.load import path_problem

    if "\n" in s or "\r" in s or not s or path_problem(s) is not None:
        return False
    return s.lower().endswith((".yaml", ".yml")) or os.path.lexists(s)


def _load_text(path_or_text: Any) -> tuple[str, str]:
    """The YAML text and the name used in messages (the path as given, or ``"YAML"``)."""
    from robodyn.description.load import read_file

    if isinstance(path_or_text, os.PathLike) or (isinstance(path_or_text, str) and _is_path(path_or_text)):
        raw = read_file(path_or_text, "YAML")
        src = os.fsdecode(os.fspath(path_or_text))
        for bom, name in _WIDE_BOMS:
            if raw.startswith(bom):
                raise DescriptionError(f"{src}: {name} text (byte-order mark); YAML files must be UTF-8")
        if b"\x00" in raw:
            raise DescriptionError(f"{src}: not a text file (YAML expected)")
        try:
            return raw.decode("utf-8-sig"), src
        except UnicodeDecodeError as exc:
            raise DescriptionError(
                f"{src}: not a UTF-8 text file (byte 0x{raw[exc.start]:02x} at offset {exc.start}; "
                "YAML files must be UTF-8)"
            ) from None
    if isinstance(path_or_text, str):
        if path_or_text.lower().endswith((".yaml", ".yml")) and "\n" not in path_or_text:
            from robodyn.description.load import path_problem

            why = path_problem(path_or_text)
            if why is not None:
                raise DescriptionError(f"YAML: {short_repr(path_or_text)} is not a file path: {why}")
        return path_or_text, "YAML"
    raise DescriptionError(f"YAML: expected a file path or YAML text, got {type(path_or_text).__name__}")


def read_yaml(path_or_text: Any, *, strict: bool = True) -> RobotRecord:
    """The record of a robodyn YAML file or YAML text (:func:`robodyn.robot_from_yaml` builds the model).

    Parameters
    ----------
    path_or_text : str or os.PathLike
        A path (a ``Path``, or a one-line string naming something that exists — a file, or a
        directory, pipe or device, which are refused — or ending in ``.yaml``/``.yml``), or the
        YAML text itself.
    strict : bool
        ``False``: inertias that describe no real rigid body load with one
        :class:`robodyn.DescriptionWarning` per link (see :meth:`robodyn.Robot.from_dh`).

    Returns
    -------
    RobotRecord
        ``source="yaml"``; a ``dh:`` document gives a DH robot (``dh`` set).

    Raises
    ------
    DescriptionError
        Missing file (or a directory, a named pipe, a device, a symbolic link loop, a file
        larger than 64 MiB, a file that is not UTF-8 text), invalid YAML (with line; duplicate
        keys in a mapping, collections nested more than 100 levels, recursive aliases and
        aliases that stand for more than 100 000 nodes are invalid too), values of the wrong
        type, lengths beyond 1e6 m, unknown fields (named with where they are, e.g.
        ``"robot.yaml: links[2]: unknown field 'mas'"``), wrong units, non-numeric or non-finite
        numbers, impossible inertial data, or any error of the robot model itself. Values are
        echoed cut to 80 characters; a one-line text that is a plain string is reported as
        neither a mapping nor an existing file.

    Notes
    -----
    The schema is documented in ``docs/yaml-format.md``. Angles (``units.angle: deg``) and
    geometric lengths (``units.length: mm``) are converted to rad and m when read; mass is always
    kg and inertia always kg·m².
    """
    text, src = _load_text(path_or_text)
    try:
        doc = _parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        if isinstance(exc, _TooDeep):
            at, problem = "", "nested too deeply"  # (more than MAX_DEPTH levels)
        elif isinstance(exc, yaml.reader.ReaderError) and isinstance(exc.character, int):
            pos = exc.position  # a character YAML does not allow (control characters, NUL, ...)
            line, col = text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1
            at, problem = f" at line {line}, column {col}", f"character U+{exc.character:04X} is not allowed in YAML"
        if len(problem) > 300:
            problem = problem[:299] + "…"
        raise DescriptionError(f"{src}: invalid YAML{at}: {problem}") from None
    except RecursionError:  # (not expected: the composer stops at MAX_DEPTH levels)
        raise DescriptionError(f"{src}: invalid YAML: nested too deeply") from None
    rd = _Reader(src)
    if isinstance(doc, str) and src == "YAML" and "\n" not in text.strip():
        raise rd.error(
            "", f"expected a mapping, got the string {short_repr(doc)} (and no file of that name exists)"
        )
    top = rd.mapping(doc, "", _TOP_KEYS) if doc is not None else {}
    if not top:
        raise rd.error("", "empty document")
    if ("dh" in top) == ("joints" in top):
        raise rd.error("", "give exactly one of 'dh' (a DH table) or 'joints' (explicit joints)")
    name = rd.string(top.get("name", "robot"), "", "name")
    gravity = rd.vector(top.get("gravity", [0.0, 0.0, -9.81]), 3, "", "gravity")
    units = rd.mapping(top.get("units", {}), "units", ("angle", "length"))
    angle = units.get("angle", "rad")
    length = units.get("length", "m")
    if not isinstance(angle, str) or angle not in _ANGLE:
        raise rd.error("units", f"unknown angle unit {short_repr(angle)} (expected 'rad' or 'deg')")
    if not isinstance(length, str) or length not in _LENGTH:
        raise rd.error("units", f"unknown length unit {short_repr(length)} (expected 'm' or 'mm')")
    rd.angle, rd.length = _ANGLE[angle], _LENGTH[length]

    try:
        if "dh" in top:
            if "tip" in top or "base" in top:
                raise rd.error("", "'base' and 'tip' belong to the joints form; use dh.tool")
            record = _dh_robot(rd, top["dh"], name, gravity, strict)
        else:
            record = _joints_robot(rd, top, name, gravity, strict)
        n = len(record.joints)
        record = dataclasses.replace(record, elastic=_elastic(rd, top.get("elastic"), n))
        return dataclasses.replace(record, origin=src, motors=_motors(rd, top.get("motors"), n),
                                   friction=_friction(rd, top.get("friction"), n))
    except DescriptionError as exc:
        msg = str(exc)
        if not msg.startswith(f"{src}: "):
            raise DescriptionError(f"{src}: {msg}") from None
        raise


def _per_joint_list(rd: _Reader, v: Any, n: int, where: str, field: str) -> list[float]:
    """One number per joint, or one number for all (SI units: never converted)."""
    if isinstance(v, (list, tuple)):
        return [float(x) for x in rd.vector(v, n, where, field)]
    return [rd.number(v, where, field)] * n


def _motors(rd: _Reader, v: Any, n: int) -> dict[str, Any] | None:
    """``motors: {inertia, ratio, coupling}`` → the arguments of ``Robot.with_motors``."""
    if v is None:
        return None
    m = rd.mapping(v, "motors", _MOTOR_KEYS)
    for req in ("inertia", "ratio"):
        if req not in m:
            raise rd.error("motors", f"missing field {req!r}")
    out: dict[str, Any] = {"inertia": _per_joint_list(rd, m["inertia"], n, "motors", "inertia"),
                           "ratio": _per_joint_list(rd, m["ratio"], n, "motors", "ratio")}
    if m.get("coupling") is not None:
        out["coupling"] = rd.matrix(m["coupling"], n, "motors", "coupling")
    if "model" in m:
        out["model"] = rd.string(m["model"], "motors", "model")
    for f in ("rotor_mass", "rotor_transverse_inertia"):
        if m.get(f) is not None:
            out[f] = _per_joint_list(rd, m[f], n, "motors", f)
    if m.get("rotor_frames") is not None:  # poses like the joints' ({xyz, rpy | rotation}, file units)
        frames = m["rotor_frames"]
        if not isinstance(frames, (list, tuple)) or len(frames) != n:
            raise rd.error("motors", f"field 'rotor_frames' must be a list of {n} poses (one per joint), "
                                     f"got {short_repr(frames)}")
        out["rotor_frames"] = [rd.pose(F, f"motors: rotor_frames[{i}]") for i, F in enumerate(frames)]
    return out


def _friction(rd: _Reader, v: Any, n: int) -> dict[str, Any] | None:
    """``friction: {viscous, coulomb, static, stribeck_velocity, model, sigma0, sigma1}`` →
    ``Robot.with_friction`` (``model``: ``static``, the default, or ``lugre``, which needs
    ``sigma0`` and ``sigma1``; the checks are those of ``with_friction``)."""
    if v is None:
        return None
    f = rd.mapping(v, "friction", _FRICTION_KEYS + ("model",) + _LUGRE_KEYS)
    out: dict[str, Any] = {k: _per_joint_list(rd, f[k], n, "friction", k) for k in _FRICTION_KEYS + _LUGRE_KEYS
                           if f.get(k) is not None and not (k == "coulomb" and _pairs(f[k]))}
    if f.get("model") is not None:
        out["model"] = rd.string(f["model"], "friction", "model")
    if f.get("coulomb") is not None and _pairs(f["coulomb"]):
        c = f["coulomb"]
        if len(c) != n:
            raise rd.error("friction", f"field 'coulomb' must give {n} pairs (F_C+, F_C-), got {len(c)}")
        out["coulomb"] = [[float(x) for x in rd.vector(pair, 2, "friction", "coulomb")] for pair in c]
    return out


def _elastic(rd: _Reader, v: Any, n: int) -> dict[str, Any] | None:
    """``elastic: {stiffness, motor_inertia, damping, name}`` → the arguments of
    ``ElasticJointRobot`` besides the robot (SI: N·m/rad or N/m, kg·m², N·m·s/rad or N·s/m;
    never converted by ``units``); the model checks the values."""
    if v is None:
        return None
    e = rd.mapping(v, "elastic", _ELASTIC_KEYS)
    for req in ("stiffness", "motor_inertia"):
        if e.get(req) is None:
            raise rd.error("elastic", f"missing field {req!r}")
    out: dict[str, Any] = {k: _per_joint_list(rd, e[k], n, "elastic", k)
                           for k in ("stiffness", "motor_inertia", "damping") if e.get(k) is not None}
    if e.get("name") is not None:
        out["name"] = rd.string(e["name"], "elastic", "name")
    return out


def _pairs(v: Any) -> bool:
    """Whether a ``coulomb`` value is a list of per-joint pairs (asymmetric levels)."""
    return isinstance(v, (list, tuple)) and any(isinstance(x, (list, tuple)) for x in v)


def _dh_robot(rd: _Reader, v: Any, name: str, gravity: np.ndarray, strict: bool) -> Any:
    from robodyn.description.dh import DHLink, check_dh_row, read_dh

    dh = rd.mapping(v, "dh", _DH_KEYS)
    convention = dh.get("convention", "standard")
    if convention not in ("standard", "modified"):
        raise rd.error("dh", f"unknown convention {short_repr(convention)} (expected 'standard' or 'modified')")
    rows = dh.get("links")
    if not isinstance(rows, list) or not rows:
        raise rd.error("dh", "field 'links' must be a non-empty list")
    links = []
    for i, row in enumerate(rows):
        where = f"links[{i}]"
        m = rd.mapping(row, where, _DH_LINK_KEYS)
        for req in ("a", "alpha", "mass"):
            if req not in m:
                raise rd.error(where, f"missing field {req!r}")
        jtype = m.get("joint", "R")
        if jtype not in ("R", "P"):
            raise rd.error(where, f"unknown joint type {short_repr(jtype)} (expected 'R' or 'P')")
        kw: dict[str, Any] = {
            "a": rd.length_(m["a"], where, "a"),
            "alpha": rd.number(m["alpha"], where, "alpha") * rd.angle,
            "d": rd.length_(m.get("d", 0.0), where, "d"),
            "theta": rd.number(m.get("theta", 0.0), where, "theta") * rd.angle,
            "joint": jtype,
            "offset": rd.number(m.get("offset", 0.0), where, "offset")
            * (rd.angle if jtype == "R" else rd.length),
            "mass": rd.number(m["mass"], where, "mass"),
            "com": rd.lengths(m.get("com", [0.0, 0.0, 0.0]), 3, where, "com"),
            "inertia": rd.inertia(m.get("inertia", [0.0, 0.0, 0.0]), where),
        }
        for f in _LIMIT_KEYS:
            if f in m:
                kw[f] = rd.limit(m[f], where, f, jtype)
        if m.get("name") is not None:
            kw["name"] = rd.string(m["name"], where, "name")
        links.append(check_dh_row(DHLink(**kw), f"{rd.src}: {where}", strict=strict))
    tool = None
    if dh.get("tool") is not None:
        t = dh["tool"]
        if isinstance(t, list):
            tool = rd.matrix(t, 4, "dh.tool", "tool")
            if not np.array_equal(tool[3], [0.0, 0.0, 0.0, 1.0]):
                raise rd.error("dh.tool", "last row of a 4x4 pose must be [0, 0, 0, 1]")
            check_rotation(tool[:3, :3], f"{rd.src}: dh.tool")
            tool[:3, 3] *= rd.length
        else:
            tool = rd.pose(t, "dh.tool")
    with quiet_validation():  # the rows were checked (and warned about) above
        record = read_dh(links, convention=convention, gravity=gravity, name=name, T_tip=tool, strict=strict)
    names = {f: rd.string(dh[f], "dh", f) for f in ("base_name", "tip_name") if dh.get(f) is not None}
    record = dataclasses.replace(record, **names)
    if dh.get("tip_pose") is not None:
        if tool is not None:
            raise rd.error("dh", "give either 'tool' or 'tip_pose', not both")
        return dataclasses.replace(record, T_tip=rd.pose(dh["tip_pose"], "dh.tip_pose"), source="yaml")
    return dataclasses.replace(record, source="yaml")


def _joints_robot(rd: _Reader, top: Mapping[str, Any], name: str, gravity: np.ndarray, strict: bool) -> RobotRecord:

    rows = top["joints"]
    if not isinstance(rows, list) or not rows:
        raise rd.error("", "field 'joints' must be a non-empty list")
    joints, bodies, link_names, frames = [], [], [], []
    for i, row in enumerate(rows):
        where = f"joints[{i}]"
        m = rd.mapping(row, where, _JOINT_KEYS)
        jname = rd.string(m.get("name", f"joint{i + 1}"), where, "name")
        if "type" not in m:
            raise rd.error(where, "missing field 'type'")
        jtype = m["type"]
        if jtype not in ("R", "P"):
            raise rd.error(where, f"unknown joint type {short_repr(jtype)} (expected 'R' or 'P')")
        placement = rd.pose(m["parent_pose"], f"{where}.parent_pose") if "parent_pose" in m else np.eye(4)
        axis = rd.vector(m.get("axis", [0.0, 0.0, 1.0]), 3, where, "axis")
        if not axis.any():
            raise rd.error(where, "field 'axis' is the zero vector")
        big = float(np.max(np.abs(axis)))
        norm = big * float(np.linalg.norm(axis / big))  # no underflow for tiny components
        if norm < _MIN_AXIS_NORM:
            raise rd.error(where, f"field 'axis' is too small to normalise (norm {norm:.3g})")
        if abs(norm - 1.0) > 1e-12:
            axis = axis / norm
        lw = f"{where}.link"
        if "link" not in m:
            raise rd.error(where, "missing field 'link'")
        link = rd.mapping(m["link"], lw, _LINK_KEYS)
        if "mass" not in link:
            raise rd.error(lw, "missing field 'mass'")
        mass = rd.number(link["mass"], lw, "mass")
        com = rd.lengths(link.get("com", [0.0, 0.0, 0.0]), 3, lw, "com")
        inertia = rd.inertia(link.get("inertia", [0.0, 0.0, 0.0]), lw)
        check_inertia(mass, inertia, f"{rd.src}: {lw}", strict=strict)
        lname = rd.string(link.get("name", f"link{i + 1}"), lw, "name")
        frames.append(rd.pose(link["frame"], f"{lw}.frame") if "frame" in link else np.eye(4))
        lim = rd.mapping(m.get("limits", {}), f"{where}.limits", _LIMIT_KEYS)
        lims = {f: rd.limit(lim[f], f"{where}.limits", f, jtype) for f in _LIMIT_KEYS if f in lim}
        joints.append(Joint(jname, jtype, axis, placement, **lims))
        bodies.append(Body(mass, com, inertia))
        link_names.append(lname)
    tip_name, T_tip = "tool", np.eye(4)
    if top.get("tip") is not None:
        tip = rd.mapping(top["tip"], "tip", ("name",) + _POSE_KEYS)
        if "name" in tip:
            tip_name = rd.string(tip["name"], "tip", "name")
        T_tip = rd.pose({k: v for k, v in tip.items() if k != "name"}, "tip")
    base_name = rd.string(top.get("base", "base"), "", "base")
    return RobotRecord(
        name=name,
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=gravity,
        link_names=tuple(link_names),
        link_frames=tuple(frames),
        T_tip=T_tip,
        base_name=base_name,
        tip_name=tip_name,
        source="yaml",
        strict=strict,
    )


# ---------------------------------------------------------------------------- writer
def _fl(a: Any) -> Any:
    """Plain Python floats (nested lists) for PyYAML."""
    arr = np.asarray(a, dtype=float)
    return float(arr) if arr.ndim == 0 else [_fl(x) for x in arr]


def _pose_dict(T: np.ndarray) -> dict[str, Any]:
    return {"xyz": _fl(T[:3, 3]), "rotation": _fl(T[:3, :3])}


def _same(r1: Any, r2: Any) -> bool:
    """Whether two robots (or records) hold bit-identical kinematic and inertial data."""
    if [(j.name, j.type) for j in r1.joints] != [(j.name, j.type) for j in r2.joints]:
        return False
    eq = np.array_equal
    if not (eq(r1.T_tip, r2.T_tip) and eq(r1.gravity, r2.gravity)):
        return False
    for j1, j2, b1, b2, f1, f2 in zip(r1.joints, r2.joints, r1.bodies, r2.bodies, r1.link_frames, r2.link_frames):
        if not (eq(j1.axis, j2.axis) and eq(j1.placement, j2.placement) and eq(f1, f2)):
            return False
        if not (b1.mass == b2.mass and eq(b1.com, b2.com) and eq(b1.inertia, b2.inertia)):
            return False
        if tuple(getattr(j1, f) for f in _LIMIT_KEYS) != tuple(getattr(j2, f) for f in _LIMIT_KEYS):
            return False
    return True


def _dh_doc(robot: Any) -> dict[str, Any] | None:
    """The ``dh:`` block of a DH robot, or None when it would not reproduce the robot exactly."""
    from robodyn.description.dh import _exact_trig_zero, read_dh

    rows = []
    for L in robot.dh:
        d = L.as_dict()
        if d.get("name") is None:
            d.pop("name", None)
        rows.append(d)
    block: dict[str, Any] = {"convention": robot.dh_convention, "links": rows}
    defaults = RobotRecord(name="", joints=(), bodies=())  # the names read_dh gives
    for f in ("base_name", "tip_name"):
        if getattr(robot, f) != getattr(defaults, f):
            block[f] = getattr(robot, f)
    try:
        with quiet_validation():
            rebuilt = read_dh(robot.dh, convention=robot.dh_convention, gravity=robot.gravity, name=robot.name,
                              strict=robot.strict)
    except DescriptionError:
        return None
    if not _same(dataclasses.replace(rebuilt, T_tip=robot.T_tip), robot) or rebuilt.link_names != robot.link_names:
        return None
    T_tip = np.asarray(robot.T_tip)
    if np.array_equal(rebuilt.T_tip, T_tip):
        return block
    # the tool in the last DH frame: T_tip = last @ tool; a few ulp corrections often make it exact
    last = np.asarray(robot.link_frames[-1]) if robot.dh_convention == "standard" else np.eye(4)
    inv = _rigid_inverse(last)
    tool = inv @ T_tip
    for _ in range(4):
        err = T_tip - _exact_trig_zero(last @ tool)
        if not err.any():
            block["tool"] = _fl(tool)
            return block
        tool = tool + inv @ err
    block["tip_pose"] = _pose_dict(T_tip)
    return block


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def _elastic_doc(model: Any) -> dict[str, Any]:
    """The ``elastic:`` section of an elastic-joint robot (damping and name only when not the defaults)."""
    doc: dict[str, Any] = {"stiffness": _fl(model.stiffness), "motor_inertia": _fl(model.motor_inertia)}
    if np.any(np.asarray(model.damping) != 0.0):
        doc["damping"] = _fl(model.damping)
    if model.name != f"{model.robot.name}_elastic":
        doc["name"] = model.name
    return doc


def robot_to_yaml(robot: Any) -> str:
    """The robodyn YAML text of a robot (SI units), read back by :func:`robodyn.robot_from_yaml` exactly.

    Parameters
    ----------
    robot : Robot or ElasticJointRobot
        Any robot. A DH robot is written as its DH table (``dh:``) when that reproduces every
        array bit for bit (it does for robots built by :meth:`Robot.from_dh`); every other robot
        is written in the ``joints:`` form with rotation matrices. An elastic-joint robot is
        written as its links' robot plus an ``elastic:`` section (stiffness, motor_inertia,
        damping when not zero, name when not the default ``<robot name>_elastic``).

    Returns
    -------
    str
        YAML text. Floats are written with ``repr`` (shortest exact form), infinite limits as
        ``.inf``. Motors (rotor inertias, ratios, coupling) and friction coefficients are
        written too.
    """
    elastic = None
    if hasattr(robot, "stiffness") and hasattr(robot, "robot"):  # an ElasticJointRobot (no model import here)
        elastic, robot = _elastic_doc(robot), robot.robot
    doc: dict[str, Any] = {
        "name": robot.name,
        "gravity": _fl(robot.gravity),
        "units": {"angle": "rad", "length": "m"},
    }
    dh = _dh_doc(robot) if robot.dh is not None else None
    if dh is not None:
        doc["dh"] = dh
    else:
        doc["base"] = robot.base_name
        rows = []
        for j, b, lname, F in zip(robot.joints, robot.bodies, robot.link_names, robot.link_frames):
            link: dict[str, Any] = {
                "name": lname,
                "mass": float(b.mass),
                "com": _fl(b.com),
                "inertia": _fl(b.inertia),
            }
            if not np.array_equal(F, np.eye(4)):
                link["frame"] = _pose_dict(F)
            rows.append(
                {
                    "name": j.name,
                    "type": j.type,
                    "parent_pose": _pose_dict(j.placement),
                    "axis": _fl(j.axis),
                    "link": link,
                    "limits": {f: float(getattr(j, f)) for f in _LIMIT_KEYS},
                }
            )
        doc["joints"] = rows
        doc["tip"] = {"name": robot.tip_name, **_pose_dict(robot.T_tip)}
    if robot.motors is not None:
        m = robot.motors
        doc["motors"] = {"inertia": _fl(m.inertia), "ratio": _fl(m.ratio)}
        if not np.array_equal(m.coupling, np.diag(m.ratio)):
            doc["motors"]["coupling"] = _fl(m.coupling)
        if m.model != "simplified":  # the complete rotor model: every rotor field, exactly
            doc["motors"]["model"] = m.model
            doc["motors"]["rotor_mass"] = _fl(m.rotor_mass)
            doc["motors"]["rotor_transverse_inertia"] = _fl(m.rotor_transverse_inertia)
            doc["motors"]["rotor_frames"] = [_pose_dict(F) for F in m.rotor_frames]
    if robot.friction is not None:
        fr = robot.friction
        doc["friction"] = {k: _fl(getattr(fr, k)) for k in _FRICTION_KEYS}
        C = np.asarray(fr.coulomb)
        if np.array_equal(C[:, 0], C[:, 1]):
            doc["friction"]["coulomb"] = _fl(C[:, 0])
        if fr.model != "static":  # static friction files stay as they were
            doc["friction"]["model"] = fr.model
            for k in _LUGRE_KEYS:
                doc["friction"][k] = _fl(getattr(fr, k))
    if elastic is not None:
        doc["elastic"] = elastic
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100)
    if yaml.safe_load(text) != doc:
        # PyYAML writes some characters unescaped where YAML reads them otherwise (U+0085 in a
        # single-quoted name becomes a line break, folded into a space): escape every non-ASCII one
        text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, allow_unicode=False, width=100)
    return text


def save_yaml(robot: Any, path: str | os.PathLike[str]) -> None:
    """Write :func:`robot_to_yaml` of ``robot`` to ``path`` (UTF-8)."""
    Path(path).write_text(robot_to_yaml(robot), encoding="utf-8")
