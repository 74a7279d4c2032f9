"""A small sweep: the smallest uniform time scaling of the lecture's 2R motion for five payloads.

Runs in this process (``client="serial"``) to stay quick; drop it for local worker processes,
or give ``client="tcp://HOST:8786"`` for a Dask cluster (the same code, the same rows).
"""

import numpy as np

import robodyn as rd

if __name__ == "__main__":  # worker processes of a local cluster import this file again
    job = rd.SweepJob("min_time_scaling", rd.models.planar_2r(), backend="casadi",
                      q0=[-np.pi / 2, 0.0], qf=[0.0, np.pi / 2], T=0.5, tau_max=[50.0, 50.0])
    table = rd.sweep(job, {"payload": [0.0, 0.5, 1.0, 1.25, 1.5]}, client="serial")
    print(table[["payload", "k_min", "T_min", "feasible", "peak_tau.1", "error"]].to_string(index=False))
