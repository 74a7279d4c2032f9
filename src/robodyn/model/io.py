"""Robots from files: the readers' records built into models (``rd.robot_from_yaml``)."""

from __future__ import annotations

import dataclasses
import os
from typing import Union

from robodyn.description.records import RobotRecord
from robodyn.errors import DescriptionError
from robodyn.model.elastic import ElasticJointRobot
from robodyn.model.robot import Robot

__all__ = ["robot_from_yaml", "model_from_record"]


def model_from_record(record: RobotRecord) -> Union[Robot, ElasticJointRobot]:
    """The model of a description record: a :class:`robodyn.Robot`, or an
    :class:`robodyn.ElasticJointRobot` when the record has elastic data (a YAML ``elastic:``
    section), built on the record's robot.

    Raises
    ------
    DescriptionError
        Any error of the robot (see :meth:`robodyn.Robot.from_record`) or of the elastic
        parameters (see :class:`robodyn.ElasticJointRobot`), prefixed with the file's name.
    """
    if record.elastic is None:
        return Robot.from_record(record)
    robot = Robot.from_record(dataclasses.replace(record, elastic=None))
    try:
        return ElasticJointRobot(robot, **record.elastic)
    except DescriptionError as exc:
        origin = record.origin
        if origin is None or str(exc).startswith(f"{origin}: "):
            raise
        raise DescriptionError(f"{origin}: elastic: {exc}") from None


def robot_from_yaml(path_or_text: str | os.PathLike[str], *, strict: bool = True) -> Union[Robot, ElasticJointRobot]:
    """A :class:`robodyn.Robot` from a robodyn YAML file or YAML text, or an
    :class:`robodyn.ElasticJointRobot` when the file has an ``elastic:`` section.

    Parameters, errors and the format: :func:`robodyn.description.yamlfile.read_yaml` and
    ``docs/yaml-format.md``.
    """
    from robodyn.description.yamlfile import read_yaml

    return model_from_record(read_yaml(path_or_text, strict=strict))
