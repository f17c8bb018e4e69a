"""Validation: each condition of the Hermite property (paper Eq. 7), for every scheme, under
refinement; the BEM in both formulations.

For every registered scheme and the cages square (convex), L-shape, star and comb, at many
boundary points (8 per edge, off the BEM's virtual vertices), as the scheme is refined along
its own ladder:

* ``biharmonic_bem`` / ``harmonic_bem``, consistent formulation (the default): the largest
  sub-edge length, ``max_subedge_length`` = 2, 1, 1/2, 1/4 times its default (0.12, 0.06,
  0.03, 0.015 of the cage radius; ``_common.ladders``);
* the same, paper's recipe (``formulation="paper"``): ``virtual_vertices_per_edge`` = 1, 3, 7, 15;
* the ladder is chosen by the options a scheme's class declares (``ladder``): ``formulation``
  as above; ``max_triangle_area`` (FEM schemes, ungraded meshes; ``biharmonic_plate`` and
  ``igl_biharmonic`` at their defaults only, ``DEFAULTS_ONLY``); ``quadrature_order`` (Hermite
  mean value); no refinement option: the defaults;

with h the largest sub-edge length (BEM), the square root of the triangle-area bound (FEM,
in the cage's units) or 1/order (Hermite mean value):

* ``lagrange``        max |α_j(v_i) - δ_ij|
* ``alpha_hat``       max |α_j - hat_j| on the edges
* ``beta``            max |β_j| / |e_j| on the edges                      (schemes with β)
* ``dalpha_dn``       max |e_j| |∂α_i/∂n| at 1e-3 |e_j| inside the edges   (schemes with β and ∇)
* ``dbeta_dn``        max |∂β_j/∂n - δ_ij| at 1e-3 |e_i| inside edge i      (schemes with β and ∇)
* ``dalpha_dn_edge``, ``dbeta_dn_edge``: the same as boundary limits on the edges (BEM only: its
  derivatives on an edge are limits of the representation; other schemes may return the
  conditions themselves there, as Hermite mean value does, so that reading them back proves
  nothing).

Why both places: 1e-3 |e| inside, the exact coordinates themselves differ from the boundary
condition by about 1e-3 |e| |∂²u/∂n²|, which does not vanish under refinement and is large next
to vertices (the data of one coordinate are incompatible there and the second derivatives grow
like 1/r).  The inside measure, fixed before the accurate formulation existed, therefore has a
floor set by the coordinates, not by the discretisation; the on-edge limit is the paper's
statement itself.  Both are reported and claimed, with the same thresholds.

Plus the profile of ∂β_0/∂n along the inward normal from the midpoint of the square's edge 0 and
the residual |∂f/∂n - d| on the edges for smooth data (f = x e^x cos y, d its normal derivative
averaged per edge) on refined squares (8 to 64 edges), each with both formulations: the
consistent one with ``max_subedge_length`` refined together with the cage (about 6 sub-edges per
edge at every level), the paper's at its default 3 virtual vertices (4 sub-edges per edge).
Rates are fitted slopes of log(residual) against log(h).  The figure (hermite_properties.png)
draws the six conditions against the degrees of freedom of one coordinate (:func:`dof`), one
quantity for every ladder; hermite_properties_studies.png the profile and the smooth data.

Thresholds (fixed with the first version of this experiment, from "Eq. 7 holds on the
boundary" with a discretisation allowance): value conditions 1e-2 (1% of a unit hat / of the
edge length), derivative conditions 5e-2 (5% of a unit normal derivative), smooth-data rate
> 0.5 (the residual must at least shrink like √h).  Quick mode stops the BEM ladders one level
to its coarsest and finest levels (the claims read the finest, so they see the same numbers
as the full run), the FEM ladders after two levels (no claims read them except the Lagrange
property, exact to rounding); the smooth-data study is the same in both modes.
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.compare.plotting import plt
from ._common import (FORMULATIONS, LABELS, bem, claim, explain, labelled, ladders, largest_subedge,
                      off_virtual_vertices, write_result)
from ._measure import DEPTH, TS, fitted_rate, residuals, variant_label, variants

NAME = "hermite_properties"
CAGES = ("square", "l_shape", "star", "comb")
#: Value conditions (|α - hat|, |β| / |e|): 1% of a unit hat / of the edge length, the
#: discretisation allowance fixed with the first version of this experiment.
VALUE_TOL = 1e-2
#: Derivative conditions (|e| |∂α/∂n|, |∂β/∂n - δ|): 5% of a unit normal derivative (as fixed).
DERIVATIVE_TOL = 5e-2
#: Smooth-data rate: the residual |∂f/∂n - d| must at least shrink like √h.
SMOOTH_RATE = 0.5
#: The Lagrange property is exact by construction wherever promised: only rounding may remain.
LAGRANGE_TOL = 1e-8
#: Residuals below this (exact to rounding: FEM values, Hermite mean value) are not drawn on the
#: log axes (they would sit at 1e-16 and squash the curves that carry information).
EXACT_TO_ROUNDING = 1e-9
#: The scheme the claims are about (the paper's coordinates); every scheme is tabulated.
SUBJECT = "biharmonic_bem"
CONDITIONS = ["alpha_hat", "beta", "dalpha_dn", "dbeta_dn", "dalpha_dn_edge", "dbeta_dn_edge"]

#: FEM ladders (schemes with a ``max_triangle_area`` option): area bounds as fractions of the cage
#: area, on ungraded meshes (grading=0: h is then the mesh size everywhere); quick mode stops
#: after ``FEM_QUICK_LEVELS`` levels.
FEM_AREA_FRACTIONS = (1e-2, 3e-3, 1e-3, 3e-4)
FEM_QUICK_LEVELS = 2
#: Quadrature ladders (schemes with a ``quadrature_order`` option): only the quadrature error
#: of the values can change with it.
QUADRATURE_ORDERS = (4, 6, 8, 12)
#: Per-scheme adjustments of those ladders, as committed: bbw stops after three levels, and
#: biharmonic_fem runs without its subtracted vertex singularities.
LADDER_LEVELS = {"bbw": 3}
LADDER_OPTIONS = {"biharmonic_fem": {"singular": "none"}}
#: Mesh schemes registered after the ladders were fixed, measured at their defaults only (as
#: committed; a ladder for them would be a new study, not a check of this one).
DEFAULTS_ONLY = ("biharmonic_plate", "igl_biharmonic")

#: Why the claims that fail here fail: claim text -> (category, why), attached to the
#: results by ``run`` (and by ``python -m experiments --explain NAME`` without a rerun).
#: Numbers from paper_figs/hermite_properties.json (``explanation``).
_PAPER_RECIPE = ("A finding about the paper's Sec. 4.3 recipe: its two-stage pseudo-inverse imposes no "
                 "normal-derivative condition and lets (Δu, ∂Δu/∂n) stop being a consistent Cauchy "
                 "pair, and nothing represents the vertex singularities; along 1, 3, 7, 15 virtual "
                 "vertices per edge |e| |∂α/∂n| on the edges is 7.2, 2.9, 0.94, 1.1 and "
                 "|∂β/∂n - δ| 0.55, 0.43, 0.43, 0.29, far above 0.05 and not falling, while the "
                 "consistent formulation reaches 0.011 and 0.0026.")
WHY = {
    "biharmonic_bem: ∂α/∂n = 0 at the boundary (Eq. 7; 1e-3 |e| inside) (consistent)": ("metric", (
        "1e-3 |e| inside, |e| |∂α/∂n| stays at 0.024 (square), 0.048 (L), 0.078 (star), 0.13 "
        "(comb) over the whole refinement ladder, and Hermite mean value and biharmonic_plate "
        "show the same values: it is the exact coordinates' own change of the normal derivative "
        "over that depth (their second derivatives grow like 1/r toward the vertices), not an "
        "error of the scheme. Eq. 7 itself, the on-edge limit, holds (0.011).")),
    "biharmonic_bem: for smooth data ∂f/∂n → d on the edges (rate > 0.5) (consistent)": ("setup", (
        "The study refines the cage and the sub-edges together, about 6 sub-edges per edge at "
        "every level (8, 16, 32, 64 edges: residual 0.00083, 0.0027, 0.0032, 0.0035, rate "
        "-0.65, at most 6.5e-4 of |d|). At a fixed relative resolution the error of ∂α/∂n is "
        "scale-free (|e| |∂α/∂n| about 0.011 on the edges), and Σ f_j ∂α_j/∂n then errs by that "
        "times the variation of f over an edge divided by the edge length, about 0.011 |∇f|, "
        "whatever h is: this ladder cannot show a rate. On a fixed cage the residual falls with "
        "the sub-edge length (16-edge square, max_subedge_length 0.03, 0.015, 0.0075, 0.00375: 2.7e-3, "
        "1.0e-3, 3.7e-4, 1.5e-4, rate about 1.4; tests/test_claims.py), so the Hermite "
        "condition converges in the scheme's own refinement. The paper's recipe, from a "
        "residual 100x larger (0.49 ... 0.16), passes the rate.")),
    "biharmonic_bem: ∂α/∂n = 0 on the boundary (Eq. 7; on-edge limit) (paper's recipe)": ("method", _PAPER_RECIPE),
    "biharmonic_bem: ∂β_j/∂n = δ_ij on the boundary (Eq. 7; on-edge limit) (paper's recipe)": ("method", _PAPER_RECIPE),
    "biharmonic_bem: ∂α/∂n = 0 at the boundary (Eq. 7; 1e-3 |e| inside) (paper's recipe)": ("method", _PAPER_RECIPE),
    "biharmonic_bem: ∂β_j/∂n = δ_ij at the boundary (Eq. 7; 1e-3 |e| inside) (paper's recipe)": ("method", _PAPER_RECIPE),
}


#: Quick mode: largest basis of the adaptive (lightning) fits.
QUICK_MAX_COLUMNS = 1500


def entries(names) -> list:
    """(table key, scheme name, formulation or None) for every scheme (``_measure.variants``:
    schemes with the ``formulation`` option once per formulation)."""
    return variants(names)


def ladder(cage: coords.Cage, name: str, formulation, quick: bool) -> list:
    """Refinement ladder of one scheme, chosen by the options its class declares: list of option
    dicts, or [{}] (defaults only)."""
    options = coords.scheme_class(name).options
    if formulation is not None:
        steps = [{"formulation": formulation, **o} for o in ladders(cage)[formulation]]
        # quick: the coarsest and the finest level only, so that the claims (read at the finest
        # level) see the same numbers as the full run
        return [steps[0], steps[-1]] if quick else steps
    if "max_triangle_area" in options and name not in DEFAULTS_ONLY:
        steps = [{"max_triangle_area": float(f"{f * cage.area / cage.diameter**2:.12g}"), "grading": 0.0,
                  **LADDER_OPTIONS.get(name, {})} for f in FEM_AREA_FRACTIONS]
        steps = steps[:LADDER_LEVELS.get(name, len(steps))]
        return steps[:FEM_QUICK_LEVELS] if quick else steps
    if "quadrature_order" in options:
        return [{"quadrature_order": q} for q in QUADRATURE_ORDERS]
    if "max_columns" in options and quick:
        # adaptive fits (the lightning schemes) bounded, a fit stopped there accepted: the
        # comb's full fit takes minutes
        return [{"max_columns": QUICK_MAX_COLUMNS, "not_converged": "warn"}]
    return [{}]


def step_h(scheme, options) -> float | None:
    if "max_triangle_area" in options:  # √(area bound) in the cage's units
        return float(np.sqrt(options["max_triangle_area"]) * scheme.cage.diameter)
    if "quadrature_order" in options:
        return 1.0 / options["quadrature_order"]
    if "formulation" in options:
        return largest_subedge(scheme)
    return None


def dof(scheme) -> int | None:
    """Degrees of freedom of one coordinate function: the BEM's unknown boundary data (l and k,
    2 per sub-edge, biharmonic; k, 1 per sub-edge, harmonic; the few corner-mode coefficients
    not counted), a mesh scheme's vertices (P1); None for the others."""
    system = getattr(scheme, "system", None)
    if system is not None and hasattr(system, "n"):
        return int(system.n) * (2 if system.biharmonic else 1)
    mesh = getattr(scheme, "mesh", None)
    if mesh is not None and hasattr(mesh, "vertices"):
        return int(len(mesh.vertices))
    return None


