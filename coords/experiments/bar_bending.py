"""Paper Fig. 5: bending a bar by prescribing a circular boundary; harmonic vs biharmonic s_j = 1.

Set-up (fixed before any outcome was seen): the bar [0, 4] x [0, 1] with 8 edges along each
long side (``coords.shapes.rectangle``); every vertex (x, y) goes to the annulus sector around
c = (2, 0.5 - R) with R = 4 / (π/2) (a quarter-circle bend that keeps the length of the
centre line): ``c + (R + y - 0.5)(sin φ, cos φ)``, ``φ = (x - 2) / R``.  Harmonic:
``harmonic_bem``; biharmonic: ``biharmonic_bem`` with d_j = n̂'_j (Sec. 5.1); both BEM schemes at
their defaults in both formulations (the accurate default ``formulation="consistent"`` and the
paper's recipe ``formulation="paper"``, 3 virtual vertices per edge), one row of the figure and
one set of claims each.

Metrics: boundary shear as in square_to_diamond (threshold 5°); the centre line y = 0.5 is
mapped and its radial offset from the middle radius R measured, as a fraction of the bar
height.  The polygonal target deviates from true circles by up to R(1 - cos(π/32)) ≈ 1.4% of
the height (chord sagitta), so offsets below 2% count as 'in the middle'.  ``independent_check``:
the harmonic centre line by ``harmonic_fem`` and the long-bar estimate h²/(8R) of its
inward shift.
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.deform import cage_map, orthogonal_derivatives
from coords.compare import metrics
from coords.compare.plotting import TARGET_COLOR, checker_mesh, draw_cage, draw_deformed, figure_title, plt, readable
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, explain, labelled, write_result
from ._measure import SHEAR_DEG, edge_shear, shear_claim

NAME = "bar_bending"
PAPER = ("Figure 5: Bending of a bar by specifying a circular boundary. On the left, harmonic "
         "coordinates results in shear. In addition, the center line (red) is unnaturally shifted "
         "away from the center of rotation. On the right, biharmonic coordinates with orthogonal "
         "boundary Jacobians (Section 5.1) maintains the center line exactly in the middle, keeping "
         "the anisotropic scale aligned to the boundary.")
LENGTH, HEIGHT, PER_SIDE = 4.0, 1.0, 8
BEND = np.pi / 2
RADIUS = LENGTH / BEND
CENTRE = np.array([LENGTH / 2, HEIGHT / 2 - RADIUS])
MIDDLE_TOL = 0.02  # of the height


def bend(points: np.ndarray) -> np.ndarray:
    phi = (points[:, 0] - LENGTH / 2) / RADIUS
    r = RADIUS + points[:, 1] - HEIGHT / 2
    return CENTRE + r[:, None] * np.column_stack([np.sin(phi), np.cos(phi)])


def run(out_dir, quick: bool = False) -> dict:
    source = shapes.rectangle(LENGTH, HEIGHT, PER_SIDE)
    cage = coords.Cage(source)
    target = bend(source)
    tri = checker_mesh(cage, 0.25, 60 if quick else 200)
    pts = tri.points
    centre_line = np.column_stack([np.linspace(0.02, LENGTH - 0.02, 60 if quick else 200),
                                   np.full(60 if quick else 200, HEIGHT / 2)])
    measured, claims, settings = {}, [], {}
    fig, axes = plt.subplots(len(FORMULATIONS), 2, figsize=(11, 3.1 * len(FORMULATIONS)), squeeze=False)
    for row, formulation in enumerate(FORMULATIONS):
        harmonic = bem("harmonic_bem", cage, formulation)
        biharmonic = bem("biharmonic_bem", cage, formulation)
        settings[formulation] = bem_settings(biharmonic)
        maps = {"harmonic": (harmonic, None),
                "biharmonic_s1": (biharmonic, orthogonal_derivatives(cage, target))}
        per = measured[formulation] = {}
        for ax, (key, (scheme, d)) in zip(axes[row], maps.items()):
            full = cage_map(scheme, pts, target, d, derivatives=0)
            line = cage_map(scheme, centre_line, target, d, derivatives=1)
            offset = metrics.circle_offset(line.image, CENTRE, RADIUS)
            shear = edge_shear(scheme, target, d)
            per[key] = {
                "boundary_shear_deg_max": float(shear.max()), "boundary_shear_deg": shear,
                "centre_line_offset_mean_rel": offset["mean"] / HEIGHT,
                "centre_line_offset_max_rel": offset["max_abs"] / HEIGHT,
                **metrics.fold_over(line.jacobian),
            }
            draw_deformed(ax, tri, full.image)
            draw_cage(ax, target, color=TARGET_COLOR)
            ax.plot(line.image[:, 0], line.image[:, 1], color="tab:red", lw=2)
            arc = bend(np.column_stack([np.linspace(0, LENGTH, 100), np.full(100, HEIGHT / 2)]))
            ax.plot(arc[:, 0], arc[:, 1], "k:", lw=1)
            ax.set_title(f"{readable(key)} ({LABELS[formulation]}): shear {shear.max():.1f}°,\n"
                         f"centre line (red) offset {offset['mean'] / HEIGHT:+.1%} of the height")
        h, b = per["harmonic"], per["biharmonic_s1"]

        def lab(text):
            return labelled(text, formulation)

        claims += [
            shear_claim(lab("Harmonic coordinates result in shear"), h, shears=True),
            claim(lab("Harmonic: the centre line is shifted away from the middle radius"),
                  "centre_line_offset_mean_rel", abs(h["centre_line_offset_mean_rel"]), MIDDLE_TOL,
                  abs(h["centre_line_offset_mean_rel"]) > MIDDLE_TOL),
            claim(lab("Harmonic: the shift is away from the centre of rotation (outward), as the paper "
                      "words it"), "centre_line_offset_mean_rel", h["centre_line_offset_mean_rel"],
                  MIDDLE_TOL, h["centre_line_offset_mean_rel"] > MIDDLE_TOL,
                  note="a negative value is a shift towards the centre of rotation"),
            claim(lab("Biharmonic s_j = 1 keeps the centre line in the middle"),
                  "centre_line_offset_max_rel", b["centre_line_offset_max_rel"], MIDDLE_TOL,
                  b["centre_line_offset_max_rel"] <= MIDDLE_TOL),
            shear_claim(lab("Biharmonic s_j = 1 keeps the map aligned to the boundary (no shear)"), b,
                        shears=False),
        ]
    figure_title(fig, "Bar bending; top: consistent, bottom: paper's recipe; dotted: the middle radius", 5)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    result = {
        "paper": PAPER,
        "parameters": {"length": LENGTH, "height": HEIGHT, "edges_per_side": PER_SIDE,
                       "bend_angle": BEND, "radius": RADIUS, "centre": CENTRE,
                       "biharmonic": settings, "harmonic": "harmonic_bem (same formulation)",
                       "shear_threshold_deg": SHEAR_DEG, "middle_tolerance_rel": MIDDLE_TOL,
                       "quick": quick},
        "measured": measured, "claims": claims, "explanation": _explanation(measured),
    }
    # the harmonic centre line by an independent solver (finite elements), and the
    # long-bar estimate: Δf = 0 and f_xx = -(r/R²) e_r on the arcs give f_yy = (r/R²) e_r, so the
    # middle of a height-h cross-section lies h²/(8R) inside the chord midpoint (radius R)
    fem = coords.make("harmonic_fem", cage)
    offset = metrics.circle_offset(cage_map(fem, centre_line, target, derivatives=0).image, CENTRE, RADIUS)
    result["independent_check"] = {"harmonic_fem_offset_mean_rel": offset["mean"] / HEIGHT,
                                   "long_bar_estimate_rel": -HEIGHT / (8 * RADIUS)}
    explain(claims, _whys(measured, result["independent_check"]))
    return write_result(out_dir, NAME, result, fig)


def _whys(measured, check) -> dict:
    out = {}
    for f in FORMULATIONS:
        h = measured[f]["harmonic"]
        out[labelled("Harmonic: the shift is away from the centre of rotation (outward), as the paper "
                     "words it", f)] = ("method", (
            f"The harmonic centre line moves towards the centre of rotation, by "
            f"{h['centre_line_offset_mean_rel']:+.2%} of the height here, "
            f"{check['harmonic_fem_offset_mean_rel']:+.2%} with finite elements (harmonic_fem, an "
            f"independent solver), and it must: each component of the map is harmonic, its second "
            f"derivative along the bar is -(r/R²) e_r on the circular boundary, so across the bar "
            f"it is +(r/R²) e_r and the middle of a cross-section lies h²/(8R) = "
            f"{abs(check['long_bar_estimate_rel']):.2%} of the height inside the middle radius (a "
            f"long-bar estimate). The shift 'away from the centre of rotation' in the paper's "
            f"caption is the opposite direction; the shift itself (the claim before it) holds."))
    return out


def _explanation(measured) -> str:
    parts = []
    for f in FORMULATIONS:
        h, b = measured[f]["harmonic"], measured[f]["biharmonic_s1"]
        direction = "inward, towards" if h["centre_line_offset_mean_rel"] < 0 else "outward, away from"
        parts.append(
            f"{LABELS[f]}: the harmonic centre line moves {direction} the centre of rotation by "
            f"{abs(h['centre_line_offset_mean_rel']):.1%} of the height on average (shear "
            f"{h['boundary_shear_deg_max']:.1f}°); the biharmonic s_j = 1 one stays within "
            f"{b['centre_line_offset_max_rel']:.1%} of the middle radius (shear "
            f"{b['boundary_shear_deg_max']:.1f}°).")
    return (" ".join(parts) + " The paper's caption says the harmonic centre line is shifted away "
            "from the centre of rotation; the claim worded that way is measured as written.")
