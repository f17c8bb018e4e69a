"""Paper Fig. 11: the snake deformed by the thickness-preserving biharmonic deformation and by
bounded biharmonic weights + linear blend skinning (BBW, Jacobson et al. 2011) with automatic
and with hand-set rotations.

Set-up (fixed before any outcome was seen): the packaged snake
(``coords.shapes.packaged.load("snake")``), set-up ``"fig11"`` (five control points on the
centre line at arc lengths 0.5, 2.5, 5.0, 7.5, 9.5 of 10), the scripted drag
``drag("snake", "fig11", k, STEPS)``: the centre line's heading blended from the S (bend 0)
to a gentle C (bend 1) at constant arc length, in ``STEPS`` warm-started frames (4 in quick
mode).  Methods:

* ``thickness`` (ours, ``biharmonic_bem`` at its defaults);
* ``bbw_lbs`` with ``rotations="auto"`` (the library's automatic rotation fit, defaults);
* ``bbw_lbs`` with hand-set rotations, scales 1 (:func:`hand_set_rotations`): the rotation of
  control point i at a frame of bend t is the change of the centre line's tangent angle at
  the control point's arc length s_i between rest and that frame, from the construction the
  drag uses (``coords.shapes.packaged.snake_heading``):
  ``θ_i(t) = snake_heading(s_i, bend=t) − snake_heading(s_i, bend=0)`` (the drag translates
  the control points as a set but does not rotate them, so this is the tangent's rotation).
  These are the same weights as the automatic variant (``with_rotations``), one direct solve
  per frame.

Metrics (module :mod:`coords.experiments._p2p` for the Jacobians, by central differences):

* area: ``area_ratio`` (mean det J) over uniform interior samples (``cage.sample_interior``,
  at least ``MARGIN`` inside the outline) of the whole shape and of the body band: the samples
  whose nearest centre-line point has arc length in [``BODY_FROM``, ``BODY_TO``] (the part of
  constant width 0.6, between the tail taper and the neck).  "Loses area severely": the body
  band's area ratio below ``SEVERE_AREA`` = 0.8 (fixed beforehand; the whole-shape ratio and
  the 5th percentile of det J over the whole shape are reported, not judged).
* body width: cross-sections normal to the rest centre line at ``WIDTH_STATIONS`` = 11 arc
  lengths evenly in [``BODY_FROM``, ``BODY_TO``], each from −``HALF_SECTION`` to
  +``HALF_SECTION`` (0.27 of the half-width 0.3) about the centre line, mapped; the length of
  the image over the rest length.  Width error: max |ratio − 1|.  "Ours preserves the body's
  width": error <= ``WIDTH_TOL`` = 5%.  "Hand-set BBW comes close to ours": its width error
  within 2× ours or within 0.05 of ours, i.e. <= max(2 e_ours, e_ours + 0.05).
* fold-over: fraction of the whole-shape samples with det J <= 0.

A second reading of the hand-set rotations (fixed before it was run; reported as
``measured.bbw_ours_rotations``, no claim): the rotations of our own map at the control points
in the last frame, blended in linearly over the frames.

Claims: BBW with automatic rotations loses area severely; BBW with hand-set rotations comes
close to ours (width); ours preserves the body's width; ours does not fold.  A solve that
raises ``NotConverged`` is recorded as the outcome (its claims do not hold).
"""

from __future__ import annotations

import numpy as np

import coords.p2p as p2p
from coords.shapes import packaged
from coords.compare.plotting import figure_title, plt
from ._common import claim, explain, write_result
from ._p2p import area_ratio, draw_result, jacobians, polyline_length, sample_mesh

NAME = "snake_bbw"
PAPER = ("Figure 11 compares our method with the Bounded Biharmonic Weights (BBW) method of "
         "Jacobson et al. BBW requires the additional user input of affine transformation per "
         "control point. In an attempt to automate this, Jacobson et al. proposed a heuristic to "
         "estimate rotation matrices from the position of control points. While this automatic "
         "method does not produce satisfying results for this particular deformation, manually "
         "tweaking the rotations and scale values results in a pleasing deformation comparable "
         "to our automatic thickness-preserving algorithm.")
