"""The packaged shapes of the point-to-point figures (paper Sec. 5.4), their control points
and scripted drags.

>>> from coords.shapes import packaged
>>> cage = packaged.load("bar")
>>> cage.m, packaged.setups("bar")
(44, ['three'])
>>> packaged.drag("bar", "three", step=10, steps=10).tolist()
[[0.5, 0.5], [5.0, 2.5], [9.5, 0.5]]

The outlines are the package data ``coords/shapes/data/{bar,giraffe,snake}.svg``, read through
:func:`coords.load_cage`; the checkout's generator ``tools/make_shapes.py`` (not installed)
writes them and documents their construction.  The snake's centre line (:func:`snake_heading`,
:func:`centre_line`), which the snake's drag follows, is defined here and used by the
generator.  The control-point sets and drags below were fixed before any deformation was
computed with them.

Control points (:data:`CONTROL_POINTS`; every point strictly inside its shape)
------------------------------------------------------------------------------

``bar`` (the rectangle [0, 10] x [0, 1])
    ``"three"`` (Fig. 1): the two far ends, 0.5 from each end at mid-height, and the middle.
``giraffe`` (ground at y = 0, facing +x, head near (5.6, 5.2))
    ``"fig7"`` (Fig. 7), six points: head, base of the neck (at the withers/chest), tail tip
    (the tuft), front foot (foremost leg), hind foot (rearmost leg), body centre.  The body
    centre and the two feet anchor the body; the head and tail are the handles.
    ``"fig7_bend"``: ``"fig7"`` plus a seventh point in the middle of the neck.
    ``"fig9"`` (Fig. 9), six points: head, the four feet (hind to front), tail tip.
``snake`` (tail tip near the origin, head at the right)
    ``"fig11"`` (Fig. 11), five points on the centre line at arc lengths 0.5 (tail), 2.5
    (top of the first bend), 5.0 (the inflection), 7.5 (bottom of the second bend) and 9.5
    (in the head) of its 10.

Drags (:func:`drag`; step 0 is the rest position, ``steps`` the final one)
--------------------------------------------------------------------------

``bar/three``
    The middle point moves straight up by 2.0; the ends stay.
``giraffe/fig7``
    The head is pulled up and forward by 1.5 (at 45 degrees, +(1.06, 1.06)), the tail tip
    back by 0.5 (-x); neck base, feet and body centre stay.
``giraffe/fig7_bend``
    As ``fig7``, and the mid-neck point moves back by 0.6 (-x), so the neck has to bend.
``giraffe/fig9``
    The head moves 1.0 along the neck towards its base (down and back), the four feet move
    up by 0.3 and the tail tip moves 0.5 outward along the tail; neck and legs should shorten.

Those move linearly: ``rest + (step / steps) * displacement``.

``snake/fig11``
    The centre line's heading is blended linearly from the S
    (:func:`snake_heading` with ``bend = 0``) to a gentle C
    (``bend = 1``: constant curvature, 1.6 rad of turn), ``bend = step / steps``; every
    control point follows the centre-line point at its arc length (so the body keeps its
    length), the whole set translated to keep the centroid of the control points where it is.
"""

from __future__ import annotations

import functools
from importlib import resources

import numpy as np

from ..registry import Registry
from .._validate import integer
from ..cage import Cage

#: The packaged shapes' names (the files ``data/NAME.svg``).
NAMES = ("bar", "giraffe", "snake")

#: Snake control points: arc lengths along its centre line (tail at 0, head at 10).
SNAKE_ARC_LENGTHS = (0.5, 2.5, 5.0, 7.5, 9.5)

