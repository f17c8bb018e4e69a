"""Validation: BEM against FEM against exact solutions, with accuracy per unit time.

Exact biharmonic functions (math note Sec. 9) and exact harmonic ones on several cages; the
boundary data of every level are taken from the exact function: values at the vertices and
inward normal derivatives averaged over each edge (Gauss), on the cage refined to edge length
h (``Cage.refine``: boundary nodes carrying exact data; equivalent to virtual vertices whose
data are sampled instead of interpolated).  ``biharmonic_bem`` (virtual_vertices=0) and
``biharmonic_fem`` (ungraded mesh, ``max_area = h²/2``, so the mesh size follows the boundary
resolution) are compared with the exact function and with each other; likewise
``harmonic_bem`` and ``harmonic_fem`` for harmonic functions.

Reported per method and level: max and RMS error over interior samples, separately in the
band within 5% of the diameter of the boundary; degrees of freedom (BEM: 2 unknowns l, k per
boundary node, 1 for harmonic; FEM: mesh vertices); wall time (precompute + evaluation);
fitted rates in h; the BEM–FEM difference; and the time each method needs to reach an error
of 1e-3 (log-log interpolation), with the FEM/BEM ratio (a measurement of this machine, not
a claim: it moves with the load).

Findings: ``biharmonic_fem`` falls a little short of h² (1.73-1.94): its own error on a mesh tied
to the boundary resolution and the pre-asymptotic coarsest level (with max_area = h²/8 the rate
for x⁴ - y⁴ on the square, levels 3-31, is 1.97 instead of 1.86).  ``biharmonic_bem`` converges
at about h² except for x e^x cos y on the square, where
the fitted rate is 1.6 (about 1.4 between the finest levels) with the largest error in the
middle of the square, not near its boundary; the cause is not identified.  The BEM-FEM
difference is not always below the larger of the two errors: it is bounded by their sum, and
where the errors have opposite signs it exceeds the larger one.
"""

from __future__ import annotations

import time

import numpy as np

import coords
from coords import shapes
from compare.plotting import plt
from ._common import claim, write_result

NAME = "fem_vs_bem"
TARGET_ERROR = 1e-3


def _r2log(p, c):
    d = p - c
    r2 = (d**2).sum(axis=1)
    return 0.5 * r2 * np.log(r2), d * (np.log(r2) + 1.0)[:, None]


BIHARMONIC = {
    "x^4-y^4": (lambda p: p[:, 0]**4 - p[:, 1]**4,
                lambda p: np.column_stack([4 * p[:, 0]**3, -4 * p[:, 1]**3])),
    "x*exp(x)cos(y)": (lambda p: p[:, 0] * np.exp(p[:, 0]) * np.cos(p[:, 1]),
                       lambda p: np.column_stack([(1 + p[:, 0]) * np.exp(p[:, 0]) * np.cos(p[:, 1]),
                                                  -p[:, 0] * np.exp(p[:, 0]) * np.sin(p[:, 1])])),
    "r_c^2 log r_c": (lambda p: _r2log(p, np.array([-0.6, -0.7]))[0],
                      lambda p: _r2log(p, np.array([-0.6, -0.7]))[1]),
}
HARMONIC = {
    "exp(x)cos(y)": (lambda p: np.exp(p[:, 0]) * np.cos(p[:, 1]),
                     lambda p: np.column_stack([np.exp(p[:, 0]) * np.cos(p[:, 1]), -np.exp(p[:, 0]) * np.sin(p[:, 1])])),
    "Re z^5": (lambda p: np.real((p[:, 0] + 1j * p[:, 1])**5),
               lambda p: np.column_stack([np.real(5 * (p[:, 0] + 1j * p[:, 1])**4),
                                          -np.imag(5 * (p[:, 0] + 1j * p[:, 1])**4)])),
}
CAGES = {"square": shapes.square(), "l_shape": 0.5 * shapes.l_shape(), "star": 0.6 * shapes.star()}


