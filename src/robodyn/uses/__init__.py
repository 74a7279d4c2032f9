"""The uses of the dynamic model (the lecture's last part): trajectories, inverse dynamics along
them, time scaling, time-optimal paths, optimal motion, simulation with controllers, friction
states along a motion, state equations, linearization and Cartesian dynamics.

Each module takes a model's numeric dynamics (``rd.dynamics(model)``) and returns plain
results; none changes a model. Nothing is imported here: ``rd.simulate``, ``rd.Trajectory``, …
load their module on first use.
"""
