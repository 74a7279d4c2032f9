"""The lecture's worked examples, computed (the tour and the report show them).

:func:`scaling_example` — "Dynamic scaling of trajectories, numerical example": the planar 2R
under gravity moves rest to rest on cubic polynomials from the downward equilibrium
``q = (−π/2, 0)`` to link 1 horizontal and link 2 pointing up ``q = (0, π/2)`` in T = 0.5 s,
which violates the torque limit of joint 1; scaled by k = 2 it lasts 1 s and fits; the
minimal k is computed exactly.

The lecture gives no numbers for the limits; robodyn takes τ_max = (50, 50) N·m on the
built-in ``planar_2r`` (l = 1, 0.8 m; m = 3, 1.5 kg), for which the example behaves as the
lecture says: only joint 1 exceeds its limit at T = 0.5 s (186 N·m at the start), both fit at
k = 2, and the minimal k is 1.93.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robodyn.uses.along import TorqueProfile, Violation, inverse_dynamics_along
from robodyn.uses.scaling import TimeScaling, min_time_scaling, scaled_torque
from robodyn.uses.trajectories import cubic

__all__ = ["ScalingExample", "scaling_example", "LECTURE_START", "LECTURE_GOAL", "LECTURE_LIMITS"]

LECTURE_START = (-np.pi / 2, 0.0)  #: downward equilibrium, rad
LECTURE_GOAL = (0.0, np.pi / 2)  #: link 1 horizontal, link 2 up, rad
LECTURE_LIMITS = (50.0, 50.0)  #: τ_max, N·m (robodyn's choice, see the module docstring)


@dataclass(frozen=True)
class ScalingExample:
    """The lecture's scaling example: the profiles and the factors."""

    original: TorqueProfile
    scaled: TorqueProfile
    minimal: TorqueProfile
    k: float
    k_min: float
    scaling: TimeScaling
    violations: tuple[Violation, ...]


def scaling_example(dyn: Any = None, *, T: float = 0.5, k: float = 2.0, tau_max: Any = LECTURE_LIMITS,
                    samples: int = 501) -> ScalingExample:
    """Compute the lecture's example (see the module docstring) on ``dyn`` (default: the built-in
    planar 2R)."""
    if dyn is None:
        from robodyn.kernels.dynamics import dynamics
        from robodyn.models import planar_2r

        dyn = dynamics(planar_2r())
    traj = cubic(np.array(LECTURE_START), np.array(LECTURE_GOAL), T, samples=samples)
    original = inverse_dynamics_along(dyn, traj, tau_max=tau_max)
    s = min_time_scaling(dyn, original)
    minimal = scaled_torque(original, s.k) if s.feasible else original
    return ScalingExample(original, scaled_torque(original, k), minimal, float(k), s.k, s, tuple(original.violations()))
