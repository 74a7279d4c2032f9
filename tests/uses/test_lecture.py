"""The lecture's worked example of uniform time scaling, as the lecture states it."""

from __future__ import annotations

import numpy as np
import pytest

from robodyn.uses.lecture import LECTURE_LIMITS, scaling_example


@pytest.fixture(scope="module")
def example():
    return scaling_example()


def test_only_joint_1_violates_its_limit_in_half_a_second(example):
    assert example.original.trajectory.duration == 0.5
    assert example.violations and {v.joint for v in example.violations} == {0}
    np.testing.assert_allclose(example.original.trajectory.q[0], [-np.pi / 2, 0.0])
    np.testing.assert_allclose(example.original.trajectory.q[-1], [0.0, np.pi / 2])


def test_k_2_fits_and_the_minimal_k_is_exact(example):
    assert example.scaled.trajectory.duration == pytest.approx(1.0)
    assert example.scaled.within_limits()
    assert 1.0 < example.k_min < 2.0
    assert example.minimal.within_limits()
    peak = example.minimal.peak()
    assert np.isclose(peak.max(), LECTURE_LIMITS[0], rtol=1e-9)  # it touches the limit
    # gravity does not scale
    np.testing.assert_array_equal(example.scaled.gravity, example.original.gravity)