#: name -> setup -> (b, 2) rest positions of the control points.
CONTROL_POINTS = {
    "bar": {
        "three": [[0.5, 0.5], [5.0, 0.5], [9.5, 0.5]],
    },
    "giraffe": {
        # head, neck base, tail tip, front foot, hind foot, body centre
        "fig7": [[5.6, 5.2], [3.85, 3.85], [-0.45, 2.68], [3.63, 0.25], [0.37, 0.25],
                 [2.0, 3.2]],
        # fig7 and the middle of the neck
        "fig7_bend": [[5.6, 5.2], [3.85, 3.85], [-0.45, 2.68], [3.63, 0.25], [0.37, 0.25],
                      [2.0, 3.2], [4.35, 4.6]],
        # head, the four feet (hind to front), tail tip
        "fig9": [[5.6, 5.2], [0.37, 0.25], [0.99, 0.25], [3.01, 0.25], [3.63, 0.25],
                 [-0.45, 2.68]],
    },
    "snake": {
        # the centre line at SNAKE_ARC_LENGTHS (centre_line), 4 decimals
        "fig11": [[0.1903, 0.4623], [1.6778, 1.6214], [3.3557, 0.0], [5.0335, -1.6214],
                  [6.8439, -0.8228]],
    },
}

# name -> setup -> (b, 2) displacement at the last step of a linear drag
_TAIL_AXIS = np.array([-0.5, -0.8]) / np.hypot(0.5, 0.8)  # the giraffe's tail (its upper edge), root to tip
_NECK_AXIS = np.array([3.85 - 5.6, 3.85 - 5.2]) / np.hypot(3.85 - 5.6, 3.85 - 5.2)  # head to neck base
_UP_FORWARD = np.array([1.0, 1.0]) / np.sqrt(2.0)
_LINEAR_DRAGS = {
    "bar": {
        "three": [[0.0, 0.0], [0.0, 2.0], [0.0, 0.0]],
    },
    "giraffe": {
        "fig7": [1.5 * _UP_FORWARD, [0.0, 0.0], [-0.5, 0.0], [0.0, 0.0], [0.0, 0.0],
                 [0.0, 0.0]],
        "fig7_bend": [1.5 * _UP_FORWARD, [0.0, 0.0], [-0.5, 0.0], [0.0, 0.0], [0.0, 0.0],
                      [0.0, 0.0], [-0.6, 0.0]],
        "fig9": [1.0 * _NECK_AXIS, [0.0, 0.3], [0.0, 0.3], [0.0, 0.3], [0.0, 0.3],
                 0.5 * _TAIL_AXIS],
    },
}


def data_file(name: str):
    """The package resource ``coords/shapes/data/NAME.svg`` (an :mod:`importlib.resources`
    traversable; no check of ``name``)."""
    return resources.files(__package__).joinpath("data", f"{name}.svg")


def _read_packaged(name: str) -> Cage:
    """The packaged SVG of ``name`` as a Cage."""
    from ..io import load_cage

    resource = data_file(name)
    with resources.as_file(resource) as path:
        return load_cage(path)


#: name -> loader of the packaged shape (a :class:`~coords.registry.Registry`)
LOADERS = Registry("shape", callable, "a function returning a Cage")
for _name in NAMES:
    LOADERS.register(functools.partial(_read_packaged, _name), _name)


def _check_name(name) -> str:
    LOADERS.get(name)  # unknown names raise ValueError listing the shapes
    return name


def _check_setup(name, setup) -> str:
    name = _check_name(name)
    if not isinstance(setup, str) or setup not in CONTROL_POINTS[name]:
        raise ValueError(
            f"unknown control-point setup {setup!r} for shape {name!r}; "
            f"available: {', '.join(CONTROL_POINTS[name])}"
        )
    return setup


def load(name: str) -> Cage:
    """The packaged shape ``name`` (one of :data:`NAMES`) as a Cage, read with load_cage.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the available ones).
    """
    return LOADERS.get(name)()


def setups(name: str) -> list[str]:
    """Names of the control-point sets of shape ``name``."""
    return list(CONTROL_POINTS[_check_name(name)])


def control_points(name: str, setup: str) -> np.ndarray:
    """(b, 2) rest positions of the control points ``setup`` of shape ``name`` (a new array)."""
    setup = _check_setup(name, setup)
    return np.array(CONTROL_POINTS[name][setup], dtype=float)


