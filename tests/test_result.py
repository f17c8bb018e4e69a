"""coords.Coordinates: its short repr and the shapes its interpolation errors report."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes


def test_repr_is_short_and_names_the_arrays_present():
    points = [[0.5, 0.5], [0.25, 0.5], [5.0, 5.0]]
    result = coords.make("biharmonic_bem", shapes.square())(points, derivatives=1, outside="nan")
    text = repr(result)
    assert text == ("Coordinates(scheme='biharmonic_bem', N=3, m=4, "
                    "arrays=('alpha', 'beta', 'grad_alpha', 'grad_beta'), outside=1)")
    assert str(result) == text
    plain = coords.make("mean_value", shapes.square())(np.full((2000, 2), 0.5))
    assert repr(plain) == "Coordinates(scheme='mean_value', N=2000, m=4, arrays=('alpha',), outside=0)"


def test_interpolation_errors_report_the_shape_given():
    """The shapes in the messages are the caller's, not the (m, k) reshaped copies."""
    lagrange = coords.make("mean_value", shapes.square())([[0.5, 0.5]])
    hermite = coords.make("biharmonic_bem", shapes.square())([[0.5, 0.5]])
    with pytest.raises(ValueError, match=r"f must have one row per cage vertex/edge: expected shape "
                                         r"\(4,\) or \(4, k\), got shape \(3,\)$"):
        lagrange.interpolate(np.zeros(3))
    with pytest.raises(ValueError, match=r"got shape \(3, 2\)$"):
        lagrange.interpolate(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"d must have one row per cage vertex/edge: .* got shape \(5,\)$"):
        hermite.interpolate(np.zeros(4), np.zeros(5))
    with pytest.raises(ValueError, match=r"d must have the same shape as f: f has \(4,\), d has \(4, 2\)$"):
        hermite.interpolate(np.zeros(4), np.zeros((4, 2)))
