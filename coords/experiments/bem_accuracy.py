"""Accuracy of the BEM coordinates (and ``harmonic_fem``) against ``coords.compare.reference``.

    python -m experiments.bem_accuracy [--kind biharmonic|harmonic] [--level K] [--cages ...]
                                   [--option KEY=VALUE ...]

For every cage (built-in names or ``rand<seed>_<m>``, as in :func:`coords.compare.accuracy.cage_named`,
whose points it uses: random ones at >= 2% of the diameter plus the vertex bisector points at
2% and 8%), every column of α (and β/diameter) is compared with the reference at points >= 8%
and >= 2% inside; for ``biharmonic_bem`` also the boundary limits |e|·|∂α/∂n| and
|∂β_j/∂n - δ_ij| at t in [0.3, 0.7] of every edge.  Both BEM formulations are run (the
harmonic ones share their solve); ``--option`` passes options to the consistent one.  The
accuracy targets set for the consistent BEM are flagged with ``*`` when missed:
α 2e-3 / 5e-3, β 1e-3 / 2e-3 (8% / 2%), Neumann 0.02.
"""

from __future__ import annotations

import argparse
import ast
import time

import numpy as np

import coords
from coords.compare.accuracy import band_points, cage_named, edge_residuals
from coords.compare.reference import FAST_LEVEL, clamped_plate_reference, harmonic_reference

DEFAULT_CAGES = ("square", "l_shape", "star", "comb", "pants", "rand0_8", "rand1_16", "rand2_24",
                 "rand3_12", "rand4_20", "rand5_30", "rand6_10", "rand7_40")
TARGETS = {"alpha8": 2e-3, "alpha2": 5e-3, "beta8": 1e-3, "beta2": 2e-3,
           "dalpha_dn": 0.02, "dbeta_dn": 0.02}


def errors(result, reference, cage, rel) -> dict:
    """Max errors at >= 8% and >= 2% of the diameter from the boundary."""
    out = {}
    for band, key in ((0.08, "8"), (0.02, "2")):
        rows = rel >= band * (1 - 1e-6)
        out["alpha" + key] = float(np.abs(result.alpha - reference.alpha)[rows].max())
        if reference.beta is not None:
            out["beta" + key] = float(np.abs(result.beta - reference.beta)[rows].max() / cage.diameter)
    return out


def row(label, values) -> str:
    cells = []
    for key, value in values.items():
        flag = "*" if key in TARGETS and value > TARGETS[key] else " "
        cells.append(f"{key} {value:.1e}{flag}")
    return f"  {label:22s} " + "  ".join(cells)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=("biharmonic", "harmonic"), default="biharmonic")
    parser.add_argument("--level", type=int, default=FAST_LEVEL, help="reference level (default: fast)")
    parser.add_argument("--cages", nargs="*", default=list(DEFAULT_CAGES))
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                        help="option of the consistent BEM, e.g. max_subedge_length=0.015")
    args = parser.parse_args(argv)
    options = {}
    for text in args.option:
        key, _, value = text.partition("=")
        options[key] = ast.literal_eval(value)
    for name in args.cages:
        cage = cage_named(name)
        pts, rel = band_points(cage)
        start = time.perf_counter()
        if args.kind == "biharmonic":
            reference = clamped_plate_reference(cage, pts, level=args.level)
        else:
            reference = harmonic_reference(cage, pts, level=args.level)
        print(f"{name}: m={cage.m}, smallest angle {np.degrees(cage.interior_angles.min()):.1f}°, "
              f"reference estimate {reference.error:.1e} ({time.perf_counter() - start:.0f} s)", flush=True)
        if args.kind == "biharmonic":
            variants = [("biharmonic_bem", options), ("biharmonic_bem paper", {"formulation": "paper"})]
        else:
            variants = [("harmonic_bem", options), ("harmonic_fem", {})]
        for label, kwargs in variants:
            start = time.perf_counter()
            scheme = coords.make(label.split()[0], cage, **kwargs)
            values = errors(scheme(pts), reference, cage, rel)
            if args.kind == "biharmonic":
                residuals = edge_residuals(scheme)
                values.update({key: residuals[key] for key in ("dalpha_dn", "dbeta_dn")})
            print(row(label, values) + f"  ({time.perf_counter() - start:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
