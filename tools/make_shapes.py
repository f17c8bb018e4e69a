"""Generate the packaged point-to-point shapes ``bar.svg``, ``giraffe.svg`` and ``snake.svg``.

The files ``coords/shapes/data/*.svg`` are its output; from the checkout's root, regenerate
them with::

    python tools/make_shapes.py            # writes into coords/shapes/data/
    python tools/make_shapes.py OUTDIR     # writes into OUTDIR

This script is part of the checkout, not of the installed package: the library reads only the
SVG files (:mod:`coords.shapes.packaged`), which also defines the snake's centre line used here.

The construction is deterministic (fixed key points and closed-form curves, coordinates rounded
to :data:`DECIMALS` decimals), so the output is byte-identical from run to run.

Every shape is a single simple polygon, written as one ``<path d="M ... Z"/>`` of straight
segments, which :func:`coords.load_cage` reads back vertex for vertex: SVG's y axis points
down, so the file holds ``(x, -y)`` and the loaded cage has the ``(x, y)`` of the functions
below (``load_cage`` also makes the loop counter-clockwise starting at its smallest ``(x, y)``
vertex, which is how these functions already return it).

Shapes (the paper's point-to-point figures, Weber, Poranne and Gotsman 2012, Sec. 5.4):

``bar``  (Fig. 1)
    The rectangle [0, 10] x [0, 1]; long sides split into 20 edges of length 0.5, short
    sides into 2 edges of length 0.5: 44 vertices.
``giraffe``  (Figs. 7, 9)
    A side view: body about 4.2 long and 1.4 high on four thin legs 2.5 long, a neck going
    up and forward to a head with two blunt horns (ossicones) and an ear, and a thin tail
    with a tuft hanging from the rump; total height 6.  Built from hand-placed key points
    (:data:`GIRAFFE_KEYS`) whose straight runs are split into the fewest equal edges of at most
    :data:`GIRAFFE_SPACING`; feet, horn tops, ear and tuft are blunt (two or more vertices).
``snake``  (Fig. 11)
    A band around an S-shaped centre line of length :data:`SNAKE_LENGTH`, whose heading is
    ``SNAKE_TURN * cos(2 pi s / L)`` (one inflection, in the middle) with the head turned
    forward by ``SNAKE_NOD`` (:func:`~coords.shapes.packaged.snake_heading`); half-width
    :func:`~coords.shapes.packaged.snake_half_width`: a tail that tapers to a rounded tip, a body of constant width,
    a slight neck and a wider, rounded head.  (The paper's snake wears glasses; they are
    left out, the outline is a single simple polygon.)
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":  # run as a script: use the coords of this checkout, not an installed one
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from coords.geometry import canonical_order
from coords.shapes.packaged import SNAKE_LENGTH, centre_line, snake_half_width, snake_heading

#: Where the packaged SVG files live (the default output folder).
DATA = Path(__file__).resolve().parents[1] / "coords" / "shapes" / "data"

#: Decimals kept in every coordinate (and written to the SVG files).
DECIMALS = 4

# ---------------------------------------------------------------------------- bar
BAR_LENGTH, BAR_HEIGHT, BAR_EDGE = 10.0, 1.0, 0.5


def bar() -> np.ndarray:
    """(44, 2) counter-clockwise vertices of the bar [0, 10] x [0, 1], edges of length 0.5."""
    xs = np.linspace(0.0, BAR_LENGTH, int(round(BAR_LENGTH / BAR_EDGE)) + 1)
    bottom = np.column_stack([xs, np.zeros_like(xs)])
    right = [[BAR_LENGTH, BAR_HEIGHT / 2]]
    top = np.column_stack([xs[::-1], np.full_like(xs, BAR_HEIGHT)])
    left = [[0.0, BAR_HEIGHT / 2]]
    return _finish(np.vstack([bottom, right, top, left]))


# ---------------------------------------------------------------------------- giraffe
#: Target edge length of the giraffe's straight runs.
GIRAFFE_SPACING = 0.55


def _foot(x_left: float, width: float = 0.30, chamfer: float = 0.08) -> list:
    """A blunt hoof: the bottom of a leg with its two corners cut (4 vertices, left to right)."""
    x_right = x_left + width
    return [(x_left, chamfer), (x_left + chamfer, 0.0), (x_right - chamfer, 0.0),
            (x_right, chamfer)]


#: Key points of the giraffe outline, counter-clockwise (y up, ground at y = 0), grouped by
#: part.  Consecutive key points are joined by straight runs split into equal edges.
GIRAFFE_KEYS = [
    # hind leg A (rearmost): down its back edge, hoof, up its front edge
    (0.15, 2.55), *_foot(0.22), (0.55, 2.25),
    # crotch between the hind legs
    (0.68, 2.38),
    # hind leg B
    (0.81, 2.25), *_foot(0.84), (1.20, 2.55),
    # belly
    (2.00, 2.45),
    # front leg C
    (2.80, 2.55), *_foot(2.86), (3.20, 2.25),
    # crotch between the front legs
    (3.33, 2.38),
    # front leg D (foremost)
    (3.46, 2.25), *_foot(3.48), (3.85, 2.60),
    # chest
    (4.10, 3.00), (4.20, 3.45),
    # front of the neck, up and forward to the throat
    (5.00, 5.20),
    # head: jaw, rounded muzzle, nose, forehead
    (5.50, 4.95), (5.85, 4.93), (5.98, 5.05), (5.98, 5.24), (5.85, 5.36), (5.40, 5.60),
    # a horn (ossicone) with a blunt top
    (5.30, 5.66), (5.31, 5.92), (5.18, 5.96), (5.16, 5.69),
    # an ear, pointing back, with a blunt tip
    (5.04, 5.68), (4.76, 5.84), (4.70, 5.74), (4.84, 5.58),
    # back of the neck down to the withers
    (4.66, 5.52), (3.50, 4.20),
    # back and rump
    (2.00, 3.95), (0.35, 3.80), (0.10, 3.72),
    # tail: upper edge, tuft, lower edge
    (-0.40, 2.92), (-0.55, 2.75), (-0.56, 2.58), (-0.46, 2.50), (-0.36, 2.58), (-0.30, 2.78),
    (0.04, 3.32),
    # back of the thigh down to leg A
    (0.00, 3.00),
]


def giraffe() -> np.ndarray:
    """(m, 2) counter-clockwise vertices of the giraffe (m about 100), see the module docs."""
    return _finish(_split_runs(np.array(GIRAFFE_KEYS, dtype=float), GIRAFFE_SPACING))


# ---------------------------------------------------------------------------- snake
#: Centre-line samples per side of the outline.
SNAKE_SAMPLES = 44
#: How far the snout reaches beyond the last centre-line sample.
SNAKE_SNOUT = 0.6


def snake() -> np.ndarray:
    """(m, 2) counter-clockwise vertices of the snake (m about 100), see the module docs."""
    length = SNAKE_LENGTH
    # centre-line samples, denser near the ends where the width changes
    u = np.linspace(0.0, 1.0, SNAKE_SAMPLES)
    s = length * (0.5 - 0.5 * np.cos(np.pi * u)) * 0.25 + length * u * 0.75
    s = s[1:-1]  # the ends are capped below
    c = centre_line(s, snake_heading)
    theta = snake_heading(s)
    d = np.column_stack([np.cos(theta), np.sin(theta)])  # unit tangent
    n = np.column_stack([-np.sin(theta), np.cos(theta)])  # left normal
    w = snake_half_width(s)[:, None]
    right, left = c - w * n, c + w * n
    # rounded caps around the first and last centre-line sample: a half circle at the tail,
    # a half ellipse reaching SNAKE_SNOUT ahead at the head
    tail_angles = np.linspace(0.5, 1.5, 5)[1:-1] * np.pi + theta[0]
    head_angles = np.linspace(-0.5, 0.5, 9)[1:-1] * np.pi + theta[-1]
    tail_cap = c[0] + w[0] * np.column_stack([np.cos(tail_angles), np.sin(tail_angles)])
    along, across = np.cos(head_angles - theta[-1]), np.sin(head_angles - theta[-1])
    head_cap = c[-1] + SNAKE_SNOUT * along[:, None] * d[-1] + w[-1] * across[:, None] * n[-1]
    # counter-clockwise: along the right side from tail to head, round the snout, back along
    # the left side, round the tail tip
    return _finish(np.vstack([right, head_cap, left[::-1], tail_cap]))


# ---------------------------------------------------------------------------- helpers
def _split_runs(keys: np.ndarray, spacing: float) -> np.ndarray:
    """Closed polygon through ``keys`` with each side split into the fewest equal edges of length at most ``spacing``."""
    out = []
    for a, b in zip(keys, np.roll(keys, -1, axis=0)):
        count = max(1, int(np.ceil(np.hypot(*(b - a)) / spacing - 1e-9)))
        t = np.arange(count)[:, None] / count
        out.append(a + t * (b - a))
    return np.vstack(out)


def _finish(v: np.ndarray) -> np.ndarray:
    """Rounded to DECIMALS, counter-clockwise, starting at the smallest (x, y) vertex."""
    return canonical_order(np.round(np.asarray(v, dtype=float), DECIMALS) + 0.0)


#: Name -> vertex function.
SHAPES = {"bar": bar, "giraffe": giraffe, "snake": snake}


def _number(x: float) -> str:
    text = f"{x:.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def svg_text(name: str, vertices: np.ndarray) -> str:
    """The SVG document of one outline: a single closed path, y flipped (SVG's y points down)."""
    p = np.column_stack([vertices[:, 0], 0.0 - vertices[:, 1]])
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo))
    box = " ".join(_number(x) for x in (lo[0] - pad, lo[1] - pad, hi[0] - lo[0] + 2 * pad,
                                         hi[1] - lo[1] + 2 * pad))
    d = "M " + " L ".join(f"{_number(x)},{_number(y)}" for x, y in p) + " Z"
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<!-- {name}: generated by tools/make_shapes.py; do not edit by hand -->\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{box}">\n'
        f'  <path d="{d}" fill="#dde6f0" stroke="#223" stroke-width="{_number(pad / 5)}"/>\n'
        '</svg>\n'
    )


def write(outdir) -> list[Path]:
    """Write every shape's SVG into ``outdir``; returns the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in SHAPES.items():
        path = outdir / f"{name}.svg"
        path.write_text(svg_text(name, make()), encoding="utf-8", newline="\n")
        paths.append(path)
    return paths


if __name__ == "__main__":
    for written in write(sys.argv[1] if len(sys.argv) > 1 else DATA):
        print(written)
