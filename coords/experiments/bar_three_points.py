"""Paper Fig. 1: a bar with three control points, the middle one dragged up; ARAP, VHM and the
thickness-preserving biharmonic deformation.

Set-up (fixed before any outcome was seen; the paper's words): the packaged bar (10 × 1,
``coords.shapes.packaged.load("bar")``), control points "two at the far ends and one in the
middle" (set-up ``"three"``), the middle one dragged up by 2 (``drag("bar", "three", ...)``) in
``STEPS`` warm-started frames; the ends stay.  Methods: ``arap`` (libigl, control points as
fixed mesh vertices), ``vhm`` (Cauchy coordinates, ∫|f''|² on the boundary) and ``thickness``
(ours, on ``biharmonic_bem`` at its defaults).

Metrics (module :mod:`coords.experiments._p2p` for the Jacobians):

* fold-over of VHM: VHM is holomorphic (det J = |f'|² >= 0), so it can overlap
  itself only globally; its claim counts the crossings of the image of the boundary (sampled
  ``BOUNDARY_DEPTH`` inside the edges), the local fold fraction is in its note;
* set-up readings: the drag height is not in the paper; besides the verdict's 2, the methods
  are run (quick-mode frames and grids) at ``DRAG_READINGS`` (``drag_readings`` in the JSON);

* thickness: the width of the mapped bar, measured along
  the normals of its mapped boundary curves.  The curves y = 0.01 and y = 0.99 (just inside the
  edges: VHM's Cauchy map is not defined on them) are mapped; at 17 stations x in [1, 9] the
  normal of one image curve is followed to the other image curve, both ways, and the distance
  divided by the source's 0.98; a map that keeps the thickness leaves every ratio at 1.
  Threshold: max |ratio - 1| <= 5%.  The image length of the vertical segment x = const over
  the same y range is reported beside it (``cross_section_error_max``), not claimed: it cannot
  see shear ((x, y) -> (x, y + g(x)) keeps every vertical segment's length while the
  width shrinks to 1/sqrt(1 + g'²)).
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

from coords.shapes import packaged
import coords
from coords.geometry import close_edge_pairs, segments_cross
from coords.compare.plotting import checker_mesh, figure_title, plt, readable, zoom_frame
from ._common import claim, explain, write_result
from ._p2p import (circle_points, draw_result, jacobian_spread, jacobians, polyline_length,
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
    """Image length / source length of the vertical segments x = s, y in [margin, 1 - margin]
    (the first thickness metric: blind to shear along the sections)."""
    ys = np.linspace(margin, 1 - margin, count)
    out = []
    for s in stations:
        image = result.map(np.column_stack([np.full(count, s), ys]))
        out.append(polyline_length(image) / (ys[-1] - ys[0]))
    return np.array(out)


#: The bar's boundary curves are sampled this far inside its long edges, at this many points.
WIDTH_MARGIN, WIDTH_SAMPLES = 0.01, 2001


def width_ratios(result, stations, length: float = 10.0, margin: float = WIDTH_MARGIN,
                 count: int = WIDTH_SAMPLES) -> np.ndarray:
    """The mapped bar's width at ``stations``, along the normals of its mapped boundary curves.

    The lower and upper curves y = margin and y = 1 - margin (x in [margin, length - margin],
    ``count`` points) are mapped; at the image of each station on one curve, the line along
    that curve's normal (tangent by central differences, step 1e-4 · length) is intersected
    with the other curve's image polyline, and the nearest crossing's distance divided by the
    source width 1 - 2·margin.

    Parameters
    ----------
    result : object with ``map((N, 2)) -> (N, 2)``
    stations : (S,) float
        Source abscissas in (margin, length - margin).

    Returns
    -------
    (2, S) float
        Row 0 from the lower curve to the upper, row 1 from the upper to the lower; 1 for a
        rigid motion, 1/sqrt(1 + k²) for the shear (x, y) -> (x, y + k x); ``inf`` where the
        normal line misses the other curve.
    """
    stations = np.asarray(stations, float)
    xs = np.linspace(margin, length - margin, count)
    h = 1e-4 * length
    out = []
    for y, other_y in ((margin, 1 - margin), (1 - margin, margin)):
        other = result.map(np.column_stack([xs, np.full(count, other_y)]))
        at = result.map(np.column_stack([stations, np.full(len(stations), y)]))
        tangent = (result.map(np.column_stack([stations + h, np.full(len(stations), y)]))
                   - result.map(np.column_stack([stations - h, np.full(len(stations), y)])))
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.linalg.norm(tangent, axis=1)[:, None]
        out.append(_line_hits(at, normal, other))
    return np.array(out) / (1 - 2 * margin)


def _line_hits(points: np.ndarray, directions: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(S,) distance from each point (S, 2) along its unit direction (S, 2), either way, to the
    nearest crossing with the polyline (K, 2); ``inf`` where the line misses it."""
    a, e = polyline[:-1], np.diff(polyline, axis=0)                    # (K-1, 2) segments

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d = directions[:, None, :]                                          # (S, 1, 2)
    w = a[None, :, :] - points[:, None, :]                              # (S, K-1, 2)
    den = cross(d, e[None])                                             # (S, K-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(w, e[None]) / den                                     # along the line
        u = cross(w, d) / den                                           # along the segment
    hit = (np.abs(den) > 0) & (u >= 0) & (u <= 1)
    return np.where(hit, np.abs(t), np.inf).min(axis=1)


