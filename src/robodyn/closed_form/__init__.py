"""Closed-form (symbolic, SymPy) dynamic models and their analysis: ``rd.symbolic(robot)`` and friends.

Only closed-form work lives here; numeric analysis over the kernels (the bounds k0 … k7,
``rd.bounds``) is in :mod:`robodyn.analysis`.

* :func:`symbolic` — Euler–Lagrange closed form of a :class:`robodyn.Robot` or of a
  :class:`LagrangianSystem`: M, c, g, S, Christoffel symbols, energies.
* :meth:`SymbolicModel.structure` — which entries are zero, constant, or depend on which q_i.
* :func:`structural_conditions` — parameter relations that make M diagonal/constant, g vanish...
* :meth:`SymbolicModel.check_properties` — symmetry, positive definiteness, skew-symmetry of
  Ṁ − 2S, linearity in the dynamic parameters.
* :func:`newton_euler` — an independent symbolic Newton–Euler derivation (a check).
* :func:`numeric_model` — CasADi functions of a symbolic model.
"""

from robodyn.closed_form.lagrange import SymbolicModel, derive, symbolic
from robodyn.closed_form.system import LagrangianSystem, SystemBody
from robodyn.closed_form.structure import EntryInfo, Structure, structure
from robodyn.closed_form.conditions import ConditionResult, structural_conditions
from robodyn.closed_form.properties import PropertiesReport, check_properties
from robodyn.closed_form.regressor import Regressor, base_parameters, regressor, standard_regressor
from robodyn.closed_form.newton_euler import newton_euler, NewtonEulerModel
from robodyn.closed_form.numeric import NumericModel, numeric_model, to_casadi

__all__ = [
    "symbolic", "SymbolicModel", "derive",
    "LagrangianSystem", "SystemBody",
    "structure", "Structure", "EntryInfo",
    "structural_conditions", "ConditionResult",
    "check_properties", "PropertiesReport",
    "regressor", "Regressor", "base_parameters", "standard_regressor",
    "newton_euler", "NewtonEulerModel",
    "numeric_model", "NumericModel", "to_casadi",
]

