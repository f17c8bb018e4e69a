"""Paper Fig. 1: a bar with three control points, the middle one dragged up; ARAP, VHM and the
thickness-preserving biharmonic deformation.

Set-up (fixed before any outcome was seen; the paper's words): the packaged bar (10 × 1,
``coords.p2p.shapes.load_shape("bar")``), control points "two at the far ends and one in the
middle" (set-up ``"three"``), the middle one dragged up by 2 (``drag("bar", "three", ...)``) in
``STEPS`` warm-started frames; the ends stay.  Methods: ``arap`` (libigl, control points as
fixed mesh vertices), ``vhm`` (Cauchy coordinates, ∫|f''|² on the boundary) and ``thickness``
(ours, on ``biharmonic_bem`` at its defaults).

Metrics (module :mod:`experiments._p2p` for the Jacobians):

* thickness: each vertical cross-section x = const of the bar (17 stations in [1, 9], from
  y = 0.01 to 0.99) is mapped and the length of its image divided by its own; a map that keeps
  the thickness leaves every ratio at 1.  Threshold: max |ratio - 1| <= 5%.
* smoothness at the control points: the spread of the Jacobian (max ‖J - J̄‖/‖J̄‖) on circles of
  radius ρ = 0.05 and ρ/2 around each control point.  A map that is C¹ there halves it (ratio
  0.5); a kink or spike keeps it (ratio 1).  "Smooth at the control points": ratio <= 0.7 at
  all of them; "discontinuity artifacts": ratio > 0.7 at one at least.
* fold-over: fraction of interior samples (a grid at least 0.02 inside) where det J <= 0.
* bending near the ends: the turning angle (degrees) of the mapped centre line y = 0.5 over
  x in [0.05, 1] and [9, 9.95] (outside the end control points); "unnatural bending" of VHM:
  more than twice ours.
"""

from __future__ import annotations

import numpy as np

from coords.p2p import shapes as p2p_shapes
from compare.plotting import plt
from ._common import claim, write_result
from ._p2p import (circle_points, draw_panels, jacobian_spread, jacobians, polyline_length,
                   result_dict, run_methods, sample_mesh, turning_angle)

NAME = "bar_three_points"
PAPER = ("Figure 1: Deformation of a bar using three control points. ARAP results in discontinuity "
         "artifacts at the control points; VHM folds over itself in the middle and bends "
         "unnaturally near the end points; our thickness-preserving biharmonic deformation is "
         "smooth at the control points and the only one that preserves the bar's overall shape.")
METHODS = ("arap", "vhm", "thickness")
STEPS = 10
THICKNESS_TOL = 0.05
SPREAD_RADIUS = 0.05
SMOOTH_RATIO = 0.7
END_BEND_FACTOR = 2.0


def cross_section_ratios(result, stations, margin=0.01, count=41) -> np.ndarray:
    """Image length / source length of the vertical segments x = s, y in [margin, 1 - margin]."""
    ys = np.linspace(margin, 1 - margin, count)
    out = []
    for s in stations:
        image = result.map(np.column_stack([np.full(count, s), ys]))
        out.append(polyline_length(image) / (ys[-1] - ys[0]))
    return np.array(out)