def normal_profile(quick: bool) -> dict:
    """∂β_0/∂n (should be 1 on the edge) at distances δ inside the midpoint of the square's
    edge 0, along each formulation's ladder."""
    depths = [0.0, 1e-4, 1e-3, 1e-2, 5e-2, 1e-1]
    cage = coords.Cage(shapes.square())
    pts = np.array([[0.5 + 0.013, dd] for dd in depths])
    out = {}
    steps_of = {"consistent": ladders(cage)["consistent"],
                "paper": [{"virtual_vertices_per_edge": k} for k in (3, 7, 15, 31)]}
    for formulation, steps in steps_of.items():
        rows = []
        for options in (steps[::3] if quick else steps):
            scheme = bem(SUBJECT, cage, formulation, **options)
            rows.append({"options": options, "h": largest_subedge(scheme),
                         "dbeta0_dn": scheme(pts, derivatives=1).grad_beta[:, 0, 1].tolist()})
        out[formulation] = rows
    return {"depths": depths, "point": [0.513, 0.0], "by_formulation": out}


def smooth_data(quick: bool) -> dict:
    """|∂f/∂n - d| on the edges for smooth data on refined squares, both formulations."""
    def grad(p):
        x, y = p[:, 0], p[:, 1]
        e = np.exp(x)
        return np.column_stack([(1 + x) * e * np.cos(y), -x * e * np.sin(y)])

    levels = (1, 3, 7, 15)  # cheap: the same in quick mode, so the fitted rate is the same
    out = {}
    for formulation in FORMULATIONS:
        rows = []
        for i, r in enumerate(levels):
            cage = coords.Cage(coords.Cage(shapes.square()).refine(r).cage.vertices)
            d = cage.normal_derivative_data(grad, 8)
            f = cage.vertices[:, 0] * np.exp(cage.vertices[:, 0]) * np.cos(cage.vertices[:, 1])
            # consistent: sub-edges refined with the cage (about 6 per edge at every level);
            # paper: its default 3 virtual vertices per edge
            options = ladders(cage)["consistent"][i] if formulation == "consistent" else {}
            scheme = bem(SUBJECT, cage, formulation, **options)
            pts, edge, t = cage.edge_points([0.3, 0.513, 0.7])
            keep = off_virtual_vertices([scheme], edge, t)
            pts, edge = pts[keep], edge[keep]
            g = scheme(pts, derivatives=1).gradient(f, d)
            dn = np.einsum("nk,nk->n", g, cage.normals[edge])
            rows.append({"edges": cage.m, "h": float(cage.edge_lengths.max()), "options": options,
                         "dof": dof(scheme),
                         "largest_subedge": largest_subedge(scheme),
                         "max_abs_dn_minus_d": float(np.abs(dn - d[edge]).max()),
                         "max_abs_d": float(np.abs(d).max())})
        out[formulation] = {"rows": rows, "rate": fitted_rate([r["h"] for r in rows],
                                                              [r["max_abs_dn_minus_d"] for r in rows])}
    return out