SETUP = "fig11"
STEPS = 10
#: the methods, as labelled in the measurements and the figure
METHODS = ("thickness", "bbw_auto", "bbw_hand")
MARGIN = 0.02
BODY_FROM, BODY_TO = 2.0, 7.0
WIDTH_STATIONS = 11
HALF_SECTION = 0.27
SEVERE_AREA = 0.8
WIDTH_TOL = 0.05
CLOSE_FACTOR, CLOSE_ABS = 2.0, 0.05
#: dense centre-line samples for the nearest-point classification of the body band
_CENTRE_SAMPLES = 2001

#: Why the claims that fail here fail: claim text -> (category, why), attached to the
#: results by ``run`` (and by ``python -m experiments --explain NAME`` without a rerun).
#: Numbers from paper_figs/snake_bbw.json (``measured``).
WHY = {
    "BBW with automatic rotations does not produce satisfying results (loses area severely)": ("metric", (
        "The automatic rotations are our reading (coords.p2p.bbw_lbs rotations='auto': a "
        "weighted similarity fit per control point); the paper cites Jacobson et al.'s heuristic "
        "without giving it. With our reading BBW keeps the body's area (ratio 0.946, threshold "
        "0.8) but distorts its width by up to 21.1% (ours 4.9%): unsatisfying, but not by "
        "losing area: our parenthetical reading of 'not satisfying' (area) misses what goes "
        "wrong, the width, measured for every method from the start (width_error_max), is "
        "4.3x ours.")),
    "BBW with hand-set rotations comes close to ours (width error <= max(2x ours, ours + 0.05))": ("method", (
        "The paper's hand-set rotations are not given, so two readings were run: the tangent "
        "rotations of the drag's centre line at the control points (hand_set_rotations, the "
        "verdict) give BBW a width error of 27.1%, and the rotations of our own map at the "
        "control points (measured.bbw_ours_rotations, reported beside) 20.9%; the automatic fit "
        "gives 21.1%, ours 4.9% (threshold 9.85%). Whatever the rotations, BBW + LBS with these "
        "five handles changes the body's width by about a fifth (libigl's bbw weights; the "
        "handles and weights are the paper's Fig. 11 set-up as far as it is given), so 'comes "
        "close to ours' is not reproduced.")),
}


def hand_set_rotations(bend: float) -> np.ndarray:
    """(b,) hand-set rotations (radians): the change of the centre line's tangent angle at each
    control point's arc length from rest (bend 0) to ``bend``."""
    s = np.array(packaged.SNAKE_ARC_LENGTHS)
    return packaged.snake_heading(s, bend=bend) - packaged.snake_heading(s, bend=0.0)


def centre_frame(s: np.ndarray):
    """Rest centre-line points, unit tangents and left normals at arc lengths s."""
    c = packaged.centre_line(s, packaged.snake_heading)
    theta = packaged.snake_heading(s)
    return (c, np.column_stack([np.cos(theta), np.sin(theta)]),
            np.column_stack([-np.sin(theta), np.cos(theta)]))


def sections(count: int = 41) -> list[np.ndarray]:
    """The rest cross-sections of the body band (normal to the centre line), (count, 2) each."""
    out = []
    c, _, n = centre_frame(np.linspace(BODY_FROM, BODY_TO, WIDTH_STATIONS))
    t = np.linspace(-HALF_SECTION, HALF_SECTION, count)[:, None]
    for ci, ni in zip(c, n):
        out.append(ci + t * ni)
    return out


def regions(cage, count: int) -> dict[str, np.ndarray]:
    """Uniform interior samples of the whole shape and of the body band (see the docstring)."""
    pts = cage.sample_interior(count, seed=0)
    pts = pts[cage.boundary_distance(pts) >= MARGIN]
    s = np.linspace(0.0, packaged.SNAKE_LENGTH, _CENTRE_SAMPLES)
    c = packaged.centre_line(s, packaged.snake_heading)
    nearest = np.argmin(((pts[:, None, :] - c[None, :, :]) ** 2).sum(axis=-1), axis=1)
    arc = s[nearest]
    return {"whole": pts, "body": pts[(arc >= BODY_FROM) & (arc <= BODY_TO)]}


