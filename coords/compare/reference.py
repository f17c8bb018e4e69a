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

Why the Morley element is the primary: with σ subtracted it is 1.2-4x more accurate per level
than the mixed method (max difference between levels 1 and 2 at >= 2%: L 1.1e-4 against
4.8e-4, pants 2.3e-4 against 6.4e-4, random 6-gon 5.8e-4 against 1.9e-3; ``python -m
compare.singular_convergence``), at 3-4x its cost per level.  With the mixed method as the
primary (the previous design, now with σ subtracted) level 2 gave 1.6e-4, 2.1e-4, 6.4e-4,
3.0e-4, 4.9e-4, 4.8e-4 on the cages below in 2.8-58 s: cheaper, but 1.1-4.5x less accurate
than the Morley level 2 at >= 2%, 2-5x at >= 8%.

Measured with ``python -m compare.reference_accuracy --level K --kind plate`` (max estimate /
max agreement with the second method over all columns, α and β/diameter, at points >= 2% of
the diameter from the boundary, including the points on every vertex bisector at exactly 2%;
seconds for the three solves and evaluations on this 2-core machine, shared with another
heavy process; the harmonic column is unchanged from the previous measurement):

==========================  ================  ================  ================  ================
cage (max angle)            plate, level 0    plate, level 1    plate, level 2    harmonic, level 2
==========================  ================  ================  ================  ================
L (270°)                    7.2e-4 / 1.3e-3,  1.6e-4 / 4.5e-4,  3.6e-5 / 9.8e-5,  1.0e-6, 5.5 s
                            0.5 s             1.3 s             9.1 s
pants (265°)                1.9e-3 / 1.8e-3,  3.7e-4 / 4.9e-4,  7.7e-5 / 1.3e-4,  3.2e-6, 5.2 s
                            0.7 s             2.2 s             7.5 s
random 6-gon (318°)         4.0e-3 / 4.2e-3,  9.2e-4 / 1.8e-3,  1.9e-4 / 2.8e-4,  6.0e-7, 28 s
                            1.4 s             5.8 s             33 s
random 10-gon (337°)        3.9e-3 / 3.7e-3,  1.0e-3 / 7.3e-4,  2.5e-4 / 1.3e-4,  7.3e-7, 35 s
                            2.7 s             9.0 s             49 s
random 20-gon (336°)        5.7e-3 / 5.1e-3,  1.1e-3 / 1.3e-3,  2.9e-4 / 2.7e-4,  3.4e-6, 40 s
                            2.7 s             11 s              56 s
random 40-gon (348°)        6.1e-3 / 6.2e-3,  1.3e-3 / 1.0e-3,  3.1e-4 / 3.7e-4,  4.7e-6, 88 s
                            6.0 s             27 s              148 s
==========================  ================  ================  ================  ================

At >= 8% of the diameter the plate estimates are 8.5e-4 to 1.9e-3 (level 0), 1.4e-4 to 3.3e-4
(level 1) and 3.4e-5 to 8.1e-5 (level 2).  Level 2 peaks at 5.4 GB on the 40-gon (731 566
triangles); level 3 is out of reach for the Morley element on this machine.  The previous
design (mixed primary, nothing subtracted) had 1.7e-3 to 1.7e-2 at level 0 and 1.5e-4 to
6.3e-4 at level 2 (2.7-56 s).  The largest plate errors sit in the α column of a reflex vertex,
0.04-0.1 diameters from it, just beyond its graded zone (half its shorter edge), where its wedge
modes r^(1+λ) (λ ≈ 0.5) are still steep and σ does not remove them; a wider graded zone at
reflex vertices only (mesh size h·(r/(0.5 diameter))^0.5) gave 1.9x at >= 2% and 4.7x at >= 8%
for 1.35x the triangles on the random 6-gon (a prototype, not kept).  The fast level reaches
2e-4 at >= 8% but not at >= 2% of the diameter, and takes 1-27 s; 2e-4 at >= 2% needs level 2.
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
#: 2.0 (``python -m compare.singular_convergence``).  Mixed method (unsubtracted), measured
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
