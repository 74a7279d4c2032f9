"""The uses of the dynamic model (the lecture's last part): state equations, simulation,
linearization, Cartesian dynamics, friction states along a motion, and (later) trajectories,
time scaling and optimal motion.

Each module takes a model's numeric dynamics (``rd.dynamics(model)``) and returns plain
results; none changes a model.
"""

from robodyn.uses import controllers
from robodyn.uses.simulate import SimulationResult, SolverStats, simulate

__all__ = ["controllers", "simulate", "SimulationResult", "SolverStats"]
