"""A real robot from example-robot-data: the Panda arm without its fingers.

Run:  .venv/bin/python examples/urdf_robot.py   (needs the test extra: example-robot-data)
"""

import sys
from pathlib import Path

import numpy as np

import robodyn as rd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests._peers import erd  # noqa: E402

robot = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
print(robot.summary())
dyn = rd.dynamics(robot)
q = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8])
print("gravity torques at a typical pose [N·m]:", np.round(dyn.gravity(q), 3))
print("end-effector position [m]:", np.round(dyn.fk(q)[:3, 3], 4))
