"""``robodyn.load``: a robot from a YAML or URDF file, or from a built-in model name."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from robodyn.errors import DescriptionError

__all__ = ["load"]

_YAML_SUFFIXES = (".yaml", ".yml")
_URDF_SUFFIXES = (".urdf",)


def check_file(source: str | os.PathLike[str], what: str) -> Path:
    """``source`` as a :class:`Path` naming an existing regular file, else a DescriptionError.

    ``what`` names the expected content in the messages (e.g. ``"URDF"``).
    """
    if isinstance(source, str) and source == "":
        raise DescriptionError(f"{what}: empty path")
    p = Path(source)
    if p.is_dir():
        raise DescriptionError(f"{p}: is a directory (a {what} file expected)")
    if not p.exists():
        raise DescriptionError(f"file not found: {str(source)!r}")
    if not p.is_file():
        raise DescriptionError(f"{p}: not a regular file (a {what} file expected)")
    return p


def read_file(source: str | os.PathLike[str], what: str) -> bytes:
    """The bytes of file ``source`` (see :func:`check_file`); OS errors become DescriptionErrors."""
    p = check_file(source, what)
    try:
        return p.read_bytes()
    except OSError as exc:
        raise DescriptionError(f"{p}: cannot read the file ({exc.strerror or exc})") from None


def _not_utf8(head: bytes) -> bool:
    """Whether the first bytes of a file are not UTF-8 text (a cut multi-byte tail is fine)."""
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return not (exc.reason == "unexpected end of data" and exc.start >= len(head) - 3)
    return False


def _no_options(kwargs: dict[str, Any], what: str) -> None:
    if kwargs:
        raise DescriptionError(f"{what}: unexpected options {', '.join(sorted(kwargs))}")


_URDF_OPTIONS = ("base", "tip", "lock", "friction", "strict")


def _from_file(p: Path, kind: str, kwargs: dict[str, Any]) -> Any:
    if kind == "urdf":
        from robodyn.description.urdf import robot_from_urdf

        unknown = {k: v for k, v in kwargs.items() if k not in _URDF_OPTIONS}
        _no_options(unknown, f"{p} (URDF accepts {', '.join(k + '=' for k in _URDF_OPTIONS)})")
        return robot_from_urdf(p, **kwargs)
    from robodyn.description.yamlfile import robot_from_yaml

    _no_options({k: v for k, v in kwargs.items() if k != "strict"}, f"{p} (YAML accepts strict= only)")
    return robot_from_yaml(p, **kwargs)


def load(source: str | os.PathLike[str], **kwargs: Any) -> Any:
    """A :class:`robodyn.Robot` from a file or a built-in model name.

    Parameters
    ----------
    source : str or os.PathLike
        * a path ending in ``.yaml``/``.yml`` (robodyn YAML, see ``docs/yaml-format.md``) or
          ``.urdf``;
        * a path to another existing file, whose content decides (``<`` first: URDF, else YAML);
        * a URDF document as a string (starting with ``<``);
        * otherwise the name of a built-in model (:func:`robodyn.models.available`).
    **kwargs
        URDF: ``base=``, ``tip=``, ``lock=``, ``friction=``, ``strict=`` (see
        :func:`robodyn.Robot.from_urdf`); YAML: ``strict=``; built-in model: its parameters.

    Returns
    -------
    Robot

    Raises
    ------
    DescriptionError
        ``"file not found: ..."`` for a missing ``.yaml``/``.yml``/``.urdf`` path (or any
        ``Path``, or a string with a ``/``), ``"...: is a directory ..."``, ``"...: not a text
        file ..."`` for a binary file, ``"empty path or model name"``, an unknown model name
        (the message lists the available ones), options that the source does not take, or any
        error of the file itself.

    Examples
    --------
    >>> from robodyn.description.load import load
    >>> load("no_such_robot.urdf")
    Traceback (most recent call last):
    ...
    robodyn.errors.DescriptionError: file not found: 'no_such_robot.urdf'
    """
    if isinstance(source, str) and source.lstrip().startswith("<"):
        from robodyn.description.urdf import robot_from_urdf

        return robot_from_urdf(source, **kwargs)
    if not isinstance(source, (str, os.PathLike)):
        raise DescriptionError(f"load: expected a path or a model name, got {type(source).__name__}")
    if isinstance(source, str) and not source.strip():
        raise DescriptionError("load: empty path or model name")
    p = Path(source)
    suffix = p.suffix.lower()
    if isinstance(source, os.PathLike) or suffix in _YAML_SUFFIXES + _URDF_SUFFIXES:
        kind = "URDF" if suffix in _URDF_SUFFIXES else "YAML" if suffix in _YAML_SUFFIXES else "URDF or YAML"
        check_file(source, kind)
        if suffix in _URDF_SUFFIXES:
            return _from_file(p, "urdf", kwargs)
        if suffix in _YAML_SUFFIXES:
            return _from_file(p, "yaml", kwargs)
    if p.is_file() or isinstance(source, os.PathLike) or os.sep in source or "/" in source:
        check_file(source, "URDF or YAML")
        try:
            with open(p, "rb") as fh:
                head = fh.read(4096)
        except OSError as exc:
            raise DescriptionError(f"{p}: cannot read the file ({exc.strerror or exc})") from None
        text = head.lstrip()
        if text.startswith(b"\xef\xbb\xbf"):
            text = text[3:].lstrip()
        # XML declares its own encoding; anything else must be UTF-8 text
        if b"\x00" in head or (not text.startswith(b"<") and _not_utf8(head)):
            raise DescriptionError(f"{p}: not a text file (URDF or YAML expected)")
        return _from_file(p, "urdf" if text.startswith(b"<") else "yaml", kwargs)

    from robodyn import models

    names = list(models.available())
    if source not in names:
        raise DescriptionError(
            f"unknown robot {source!r}: not a file and not a built-in model "
            f"(available: {', '.join(names)})"
        )
    return models.get(source, **kwargs)
