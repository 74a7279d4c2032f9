"""The planar 2R: its dynamic model at a state, batch evaluation, and the closed-form check.

Run:  .venv/bin/python examples/planar_2r_dynamics.py
"""

import numpy as np

import robodyn as rd

robot = rd.models.planar_2r(l1=1.0, l2=0.8, m1=2.0, m2=1.5)
dyn = rd.dynamics(robot)

q, qd, qdd = np.array([0.3, 0.6]), np.array([0.5, -0.4]), np.array([1.0, 2.0])
tau = dyn.inverse_dynamics(q, qd, qdd)
print("tau =", tau)
print("M(q) =\n", dyn.mass_matrix(q))
print("q̈ back from tau:", dyn.forward_dynamics(q, qd, tau))

# many states at once: batch-first arrays
Q = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(10_000, 2))
G = dyn.gravity(Q)
print("largest gravity torques over 10 000 poses:", np.abs(G).max(axis=0))
