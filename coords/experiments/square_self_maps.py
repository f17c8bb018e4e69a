"""Paper Fig. 4: the square mapped to itself, boundary fixed, only the normal derivatives vary.

Set-up (fixed before any outcome was seen): the unit square (4 vertices), f_j = v_j, and
d_j = s R(θ) n_j for the normal stretches s in {0.5, 1, 2, 4, 8} (θ = 0) and for rotated
derivatives θ = ±30° (s = 1); ``biharmonic_bem`` at its defaults in both formulations (the
accurate default ``formulation="consistent"``, sub-edges of at most 0.06 of the cage radius, and
the paper's recipe ``formulation="paper"``, 3 virtual vertices per edge), one row of the figure
each.  s = 1, θ = 0 is the identity (threshold: displacement <= 1e-8, rounding, since both
formulations reproduce linear functions exactly).  Fold-over = fraction of interior samples with
det J <= 0; inverted triangles and displacement on the measurement samples
(``_measure.measurement_sample``: grid-cell centres one step inside, boundary samples, their
Delaunay triangles), which are apart from the texture mesh of the pictures.  Claims per
formulation.
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.deform import cage_map
from coords.compare import metrics
from coords.compare.plotting import TARGET_COLOR, checker_mesh, draw_cage, draw_deformed, figure_title, plt
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, labelled, write_result
from ._measure import measurement_sample

NAME = "square_self_maps"
PAPER = ("Figure 4: A square (top-left) is mapped to itself in various ways using biharmonic "
         "coordinates, varying only the normal derivatives. Forcing the derivative to be too "
         "large (bottom-right) leads to self-overlap.")
STRETCHES = (0.5, 1.0, 2.0, 4.0, 8.0)
ANGLES_DEG = (30.0, -30.0)


def run(out_dir, quick: bool = False) -> dict:
    square = shapes.square()
    cage = coords.Cage(square)
    sample = measurement_sample(cage, 40 if quick else 120)
    tri = checker_mesh(cage, 0.1, 40 if quick else 120)  # for the pictures only
    pts = tri.points
    cases = [(s, 0.0) for s in STRETCHES] + [(1.0, a) for a in ANGLES_DEG]
    measured, claims, settings, smallest = {}, [], {}, {}
    fig, axes = plt.subplots(2 * len(FORMULATIONS), 4, figsize=(14, 7.2 * len(FORMULATIONS)))
    for row, formulation in enumerate(FORMULATIONS):
        scheme = bem("biharmonic_bem", cage, formulation)
        settings[formulation] = bem_settings(scheme)
        panels = axes[2 * row:2 * row + 2].ravel()
        draw_deformed(panels[0], tri, pts)
        panels[0].set_title(f"{LABELS[formulation]}: source")
        per = measured[formulation] = {}
        for ax, (s, angle) in zip(panels[1:], cases):
            c, si = np.cos(np.radians(angle)), np.sin(np.radians(angle))
            d = s * cage.normals @ np.array([[c, -si], [si, c]]).T
            full = cage_map(scheme, sample.points, square, d, derivatives=0)
            inner = cage_map(scheme, sample.inner, square, d, derivatives=1)
            key = f"s={s:g},angle={angle:g}"
            per[key] = {**metrics.fold_over(inner.jacobian),
                        "inverted_triangles": metrics.self_overlap(full.image, sample.triangles),
                        "max_displacement": float(np.abs(full.image - sample.points).max())}
            draw_deformed(ax, tri, cage_map(scheme, pts, square, d, derivatives=0).image)
            draw_cage(ax, square, color=TARGET_COLOR)
            ax.set_title(f"{LABELS[formulation]}: s = {s:g}, θ = {angle:g}°\n"
                         f"folded {per[key]['fold_fraction']:.1%}")
        largest = per[f"s={STRETCHES[-1]:g},angle=0"]
        identity = per["s=1,angle=0"]
        folding = [s for s in STRETCHES if per[f"s={s:g},angle=0"]["fold_fraction"] > 0]
        smallest[formulation] = min(folding) if folding else None
        claims += [
            claim(labelled("A too-large normal derivative makes the map overlap itself", formulation),
                  "fold_fraction", largest["fold_fraction"], 0.0, largest["fold_fraction"] > 0,
                  note=f"at s = {STRETCHES[-1]:g}"),
            claim(labelled("With d_j = n_j the map is the identity", formulation), "max_displacement",
                  identity["max_displacement"], 1e-8, identity["max_displacement"] <= 1e-8),
        ]
    figure_title(fig, "The square mapped to itself with different normal derivatives d = s R(θ) n; "
                      "top: consistent, bottom: paper's recipe", 4)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    result = {
        "paper": PAPER,
        "parameters": {"stretches": STRETCHES, "angles_deg": ANGLES_DEG,
                       "biharmonic": settings, "samples": sample.describe(), "quick": quick},
        "smallest_folding_stretch": smallest,
        "measured": measured, "claims": claims,
    }
    return write_result(out_dir, NAME, result, fig)