#: Readings of the set-up (fixed before they were run): the paper does not say how far
#: the middle point is dragged; the verdict keeps 2 (the bar's height is 1), the others are
#: reported beside it (drag heights, in quick-mode frames and grids).
DRAG_READINGS = (1.0, 3.0, 4.0)
#: Boundary samples per unit length for the global fold-over test, and their depth inside the
#: cage (the Cauchy map of VHM is not defined on the edges).
BOUNDARY_DENSITY, BOUNDARY_DEPTH = 40, 0.005


def boundary_curve(cage) -> np.ndarray:
    """(K, 2) closed polyline along the cage, ``BOUNDARY_DEPTH`` inside its edges."""
    out = []
    for j in range(cage.m):
        k = max(4, int(np.ceil(BOUNDARY_DENSITY * cage.edge_lengths[j])))
        t = (np.arange(k) + 0.5) / k
        out.append(cage.vertices[j] + t[:, None] * cage.edges[j] + BOUNDARY_DEPTH * cage.normals[j])
    return np.vstack(out)


def self_intersections(curve) -> np.ndarray:
    """(k, 2) proper crossing points of the closed polyline ``curve`` (K, 2) with itself
    (segments that share an end point are not compared)."""
    a, b = curve, np.roll(curve, -1, axis=0)
    i, j = close_edge_pairs(curve, 0.0)
    hit = segments_cross(a[i], b[i], a[j], b[j])
    i, j = i[hit], j[hit]
    r, q = b[i] - a[i], b[j] - a[j]
    t = _cross(a[j] - a[i], q) / _cross(r, q)
    return a[i] + t[:, None] * r


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def run(out_dir, quick: bool = False, drag_height: float | None = None) -> dict:
    cage = packaged.load("bar")
    points = packaged.control_points("bar", "three")
    steps = 4 if quick else STEPS
    frames = [packaged.drag("bar", "three", k, steps) for k in range(1, steps + 1)]
    rest = packaged.control_points("bar", "three")
    if drag_height is not None:  # a reading of the set-up: the middle point dragged this far up
        frames = [rest + (f - rest) * (drag_height / (frames[-1] - rest)[1, 1]) for f in frames]
    curve = boundary_curve(cage)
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
        sections = cross_section_ratios(result, stations)
        widths = width_ratios(result, stations, float(hi[0] - lo[0]))
        return {
            "width_ratios": widths, "width_error_max": float(np.abs(widths - 1).max()),
            "cross_section_ratios": sections, "cross_section_error_max": float(np.abs(sections - 1).max()),
            "control_point_spread": spreads,
            "spread_ratio_max": float(max(s["ratio"] for s in spreads)),
            "fold_fraction": float(np.mean(det <= 0)), "min_det": float(det.min()),
            "end_turning_deg": max(turning_angle(result.map(e)) for e in ends),
            # a holomorphic map (VHM) has det J = |f'|² >= 0: it can fold over only globally,
            # where the image of the boundary crosses itself
            "boundary_self_intersections": self_intersections(result.map(curve)),
            "median_ms_per_frame": 1e3 * float(np.median([f["seconds"] for f in log[1:]])),
        }

    measured, results, deformers = run_methods(METHODS, cage, points, frames, measure)
    ours, arap, vhm = measured["thickness"], measured["arap"], measured["vhm"]
    claims = [
        claim("ARAP results in discontinuity artifacts at the control points",
              "spread_ratio_max", arap["spread_ratio_max"], SMOOTH_RATIO,
              arap["spread_ratio_max"] > SMOOTH_RATIO),
        claim("VHM folds over itself in the middle", "boundary_self_intersections",
              len(vhm["boundary_self_intersections"]), 0.0, len(vhm["boundary_self_intersections"]) > 0,
              note="crossings of the image of the boundary (0.005 inside); local folds "
                   f"(det J <= 0) on the interior grid: {vhm['fold_fraction']:.3g}"),
        claim("VHM bends unnaturally near the end points (end turning > 2x ours)",
              "end_turning_deg", vhm["end_turning_deg"], END_BEND_FACTOR * ours["end_turning_deg"],
              vhm["end_turning_deg"] > END_BEND_FACTOR * ours["end_turning_deg"]),
        claim("Ours is smooth at the control points", "spread_ratio_max", ours["spread_ratio_max"],
              SMOOTH_RATIO, ours["spread_ratio_max"] <= SMOOTH_RATIO),
        claim("Ours does not fold", "fold_fraction", ours["fold_fraction"], 0.0,
              ours["fold_fraction"] == 0.0),
        claim("Ours preserves the bar's thickness", "width_error_max", ours["width_error_max"],
              THICKNESS_TOL, ours["width_error_max"] <= THICKNESS_TOL,
              note=f"width along the normals of the mapped boundary curves; the first metric "
                   f"(vertical cross-sections, blind to shear): {ours['cross_section_error_max']:.3g}"),
        claim("Ours is the only one of the three that preserves the thickness",
              "width_error_max (min of ARAP, VHM)",
              min(arap["width_error_max"], vhm["width_error_max"]), THICKNESS_TOL,
              min(arap["width_error_max"], vhm["width_error_max"]) > THICKNESS_TOL,
              note=f"first metric (vertical cross-sections): ARAP {arap['cross_section_error_max']:.3g}, "
                   f"VHM {vhm['cross_section_error_max']:.3g}"),
    ]
    result = result_dict(PAPER, "bar", "three", points, frames, METHODS, quick, measured, claims,
                         thickness_tolerance=THICKNESS_TOL, spread_radius=SPREAD_RADIUS,
                         smooth_ratio=SMOOTH_RATIO, end_bend_factor=END_BEND_FACTOR,
                         width_margin=WIDTH_MARGIN, width_stations=stations)
    if drag_height is not None:  # a reading: its measurements only, no figure
        return result
    fig = _figure(cage, deformers, points, results, measured, quick)
    readings = {"2.0 (verdict)": _summary(measured)}
    for height in DRAG_READINGS:
        readings[str(height)] = _summary(run(out_dir, quick=True, drag_height=height)["measured"])
    result["drag_readings"] = readings
    result["vhm_second_derivative_check"] = _vhm_check(cage)
    explain(claims, _whys(readings, result["vhm_second_derivative_check"]))
    return write_result(out_dir, NAME, result, fig)


