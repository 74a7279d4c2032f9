"""``robodyn.load``: a robot from a YAML or URDF file, URDF text, or a built-in model name.

It sits above the built-in models (it resolves their names) and the model layer (it builds the
readers' records); the reading itself is :func:`robodyn.description.load.read_source`.
"""

from __future__ import annotations

import os
from typing import Any

from robodyn.description.load import read_source
from robodyn.errors import DescriptionError, short_repr
from robodyn.model.io import model_from_record
from robodyn.models import available, example_robot, example_robots, get

__all__ = ["load"]


def load(source: str | os.PathLike[str], **kwargs: Any) -> Any:
    """A :class:`robodyn.Robot` from a file, URDF text or a built-in model name.

    Parameters
    ----------
    source : str or os.PathLike
        * a path ending in ``.yaml``/``.yml`` (robodyn YAML, see ``docs/yaml-format.md``) or
          ``.urdf``;
        * a path to another existing file, whose content decides (``<`` first: URDF, else YAML);
        * a URDF document as a string (starting with ``<``, after blanks and a byte-order mark);
        * otherwise the name of a built-in model (:func:`robodyn.models.available`), or of an
          arm of example-robot-data (:func:`robodyn.models.example_robots`, e.g. ``"panda"``;
          the optional extra ``robodyn[robots]``).
    **kwargs
        URDF: ``base=``, ``tip=``, ``lock=``, ``friction=``, ``strict=`` (see
        :func:`robodyn.Robot.from_urdf`); YAML: ``strict=``; built-in model: its parameters.

    Returns
    -------
    Robot (an ElasticJointRobot for a YAML file with an ``elastic:`` section; or the built-in
    model, e.g. a LagrangianSystem for ``"parallelogram"``)

    Raises
    ------
    DescriptionError
        Every error of :func:`robodyn.description.load.read_source` (missing files, directories,
        pipes, binary files, strings that can be neither a path nor a name, options the source
        does not take, errors of the file itself), and an unknown model name (the message lists
        the available ones).

    Examples
    --------
    >>> import robodyn as rd
    >>> rd.load("no_such_robot.urdf")
    Traceback (most recent call last):
    ...
    robodyn.errors.DescriptionError: file not found: 'no_such_robot.urdf'
    """
    record = read_source(source, **kwargs)
    if record is not None:
        return model_from_record(record)
    names = list(available())
    if source not in names and source in example_robots():
        return example_robot(str(source), **kwargs)
    if source not in names:
        raise DescriptionError(
            f"unknown robot {short_repr(source)}: not a file and not a built-in model "
            f"(available: {', '.join(names)}; from example-robot-data: {', '.join(example_robots())})"
        )
    return get(str(source), **kwargs)
