"""Biharmonic α and β fields on an L-shaped and a star cage (in the style of paper Fig. 3),
computed by both BEM formulations.

For each cage: the vertex coordinate α_j of one vertex and the edge coordinate β_k of one
edge, drawn for the accurate default (``formulation="consistent"``) and for the paper's own
recipe (``formulation="paper"``, 3 virtual vertices per edge), with the numbers behind the
paper's claims about them, per formulation: Lagrange property at the vertices (exact by
construction in both: the Lagrange recombination), partition of unity and identity
reproduction (Eqs. 5-6; thresholds 1e-8, 1e-10, 1e-10, a few hundred times rounding, fixed
with the first version of this experiment).  Measured beside them, not claimed here (the claims
are in ``hermite_properties``): how far the boundary conditions of Eq. (7) hold on the edges
(``_measure.residuals``) and the largest difference between the two formulations'
fields.  These exact promises exercise only the harmonic kernels and the recombination, so they
hold for both formulations alike and say nothing about accuracy; the picture does: the two
formulations' α differ by up to about 0.06 and β/|e| by about 0.01 on these cages (difference
panels; ``measured[CAGE/difference]``).
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.compare.plotting import draw_cage, draw_field, plt, render_mesh
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, labelled, write_result
from ._measure import has_formulations, measurement_sample, residuals

NAME = "biharmonic_fields"
#: Draws β: ``python -m experiments`` refuses ``--scheme`` with a scheme without β up front.
NEEDS_BETA = True
# (cage, vertex j, edge k): the L's re-entrant vertex and an edge next to it; a star tip and
# the edge leaving it
CASES = [("l_shape", 3, 2), ("star", 0, 0)]


def run(out_dir, quick: bool = False, cage=None, scheme: str = "biharmonic_bem") -> dict:
    """``cage``: (label, Cage) to draw instead of the paper's (vertex 0, edge 0); ``scheme``: any
    scheme with β (BEM schemes are drawn in both formulations, others once)."""
    if not coords.scheme_class(scheme).hermite:
        raise ValueError(f"biharmonic_fields draws β: scheme {scheme!r} has none")
    cases = CASES if cage is None else [(cage, 0, 0)]
    is_bem = has_formulations(scheme)
    variants = FORMULATIONS if is_bem else (None,)
    resolution = 50 if quick else 140
    ncols = 2 * len(variants) + (2 if is_bem else 0)
    fig, axes = plt.subplots(len(cases), ncols, figsize=(3.6 * ncols, 3.9 * len(cases)), squeeze=False)
    measured, claims, settings = {}, [], {}
    for row, (case, j, k) in enumerate(cases):
        if isinstance(case, str):
            cage_name, cage_obj = case, coords.Cage(shapes.builtin.vertices(case))
        else:
            cage_name, cage_obj = case
        sample = measurement_sample(cage_obj, resolution)
        mpts = sample.points
        tri = render_mesh(cage_obj, resolution)  # for the pictures only
        pts = np.column_stack([tri.x, tri.y])
        fields, shown = {}, {}
        for col, formulation in enumerate(variants):
            built = bem(scheme, cage_obj, formulation) if is_bem else coords.make(scheme, cage_obj)
            settings[formulation or scheme] = bem_settings(built) if is_bem else dict(built.params)
            res = built(mpts)
            alpha, beta = res.alpha[:, j], res.beta[:, k] / cage_obj.edge_lengths[k]
            fields[formulation] = (alpha, beta)
            picture = built(pts)
            shown[formulation] = (picture.alpha[:, j], picture.beta[:, k] / cage_obj.edge_lengths[k])
            hermite = residuals(built)  # its "lagrange" is max |α_j(v_i) - δ_ij|, claimed below
            pou = float(np.abs(res.alpha.sum(axis=1) - 1).max())
            ident = float(np.abs(res.alpha @ cage_obj.vertices + res.beta @ cage_obj.normals - mpts).max()
                          / cage_obj.diameter)
            lagrange = hermite["lagrange"]
            key = cage_name if formulation is None else f"{cage_name}/{formulation}"
            measured[key] = {
                "vertex": j, "edge": k, "alpha_min": float(alpha.min()), "alpha_max": float(alpha.max()),
                "beta_over_length_min": float(beta.min()), "beta_over_length_max": float(beta.max()),
                "partition_of_unity_error": pou, "identity_error_relative": ident,
                "lagrange_error": lagrange, "points": len(mpts),
                "hermite_residuals": hermite,
            }

            def text(t):
                return t if formulation is None else labelled(t, formulation)

            claims += [
                claim(text(f"{cage_name}: α_j(v_i) = δ_ij (Eq. 7)"), "lagrange_error", lagrange, 1e-8,
                      lagrange <= 1e-8),
                claim(text(f"{cage_name}: Σ α_j = 1 (Eq. 6)"), "partition_of_unity_error", pou, 1e-10,
                      pou <= 1e-10),
                claim(text(f"{cage_name}: Σ α_j v_j + β_j n_j = x (Eq. 5)"), "identity_error_relative",
                      ident, 1e-10, ident <= 1e-10),
            ]
            label = "" if formulation is None else f"{LABELS[formulation]}\n"
            ax = axes[row, 2 * col]
            cs = draw_field(ax, tri, shown[formulation][0], vmax=1.0)
            draw_cage(ax, cage_obj.vertices)
            ax.plot(*cage_obj.vertices[j], "o", color="limegreen", ms=7)
            ax.set_title(f"{label}{cage_name}: α_{j}  (min {alpha.min():.3f})", fontsize=9)
            fig.colorbar(cs, ax=ax, shrink=0.7)
            ax = axes[row, 2 * col + 1]
            cs = draw_field(ax, tri, shown[formulation][1], vmax=0.2)
            draw_cage(ax, cage_obj.vertices)
            e = cage_obj.vertices[[k, (k + 1) % cage_obj.m]]
            ax.plot(e[:, 0], e[:, 1], color="limegreen", lw=4)
            ax.set_title(f"{label}{cage_name}: β_{k} / |e_{k}|  (min {beta.min():.3f})", fontsize=9)
            fig.colorbar(cs, ax=ax, shrink=0.7)
        if is_bem:
            # where the paper's recipe departs from the accurate coordinates
            for c, (name, idx) in enumerate((("α", 0), ("β/|e|", 1))):
                diff = fields["paper"][idx] - fields["consistent"][idx]
                drawn = shown["paper"][idx] - shown["consistent"][idx]
                measured[cage_name + "/difference"] = measured.get(cage_name + "/difference", {})
                measured[cage_name + "/difference"][f"max_abs_{'alpha' if idx == 0 else 'beta_over_length'}"] = \
                    float(np.abs(diff).max())
                ax = axes[row, 2 * len(variants) + c]
                cs = draw_field(ax, tri, drawn, vmax=0.1)
                draw_cage(ax, cage_obj.vertices)
                ax.set_title(f"paper's recipe − consistent\n{cage_name}: {name}  (max |·| "
                             f"{np.abs(diff).max():.3f})", fontsize=9)
                fig.colorbar(cs, ax=ax, shrink=0.7)
    fig.suptitle(f"{scheme} coordinates: the accurate default (consistent) and the paper's recipe"
                 if is_bem else f"{scheme} coordinates")
    fig.tight_layout()
    result = {"parameters": {"scheme": scheme, "settings": settings, "resolution": resolution,
                             "samples": "_measure.measurement_sample(cage, resolution): grid-cell "
                                        "centres one step inside and boundary samples (the texture "
                                        "mesh is for the pictures only)",
                             "cases": [(c if isinstance(c, str) else c[0], j, k) for c, j, k in cases],
                             "quick": quick},
              "measured": measured, "claims": claims,
              "explanation": (
                  "Lagrange, partition of unity and identity reproduction hold to rounding in both "
                  "formulations: they are built in (harmonic kernels reproduce constants and linear "
                  "functions, and the Lagrange recombination fixes the vertex values), so they say "
                  "nothing about accuracy. The fields themselves differ: see measured[*/difference] "
                  "and the Hermite residuals per formulation (hermite_properties has the claims).")}
    return write_result(out_dir, NAME, result, fig)
