"""Named parts of the packaged giraffe (``coords.shapes.packaged.load("giraffe")``), in source
coordinates, for the metrics of the giraffe figures (paper Figs. 7 and 9).

The outline (body 0-4.2 × 2.5-4.2, legs 0.3-0.4 wide down to y = 0, neck up and forward to
the head at x > 5, a short tail at x < 0) was fixed with the shape; the parts below were read
off it before any deformation was run.
"""

from __future__ import annotations

import numpy as np

from ._p2p import segment

#: Legs: centre lines from the foot (control points of set-up "fig9") up to the body.
LEG_X = (0.37, 0.99, 3.01, 3.63)
LEG_BOTTOM, LEG_TOP = 0.25, 2.3
#: Neck centre line: between the midpoints of the neck's base and of its top (below the head).
NECK = ((4.1, 4.2), (4.83, 5.36))
#: Tail centre line: from the middle of its root to the tail tip control point.
TAIL = ((-0.05, 3.3), (-0.45, 2.68))


def legs() -> list[np.ndarray]:
    """Centre lines of the four legs (40 points each)."""
    return [segment((x, LEG_BOTTOM), (x, LEG_TOP)) for x in LEG_X]


def neck() -> np.ndarray:
    return segment(*NECK)


def tail() -> np.ndarray:
    return segment(*TAIL, count=20)


def regions(cage, count: int = 4000, seed: int = 0) -> dict[str, np.ndarray]:
    """Uniform samples of the head (x >= 5, y >= 4.9), the tail (x <= 0), the legs (below the
    body, y <= 2.3) and the body, at least 0.02 inside the outline."""
    pts = cage.sample_interior(count, seed=seed)
    pts = pts[cage.boundary_distance(pts) >= 0.02]
    x, y = pts[:, 0], pts[:, 1]
    return {"head": pts[(x >= 5.0) & (y >= 4.9)], "tail": pts[x <= 0.0],
            "legs": pts[y <= LEG_TOP],
            "body": pts[(y > 2.6) & (x > 0.2) & (x < 3.8) & (y < 3.6)]}
