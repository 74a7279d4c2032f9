"""robodyn — the dynamic model of robot manipulators, M(q) q̈ + c(q, q̇) + g(q) = u."""

from robodyn.errors import (
    DescriptionError,
    KernelBuildError,
    RobodynError,
    ShapeError,
    SolverError,
)
from robodyn.description.dh import DHLink
from robodyn.model.robot import Body, Friction, Joint, Limits, Motors, Robot
from robodyn.kernels.dynamics import Dynamics, Kinematics, dynamics, kinematics
from robodyn.description.load import load
from robodyn.description.yamlfile import robot_from_yaml, robot_to_yaml, save_yaml
from robodyn import models
from robodyn.symbolic import (
    Bounds,
    ConditionResult,
    LagrangianSystem,
    Structure,
    SymbolicModel,
    SystemBody,
    base_parameters,
    bounds,
    newton_euler,
    numeric_model,
    regressor,
    standard_regressor,
    structural_conditions,
    symbolic,
)

__version__ = "0.1.0"

__all__ = [
    "RobodynError", "DescriptionError", "ShapeError", "KernelBuildError", "SolverError",
    "DHLink", "Robot", "Dynamics", "Kinematics", "dynamics", "kinematics", "load", "models",
    "symbolic", "SymbolicModel", "LagrangianSystem", "SystemBody", "structural_conditions",
    "ConditionResult", "bounds", "Bounds", "Structure", "newton_euler", "regressor",
    "standard_regressor", "base_parameters", "numeric_model", "robot_from_yaml", "robot_to_yaml", "save_yaml", "Joint", "Body", "Limits", "Motors", "Friction",
]
