"""Every shape the project uses, in one namespace.

:mod:`~coords.shapes.builtin`
    Polygons defined by formulas (square, L, star, pants, comb, flower, rectangle), looked up
    by name with :func:`~coords.shapes.builtin.vertices` (the command lines' ``--cage NAME``).
:mod:`~coords.shapes.packaged`
    The paper's point-to-point shapes read from the package's SVG files (bar, giraffe, snake),
    with their control-point set-ups and scripted drags: :func:`~coords.shapes.packaged.load`.
:mod:`~coords.shapes.random`
    Random simple and star-shaped polygons, and the test that rejects degenerate ones.

The built-in polygons are also names of this package (``coords.shapes.l_shape()``).  Built-in
and packaged names differ: ``"rectangle"`` (18 vertices on [0, 4] x [0, 1]) is built in,
``"bar"`` (44 vertices on [0, 10] x [0, 1], the paper's Fig. 1) is packaged.
"""

from . import builtin, packaged, random
from .builtin import BUILTIN, comb, flower, l_shape, pants, rectangle, square, star

__all__ = ["builtin", "packaged", "random", "BUILTIN", "square", "l_shape", "star", "pants", "comb",
           "flower", "rectangle"]
