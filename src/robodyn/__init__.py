"""robodyn — the dynamic model of robot manipulators, M(q) q̈ + c(q, q̇) + g(q) = u."""

from robodyn.errors import (
    ArgumentError,
    DescriptionError,
    DescriptionWarning,
    KernelBuildError,
    KernelCacheWarning,
    NumericalError,
    RobodynError,
    ShapeError,
    SimulationError,
    SolverError,
)
from robodyn.description.dh import DHLink
from robodyn.model.robot import Body, Friction, Joint, Limits, LockedJoint, Motors, Robot
from robodyn.model.protocol import Model
from robodyn.model.elastic import ElasticJointRobot
from robodyn.model.io import robot_from_yaml
from robodyn.description.yamlfile import robot_to_yaml, save_yaml
from robodyn.kernels.dynamics import Dynamics, Kinematics, dynamics, kinematics
from robodyn import models
from robodyn.models._load import load

__version__ = "0.1.0"

# The closed-form layer (SymPy, robodyn.closed_form) and the numeric analysis (robodyn.analysis)
# are imported on first use: `import robodyn` stays light.
_SYMBOLIC = (
    "symbolic", "SymbolicModel", "LagrangianSystem", "SystemBody", "structural_conditions",
    "ConditionResult", "bounds", "Bounds", "Structure", "newton_euler", "regressor",
    "standard_regressor", "base_parameters", "numeric_model",
)
_ANALYSIS = ("bounds", "Bounds")


def __getattr__(name: str):
    if name in _SYMBOLIC:
        import importlib

        module = "robodyn.analysis" if name in _ANALYSIS else "robodyn.closed_form"
        value = getattr(importlib.import_module(module), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'robodyn' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_SYMBOLIC))

__all__ = [
    "RobodynError", "DescriptionError", "DescriptionWarning", "ShapeError", "KernelBuildError",
    "SolverError", "SimulationError", "NumericalError", "ArgumentError", "KernelCacheWarning",
    "DHLink", "Robot", "Dynamics", "Kinematics", "dynamics", "kinematics", "load", "models",
    "symbolic", "SymbolicModel", "LagrangianSystem", "SystemBody", "structural_conditions",
    "ConditionResult", "bounds", "Bounds", "Structure", "newton_euler", "regressor",
    "standard_regressor", "base_parameters", "numeric_model", "robot_from_yaml", "robot_to_yaml", "save_yaml", "Joint", "Body", "Limits", "Motors", "Friction", "LockedJoint", "Model",
    "ElasticJointRobot",
]

# ---- uses: state equations, linearization, Cartesian dynamics (issue 10 items 1, 4, 5)
from robodyn.uses.state_space import StateEquations, state_equations
from robodyn.uses.linearize import LinearSystem, Linearization, equilibrium, linearize, linearize_along
from robodyn.uses.cartesian import CartesianModel, cartesian_dynamics

__all__ += [
    "StateEquations", "state_equations", "LinearSystem", "Linearization", "equilibrium", "linearize",
    "linearize_along", "CartesianModel", "cartesian_dynamics",
]
