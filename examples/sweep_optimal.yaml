# robodyn sweep examples/sweep_optimal.yaml --out optimal.parquet
# Minimum-time rest-to-rest motions of the planar 2R for a grid of torque limits and goals.
# A goal that the robot cannot hold against gravity gives a row with its SolverError.
robot: planar_2r
job: optimal_motion
backend: casadi                  # every point is the same robot: one set of kernels per worker anyway
parameters:
  q0: [-1.5707963267948966, 0.0] # rad, hanging down
  objective: time
  grid: 16                       # intervals of the transcription
  refine: false
grid:
  tau_max: [30.0, 50.0, 80.0]    # N·m, both joints
  qf.1: [-0.5, 0.0]              # rad, goal of joint 1
  qf.2: [0.0, 1.5707963267948966]
