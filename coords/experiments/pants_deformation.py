"""Paper Fig. 2: the 'pants' deformed by Cauchy/Green, mean value, harmonic, Hermite mean value
and biharmonic coordinates with the same target.

Set-up (fixed before any outcome was seen): the pants cage of ``coords.shapes.pants`` (a waist
[0, 2] x [1.2, 2] and two legs with a notch between them; 8 vertices).  Target, following the
paper's figure (the legs spread apart): each leg's two foot vertices are rotated rigidly by
``SPREAD`` = 30° outward (the left leg clockwise, the right one counter-clockwise) about the
leg's hip point at the crotch height y = 1.2 (x = 0.45 for the left leg, the middle of
[0, 0.9]; x = 1.55 for the right one); the waist and the crotch vertices stay.  Maps:

* Cauchy/Green: ``green`` with its own normal data ``deformation_data(cage, target)`` (Green
  coordinates' d_k = s_k n'_k, s_k = |e'_k|/|e_k|; the Cauchy-coordinates map);
* mean value: ``mean_value``;  harmonic: ``harmonic_bem``;
* Hermite mean value: ``hermite_mean_value`` with d_j = n̂'_j (Sec. 5.1, the biharmonic's d);
* biharmonic: ``biharmonic_bem`` with d_j = n̂'_j (``orthogonal_derivatives``).
Both BEM schemes at their defaults in both formulations (``consistent`` and the paper's recipe
``paper``), one set of claims each.

Metrics and thresholds (fixed before any outcome was seen):

* boundary miss: the boundary is sampled (every vertex and ``BOUNDARY_PER_EDGE`` equally spaced
  points inside every edge); the largest distance of its images from the target polygon's
  boundary, divided by the target's diameter (largest vertex-vertex distance).  'Misses the
  boundary': > 1%; 'on the target boundary': <= 1e-3.
* boundary shear: ``coords.compare.metrics.boundary_shear`` via ``_measure.edge_shear`` (angle between J n_j and the target normal
  2% of the edge length inside each edge), 'shears' > 5°, 'small shear' <= 5°.
* fold-over / overlap: fraction of interior measurement samples with det J <= 0 and fraction
  of inverted measurement triangles; 'severe artifacts' / 'non-bijective' when either is > 0,
  'no fold' when both are 0.
* repelling (MVC): negative mean value coordinates in the legs (min α over the measurement
  samples with y < 1.2 below 0) and the image leaving the target cage
  (``spill_fraction`` of the images of the interior measurement samples > 0; the boundary
  samples are left out: their images lie on the target boundary up to rounding, which the
  containment test may count either way).
* Cauchy is angle preserving: max σ_max/σ_min of the analytic Jacobian over the interior
  samples <= 1 + 1e-6.
The measurement samples (``_measure.measurement_sample``: grid-cell centres one step inside,
boundary samples, their Delaunay triangles) are apart from the texture mesh of the pictures.
Quick mode uses coarser samples and texture mesh (40 instead of 100 points along the longer
side) and fewer boundary samples; the claims are the same.

Set-up readings (fixed before they were run): the spread is not in the paper; a full
run also runs quick-size versions at ``SPREAD_READINGS`` (``spread_readings`` in the JSON), and
the failing claims carry a category and why (``_whys``).
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.deform import cage_map, orthogonal_derivatives
from coords.schemes.green import deformation_data
from coords.compare import metrics
from coords.compare.plotting import checker_mesh, plt
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, explain, labelled, write_result
from ._measure import (SHEAR_DEG, draw_maps, edge_shear, measurement_sample, polygon_diameter,
                       shear_claim)

NAME = "pants_deformation"
PAPER = ("Figure 2: Deformation of the \"Pants\" shape (top-left). Cauchy coordinates produce "
         "angle-preserving deformation but miss the boundary. Negative values of the mean-value "
         "coordinates cause a repelling artifact between the \"legs\". Harmonic coordinates overcome "
         "this problem, but result in shear on the boundary. Hermite mean-value provides the ability "
         "to specify boundary derivatives but result in severe artifacts due to the concavity of the "
         "shape. Biharmonic coordinates generate a good compromise with full control over boundary "
         "behavior.")
SPREAD = np.radians(30.0)
HIP_Y = 1.2
HIPS = {"left": (np.array([0.45, HIP_Y]), (0, 1), -1.0), "right": (np.array([1.55, HIP_Y]), (4, 5), 1.0)}
MISS_REL = 0.01
ON_BOUNDARY_REL = 1e-3
CONFORMAL_TOL = 1e-6


def rotate(points, pivot, angle):
    c, s = np.cos(angle), np.sin(angle)
    rel = np.asarray(points, float) - pivot
    return pivot + rel @ np.array([[c, s], [-s, c]])


#: Readings of the set-up (fixed before they were run): the paper's figure spreads the
#: legs by an unstated angle; besides the verdict's 30°, quick-size runs at these (degrees).
SPREAD_READINGS = (45.0, 60.0)


def pants_target(source: np.ndarray, spread: float = SPREAD) -> np.ndarray:
    target = source.copy()
    for pivot, rows, sign in HIPS.values():
        target[list(rows)] = rotate(source[list(rows)], pivot, sign * spread)
    return target


def boundary_miss(scheme, cage, target, d, per_edge: int) -> float:
    """Largest distance of the mapped boundary samples from the target boundary / its diameter."""
    on, _, _ = cage.boundary_points(per_edge, include_vertices=True)
    image = cage_map(scheme, on, target, d, derivatives=0).image
    return float(coords.Cage(target).boundary_distance(image).max() / polygon_diameter(target))


def run(out_dir, quick: bool = False, spread_deg: float | None = None) -> dict:
    source = shapes.pants()
    cage = coords.Cage(source)
    target = pants_target(source, SPREAD if spread_deg is None else np.radians(spread_deg))
    per_edge = 8 if quick else 24
    sample = measurement_sample(cage, 40 if quick else 100)
    mpts, inside = sample.points, sample.interior
    interior = mpts[inside]
    tri = checker_mesh(cage, 0.2, 40 if quick else 100)  # for the pictures only
    pts = tri.points
    d_orth = orthogonal_derivatives(cage, target)

    pictures = {}

    def evaluate(scheme, d, key):
        """Measurements of one map (on the measurement samples), its image of the samples; the
        image of the texture mesh goes into ``pictures[key]``."""
        pictures[key] = cage_map(scheme, pts, target, d, derivatives=0).image
        full = cage_map(scheme, mpts, target, d, derivatives=0)
        inner = cage_map(scheme, interior, target, d, derivatives=1)
        shear = edge_shear(scheme, target, d)
        out = {
            "boundary_miss_rel": boundary_miss(scheme, cage, target, d, per_edge),
            "boundary_shear_deg_max": float(shear.max()), "boundary_shear_deg": shear,
            **metrics.fold_over(inner.jacobian),
            "inverted_triangles": metrics.self_overlap(full.image, sample.triangles),
            # triangles with an interior vertex (three boundary vertices: no fold to see)
            "inverted_triangles_off_boundary": metrics.self_overlap(
                full.image, sample.triangles[inside[sample.triangles].any(axis=1)]),
            "spill_fraction": metrics.spill_fraction(full.image[inside], target),
            "conformal_distortion": metrics.conformal_distortion(inner.jacobian),
        }
        out["non_bijective_fraction"] = max(out["fold_fraction"], out["inverted_triangles"])
        return out, full.image

    measured, images, settings = {}, {}, {}
    green = coords.make("green", cage)
    _, d_green = deformation_data(cage, target)
    measured["cauchy_green"], images["cauchy_green"] = evaluate(green, d_green, "cauchy_green")
    mvc = coords.make("mean_value", cage)
    measured["mean_value"], images["mean_value"] = evaluate(mvc, None, "mean_value")
    legs = mpts[:, 1] < HIP_Y
    measured["mean_value"]["min_alpha_legs"] = float(mvc(mpts[legs]).alpha.min())
    hmv = coords.make("hermite_mean_value", cage)
    measured["hermite_mean_value"], images["hermite_mean_value"] = evaluate(hmv, d_orth, "hermite_mean_value")
    for formulation in FORMULATIONS:
        harmonic = bem("harmonic_bem", cage, formulation)
        biharmonic = bem("biharmonic_bem", cage, formulation)
        settings[formulation] = bem_settings(biharmonic)
        key_h, key_b = f"harmonic_{formulation}", f"biharmonic_{formulation}"
        measured[key_h], images[key_h] = evaluate(harmonic, None, key_h)
        measured[key_b], images[key_b] = evaluate(biharmonic, d_orth, key_b)

    # secondary, added after the outcomes were seen (no claim): how far MVC pushes the leg
    # points near the gap away from it, relative to the harmonic map (no negative values)
    near_gap = inside & legs & (np.abs(mpts[:, 0] - 1.0) < 0.45)
    away = np.where(mpts[near_gap, 0] < 1.0, -1.0, 1.0)
    push = (images["mean_value"][near_gap, 0] - images["harmonic_consistent"][near_gap, 0]) * away
    measured["mean_value"]["push_from_gap_vs_harmonic"] = {"mean": float(push.mean()),
                                                           "max": float(push.max()),
                                                           "samples": int(near_gap.sum())}
    c, mv, hm = measured["cauchy_green"], measured["mean_value"], measured["hermite_mean_value"]
    claims = [
        claim("Cauchy coordinates miss the boundary", "boundary_miss_rel", c["boundary_miss_rel"],
              MISS_REL, c["boundary_miss_rel"] > MISS_REL,
              note="max distance of mapped boundary samples from the target boundary / target diameter"),
        claim("Cauchy coordinates produce an angle-preserving deformation", "conformal_distortion_max",
              c["conformal_distortion"]["max"], 1 + CONFORMAL_TOL,
              c["conformal_distortion"]["max"] <= 1 + CONFORMAL_TOL,
              note="sigma_max / sigma_min of the analytic Jacobian at interior samples"),
        claim("Mean value coordinates are negative in the legs", "min_alpha_legs", mv["min_alpha_legs"],
              0.0, mv["min_alpha_legs"] < 0.0, note="measurement samples with y < 1.2"),
        claim("Negative mean value coordinates repel the legs: the image leaves the target cage",
              "spill_fraction", mv["spill_fraction"], 0.0, mv["spill_fraction"] > 0.0,
              note="fraction of mapped interior measurement samples outside the target cage"),
        claim("Hermite mean value shows severe artifacts from the concavity (folds or overlaps)",
              "non_bijective_fraction", hm["non_bijective_fraction"], 0.0, hm["non_bijective_fraction"] > 0.0,
              note="max of fold_fraction (interior samples) and inverted_triangles (measurement triangles)"),
    ]
    for formulation in FORMULATIONS:
        h, b = measured[f"harmonic_{formulation}"], measured[f"biharmonic_{formulation}"]

        def lab(text):
            return labelled(text, formulation)

        claims += [
            shear_claim(lab("Harmonic coordinates shear on the boundary"), h, shears=True),
            claim(lab("Biharmonic (s_j = 1) stays on the target boundary"), "boundary_miss_rel",
                  b["boundary_miss_rel"], ON_BOUNDARY_REL, b["boundary_miss_rel"] <= ON_BOUNDARY_REL),
            shear_claim(lab("Biharmonic (s_j = 1) has small boundary shear"), b, shears=False),
            claim(lab("Biharmonic (s_j = 1) does not fold (on the sample)"), "non_bijective_fraction",
                  b["non_bijective_fraction"], 0.0, b["non_bijective_fraction"] == 0.0,
                  note="max of fold_fraction (interior samples) and inverted_triangles (measurement triangles)"),
        ]

    names = {"cauchy_green": "Cauchy / Green", "mean_value": "mean value",
             "hermite_mean_value": "Hermite mean value (d = n')"}
    for formulation in FORMULATIONS:
        names[f"harmonic_{formulation}"] = f"harmonic ({LABELS[formulation]})"
        names[f"biharmonic_{formulation}"] = f"biharmonic s=1 ({LABELS[formulation]})"

    def title(key):
        m = measured[key]
        return (f"{names[key]}\nmiss {m['boundary_miss_rel']:.2%}, shear {m['boundary_shear_deg_max']:.1f}°, "
                f"folded {m['non_bijective_fraction']:.1%}, spill {m['spill_fraction']:.1%}")

    fig, axes = plt.subplots(2, 4, figsize=(16, 8.6))
    draw_maps(axes.ravel(), tri, source, target, pictures, {key: title(key) for key in names}, "pants",
              "Pants, legs spread by 30°; blue: target cage", 2, top=0.95)
    result = {
        "paper": PAPER,
        "parameters": {"source": source, "target": target, "spread_deg": np.degrees(SPREAD),
                       "hips": {k: v[0] for k, v in HIPS.items()},
                       "green_d": "coords.schemes.green.deformation_data (s_k n'_k)",
                       "hermite_mean_value_d": "orthogonal_derivatives (s_j = 1)",
                       "harmonic": "harmonic_bem (each formulation)", "biharmonic": settings,
                       "shear_threshold_deg": SHEAR_DEG, "miss_threshold_rel": MISS_REL,
                       "on_boundary_threshold_rel": ON_BOUNDARY_REL, "boundary_samples_per_edge": per_edge,
                       "samples": sample.describe(), "texture_vertices": len(pts), "quick": quick},
        "measured": measured, "claims": claims, "explanation": _explanation(measured),
    }
    if spread_deg is not None:
        return result
    readings = {f"{np.degrees(SPREAD):g} (verdict)": _summary(measured)}
    for value in SPREAD_READINGS:
        readings[f"{value:g}"] = _summary(run(out_dir, quick=True, spread_deg=value)["measured"])
    result["spread_readings"] = readings
    explain(claims, _whys(measured, readings))
    return write_result(out_dir, NAME, result, fig)


def _summary(measured) -> dict:
    keys = ("fold_fraction", "min_det", "inverted_triangles", "inverted_triangles_off_boundary",
            "spill_fraction", "boundary_miss_rel", "boundary_shear_deg_max")
    out = {name: {k: measured[name][k] for k in keys}
           for name in ("mean_value", "hermite_mean_value", "biharmonic_consistent", "biharmonic_paper")}
    out["mean_value"]["push_from_gap_vs_harmonic_mean"] = measured["mean_value"]["push_from_gap_vs_harmonic"]["mean"]
    out["mean_value"]["min_alpha_legs"] = measured["mean_value"]["min_alpha_legs"]
    return out


def _whys(measured, readings) -> dict:
    """Category and why of the claims that fail, from the measured numbers."""
    def row(method, key, fmt):
        return ", ".join(f"{k.split()[0]}°: {format(r[method][key], fmt)}" for k, r in readings.items())

    mv, bp, bc = measured["mean_value"], measured["biharmonic_paper"], measured["biharmonic_consistent"]
    hm_any = [k for k, r in readings.items() if r["hermite_mean_value"]["fold_fraction"] > 0
              or r["hermite_mean_value"]["inverted_triangles_off_boundary"] > 0]
    paper = (f"the paper's two-stage BEM recipe meets the value conditions only to its discretisation "
             f"error (hermite_properties, fem_vs_bem): boundary miss "
             f"{bp['boundary_miss_rel']:.2%} of the target diameter against {bc['boundary_miss_rel']:.1e} "
             f"with the consistent formulation, shear {bp['boundary_shear_deg_max']:.1f}° against "
             f"{bc['boundary_shear_deg_max']:.1f}°")
    return {
        "Negative mean value coordinates repel the legs: the image leaves the target cage": ("metric", (
            f"The repelling is there: α reaches {mv['min_alpha_legs']:.3f} in the legs and MVC pushes "
            f"the leg samples near the gap away from it, relative to the harmonic map, by "
            f"{row('mean_value', 'push_from_gap_vs_harmonic_mean', '.3f')} on average (legs 0.8 wide; "
            f"a secondary measurement added after the outcome was seen). 'Leaves the target cage' "
            f"(spill {row('mean_value', 'spill_fraction', '.2%')}) asks for more than the paper's "
            f"'repelling artifact between the legs': the push stays inside the target.")),
        "Hermite mean value shows severe artifacts from the concavity (folds or overlaps)": (
            "setup" if hm_any else "method", (
                f"With d = n' Hermite mean value does not fold at the verdict's 30° spread (min det J "
                f"{row('hermite_mean_value', 'min_det', '.3g')}; inverted triangles with an interior "
                f"vertex {row('hermite_mean_value', 'inverted_triangles_off_boundary', '.2%')}); "
                + (f"it overlaps only at the wider readings ({', '.join(hm_any)}°), so the claim depends "
                   f"on how far the legs are spread, which the paper does not give."
                   if hm_any else "no reading folds: not reproduced."))),
        labelled("Biharmonic (s_j = 1) stays on the target boundary", "paper"): ("method", (
            f"A finding about the paper's Sec. 4.3 recipe, not about biharmonic maps: {paper}.")),
        labelled("Biharmonic (s_j = 1) has small boundary shear", "paper"): ("method", (
            f"A finding about the paper's Sec. 4.3 recipe: {paper}; its ∂α/∂n misses 0 on the edges "
            f"(|e| |∂α/∂n| up to 1.09 in hermite_properties), which tilts J n off n'.")),
    }


def _explanation(measured) -> str:
    parts = []
    for key, m in measured.items():
        parts.append(f"{key}: miss {m['boundary_miss_rel']:.3%}, shear {m['boundary_shear_deg_max']:.1f}°, "
                     f"folded {m['fold_fraction']:.2%} (min det {m['min_det']:.3g}), inverted triangles "
                     f"{m['inverted_triangles']:.2%}, spill {m['spill_fraction']:.2%}.")
    push = measured["mean_value"]["push_from_gap_vs_harmonic"]
    parts.append(f"Secondary (added after the outcomes were seen, no claim): leg points within 0.45 of "
                 f"the gap's axis x = 1 are moved by MVC away from the gap, relative to the harmonic map, "
                 f"by {push['mean']:.3g} on average (max {push['max']:.3g}; legs are 0.8 wide).")
    return " ".join(parts)