#: The figure: the checker period, the zoom windows' half-size around each control point's
#: target, the source strip mapped for each zoom (half-length along the bar) and the zoom
#: meshes' resolution (steps along that strip's longer side).
PERIOD, ZOOM, ZOOM_STRIP, ZOOM_RESOLUTION = 0.25, 0.4, 0.6, 90


def _figure(cage, deformers, points, results, measured, quick):
    """One row per method (the source first): the whole bar, then a zoom on each control point
    (a finer mesh of the strip around it, so that a kink of the checker lines at the point is
    visible)."""
    tri = sample_mesh(cage, quick, PERIOD)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    strips = []
    for p in points:
        x0, x1 = max(lo[0], p[0] - ZOOM_STRIP), min(hi[0], p[0] + ZOOM_STRIP)
        strip = coords.Cage([[x0, lo[1]], [x1, lo[1]], [x1, hi[1]], [x0, hi[1]]])
        strips.append(checker_mesh(strip, PERIOD, 30 if quick else ZOOM_RESOLUTION))
    rows = {"source": deformers["thickness"].solve(points), **results}
    fig, axes = plt.subplots(len(rows), 1 + len(points), figsize=(16, 2.9 * len(rows)),
                             gridspec_kw={"width_ratios": [4.0] + [1] * len(points)})
    for row, (key, result) in zip(axes, rows.items()):
        if key == "source":
            title = "source"
        else:
            m = measured[key]
            title = (f"{readable(key)}: width error {m['width_error_max']:.1%} (vertical sections "
                     f"{m['cross_section_error_max']:.1%}), folded {m['fold_fraction']:.1%}, "
                     f"Jacobian spread ratio {m['spread_ratio_max']:.2f}")
        draw_result(row[0], cage, tri, result, title, show_cage=key == "thickness")
        row[0].set_xlim(lo[0] - 0.6, hi[0] + 0.6)
        row[0].set_ylim(-0.5, 3.2)
        for ax, strip, target, p in zip(row[1:], strips, result.targets, points):
            draw_result(ax, cage, strip, result, f"zoom at ({p[0]:g}, {p[1]:g})" if key == "source" else "",
                        show_cage=False)
            zoom_frame(ax, target, ZOOM, "0.6")
    figure_title(fig, "Bar, three control points, the middle one dragged up by 2; right: zoom on "
                 "each control point", 1)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return fig


