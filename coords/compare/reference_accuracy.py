"""Measure the accuracy and cost of ``coords.compare.reference`` on the L, the pants and random polygons.

    python -m compare.reference_accuracy [--level K] [--kind plate|harmonic|both] [--cages ...]

For every cage: points at >= 2% and >= 8% of the diameter from the boundary (400 random ones
plus, at each vertex, the point on its bisector at exactly that distance: the hardest ones),
the reference's self-convergence estimate (max over points and columns, α and β/diameter), its
agreement with the second method, the triangle counts and the seconds taken.  Random polygons
are ``coords.shapes.random.random_simple_polygon`` with the seed and vertex count in the name
(``rand<seed>_<m>``), rejected until well shaped (edges and clearances >= 1% of the diameter,
angles >= 5°), as in ``tests/test_reference.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import coords
from coords import shapes

from .reference import ACCURATE_LEVEL, clamped_plate_reference, harmonic_reference

DEFAULT_CAGES = ("l_shape", "pants", "rand0_6", "rand4_10", "rand2_20", "rand0_40")


def random_polygon(seed: int, m: int) -> np.ndarray:
    """(m, 2) vertices: the first well-shaped random simple polygon drawn with ``seed``."""
    from coords.shapes.random import first_well_shaped

    return first_well_shaped(seed, m, 0.01, 5.0)


def cage_named(name: str) -> coords.Cage:
    """A built-in cage or ``rand<seed>_<m>``."""
    if name.startswith("rand"):
        seed, m = map(int, name[4:].split("_"))
        return coords.Cage(random_polygon(seed, m))
    return coords.Cage(shapes.builtin.vertices(name))


def bisector_points(cage: coords.Cage, distance: float) -> np.ndarray:
    """(k, 2) points on the inner bisector of each vertex at boundary distance ``distance``
    (vertices whose bisector never reaches that distance are skipped)."""
    out = []
    for j in range(cage.m):
        direction = cage.tangents[j] - cage.tangents[j - 1]
        if np.linalg.norm(direction) < 1e-12:
            direction = cage.normals[j]
        direction = direction / np.linalg.norm(direction)
        if not cage.contains((cage.vertices[j] + 1e-9 * cage.diameter * direction)[None])[0]:
            direction = -direction
        lo, hi = 0.0, cage.diameter
        for _ in range(60):  # largest step along the bisector still closer than `distance`
            mid = 0.5 * (lo + hi)
            p = (cage.vertices[j] + mid * direction)[None]
            if cage.contains(p)[0] and cage.boundary_distance(p)[0] < distance:
                lo = mid
            else:
                hi = mid
        p = (cage.vertices[j] + lo * direction)[None]
        if cage.contains(p, boundary=False)[0] and abs(cage.boundary_distance(p)[0] - distance) < 1e-3 * distance:
            out.append(p[0])
    return np.array(out).reshape(-1, 2)


def test_points(cage: coords.Cage, seed: int = 5):
    """(N, 2) points and their boundary distance relative to the diameter."""
    pts = cage.sample_interior(4000, seed=seed, oversample=3)
    rel = cage.boundary_distance(pts) / cage.diameter
    pts = np.vstack([pts[rel >= 0.02][:400], bisector_points(cage, 0.02 * cage.diameter),
                     bisector_points(cage, 0.08 * cage.diameter)])
    return pts, cage.boundary_distance(pts) / cage.diameter


def summarise(ref, cage, rel) -> dict:
    """Max error estimate and agreement at >= 2% and >= 8% of the diameter."""
    out = {}
    for band in (0.02, 0.08):
        rows = rel >= band * (1 - 1e-6)
        err = ref.alpha_error[rows].max()
        agree = ref.alpha_agreement[rows].max()
        if ref.beta is not None:
            err = max(err, ref.beta_error[rows].max() / cage.diameter)
            agree = max(agree, ref.beta_agreement[rows].max() / cage.diameter)
        out[f"{band:.0%}"] = (float(err), float(agree))
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=int, default=ACCURATE_LEVEL)
    parser.add_argument("--kind", choices=("plate", "harmonic", "both"), default="both")
    parser.add_argument("--cages", nargs="*", default=list(DEFAULT_CAGES))
    args = parser.parse_args(argv)
    kinds = ("plate", "harmonic") if args.kind == "both" else (args.kind,)
    for name in args.cages:
        cage = cage_named(name)
        pts, rel = test_points(cage)
        angles = np.degrees(cage.interior_angles)
        for kind in kinds:
            function = clamped_plate_reference if kind == "plate" else harmonic_reference
            start = time.perf_counter()
            ref = function(cage, pts, level=args.level)
            seconds = time.perf_counter() - start
            s = summarise(ref, cage, rel)
            print(f"{name:9s} m={cage.m:2d} max angle {angles.max():3.0f}° {kind:8s} level {args.level}: "
                  f"estimate / agreement at >=2%: {s['2%'][0]:.1e} / {s['2%'][1]:.1e}, "
                  f">=8%: {s['8%'][0]:.1e} / {s['8%'][1]:.1e}; {seconds:.1f} s; "
                  f"triangles {max(ref.info['triangles'].values())}", flush=True)


if __name__ == "__main__":
    main()
