"""Convergence of the consistent BEM against the lightning coordinates, cage by cage.

    python -m experiments.bem_lightning [--kind biharmonic|harmonic] [--cages square,l_shape,...]
                                        [--setting "KEY=VALUE,KEY=VALUE" ...] [--tols 1e-8,1e-10]
                                        [--cache DIR]

For every cage (built-in names, ``rand<seed>_<m>`` as in :func:`coords.compare.accuracy.cage_named`,
or ``flower<m>`` for ``coords.shapes.flower(m)``)
the comparison points are :func:`coords.compare.accuracy.band_points` (400 random points at
>= 2% of the diameter inside plus the vertex bisector points at 2% and 8%).  The reference is
``biharmonic_lightning`` / ``harmonic_lightning`` at the first of ``--tols``; the others are
fitted too and their largest difference from it printed, so that the reference's own
convergence is visible beside its reported boundary residual.  Then every ``--setting`` (options
of the consistent BEM, comma-separated ``KEY=VALUE``; ``max_subedge_length`` may be given as
``Nx``, N times the cage's default) is built and compared column by column: unknowns (sub-edges
and corner-mode columns), set-up time, the largest |α - α_lightning| and |β - β_lightning| /
diameter at >= 8% and >= 2% inside, partition of unity and identity of the rows as solved
(Eqs. 5-6, max over the points; the scheme's output is projected onto them,
:mod:`coords.affine`), and where the worst α point sits (its nearest vertex, that vertex's interior angle, the
point's distance to it relative to the diameter, and the column).

The lightning fits are cached in ``--cache`` (default ``paper_figs/quick/lightning_cache``, git
ignored) by cage, kind, tolerance and the points, since the larger ones take minutes.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import os
import sys
import time
import warnings

import numpy as np

import coords
from coords.bem.scheme import default_subedge_length
from coords.compare.accuracy import band_points, cage_named

DEFAULT_CAGES = "square,l_shape,star,pants,rectangle,comb"
DEFAULT_CACHE = os.path.join("paper_figs", "quick", "lightning_cache")


def parse_setting(text: str, cage: coords.Cage) -> dict:
    """``"corner_modes=rich,max_subedge_length=0.5x"`` -> BEM options for ``cage``."""
    options = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, _, value = item.partition("=")
        if key == "max_subedge_length" and value.endswith("x"):
            options[key] = float(value[:-1]) * default_subedge_length(cage)
        else:
            try:
                options[key] = ast.literal_eval(value)
            except (ValueError, SyntaxError):
                options[key] = value
    return options


def lightning_reference(name, cage, pts, biharmonic, tol, cache):
    """Lightning values at ``pts`` (fitted, or read from the cache): dict of alpha, beta,
    residual, columns, seconds."""
    kind = "biharmonic" if biharmonic else "harmonic"
    digest = hashlib.sha1(np.ascontiguousarray(pts).tobytes()
                          + np.ascontiguousarray(cage.vertices).tobytes()).hexdigest()[:12]
    path = os.path.join(cache, f"{name}_{kind}_{tol:.0e}_{digest}.npz") if cache else None
    if path and os.path.exists(path):
        data = np.load(path)
        return {key: data[key] for key in data.files}
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", coords.ConvergenceWarning)
        scheme = coords.make(f"{kind}_lightning", cage, tol=tol, not_converged="warn")
    seconds = time.perf_counter() - start
    res = scheme(pts)
    out = {"alpha": res.alpha, "beta": res.beta if biharmonic else np.zeros((len(pts), 0)),
           "value": scheme.residual["value"],
           "normal": scheme.residual["normal"] if biharmonic else np.nan,
           "columns": scheme.n_columns, "seconds": seconds}
    if path:
        os.makedirs(cache, exist_ok=True)
        np.savez(path, **out)
    return {key: np.asarray(value) for key, value in out.items()}


def band_errors(alpha, beta, ref, rel, diameter) -> dict:
    """Largest differences at >= 8% and >= 2% inside (β relative to the diameter)."""
    out = {}
    for band, key in ((0.08, "8"), (0.02, "2")):
        rows = rel >= band * (1 - 1e-6)
        out["alpha" + key] = float(np.abs(alpha - ref["alpha"])[rows].max())
        if beta is not None and ref["beta"].size:
            out["beta" + key] = float(np.abs(beta - ref["beta"])[rows].max() / diameter)
    return out


def worst_place(cage, pts, err) -> str:
    """Where the largest error sits: nearest vertex, its angle, distance / diameter, column."""
    row, col = np.unravel_index(np.argmax(err), err.shape)
    dist = np.hypot(*(cage.vertices - pts[row]).T)
    j = int(np.argmin(dist))
    angle = np.degrees(cage.interior_angles[j])
    return f"v{j} ({angle:.0f}°) at {dist[j] / cage.diameter:.3f}, col {col}"


def bem_row(cage, pts, rel, ref, biharmonic, options) -> dict:
    kind = "biharmonic_bem" if biharmonic else "harmonic_bem"
    start = time.perf_counter()
    scheme = coords.make(kind, cage, **options)
    seconds = time.perf_counter() - start
    res = scheme(pts)
    system = scheme.system
    out = {"subedges": int(system.refined.m), "modes": int(system.corners.n_modes),
           "seconds": seconds}
    out.update(band_errors(res.alpha, res.beta if biharmonic else None, ref, rel, cage.diameter))
    out["worst"] = worst_place(cage, pts, np.abs(res.alpha - ref["alpha"]))
    # the exact promises (Eqs. 5-6) of the rows as solved, which a small filter cut-off
    # loosens (the scheme's output is projected back onto them: coords.affine)
    scheme.project_rows = False
    res = scheme(pts)
    out["unity"] = float(np.abs(res.alpha.sum(axis=1) - 1.0).max())
    image = res.alpha @ cage.vertices + (res.beta @ cage.normals if biharmonic else 0.0)
    out["identity"] = float(np.abs(image - pts).max() / cage.diameter)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bem_lightning",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=("biharmonic", "harmonic"), default="biharmonic")
    parser.add_argument("--cages", default=DEFAULT_CAGES, help="comma-separated (default: %(default)s)")
    parser.add_argument("--setting", action="append", default=None, metavar="KEY=VALUE,...",
                        help="BEM options (repeatable); default: the defaults, and corner_modes=rich")
    parser.add_argument("--tols", default="1e-8,1e-10",
                        help="lightning tolerances: the first is the reference (default: %(default)s)")
    parser.add_argument("--cache", default=DEFAULT_CACHE, help="lightning cache directory ('' for none)")
    args = parser.parse_args(argv)
    settings = args.setting or ["", "corner_modes=rich"]
    tols = [float(t) for t in args.tols.split(",") if t]
    biharmonic = args.kind == "biharmonic"
    for name in filter(None, args.cages.split(",")):
        cage = cage_named(name)
        pts, rel = band_points(cage)
        refs = [lightning_reference(name, cage, pts, biharmonic, tol, args.cache) for tol in tols]
        ref = refs[0]
        print(f"{name}: m={cage.m}, smallest angle {np.degrees(cage.interior_angles.min()):.1f}°, "
              f"{len(pts)} points", flush=True)
        for tol, r in zip(tols, refs):
            line = (f"  lightning tol {tol:.0e}: residual {float(r['value']):.1e}"
                    + ("" if not biharmonic else f" / {float(r['normal']):.1e}")
                    + f", {int(r['columns'])} columns, {float(r['seconds']):.1f} s")
            if r is not ref:
                diff = band_errors(r["alpha"], r["beta"] if biharmonic else None, ref, rel, cage.diameter)
                line += ", vs reference " + "  ".join(f"{k} {v:.1e}" for k, v in diff.items())
            print(line, flush=True)
        print("  | setting | sub-edges | mode columns | set-up [s] | α 8% | α 2% | β/diam 8% | β/diam 2% "
              "| Σα - 1, identity/diam | worst α |")
        print("  |---|---|---|---|---|---|---|---|---|---|")
        for text in settings:
            try:
                r = bem_row(cage, pts, rel, ref, biharmonic, parse_setting(text, cage))
            except ValueError as exc:
                print(f"  | {text or 'defaults'} | {exc} |", flush=True)
                continue
            beta = (f"{r['beta8']:.1e} | {r['beta2']:.1e}" if "beta8" in r else "– | –")
            print(f"  | {text or 'defaults'} | {r['subedges']} | {r['modes']} | {r['seconds']:.1f} | "
                  f"{r['alpha8']:.1e} | {r['alpha2']:.1e} | {beta} | {r['unity']:.0e}, {r['identity']:.0e} | "
                  f"{r['worst']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
