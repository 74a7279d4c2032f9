"""Models → CasADi SX expression graphs, with the models' numbers folded in as constants.

* :mod:`~robodyn.graphs.spatial`, :mod:`~robodyn.graphs.kinematics`,
  :mod:`~robodyn.graphs.newton_euler`, :mod:`~robodyn.graphs.crba`,
  :mod:`~robodyn.graphs.forward`: the rigid-body algorithms on SX;
* :mod:`~robodyn.graphs.terms`: the terms a model gives the kernel builders (a robot's, by
  those algorithms; a closed form's come from :mod:`robodyn.closed_form.numeric`);
* :mod:`~robodyn.graphs.joint_space`: rigid-body terms plus the joint-space extensions
  (motors, friction) of :mod:`robodyn.extensions`;
* :mod:`~robodyn.graphs.derivatives`: derivatives of the inverse and forward dynamics by AD;
* :mod:`~robodyn.graphs.registry`: THE kernel registry — named inputs with sizes, named
  outputs with shapes — and ``build_function``, which makes each kernel's
  ``casadi.Function`` for the kernel layer to compile.
"""
