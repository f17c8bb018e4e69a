"""Validation: BEM against FEM against exact solutions, with accuracy per unit time.

Exact biharmonic functions (``BIHARMONIC``: x⁴ - y⁴, x·h for a harmonic h, r_c² log r_c about
a centre c outside the cage) and exact harmonic ones on several cages; the
boundary data of every level are taken from the exact function: values at the vertices and
inward normal derivatives averaged over each edge (Gauss), on the cage refined to edge length
h (``Cage.refine``: boundary nodes carrying exact data; equivalent to virtual vertices whose
data are sampled instead of interpolated).  Methods at every level, all on that refined cage:

* ``biharmonic_bem`` / ``harmonic_bem``, consistent formulation (the default), refined by its
  ``max_subedge_length`` = h / cage diameter (times 1.001) and ``min_subedges_per_edge=1``, so that its
  sub-edges are the refined cage's edges (more only where ``gap_factor`` asks for them, near
  narrow parts);
* the same, paper's recipe (``formulation="paper"``, ``virtual_vertices_per_edge=0``): the refined cage's
  edges are its sub-edges;
* ``biharmonic_fem`` / ``harmonic_fem`` on ungraded meshes (``grading=0``, triangle areas at most
  h²/2, ``max_triangle_area`` = h²/2 / diameter², so
  the mesh size follows the boundary resolution; ``biharmonic_fem`` without the subtracted vertex
  singularities, ``singular="none"``);

compared with the exact function and with each other.

Reported per method and level: max and RMS error over interior samples, separately in the
band within 5% of the diameter of the boundary; degrees of freedom (BEM: 2 unknowns l, k per
sub-edge node, 1 for harmonic; FEM: mesh vertices); wall time (precompute and evaluation of the
coordinates at the samples, once per cage and level and shared by the functions, + the
function's interpolation); fitted rates in h; the BEM–FEM difference; and the time each
method needs to reach an error of 1e-3 (log-log interpolation), with the FEM/BEM ratio (a
measurement of this machine, not a claim: it moves with the load). The figure draws error
against degrees of freedom; the wall-time measurements and the error-against-time figure go to
``timings/fem_vs_bem.{json,png}`` (not committed: they change with every run).

Claims (thresholds as first fixed: BEM rate >= 1.8, FEM rate >= 1.5): per BEM formulation, the
worst fitted max-error rate over the biharmonic functions and cages; the FEM's; and, per BEM
formulation, whether the BEM-FEM difference at the finest level is below the larger of the two
errors (it is bounded by their sum, and exceeds the larger one where the errors have opposite
signs).  Quick mode takes fewer samples (the levels, and so the claims' inputs, are the same).
The findings are written into the JSON's ``explanation`` from the measured rates.

Findings of the committed full run: fitted max-error rates 1.87-2.08 (consistent) and 1.62-2.21
(paper's recipe: 1.62 for x e^x cos y on the square) for ``biharmonic_bem``, 1.73-1.94 for
``biharmonic_fem`` (its own error on a mesh tied to the boundary resolution and the
pre-asymptotic coarsest level); at the finest level the paper's recipe has the smaller max error
in 14 of the 15 cases (up to 3x; cause not identified), and the consistent BEM is the slower
method to reach 1e-3 (its precompute).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import coords
from coords import shapes
from coords.compare.plotting import plt
from ._common import FORMULATIONS, LABELS, claim, explain, labelled, write_result
from ._measure import fitted_rate, variant_label, variants

NAME = "fem_vs_bem"
TARGET_ERROR = 1e-3

#: Why the claims that fail here fail: claim text -> (category, why), attached to the
#: results by ``run`` (and by ``python -m experiments --explain NAME`` without a rerun).
#: Numbers from paper_figs/fem_vs_bem.json (``explanation``).
WHY = {
    "biharmonic_bem: fitted max-error rate >= 1.8 (worst function and cage) (paper's recipe)": ("method", (
        "A finding about the paper's Sec. 4.3 recipe: its worst fitted max-error rate is 1.62 "
        "(x exp(x) cos(y) on the square), against 1.87-2.09 for the consistent formulation on "
        "the same functions and cages and 1.73-1.94 for biharmonic_fem; the two-stage "
        "pseudo-inverse does not keep (Δu, ∂Δu/∂n) a consistent pair (hermite_properties).")),
    "BEM-FEM difference at the finest level is below the larger of the two errors (consistent)": ("metric", (
        "Two approximations of one solution differ by at most the sum of their errors (triangle "
        "inequality), not by the larger one: when the errors are alike and of opposite sign the "
        "difference exceeds either. Every one of the 8 cases above the larger error is within "
        "the sum (e.g. x^4-y^4 on the square: difference 0.0018, errors BEM 0.0013 + FEM 0.0017; "
        "Re z^5 on the L: 0.0031 <= 0.0016 + 0.0029), so the BEM and FEM agree to their errors.")),
    "BEM-FEM difference at the finest level is below the larger of the two errors (paper's recipe)": ("metric", (
        "As for the consistent formulation: the difference is bounded by the sum of the two "
        "errors, and each of the 3 cases above the larger one is within it (x exp(x) cos(y) on "
        "the square 0.0014 <= 0.0013 + 0.0013; exp(x) cos(y) on the square 0.00043 <= 0.00015 + "
        "0.00037; Re z^5 on the L 0.003 <= 0.001 + 0.0029).")),
}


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
#: Per problem, the BEM scheme (run in every formulation, ``_measure.variants``) and the FEM
#: scheme solving the same boundary value problem; ``methods`` checks each against the
#: registry (the biharmonic problem needs Hermite schemes, the harmonic one must not have β).
PAIRS = {"biharmonic": ("biharmonic_bem", "biharmonic_fem"), "harmonic": ("harmonic_bem", "harmonic_fem")}
#: Options of the FEM schemes beyond the ungraded mesh: biharmonic_fem without the subtracted
#: vertex singularities (``singular="none"``: the plain mixed method).
FEM_OPTIONS = {"biharmonic_fem": {"singular": "none"}}


def methods(kind: str) -> tuple:
    """The method keys of one problem: the BEM scheme's variants (``NAME/FORMULATION``), then
    the FEM scheme's name (last).  Raises ValueError if a scheme is not registered or its
    promise flags do not fit the problem."""
    bem_name, fem_name = PAIRS[kind]
    missing = [n for n in (bem_name, fem_name) if n not in coords.available()]
    if missing:
        raise ValueError(f"fem_vs_bem needs the schemes {', '.join(missing)}")
    for name in (bem_name, fem_name):
        if coords.scheme_class(name).hermite != (kind == "biharmonic"):
            raise ValueError(f"fem_vs_bem: scheme {name!r} does not fit the {kind} problem "
                             f"(hermite={coords.scheme_class(name).hermite})")
    bems = [key for key, _, formulation in variants([bem_name]) if formulation is not None]
    if not bems:
        raise ValueError(f"fem_vs_bem: scheme {bem_name!r} has no formulation option")
    return (*bems, fem_name)


def samples(cage, n, seed=0):
    """Interior samples and the mask of those within 5% of the diameter of the boundary."""
    pts = cage.sample_interior(n, seed)
    return pts, cage.boundary_distance(pts) < 0.05 * cage.diameter


def build(method, cage, h):
    """The scheme of one method (``NAME`` or ``NAME/FORMULATION``) on a level's cage, its
    precompute time and degrees of freedom."""
    start = time.perf_counter()
    name, _, formulation = method.partition("/")
    if formulation == "consistent":
        scheme = coords.make(name, cage, formulation="consistent", min_subedges_per_edge=1,
                             max_subedge_length=1.001 * h / cage.diameter)
    elif formulation == "paper":
        scheme = coords.make(name, cage, formulation="paper", virtual_vertices_per_edge=0)
    else:
        # ungraded (grading=0), plus FEM_OPTIONS: the mesh size follows the boundary
        # resolution h alone
        scheme = coords.make(name, cage, max_triangle_area=h * h / 2 / cage.diameter**2, grading=0.0,
                             **FEM_OPTIONS.get(name, {}))
    seconds = time.perf_counter() - start
    if formulation:
        # l and k per sub-edge node for the biharmonic system, l alone for the harmonic one
        dof = (2 if scheme.hermite else 1) * int(scheme.system.n)
    else:
        dof = int(scheme.mesh.n)
    return scheme, seconds, dof


def evaluate(scheme, pts):
    """The coordinates at ``pts`` and the evaluation time (the same for every function)."""
    start = time.perf_counter()
    res = scheme(pts)
    return res, time.perf_counter() - start


def solve(res, f, d):
    """Values interpolated from the coordinates ``res`` and the time that takes."""
    start = time.perf_counter()
    value = res.interpolate(f, d) if res.beta is not None else res.interpolate(f)
    return value, time.perf_counter() - start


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
    problems = [("biharmonic", BIHARMONIC, methods("biharmonic")),
                ("harmonic", HARMONIC, methods("harmonic"))]
    table = {}
    started = time.perf_counter()
    for kind, functions, kind_methods in problems:
        bems, fem = kind_methods[:-1], kind_methods[-1]
        for cname, verts in cages.items():
            base = coords.Cage(verts)
            pts, band = samples(base, n_samples)
            rows = {fname: [] for fname in functions}
            for r in refinements:
                level = coords.Cage(base.refine(r).cage.vertices)
                h = float(level.edge_lengths.max())
                built = {method: build(method, level, h) for method in kind_methods}
                # the coordinates at the samples do not depend on the function: evaluated once
                # per method and level, their time counted in every function's
                coordinates = {method: evaluate(built[method][0], pts) for method in kind_methods}
                for fname, (fexact, grad) in functions.items():
                    exact = fexact(pts)
                    f = fexact(level.vertices)
                    d = level.normal_derivative_data(grad, 8)
                    row = {"h": h, "edges": level.m}
                    values = {}
                    for method in kind_methods:
                        _, precompute, dof = built[method]
                        res, evaluation = coordinates[method]
                        value, seconds = solve(res, f, d)
                        seconds += evaluation
                        err = np.abs(value - exact)
                        values[method] = value
                        row[method] = {"max": float(err.max()), "rms": float(np.sqrt((err**2).mean())),
                                       "band_max": float(err[band].max()),
                                       "interior_max": float(err[~band].max()),
                                       "seconds": precompute + seconds, "precompute_seconds": precompute,
                                       "dof": dof}
                    for method in bems:
                        row[f"{method}_fem_difference_max"] = float(np.abs(values[method] - values[fem]).max())
                    rows[fname].append(row)
                print(f"{NAME}: {kind} on the {cname}, level {refinements.index(r) + 1}/{len(refinements)} "
                      f"({level.m} edges) done, {time.perf_counter() - started:.0f} s",
                      file=sys.stderr, flush=True)
            for fname, frows in rows.items():
                summary = {}
                for method in kind_methods:
                    summary[method] = {
                        "rate_max": fitted_rate([r["h"] for r in frows], [r[method]["max"] for r in frows]),
                        "rate_interior": fitted_rate([r["h"] for r in frows],
                                                     [r[method]["interior_max"] for r in frows]),
                        "seconds_at_1e-3": time_at_error([r[method]["seconds"] for r in frows],
                                                         [r[method]["max"] for r in frows]),
                    }
                for method in bems:
                    key = f"{method}_fem_difference_max"
                    summary[f"{method}_difference_rate"] = fitted_rate([r["h"] for r in frows],
                                                                       [r[key] for r in frows])
                table.setdefault(kind, {}).setdefault(fname, {})[cname] = {"rows": frows, "summary": summary}

    fig = _plot(table, "dof")
    # error against wall time: redrawn each run (timings move with the machine), so it goes
    # beside the committed files, to timings/fem_vs_bem.png
    timing_fig = _plot(table, "seconds")

    # ---- claims
    def collect(kind, method, key):
        return [e["summary"][method][key] for per_c in table[kind].values() for e in per_c.values()
                if e["summary"][method][key] is not None]

    bem_bih, fem_bih = PAIRS["biharmonic"]
    fem_rates = collect("biharmonic", fem_bih, "rate_max")
    claims, ratios, bem_rates, diff_ok = [], {}, {}, {}
    for formulation in FORMULATIONS:
        bem_rates[formulation] = collect("biharmonic", f"{bem_bih}/{formulation}", "rate_max")
        ratios[formulation], diff_ok[formulation] = [], []
        for kind, (bem_name, fem) in PAIRS.items():
            bem = f"{bem_name}/{formulation}"
            for per_c in table[kind].values():
                for e in per_c.values():
                    tb, tf = e["summary"][bem]["seconds_at_1e-3"], e["summary"][fem]["seconds_at_1e-3"]
                    if tb and tf:
                        ratios[formulation].append(tf / tb)
                    last = e["rows"][-1]
                    diff_ok[formulation].append(
                        last[f"{bem}_fem_difference_max"] <= max(last[bem]["max"], last[fem]["max"]))
    for formulation in FORMULATIONS:
        worst = min(bem_rates[formulation])
        claims.append(claim(labelled(f"{bem_bih}: fitted max-error rate >= 1.8 (worst function and "
                                     "cage)", formulation), "rate_max", worst, 1.8, worst >= 1.8))
    claims.append(claim(f"{fem_bih}: fitted max-error rate near its theoretical 2 (worst; >= 1.5)",
                        "rate_max", min(fem_rates), 1.5, min(fem_rates) >= 1.5,
                        note="ungraded mesh, singular='none'"))
    for formulation in FORMULATIONS:
        ok = diff_ok[formulation]
        claims.append(claim(labelled("BEM-FEM difference at the finest level is below the larger of the "
                                     "two errors", formulation), "fraction_of_cases", float(np.mean(ok)),
                            1.0, all(ok), note="biharmonic and harmonic problems"))
    # the FEM/BEM time ratio is reported, not claimed: wall times move with the machine's load
    result = {
        "parameters": {"refinements": refinements, "samples": n_samples, "cages": cages,
                       "biharmonic_functions": list(BIHARMONIC), "harmonic_functions": list(HARMONIC),
                       "bem": {"consistent": {"min_subedges_per_edge": 1,
                                              "max_subedge_length": "1.001 h / cage diameter",
                                              "collocation": 1},
                               "paper": {"virtual_vertices_per_edge": 0, "collocation": 1}},
                       "fem": {"max_triangle_area": "h^2 / 2 / cage diameter^2", "grading": 0.0,
                               **{f"{k} ({name})": v for name, o in FEM_OPTIONS.items() for k, v in o.items()}},
                       "band": "within 5% of the diameter of the boundary", "quick": quick},
        "fem_over_bem_time_at_1e-3": {f: {"median": float(np.median(r)) if r else None, "all": r}
                                      for f, r in ratios.items()},
        # the explanations are of the paper's set-up: a run on another cage has its own numbers
        "table": table, "claims": explain(claims, WHY) if cage is None else claims,
        "explanation": _explanation(table) if cage is None else None,
    }
    return write_result(out_dir, NAME, result, fig, timing_figure=timing_fig)


def _explanation(table) -> str:
    parts = []
    for kind in PAIRS:
        for method in methods(kind):
            rates = {f"{fname} on {cname}": e["summary"][method]["rate_max"]
                     for fname, per_c in table[kind].items() for cname, e in per_c.items()}
            finest = max(e["rows"][-1][method]["max"] for per_c in table[kind].values() for e in per_c.values())
            worst = min(rates, key=lambda k: rates[k] if rates[k] is not None else np.inf)
            parts.append(f"{method}: fitted max-error rates {min(v for v in rates.values() if v is not None):.2f}"
                         f"-{max(v for v in rates.values() if v is not None):.2f} (worst: {worst}), largest "
                         f"error at the finest level {finest:.2g}.")
    fails = []
    for formulation in FORMULATIONS:
        for kind, (bem_name, fem) in PAIRS.items():
            bem = f"{bem_name}/{formulation}"
            for fname, per_c in table[kind].items():
                for cname, e in per_c.items():
                    last = e["rows"][-1]
                    diff = last[f"{bem}_fem_difference_max"]
                    if diff > max(last[bem]["max"], last[fem]["max"]):
                        fails.append(f"{LABELS[formulation]}: {fname} on {cname} (difference {diff:.2g}, "
                                     f"errors BEM {last[bem]['max']:.2g}, FEM {last[fem]['max']:.2g})")
    parts.append("The BEM-FEM difference is bounded by the sum of the two errors, not by the larger one; "
                 "cases where it exceeds the larger one: " + ("; ".join(fails) if fails else "none") + ".")
    return " ".join(parts)


CAGE_MARKERS = ("o", "s", "^", "D", "v", "P")


#: What the figures put on the horizontal axis.
X_AXES = {"dof": "degrees of freedom (BEM: boundary unknowns, FEM: mesh vertices)",
          "seconds": "wall time [s] (precompute + evaluation)"}


def _plot(table, x_key: str):
    """Small multiples of the max error against ``x_key`` (a key of :data:`X_AXES`): one column
    per method, one row per problem (biharmonic, harmonic); within a panel one colour per test
    function and one marker per cage, axes shared along a row so that the methods compare
    across columns."""
    kinds = list(table)
    functions = [f for kind in kinds for f in table[kind]]
    colours = {f: plt.cm.tab10(i % 10) for i, f in enumerate(functions)}
    cages = list(dict.fromkeys(c for kind in kinds for per_c in table[kind].values() for c in per_c))
    markers = {c: CAGE_MARKERS[i % len(CAGE_MARKERS)] for i, c in enumerate(cages)}
    shown = {kind: [m for m in methods(kind)
                    if m in next(iter(next(iter(table[kind].values())).values()))["rows"][0]]
             for kind in kinds}
    ncols = max(len(m) for m in shown.values())
    fig, axes = plt.subplots(len(kinds), ncols, figsize=(4.3 * ncols + 2.4, 3.3 * len(kinds)),
                             squeeze=False, sharey="row", layout="constrained")
    for k, kind in enumerate(kinds):
        row_axes = axes[k]
        for ax in row_axes[1:]:
            ax.sharex(row_axes[0])
        for col, method in enumerate(shown[kind]):
            ax = row_axes[col]
            for fname, per_c in table[kind].items():
                for cname, entry in per_c.items():
                    rows = entry["rows"]
                    ax.loglog([r[method][x_key] for r in rows], [r[method]["max"] for r in rows],
                              marker=markers[cname], ms=4, lw=1, color=colours[fname],
                              ls="--" if method.endswith("/paper") else "-")
            ax.axhline(TARGET_ERROR, color="k", lw=0.5, ls=":")
            ax.set_title(f"{kind} functions: {variant_label(method)}", fontsize=9)
            ax.set_xlabel(X_AXES[x_key], fontsize=8)
            ax.grid(True, which="major", lw=0.3, alpha=0.5)
            if col == 0:
                ax.set_ylabel("max error")
        for ax in row_axes[len(shown[kind]):]:
            ax.set_axis_off()
    handles = [plt.Line2D([], [], color=colours[f], lw=2, label=f) for f in functions]
    handles += [plt.Line2D([], [], color="grey", marker=markers[c], ls="none", label=c) for c in cages]
    handles += [plt.Line2D([], [], color="k", lw=0.5, ls=":", label=f"error {TARGET_ERROR:g}")]
    fig.legend(handles=handles, loc="outside right center", fontsize=8, frameon=False,
               title="test function / cage", title_fontsize=8)
    against = "degrees of freedom" if x_key == "dof" else "wall time"
    fig.suptitle(f"BEM vs FEM against exact solutions: max error against {against} "
                 "(colour: test function, marker: cage)")
    return fig
