"""Built-in polygons: small cages defined by formulas, for the tests, experiments and the
command lines' ``--cage NAME`` (:data:`BUILTIN`, :func:`vertices`).

Every function returns an (m, 2) float array of counter-clockwise vertices.  (The paper's
point-to-point bar of Fig. 1, 44 vertices on [0, 10] x [0, 1], is the packaged shape
``coords.shapes.packaged.load("bar")``; the 18-vertex :func:`rectangle` here is another cage.)
"""

from __future__ import annotations

import numpy as np

from ..registry import Registry


def square() -> np.ndarray:
    """The unit square [0, 1]²."""
    return np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def l_shape() -> np.ndarray:
    """An L made of three unit squares: [0, 2]² minus [1, 2]²."""
    return np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]])


def star(points: int = 5, outer: float = 1.0, inner: float = 0.5) -> np.ndarray:
    """A star with ``points`` tips, radii ``outer`` and ``inner``, centred at the origin."""
    theta = np.pi / 2 + np.arange(2 * points) * np.pi / points
    radius = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])


def pants() -> np.ndarray:
    """The 'pants' of the paper's Fig. 2: a waist and two legs with a gap between them."""
    return np.array([
        [0.0, 0.0], [0.8, 0.0], [0.9, 1.2], [1.1, 1.2], [1.2, 0.0], [2.0, 0.0],
        [2.0, 2.0], [0.0, 2.0],
    ])


def comb(teeth: int = 4, tooth_width: float = 0.3, gap: float = 0.3, depth: float = 1.0) -> np.ndarray:
    """A comb: a spine of height 0.4 along the bottom and ``teeth`` teeth pointing up."""
    spine = 0.4
    width = teeth * tooth_width + (teeth - 1) * gap
    pts = [[0.0, 0.0], [width, 0.0]]
    for k in reversed(range(teeth)):
        x0 = k * (tooth_width + gap)
        pts += [[x0 + tooth_width, spine + depth], [x0, spine + depth]]
        if k > 0:
            pts += [[x0, spine], [x0 - gap, spine]]
    return np.array(pts, dtype=float)


def flower(m: int = 100, petals: int = 5, amplitude: float = 0.3) -> np.ndarray:
    """A smooth star-shaped 'flower' r = 1 + a cos(p θ) sampled at m vertices."""
    theta = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    radius = 1.0 + amplitude * np.cos(petals * theta)
    return np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])


def rectangle(length: float = 4.0, height: float = 1.0, per_side: int = 8) -> np.ndarray:
    """The rectangle [0, length] x [0, height], each long side split into ``per_side`` edges
    (2 per_side + 2 vertices: 18 at the defaults)."""
    xs = np.linspace(0.0, length, per_side + 1)
    bottom = np.column_stack([xs, np.zeros_like(xs)])
    top = np.column_stack([xs[::-1], np.full_like(xs, height)])
    return np.vstack([bottom, top])


#: Name -> vertex function, for ``--cage NAME`` and the tests (a :class:`~coords.registry.Registry`:
#: ``name in BUILTIN``, ``sorted(BUILTIN)``, ``BUILTIN.get(name)``).
BUILTIN = Registry("built-in cage", callable, "a function returning (m, 2) vertices",
                   name_of=lambda factory: getattr(factory, "__name__", None))
for _factory in (square, l_shape, star, pants, comb, flower, rectangle):
    BUILTIN.register(_factory)


def vertices(name: str) -> np.ndarray:
    """(m, 2) vertices of the built-in polygon ``name`` at its defaults (see :data:`BUILTIN`).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the available ones).
    """
    return BUILTIN.get(name)()


__all__ = ["BUILTIN", "vertices", "square", "l_shape", "star", "pants", "comb", "flower", "rectangle"]
