"""Robots from files: the readers' records built into models (``rd.robot_from_yaml``)."""

from __future__ import annotations

import os

from robodyn.model.robot import Robot

__all__ = ["robot_from_yaml"]


def robot_from_yaml(path_or_text: str | os.PathLike[str], *, strict: bool = True) -> Robot:
    """A :class:`robodyn.Robot` from a robodyn YAML file or YAML text.

    Parameters, errors and the format: :func:`robodyn.description.yamlfile.read_yaml` and
    ``docs/yaml-format.md``.
    """
    return Robot.from_yaml(path_or_text, strict=strict)

