"""Property report across every registered scheme, in the style of
paper Fig. 3 for the picture.

For the cages square, L-shape, star, pants and comb and every scheme at its default options
(the BEM schemes' default is the accurate ``formulation="consistent"``; each BEM scheme also has
a row ``NAME (paper)`` for the paper's recipe, ``formulation="paper"`` at its default 3 virtual
vertices per edge):
partition-of-unity error (Eq. 6), identity-reproduction error (Eq. 5, relative to the diameter),
Lagrange error at the vertices, the Hermite residuals on the edges (|β|/|e|; and |e| |∂α/∂n|,
|∂β/∂n - δ| measured 1e-3 |e| inside the edges; schemes with β), the most negative coordinate value inside, the precompute time
and the evaluation time per point (values only, 4000 points).  Writes scheme_report.json, a
Markdown table (scheme_report.md, worst case over the cages) and two figures in the style of
paper Fig. 3 (scheme_report.png: one vertex's α for every scheme; scheme_report_beta.png: one
edge's β for every scheme with β; each with one shared colour scale); the times, which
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
from coords.convergence import ConvergenceWarning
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
    cages = {c: coords.Cage(shapes.builtin.vertices(c)) for c in CAGES} if cage is None else dict([cage])
    names = coords.available() if scheme is None else [scheme]
    rows = entries(names)
    table, built = {}, {}
    for label, name, options in rows:
        if quick and "max_columns" in coords.scheme_class(name).options:
            # adaptive fits (the lightning schemes) bounded: the comb's full fit takes minutes,
            # and the claims read here (Eq. 6 to rounding) do not depend on the fit's size, so
            # a fit stopped at the bound is accepted
            options = {**options, "max_columns": QUICK_MAX_COLUMNS, "not_converged": "warn"}
        for c, obj in cages.items():
            with warnings.catch_warnings():
                if quick:
                    warnings.simplefilter("ignore", ConvergenceWarning)
                table.setdefault(label, {})[c], built[label, c] = measure(name, obj, n_points, **options)
    # ---- figure: one vertex's α and one edge's β for every scheme, same colour scale
    if cage is None:
        cage_name, j, k = FIGURE_CASE
        cage = coords.Cage(shapes.builtin.vertices(cage_name))
    else:
        (cage_name, cage), j, k = cage, 0, 0
    tri = render_mesh(cage, 40 if quick else 110)
    pts = np.column_stack([tri.x, tri.y])
    fig, fig_beta = _plot(rows, built, cage_name, cage, tri, pts, j, k,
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
    if fig_beta is not None:
        # the β figure beside the α one (write_result saves NAME.png)
        result["beta_figure"] = f"{NAME}_beta.png"
        fig_beta.savefig(out / result["beta_figure"], dpi=110)
        plt.close(fig_beta)
    return write_result(out_dir, NAME, result, fig)


#: The β panels' shared colour scale: ±BETA_SCALE of β_k / |e_k| (the biharmonic schemes reach
#: about 0.1, Hermite mean value 0.13; green's coordinates, -0.41, saturate and say so).
BETA_SCALE = 0.15
#: Panels per row of the α figure and of the β figure.
ALPHA_COLUMNS, BETA_COLUMNS = 5, 4


def _grid(n, columns, width=2.9, height=3.0):
    """A figure with n panels on rows of ``columns`` (the last row centred), and a colour-bar
    axis at the right; returns (figure, axes, colour-bar axis)."""
    rows = -(-n // columns)
    fig = plt.figure(figsize=(width * columns + 1.3, height * rows + 0.7), layout="constrained")
    grid = fig.add_gridspec(rows, 2 * columns + 1, width_ratios=[1] * (2 * columns) + [0.25])
    axes = []
    for i in range(n):
        r, c = divmod(i, columns)
        offset = (columns - min(columns, n - r * columns))  # half-cells to centre the last row
        axes.append(fig.add_subplot(grid[r, offset + 2 * c: offset + 2 * c + 2]))
    cax = fig.add_subplot(grid[:, -1])
    return fig, axes, cax


def _plot(rows, built, cage_name, cage, tri, pts, j, k, any_hermite):
    """Two figures in the style of paper Fig. 3: vertex j's α for every scheme, one shared colour
    scale ±1; edge k's β_k / |e_k| for every scheme with β (None if there is none), one shared
    colour scale ±BETA_SCALE."""
    results = {}
    for label, name, options in rows:
        scheme = built.get((label, cage_name))
        if scheme is None:
            scheme = coords.make(name, cage, **options)
        results[label] = scheme(pts)
    fig_a, axes, cax = _grid(len(rows), min(ALPHA_COLUMNS, len(rows)))
    for ax, (label, _, _) in zip(axes, rows):
        alpha = results[label].alpha[:, j]
        cs = draw_field(ax, tri, alpha, vmax=1.0)
        draw_cage(ax, cage.vertices)
        ax.plot(*cage.vertices[j], "o", color="limegreen", ms=6)
        ax.set_title(f"{label}\nmin {alpha.min():.2f}, max {alpha.max():.2f}", fontsize=9)
    fig_a.colorbar(cs, cax=cax, label=f"α_{j}(x): coordinate of vertex {j} (green dot); dashed: α_{j} = 0",
                   ticks=np.linspace(-1, 1, 9))
    fig_a.suptitle(f"Paper Fig. 3 style: vertex {j}'s α on the {cage_name} cage, every scheme at its "
                   f"defaults (one colour scale)", fontsize=11)
    with_beta = [(label, name, options) for label, name, options in rows if results[label].beta is not None]
    if not with_beta:
        return fig_a, None
    fig_b, axes, cax = _grid(len(with_beta), min(BETA_COLUMNS, len(with_beta)))
    for ax, (label, _, _) in zip(axes, with_beta):
        beta = results[label].beta[:, k] / cage.edge_lengths[k]
        cs = draw_field(ax, tri, beta, vmax=BETA_SCALE)
        draw_cage(ax, cage.vertices)
        e = cage.vertices[[k, (k + 1) % cage.m]]
        ax.plot(e[:, 0], e[:, 1], color="limegreen", lw=3)
        beyond = " (beyond the scale)" if np.abs(beta).max() > BETA_SCALE else ""
        ax.set_title(f"{label}\nmin {beta.min():.3f}, max {beta.max():.3f}{beyond}", fontsize=9)
    fig_b.colorbar(cs, cax=cax, label=f"β_{k}(x) / |e_{k}|: coordinate of edge {k} (green); dashed: β_{k} = 0",
                   ticks=np.linspace(-BETA_SCALE, BETA_SCALE, 7))
    fig_b.suptitle(f"Paper Fig. 3 style: edge {k}'s β on the {cage_name} cage, every scheme with β "
                   f"(one colour scale)", fontsize=11)
    return fig_a, fig_b
