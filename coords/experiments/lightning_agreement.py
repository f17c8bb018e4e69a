"""The lightning schemes as a reference for the BEM and FEM schemes, and both methods' convergence.

``python -m experiments.lightning_agreement [--cages square,l_shape,...] [--plot FILE]`` prints, per
cage, the lightning fits' boundary residual, basis size and set-up time, and the largest
difference of every other scheme of the same equation from them, column by column, at points at
least 2% of the diameter inside (α, and β / diameter).  The lightning residual bounds the
lightning error (harmonic: maximum principle), so these differences measure the other schemes'
errors to about that residual.  ``--plot`` draws the convergence of both methods on the first
cage against a lightning fit run to tol = 1e-13 (so that every adaptive step shows): lightning
(the boundary residual of each adaptive step
against √columns: root-exponential convergence is a straight line) and the consistent BEM
(interior error against ``max_subedge_length``, 2 … 1/4 times its default).  The lightning fits
are accepted where they stop short of their ``tol`` (``not_converged="warn"``): their achieved
residual is printed beside them.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

import coords
from coords.compare.accuracy import cage_named

OTHERS = {"biharmonic_lightning": ("biharmonic_bem", "biharmonic_fem", "biharmonic_plate"),
          "harmonic_lightning": ("harmonic_bem", "harmonic_fem")}
#: The BEM ladder: multiples of the default ``max_subedge_length``.
LADDER = (2.0, 1.0, 0.5, 0.25)


def inner_points(cage: coords.Cage, n: int = 400) -> np.ndarray:
    pts = cage.sample_interior(4 * n, seed=0)
    return pts[cage.boundary_distance(pts) >= 0.02 * cage.diameter][:n]


def differences(res, ref, diameter) -> dict:
    out = {"alpha": float(np.abs(res.alpha - ref.alpha).max())}
    if res.beta is not None and ref.beta is not None:
        out["beta"] = float(np.abs(res.beta - ref.beta).max() / diameter)
    return out


def agreement(cage: coords.Cage) -> list[dict]:
    """One row per (lightning scheme, other scheme) on this cage."""
    pts = inner_points(cage)
    rows = []
    for light, others in OTHERS.items():
        start = time.perf_counter()
        scheme = coords.make(light, cage, not_converged="warn")  # its residual is reported
        seconds = time.perf_counter() - start
        ref = scheme(pts)
        for other in others:
            rows.append({"reference": light, "residual": scheme.residual, "columns": scheme.n_columns,
                         "setup_seconds": seconds, "scheme": other,
                         **differences(coords.make(other, cage)(pts), ref, cage.diameter)})
    return rows


def convergence(cage: coords.Cage):
    """(lightning steps: columns, residual), (BEM ladder: max_subedge_length, error vs lightning)."""
    from coords.bem.scheme import default_subedge_length

    # a tolerance below reach, so that the history shows every adaptive step
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", coords.ConvergenceWarning)
        scheme = coords.make("biharmonic_lightning", cage, tol=1e-13, not_converged="warn")
    pts = inner_points(cage)
    ref = scheme(pts)
    steps = [(h["columns"], max(h["value"], h["normal"])) for h in scheme.history]
    bem = []
    for factor in LADDER:
        length = factor * default_subedge_length(cage)
        b = coords.make("biharmonic_bem", cage, max_subedge_length=length)
        err = differences(b(pts), ref, cage.diameter)
        bem.append((length, max(err.values())))
    return steps, bem


def plot(cage_name, steps, bem, path):
    from coords.compare.plotting import plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    cols, res = zip(*steps)
    ax[0].semilogy(np.sqrt(cols), res, "o-", label="biharmonic_lightning: boundary residual")
    ax[0].set_xlabel("√(real basis columns)")
    ax[0].set_ylabel("max residual (values, c·∂u/∂n)")
    ax[0].legend()
    ax[0].set_title(f"lightning, {cage_name}: root-exponential")
    lengths, errors = zip(*bem)
    ax[1].loglog(lengths, errors, "s-", label="biharmonic_bem (consistent)")
    ax[1].set_xlabel("max_subedge_length (relative to the diameter)")
    ax[1].set_ylabel("max |α − lightning|, |β − lightning|/diam")
    ax[1].invert_xaxis()
    ax[1].legend()
    ax[1].set_title(f"BEM against lightning, {cage_name}: algebraic")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.lightning_agreement",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--cages", default="square,l_shape,star,pants",
                        help="comma-separated built-in cages or rand<seed>_<m> (random polygons; default: %(default)s)")
    parser.add_argument("--plot", default=None, help="write the convergence figure of the first cage here")
    args = parser.parse_args(argv)
    names = [c for c in args.cages.split(",") if c]
    try:
        cages = {n: cage_named(n) for n in names}
    except (ValueError, TypeError) as exc:
        parser.exit(2, f"{parser.prog}: error: --cages: {exc}\n")
    warnings.simplefilter("always")
    print("| cage | reference | residual (value / normal) | columns | set-up [s] | scheme | max Δα | max Δβ/diam |")
    print("|---|---|---|---|---|---|---|---|")
    for name, cage in cages.items():
        for r in agreement(cage):
            res = r["residual"]
            normal = "" if res["normal"] is None else f" / {res['normal']:.1e}"
            beta = f"{r['beta']:.1e}" if "beta" in r else "–"
            print(f"| {name} | {r['reference']} | {res['value']:.1e}{normal} | {r['columns']} | "
                  f"{r['setup_seconds']:.1f} | {r['scheme']} | {r['alpha']:.1e} | {beta} |", flush=True)
    if args.plot:
        first = names[0]
        steps, bem = convergence(cages[first])
        plot(first, steps, bem, args.plot)
        print(f"wrote {args.plot}: lightning (columns, residual) {steps}; "
              f"BEM (max_subedge_length, error) {bem}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