def samples(cage, n, seed=0):
    """Interior samples and the mask of those within 5% of the diameter of the boundary."""
    pts = cage.sample_interior(n, seed)
    return pts, cage.boundary_distance(pts) < 0.05 * cage.diameter


def solve(method, cage, h, f, d, pts):
    start = time.perf_counter()
    if method.endswith("_bem"):
        scheme = coords.make(method, cage, virtual_vertices=0)
        dof = (2 if method.startswith("bi") else 1) * cage.m
    else:
        # ungraded (grading=0) and, for biharmonic_fem, without the subtracted vertex
        # singularities (singular="none"), as when the committed results were made: the mesh
        # size follows the boundary resolution h alone
        options = {"singular": "none"} if method == "biharmonic_fem" else {}
        scheme = coords.make(method, cage, max_area=h * h / 2, grading=0.0, **options)
        dof = int(scheme.mesh.n)
    res = scheme(pts)
    value = res.interpolate(f, d) if res.beta is not None else res.interpolate(f)
    return value, time.perf_counter() - start, dof


def fitted_rate(h, e):
    h, e = np.asarray(h), np.asarray(e)
    ok = e > 0
    return float(np.polyfit(np.log(h[ok]), np.log(e[ok]), 1)[0]) if ok.sum() >= 2 else None


def time_at_error(times, errors, target=TARGET_ERROR):
    """Wall time at which the error reaches ``target``, log-log interpolated (None if not reached
    or extrapolated beyond one level)."""
    t, e = np.log(np.asarray(times)), np.log(np.asarray(errors))
    order = np.argsort(e)
    e, t = e[order], t[order]
    if not (e[0] <= np.log(target) <= e[-1]):
        return None
    return float(np.exp(np.interp(np.log(target), e, t)))


