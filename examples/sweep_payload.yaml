# robodyn sweep examples/sweep_payload.yaml [--scheduler tcp://HOST:8786] [--out payload.parquet]
# The lecture's motion on the planar 2R (hanging down to link 1 horizontal, link 2 up; limits
# 50 N·m): the smallest uniform time scaling k for every payload and planned duration.
robot: planar_2r
job: min_time_scaling
parameters:                      # fixed at every point
  q0: [-1.5707963267948966, 0.0] # rad
  qf: [0.0, 1.5707963267948966]  # rad
  tau_max: [50.0, 50.0]          # N·m
  profile: cubic
grid:                            # every combination (the last name varies fastest)
  payload: {start: 0.0, stop: 1.5, num: 7}   # kg at the tool; beyond ~1.3 kg gravity alone exceeds 50 N·m
  T: [0.5, 1.0]                  # s
