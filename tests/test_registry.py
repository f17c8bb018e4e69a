"""The registry, option handling, evaluation arguments and the result object."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes


def test_available_lists_core_schemes():
    names = coords.available()
    assert {"biharmonic_bem", "harmonic_bem", "mean_value"} <= set(names)
    assert names == sorted(names)


def test_unknown_scheme():
    with pytest.raises(ValueError, match="unknown scheme 'nope'; available: .*biharmonic_bem"):
        coords.make("nope", shapes.square())
    with pytest.raises(ValueError, match="unknown scheme 3"):
        coords.make(3, shapes.square())


def test_unknown_option_lists_allowed():
    with pytest.raises(ValueError, match=r"unknown option\(s\) 'virtual'.*allowed: formulation \(default 'consistent'\), virtual_vertices \(default None\), .*collocation \(default 1\)"):
        coords.make("biharmonic_bem", shapes.square(), virtual=2)
    with pytest.raises(ValueError, match="allowed: none"):
        coords.make("mean_value", shapes.square(), virtual_vertices=2)


def test_make_accepts_cage_or_vertices():
    cage = coords.Cage(shapes.square())
    assert coords.make("mean_value", cage).cage is cage
    assert coords.make("mean_value", shapes.square()).cage.m == 4


def test_register_errors():
    with pytest.raises(TypeError, match="subclass of coords.Scheme"):
        coords.register(int)

    class Nameless(coords.Scheme):
        pass

    with pytest.raises(ValueError, match="must define a non-empty string 'name'"):
        coords.register(Nameless)

    class Clash(coords.Scheme):
        name = "mean_value"

    with pytest.raises(ValueError, match="'mean_value' is already registered"):
        coords.register(Clash)


def test_register_a_new_scheme_and_use_it():
    @coords.register
    class Constant(coords.Scheme):
        """Partition of unity only: every coordinate equals 1/m (for this test)."""
        name = "test_constant"
        lagrange = False
        linear_precision = False

        def _evaluate(self, points, code, index, t, derivatives):
            return {"alpha": np.full((len(points), self.cage.m), 1.0 / self.cage.m)}

    try:
        res = coords.make("test_constant", shapes.square())([[0.5, 0.5]])
        assert np.allclose(res.alpha, 0.25)
        assert "test_constant" in coords.available()
    finally:
        coords.registry._REGISTRY.pop("test_constant")


@pytest.mark.parametrize("kwargs,error,match", [
    ({"points": [0.5, 0.5]}, ValueError, r"points must have shape \(N, 2\), got shape \(2,\)"),
    ({"points": [[0.5, np.nan]]}, ValueError, "points must be finite: 1 row"),
    ({"points": [["a", "b"]]}, TypeError, "points must be an array of real numbers"),
    ({"points": [[0.5, 0.5]], "derivatives": 3}, ValueError, "derivatives must be <= 2"),
    ({"points": [[0.5, 0.5]], "derivatives": 1.0}, TypeError, "derivatives must be an integer"),
    ({"points": [[0.5, 0.5]], "outside": "clip"}, ValueError, "outside must be one of 'nan', 'raise'"),
    ({"points": [[5.0, 5.0]]}, ValueError, "1 of 1 points lie outside the cage"),
])
def test_evaluation_argument_errors(kwargs, error, match):
    scheme = coords.make("mean_value", shapes.square())
    with pytest.raises(error, match=match):
        scheme(**kwargs)


def test_interpolate_errors_and_shapes():
    sq = shapes.square()
    lagrange = coords.make("mean_value", sq)([[0.5, 0.5], [0.25, 0.5]], derivatives=1)
    hermite = coords.make("biharmonic_bem", sq)([[0.5, 0.5], [0.25, 0.5]], derivatives=1)
    f = np.arange(4.0)
    assert lagrange.interpolate(f).shape == (2,)
    assert lagrange.interpolate(np.c_[f, f, f]).shape == (2, 3)
    assert lagrange.gradient(f).shape == (2, 2)
    assert hermite.gradient(np.c_[f, f], np.zeros((4, 2))).shape == (2, 2, 2)
    with pytest.raises(ValueError, match="has no beta coordinates"):
        lagrange.interpolate(f, f)
    with pytest.raises(ValueError, match="interpolates normal derivatives too: pass d"):
        hermite.interpolate(f)
    with pytest.raises(ValueError, match=r"f must have one row per cage vertex/edge: expected shape \(4,\)"):
        lagrange.interpolate(np.arange(5.0))
    with pytest.raises(ValueError, match="d must have the same shape as f"):
        hermite.interpolate(f, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="f must be finite"):
        lagrange.interpolate([0, 1, np.nan, 2])
    with pytest.raises(ValueError, match=r"f must have shape \(4,\) or \(4, k\)"):
        lagrange.interpolate(np.zeros((4, 1, 1)))
    with pytest.raises(ValueError, match="Hessians were not evaluated"):
        lagrange.hessian(f)
    plain = coords.make("mean_value", sq)([[0.5, 0.5]])
    with pytest.raises(ValueError, match="gradients were not evaluated"):
        plain.gradient(f)


def test_chunked_threaded_evaluation_matches_single_chunk(monkeypatch):
    scheme = coords.make("biharmonic_bem", shapes.star())
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 1, (3000, 2))
    whole = scheme(pts, outside="nan")
    monkeypatch.setattr(coords.registry, "WORKING_SET_BYTES", 8 * scheme._floats_per_point(0) * 97)
    chunked = scheme(pts, outside="nan")
    assert np.array_equal(np.isnan(whole.alpha), np.isnan(chunked.alpha))
    ok = whole.inside
    assert np.abs(whole.alpha[ok] - chunked.alpha[ok]).max() < 1e-12
    assert np.abs(whole.beta[ok] - chunked.beta[ok]).max() < 1e-12