def drag(name: str, setup: str, step: int, steps: int) -> np.ndarray:
    """(b, 2) target positions at ``step`` of a scripted drag of ``steps`` steps.

    ``step = 0`` returns the rest positions (:func:`control_points`) exactly, ``step = steps``
    the final targets; the motions are described in the module documentation.

    Raises
    ------
    TypeError
        If ``step`` or ``steps`` is not an integer.
    ValueError
        For an unknown shape or setup, ``steps < 1`` or ``step`` outside ``0..steps``.
    """
    setup = _check_setup(name, setup)
    steps = integer(steps, "steps", minimum=1)
    step = integer(step, "step", minimum=0, maximum=steps)
    rest = control_points(name, setup)
    t = step / steps
    if name == "snake":
        return rest + _snake_motion(t)
    return rest + t * np.array(_LINEAR_DRAGS[name][setup], dtype=float)


def _snake_motion(bend: float) -> np.ndarray:
    """(b, 2) displacement of the snake's control points from the S (bend 0) at ``bend``."""
    s = np.array(SNAKE_ARC_LENGTHS)
    rest = centre_line(s, snake_heading)
    moved = centre_line(s, lambda u: snake_heading(u, bend=bend))
    d = moved - rest
    return d - d.mean(axis=0)


# ---------------------------------------------------------------------------- the snake
#: Centre-line length and largest heading (radians) of the S.
SNAKE_LENGTH, SNAKE_TURN = 10.0, 1.2
#: Head turn (radians) forward at the end of the S, and total turn of the straightened C.
SNAKE_NOD, SNAKE_C_TURN = 0.7, 1.6
#: Half-width of the body, of the head, and length of the tapering tail.
SNAKE_BODY, SNAKE_HEAD, SNAKE_TAIL = 0.3, 0.55, 1.6


def snake_heading(s, bend: float = 0.0):
    """Heading (radians) of the snake's centre line at arc length ``s`` (tail at s = 0).

    ``bend = 0`` is the packaged S: ``SNAKE_TURN cos(2 pi s / L)`` (heading up at both ends,
    down in the middle: one inflection), with the head turned forward by ``SNAKE_NOD`` over its
    last 2 units.  ``bend = 1`` is a gentle C of the same length: constant curvature, a turn of
    ``SNAKE_C_TURN`` in all, with the same head.  In between the headings are blended
    linearly (the drag of :func:`drag`).
    """
    s = np.asarray(s, dtype=float)
    u = s / SNAKE_LENGTH
    s_curve = SNAKE_TURN * np.cos(2.0 * np.pi * u)
    c_curve = SNAKE_C_TURN * (0.5 - u)
    nod = SNAKE_NOD * smoothstep((s - (SNAKE_LENGTH - 2.0)) / 1.6)
    return (1.0 - bend) * s_curve + bend * c_curve - nod


def centre_line(s, heading, length: float = SNAKE_LENGTH, samples: int = 20001) -> np.ndarray:
    """(k, 2) points at arc lengths ``s`` of the curve with the given heading function.

    The curve starts at the origin; it is integrated with the trapezoidal rule on ``samples``
    equally spaced points of [0, length] and linearly interpolated at ``s``.
    """
    t = np.linspace(0.0, length, samples)
    theta = heading(t)
    d = np.column_stack([np.cos(theta), np.sin(theta)])
    xy = np.vstack([[0.0, 0.0], np.cumsum(0.5 * (d[1:] + d[:-1]) * (t[1] - t[0]), axis=0)])
    s = np.asarray(s, dtype=float)
    return np.column_stack([np.interp(s, t, xy[:, 0]), np.interp(s, t, xy[:, 1])])


def snake_half_width(s) -> np.ndarray:
    """Half-width at arc length ``s``: tail taper, constant body, slight neck, wider head."""
    s = np.asarray(s, dtype=float)
    tail = SNAKE_BODY * np.clip(0.3 + 0.7 * s / SNAKE_TAIL, 0.0, 1.0) ** 0.7
    head = (SNAKE_HEAD - SNAKE_BODY) * smoothstep((s - (SNAKE_LENGTH - 1.7)) / 1.1)
    neck = -0.04 * np.exp(-((s - (SNAKE_LENGTH - 1.9)) / 0.4) ** 2)
    return tail + head + neck


def smoothstep(x):
    """3x² − 2x³ of x clipped to [0, 1]: 0 below 0, 1 above 1, flat at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


__all__ = ["NAMES", "CONTROL_POINTS", "SNAKE_ARC_LENGTHS", "load", "setups", "control_points",
           "drag", "data_file", "snake_heading", "centre_line", "snake_half_width"]
