"""Robot → CasADi SX expression graphs, with the robot's numbers folded in as constants.

Each function takes a :class:`robodyn.Robot` and SX symbols and returns SX expressions;
:mod:`robodyn.graphs.functions` wraps them into named ``casadi.Function`` objects that the
kernel layer compiles. Derivatives (linearization, optimal control) come from CasADi's AD
on these same graphs.
"""
