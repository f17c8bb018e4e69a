"""Biharmonic α and β fields on an L-shaped and a star cage (in the style of paper Fig. 3).

For each cage: the vertex coordinate α_j of one vertex and the edge coordinate β_k of one
edge, with the numbers behind the paper's claims about them: Lagrange property at the
vertices (exact by construction here), partition of unity and identity reproduction (Eqs. 5-6),
and how far the boundary conditions of Eq. (7) hold on the edges (approximately: measured).
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from compare.plotting import draw_cage, draw_field, plt, render_mesh
from ._common import claim, write_result

NAME = "biharmonic_fields"
# (cage, vertex j, edge k): the L's re-entrant vertex and an edge next to it; a star tip and
# the edge leaving it
CASES = [("l_shape", 3, 2), ("star", 0, 0)]


def run(out_dir, quick: bool = False, cage=None, scheme: str = "biharmonic_bem") -> dict:
    """``cage``: (label, Cage) to draw instead of the paper's (vertex 0, edge 0); ``scheme``: any
    scheme with β."""
    if not coords.scheme_class(scheme).hermite:
        raise ValueError(f"biharmonic_fields draws β: scheme {scheme!r} has none")
    cases = CASES if cage is None else [(cage, 0, 0)]
    resolution = 50 if quick else 140
    fig, axes = plt.subplots(len(cases), 2, figsize=(9, 4.4 * len(cases)), squeeze=False)
    measured, claims = {}, []
    for row, (case, j, k) in enumerate(cases):
        if isinstance(case, str):
            cage_name, cage = case, coords.Cage(shapes.builtin(case))
        else:
            cage_name, cage = case
        built = coords.make(scheme, cage)  # default options, recorded in the JSON
        tri = render_mesh(cage, resolution)
        pts = np.column_stack([tri.x, tri.y])
        res = built(pts)
        alpha, beta = res.alpha[:, j], res.beta[:, k] / cage.edge_lengths[k]
        at_vertices = built(cage.vertices)
        pou = float(np.abs(res.alpha.sum(axis=1) - 1).max())
        ident = float(np.abs(res.alpha @ cage.vertices + res.beta @ cage.normals - pts).max() / cage.diameter)
        lagrange = float(np.abs(at_vertices.alpha - np.eye(cage.m)).max())
        measured[cage_name] = {
            "vertex": j, "edge": k, "alpha_min": float(alpha.min()), "alpha_max": float(alpha.max()),
            "beta_over_length_min": float(beta.min()), "beta_over_length_max": float(beta.max()),
            "partition_of_unity_error": pou, "identity_error_relative": ident,
            "lagrange_error": lagrange, "points": len(pts),
        }
        claims += [
            claim(f"{cage_name}: α_j(v_i) = δ_ij (Eq. 7)", "lagrange_error", lagrange, 1e-8, lagrange <= 1e-8),
            claim(f"{cage_name}: Σ α_j = 1 (Eq. 6)", "partition_of_unity_error", pou, 1e-10, pou <= 1e-10),
            claim(f"{cage_name}: Σ α_j v_j + β_j n_j = x (Eq. 5)", "identity_error_relative", ident, 1e-10,
                  ident <= 1e-10),
        ]
        ax = axes[row, 0]
        cs = draw_field(ax, tri, alpha, vmax=1.0)
        draw_cage(ax, cage.vertices)
        ax.plot(*cage.vertices[j], "o", color="limegreen", ms=8)
        ax.set_title(f"{cage_name}: α_{j}  (min {alpha.min():.3f})")
        fig.colorbar(cs, ax=ax, shrink=0.7)
        ax = axes[row, 1]
        cs = draw_field(ax, tri, beta)
        draw_cage(ax, cage.vertices)
        e = cage.vertices[[k, (k + 1) % cage.m]]
        ax.plot(e[:, 0], e[:, 1], color="limegreen", lw=4)
        ax.set_title(f"{cage_name}: β_{k} / |e_{k}|  (min {beta.min():.3f})")
        fig.colorbar(cs, ax=ax, shrink=0.7)
    fig.suptitle(f"{scheme} coordinates {dict(built.params) or ''}")
    fig.tight_layout()
    result = {"parameters": {"scheme": scheme, **dict(built.params), "resolution": resolution,
                             "cases": [(c if isinstance(c, str) else c[0], j, k) for c, j, k in cases],
                             "quick": quick},
              "measured": measured, "claims": claims}
    return write_result(out_dir, NAME, result, fig)