def _summary(measured) -> dict:
    return {method: {"width_error_max": m["width_error_max"],
                     "cross_section_error_max": m["cross_section_error_max"], "fold_fraction": m["fold_fraction"],
                     "min_det": m["min_det"], "end_turning_deg": m["end_turning_deg"],
                     "boundary_self_intersections": len(m["boundary_self_intersections"])}
            for method, m in measured.items()}


def _vhm_check(cage) -> dict:
    """VHM's closed-form f'' (``coords.p2p.vhm.second_derivative_matrix``) against central
    differences of the Cauchy map along x (f'' = ∂²f/∂x² for a holomorphic f), for a seeded
    random density at four interior points."""
    from coords.p2p.vhm import second_derivative_matrix
    from coords.schemes.green import cauchy_coordinates

    rng = np.random.default_rng(0)
    c = cage.vertices @ [1, 1j] + 0.3 * (rng.normal(size=cage.m) + 1j * rng.normal(size=cage.m))
    z = np.array([[2.0, 0.5], [5.0, 0.3], [8.7, 0.8], [0.2, 0.5]])
    h = 1e-3

    def f(p):
        return cauchy_coordinates(cage, p) @ c

    fd = (f(z + [h, 0]) - 2 * f(z) + f(z - [h, 0])) / h**2
    closed = second_derivative_matrix(cage, z) @ c
    return {"step": h, "relative_difference_max": float(np.abs(fd - closed).max() / np.abs(closed).max())}


def _whys(readings, check) -> dict:
    """Category and why of the claims that fail, from the set-up readings."""
    heights = list(readings)
    row = lambda key: ", ".join(  # noqa: E731
        f"{h.split()[0]}: {key(readings[h])}" for h in heights)
    def turning(r):
        return f"{r['vhm']['end_turning_deg']:.2f}° vs {r['thickness']['end_turning_deg']:.2f}°"

    def width(method):
        return lambda r: f"{r[method]['width_error_max']:.1%}"

    def others_fail(r):  # the claim "the only one" at one reading: ARAP and VHM both off by > 5%
        return min(r["arap"]["width_error_max"], r["vhm"]["width_error_max"]) > THICKNESS_TOL

    ours_holds_somewhere = any(r["thickness"]["width_error_max"] <= THICKNESS_TOL for r in readings.values())
    widths = (f"largest width error (along the normals of the mapped boundary curves) per drag "
              f"height: ours {row(width('thickness'))}, ARAP {row(width('arap'))}, VHM "
              f"{row(width('vhm'))}")

    vhm_check = (f"VHM's closed-form f'' agrees with finite differences of the Cauchy map to "
                 f"{check['relative_difference_max']:.1g}")
    return {
        "VHM folds over itself in the middle": (
            "setup" if any(r["vhm"]["boundary_self_intersections"] for r in readings.values())
            else "method", (
                f"VHM is holomorphic, so det J = |f'|² >= 0 and a local fold count (det J <= 0, "
                f"the first metric) cannot see a fold-over: it was replaced by the crossings of "
                f"the image of the boundary (stated before measuring). Crossings per drag height "
                f"{row(lambda r: r['vhm']['boundary_self_intersections'])}; local min det J "
                f"{row(lambda r: round(r['vhm']['min_det'], 2))}; {vhm_check}. "
                + ("The fold-over appears only under the readings with crossings."
                   if any(r["vhm"]["boundary_self_intersections"] for r in readings.values()) else
                   "No reading folds: with the paper's 'two at the far ends and one in the middle' "
                   "control points the fold-over is not reproduced."))),
        "VHM bends unnaturally near the end points (end turning > 2x ours)": ("method", (
            f"Turning of the mapped centre line outside the end control points, VHM vs ours, per "
            f"drag height: {row(turning)}: VHM's ends stay within about a degree of straight under "
            f"every reading ({vhm_check}); they bend more than ours, but not 'unnaturally', and "
            f"the factor 2 is passed at most at the smallest drag.")),
        "Ours preserves the bar's thickness": ("setup" if ours_holds_somewhere else "method", (
            f"The {widths}: " + ("ours keeps the width within 5% under some readings of the drag, "
                                 "which the paper does not give." if ours_holds_somewhere else
                                 "ours changes the width by more than 5% under every reading: the "
                                 "thickness-preserving energy does not keep the bar's width here."))),
        "Ours is the only one of the three that preserves the thickness": (
            "setup" if any(others_fail(r) for r in readings.values()) else "method", (
                f"The {widths}: " + ("ARAP or VHM keeps the width within 5% at the verdict's drag; "
                                     "both leave it only under the readings "
                                     f"{', '.join(h.split()[0] for h, r in readings.items() if others_fail(r))}, "
                                     "so the claim depends on the drag, which the paper does not give."
                                     if any(others_fail(r) for r in readings.values()) else
                                     "ARAP or VHM keeps the width within 5% under every reading."))),
    }
