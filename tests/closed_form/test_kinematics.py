"""Symbolic kinematics of serial robots: parameter names, the DH geometry, dropped terms."""

from __future__ import annotations

import numpy as np
import pytest

from robodyn import models
from tests.closed_form._helpers import rs


def test_friction_warns():
    robot = models.planar_2r().with_friction(viscous=[0.1, 0.2])
    with pytest.warns(RuntimeWarning, match="has joint friction: the closed-form"):
        rs.symbolic(robot)


def test_pr_planar_inertia_name():
    sym = rs.symbolic(models.pr())
    assert "I2" in {str(p) for p in sym.params} and "I2zz" not in {str(p) for p in sym.params}

