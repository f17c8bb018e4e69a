"""Hypothesis strategies of random simple polygons (the polygons themselves:
:mod:`coords.shapes.random`).  Property tests are about the schemes, not about floating-point
breakdown on slivers, so degenerate polygons are rejected (``well_shaped``).
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from coords.shapes.random import (first_well_shaped, random_simple_polygon,  # noqa: F401
                                 random_star_polygon, star_polygon, untangle, well_shaped)


#: Examples of the property tests whose every example costs tens of seconds (a converged
#: finite-element reference per polygon): two under the derandomized ``ci`` profile, so the
#: suite stays within its time budget, eight under ``dev`` (HYPOTHESIS_PROFILE=dev), which
#: draws new polygons on each run to look for failures
HEAVY_EXAMPLES = 8 if os.environ.get("HYPOTHESIS_PROFILE") == "dev" else 2


@st.composite
def polygons(draw, min_vertices: int = 4, max_vertices: int = 11):
    """Hypothesis strategy: random simple polygons, half general (points in the unit square,
    2-opt untangled by :func:`untangle`), half star-shaped (angular gaps and radii), rejecting
    degenerate ones (:func:`well_shaped`).  The coordinates themselves are drawn, so a failing
    example shrinks: toward fewer vertices, and a star toward the regular polygon."""
    m = draw(st.integers(min_vertices, max_vertices))
    if draw(st.booleans()):
        coordinate = st.floats(0.0, 1.0, allow_subnormal=False)
        points = draw(st.lists(st.tuples(coordinate, coordinate), min_size=m, max_size=m))
        v = untangle(np.array(points))
    else:
        gaps = draw(st.lists(st.floats(0.2, 1.0), min_size=m, max_size=m))
        radii = draw(st.lists(st.floats(0.3, 1.0), min_size=m, max_size=m))
        v = star_polygon(gaps, radii)
    assume(well_shaped(v))
    return v


@st.composite
def general_polygons(draw, min_vertices: int = 6, max_vertices: int = 40, min_angle: float = 8.0):
    """Hypothesis strategy: :func:`first_well_shaped` polygons with a drawn seed and size, with
    the thresholds of :func:`well_shaped` (edges and clearances at least 2% of the diameter,
    angles above ``min_angle`` degrees).  A seed, not coordinates: for 40 vertices almost no
    random point set passes those thresholds, so hypothesis could not draw them by rejection;
    a failure here reports its seed and size, which reproduce it."""
    return first_well_shaped(draw(st.integers(0, 2**32 - 1)), draw(st.integers(min_vertices, max_vertices)),
                             0.02, min_angle)
