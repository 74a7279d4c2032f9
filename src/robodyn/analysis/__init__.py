"""Numeric analysis over any numeric dynamics (``rd.dynamics(model)``): the bounds k0 … k7 on
‖M‖, ‖S‖, ‖g‖ and maps of M over the joint space.

* :func:`bounds` (``rd.bounds``) — the constants k0 … k7 with the attaining configurations.
* :func:`inertia_map` — the eigenvalues of M(q) on a grid of joints, and their range.

Nothing here imports SymPy: a robot is analysed on its compiled kernels, a Lagrangian system or
symbolic model on the kernels of its closed form.
"""

from robodyn.analysis.bounds import PRISMATIC_RANGE, Bounds, bounds
from robodyn.analysis.workspace import EigenvalueRange, InertiaMap, inertia_map

__all__ = ["bounds", "Bounds", "PRISMATIC_RANGE", "inertia_map", "InertiaMap", "EigenvalueRange"]
