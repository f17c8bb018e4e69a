"""Hypothesis strategies of random simple polygons (the polygons themselves:
:mod:`coords.random_polygons`).  Property tests are about the schemes, not about floating-point
breakdown on slivers, so degenerate polygons are rejected (``well_shaped``).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from coords.random_polygons import (first_well_shaped, random_simple_polygon,  # noqa: F401
                                    random_star_polygon, well_shaped)


@st.composite
def polygons(draw, min_vertices: int = 4, max_vertices: int = 11):
    """Hypothesis strategy: random simple polygons, half general (2-opt untangled), half
    star-shaped, rejecting degenerate ones (:func:`well_shaped`)."""
    seed = draw(st.integers(0, 2**32 - 1))
    m = draw(st.integers(min_vertices, max_vertices))
    rng = np.random.default_rng(seed)
    v = random_simple_polygon(rng, m) if draw(st.booleans()) else random_star_polygon(rng, m)
    assume(well_shaped(v))
    return v


@st.composite
def general_polygons(draw, min_vertices: int = 6, max_vertices: int = 40, min_angle: float = 8.0):
    """Hypothesis strategy: :func:`first_well_shaped` polygons with a drawn seed and size, with
    the thresholds of :func:`well_shaped` (edges and clearances at least 2% of the diameter,
    angles above ``min_angle`` degrees)."""
    return first_well_shaped(draw(st.integers(0, 2**32 - 1)), draw(st.integers(min_vertices, max_vertices)),
                             0.02, min_angle)
