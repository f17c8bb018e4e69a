"""Paper Fig. 7: the giraffe deformed by VHM (Cauchy coordinates) and by the thickness-preserving
biharmonic deformation, for three configurations of the control points.

Set-up (fixed before any outcome was seen): the packaged giraffe and its scripted drags
(``coords.shapes.packaged``), ``STEPS`` warm-started frames each:

* ``"fig7"`` (pulled apart): head 1.5 up and forward, tail tip 0.5 back; the neck and tail
  should lengthen;
* ``"fig9"`` (brought together): head 1.0 down the neck, feet 0.3 up, tail tip 0.5 out;
* ``"fig7_bend"``: ``"fig7"`` plus a control point in the middle of the neck moved 0.6 to the
  side, "the shortening effect is replaced with bending".

Methods ``vhm`` and ``thickness`` (one ``biharmonic_bem`` at its defaults shared by the three
configurations).  Metrics (parts of :mod:`coords.experiments._giraffe`):

* head and tail distortion: the largest |log area ratio| (mean det J) of the head and of the
  tail; "VHM results in artifacts at the head and tail": VHM's above twice ours in the
  pulled-apart and the brought-together configurations;
* lengths: centre-line length ratios of the neck and the tail; "handles shortening or
  elongation": in "fig7" both above 1 + ``LENGTH_TOL``; in "fig9" the neck below
  1 - ``LENGTH_TOL``;
* bending: turning angle of the mapped neck centre line; "correctly deals with bending":
  in "fig7_bend" at least ``BEND_DEG`` more than in "fig7".
"""

from __future__ import annotations

import numpy as np

import coords
import coords.p2p as p2p
from coords.shapes import packaged
from coords.compare.plotting import figure_title, plt, readable
from . import _giraffe as giraffe
from ._common import claim, write_result
from ._p2p import area_ratio, drag, draw_result, jacobians, polyline_length, sample_mesh, turning_angle

NAME = "giraffe_vhm"
PAPER = ("Figure 7: Comparison of the deformation of a giraffe using VHM and our thickness-preserving "
         "method for three different positions of the control points. Our method easily handles "
         "shortening or elongation of the giraffe's neck and tail, while VHM results in artifacts at "
         "the head and tail in an effort to preserve length. Note that our method correctly deals "
         "with bending when desired.")
SETUPS = ("fig7", "fig9", "fig7_bend")
METHODS = ("vhm", "thickness")
STEPS = 10
LENGTH_TOL = 0.03
ARTIFACT_FACTOR = 2.0
BEND_DEG = 10.0


def measure(result, cage, regions) -> dict:
    everywhere = np.vstack(list(regions.values()))
    det = np.linalg.det(jacobians(result, everywhere, cage.diameter))
    head = area_ratio(result, regions["head"], cage.diameter)
    tail = area_ratio(result, regions["tail"], cage.diameter)
    neck = result.map(giraffe.neck())
    return {
        "head_area_ratio": head, "tail_area_ratio": tail,
        "head_tail_distortion": float(max(abs(np.log(max(head, 1e-12))), abs(np.log(max(tail, 1e-12))))),
        "neck_length_ratio": polyline_length(neck) / polyline_length(giraffe.neck()),
        "tail_length_ratio": polyline_length(result.map(giraffe.tail())) / polyline_length(giraffe.tail()),
        "neck_turning_deg": turning_angle(neck),
        # measured, not claimed: where the map folds (det J <= 0) over the parts' samples
        "fold_fraction": float(np.mean(det <= 0)), "min_det": float(det.min()),
    }


