"""The refined consistent BEM agrees with the lightning coordinates to <= 1e-6 (issue 17).

The two methods are independent (boundary integrals with piecewise-polynomial densities and
corner modes, against rational least squares with a boundary residual ~1e-9), so agreement to
1e-6 at points >= 2% of the diameter inside is evidence that both are right there.  The
settings and the measured differences are the table of docs/bem_accuracy.md, "Converging to
the lightning coordinates" (``python -m experiments.bem_lightning``); the default settings
stay 7e-6 - 1.5e-4 off on the same points, so the comparison can fail.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import coords
from coords.bem.scheme import default_subedge_length
from coords.compare.accuracy import band_points, cage_named

BOUND = 1e-6


@functools.lru_cache(maxsize=None)
def lightning(name: str, kind: str):
    """The lightning values at the study's points (fitted once per cage and kind)."""
    cage = cage_named(name)
    pts, _ = band_points(cage)
    return cage, pts, coords.make(f"{kind}_lightning", cage)(pts)


def largest_difference(res, ref, cage) -> float:
    out = np.abs(res.alpha - ref.alpha).max()
    if ref.beta is not None:
        out = max(out, np.abs(res.beta - ref.beta).max() / cage.diameter)
    return float(out)


# (cage, kind, options with max_subedge_length as a multiple of the default, measured max of
# α and β/diameter at >= 2% inside, and the same with the default options)
CASES = [
    ("square", "biharmonic", {"corner_modes": "rich", "filter_cutoff": 1e-12}, 6.2e-9, 6.9e-6),
    ("l_shape", "biharmonic", {"corner_modes": "rich", "filter_cutoff": 1e-12, "scale": 0.5},
     7.6e-9, 2.5e-5),
    ("pants", "biharmonic", {"corner_modes": "rich", "filter_cutoff": 1e-12, "scale": 0.25},
     2.6e-7, 1.5e-4),
    ("square", "harmonic", {"corner_modes": "rich"}, 3.5e-16, 7.7e-5),
    ("rectangle", "harmonic", {"corner_modes": "rich", "scale": 0.5}, 1.9e-7, 8.1e-4),
    ("pants", "harmonic", {"corner_modes": "rich", "scale": 0.25}, 2.4e-7, 1.4e-4),
]


@pytest.mark.slow
@pytest.mark.parametrize("name, kind, options, measured, default", CASES,
                         ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_refined_bem_agrees_with_lightning(name, kind, options, measured, default):
    cage, pts, ref = lightning(name, kind)
    options = dict(options)
    scale = options.pop("scale", 1.0)
    options["max_subedge_length"] = scale * default_subedge_length(cage)
    refined = largest_difference(coords.make(f"{kind}_bem", cage, **options)(pts), ref, cage)
    coarse = largest_difference(coords.make(f"{kind}_bem", cage)(pts), ref, cage)
    assert refined <= BOUND, (name, kind, refined, measured)
    # the default settings miss the bound on the same points: the comparison can fail
    assert coarse > BOUND, (name, kind, coarse, default)


def test_filter_cutoff_is_validated_by_name():
    cage = cage_named("square")
    with pytest.raises(ValueError, match=r"filter_cutoff must be < 1 \(relative to the largest "
                                         r"singular value\), got 1.0"):
        coords.make("biharmonic_bem", cage, filter_cutoff=1.0)
    with pytest.raises(ValueError, match="filter_cutoff must be a finite number > 0, got 0.0"):
        coords.make("biharmonic_bem", cage, filter_cutoff=0)
    with pytest.raises(ValueError, match="unknown option.*'filter_cutoff' for scheme 'harmonic_bem'"):
        coords.make("harmonic_bem", cage, filter_cutoff=1e-12)
    with pytest.raises(ValueError, match=r"filter_cutoff must be in \(0, 1\), got 2.0"):
        coords.bem.consistent.ConsistentSystem(cage, True, max_subedge_length=0.03, gap_factor=0.1,
                                               min_subedges_per_edge=2, collocation=1,
                                               filter_cutoff=2.0)
