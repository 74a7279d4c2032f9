"""robodyn — the dynamic model of robot manipulators, M(q) q̈ + c(q, q̇) + g(q) = u."""

from robodyn.errors import (
    AccuracyWarning,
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
# the uses, imported on first use too (SciPy's interpolation is not needed to load a robot)
_USES = {
    "Trajectory": "robodyn.uses.trajectories", "time_scale": "robodyn.uses.trajectories",
    "TorqueProfile": "robodyn.uses.along", "inverse_dynamics_along": "robodyn.uses.along",
    "scaled_torque": "robodyn.uses.scaling", "min_time_scaling": "robodyn.uses.scaling",
    "TimeScaling": "robodyn.uses.scaling",
    "time_optimal_scaling": "robodyn.uses.topp", "TimeOptimal": "robodyn.uses.topp",
    "optimal_motion": "robodyn.uses.optimal", "OptimalMotion": "robodyn.uses.optimal",
    "time_energy_front": "robodyn.uses.optimal",
    "simulate": "robodyn.uses.simulate", "SimulationResult": "robodyn.uses.simulate",
    "SolverStats": "robodyn.uses.simulate",
    "FrictionStates": "robodyn.uses.lugre", "friction_states_along": "robodyn.uses.lugre",
}
_SUBMODULES = {"trajectories": "robodyn.uses.trajectories", "controllers": "robodyn.uses.controllers"}


def __getattr__(name: str):
    if name in _USES or name in _SUBMODULES:
        import importlib

        module = importlib.import_module(_USES.get(name) or _SUBMODULES[name])
        value = module if name in _SUBMODULES else getattr(module, name)
        globals()[name] = value
        return value
    if name in _SYMBOLIC:
        import importlib

        module = "robodyn.analysis" if name in _ANALYSIS else "robodyn.closed_form"
        value = getattr(importlib.import_module(module), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'robodyn' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_SYMBOLIC) | set(_USES) | set(_SUBMODULES))

__all__ = [
    "RobodynError", "DescriptionError", "DescriptionWarning", "ShapeError", "KernelBuildError",
    "SolverError", "SimulationError", "NumericalError", "ArgumentError", "KernelCacheWarning",
    "AccuracyWarning",
    "DHLink", "Robot", "Dynamics", "Kinematics", "dynamics", "kinematics", "load", "models",
    "symbolic", "SymbolicModel", "LagrangianSystem", "SystemBody", "structural_conditions",
    "ConditionResult", "bounds", "Bounds", "Structure", "newton_euler", "regressor",
    "standard_regressor", "base_parameters", "numeric_model", "robot_from_yaml", "robot_to_yaml", "save_yaml", "Joint", "Body", "Limits", "Motors", "Friction", "LockedJoint", "Model",
    "ElasticJointRobot", "SimulationError", "Trajectory", "time_scale", "trajectories",
    "TorqueProfile", "inverse_dynamics_along", "scaled_torque", "min_time_scaling", "TimeScaling",
    "time_optimal_scaling", "TimeOptimal", "optimal_motion", "OptimalMotion", "time_energy_front",
    "controllers", "simulate", "SimulationResult", "SolverStats",
]

# LuGre friction (issue 9): the steady state, the stateful kernels and the states along a motion
from robodyn.extensions.friction import LuGreSteadyState, lugre_steady_state
from robodyn.kernels.dynamics import StatefulDynamics

__all__ += ["LuGreSteadyState", "lugre_steady_state", "StatefulDynamics", "FrictionStates", "friction_states_along"]

# ---- uses: state equations, linearization, Cartesian dynamics (issue 10 items 1, 4, 5), on first use
_USES.update({
    "StateEquations": "robodyn.uses.state_space", "state_equations": "robodyn.uses.state_space",
    "LinearSystem": "robodyn.uses.linearize", "Linearization": "robodyn.uses.linearize",
    "equilibrium": "robodyn.uses.linearize", "linearize": "robodyn.uses.linearize",
    "linearize_along": "robodyn.uses.linearize",
    "CartesianModel": "robodyn.uses.cartesian", "cartesian_dynamics": "robodyn.uses.cartesian",
})
__all__ += [
    "StateEquations", "state_equations", "LinearSystem", "Linearization", "equilibrium", "linearize",
    "linearize_along", "CartesianModel", "cartesian_dynamics",
]

# ---- sweeps on Dask (issue 14), on first use
_USES.update({
    "sweep": "robodyn.uses.sweep", "SweepJob": "robodyn.uses.sweep", "SweepSpec": "robodyn.uses.sweep",
    "load_sweep_spec": "robodyn.uses.sweep", "sweep_parameters": "robodyn.uses.sweep",
})
__all__ += ["sweep", "SweepJob", "SweepSpec", "load_sweep_spec", "sweep_parameters"]