def run(out_dir, quick: bool = False, cage=None) -> dict:
    """``cage``: (label, Cage) to use instead of the three built-in cages."""
    cages = CAGES if cage is None else {cage[0]: cage[1].vertices}
    # quick mode only takes fewer samples: the levels (and so the claims' inputs) are the same
    refinements = (1, 3, 7, 15, 31)
    n_samples = 300 if quick else 2000
    problems = [("biharmonic", BIHARMONIC, ("biharmonic_bem", "biharmonic_fem")),
                ("harmonic", HARMONIC, ("harmonic_bem", "harmonic_fem"))]
    missing = [m for _, _, methods in problems for m in methods if m not in coords.available()]
    if missing:
        raise ValueError(f"fem_vs_bem needs the schemes {', '.join(missing)}")
    table = {}
    for kind, functions, methods in problems:
        for fname, (fexact, grad) in functions.items():
            for cname, verts in cages.items():
                base = coords.Cage(verts)
                pts, band = samples(base, n_samples)
                exact = fexact(pts)
                rows = []
                for r in refinements:
                    cage = coords.Cage(base.refine(r).cage.vertices)
                    h = float(cage.edge_lengths.max())
                    f = fexact(cage.vertices)
                    d = cage.normal_derivative_data(grad, 8)
                    row = {"h": h, "edges": cage.m}
                    values = {}
                    for method in methods:
                        value, seconds, dof = solve(method, cage, h, f, d, pts)
                        err = np.abs(value - exact)
                        values[method] = value
                        row[method] = {"max": float(err.max()), "rms": float(np.sqrt((err**2).mean())),
                                       "band_max": float(err[band].max()), "interior_max": float(err[~band].max()),
                                       "seconds": seconds, "dof": dof}
                    row["bem_fem_difference_max"] = float(np.abs(values[methods[0]] - values[methods[1]]).max())
                    rows.append(row)
                summary = {}
                for method in methods:
                    summary[method] = {
                        "rate_max": fitted_rate([r["h"] for r in rows], [r[method]["max"] for r in rows]),
                        "rate_interior": fitted_rate([r["h"] for r in rows], [r[method]["interior_max"] for r in rows]),
                        "seconds_at_1e-3": time_at_error([r[method]["seconds"] for r in rows],
                                                         [r[method]["max"] for r in rows]),
                    }
                summary["difference_rate"] = fitted_rate([r["h"] for r in rows], [r["bem_fem_difference_max"] for r in rows])
                table.setdefault(kind, {}).setdefault(fname, {})[cname] = {"rows": rows, "summary": summary}

    # ---- figure: error vs degrees of freedom and vs time for each method (all functions, cages)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    styles = {"biharmonic_bem": "C0o-", "biharmonic_fem": "C1s-", "harmonic_bem": "C2^-", "harmonic_fem": "C3v-"}
    for kind, per_f in table.items():
        for fname, per_c in per_f.items():
            for cname, entry in per_c.items():
                rows = entry["rows"]
                for method in (m for m in styles if m in rows[0]):
                    lab = method if (fname, cname) == (list(per_f)[0], "square") else None
                    axes[0].loglog([r[method]["dof"] for r in rows], [r[method]["max"] for r in rows], styles[method],
                                   ms=3, lw=0.8, label=lab)
                    axes[1].loglog([r[method]["seconds"] for r in rows], [r[method]["max"] for r in rows],
                                   styles[method], ms=3, lw=0.8, label=lab)
    for ax, xlabel in zip(axes, ("degrees of freedom (BEM: boundary unknowns, FEM: mesh vertices)",
                                 "wall time [s] (precompute + evaluation)")):
        ax.axhline(TARGET_ERROR, color="k", lw=0.5, ls=":")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("max error")
        ax.legend(fontsize=7)
    fig.suptitle("BEM vs FEM against exact solutions")
    fig.tight_layout()

    # ---- claims
    def collect(kind, method, key):
        return [e["summary"][method][key] for per_c in table[kind].values() for e in per_c.values()
                if e["summary"][method][key] is not None]

    bem_rates = collect("biharmonic", "biharmonic_bem", "rate_max")
    fem_rates = collect("biharmonic", "biharmonic_fem", "rate_max")
    ratios = []
    for kind, bem, fem in (("biharmonic", "biharmonic_bem", "biharmonic_fem"), ("harmonic", "harmonic_bem", "harmonic_fem")):
        for per_c in table[kind].values():
            for e in per_c.values():
                tb, tf = e["summary"][bem]["seconds_at_1e-3"], e["summary"][fem]["seconds_at_1e-3"]
                if tb and tf:
                    ratios.append(tf / tb)
    diff_ok = []
    for kind, bem, fem in (("biharmonic", "biharmonic_bem", "biharmonic_fem"), ("harmonic", "harmonic_bem", "harmonic_fem")):
        for per_c in table[kind].values():
            for e in per_c.values():
                last = e["rows"][-1]
                diff_ok.append(last["bem_fem_difference_max"] <= max(last[bem]["max"], last[fem]["max"]))
    claims = [
        claim("biharmonic_bem: fitted max-error rate >= 1.8 (worst function and cage)", "rate_max",
              min(bem_rates), 1.8, min(bem_rates) >= 1.8),
        claim("biharmonic_fem: fitted max-error rate near its theoretical 2 (worst; >= 1.5)", "rate_max",
              min(fem_rates), 1.5, min(fem_rates) >= 1.5),
        claim("BEM-FEM difference at the finest level is below the larger of the two errors",
              "fraction_of_cases", float(np.mean(diff_ok)), 1.0, all(diff_ok)),
    ]
    # the FEM/BEM time ratio is reported, not claimed: wall times move with the machine's load
    result = {
        "parameters": {"refinements": refinements, "samples": n_samples, "cages": cages,
                       "biharmonic_functions": list(BIHARMONIC), "harmonic_functions": list(HARMONIC),
                       "bem": {"virtual_vertices": 0, "collocation": 1}, "fem_max_area": "h^2 / 2",
                       "band": "within 5% of the diameter of the boundary", "quick": quick},
        "fem_over_bem_time_at_1e-3": {"median": float(np.median(ratios)) if ratios else None, "all": ratios},
        "table": table, "claims": claims,
    }
    return write_result(out_dir, NAME, result, fig)
