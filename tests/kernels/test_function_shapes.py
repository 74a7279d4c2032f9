"""dyn.function gives every output in the shape the NumPy method returns (matrices as matrices)."""

from __future__ import annotations

import casadi as ca
import numpy as np

import robodyn as rd


def test_functions_return_natural_shapes():
    dyn = rd.dynamics(rd.models.planar_3r(), backend="casadi")
    q = np.array([0.3, -0.2, 0.5])
    qd = np.array([0.1, 0.4, -0.3])
    M = np.asarray(dyn.function("mass_matrix")(q))
    np.testing.assert_allclose(M, dyn.mass_matrix(q), atol=1e-14)
    np.testing.assert_allclose(np.asarray(dyn.function("fk")(q)), dyn.fk(q), atol=1e-14)
    np.testing.assert_allclose(np.asarray(dyn.function("jacobian")(q)), dyn.jacobian(q), atol=1e-14)
    np.testing.assert_allclose(np.asarray(dyn.function("coriolis_matrix")(q, qd)), dyn.coriolis_matrix(q, qd), atol=1e-14)
    poses = np.asarray(dyn.function("link_poses")(q))
    assert poses.shape == (12, 4)
    np.testing.assert_allclose(poses.reshape(3, 4, 4), dyn.link_poses(q), atol=1e-14)
    d = dyn.function("inverse_dynamics_derivatives")(q, qd, qd)
    got = dyn.inverse_dynamics_derivatives(q, qd, qd)
    for a, b in zip(d, got):
        np.testing.assert_allclose(np.asarray(a), b, atol=1e-12)
    # vectors are the compiled function itself; symbolic use keeps the shapes
    assert dyn.function("inverse_dynamics") is dyn._flat_function("inverse_dynamics")
    assert dyn.function("mass_matrix")(ca.SX.sym("q", 3)).shape == (3, 3)
