"""Built-in robot models: ``robodyn.models.NAME(**params)`` returns a :class:`robodyn.Robot`
(the parallelogram a ``LagrangianSystem``, ``flexible_joint`` and ``planar_2r_elastic`` an
:class:`robodyn.ElasticJointRobot`).

Every model is a function of keyword parameters only, each with a default, a unit and a source
(see its docstring). :func:`available` lists the names; :func:`get` builds one by name.

Examples
--------
>>> from robodyn import models
>>> "planar_2r" in models.available()
True
>>> models.get("planar_2r", l1=0.5).n
2
"""

from __future__ import annotations

import functools
import inspect
from typing import Any, Callable

from robodyn.errors import DescriptionError
from robodyn.model.robot import Robot
from robodyn.models import elastic as _elastic
from robodyn.models import puma560 as _puma560
from robodyn.models import stanford as _stanford
from robodyn.models import textbook as _textbook
from robodyn.models.example_robots import (EXAMPLE_ROBOTS, example_robot, example_robot_data_folder,
                                           example_robot_path, example_robots)
from robodyn.models.puma560 import PUMA560_GEAR_RATIO, PUMA560_MOTOR_INERTIA
from robodyn.models.stanford import STANFORD_GEAR_RATIO, STANFORD_MOTOR_INERTIA


def parallelogram(**params: Any) -> Any:
    """The planar parallelogram arm, a :class:`robodyn.LagrangianSystem` (closed chain in minimal
    coordinates); see :func:`robodyn.models.closed_chains.parallelogram` for the parameters."""
    from robodyn.models.closed_chains import parallelogram as build  # SymPy, imported on use

    return build(**params)


__all__ = [
    "example_robot",
    "example_robots",
    "example_robot_path",
    "example_robot_data_folder",
    "EXAMPLE_ROBOTS",
    "available",
    "get",
    "parameters",
    *_textbook.__all__,
    "puma560",
    "stanford_arm",
    "parallelogram",
    "flexible_joint",
    "planar_2r_elastic",
    "PUMA560_MOTOR_INERTIA",
    "PUMA560_GEAR_RATIO",
    "STANFORD_MOTOR_INERTIA",
    "STANFORD_GEAR_RATIO",
]


def _checked(fn: Callable[..., Robot]) -> Callable[..., Robot]:
    """Wrap a model function so that an unknown keyword raises :class:`DescriptionError`."""
    model = fn.__name__
    names = tuple(inspect.signature(fn).parameters)

    @functools.wraps(fn)
    def build(**params: Any) -> Robot:
        for key in params:
            if key not in names:
                raise DescriptionError(
                    f"model {model!r}: unknown parameter {key!r} (parameters: {', '.join(names)})"
                )
        return fn(**params)

    return build


cartesian_2p = _checked(_textbook.cartesian_2p)
skew_cartesian_2p = _checked(_textbook.skew_cartesian_2p)
pr = _checked(_textbook.pr)
planar_2r = _checked(_textbook.planar_2r)
planar_3r = _checked(_textbook.planar_3r)
spatial_3r = _checked(_textbook.spatial_3r)
pendulum = _checked(_textbook.pendulum)
puma560 = _checked(_puma560.puma560)
stanford_arm = _checked(_stanford.stanford_arm)
flexible_joint = _checked(_elastic.flexible_joint)
planar_2r_elastic = _checked(_elastic.planar_2r_elastic)

_MODELS: dict[str, Callable[..., Any]] = {
    f.__name__: f
    for f in (
        cartesian_2p, skew_cartesian_2p, pr, planar_2r, planar_3r, spatial_3r, pendulum,
        puma560, stanford_arm,
        parallelogram,  # a closed chain in minimal coordinates: returns a LagrangianSystem
        flexible_joint, planar_2r_elastic,  # elastic joints: return an ElasticJointRobot
    )
}


def available() -> tuple[str, ...]:
    """Names of the built-in models, in a fixed order (textbook robots first).

    Returns
    -------
    tuple of str
    """
    return tuple(_MODELS)


def parameters(name: str) -> tuple[str, ...]:
    """Names of the keyword parameters of the built-in model ``name``.

    Raises
    ------
    DescriptionError
        If there is no built-in model of that name.
    """
    return tuple(inspect.signature(_lookup(name)).parameters)


def _lookup(name: str) -> Callable[..., Robot]:
    try:
        return _MODELS[name]
    except (KeyError, TypeError):
        raise DescriptionError(
            f"unknown model {name!r} (available: {', '.join(_MODELS)})"
        ) from None


def get(name: str, /, **params: Any) -> Robot:
    """The built-in model ``name`` built with ``params`` (the same as ``models.NAME(**params)``).

    Parameters
    ----------
    name : str
        One of :func:`available` (positional: a ``name=`` keyword is the model's own parameter,
        the robot name).
    **params
        Keyword parameters of that model (see its docstring).

    Returns
    -------
    Robot

    Raises
    ------
    DescriptionError
        For an unknown model name (the message lists the available ones), an unknown parameter
        (the message lists the model's parameters) or invalid parameter values.
    """
    return _lookup(name)(**params)
