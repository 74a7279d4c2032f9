"""Shared fixtures: seeded randomness, the two kernel backends."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


@pytest.fixture(params=["compiled", "casadi"])
def backend(request):
    if request.param == "compiled":
        from robodyn.kernels.build import compiler

        if compiler() is None:
            pytest.skip("no C compiler")
    return request.param
