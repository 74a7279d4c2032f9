"""The hostile-input corpus of the readers: every malformed or hostile URDF text, YAML text and
path below gives exactly one ``rd.DescriptionError`` (the class is checked exactly) with a
message fragment, quickly — or loads correctly (the acceptance table).

Each row is ``(id, reader, source, fragment)``: ``reader`` is ``"urdf"``
(``rd.Robot.from_urdf``), ``"yaml"`` (``rd.robot_from_yaml``) or ``"load"`` (``rd.load``);
``source`` is the input or a function of the test's temporary folder that makes it (files,
named pipes, links); ``fragment`` must occur in the message, and every message of a file names
that file. Every row must finish within :data:`BUDGET` seconds and never block (named pipes are
opened under an alarm).
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import robodyn as rd
from robodyn.cli.main import main
from robodyn.description.load import MAX_FILE_BYTES
from robodyn.errors import short_repr
from robodyn.description.urdf import _parse_document
from robodyn.description.yamlfile import MAX_ALIAS_NODES

#: time allowed to any one row, s (each takes milliseconds; the bound catches stalls)
BUDGET = 2.0

# ---------------------------------------------------------------------------- documents
INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
    "</inertial>"
)


def arm(robot: str = "arm", joint: str = "j1", link: str = "l1", decl: str = "") -> str:
    """A valid one-joint URDF whose robot, joint and moving link have the given names."""
    return (
        f'{decl}<robot name="{robot}"><link name="base"/><link name="{link}">{INERTIAL}</link>'
        f'<joint name="{joint}" type="revolute"><parent link="base"/><child link="{link}"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )


def decl(encoding: str) -> str:
    return f'<?xml version="1.0" encoding="{encoding}"?>'


DTD = '<!DOCTYPE robot [<!ENTITY e "x">]>'
WITH_DTD = '<?xml version="1.0"?>' + DTD + arm(robot="&e;")
XML_LAUGHS = (
    '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
    + "".join(f'<!ENTITY lol{i} "{("&lol" + str(i - 1) + ";") * 10 if i > 1 else "&lol;" * 10}">' for i in range(1, 10))
    + ']><robot name="&lol9;"/>'
)
YAML_OK = "name: arm\njoints:\n  - {name: q1, type: R, link: {name: l1, mass: 1}}\n"
JOINT = "joints:\n  - {type: R, link: {mass: 1}}\n"


def yaml_laughs() -> str:
    """The YAML "billion laughs": 9 levels of 9 aliases each, about 500 bytes, 9**9 strings."""
    levels = ["&a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for prev, cur in zip("abcdefgh", "bcdefghi"):
        levels.append(f"&{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "name: [" + ", ".join(levels) + "]\n" + JOINT


def merge_bomb() -> str:
    """Merge keys (``<<``) that double a mapping 20 times."""
    lines = ["base: &m0 {x: 1, y: 2}"]
    for i in range(1, 21):
        lines.append(f"k{i}: &m{i} {{<<: [*m{i - 1}, *m{i - 1}], z{i}: 0}}")
    return "\n".join(lines) + "\n" + JOINT


# ---------------------------------------------------------------------------- files
def write(name: str, data: str | bytes) -> Callable[[Path], str]:
    """A maker: the file ``name`` in the temporary folder holding ``data``; returns its path."""

    def make(tmp: Path) -> str:
        p = tmp / name
        p.write_bytes(data.encode() if isinstance(data, str) else data)
        return str(p)

    return make


def fifo(name: str) -> Callable[[Path], str]:
    def make(tmp: Path) -> str:
        p = tmp / name
        os.mkfifo(p)
        return str(p)

    return make


def loop(name: str) -> Callable[[Path], str]:
    def make(tmp: Path) -> str:
        a, b = tmp / name, tmp / ("other-" + name)
        a.symlink_to(b)
        b.symlink_to(a)
        return str(a)

    return make


def dangling(name: str) -> Callable[[Path], str]:
    def make(tmp: Path) -> str:
        (tmp / name).symlink_to(tmp / "gone.urdf")
        return str(tmp / name)

    return make


def folder(name: str) -> Callable[[Path], str]:
    def make(tmp: Path) -> str:
        (tmp / name).mkdir()
        return str(tmp / name)

    return make


def sparse(name: str, size: int) -> Callable[[Path], str]:
    """A file of ``size`` bytes that takes no room on disk."""

    def make(tmp: Path) -> str:
        p = tmp / name
        with open(p, "wb") as fh:
            fh.write(b"<robot>")
            fh.truncate(size)
        return str(p)

    return make


def under_a_file(tmp: Path) -> str:
    (tmp / "plain").write_text(YAML_OK)
    return str(tmp / "plain" / "robot.yaml")


def device(path: str) -> Callable[[Path], str]:
    def make(tmp: Path) -> str:
        if not os.path.exists(path):
            pytest.skip(f"no {path}")
        return path

    return make


# ---------------------------------------------------------------------------- the corpus
NAMED_PIPE = "not a regular file (a named pipe;"
CHAR_DEVICE = "not a regular file (a character device;"
REFUSED_DTD = "document type declarations and entities are not allowed (found '<!DOCTYPE')"

CORPUS: list[tuple[str, str, Any, str]] = [
    # --- DTDs and entities, in every encoding (the refusal comes from the parser)
    ("dtd-utf8", "urdf", WITH_DTD, REFUSED_DTD),
    ("dtd-utf8-bytes", "urdf", WITH_DTD.encode(), REFUSED_DTD),
    ("dtd-utf16-bom", "urdf", WITH_DTD.encode("utf-16"), REFUSED_DTD),
    ("dtd-utf16le-no-bom", "urdf", WITH_DTD.encode("utf-16-le"), REFUSED_DTD),
    ("dtd-utf16be-no-bom-no-decl", "urdf", (DTD + arm()).encode("utf-16-be"), REFUSED_DTD),
    ("dtd-utf16-declared", "urdf", (decl("UTF-16") + DTD + arm()).encode("utf-16"), REFUSED_DTD),
    ("dtd-utf32-bom", "urdf", WITH_DTD.encode("utf-32"), REFUSED_DTD),
    ("dtd-utf16-file", "load", write("arm.urdf", WITH_DTD.encode("utf-16")), REFUSED_DTD),
    ("dtd-utf16-file-sniffed", "load", write("arm.xml", WITH_DTD.encode("utf-16-le")), REFUSED_DTD),
    ("dtd-latin1", "urdf", (decl("ISO-8859-1") + DTD + arm()).encode("latin-1"), REFUSED_DTD),
    ("xxe-system", "urdf", '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"/>',
     REFUSED_DTD),
    ("xxe-parameter", "urdf", '<!DOCTYPE r [<!ENTITY % p SYSTEM "http://example.invalid/x.dtd"> %p;]><robot/>', REFUSED_DTD),
    ("xml-billion-laughs", "urdf", XML_LAUGHS, REFUSED_DTD),
    ("doctype-public", "urdf", '<!DOCTYPE robot PUBLIC "-//x//y" "http://example.invalid/r.dtd"><robot/>', REFUSED_DTD),
    ("entity-misplaced", "urdf", '<robot name="x"><!ENTITY e "x"></robot>',
     "document type declarations and entities are not allowed (found '<!ENTITY')"),
    ("dtd-after-root", "urdf", arm() + "\n<!DOCTYPE x>", REFUSED_DTD),
    ("dtd-lower-case-in-element", "urdf", "<robot><a>\n<!doctype x></a></robot>", REFUSED_DTD),
    ("dtd-in-comment-real-error", "urdf", "<!-- <!DOCTYPE --><robot><a></robot>",
     "URDF: malformed XML at line 1, column 30: mismatched tag"),
    ("entity-undefined", "urdf", '<robot name="&x;"/>', "URDF: malformed XML at line 1, column 0: undefined entity"),
    ("charref-escape", "urdf", '<robot name="a&#27;b"/>', "reference to invalid character number"),
    # --- encodings
    ("enc-unknown", "urdf", (decl("foo-bar") + arm()).encode(), "URDF: unknown encoding 'foo-bar' in the XML declaration"),
    ("enc-unknown-file", "load", write("enc.urdf", decl("klingon") + arm()), "unknown encoding 'klingon' in the XML declaration"),
    ("enc-utf7", "urdf", (decl("utf-7") + arm()).encode(), "unsupported encoding 'utf-7' in the XML declaration"),
    ("enc-ebcdic", "urdf", (decl("cp037") + arm()).encode(), "unsupported encoding 'cp037'"),
    ("enc-rot13", "urdf", (decl("rot13") + arm()).encode(), "'rot13' in the XML declaration is not a text encoding"),
    ("enc-base64", "urdf", (decl("base64") + arm()).encode(), "'base64' in the XML declaration is not a text encoding"),
    ("enc-utf32-declared-ascii", "urdf", (decl("utf-32") + arm()).encode(),
     "the XML declaration says encoding 'utf-32', but the document is byte-oriented"),
    ("enc-utf16-declared-ascii", "urdf", (decl("UTF-16") + arm()).encode(),
     "the XML declaration says encoding 'UTF-16', but the document is byte-oriented"),
    ("enc-utf8-declared-utf16", "urdf", (decl("UTF-8") + arm()).encode("utf-16"),
     "the XML declaration says encoding 'UTF-8', but the document is UTF-16 text"),
    ("enc-bom-mismatch", "urdf", b"\xef\xbb\xbf" + (decl("ISO-8859-1") + arm()).encode(),
     "starts with a UTF-8 byte-order mark but declares encoding 'ISO-8859-1'"),
    ("enc-bad-name", "urdf", (decl("x y") + arm()).encode(), "invalid encoding name 'x y' in the XML declaration"),
    ("enc-not-utf8", "urdf", arm(robot="caf\xe9").encode("latin-1"),
     "URDF: not valid UTF-8 text (byte 0xe9 at offset 16: invalid continuation byte); declare the encoding"),
    ("enc-not-shift-jis", "urdf", (decl("shift_jis")).encode() + b"<robot name='\x81\xff'/>",
     "not valid shift_jis text (byte 0x81 at offset"),
    ("enc-lone-surrogate", "urdf", arm(robot="\ud800"), "the text holds U+D800 (a lone surrogate, not a character)"),
    # --- malformed XML
    ("xml-mismatched", "urdf", "<robot name='x'><link name='a'></robot>", "URDF: malformed XML at line 1, column 33: mismatched tag"),
    ("xml-mismatched-file", "load", write("bad.urdf", '<?xml version="1.0"?>\n<robot>\n <link>\n</robot>\n'),
     "malformed XML at line 4, column 2: mismatched tag"),
    ("xml-empty-bytes", "urdf", b"", "URDF: malformed XML at line 1, column 0: no element found"),
    ("xml-empty-file", "load", write("empty.urdf", ""), "malformed XML at line 1, column 0: no element found"),
    ("xml-unclosed", "urdf", "<", "URDF: malformed XML at line 1, column 0: unclosed token"),
    ("xml-two-roots", "urdf", arm() + arm(), "junk after document element"),
    ("xml-wrong-root", "urdf", "<sdf version='1.6'/>", "URDF: root element is <sdf>, expected <robot>"),
    ("xml-namespaced-root", "urdf", '<robot xmlns="http://example.invalid/ns"/>',
     "root element is <{http://example.invalid/ns}robot>, expected <robot>"),
    ("xml-huge-root", "urdf", "<" + "r" * 100_000 + "/>", "URDF: root element is 'rrrrrrrrrrrr"),
    ("xml-deep", "urdf", "<robot>" + "<a>" * 100_000 + "</a>" * 100_000 + "</robot>",
     "URDF: elements nested more than 1000 levels deep"),
    ("xml-huge-number", "urdf", arm().replace('xyz="0 0 1"', 'xyz="0 0 1e400"'), "'1e400' is NaN or infinite"),
    ("xml-binary", "urdf", bytes(range(256)) * 4, "URDF: "),
    # --- strings that are neither XML nor a path
    ("str-long", "urdf", "x" * 10_000,
     "URDF: got a string that is neither XML text (it starts with 'x', not '<') nor a file path "
     "(it is 10000 characters long, too long for a path)"),
    ("str-long-load", "load", "x" * 10_000, "is not a file path (it is 10000 characters long, too long for a path)"),
    ("str-long-yaml-text", "yaml", "x" * 10_000, "expected a mapping, got the string 'xxxxxxxx"),
    ("str-nul", "urdf", "arm\x00.urdf", "nor a file path (it contains a NUL character)"),
    ("str-nul-load", "load", "arm\x00.urdf", "load: 'arm\\x00.urdf' is not a file path (it contains a NUL character)"),
    ("str-nul-yaml", "yaml", "arm\x00.yaml", "YAML: 'arm\\x00.yaml' is not a file path: it contains a NUL character"),
    ("str-nul-yaml-text", "yaml", "name: a\x00\n" + JOINT, "YAML: invalid YAML at line 1, column 8: character U+0000 is not allowed"),
    ("str-lines", "urdf", "robot name='x'\nlink", "(it has several lines and names no file)"),
    ("str-lines-load", "load", YAML_OK, "(it has several lines and names no file), nor a built-in model name"),
    ("str-long-name", "load", "p" * 200, "unknown robot 'pppppppp"),
    ("str-component", "urdf", "a" * 300 + ".urdf", "(a path component is longer than 255 bytes)"),
    ("str-component-load", "load", "a" * 300 + ".yaml", "a path component is longer than 255 bytes"),
    ("str-not-a-source", "urdf", 42, "URDF: expected a file path or an XML string, got int"),
    ("str-not-a-source-load", "load", 4.5, "load: expected a path or a model name, got float"),
    # --- YAML
    ("yaml-not-utf8-file", "load", write("latin.yaml", "name: caf\xe9\n".encode("latin-1") + JOINT.encode()),
     "not a UTF-8 text file (byte 0xe9 at offset 9; YAML files must be UTF-8)"),
    ("yaml-utf16-file", "load", write("wide.yaml", YAML_OK.encode("utf-16")),
     "UTF-16 text (byte-order mark); YAML files must be UTF-8"),
    ("yaml-utf32-file", "yaml", write("wide32.yml", YAML_OK.encode("utf-32")), "UTF-32 text (byte-order mark)"),
    ("yaml-nul-file", "load", write("nul.yaml", YAML_OK + "\x00"), "not a text file (YAML expected)"),
    ("yaml-duplicate-key", "yaml", "name: a\nname: b\n" + JOINT, "YAML: invalid YAML at line 2, column 1: found duplicate key 'name'"),
    ("yaml-duplicate-key-file", "load", write("dup.yaml", "name: a\nname: b\n" + JOINT), "found duplicate key 'name'"),
    ("yaml-scalar", "yaml", "42\n", "YAML: expected a mapping, got int"),
    ("yaml-list", "yaml", "- 1\n- 2\n", "YAML: expected a mapping, got list"),
    ("yaml-string", "yaml", "robot", "YAML: expected a mapping, got the string 'robot' (and no file of that name exists)"),
    ("yaml-scalar-file", "load", write("scalar.yaml", "just text\n"), "expected a mapping, got string"),
    ("yaml-empty-file", "load", write("empty.yaml", ""), "empty document"),
    ("yaml-huge-float", "yaml", JOINT.replace("mass: 1", "mass: 1e999"), "field 'mass' is NaN or infinite"),
    ("yaml-long-int", "yaml", JOINT.replace("mass: 1", "mass: 1" + "0" * 400), "field 'mass' is too large to be a float"),
    ("yaml-too-long-int", "yaml", JOINT.replace("mass: 1", "mass: 1" + "0" * 5000),
     "invalid YAML at line 2, column 28: integer of 5001 characters is too long to read"),
    ("yaml-huge-hex", "yaml", JOINT.replace("mass: 1", "mass: 0x" + "f" * 100_000), "field 'mass' is too large to be a float"),
    ("yaml-huge-hex-echoed", "yaml", "name: 0x" + "f" * 100_000 + "\n" + JOINT,
     "field 'name' must be a string, got <integer of 400000 bits>"),
    ("yaml-deep-lists", "yaml", "name: " + "[" * 10_000 + "]" * 10_000 + "\n" + JOINT, "YAML: invalid YAML: nested too deeply"),
    ("yaml-deep-maps", "yaml", "name: " + "{a: " * 10_000 + "1" + "}" * 10_000 + "\n" + JOINT, "invalid YAML: nested too deeply"),
    ("yaml-deep-block", "yaml", "".join("  " * i + "-\n" for i in range(300)), "invalid YAML: nested too deeply"),
    ("yaml-deep-unclosed", "yaml", "[" * 1_000_000, "invalid YAML: nested too deeply"),
    ("yaml-billion-laughs", "yaml", yaml_laughs(), f"aliases expand to more than {MAX_ALIAS_NODES} nodes"),
    ("yaml-billion-laughs-file", "load", write("lol.yaml", yaml_laughs()), f"aliases expand to more than {MAX_ALIAS_NODES} nodes"),
    ("yaml-merge-bomb", "yaml", merge_bomb(), f"aliases expand to more than {MAX_ALIAS_NODES} nodes"),
    ("yaml-recursive-alias", "yaml", "name: &a [*a]\n" + JOINT, "alias *a is used inside the node it names (a recursive structure)"),
    ("yaml-recursive-merge", "yaml", "joints: &j\n  - {<<: *j, type: R}\n", "alias *j is used inside the node it names"),
    ("yaml-undefined-alias", "yaml", "name: *nope\n" + JOINT, "found undefined alias 'nope'"),
    ("yaml-bad-date", "yaml", "name: 2001-13-45\n" + JOINT, "invalid YAML at line 1, column 7: cannot read the value '2001-13-45'"),
    ("yaml-long-list-echoed", "yaml", "name: [" + ", ".join(["1"] * 20_000) + "]\n" + JOINT,
     "field 'name' must be a string, got [1, 1, 1, 1"),
    ("yaml-long-key-echoed", "yaml", "? " + "k" * 100_000 + "\n: 1\n" + JOINT, "unknown field 'kkkkkkkkkk"),
    ("yaml-long-unit-echoed", "yaml", "units: {angle: " + "d" * 100_000 + "}\n" + JOINT, "unknown angle unit 'dddddd"),
    ("yaml-python-tag", "yaml", "name: !!python/object/apply:os.system ['true']\n" + JOINT, "could not determine a constructor"),
    ("yaml-two-documents", "yaml", YAML_OK + "---\n" + YAML_OK, "invalid YAML at line 4, column 1: but found another document"),
    ("yaml-raw-escape", "yaml", JOINT + "name: a\x1bb\n", "invalid YAML at line 3, column 8: character U+001B is not allowed in YAML"),
    ("yaml-tab", "yaml", "joints:\n\t- {type: R}\n", "found character '\\t' that cannot start any token"),
    ("yaml-binary-tag", "yaml", "name: !!binary 'AAA'\n" + JOINT, "failed to decode base64 data"),
    ("yaml-set-name", "yaml", "name: !!set {a}\n" + JOINT, "field 'name' must be a string, got {'a'}"),
    # --- paths
    ("path-directory", "load", folder("d"), "is a directory (a URDF or YAML file expected)"),
    ("path-directory-urdf", "urdf", folder("d.urdf"), "is a directory (a URDF file expected)"),
    ("path-directory-yaml", "yaml", folder("d.yaml"), "is a directory (a YAML file expected)"),
    ("path-fifo", "load", fifo("pipe"), NAMED_PIPE),
    ("path-fifo-yaml-suffix", "load", fifo("pipe.yaml"), NAMED_PIPE),
    ("path-fifo-urdf-suffix", "load", fifo("pipe.urdf"), NAMED_PIPE),
    ("path-fifo-urdf", "urdf", fifo("pipe2"), NAMED_PIPE),
    ("path-fifo-yaml", "yaml", fifo("pipe3"), NAMED_PIPE),
    ("path-dev-zero", "load", device("/dev/zero"), CHAR_DEVICE),
    ("path-dev-urandom", "urdf", device("/dev/urandom"), CHAR_DEVICE),
    ("path-dev-zero-yaml", "yaml", device("/dev/zero"), CHAR_DEVICE),
    ("path-dev-null", "load", device("/dev/null"), CHAR_DEVICE),
    ("path-symlink-loop", "load", loop("loop"), "too many levels of symbolic links (a symbolic link loop?)"),
    ("path-symlink-loop-urdf", "load", loop("loop.urdf"), "too many levels of symbolic links"),
    ("path-symlink-loop-yaml", "yaml", loop("loop.yaml"), "too many levels of symbolic links"),
    ("path-symlink-loop-from-urdf", "urdf", loop("loop2"), "too many levels of symbolic links"),
    ("path-dangling-link", "load", dangling("gone-link.urdf"), "(a symbolic link to a missing file)"),
    ("path-under-a-file", "load", under_a_file, "(a part of the path is not a directory)"),
    ("path-too-big", "load", sparse("big.urdf", MAX_FILE_BYTES + 1), "file larger than 64 MiB"),
    ("path-binary", "load", write("program", b"\x7fELF\x02\x01\x01\x00" + bytes(range(256))), "not a text file (URDF or YAML expected)"),
    ("path-missing", "load", lambda tmp: str(tmp / "nope.urdf"), "file not found: '"),
]


def _run(reader: str, source: Any) -> Any:
    if reader == "urdf":
        return rd.Robot.from_urdf(source)
    if reader == "yaml":
        return rd.robot_from_yaml(source)
    return rd.load(source)


class _Alarm(Exception):
    pass


def _guarded(fn: Callable[[], Any], seconds: float) -> Any:
    """``fn()`` under an alarm: a call that blocks (e.g. opening a named pipe) fails the test."""

    def ring(signum: int, frame: Any) -> None:
        raise _Alarm(f"blocked for more than {seconds} s")

    old = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("case_id, reader, source, fragment", CORPUS, ids=[c[0] for c in CORPUS])
def test_corpus(case_id, reader, source, fragment, tmp_path):
    src = source(tmp_path) if callable(source) else source
    # the budget is this process's CPU time (the work of the reader), not the wall clock, which
    # other jobs on a shared machine stretch (measured 0.5 s alone, 2.9 s wall under load);
    # _guarded's wall-clock timeout still catches a stall
    t0 = time.process_time()
    with pytest.raises(rd.RobodynError) as info:
        _guarded(lambda: _run(reader, src), 10.0)
    elapsed = time.process_time() - t0
    assert type(info.value) is rd.DescriptionError
    message = str(info.value)
    assert fragment in message
    assert len(message) < 600  # values are echoed shortened
    if callable(source):
        assert src in message or repr(src) in message  # the file is named
    assert elapsed < BUDGET, f"{case_id} took {elapsed:.2f} s"


def test_billion_laughs_is_refused_fast():
    text = yaml_laughs()
    assert len(text) < 600
    t0 = time.perf_counter()
    with pytest.raises(rd.DescriptionError, match=r"^YAML: invalid YAML at line 1, column \d+: aliases expand to more than"):
        rd.robot_from_yaml(text)
    assert time.perf_counter() - t0 < 0.5


def test_a_socket_is_not_a_file():
    with tempfile.TemporaryDirectory(dir="/tmp") as d:  # short path: AF_UNIX names have 108 bytes
        path = os.path.join(d, "s.urdf")
        s = socket.socket(socket.AF_UNIX)
        try:
            s.bind(path)
        except OSError:
            pytest.skip("cannot bind a unix socket here")
        try:
            with pytest.raises(rd.DescriptionError, match=r"not a regular file \(a socket; a URDF file expected\)"):
                rd.load(path)
        finally:
            s.close()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file(tmp_path):
    p = tmp_path / "secret.urdf"
    p.write_text(arm())
    p.chmod(0)
    with pytest.raises(rd.DescriptionError, match="permission denied"):
        rd.load(p)


def test_a_fifo_swapped_in_after_the_check_does_not_block(tmp_path, monkeypatch):
    """The file is opened non-blocking and checked again on the open descriptor."""
    from robodyn.description import load as load_mod

    p = tmp_path / "arm.urdf"
    os.mkfifo(p)
    monkeypatch.setattr(load_mod, "check_file", lambda source, what: Path(source))
    with pytest.raises(rd.DescriptionError, match=r"arm\.urdf: not a regular file \(a named pipe; a URDF file expected\)"):
        _guarded(lambda: rd.Robot.from_urdf(p), 5.0)


# ---------------------------------------------------------------------------- accepted
ACCEPTED: list[tuple[str, str, Any, str]] = [
    # (id, reader, source, expected robot name)
    ("bom-string", "urdf", "\ufeff" + arm(robot="bom"), "bom"),
    ("bom-string-load", "load", "\ufeff" + arm(robot="bom"), "bom"),
    ("bom-blank-decl-string", "urdf", "\ufeff\n  " + decl("UTF-8") + arm(robot="bom"), "bom"),
    ("blank-decl-string", "urdf", "\n  " + decl("UTF-8") + arm(robot="ws"), "ws"),
    ("str-with-foreign-decl", "urdf", decl("shift_jis") + arm(robot="ロボット"), "ロボット"),  # text is decoded already
    ("utf16-bom", "urdf", (decl("UTF-16") + arm(robot="épaule")).encode("utf-16"), "épaule"),
    ("utf16le-no-bom", "urdf", arm(robot="le").encode("utf-16-le"), "le"),
    ("utf16be-no-bom-blanks", "urdf", ("\n  " + arm(robot="be")).encode("utf-16-be"), "be"),
    ("utf16-file", "load", write("wide.urdf", arm(robot="wide").encode("utf-16")), "wide"),
    ("utf16-file-sniffed", "load", write("wide.xml", arm(robot="sniffed").encode("utf-16-le")), "sniffed"),
    ("utf32-bom", "urdf", arm(robot="w32").encode("utf-32"), "w32"),
    ("utf32le-no-bom", "urdf", arm(robot="w32le").encode("utf-32-le"), "w32le"),
    ("utf8-bom-bytes", "urdf", b"\xef\xbb\xbf" + (decl("utf-8") + arm(robot="b8")).encode(), "b8"),
    ("latin-9", "urdf", (decl("Latin-9") + arm(robot="€uro")).encode("iso-8859-15"), "€uro"),
    ("iso-8859-15", "urdf", (decl("ISO-8859-15") + arm(robot="€")).encode("iso-8859-15"), "€"),
    ("latin-1", "load", write("l1.urdf", (decl("ISO-8859-1") + arm(robot="café")).encode("latin-1")), "café"),
    ("windows-1252", "urdf", (decl("windows-1252") + arm(robot="€")).encode("cp1252"), "€"),
    ("shift-jis", "urdf", (decl("Shift_JIS") + arm(robot="ロボット")).encode("shift_jis"), "ロボット"),
    ("euc-jp", "urdf", (decl("EUC-JP") + arm(robot="ロボ")).encode("euc-jp"), "ロボ"),
    ("doctype-in-a-comment", "urdf", "<!-- no <!DOCTYPE here -->" + arm(robot="c"), "c"),
    ("doctype-in-an-attribute", "urdf", arm(robot="&lt;!DOCTYPE"), "<!DOCTYPE"),
    ("yaml-bom-text", "yaml", "\ufeff" + YAML_OK, "arm"),
    ("yaml-shared-link", "yaml", "joints:\n  - &j {type: R, link: {mass: 1, inertia: [1, 1, 1]}}\n" + "  - *j\n" * 200, "robot"),
    ("yaml-unicode-name", "yaml", 'name: "ロボット_é"\n' + JOINT, "ロボット_é"),
]


@pytest.mark.parametrize("case_id, reader, source, name", ACCEPTED, ids=[c[0] for c in ACCEPTED])
def test_accepted(case_id, reader, source, name, tmp_path):
    src = source(tmp_path) if callable(source) else source
    robot = _run(reader, src)
    assert robot.name == name
    assert robot.n >= 1


# ---------------------------------------------------------------------------- size
def _links_document(n: int, *, shape: str) -> str:
    """A URDF with ``n + 2`` links: a ``star`` of n fixed children of the base, or a ``flat`` list
    of n links that no joint uses, plus one revolute joint to a massive tip."""
    parts = ['<robot name="big"><link name="base"/>', f'<link name="tip">{INERTIAL}</link>']
    parts += [f'<link name="l{i}"/>' for i in range(n)]
    if shape == "star":
        parts += [f'<joint name="f{i}" type="fixed"><parent link="base"/><child link="l{i}"/></joint>' for i in range(n)]
    parts.append('<joint name="j" type="revolute"><parent link="base"/><child link="tip"/></joint></robot>')
    return "".join(parts)


def test_100k_links_parse_quickly():
    doc = _links_document(100_000, shape="star")
    assert len(doc) > 5_000_000
    t0 = time.process_time()  # CPU time: the machine may be shared (see test_corpus)
    root = _parse_document(doc, "URDF")
    elapsed = time.process_time() - t0
    assert len(root.findall("link")) == 100_002
    assert elapsed < 5.0, f"parsing 100k links took {elapsed:.2f} s"  # measured 0.5 s


def test_100k_links_load_without_stalling(tmp_path):
    p = tmp_path / "big.urdf"
    p.write_text(_links_document(100_000, shape="star"))
    t0 = time.process_time()  # CPU time: the machine may be shared (see test_corpus)
    robot = rd.load(p, tip="tip")
    elapsed = time.process_time() - t0
    assert robot.n == 1 and robot.joint_names == ("j",)
    assert elapsed < 10.0, f"loading 100k links took {elapsed:.2f} s"  # measured 2 s


# ---------------------------------------------------------------------------- terminal safety
HOSTILE_NAMES = {
    "ESC": "arm\x1b]0;owned\x07",      # set the terminal title
    "clear": "\x1b[2J\x1b[H",           # clear the screen
    "BEL": "bell\x07",
    "CR": "ok\rFAKE",                  # overwrite the start of the line
    "LF": "x\n  99  forged",            # forge a table line
    "bidi": "link\u202egnp.exe",       # right-to-left override
    "NEL": "a\x85b",
    "surrogate-free wide": "ロボット",  # ordinary letters stay as they are
}


def _assert_terminal_safe(text: str) -> None:
    for line in text.split("\n"):
        assert line.isprintable(), repr(line)


def _yaml_quoted(s: str) -> str:
    return '"' + s.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'


@pytest.mark.parametrize("key", list(HOSTILE_NAMES))
def test_summary_escapes_names_from_yaml(key):
    bad = HOSTILE_NAMES[key]
    q = _yaml_quoted(bad)
    robot = rd.robot_from_yaml(f"name: {q}\njoints:\n  - {{name: {q}, type: R, link: {{name: {q}, mass: 1}}}}\n")
    assert robot.name == bad and robot.joint_names == (bad,)  # names are kept as data
    text = robot.summary()
    _assert_terminal_safe(text)
    assert len(text.split("\n")) == len(rd.robot_from_yaml(YAML_OK).summary().split("\n"))  # no forged lines
    if bad.isprintable():
        assert text.startswith(bad + ": 1 joint")
    else:
        assert "\x1b" not in text and "\r" not in text and "\u202e" not in text
        escaped = bad.encode("unicode_escape").decode("ascii")
        assert text.startswith(escaped + ": 1 joint")


def test_summary_escapes_names_from_urdf():
    doc = arm(robot="r&#10;&#13;\u202e&#9;x", joint="j\u202e1", link="l&#10;  2  fake")
    robot = rd.Robot.from_urdf(doc)
    assert robot.name == "r\n\r\u202e\tx"
    text = robot.summary()
    _assert_terminal_safe(text)
    assert text.startswith("r\\n\\r\\u202e\\tx: 1 joint (R), source urdf")
    assert "j\\u202e1" in text and "l\\n  2  fake" in text[:400]


def test_show_escapes_names(tmp_path, capsys):
    p = tmp_path / "evil.yaml"
    q = _yaml_quoted("\x1b]0;owned\x07\x1b[2J")
    p.write_text(f"name: {q}\njoints:\n  - {{name: {q}, type: R, link: {{name: ok, mass: 1}}}}\n")
    assert main(["show", str(p)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert out.startswith("\\x1b]0;owned\\x07\\x1b[2J: 1 joint (R), source yaml")


@pytest.mark.parametrize(
    "arg, fragment",
    [
        ("x" * 10_000, "is not a file path (it is 10000 characters long, too long for a path)"),
        ("arm\nname", "(it has several lines and names no file)"),
    ],
    ids=["long", "lines"],
)
def test_show_refuses_strings_that_are_no_path(arg, fragment, capsys):
    assert main(["show", arg]) == 1
    err = capsys.readouterr().err
    assert err.startswith("DescriptionError: load: ") and fragment in err
    assert err.count("\n") == 1 and len(err) < 400


def test_show_on_a_fifo_does_not_block(tmp_path, capsys):
    p = tmp_path / "pipe.urdf"
    os.mkfifo(p)
    assert _guarded(lambda: main(["show", str(p)]), 5.0) == 1
    assert capsys.readouterr().err.startswith(f"DescriptionError: {p}: not a regular file (a named pipe;")


def test_show_bom_xml_string(capsys):
    assert main(["show", "\ufeff" + arm(robot="bom")]) == 0
    assert capsys.readouterr().out.startswith("bom: 1 joint (R), source urdf")


# ---------------------------------------------------------------------------- short_repr
@pytest.mark.parametrize(
    "value",
    [None, True, 1.5, -3, "a'b\"c", [1, [2, (3,)], {"k": {1, 2}}], (), set(), frozenset({1}), {"a": [None]}, b"\x00x"],
)
def test_short_repr_is_repr_when_short(value):
    assert short_repr(value) == repr(value)


def test_short_repr_is_bounded():
    shared: list[Any] = ["lol"] * 9
    for _ in range(30):  # 9**30 strings once expanded
        shared = [shared] * 9
    t0 = time.perf_counter()
    s = short_repr(shared)
    assert time.perf_counter() - t0 < 0.1
    assert len(s) == 80 and s.endswith("…") and s.startswith("[[[[")
    rec: list[Any] = []
    rec.append(rec)
    assert short_repr(rec) == repr(rec) == "[[...]]"
    assert short_repr(1 << 20000) == "<integer of 20001 bits>"
    assert short_repr("x" * 10**6, limit=10) == "'xxxxxxxx…"
    assert len(short_repr(np.arange(10**6))) <= 80
