"""Converged reference values of harmonic and biharmonic coordinates, with error estimates.

Finite-element solutions on meshes graded toward the cage vertices (``grading``; the data of
every coordinate are incompatible at the cage vertices and reflex corners carry singular modes,
so ungraded meshes converge slowly next to them), each computed by two independent
discretisations and at two refinement levels:

* :func:`clamped_plate_reference`: the mixed method (``biharmonic_fem``, libigl's cotangent
  Laplacian) at ``level`` and ``level - 1``, and the Morley plate element (``biharmonic_plate``,
  scikit-fem) at ``level - 1``;
* :func:`harmonic_reference`: quadratic Lagrange elements (scikit-fem ``ElementTriP2``) at
  ``level`` and ``level - 1``, and P1 (``harmonic_fem``, libigl) at ``level``.

Level k means ``max_area = cage area / (2000 · 4^k)`` (the mesh size halves per level; k >= -1)
with the grading and width bounds of :func:`coords.fem.triangulate`.  The meshes of two levels are not
nested, so Richardson extrapolation does not apply (measured: it did not reduce the error); the
error estimate is the difference between the levels divided by 2^p - 1 with the rate p measured
on the L, the pants and random polygons (see :data:`RATES`).  Nothing is cached.

Measured with ``python -m compare.reference_accuracy --level K`` (max estimate / max agreement
with the second method over all columns, α and β/diameter, at points >= 2% of the diameter
from the boundary, including the points on every vertex bisector at exactly 2%; seconds on this
2-core machine, shared):

==========================  ================  ================  ================
cage (max angle)            plate, level 0    plate, level 2    harmonic, level 2
==========================  ================  ================  ================
L (270°)                    1.7e-3, 0.2 s     1.5e-4 / 4.6e-4,  1.0e-6, 5.5 s
                                              2.7 s
pants (265°)                6.3e-3, 0.3 s     3.3e-4 / 8.4e-4,  3.2e-6, 5.2 s
                                              4.3 s
random 6-gon (318°)         5.2e-3, 0.7 s     6.3e-4 / 5.7e-4,  6.0e-7, 28 s
                                              13 s
random 10-gon (337°)        4.4e-3, 1.3 s     2.9e-4 / 7.8e-4,  7.3e-7, 35 s
                                              21 s
random 20-gon (336°)        6.4e-3, 2.1 s     4.7e-4 / 1.0e-3,  3.4e-6, 40 s
                                              23 s
random 40-gon (348°)        1.7e-2, 2.5 s     4.4e-4 / 1.0e-3,  4.7e-6, 88 s
                                              56 s
==========================  ================  ================  ================

At >= 8% of the diameter the level-2 plate estimates are 1.2e-4 to 2.5e-4.  Level 3 (4x the
triangles) reaches 4.0e-5 on the L and 8.9e-5 on the pants (15 s each), and 6.0e-5 (agreement
1.9e-4) on the random 10-gon, but takes 170 s and 4.2 GB there (2.1 million triangles).  The largest plate
errors sit in the column of a reflex vertex, 0.1-0.2 diameters from it; grading harder there
(exponent 0.9, or the geometric zone widened to 0.25 diameters) did not beat uniform
refinement per triangle.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import coords
from coords._validate import integer, points_array
from coords.cage import INSIDE, as_cage
from coords.fem import P2Harmonic, hat_values, triangulate, validate_grading

#: Level of the accurate references (the default) and of the fast ones for tests (see the
#: module docstring of ``compare.reference`` for what they reach and cost).
ACCURATE_LEVEL = 2
FAST_LEVEL = 0
#: Grading exponent of the reference meshes.
GRADING = 0.75
#: Base area fraction of level 0.
LEVEL0_FRACTION = 2000
#: Convergence rates in the mesh size (error ∝ h^p) that turn the difference between two
#: levels into an error estimate of the finer one: difference / (2^p - 1).  Mixed method,
#: measured max differences to level 3 at >= 2% of the diameter, levels 0, 1, 2: L 2.0e-3,
#: 4.9e-4, 1.1e-4; pants 3.4e-3, 7.6e-4, 2.2e-4 (ratios 3.5-4.5, rate ~2).  P2: the estimate
#: fell 6x from level 0 to 1 on the L (5.2e-5 to 8.5e-6, rate 2.6), so 2 is conservative.
RATES = {"mixed": 2.0, "p2": 2.0}


@dataclass(frozen=True)
class Reference:
    """Reference coordinates at N points of an m-vertex cage.

    Attributes
    ----------
    alpha : (N, m) float
    beta : (N, m) float or None
        None for harmonic coordinates.
    alpha_error, beta_error : (N, m) float (beta_error None for harmonic coordinates)
        Self-convergence estimate of the error of each entry (difference between two levels of
        the primary method / (2^p - 1)).
    alpha_agreement, beta_agreement : (N, m) float
        |primary - second method| per entry: at most the sum of the two methods' errors, and
        dominated by the second method's (Morley at the coarser level, or P1 of lower order):
        a check that the primary is not off by more, not an estimate of its error.
    error : float
        max of ``alpha_error`` and ``beta_error / diameter``.
    info : dict
        Methods, levels, triangle counts and seconds per step.
    """

    alpha: np.ndarray
    beta: np.ndarray | None
    alpha_error: np.ndarray
    beta_error: np.ndarray | None
    alpha_agreement: np.ndarray
    beta_agreement: np.ndarray | None
    error: float
    info: dict = field(default_factory=dict)


def level_area(cage, level: int) -> float:
    """``max_area`` of refinement level ``level`` for ``cage``: area / (2000 · 4^level)."""
    return as_cage(cage).area / (LEVEL0_FRACTION * 4.0**level)


def _check(cage, points, level, grading):
    cage = as_cage(cage)
    points = points_array(points, "points")
    level = integer(level, "level", minimum=0, maximum=4)
    grading = validate_grading(grading, "grading")
    code, _, _ = cage.classify(points)
    if (code < 0).any():
        first = int(np.flatnonzero(code < 0)[0])
        raise ValueError(f"points: {int((code < 0).sum())} of {len(points)} points lie outside "
                         f"the cage (first: row {first}, {points[first].tolist()})")
    return cage, points, level, grading


def _timed(info, key, function, *args, **kwargs):
    start = time.perf_counter()
    out = function(*args, **kwargs)
    info["seconds"][key] = round(time.perf_counter() - start, 3)
    return out


def clamped_plate_reference(cage, points, level: int = ACCURATE_LEVEL, grading: float = GRADING) -> Reference:
    """Biharmonic coordinates α, β (clamped plate) at ``points``, with error estimates.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
    points : (N, 2) array_like
        Inside the cage or on its boundary.
    level : int, default ACCURATE_LEVEL
        Refinement level (0 to 4) of the primary solution; :data:`FAST_LEVEL` for tests.
    grading : float, default GRADING
        Mesh grading exponent toward the cage vertices.

    Returns
    -------
    Reference
        ``alpha``, ``beta`` (N, m) from the mixed method at ``level``; errors from its
        difference to ``level - 1``; agreement with the Morley element at ``level - 1``.

    Raises
    ------
    ValueError, TypeError
        For points outside the cage or a bad ``level`` or ``grading``.
    """
    cage, points, level, grading = _check(cage, points, level, grading)
    info = {"methods": ("biharmonic_fem", "biharmonic_plate"), "level": level, "grading": grading,
            "triangles": {}, "seconds": {}}
    results = {}
    for name, k in (("biharmonic_fem", level), ("biharmonic_fem", level - 1), ("biharmonic_plate", level - 1)):
        scheme = _timed(info, f"{name} level {k} set-up", coords.make, name, cage,
                        max_area=level_area(cage, k), grading=grading)
        info["triangles"][f"{name} level {k}"] = len(scheme.mesh.triangles)
        results[name, k] = _timed(info, f"{name} level {k} evaluation", scheme, points)
        del scheme
    fine, coarse = results["biharmonic_fem", level], results["biharmonic_fem", level - 1]
    other = results["biharmonic_plate", level - 1]
    factor = 1.0 / (2.0 ** RATES["mixed"] - 1.0)
    alpha_error = np.abs(fine.alpha - coarse.alpha) * factor
    beta_error = np.abs(fine.beta - coarse.beta) * factor
    error = max(alpha_error.max(initial=0.0), beta_error.max(initial=0.0) / cage.diameter)
    return Reference(
        alpha=np.array(fine.alpha), beta=np.array(fine.beta), alpha_error=alpha_error,
        beta_error=beta_error, alpha_agreement=np.abs(fine.alpha - other.alpha),
        beta_agreement=np.abs(fine.beta - other.beta), error=float(error), info=info,
    )


def harmonic_reference(cage, points, level: int = ACCURATE_LEVEL, grading: float = GRADING) -> Reference:
    """Harmonic coordinates at ``points`` from graded P2 elements, with error estimates.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
    points : (N, 2) array_like
        Inside the cage or on its boundary (boundary points get the exact hat functions).
    level : int, default ACCURATE_LEVEL
        Refinement level (0 to 4) of the primary solution; :data:`FAST_LEVEL` for tests.
    grading : float, default GRADING

    Returns
    -------
    Reference
        ``alpha`` (N, m) from P2 at ``level``, ``beta`` None; errors from the difference to P2
        at ``level - 1``; agreement with ``harmonic_fem`` (P1) at ``level``.

    Raises
    ------
    ValueError, TypeError
        For points outside the cage or a bad ``level`` or ``grading``.
    """
    cage, points, level, grading = _check(cage, points, level, grading)
    info = {"methods": ("P2 (scikit-fem)", "harmonic_fem"), "level": level, "grading": grading,
            "triangles": {}, "seconds": {}}
    values = {}
    for k in (level, level - 1):
        values[k] = _timed(info, f"P2 level {k}", _p2_harmonic, cage, points, level_area(cage, k),
                           grading, info["triangles"], f"P2 level {k}")
    p1 = _timed(info, f"harmonic_fem level {level}", coords.make, "harmonic_fem", cage,
                max_area=level_area(cage, level), grading=grading)
    info["triangles"][f"harmonic_fem level {level}"] = len(p1.mesh.triangles)
    p1_alpha = p1(points).alpha
    alpha_error = np.abs(values[level] - values[level - 1]) / (2.0 ** RATES["p2"] - 1.0)
    return Reference(
        alpha=values[level], beta=None, alpha_error=alpha_error, beta_error=None,
        alpha_agreement=np.abs(values[level] - p1_alpha), beta_agreement=None,
        error=float(alpha_error.max(initial=0.0)), info=info,
    )


def _p2_harmonic(cage, points, max_area, grading, triangles, key):
    """(N, m) P2 harmonic coordinates at points (inside or on the cage) on a graded mesh."""
    center, scale = cage.center, cage.diameter
    unit = coords.Cage((cage.vertices - center) / scale)
    context = f"harmonic_reference (max_area={max_area:.6g}, grading={grading:g})"
    mesh = triangulate(unit, max_area / scale**2, context, grading)
    triangles[key] = len(mesh.triangles)
    solver = P2Harmonic(mesh, context)
    local = (points - center) / scale
    code, index, t = unit.classify(local)
    tri = mesh.locate(local, code, index, t)
    out = solver.evaluate(solver.alpha, local, tri)
    boundary = np.flatnonzero(code != INSIDE)
    out[boundary] = hat_values(cage.m, code[boundary], index[boundary], t[boundary])
    return out
