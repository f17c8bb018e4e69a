"""Converged reference values of harmonic and biharmonic coordinates, with error estimates.

Finite-element solutions on meshes graded toward the cage vertices (``grading``; the data of
every coordinate are incompatible at the cage vertices and reflex corners carry singular modes,
so ungraded meshes converge slowly next to them), each computed by two independent
discretisations and at two refinement levels:

* :func:`clamped_plate_reference`: the Morley plate element (``biharmonic_plate``, scikit-fem)
  at ``level`` and ``level - 1``, and the mixed method (``biharmonic_fem``, libigl's cotangent
  Laplacian) at ``level``, both with the vertex singularities subtracted
  (``singular="subtract"``, :mod:`coords.fem.singular`);
* :func:`harmonic_reference`: quadratic Lagrange elements (scikit-fem ``ElementTriP2``) at
  ``level`` and ``level - 1``, and P1 (``harmonic_fem``, libigl) at ``level``.

Level k means triangle areas at most cage area / (2000 · 4^k), ``max_triangle_area`` that over
diameter² (the mesh size halves per level; k >= -1)
with the grading and width bounds of :func:`coords.fem.triangulate`.  The meshes of two levels are not
nested, so Richardson extrapolation does not apply (measured: it did not reduce the error); the
error estimate is the difference between the levels divided by 2^p - 1 with the rate p measured
on the L, the pants and random polygons (see :data:`RATES`).  Nothing is cached.

Why the Morley element is the primary, and the measured accuracy and cost of every level on
six cages: docs/references.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import coords
from coords._validate import integer, points_array
from coords.cage import INSIDE, OUTSIDE, as_cage
from coords.fem import P2Harmonic, hat_values, triangulate, validate_grading
from coords.geometry import outside_points_error

#: Level of the accurate references (the default) and of the fast ones for tests (see the
#: module docstring of ``coords.compare.reference`` for what they reach and cost).
ACCURATE_LEVEL = 2
FAST_LEVEL = 1
#: Grading exponent of the reference meshes.
GRADING = 0.75
#: Base area fraction of level 0.
LEVEL0_FRACTION = 2000
#: Convergence rates in the mesh size (error ∝ h^p) that turn the difference between two
#: levels into an error estimate of the finer one: difference / (2^p - 1).  Morley element
#: with σ subtracted, rates of the differences between levels 0, 1 and 2 at >= 2% of the
#: diameter: unit square 2.2, L 2.2, pants 2.3, comb 2.4, random 6-, 10-, 20-gons 2.3, 2.0,
#: 2.0 (``python -m experiments.singular_convergence``).  Mixed method (unsubtracted), measured
#: max differences to level 3, levels 0, 1, 2: L 2.0e-3, 4.9e-4, 1.1e-4; pants 3.4e-3,
#: 7.6e-4, 2.2e-4 (ratios 3.5-4.5, rate ~2).  P2: the estimate fell 6x from level 0 to 1 on
#: the L (5.2e-5 to 8.5e-6, rate 2.6), so 2 is conservative.
RATES = {"biharmonic_plate": 2.0, "biharmonic_fem": 2.0, "p2": 2.0}
#: Primary and second method of the clamped-plate references, and the level of the second
#: method relative to the primary's.
PLATE_METHODS = ("biharmonic_plate", "biharmonic_fem")
SECOND_LEVEL = {"biharmonic_fem": 0, "biharmonic_plate": -1}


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
        dominated by the second method's (the mixed method, less accurate per level than the
        Morley element, or P1 of lower order): a check that the primary is not off by more,
        not an estimate of its error.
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
    """``max_triangle_area`` of refinement level ``level`` for ``cage``: area / (2000 · 4^level),
    over diameter²."""
    cage = as_cage(cage)
    return cage.area / (LEVEL0_FRACTION * 4.0**level) / cage.diameter**2


def _check(cage, points, level, grading):
    cage = as_cage(cage)
    points = points_array(points, "points")
    level = integer(level, "level", minimum=0, maximum=4)
    grading = validate_grading(grading, "grading")
    code, _, _ = cage.classify(points)
    outside = code == OUTSIDE
    if outside.any():
        raise outside_points_error(points, outside, "the reference solutions are defined only "
                                   "inside and on the cage")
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
        ``alpha``, ``beta`` (N, m) from the Morley element with the vertex singularities
        subtracted (``biharmonic_plate``, ``singular="subtract"``) at ``level``; errors from its
        difference to ``level - 1``; agreement with the mixed method (``biharmonic_fem``, also
        subtracted) at ``level``.

    Raises
    ------
    ValueError, TypeError
        For points outside the cage or a bad ``level`` or ``grading``.
    """
    cage, points, level, grading = _check(cage, points, level, grading)
    primary, second = PLATE_METHODS
    runs = ((primary, level), (primary, level - 1), (second, level + SECOND_LEVEL[second]))
    info = {"methods": PLATE_METHODS, "singular": "subtract", "level": level, "grading": grading,
            "triangles": {}, "seconds": {}}
    results = {}
    for name, k in runs:
        scheme = _timed(info, f"{name} level {k} set-up", coords.make, name, cage,
                        max_triangle_area=level_area(cage, k), grading=grading, singular="subtract")
        info["triangles"][f"{name} level {k}"] = len(scheme.mesh.triangles)
        results[name, k] = _timed(info, f"{name} level {k} evaluation", scheme, points)
        del scheme
    fine, coarse, other = (results[run] for run in runs)
    factor = 1.0 / (2.0 ** RATES[primary] - 1.0)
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
                max_triangle_area=level_area(cage, level), grading=grading)
    info["triangles"][f"harmonic_fem level {level}"] = len(p1.mesh.triangles)
    p1_alpha = p1(points).alpha
    alpha_error = np.abs(values[level] - values[level - 1]) / (2.0 ** RATES["p2"] - 1.0)
    return Reference(
        alpha=values[level], beta=None, alpha_error=alpha_error, beta_error=None,
        alpha_agreement=np.abs(values[level] - p1_alpha), beta_agreement=None,
        error=float(alpha_error.max(initial=0.0)), info=info,
    )


def _p2_harmonic(cage, points, max_triangle_area, grading, triangles, key):
    """(N, m) P2 harmonic coordinates at points (inside or on the cage) on a graded mesh."""
    center, scale = cage.center, cage.diameter
    unit = coords.Cage((cage.vertices - center) / scale)
    context = f"harmonic_reference (max_triangle_area={max_triangle_area:.6g}, grading={grading:g})"
    mesh = triangulate(unit, max_triangle_area, context, grading)
    triangles[key] = len(mesh.triangles)
    solver = P2Harmonic(mesh, context)
    local = (points - center) / scale
    code, index, t = unit.classify(local)
    tri = mesh.locate(local, code, index, t)
    out = solver.evaluate(solver.alpha, local, tri)
    boundary = np.flatnonzero(code != INSIDE)
    out[boundary] = hat_values(cage.m, code[boundary], index[boundary], t[boundary])
    return out
