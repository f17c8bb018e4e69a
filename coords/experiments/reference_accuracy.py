"""Measure the accuracy and cost of ``coords.compare.reference`` on the L, the pants and random polygons.

    python -m experiments.reference_accuracy [--level K] [--kind plate|harmonic|both] [--cages ...]

For every cage: points at >= 2% and >= 8% of the diameter from the boundary (400 random ones
plus, at each vertex, the point on its bisector at exactly that distance: the hardest ones),
the reference's self-convergence estimate (max over points and columns, α and β/diameter), its
agreement with the second method, the triangle counts and the seconds taken.  Random polygons
are named ``rand<seed>_<m>`` (:func:`coords.compare.accuracy.cage_named`: random simple
polygons rejected until well shaped, edges and clearances >= 1% of the diameter, angles >= 5°),
as in ``tests/test_reference.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from coords.compare.accuracy import band_points, cage_named
from coords.compare.reference import ACCURATE_LEVEL, clamped_plate_reference, harmonic_reference

DEFAULT_CAGES = ("l_shape", "pants", "rand0_6", "rand4_10", "rand2_20", "rand0_40")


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
        pts, rel = band_points(cage)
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