def run(out_dir, quick: bool = False) -> dict:
    cage = p2p_shapes.load_shape("bar")
    points = p2p_shapes.control_points("bar", "three")
    steps = 4 if quick else STEPS
    frames = [p2p_shapes.drag("bar", "three", k, steps) for k in range(1, steps + 1)]
    tri = sample_mesh(cage, quick)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    grid = np.stack(np.meshgrid(np.linspace(lo[0] + 0.02, hi[0] - 0.02, 200 if not quick else 80),
                                np.linspace(lo[1] + 0.02, hi[1] - 0.02, 20 if not quick else 8)),
                    axis=-1).reshape(-1, 2)
    stations = np.linspace(1.0, 9.0, 17)
    ends = [np.column_stack([np.linspace(a, b, 40), np.full(40, 0.5)]) for a, b in ((0.05, 1.0), (9.0, 9.95))]

    def measure(result, log):
        spreads = []
        for p in points:
            big = jacobian_spread(jacobians(result, circle_points(p, SPREAD_RADIUS), cage.diameter))
            small = jacobian_spread(jacobians(result, circle_points(p, SPREAD_RADIUS / 2), cage.diameter))
            spreads.append({"spread": big, "spread_half": small, "ratio": small / big})
        det = np.linalg.det(jacobians(result, grid, cage.diameter))
        ratios = cross_section_ratios(result, stations)
        return {
            "thickness_ratios": ratios, "thickness_error_max": float(np.abs(ratios - 1).max()),
            "control_point_spread": spreads,
            "spread_ratio_max": float(max(s["ratio"] for s in spreads)),
            "fold_fraction": float(np.mean(det <= 0)), "min_det": float(det.min()),
            "end_turning_deg": max(turning_angle(result.map(e)) for e in ends),
            "median_ms_per_frame": 1e3 * float(np.median([f["seconds"] for f in log[1:]])),
        }

    measured, results, deformers = run_methods(METHODS, cage, points, frames, measure)
    ours, arap, vhm = measured["thickness"], measured["arap"], measured["vhm"]
    claims = [
        claim("ARAP results in discontinuity artifacts at the control points",
              "spread_ratio_max", arap["spread_ratio_max"], SMOOTH_RATIO,
              arap["spread_ratio_max"] > SMOOTH_RATIO),
        claim("VHM folds over itself in the middle", "fold_fraction", vhm["fold_fraction"], 0.0,
              vhm["fold_fraction"] > 0.0),
        claim("VHM bends unnaturally near the end points (end turning > 2x ours)",
              "end_turning_deg", vhm["end_turning_deg"], END_BEND_FACTOR * ours["end_turning_deg"],
              vhm["end_turning_deg"] > END_BEND_FACTOR * ours["end_turning_deg"]),
        claim("Ours is smooth at the control points", "spread_ratio_max", ours["spread_ratio_max"],
              SMOOTH_RATIO, ours["spread_ratio_max"] <= SMOOTH_RATIO),
        claim("Ours does not fold", "fold_fraction", ours["fold_fraction"], 0.0,
              ours["fold_fraction"] == 0.0),
        claim("Ours preserves the bar's thickness", "thickness_error_max", ours["thickness_error_max"],
              THICKNESS_TOL, ours["thickness_error_max"] <= THICKNESS_TOL),
        claim("Ours is the only one of the three that preserves the thickness",
              "thickness_error_max (min of ARAP, VHM)",
              min(arap["thickness_error_max"], vhm["thickness_error_max"]), THICKNESS_TOL,
              min(arap["thickness_error_max"], vhm["thickness_error_max"]) > THICKNESS_TOL),
    ]
    fig, axes = plt.subplots(len(METHODS) + 1, 1, figsize=(9, 2.6 * (len(METHODS) + 1)))
    titles = {method: f"{method}: thickness error {m['thickness_error_max']:.1%}, fold fraction "
                      f"{m['fold_fraction']:.1%}, Jacobian spread ratio at the points "
                      f"{m['spread_ratio_max']:.2f}" for method, m in measured.items()}
    draw_panels(axes, cage, tri, deformers, points, results, titles, 0.25, (-0.5, 10.5), (-1.0, 3.6),
                "Bar, three control points, the middle one dragged up (paper Fig. 1)", top=0.97)
    result = result_dict(PAPER, "bar", "three", points, frames, METHODS, quick, measured, claims,
                         thickness_tolerance=THICKNESS_TOL, spread_radius=SPREAD_RADIUS,
                         smooth_ratio=SMOOTH_RATIO, end_bend_factor=END_BEND_FACTOR)
    return write_result(out_dir, NAME, result, fig)
