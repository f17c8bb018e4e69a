"""Mesh-refinement ladders of the biharmonic FEM schemes with and without the vertex singularities.

::

    python -m experiments.singular_convergence [--schemes ...] [--cages ...] [--singular ...]
        [--grading ...] [--levels 0 1 2] [--min-angle DEG]
    python -m experiments.singular_convergence --promises [--schemes ...] [--singular ...]
    python -m experiments.singular_convergence --reflex-corner [--grading ...] [--level K]

For every scheme, cage, ``singular`` value and grading exponent: the schemes at the refinement
levels of ``coords.compare.reference`` (triangle areas at most area / (2000 · 4^k)), evaluated at the points of
``coords.compare.accuracy.band_points`` (>= 2% of the diameter from the boundary, with the
vertex-bisector points at exactly 2% and 8%); printed per level: triangles, seconds, and the
max difference to the previous level over all columns (α and β/diameter) at >= 2% and >= 8%,
with the rate log2(previous difference / difference) (the mesh size halves per level).

``--promises``: the worst partition-of-unity and identity residuals (the latter relative to the
diameter) of the schemes at their defaults over the 7 built-in cages and 30 random polygons
(15 simple, 15 star-shaped, ``coords.shapes.random``, seeds 0-14), at 400 interior points each.

``--reflex-corner``: the error of the schemes at their default ``max_triangle_area`` for each grading
exponent and ``singular`` value at the 97 points 0.1, 0.2 and 0.35 from the L's reflex corner of
:func:`reflex_corner_points`, against ``coords.compare.reference`` at ``--level``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import coords
from coords.singular import policy as singular_policy

from coords.compare.accuracy import band_points, cage_named, reflex_corner_points
from coords.compare.reference import level_area

DEFAULT_CAGES = ("square", "l_shape", "pants", "comb", "rand0_6", "rand4_10", "rand2_20")


def ladder(scheme: str, cage: coords.Cage, levels, **options):
    """Values (N, 2m: α, β/diameter) at the test points for each level, with triangle counts
    and seconds; returns (list of dicts, rel) with ``rel`` the points' boundary distances."""
    pts, rel = band_points(cage)
    out = []
    for k in levels:
        start = time.perf_counter()
        s = coords.make(scheme, cage, max_triangle_area=level_area(cage, k), **options)
        res = s(pts)
        out.append({"level": k, "triangles": len(s.mesh.triangles), "seconds": time.perf_counter() - start,
                    "values": np.hstack([res.alpha, res.beta / cage.diameter])})
    return out, rel


def promise_residuals(scheme: str, singular: str) -> tuple[float, float, str]:
    """Worst (partition of unity, identity / diameter) residual over the built-in cages and 30
    random polygons at the scheme's defaults, and the cage where the worst one occurred."""
    from coords import shapes
    from coords.shapes.random import random_simple_polygon, random_star_polygon, well_shaped

    cages = [(name, shapes.builtin.vertices(name)) for name in sorted(shapes.BUILTIN)]
    for kind, draw in (("simple", random_simple_polygon), ("star", random_star_polygon)):
        for seed in range(15):
            rng = np.random.default_rng(seed)
            while True:
                v = draw(rng, int(rng.integers(4, 12)))
                if well_shaped(v):
                    break
            cages.append((f"{kind}{seed}", v))
    worst, where = (0.0, 0.0), ""
    for name, v in cages:
        cage = coords.Cage(v)
        pts = cage.sample_interior(400, seed=1)
        res = coords.make(scheme, cage, singular=singular)(pts)
        pu = np.abs(res.alpha.sum(axis=1) - 1).max()
        identity = np.abs(res.alpha @ cage.vertices + res.beta @ cage.normals - pts).max() / cage.diameter
        if max(pu, identity) > max(worst):
            where = name
        worst = (max(worst[0], pu), max(worst[1], identity))
    return worst[0], worst[1], where


def reflex_corner_errors(schemes, singulars, gradings, level: int) -> None:
    """Print the errors of ``--reflex-corner`` (module docstring)."""
    from coords.compare.reference import clamped_plate_reference

    cage, pts = reflex_corner_points()
    ref = clamped_plate_reference(cage, pts, level=level)
    agreement = max(ref.alpha_agreement.max(), ref.beta_agreement.max() / cage.diameter)
    print(f"reference level {level}: estimate {ref.error:.2g}, agreement {agreement:.2g}")
    for scheme in schemes:
        for singular in singulars:
            for grading in gradings:
                s = coords.make(scheme, cage, grading=grading, singular=singular)
                res = s(pts)
                err = max(np.abs(res.alpha - ref.alpha).max(), np.abs(res.beta - ref.beta).max() / cage.diameter)
                print(f"{scheme:16s} singular={singular:8s} grading={grading:4.2f}: error {err:.2e} "
                      f"({len(s.mesh.triangles)} triangles)", flush=True)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--schemes", nargs="*", default=["biharmonic_plate", "biharmonic_fem"])
    parser.add_argument("--cages", nargs="*", default=list(DEFAULT_CAGES))
    parser.add_argument("--singular", nargs="*", default=["none", "subtract"])
    parser.add_argument("--grading", nargs="*", type=float, default=[0.75])
    parser.add_argument("--levels", nargs="*", type=int, default=[0, 1, 2])
    parser.add_argument("--min-angle", type=float, default=None,
                        help="override coords.singular.policy.FEM_SIGMA_MIN_ANGLE (degrees)")
    parser.add_argument("--promises", action="store_true",
                        help="worst partition-of-unity and identity residuals instead of ladders")
    parser.add_argument("--reflex-corner", action="store_true",
                        help="errors next to the L's reflex corner against coords.compare.reference")
    parser.add_argument("--level", type=int, default=2, help="reference level for --reflex-corner")
    args = parser.parse_args(argv)
    if args.min_angle is not None:
        singular_policy.FEM_SIGMA_MIN_ANGLE = args.min_angle
    if args.reflex_corner:
        reflex_corner_errors(args.schemes, args.singular, args.grading, args.level)
        return
    if args.promises:
        for scheme in args.schemes:
            for singular in args.singular:
                pu, identity, where = promise_residuals(scheme, singular)
                print(f"{scheme:16s} singular={singular:8s}: worst partition of unity {pu:.2g}, "
                      f"identity / diameter {identity:.2g} (worst on {where})", flush=True)
        return
    for name in args.cages:
        cage = cage_named(name)
        for scheme in args.schemes:
            for grading in args.grading:
                for singular in args.singular:
                    rows, rel = ladder(scheme, cage, args.levels, grading=grading, singular=singular)
                    far = rel >= 0.08 * (1 - 1e-6)
                    previous = None
                    for row in rows:
                        line = (f"{name:9s} {scheme:16s} singular={singular:8s} grading={grading:4.2f} "
                                f"level {row['level']}: {row['triangles']:7d} triangles {row['seconds']:6.1f} s")
                        if previous is not None:
                            d = np.abs(row["values"] - previous["values"])
                            diff = (d.max(), d[far].max())
                            line += f"  diff >=2% {diff[0]:.2e}  >=8% {diff[1]:.2e}"
                            if "diff" in previous:
                                rates = [np.log2(p / q) for p, q in zip(previous["diff"], diff)]
                                line += f"  rates {rates[0]:.2f} {rates[1]:.2f}"
                            row["diff"] = diff
                        print(line, flush=True)
                        previous = row


if __name__ == "__main__":
    main()
