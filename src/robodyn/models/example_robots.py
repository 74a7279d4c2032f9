"""The arms of the example-robot-data package, by name (an optional extra: ``pip install robodyn[robots]``).

``rd.models.example_robot("panda")`` loads the Panda arm (7 joints, fingers locked) from the
URDF that the ``example-robot-data`` wheel installs, with the chain this table gives; options
of :meth:`robodyn.Robot.from_urdf` (``base=``, ``tip=``, ``lock=``, ``friction=``, ``strict=``)
override it. :func:`example_robots` lists the names, :func:`example_robot_path` gives a file.
"""

from __future__ import annotations

import site
import sys
from pathlib import Path
from typing import Any

from robodyn.errors import DescriptionError, short_repr

__all__ = ["EXAMPLE_ROBOTS", "example_robot", "example_robot_path", "example_robots", "example_robot_data_folder"]

#: name -> (URDF file inside example-robot-data's robots/ folder, base link, tip link, note)
EXAMPLE_ROBOTS: dict[str, tuple[str, str | None, str | None, str]] = {
    "panda": ("panda_description/urdf/panda.urdf", None, "panda_link8", "Franka Emika Panda, 7 joints, fingers locked"),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None, None, "Universal Robots UR3, 6 joints"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, None, "Universal Robots UR5, 6 joints"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None, None, "Universal Robots UR10, 6 joints"),
    "z1": ("z1_description/urdf/z1.urdf", None, "link06", "Unitree Z1, 6 joints, gripper locked"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, None, "UFactory xArm 7, 7 joints"),
    "kinova": ("kinova_description/robots/kinova.urdf", None, "j2s6s200_link_6", "Kinova Jaco 2, 6 joints, fingers locked"),
    "so101": ("so_arm_description/urdf/so101.urdf", None, "gripper_link", "SO-101, 5 joints, jaw locked"),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", None, None, "a double pendulum, 2 joints"),
}

_SUFFIX = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def example_robot_data_folder() -> Path:
    """The ``robots/`` folder of the installed example-robot-data wheel.

    Raises
    ------
    DescriptionError
        The package is not installed (the message says how to install it).
    """
    candidates = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    for base in candidates:
        p = Path(base) / _SUFFIX
        if p.is_dir():
            return p
    raise DescriptionError(
        "example-robot-data is not installed: pip install 'robodyn[robots]' (or example-robot-data)"
    )


def example_robots() -> tuple[str, ...]:
    """The names :func:`example_robot` knows."""
    return tuple(EXAMPLE_ROBOTS)


def example_robot_path(name: str) -> Path:
    """The URDF file of the example robot ``name``."""
    if not isinstance(name, str) or name not in EXAMPLE_ROBOTS:
        raise DescriptionError(
            f"unknown example robot {short_repr(name)} (known: {', '.join(EXAMPLE_ROBOTS)})"
        )
    path = example_robot_data_folder() / EXAMPLE_ROBOTS[name][0]
    if not path.is_file():
        raise DescriptionError(f"example robot {name!r}: {path} is not in this example-robot-data version")
    return path


def example_robot(name: str, **options: Any) -> Any:
    """The arm ``name`` of example-robot-data as a :class:`robodyn.Robot` (see the module docstring).

    Examples
    --------
    >>> import robodyn as rd
    >>> rd.models.example_robot("panda").n   # doctest: +SKIP
    7
    """
    from robodyn.model.robot import Robot

    rel, base, tip, _ = EXAMPLE_ROBOTS[name] if isinstance(name, str) and name in EXAMPLE_ROBOTS else (None,) * 4
    path = example_robot_path(name)
    options.setdefault("base", base)
    options.setdefault("tip", tip)
    return Robot.from_urdf(path, **options)