def run(out_dir, quick: bool = False) -> dict:
    cage = packaged.load("giraffe")
    scheme = coords.make("biharmonic_bem", cage)
    steps = 4 if quick else STEPS
    regions = giraffe.regions(cage, 1500 if quick else 6000)
    tri = sample_mesh(cage, quick, 0.3)
    measured, results = {}, {}
    for setup in SETUPS:
        points = packaged.control_points("giraffe", setup)
        frames = [packaged.drag("giraffe", setup, k, steps) for k in range(1, steps + 1)]
        for method in METHODS:
            options = {"scheme": scheme} if method == "thickness" else {}
            result, log = drag(p2p.make(method, cage, points, **options), frames)
            results[setup, method] = result
            measured.setdefault(setup, {})[method] = {**measure(result, cage, regions),
                                                      "residual": result.residual, "drag": log}
    claims = []
    for setup, words in (("fig7", "pulled apart"), ("fig9", "brought together")):
        vhm, ours = measured[setup]["vhm"], measured[setup]["thickness"]
        claims.append(claim(
            f"VHM results in artifacts at the head and tail ({words}): distortion > 2x ours",
            "head_tail_distortion (max abs log area ratio)", vhm["head_tail_distortion"],
            ARTIFACT_FACTOR * ours["head_tail_distortion"],
            vhm["head_tail_distortion"] > ARTIFACT_FACTOR * ours["head_tail_distortion"]))
    apart, together = measured["fig7"]["thickness"], measured["fig9"]["thickness"]
    bent = measured["fig7_bend"]["thickness"]
    claims += [
        claim("Ours elongates the neck when the head is pulled away", "neck_length_ratio",
              apart["neck_length_ratio"], 1 + LENGTH_TOL, apart["neck_length_ratio"] > 1 + LENGTH_TOL),
        claim("Ours elongates the tail when its tip is pulled away", "tail_length_ratio",
              apart["tail_length_ratio"], 1 + LENGTH_TOL, apart["tail_length_ratio"] > 1 + LENGTH_TOL),
        claim("Ours shortens the neck when the head is brought closer", "neck_length_ratio",
              together["neck_length_ratio"], 1 - LENGTH_TOL,
              together["neck_length_ratio"] < 1 - LENGTH_TOL),
        claim("Ours bends the neck when a mid-neck point is moved to the side",
              "neck_turning_deg (fig7_bend) - neck_turning_deg (fig7)",
              bent["neck_turning_deg"] - apart["neck_turning_deg"], BEND_DEG,
              bent["neck_turning_deg"] - apart["neck_turning_deg"] >= BEND_DEG),
    ]
    fig, axes = plt.subplots(len(METHODS), len(SETUPS), figsize=(4.3 * len(SETUPS), 4.8 * len(METHODS)))
    for col, setup in enumerate(SETUPS):
        for row, method in enumerate(METHODS):
            m = measured[setup][method]
            draw_result(axes[row, col], cage, tri, results[setup, method],
                        f"{readable(method)}, {readable(setup)}\nneck x{m['neck_length_ratio']:.2f}, tail "
                        f"x{m['tail_length_ratio']:.2f}\nhead area x{m['head_area_ratio']:.2f}, tail "
                        f"area x{m['tail_area_ratio']:.2f}, folded {m['fold_fraction']:.1%}", show_cage=False)
            axes[row, col].set_xlim(-1.5, 7.5)
            axes[row, col].set_ylim(-0.3, 7.3)
    figure_title(fig, "Giraffe: VHM (top) and ours, thickness-preserving (bottom), three configurations", 7)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    result = {
        "paper": PAPER,
        "parameters": {"shape": "giraffe", "setups": SETUPS, "steps": steps, "methods": METHODS,
                       "control_points": {s: packaged.control_points("giraffe", s) for s in SETUPS},
                       "targets": {s: packaged.drag("giraffe", s, steps, steps) for s in SETUPS},
                       "length_tolerance": LENGTH_TOL, "artifact_factor": ARTIFACT_FACTOR,
                       "bend_deg": BEND_DEG, "thickness_scheme": "biharmonic_bem (defaults)",
                       "quick": quick},
        "measured": measured, "claims": claims,
    }
    return write_result(out_dir, NAME, result, fig)
