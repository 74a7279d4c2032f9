"""The planar four-link parallelogram arm: a closed chain modelled in minimal coordinates.

Links 1 and 3 are parallel (both at the absolute angle ``q1``), links 2 and 4 too (angle
``q2``); ``l1 = l3``, ``l2 = l4``, and the centres of mass lie on the link axes at arbitrary
distances ``lc_i``. The arm moves in a vertical plane, gravity along −y.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from robodyn.errors import DescriptionError
from robodyn.closed_form.system import LagrangianSystem

__all__ = ["parallelogram", "PARALLELOGRAM_DEFAULTS"]

#: illustrative numbers (SI): uniform-ish bars, link 4 extended past the joint (lc4 may be <0)
PARALLELOGRAM_DEFAULTS: dict[str, float] = {
    "m1": 2.0, "m2": 2.0, "m3": 1.0, "m4": 1.0,
    "l1": 0.6, "l2": 0.5,
    "lc1": 0.3, "lc2": 0.25, "lc3": 0.3, "lc4": 0.25,
    "I1": 0.06, "I2": 0.04, "I3": 0.03, "I4": 0.02,
    "g0": 9.81,
}


def parallelogram(**params: Any) -> LagrangianSystem:
    """The planar parallelogram arm as a :class:`robodyn.LagrangianSystem`.

    Parameters
    ----------
    **params : float
        Any of ``m1..m4`` (kg), ``l1``, ``l2`` (m; ``l3 = l1``, ``l4 = l2``), ``lc1..lc4`` (m,
        CoM distances along the links), ``I1..I4`` (kg·m², moments about the CoMs, the
        lecture's ``I_{ci,zz}``), ``g0`` (m/s²). A parameter given here is folded into the
        expressions as a number; the others stay symbols (values in ``system.values``,
        defaults :data:`PARALLELOGRAM_DEFAULTS`).

    Returns
    -------
    LagrangianSystem
        Coordinates ``q1`` (absolute angle of links 1 and 3) and ``q2`` (links 2 and 4).

    Raises
    ------
    DescriptionError
        An unknown parameter, a value that is not a finite number, a negative moment of inertia
        ``I1..I4``, or one the system refuses (a mass that is not positive).

    Notes
    -----
    CoM positions: ``p_c1 = lc1 (c1, s1)``, ``p_c2 = lc2 (c2, s2)``,
    ``p_c3 = l2 (c2, s2) + lc3 (c1, s1)``, ``p_c4 = l1 (c1, s1) − lc4 (c2, s2)``;
    ``ω1 = ω3 = q̇1``, ``ω2 = ω4 = q̇2``. Then

    .. math::

        M = \\begin{pmatrix} I_1 + m_1 l_{c1}^2 + I_3 + m_3 l_{c3}^2 + m_4 l_1^2 &
        (m_3 l_2 l_{c3} - m_4 l_1 l_{c4}) c_{2-1} \\\\ \\cdot & I_2 + m_2 l_{c2}^2 + I_4 +
        m_4 l_{c4}^2 + m_3 l_2^2 \\end{pmatrix}, \\quad
        g = g_0 \\begin{pmatrix} (m_1 l_{c1} + m_3 l_{c3} + m_4 l_1) c_1 \\\\
        (m_2 l_{c2} + m_3 l_2 - m_4 l_{c4}) c_2 \\end{pmatrix}.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("Robot with
       parallelogram structure"). Default numbers are illustrative.

    Examples
    --------
    >>> from robodyn.closed_form import symbolic
    >>> from robodyn.models.closed_chains import parallelogram
    >>> sym = symbolic(parallelogram())
    >>> sym.M[0, 1]
    (-l1*lc4*m4 + l2*lc3*m3)*cos(q1 - q2)
    """
    numbers = {}
    for k, v in params.items():
        if k not in PARALLELOGRAM_DEFAULTS:
            raise DescriptionError(
                f"model 'parallelogram': unknown parameter {k!r} (parameters: {', '.join(PARALLELOGRAM_DEFAULTS)})"
            )
        try:
            x = float(v)
        except (TypeError, ValueError, OverflowError):
            x = math.nan
        if isinstance(v, (bool, str, bytes)) or not math.isfinite(x):
            raise DescriptionError(f"model 'parallelogram': parameter {k!r} must be a finite number, got {v!r}")
        if k.startswith("I") and x < 0.0:  # a negative moment about the CoM made M(q) indefinite
            raise DescriptionError(
                f"model 'parallelogram': parameter {k!r}, a moment of inertia about the CoM (kg·m²), "
                f"must not be negative, got {x:g}")
        numbers[k] = sp.Rational(repr(x))
    sym = {k: sp.Symbol(k, real=True) for k in PARALLELOGRAM_DEFAULTS}
    val = {k: numbers.get(k, sym[k]) for k in sym}
    q1, q2 = sp.symbols("q1 q2", real=True)
    c1, s1, c2, s2 = sp.cos(q1), sp.sin(q1), sp.cos(q2), sp.sin(q2)
    m1, m2, m3, m4 = (val[f"m{i}"] for i in range(1, 5))
    l1, l2 = val["l1"], val["l2"]
    lc1, lc2, lc3, lc4 = (val[f"lc{i}"] for i in range(1, 5))
    I1, I2, I3, I4 = (val[f"I{i}"] for i in range(1, 5))
    bodies = [
        dict(name="link1", mass=m1, com=(lc1 * c1, lc1 * s1), angle=q1, inertia=I1),
        dict(name="link2", mass=m2, com=(lc2 * c2, lc2 * s2), angle=q2, inertia=I2),
        dict(name="link3", mass=m3, com=(l2 * c2 + lc3 * c1, l2 * s2 + lc3 * s1), angle=q1, inertia=I3),
        dict(name="link4", mass=m4, com=(l1 * c1 - lc4 * c2, l1 * s1 - lc4 * s2), angle=q2, inertia=I4),
    ]
    values = {sym[k]: v for k, v in PARALLELOGRAM_DEFAULTS.items() if k not in params}
    latex = {sym[k]: (f"l_{{c{k[2:]}}}" if k.startswith("lc") else
                      f"I_{{c{k[1:]},zz}}" if k.startswith("I") else f"{k[0]}_{{{k[1:]}}}")
             for k in sym}
    return LagrangianSystem(
        [q1, q2], bodies, gravity=(0, -val["g0"]), name="parallelogram", values=values,
        nonzero=[s for s in (val["l1"], val["l2"], val["g0"]) if isinstance(s, sp.Symbol)],
        latex_names=latex,
    )