def run_method(method, cage, points, frames, steps, base_bbw):
    """(last result, log, failure or None); a failure is a dict with the NotConverged message,
    the frame (1-based) and the exception's last iterate."""
    result, log = None, []
    deformer = p2p.make("thickness", cage, points) if method == "thickness" else base_bbw
    for k, targets in enumerate(frames, start=1):
        try:
            if method == "bbw_hand":  # the rotations follow the frame's bend, a direct solve
                result = base_bbw.with_rotations(hand_set_rotations(k / steps)).solve(targets)
            else:
                result = deformer.solve(targets, warm_start=result)
        except p2p.NotConverged as error:
            return None, log, {"message": str(error), "frame": k, "last_iterate": error.result}
        log.append({"iterations": result.iterations, "residual": result.residual,
                    "seconds": result.seconds, "energy": result.energy})
    return result, log, None


def measure(result, cage, regions_, rest_sections) -> dict:
    det = np.linalg.det(jacobians(result, regions_["whole"], cage.diameter))
    ratios = np.array([polyline_length(result.map(sec)) / polyline_length(sec)
                       for sec in rest_sections])
    return {
        "area_ratio_whole": float(det.mean()),
        "area_ratio_body": area_ratio(result, regions_["body"], cage.diameter),
        "det_p05": float(np.percentile(det, 5)), "min_det": float(det.min()),
        "fold_fraction": float(np.mean(det <= 0)),
        "width_ratios": ratios, "width_error_max": float(np.abs(ratios - 1).max()),
        "residual": result.residual,
    }


