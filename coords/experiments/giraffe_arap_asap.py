"""Paper Fig. 9: the giraffe deformed by ARAP, ASAP and the thickness-preserving biharmonic
deformation with identical positional constraints.

Set-up (fixed before any outcome was seen; the paper's words "a configuration that suggests
that the giraffe's neck and legs should shorten"): the packaged giraffe, set-up ``"fig9"``
(head, four feet, tail tip), the scripted drag ``drag("giraffe", "fig9", ...)``: the head 1.0
down the neck toward the body, the feet 0.3 up, the tail tip 0.5 out along the tail, in
``STEPS`` warm-started frames.  Methods ``arap``, ``asap`` (libigl) and ``thickness``
(``biharmonic_bem`` at its defaults).

Metrics (parts of :mod:`coords.experiments._giraffe`):

* bending: turning angle (degrees) of the mapped centre lines of the neck and of each leg; a
  part "bends" when its largest turning exceeds ``BEND_DEG``;
* size: area ratio (mean det J) of the head, the tail and the legs; ASAP "reduces
  dramatically" a part when its ratio is below ``SHRINK``;
* length: centre-line length ratio of the neck, the legs (mean) and the tail; "shortens"
  below 1 - ``LENGTH_TOL``, "extends" above 1 + ``LENGTH_TOL``.
"""

from __future__ import annotations

import numpy as np

from coords.shapes import packaged
from coords.compare.plotting import plt, readable
from . import _giraffe as giraffe
from ._common import claim, explain, write_result
from ._p2p import (area_ratio, draw_panels, polyline_length, result_dict, run_methods, sample_mesh,
                   turning_angle)

NAME = "giraffe_arap_asap"
PAPER = ("Figure 9: Deformation of a giraffe by different algorithms using identical positional "
         "constraints. ARAP bends the neck and legs in order to accommodate the user constraints. "
         "ASAP reduces dramatically the overall size of head, tail and legs, creating unnatural "
         "effect. Thickness-preserving biharmonic deformation simply shortens the neck and legs "
         "and extends the length of the tail as expected.")
METHODS = ("arap", "asap", "thickness")
SETUP = "fig9"
STEPS = 10
BEND_DEG = 10.0
SHRINK = 0.7
LENGTH_TOL = 0.03

#: Why the claims that fail here fail: claim text -> (category, why), attached to the
#: results by ``run`` (and by ``python -m experiments --explain NAME`` without a rerun).
#: Numbers from paper_figs/giraffe_arap_asap.json (``measured.asap``).
WHY = {
    "ASAP reduces dramatically the size of head, tail and legs": ("method", (
        "ASAP keeps every part close to a similarity, so a part's area ratio is its length ratio "
        "squared: legs length 0.818 -> area 0.670 (0.818² = 0.669), tail length 1.092 -> area "
        "1.193 (1.092² = 1.193), head area 0.727. The configuration extends the tail (the "
        "paper's own caption has ours 'extend the tail', and the claim 'Ours extends the tail' "
        "holds here), so a similarity-preserving map must grow the tail's area: ASAP shrinks the "
        "head by 27% and the legs by 33%, but cannot shrink an extended tail. The claim's "
        "'head, tail and legs' is inconsistent with the figure's own configuration.")),
}


def part_metrics(result, cage, regions) -> dict:
    legs = giraffe.legs()
    images = {"neck": result.map(giraffe.neck()), "tail": result.map(giraffe.tail()),
              "legs": [result.map(leg) for leg in legs]}
    return {
        "neck_turning_deg": turning_angle(images["neck"]),
        "leg_turning_deg": [turning_angle(leg) for leg in images["legs"]],
        "neck_length_ratio": polyline_length(images["neck"]) / polyline_length(giraffe.neck()),
        "leg_length_ratio": float(np.mean([polyline_length(a) / polyline_length(b)
                                           for a, b in zip(images["legs"], legs)])),
        "tail_length_ratio": polyline_length(images["tail"]) / polyline_length(giraffe.tail()),
        "area_ratio": {k: area_ratio(result, v, cage.diameter) for k, v in regions.items()},
    }


def run(out_dir, quick: bool = False) -> dict:
    cage = packaged.load("giraffe")
    points = packaged.control_points("giraffe", SETUP)
    steps = 4 if quick else STEPS
    frames = [packaged.drag("giraffe", SETUP, k, steps) for k in range(1, steps + 1)]
    regions = giraffe.regions(cage, 1500 if quick else 6000)
    tri = sample_mesh(cage, quick, 0.3)
    measured, results, deformers = run_methods(
        METHODS, cage, points, frames, lambda result, log: part_metrics(result, cage, regions))
    arap, asap, ours = measured["arap"], measured["asap"], measured["thickness"]

    def bend(m):
        return max(m["neck_turning_deg"], max(m["leg_turning_deg"]))

    def largest(m):
        return max(m["area_ratio"][k] for k in ("head", "tail", "legs"))

    def smallest(m):
        return min(m["area_ratio"][k] for k in ("head", "tail", "legs"))

    claims = [
        claim("ARAP bends the neck and legs", "largest centre-line turning (deg)", bend(arap),
              BEND_DEG, bend(arap) > BEND_DEG),
        claim("ASAP reduces dramatically the size of head, tail and legs",
              "largest area ratio of head, tail, legs", largest(asap), SHRINK,
              largest(asap) < SHRINK),
        claim("Ours shortens the neck", "neck_length_ratio", ours["neck_length_ratio"],
              1 - LENGTH_TOL, ours["neck_length_ratio"] < 1 - LENGTH_TOL),
        claim("Ours shortens the legs", "leg_length_ratio", ours["leg_length_ratio"],
              1 - LENGTH_TOL, ours["leg_length_ratio"] < 1 - LENGTH_TOL),
        claim("Ours extends the tail", "tail_length_ratio", ours["tail_length_ratio"],
              1 + LENGTH_TOL, ours["tail_length_ratio"] > 1 + LENGTH_TOL),
        claim("Ours does not bend the neck and legs ('simply shortens')",
              "largest centre-line turning (deg)", bend(ours), BEND_DEG, bend(ours) <= BEND_DEG),
        claim("Ours keeps the size of head, tail and legs (area ratio >= 0.7)",
              "smallest area ratio of head, tail, legs", smallest(ours), SHRINK,
              smallest(ours) >= SHRINK),
    ]
    fig, axes = plt.subplots(1, len(METHODS) + 1, figsize=(4.2 * (len(METHODS) + 1), 4.8))
    titles = {method: f"{readable(method)}: neck x{m['neck_length_ratio']:.2f}, legs x{m['leg_length_ratio']:.2f}, "
                      f"tail x{m['tail_length_ratio']:.2f}\nhead area x{m['area_ratio']['head']:.2f}, "
                      f"largest bend {bend(m):.0f}°" for method, m in measured.items()}
    draw_panels(axes, cage, tri, deformers, points, results, titles, (-1.2, 6.6), (-0.3, 6.3),
                "Giraffe, identical constraints: neck and legs should shorten", 9, top=0.93)
    explain(claims, WHY)
    result = result_dict(PAPER, "giraffe", SETUP, points, frames, METHODS, quick, measured, claims,
                         bend_deg=BEND_DEG, shrink=SHRINK, length_tolerance=LENGTH_TOL,
                         parts={"neck": giraffe.NECK, "tail": giraffe.TAIL, "leg_x": giraffe.LEG_X})
    return write_result(out_dir, NAME, result, fig)
