"""The uses of the dynamic model (the lecture's last part): state equations, simulation,
linearization, Cartesian dynamics, friction states along a motion, and (later) trajectories,
time scaling and optimal motion.

Each module takes a model's numeric dynamics (``rd.dynamics(model)``) and returns plain
results; none changes a model.
"""
