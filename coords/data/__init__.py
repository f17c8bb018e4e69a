"""Data files shipped with the package: the point-to-point shapes ``bar.svg``, ``giraffe.svg``
and ``snake.svg`` (see :mod:`coords.data.make_shapes`, which generates them, and
:mod:`coords.p2p.shapes`, which loads them)."""