def run(out_dir, quick: bool = False) -> dict:
    cage = packaged.load("snake")
    points = packaged.control_points("snake", SETUP)
    steps = 4 if quick else STEPS
    frames = [packaged.drag("snake", SETUP, k, steps) for k in range(1, steps + 1)]
    regions_ = regions(cage, 1500 if quick else 6000)
    rest_sections = sections()
    tri = sample_mesh(cage, quick, 0.25)
    base_bbw = p2p.make("bbw_lbs", cage, points, rotations="auto")
    measured, results = {}, {}
    for method in METHODS:
        result, log, failure = run_method(method, cage, points, frames, steps, base_bbw)
        results[method] = result if failure is None else failure["last_iterate"]
        if failure is not None:  # the outcome, recorded; the last iterate measured for the record
            measured[method] = {"failed": failure["message"], "failed_frame": failure["frame"],
                                "drag": log, "last_iterate": measure(
                                    failure["last_iterate"], cage, regions_, rest_sections)}
            continue
        measured[method] = measure(result, cage, regions_, rest_sections)
        measured[method].update(drag=log, median_ms_per_frame=1e3 * float(
            np.median([f["seconds"] for f in (log[1:] or log)])))
    measured["bbw_hand"]["rotations_deg"] = np.degrees(hand_set_rotations(1.0))
    if "failed" not in measured["thickness"]:
        # another reading of "set manually" (fixed before it was run; reported, no
        # claim): the rotations of our own map at the control points, blended in over the frames
        J = jacobians(results["thickness"], points, cage.diameter)
        ours_angles = np.arctan2(J[:, 1, 0] - J[:, 0, 1], J[:, 0, 0] + J[:, 1, 1])
        reading = None
        for k, targets in enumerate(frames, start=1):
            reading = base_bbw.with_rotations(ours_angles * k / steps).solve(targets)
        measured["bbw_ours_rotations"] = {**measure(reading, cage, regions_, rest_sections),
                                          "rotations_deg": np.degrees(ours_angles)}
    ours, auto, hand = measured["thickness"], measured["bbw_auto"], measured["bbw_hand"]
    nan = float("nan")

    def get(m, key):
        return m.get(key, nan)

    close = (max(CLOSE_FACTOR * ours["width_error_max"], ours["width_error_max"] + CLOSE_ABS)
             if "failed" not in ours else nan)
    claims = [
        claim("BBW with automatic rotations does not produce satisfying results (loses area "
              "severely)", "area_ratio_body (bbw_lbs, rotations='auto')",
              get(auto, "area_ratio_body"), SEVERE_AREA,
              "failed" not in auto and auto["area_ratio_body"] < SEVERE_AREA),
        claim("BBW with hand-set rotations comes close to ours (width error <= max(2x ours, "
              "ours + 0.05))", "width_error_max (bbw_lbs, hand-set)", get(hand, "width_error_max"),
              close, "failed" not in hand and "failed" not in ours
              and hand["width_error_max"] <= close),
        claim("Ours preserves the body's width (<= 5%)", "width_error_max",
              get(ours, "width_error_max"), WIDTH_TOL,
              "failed" not in ours and ours["width_error_max"] <= WIDTH_TOL),
        claim("Ours does not fold", "fold_fraction", get(ours, "fold_fraction"), 0.0,
              "failed" not in ours and ours["fold_fraction"] == 0.0),
    ]
    labels = {"thickness": "ours (thickness)", "bbw_auto": "BBW, automatic rotations",
              "bbw_hand": "BBW, hand-set rotations"}
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    axes = axes.ravel()
    rest_result = base_bbw.with_rotations(np.zeros(len(points))).solve(points)
    draw_result(axes[0], cage, tri, rest_result, "source", show_cage=False)
    for ax, method in zip(axes[1:], METHODS):
        m = measured[method]
        if "failed" in m:  # the last iterate, titled as such
            last = m["last_iterate"]
            draw_result(ax, cage, tri, results[method],
                        f"{labels[method]}: NotConverged at frame {m['failed_frame']}, last "
                        f"iterate:\nbody area x{last['area_ratio_body']:.2f}, width error "
                        f"{last['width_error_max']:.1%}, fold fraction "
                        f"{last['fold_fraction']:.1%}", show_cage=method == "thickness")
            continue
        draw_result(ax, cage, tri, results[method],
                    f"{labels[method]}: body area x{m['area_ratio_body']:.2f} (whole "
                    f"x{m['area_ratio_whole']:.2f})\nwidth error {m['width_error_max']:.1%}, "
                    f"fold fraction {m['fold_fraction']:.1%}", show_cage=method == "thickness")
    every = np.vstack([cage.vertices] + [results[m].target_vertices for m in METHODS
                                         if results[m] is not None
                                         and results[m].target_vertices is not None]
                      + [frames[-1]])
    lo, hi = every.min(axis=0) - 0.5, every.max(axis=0) + 0.5
    for ax in axes:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
    figure_title(fig, "Snake, S bent into a C at constant length: ours vs BBW", 11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    result = {
        "paper": PAPER,
        "parameters": {"shape": "snake", "setup": SETUP, "control_points": points,
                       "arc_lengths": packaged.SNAKE_ARC_LENGTHS, "targets": frames[-1],
                       "steps": steps, "methods": METHODS,
                       "hand_set_rule": "theta_i = snake_heading(s_i, bend) - "
                                        "snake_heading(s_i, 0), scales 1",
                       "hand_set_rotations_final_rad": hand_set_rotations(1.0),
                       "margin": MARGIN, "body_arc_lengths": (BODY_FROM, BODY_TO),
                       "width_stations": WIDTH_STATIONS, "half_section": HALF_SECTION,
                       "severe_area": SEVERE_AREA, "width_tolerance": WIDTH_TOL,
                       "close_factor": CLOSE_FACTOR, "close_abs": CLOSE_ABS,
                       "samples": {k: len(v) for k, v in regions_.items()},
                       "thickness_scheme": "biharmonic_bem (defaults)",
                       "bbw": "bbw_lbs defaults (vertices 2000, refit_rounds 10)",
                       "quick": quick},
        "measured": measured, "claims": explain(claims, WHY),
    }
    return write_result(out_dir, NAME, result, fig)
