"""Property report across every registered scheme (issue: comparison schemes), in the style of
paper Fig. 3 for the picture.

For the cages square, L-shape, star, pants and comb and every scheme at its default options
(the BEM schemes' default is the accurate ``formulation="consistent"``; each BEM scheme also has
a row ``NAME (paper)`` for the paper's recipe, ``formulation="paper"`` at its default 3 virtual
vertices per edge):
partition-of-unity error (Eq. 6), identity-reproduction error (Eq. 5, relative to the diameter),
Lagrange error at the vertices, the Hermite residuals on the edges (|β|/|e|; and |e| |∂α/∂n|,
|∂β/∂n - δ| measured 1e-3 |e| inside the edges; schemes with β), the most negative coordinate value inside, the precompute time
and the evaluation time per point (values only, 4000 points).  Writes scheme_report.json, a
Markdown table (scheme_report.md, worst case over the cages) and the figure; the times, which
change from run to run, go to timings/scheme_report.{json,md}.  Quick mode samples 500 points
and bounds the adaptive lightning fits at ``QUICK_MAX_COLUMNS`` columns.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

import coords
from coords import shapes
from coords.lightning.scheme import ResidualWarning
from coords.compare.plotting import draw_cage, draw_field, plt, render_mesh
from ._common import TIMINGS_DIR, claim, labelled, write_result
from ._measure import has_formulations, residuals

NAME = "scheme_report"
#: Quick mode: largest basis of the adaptive (lightning) fits.
QUICK_MAX_COLUMNS = 1500
CAGES = ("square", "l_shape", "star", "pants", "comb")
FIGURE_CASE = ("pants", 2, 1)  # cage, vertex for α, edge for β (the pants' leg, as in Fig. 2-3)
COLUMNS = [
    ("partition_of_unity", "Σα − 1"), ("identity", "Σαv+βn − x"), ("lagrange", "α(v) − δ"),
    ("alpha_hat", "α − hat on edges"), ("beta", "β/|e| on edges"), ("dalpha_dn", "|e|∂α/∂n"),
    ("dbeta_dn", "∂β/∂n − δ"), ("min_alpha", "min α"),
]
#: The timing columns (worst over the cages), with the factor to the unit of their label.
TIMING_COLUMNS = [("precompute_seconds", "precompute [s]", 1.0),
                  ("evaluation_seconds_per_point", "eval [µs/pt]", 1e6)]


def entries(names) -> list:
    """(row label, scheme name, options): every scheme at its defaults, and every scheme with
    the BEM's ``formulation`` option (``_measure.has_formulations``) once more with the paper's
    recipe."""
    out = []
    for name in names:
        out.append((name, name, {}))
        if has_formulations(name):
            out.append((f"{name} (paper)", name, {"formulation": "paper"}))
    return out


def measure(name, cage, n_points, **options):
    start = time.perf_counter()
    scheme = coords.make(name, cage, **options)
    precompute = time.perf_counter() - start
    pts = cage.sample_interior(n_points)
    scheme(pts[:10])  # first call compiles/loads kernels: not part of the timing
    start = time.perf_counter()
    res = scheme(pts)
    per_point = (time.perf_counter() - start) / len(pts)
    recon = res.alpha @ cage.vertices + (res.beta @ cage.normals if res.beta is not None else 0)
    row = {
        "partition_of_unity": float(np.abs(res.alpha.sum(axis=1) - 1).max()),
        "identity": float(np.abs(recon - pts).max() / cage.diameter),
        "min_alpha": float(res.alpha.min()),
        "precompute_seconds": precompute, "evaluation_seconds_per_point": per_point,
    }
    row.update(residuals(scheme))
    return row, scheme


def markdown(table, columns=None) -> str:
    """The table as Markdown, worst case over the cages: ``columns`` are (key, label) or
    (key, label, factor) triples (default :data:`COLUMNS`)."""
    columns = [(c[0], c[1], c[2] if len(c) > 2 else 1.0) for c in (columns or COLUMNS)]
    # pipes in the labels (|e|) are escaped so that they do not split the cells
    head = "| scheme | " + " | ".join(label.replace("|", "\\|") for _, label, _ in columns) + " |"
    rows = [head, "|" + "---|" * (len(columns) + 1)]
    for name, per_cage in table.items():
        cells = []
        for key, _, factor in columns:
            values = [r[key] for r in per_cage.values() if key in r]
            if not values:
                cells.append("–")
                continue
            worst = min(values) if key == "min_alpha" else max(values)
            cells.append(f"{worst * factor:.2g}")
        rows.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def run(out_dir, quick: bool = False, cage=None, scheme: str | None = None) -> dict:
    """``cage``: (label, Cage) instead of the five built-in ones (also drawn, vertex 0 and edge 0);
    ``scheme``: only this scheme."""
    n_points = 500 if quick else 4000
    cages = {c: coords.Cage(shapes.builtin(c)) for c in CAGES} if cage is None else dict([cage])
    names = coords.available() if scheme is None else [scheme]
    rows = entries(names)
    table, built = {}, {}
    for label, name, options in rows:
        if quick and "max_columns" in coords.scheme_class(name).options:
            # adaptive fits (the lightning schemes) bounded: the comb's full fit takes minutes,
            # and the claims read here (Eq. 6 to rounding) do not depend on the fit's size
            options = {**options, "max_columns": QUICK_MAX_COLUMNS}
        for c, obj in cages.items():
            with warnings.catch_warnings():
                if quick:
                    warnings.simplefilter("ignore", ResidualWarning)
                table.setdefault(label, {})[c], built[label, c] = measure(name, obj, n_points, **options)
    # ---- figure: one vertex's α and one edge's β for every scheme, same colour scale
    if cage is None:
        cage_name, j, k = FIGURE_CASE
        cage = coords.Cage(shapes.builtin(cage_name))
    else:
        (cage_name, cage), j, k = cage, 0, 0
    tri = render_mesh(cage, 40 if quick else 110)
    pts = np.column_stack([tri.x, tri.y])
    fig = _plot(rows, built, cage_name, cage, tri, pts, j, k,
                any(coords.scheme_class(n).hermite for n in names))
    md = markdown(table)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{NAME}.md").write_text(md + "\n")
    (out / TIMINGS_DIR).mkdir(exist_ok=True)
    (out / TIMINGS_DIR / f"{NAME}.md").write_text(markdown(table, TIMING_COLUMNS) + "\n")
    claims = []
    for label, name, options in rows:
        per_cage = table[label]
        cls = coords.scheme_class(name)

        def text(t):
            return labelled(t, options["formulation"]) if "formulation" in options else t

        pou = max(r["partition_of_unity"] for r in per_cage.values())
        claims.append(claim(text(f"{name}: partition of unity (Eq. 6) within its declared tolerance"),
                            "partition_of_unity", pou, cls.tolerance, pou <= cls.tolerance))
        if cls.nonnegative:
            lowest = min(r["min_alpha"] for r in per_cage.values())
            claims.append(claim(text(f"{name}: non-negative coordinates"), "min_alpha", lowest,
                                -cls.tolerance, lowest >= -cls.tolerance))
    if "mean_value" in table and cage_name == FIGURE_CASE[0]:
        mv = min(r["min_alpha"] for r in table["mean_value"].values())
        claims.append(claim("mean value coordinates take negative values on non-convex cages (Figs. 2-3)",
                            "min_alpha", mv, 0.0, mv < 0))
    result = {"parameters": {"cages": list(cages), "points": n_points, "figure": (cage_name, j, k), "quick": quick,
                             "options": {label: dict(coords.make(n, shapes.square(), **o).params)
                                         for label, n, o in rows}},
              "table": table, "markdown": md, "claims": claims}
    return write_result(out_dir, NAME, result, fig)


def _plot(rows, built, cage_name, cage, tri, pts, j, k, any_hermite):
    """One vertex's α (common scale ±1) and one edge's β (each panel its own symmetric scale,
    ±max |β|/|e| of that scheme) for every scheme: the schemes on a grid of (α, β) pairs, up to
    four pairs per row, so that the panels fill the canvas."""
    n = len(rows)
    pairs = min(n, 4)
    prows = -(-n // pairs)
    fig, axes = plt.subplots(prows, 2 * pairs, figsize=(2.3 * 2 * pairs + 1.2, 2.5 * prows + 0.8),
                             squeeze=False, layout="constrained")
    for ax in axes.ravel():
        ax.set_axis_off()
    cs = None
    for i, (label, name, options) in enumerate(rows):
        ax_a, ax = axes[i // pairs, 2 * (i % pairs)], axes[i // pairs, 2 * (i % pairs) + 1]
        scheme = built.get((label, cage_name))
        if scheme is None:
            scheme = coords.make(name, cage, **options)
        res = scheme(pts)
        cs = draw_field(ax_a, tri, res.alpha[:, j], vmax=1.0)
        draw_cage(ax_a, cage.vertices)
        ax_a.plot(*cage.vertices[j], "o", color="limegreen")
        ax_a.set_title(f"{label}\nα_{j} (scale ±1), min {res.alpha[:, j].min():.2f}", fontsize=8)
        if res.beta is None:
            ax.text(0.5, 0.5, f"{label}:\nno β", ha="center", va="center", transform=ax.transAxes,
                    fontsize=8)
            continue
        beta = res.beta[:, k] / cage.edge_lengths[k]
        vmax = float(np.nanmax(np.abs(beta))) or 1.0
        csb = draw_field(ax, tri, beta, vmax=vmax)
        draw_cage(ax, cage.vertices)
        e = cage.vertices[[k, (k + 1) % cage.m]]
        ax.plot(e[:, 0], e[:, 1], color="limegreen", lw=3)
        ax.set_title(f"{label}\nβ_{k}/|e_{k}| (own scale ±{vmax:.2g}), min {beta.min():.3f}",
                     fontsize=8)
        cb = fig.colorbar(csb, ax=ax, shrink=0.8, aspect=15, pad=0.02)
        cb.ax.tick_params(labelsize=6)
        cb.set_ticks([-vmax, 0.0, vmax])
        cb.set_ticklabels([f"{-vmax:.2g}", "0", f"{vmax:.2g}"])
    if cs is not None:
        fig.colorbar(cs, ax=axes.ravel().tolist(), shrink=0.5, aspect=30,
                     label="α (common scale ±1)")
    note = ("; each β panel on its own symmetric colour scale (±max |β|/|e| of that scheme)"
            if any_hermite else "")
    fig.suptitle(f"Every scheme on the {cage_name} cage (in the style of paper Fig. 3): vertex {j}'s α, "
                 f"edge {k}'s β (green){note}", fontsize=10)
    return fig
