"""Symbolic dynamic models (SymPy) and their analysis.

* :func:`symbolic` — Euler–Lagrange closed form of a :class:`robodyn.Robot` or of a
  :class:`LagrangianSystem`: M, c, g, S, Christoffel symbols, energies.
* :meth:`SymbolicModel.structure` — which entries are zero, constant, or depend on which q_i.
* :func:`structural_conditions` — parameter relations that make M diagonal/constant, g vanish...
* :func:`bounds` — the constants k0 ... k7 of the bounds on ‖M‖, ‖S‖, ‖g‖.
* :meth:`SymbolicModel.check_properties` — symmetry, positive definiteness, skew-symmetry of
  Ṁ − 2S, linearity in the dynamic parameters.
* :func:`newton_euler` — an independent symbolic Newton–Euler derivation (a check).
* :func:`numeric_model` — CasADi functions of a symbolic model.
"""

from robodyn.symbolic.lagrange import SymbolicModel, derive, symbolic
from robodyn.symbolic.system import LagrangianSystem, SystemBody
from robodyn.symbolic.structure import EntryInfo, Structure, structure
from robodyn.symbolic.conditions import ConditionResult, structural_conditions
from robodyn.symbolic.properties import PropertiesReport, check_properties
from robodyn.symbolic.regressor import Regressor, base_parameters, regressor, standard_regressor
from robodyn.symbolic.newton_euler import newton_euler, NewtonEulerModel
from robodyn.symbolic.numeric import NumericModel, numeric_model, to_casadi
from robodyn.symbolic.bounds import Bounds, bounds

__all__ = [
    "symbolic", "SymbolicModel", "derive",
    "LagrangianSystem", "SystemBody",
    "structure", "Structure", "EntryInfo",
    "structural_conditions", "ConditionResult",
    "check_properties", "PropertiesReport",
    "regressor", "Regressor", "base_parameters", "standard_regressor",
    "newton_euler", "NewtonEulerModel",
    "numeric_model", "NumericModel", "to_casadi",
    "bounds", "Bounds",
]


class _CallableModule(__import__("types").ModuleType):
    """``robodyn.symbolic`` is both this package and the function ``rd.symbolic(robot)``.

    Importing a subpackage binds it as an attribute of its parent, which would hide the function
    of the same name; making the package callable keeps ``rd.symbolic(robot, ...)`` working
    however it was imported.
    """

    def __call__(self, robot_or_system, *args, **kwargs):  # noqa: D102 - see symbolic()
        return symbolic(robot_or_system, *args, **kwargs)


__import__("sys").modules[__name__].__class__ = _CallableModule
