"""Canonical trigonometric forms and their abbreviations."""

from __future__ import annotations

import pytest
import sympy as sp


def test_difference_abbreviation_is_parenthesised():
    from robodyn.closed_form.trig import abbreviation

    assert abbreviation((-1, 1), ["1", "2"], "c") == "c(2-1)"
    assert abbreviation((-1, 1), ["1", "2"], "s", latex=True) == "s_{2-1}"
    assert abbreviation((1, 1), ["1", "2"], "c") == "c12"

