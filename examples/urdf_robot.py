"""A real robot from example-robot-data: the Panda arm without its fingers.

Run:  .venv/bin/python examples/urdf_robot.py
(example-robot-data comes with the extra ``robodyn[robots]``, and with the test extra)
"""

import numpy as np

import robodyn as rd

robot = rd.models.example_robot("panda")  # the URDF of example-robot-data, fingers locked
print(robot.summary())
dyn = rd.dynamics(robot)
q = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8])
print("gravity torques at a typical pose [N·m]:", np.round(dyn.gravity(q), 3))
print("end-effector position [m]:", np.round(dyn.fk(q)[:3, 3], 4))
