"""What ``robodyn.load`` reads: a YAML or URDF file, or URDF text, as a robot record.

This module also holds what the readers share at the file boundary: reading a file without ever
blocking on a pipe or a device (:func:`read_file`), telling a path from a document passed as a
string (:func:`path_problem`, :func:`is_xml_text`), and echoing user values in messages without
copying them whole (:func:`short_repr`).
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Any

from robodyn.errors import DescriptionError, short_repr

__all__ = ["read_source", "read_file", "check_file"]

_YAML_SUFFIXES = (".yaml", ".yml")
_URDF_SUFFIXES = (".urdf",)

#: largest file a reader accepts, bytes (robot descriptions are kilobytes to a few megabytes;
#: meshes are referenced, not embedded)
MAX_FILE_BYTES = 64 * 1024 * 1024
#: longest string taken for a path, bytes once encoded (Linux ``PATH_MAX`` includes the NUL)
_PATH_MAX = 4095
#: longest path component, bytes (``NAME_MAX``)
_NAME_MAX = 255
def is_xml_text(s: str) -> bool:
    """Whether string ``s`` is an XML document rather than a path: ``<`` after whitespace/BOM."""
    return s.lstrip().lstrip("\ufeff").lstrip().startswith("<")


def path_problem(s: str) -> str | None:
    """Why string ``s`` cannot name a file (``None`` when it can).

    Parameters
    ----------
    s : str
        A string that was passed where a path or a document is allowed.

    Returns
    -------
    str or None
        ``"it contains a NUL character"``, ``"it is N characters long, too long for a path"``,
        ``"a path component is longer than 255 bytes"``, ``"it cannot be encoded as a file
        name"``; ``None`` when the operating system could open such a path.
    """
    if "\x00" in s:
        return "it contains a NUL character"
    try:
        b = os.fsencode(s)
    except UnicodeError:
        return "it cannot be encoded as a file name"
    if len(b) > _PATH_MAX:
        return f"it is {len(s)} characters long, too long for a path"
    if any(len(part) > _NAME_MAX for part in b.split(b"/")):
        return f"a path component is longer than {_NAME_MAX} bytes"
    return None


def _fspath(source: str | os.PathLike[str], what: str) -> str:
    """``source`` as a string path (as given: messages show it unchanged), refusing strings that
    cannot be paths (see :func:`path_problem`)."""
    if not isinstance(source, str):
        try:
            source = os.fsdecode(os.fspath(source))
        except TypeError:
            raise DescriptionError(f"{what}: expected a file path, got {type(source).__name__}") from None
    if source == "":
        raise DescriptionError(f"{what}: empty path")
    why = path_problem(source)
    if why is not None:
        raise DescriptionError(f"{what}: {short_repr(source)} is not a file path: {why}")
    return source


def _os_error(p: str, exc: OSError, what: str) -> DescriptionError:
    """A DescriptionError that says why the OS refused ``p``."""
    code = exc.errno
    if code == errno.ENOENT:
        if os.path.islink(p):
            return DescriptionError(f"file not found: {p!r} (a symbolic link to a missing file)")
        return DescriptionError(f"file not found: {p!r}")
    if code == errno.ENOTDIR:
        return DescriptionError(f"file not found: {p!r} (a part of the path is not a directory)")
    if code == errno.ELOOP:
        return DescriptionError(f"{p}: too many levels of symbolic links (a symbolic link loop?)")
    if code == errno.ENAMETOOLONG:
        return DescriptionError(f"{what}: {short_repr(p)} is not a file path: it is too long")
    if code in (errno.EACCES, errno.EPERM):
        return DescriptionError(f"{p}: permission denied (a {what} file expected)")
    if code == errno.EISDIR:
        return DescriptionError(f"{p}: is a directory (a {what} file expected)")
    return DescriptionError(f"{p}: cannot read the file ({exc.strerror or exc})")


_KINDS = (
    (stat.S_ISFIFO, "a named pipe"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _not_regular(p: str, mode: int, what: str) -> DescriptionError:
    if stat.S_ISDIR(mode):
        return DescriptionError(f"{p}: is a directory (a {what} file expected)")
    kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
    return DescriptionError(f"{p}: not a regular file ({kind}; a {what} file expected)")


def check_file(source: str | os.PathLike[str], what: str) -> Path:
    """``source`` as a :class:`Path` naming an existing regular file, else a DescriptionError.

    Parameters
    ----------
    source : str or os.PathLike
        The path.
    what : str
        The expected content, for the messages (e.g. ``"URDF"``).

    Returns
    -------
    Path

    Raises
    ------
    DescriptionError
        An empty path, a string that cannot be a path (NUL, too long), a missing file, a
        symbolic link loop, a directory, a named pipe, a device or a socket, no permission.
    """
    p = _fspath(source, what)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise _os_error(p, exc, what) from None
    if not stat.S_ISREG(st.st_mode):
        raise _not_regular(p, st.st_mode, what)
    return Path(p)


def read_file(source: str | os.PathLike[str], what: str, *, limit: int | None = None) -> bytes:
    """The bytes of the regular file ``source``, never blocking, never reading without end.

    Parameters
    ----------
    source : str or os.PathLike
        The path (see :func:`check_file`).
    what : str
        The expected content, for the messages (e.g. ``"URDF"``).
    limit : int, optional
        Read only the first ``limit`` bytes (to sniff the content). Default: the whole file,
        which must not exceed :data:`MAX_FILE_BYTES`.

    Returns
    -------
    bytes

    Raises
    ------
    DescriptionError
        See :func:`check_file`; also a file larger than :data:`MAX_FILE_BYTES` and any error of
        the operating system while reading.

    Notes
    -----
    The file is opened with ``O_NONBLOCK`` and checked with ``fstat`` on the open descriptor, so
    a path swapped for a named pipe or a device after :func:`check_file` neither blocks nor
    streams forever.
    """
    check_file(source, what)
    p = _fspath(source, what)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(p, flags)
    except OSError as exc:
        raise _os_error(p, exc, what) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _not_regular(p, st.st_mode, what)
        cap = MAX_FILE_BYTES if limit is None else limit
        if limit is None and st.st_size > cap:
            raise _too_big(p, what)
        chunks: list[bytes] = []
        size = 0
        while size <= cap:
            chunk = os.read(fd, min(1 << 20, cap + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        data = b"".join(chunks)
    except OSError as exc:
        raise DescriptionError(f"{p}: cannot read the file ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if limit is not None:
        return data[:limit]
    if len(data) > cap:  # the file grew while it was read
        raise _too_big(p, what)
    return data


def _too_big(p: str, what: str) -> DescriptionError:
    return DescriptionError(
        f"{p}: file larger than {MAX_FILE_BYTES // (1024 * 1024)} MiB (not a {what} file?)"
    )


# ---------------------------------------------------------------------------- sniffing
_BOMS = (
    (b"\x00\x00\xfe\xff", "utf-32-be"),
    (b"\xff\xfe\x00\x00", "utf-32-le"),
    (b"\xef\xbb\xbf", "utf-8"),
    (b"\xfe\xff", "utf-16-be"),
    (b"\xff\xfe", "utf-16-le"),
)


def _not_utf8(head: bytes) -> bool:
    """Whether the first bytes of a file are not UTF-8 text (a cut multi-byte tail is fine)."""
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return not (exc.reason == "unexpected end of data" and exc.start >= len(head) - 3)
    return False


def _sniff(p: str, head: bytes) -> str:
    """``"urdf"`` or ``"yaml"`` from the first bytes of file ``p``, else a DescriptionError.

    XML declares its own encoding (UTF-16 and UTF-32 included: the URDF reader decodes them);
    anything else must be UTF-8 text.
    """
    for bom, codec in _BOMS:
        if head.startswith(bom):
            if codec != "utf-8":  # a wide BOM: only XML may be wide
                text = head[len(bom):].decode(codec, "ignore").lstrip()
                if text.startswith("<"):
                    return "urdf"
                raise DescriptionError(f"{p}: {codec.upper()[:6]} text that is not XML (a YAML file must be UTF-8)")
            head = head[len(bom):]
            break
    if head.lstrip(b"\x00 \t\r\n\f\v").startswith(b"<"):
        return "urdf"  # also UTF-16/UTF-32 XML without a byte-order mark
    if b"\x00" in head or _not_utf8(head):
        raise DescriptionError(f"{p}: not a text file (URDF or YAML expected)")
    return "yaml"


# ---------------------------------------------------------------------------- load
def _no_options(kwargs: dict[str, Any], what: str) -> None:
    if kwargs:
        raise DescriptionError(f"{what}: unexpected options {', '.join(sorted(kwargs))}")


_URDF_OPTIONS = ("base", "tip", "lock", "friction", "strict")


def _from_file(p: str | os.PathLike[str], kind: str, kwargs: dict[str, Any]) -> Any:
    if kind == "urdf":
        from robodyn.description.urdf import read_urdf

        unknown = {k: v for k, v in kwargs.items() if k not in _URDF_OPTIONS}
        _no_options(unknown, f"{p} (URDF accepts {', '.join(k + '=' for k in _URDF_OPTIONS)})")
        return read_urdf(p, **kwargs)
    from robodyn.description.yamlfile import read_yaml

    _no_options({k: v for k, v in kwargs.items() if k != "strict"}, f"{p} (YAML accepts strict= only)")
    return read_yaml(p, **kwargs)


def _not_a_source(source: str, why: str) -> DescriptionError:
    return DescriptionError(
        f"load: {short_repr(source)} is not a file path ({why}), nor a built-in model name, nor "
        "URDF text (which starts with '<'); pass YAML text to robodyn.robot_from_yaml"
    )


def read_source(source: str | os.PathLike[str], **kwargs: Any) -> Any:
    """The :class:`~robodyn.description.records.RobotRecord` of a file or URDF text, or
    ``None`` when ``source`` is a plain name (maybe a built-in model: :func:`robodyn.load`
    decides).

    Parameters
    ----------
    source : str or os.PathLike
        * a path ending in ``.yaml``/``.yml`` (robodyn YAML, see ``docs/yaml-format.md``) or
          ``.urdf``;
        * a path to another existing file, whose content decides (``<`` first: URDF, else YAML);
        * a URDF document as a string (starting with ``<``, after blanks and a byte-order mark).
    **kwargs
        URDF: ``base=``, ``tip=``, ``lock=``, ``friction=``, ``strict=`` (see
        :func:`robodyn.Robot.from_urdf`); YAML: ``strict=``.

    Raises
    ------
    DescriptionError
        ``"file not found: ..."`` for a missing ``.yaml``/``.yml``/``.urdf`` path (or any
        ``Path``, or a string with a ``/``), ``"...: is a directory ..."``, ``"...: not a
        regular file ..."`` for a named pipe, a device or a socket (never opened for reading),
        ``"...: too many levels of symbolic links ..."``, ``"...: not a text file ..."`` for a
        binary file, a file larger than 64 MiB, ``"empty path or model name"``, a string that
        can be neither a path nor a name (a NUL character, too long, several lines), options
        that the source does not take, or any error of the file itself. Values are echoed
        shortened to 80 characters.
    """
    if isinstance(source, str) and is_xml_text(source):
        from robodyn.description.urdf import read_urdf

        return read_urdf(source, **kwargs)
    if not isinstance(source, (str, os.PathLike)):
        raise DescriptionError(f"load: expected a path or a model name, got {type(source).__name__}")
    if isinstance(source, str):
        if not source.strip():
            raise DescriptionError("load: empty path or model name")
        why = path_problem(source)
        if why is not None:
            raise _not_a_source(source, why)
    p = _fspath(source, "URDF or YAML")
    suffix = Path(p).suffix.lower()
    if isinstance(source, os.PathLike) or suffix in _YAML_SUFFIXES + _URDF_SUFFIXES:
        kind = "URDF" if suffix in _URDF_SUFFIXES else "YAML" if suffix in _YAML_SUFFIXES else "URDF or YAML"
        check_file(source, kind)
        if suffix in _URDF_SUFFIXES:
            return _from_file(source, "urdf", kwargs)
        if suffix in _YAML_SUFFIXES:
            return _from_file(source, "yaml", kwargs)
    if os.path.lexists(p) or isinstance(source, os.PathLike) or os.sep in p or "/" in p:
        return _from_file(source, _sniff(p, read_file(p, "URDF or YAML", limit=4096)), kwargs)
    if "\n" in source or "\r" in source:
        raise _not_a_source(source, "it has several lines and names no file")
    return None
