"""Coordinate schemes, one per module; importing this package registers them all."""

from . import biharmonic_bem, harmonic_bem, mean_value  # noqa: F401