SCHEME_COLOURS = {"biharmonic_bem": 0, "harmonic_bem": 2, "biharmonic_fem": 4, "harmonic_fem": 6,
                  "hermite_mean_value": 8, "bbw": 10, "biharmonic_plate": 12, "green": 14,
                  "igl_biharmonic": 16, "mean_value": 18}
TITLES = {"alpha_hat": "α on the edges: |α − hat|",
          "beta": "β on the edges: |β| / |e|",
          "dalpha_dn": "∂α/∂n just inside (1e-3 |e|): |e| |∂α/∂n|",
          "dbeta_dn": "∂β/∂n just inside (1e-3 |e|): |∂β/∂n − δ|",
          "dalpha_dn_edge": "∂α/∂n on the edges (BEM limit): |e| |∂α/∂n|",
          "dbeta_dn_edge": "∂β/∂n on the edges (BEM limit): |∂β/∂n − δ|"}


def _plot(table, profile, smooth):
    """Two figures.  The six conditions, each against the degrees of freedom of one coordinate
    (:func:`dof`): colour per scheme (tab20: the dark shade of a pair for the consistent BEM and
    the other schemes, the light one for the paper's recipe), line style per formulation (solid:
    consistent or not a BEM, dashed: paper's recipe), marker per cage, Hermite mean value (no
    degrees of freedom: closed form with quadrature) as a horizontal line at its finest
    quadrature; one legend outside the axes.  Then the normal profile and the smooth data."""
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.2), layout="constrained")
    tab20 = plt.cm.tab20
    colours, styles = {}, {}
    for key in table:
        name, _, formulation = key.partition("/")
        base = SCHEME_COLOURS.get(name, (2 * len(SCHEME_COLOURS)) % 20)
        colours[key] = tab20((base + (1 if formulation == "paper" else 0)) % 20)
        styles[key] = "--" if formulation == "paper" else "-"
    markers = dict(zip(CAGES, "os^D"))
    drawn, flat = [], []
    order = ["alpha_hat", "beta", "dalpha_dn_edge", "dbeta_dn_edge", "dalpha_dn", "dbeta_dn"]
    order = [k for k in order if k in CONDITIONS]
    for ax, key, letter in zip(axes.ravel(), order, "abcdef"):
        for name, per_cage in table.items():
            for cage_name, entry in per_cage.items():
                rows = entry["rows"]
                if key not in rows[0]:
                    continue
                values = [r[key] for r in rows]
                if max(values) < EXACT_TO_ROUNDING:
                    continue
                if rows[0].get("dof") is None:
                    if rows[0]["h"] is None:  # no ladder and no degrees of freedom
                        continue
                    ax.axhline(values[-1], color=colours[name], lw=1.2, ls=(0, (4, 2)))
                    if name not in flat:
                        flat.append(name)
                else:
                    ax.loglog([r["dof"] for r in rows], values, marker=markers.get(cage_name, "o"), ms=4,
                              color=colours[name], ls=styles[name], lw=1.2)
                if name not in drawn:
                    drawn.append(name)
        tol = VALUE_TOL if key in ("alpha_hat", "beta") else DERIVATIVE_TOL
        ax.axhline(tol, color="k", ls=":", lw=0.8)
        ax.set_yscale("log")
        ax.set_xscale("log")
        ax.set_title(f"({letter}) {TITLES[key]}", fontsize=10)
        ax.set_xlabel("degrees of freedom of one coordinate", fontsize=9)
        ax.set_ylabel("worst residual over the edges", fontsize=9)
        ax.grid(True, which="major", lw=0.3, alpha=0.5)
    handles = [plt.Line2D([], [], color=colours[n], ls=styles[n] if n not in flat else (0, (4, 2)), lw=2,
                          label=variant_label(n) + (" (no DOF: at its finest quadrature)" if n in flat else ""))
               for n in drawn]
    handles += [plt.Line2D([], [], color="grey", marker=mk, ls="none", label=c) for c, mk in markers.items()]
    handles += [plt.Line2D([], [], color="k", ls=":", lw=0.8, label="claim threshold")]
    fig.legend(handles=handles, loc="outside right center", fontsize=8, frameon=False,
               title="scheme / cage\n(schemes exact to\nrounding not drawn)", title_fontsize=8)
    fig.suptitle("Hermite conditions (paper Eq. 7) on the edges under refinement, against the degrees of "
                 "freedom\n(BEM: unknown boundary data, 2 per sub-edge biharmonic, 1 harmonic; mesh schemes: "
                 "mesh vertices)", fontsize=11)

    fig2, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5), layout="constrained")
    depths = np.array(profile["depths"])
    for formulation, ls in (("consistent", "-"), ("paper", "--")):
        rows = profile["by_formulation"][formulation]
        for i, row in enumerate(rows):
            shade = plt.cm.Blues if formulation == "consistent" else plt.cm.Reds
            ax.plot(depths, row["dbeta0_dn"], ls, marker="o", ms=3,
                    color=shade(0.4 + 0.6 * i / max(1, len(rows) - 1)),
                    label=f"{LABELS[formulation]}, largest sub-edge {row['h']:.3g}")
    ax.axhline(1.0, color="k", lw=0.5)
    ax.set_xscale("symlog", linthresh=1e-4)
    ax.set_xlim(0, None)
    ax.set_xticks([0, 1e-4, 1e-3, 1e-2, 1e-1])
    ax.set_xlabel("distance inside the unit square's edge 0 (at x = 0.513)", fontsize=9)
    ax.set_ylabel("∂β₀/∂n", fontsize=9)
    ax.set_title("(a) ∂β₀/∂n along the inward normal (Eq. 7: 1 on the edge)", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    for formulation, colour in (("consistent", tab20(0)), ("paper", tab20(1))):
        rows = smooth[formulation]["rows"]
        ax2.loglog([r["dof"] for r in rows], [r["max_abs_dn_minus_d"] for r in rows], "o",
                   ls="-" if formulation == "consistent" else "--", color=colour,
                   label=f"{LABELS[formulation]} (rate in the edge length {smooth[formulation]['rate']:.2f})")
        for r in rows:
            ax2.annotate(f"{r['edges']} edges", (r["dof"], r["max_abs_dn_minus_d"]), fontsize=7,
                         xytext=(4, 4), textcoords="offset points")
    ax2.xaxis.set_minor_formatter(plt.NullFormatter())
    ax2.set_xlabel("degrees of freedom of one coordinate (square refined to 8-64 edges)", fontsize=9)
    ax2.set_ylabel("max |∂f/∂n − d| on the edges", fontsize=9)
    ax2.set_title("(b) smooth data f = x eˣ cos y: Σ f_j ∂α_j/∂n + d_j ∂β_j/∂n against d", fontsize=10)
    ax2.legend(fontsize=8)
    fig2.suptitle("Hermite conditions (paper Eq. 7), biharmonic_bem: the normal derivative near an edge "
                  "and for smooth data", fontsize=11)
    return fig, fig2


def run(out_dir, quick: bool = False, cage=None, scheme: str | None = None) -> dict:
    """``cage``: (label, Cage) instead of the built-in four; ``scheme``: only this scheme (a BEM
    scheme runs in both formulations)."""
    cages = {c: coords.Cage(shapes.builtin.vertices(c)) for c in CAGES} if cage is None else dict([cage])
    names = coords.available() if scheme is None else [scheme]
    table = {}
    for cage_name, cage_obj in cages.items():
        for key, name, formulation in entries(names):
            rows = []
            for options in ladder(cage_obj, name, formulation, quick):
                built = coords.make(name, cage_obj, **options)
                rows.append({"options": options, "h": step_h(built, options), "dof": dof(built),
                             **residuals(built)})
            entry = {"rows": rows}
            if rows[0]["h"] is not None:
                entry["rates"] = {k: fitted_rate([r["h"] for r in rows], [r[k] for r in rows])
                                  for k in rows[0] if k not in ("options", "h", "dof", "edge_points")}
            table.setdefault(key, {})[cage_name] = entry
    profile = normal_profile(quick)
    smooth = smooth_data(quick)
    fig, fig_studies = _plot(table, profile, smooth)

    claims = []
    lagrange_keys = [k for k, n, _ in entries(names) if coords.scheme_class(n).lagrange]
    if lagrange_keys:
        worst_lagrange = max(r["lagrange"] for k in lagrange_keys for e in table[k].values() for r in e["rows"])
        claims.append(claim("α_j(v_i) = δ_ij for every scheme that promises it (Eq. 7)", "lagrange",
                            worst_lagrange, LAGRANGE_TOL, worst_lagrange <= LAGRANGE_TOL,
                            note="both BEM formulations included"))
    finest = {}
    for formulation in FORMULATIONS:
        bem_entry = table.get(f"{SUBJECT}/{formulation}")
        if bem_entry is None:
            continue
        fin = {key: max(e["rows"][-1][key] for e in bem_entry.values()) for key in CONDITIONS}
        finest[formulation] = fin
        level = f"finest level, h = {max(e['rows'][-1]['h'] for e in bem_entry.values()):.3g}"
        specs = [
            ("β = 0 on the boundary (Eq. 7)", "beta", VALUE_TOL),
            ("α on the edges equals the hat functions", "alpha_hat", VALUE_TOL),
            ("∂α/∂n = 0 on the boundary (Eq. 7; on-edge limit)", "dalpha_dn_edge", DERIVATIVE_TOL),
            ("∂β_j/∂n = δ_ij on the boundary (Eq. 7; on-edge limit)", "dbeta_dn_edge", DERIVATIVE_TOL),
            ("∂α/∂n = 0 at the boundary (Eq. 7; 1e-3 |e| inside)", "dalpha_dn", DERIVATIVE_TOL),
            ("∂β_j/∂n = δ_ij at the boundary (Eq. 7; 1e-3 |e| inside)", "dbeta_dn", DERIVATIVE_TOL),
        ]
        for text, key, tol in specs:
            claims.append(claim(labelled(f"{SUBJECT}: {text}", formulation), key, fin[key], tol,
                                fin[key] <= tol, note=level))
        rate = smooth[formulation]["rate"]
        if rate is not None:
            claims.append(claim(labelled(f"{SUBJECT}: for smooth data ∂f/∂n → d on the edges "
                                         f"(rate > {SMOOTH_RATE:g})", formulation), "rate", rate, SMOOTH_RATE,
                                rate > SMOOTH_RATE))
    explanation = _explanation(table, finest, smooth) if len(finest) == 2 and cage is None else None
    result = {
        "parameters": {"cages": list(cages), "schemes": names, "edge_parameters": TS, "quick": quick,
                       "depth_rel": DEPTH,
                       "ladders": {k: ladder(coords.Cage(shapes.square()), n, f, quick)
                                   for k, n, f in entries(names)}},
        "table": table, "normal_profile": profile, "smooth_data": smooth,
        # the explanations are of the paper's set-up: another cage or scheme has its own numbers
        "claims": explain(claims, WHY) if cage is None and scheme is None else claims,
        "thresholds": f"value conditions: {VALUE_TOL:g} (1% of a unit hat / of the edge length); "
                      f"derivative conditions: {DERIVATIVE_TOL:g} (5% of a unit normal derivative); "
                      f"smooth-data rate > {SMOOTH_RATE:g}",
        "explanation": explanation,
    }
    from pathlib import Path

    Path(out_dir).mkdir(parents=True, exist_ok=True)
    result["studies_figure"] = f"{NAME}_studies.png"
    fig_studies.savefig(Path(out_dir) / result["studies_figure"], dpi=110)
    plt.close(fig_studies)
    return write_result(out_dir, NAME, result, fig)


def _explanation(table, finest, smooth) -> str:
    c, p = finest["consistent"], finest["paper"]

    def worst_per_level(key, formulation):
        rows = [e["rows"] for e in table[f"{SUBJECT}/{formulation}"].values()]
        return ", ".join(f"{max(r[i][key] for r in rows):.2g}" for i in range(len(rows[0])))

    def verdict(values, tol):
        return "hold" if max(values) <= tol else "fail"

    consistent = table[f"{SUBJECT}/consistent"]
    worst_cage = max(consistent, key=lambda cg: consistent[cg]["rows"][-1]["dalpha_dn_edge"])
    inside = {cg: [r["dalpha_dn"] for r in e["rows"]] for cg, e in table[f"{SUBJECT}/consistent"].items()}
    spread = ", ".join(f"{cg} {min(v):.3g}-{max(v):.3g}" for cg, v in inside.items())
    steps = [r["options"] for r in next(iter(table[f"{SUBJECT}/paper"].values()))["rows"]]
    sc, sp = smooth["consistent"], smooth["paper"]
    rc, rp = sc["rows"], sp["rows"]
    res_c = ", ".join(f"{r['max_abs_dn_minus_d']:.2g}" for r in rc)
    res_p = ", ".join(f"{r['max_abs_dn_minus_d']:.2g}" for r in rp)
    return (
        f"Consistent formulation (worst over the four cages at the finest level): |α - hat| "
        f"{c['alpha_hat']:.2g}, |β|/|e| {c['beta']:.2g}; as on-edge limits |e| |∂α/∂n| "
        f"{c['dalpha_dn_edge']:.2g} and |∂β/∂n - δ| {c['dbeta_dn_edge']:.2g}; along the ladder the "
        f"worst on-edge |e| |∂α/∂n| is {worst_per_level('dalpha_dn_edge', 'consistent')} (at the finest "
        f"level on the {worst_cage}). 1e-3 |e| inside, |e| |∂α/∂n| stays at {spread} over the whole ladder: that is the "
        f"exact coordinates' own change of the normal derivative over that depth (their second "
        f"derivatives grow like 1/r toward the vertices, where the data of one coordinate are "
        f"incompatible; Hermite mean value and biharmonic_plate show the same values), not a "
        f"discretisation error, so the inside claims measure the coordinates rather than the scheme; "
        f"the on-edge limits are Eq. 7 itself. Paper's recipe ({', '.join(str(o['virtual_vertices_per_edge']) for o in steps)} "
        f"virtual vertices per edge): worst |α - hat| per level {worst_per_level('alpha_hat', 'paper')}, "
        f"|β|/|e| {worst_per_level('beta', 'paper')} (value conditions "
        f"{verdict([p['alpha_hat'], p['beta']], VALUE_TOL)} at the finest level), but the derivative "
        f"conditions miss by {worst_per_level('dalpha_dn_edge', 'paper')} (|e| |∂α/∂n| on the edges) and "
        f"{worst_per_level('dbeta_dn_edge', 'paper')} (|∂β/∂n - δ|), far above the 5e-2 threshold at every level: the two-stage "
        f"pseudo-inverse does not keep (l, k) a consistent Cauchy pair and imposes no normal-derivative "
        f"condition, and the vertex singularities are not represented. Smooth data on the refined "
        f"squares ({', '.join(str(r['edges']) for r in rc)} edges): consistent residual "
        f"{res_c} "
        f"(rate {sc['rate']:.2f}), paper's recipe {res_p} "
        f"(rate {sp['rate']:.2f}), for |d| about {rp[-1]['max_abs_d']:.2g}. The consistent residual is "
        f"small (at most {max(r['max_abs_dn_minus_d'] for r in rc) / rc[-1]['max_abs_d']:.1e} of |d|) but "
        f"does not shrink as the cage is refined with a fixed number of sub-edges per edge (about 6): "
        f"it grows with the number of flat cage vertices, where the piecewise-constant d jumps (a likely "
        f"cause, not verified here). So the rate claim, made for a discretisation error that falls with "
        f"h, fails for it, while the paper's recipe, starting from a residual about 100 times larger, "
        f"passes it.")
