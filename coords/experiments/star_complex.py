"""Paper Fig. 6 (Sec. 5.2): a star deformed by Cauchy coordinates vs complex biharmonic coordinates.

Set-up (fixed before any outcome was seen): the 5-pointed star of ``coords.shapes.star``
(outer radius 1, inner radius 0.5, centred at the origin, 10 vertices, counter-clockwise).
Target: every tip is rotated by ``TWIST`` = 20° counter-clockwise about the centre and pulled
out to radius ``PULL`` = 1.25; the five inner (reflex) vertices stay.  This is not a similarity,
so a conformal map cannot reach it exactly.  Maps:

* Cauchy: ``cauchy_coordinates(cage, points) @ w`` (w the complex target vertices); its
  Jacobian is the analytic one of the equivalent Green map (``green`` with
  ``deformation_data``), and the two images are checked to agree;
* complex biharmonic: ``complex_coordinates`` of ``biharmonic_bem`` results, ``Σ_j C_j f_j``
  (Sec. 5.2), whose Jacobian is that of the biharmonic map with ``similarity_derivatives``
  (checked to agree with the complex sum); ``biharmonic_bem`` at its defaults in both
  formulations (``consistent`` and the paper's recipe ``paper``), one set of claims each.

Metrics and thresholds (fixed before any outcome was seen):

* boundary miss: every vertex and ``BOUNDARY_PER_EDGE`` equally spaced points inside every edge
  are mapped; the largest distance of the images from the target polygon's boundary divided by
  the target's diameter (largest vertex-vertex distance).  'Misses': > 1%; 'interpolates':
  <= 1e-3.
* conformal distortion: σ_max/σ_min of the analytic Jacobian (infinite where det J <= 0) at the
  interior measurement samples.  'Conformal' (Cauchy): max <= 1 + 1e-6.  'Near-conformal
  close to the boundary' (complex biharmonic): mean <= 1.1 over the interior samples within
  5% of the source diameter of the boundary (the band).  Justification of 1.1: the boundary
  Jacobians are similarities by construction (s_j = |e'_j|/|e_j|), so the distortion tends to 1
  on open edges; a mean within 10% of 1 over the band allows for the vertex neighbourhoods,
  where the boundary data jump between edges and no map is conformal.
The mean distortion in the band and away from it is reported for both maps.
The interior samples, the inverted-triangle count and the map comparisons use the measurement
samples (``_measure.measurement_sample``: grid-cell centres one step inside, boundary samples,
their Delaunay triangles), apart from the texture mesh of the pictures.  Quick mode uses coarser
samples and texture mesh (50 instead of 120 points along the longer side) and fewer boundary
samples; the claims are the same.

Issue 19: a full run also runs quick-size versions at ``TARGET_READINGS`` (the paper's star
target is only a picture), checks the complex coordinates against green's Cauchy form on a
similarity target (``similarity_reproduction``), and gives the failing claims a category and why.
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from coords.cage import INSIDE
from coords.deform import cage_map, complex_coordinates, similarity_derivatives
from coords.schemes.green import cauchy_coordinates, deformation_data
from coords.compare import metrics
from coords.compare.plotting import checker_mesh, plt
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, explain, labelled, write_result
from ._measure import draw_maps, measurement_sample, polygon_diameter

NAME = "star_complex"
PAPER = ("Figure 6: Deformation of the star: Cauchy coordinates produces a conformal map, but the "
         "boundary is not interpolated. Using complex biharmonic coordinates (Section 5.2) we are "
         "able to interpolate the boundary while maintaining conformality at the vicinity of the "
         "boundary.")
TWIST = np.radians(20.0)
PULL = 1.25
MISS_REL = 0.01
ON_BOUNDARY_REL = 1e-3
CONFORMAL_TOL = 1e-6
BAND_REL = 0.05
BAND_MEAN_MAX = 1.1


#: Readings of the set-up (fixed before they were run): the paper's star target is a
#: picture; besides the verdict's (20°, 1.25), quick-size runs at these (twist in degrees, pull).
TARGET_READINGS = ((10.0, 1.25), (20.0, 1.1), (10.0, 1.1))


def star_target(source: np.ndarray, twist: float = TWIST, pull: float = PULL) -> np.ndarray:
    target = source.copy()
    tips = np.arange(0, len(source), 2)
    angle = np.arctan2(source[tips, 1], source[tips, 0]) + twist
    target[tips] = pull * np.column_stack([np.cos(angle), np.sin(angle)])
    return target


def _complex(v: np.ndarray) -> np.ndarray:
    return v[:, 0] + 1j * v[:, 1]


def _real(z: np.ndarray) -> np.ndarray:
    return np.column_stack([z.real, z.imag])


def _distortion(jacobian: np.ndarray, band: np.ndarray) -> dict:
    every = metrics.conformal_distortion(jacobian)
    near = metrics.conformal_distortion(jacobian[band])
    far = metrics.conformal_distortion(jacobian[~band])
    return {"max": every["max"], "mean": every["mean"], "band_max": near["max"], "band_mean": near["mean"],
            "away_mean": far["mean"], "away_max": far["max"], **metrics.fold_over(jacobian)}


PROFILE_DEPTHS_REL = (0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05)


def distortion_profile(scheme, cage, target, d, diameter) -> dict:
    """Secondary (added after the outcomes were seen, no claim): mean and max conformal distortion
    at points moved inward from the edges (parameters 0.25, 0.5, 0.75, away from the vertices)
    by each of ``PROFILE_DEPTHS_REL`` times the source diameter."""
    on, edge, _ = cage.edge_points((0.25, 0.5, 0.75))
    out = {}
    for depth in PROFILE_DEPTHS_REL:
        p = on + depth * diameter * cage.normals[edge]
        p = p[cage.classify(p)[0] == INSIDE]
        cd = metrics.conformal_distortion(cage_map(scheme, p, target, d, derivatives=1).jacobian)
        out[str(depth)] = {"mean": cd["mean"], "max": cd["max"]}
    return out


def run(out_dir, quick: bool = False, twist_deg: float | None = None, pull: float | None = None) -> dict:
    source = shapes.star()
    cage = coords.Cage(source)
    reading = twist_deg is not None
    target = star_target(source, np.radians(twist_deg) if reading else TWIST, pull if reading else PULL)
    w = _complex(target)
    per_edge = 8 if quick else 24
    sample = measurement_sample(cage, 50 if quick else 120)
    mpts, interior = sample.points, sample.inner
    tri = checker_mesh(cage, 0.15, 50 if quick else 120)  # for the pictures only
    pts = tri.points
    band = cage.boundary_distance(interior) <= BAND_REL * polygon_diameter(source)
    on, _, _ = cage.boundary_points(per_edge, include_vertices=True)
    target_cage, diameter = coords.Cage(target), polygon_diameter(target)

    def miss(image):
        return float(target_cage.boundary_distance(image).max() / diameter)

    measured, images, settings = {}, {}, {}
    # Cauchy: closed-form complex coordinates; Jacobian of the equivalent Green map
    green = coords.make("green", cage)
    _, d_green = deformation_data(cage, target)
    image = _real(cauchy_coordinates(cage, mpts) @ w)
    jac = cage_map(green, interior, target, d_green, derivatives=1).jacobian
    green_image = cage_map(green, mpts, target, d_green, derivatives=0).image
    images["cauchy"] = _real(cauchy_coordinates(cage, pts) @ w)
    measured["cauchy"] = {
        "boundary_miss_rel": miss(_real(cauchy_coordinates(cage, on) @ w)),
        "conformal_distortion": _distortion(jac, band),
        "inverted_triangles": metrics.self_overlap(image, sample.triangles),
        "green_vs_cauchy_max_abs": float(np.abs(image - green_image).max()),
        "distortion_profile": distortion_profile(green, cage, target, d_green, polygon_diameter(source)),
    }
    d_sim = similarity_derivatives(cage, target)
    for formulation in FORMULATIONS:
        biharmonic = bem("biharmonic_bem", cage, formulation)
        settings[formulation] = bem_settings(biharmonic)
        # one evaluation at the samples serves both the complex map and the real one it is
        # compared with (cage_map would evaluate the scheme there again)
        res = biharmonic(mpts)
        image = _real(complex_coordinates(res, cage) @ w)
        real_map = res.interpolate(target, d_sim)
        jac = cage_map(biharmonic, interior, target, d_sim, derivatives=1).jacobian
        images[formulation] = _real(complex_coordinates(biharmonic(pts), cage) @ w)
        measured[f"complex_biharmonic_{formulation}"] = {
            "boundary_miss_rel": miss(_real(complex_coordinates(biharmonic(on), cage) @ w)),
            "conformal_distortion": _distortion(jac, band),
            "inverted_triangles": metrics.self_overlap(image, sample.triangles),
            "complex_vs_similarity_map_max_abs": float(np.abs(image - real_map).max()),
            "distortion_profile": distortion_profile(biharmonic, cage, target, d_sim, polygon_diameter(source)),
        }

    c = measured["cauchy"]
    claims = [
        claim("Cauchy coordinates produce a conformal map", "conformal_distortion_max",
              c["conformal_distortion"]["max"], 1 + CONFORMAL_TOL,
              c["conformal_distortion"]["max"] <= 1 + CONFORMAL_TOL,
              note="sigma_max / sigma_min of the analytic Jacobian at interior samples"),
        claim("Cauchy coordinates do not interpolate the boundary", "boundary_miss_rel",
              c["boundary_miss_rel"], MISS_REL, c["boundary_miss_rel"] > MISS_REL,
              note="max distance of mapped boundary samples from the target boundary / target diameter"),
    ]
    for formulation in FORMULATIONS:
        b = measured[f"complex_biharmonic_{formulation}"]

        def lab(text):
            return labelled(text, formulation)

        claims += [
            claim(lab("Complex biharmonic coordinates interpolate the boundary"), "boundary_miss_rel",
                  b["boundary_miss_rel"], ON_BOUNDARY_REL, b["boundary_miss_rel"] <= ON_BOUNDARY_REL),
            claim(lab("Complex biharmonic coordinates stay near-conformal close to the boundary"),
                  "conformal_distortion_band_mean", b["conformal_distortion"]["band_mean"], BAND_MEAN_MAX,
                  b["conformal_distortion"]["band_mean"] <= BAND_MEAN_MAX,
                  note=f"mean sigma_max / sigma_min over interior samples within {BAND_REL:.0%} of the "
                       f"source diameter of the boundary"),
        ]

    names = {"cauchy": "Cauchy", **{f: f"complex biharmonic ({LABELS[f]})" for f in FORMULATIONS}}

    def title(key):
        m = measured["cauchy" if key == "cauchy" else f"complex_biharmonic_{key}"]
        cd = m["conformal_distortion"]
        return (f"{names[key]}\nmiss {m['boundary_miss_rel']:.2%}, distortion max {cd['max']:.3g},\n"
                f"band mean {cd['band_mean']:.3f}, away mean {cd['away_mean']:.3f}")

    fig, axes = plt.subplots(1, 2 + len(FORMULATIONS), figsize=(5 * (2 + len(FORMULATIONS)), 5.4))
    draw_maps(axes, tri, source, target, images, {key: title(key) for key in names}, "star",
              "Star, tips twisted by 20° and pulled to radius 1.25; blue: target cage", 6, top=0.93)
    result = {
        "paper": PAPER,
        "parameters": {"source": source, "target": target, "twist_deg": np.degrees(TWIST), "pull": PULL,
                       "biharmonic": settings, "d": "similarity_derivatives (complex coordinates)",
                       "miss_threshold_rel": MISS_REL, "on_boundary_threshold_rel": ON_BOUNDARY_REL,
                       "conformal_tolerance": CONFORMAL_TOL, "band_rel": BAND_REL,
                       "band_mean_max": BAND_MEAN_MAX, "boundary_samples_per_edge": per_edge,
                       "samples": sample.describe(), "samples_band": int(band.sum()),
                       "edge_stretch": np.unique(np.round(np.linalg.norm(np.roll(target, -1, 0) - target, axis=1)
                                                          / cage.edge_lengths, 6)),
                       "quick": quick},
        "measured": measured, "claims": claims, "explanation": _explanation(measured),
    }
    if reading:
        return result
    readings = {f"{np.degrees(TWIST):g}° {PULL:g} (verdict)": _summary(measured)}
    for twist, value in TARGET_READINGS:
        readings[f"{twist:g}° {value:g}"] = _summary(
            run(out_dir, quick=True, twist_deg=twist, pull=value)["measured"])
    result["target_readings"] = readings
    result["similarity_reproduction"] = _similarity_check(cage, mpts[:200])
    explain(claims, _whys(measured, readings, result["similarity_reproduction"]))
    return write_result(out_dir, NAME, result, fig)


def _summary(measured) -> dict:
    return {key: {"band_mean": m["conformal_distortion"]["band_mean"],
                  "boundary_miss_rel": m["boundary_miss_rel"]}
            for key, m in measured.items() if key.startswith("complex")}


def _similarity_check(cage, points) -> dict:
    """The complex biharmonic coordinates against green's Cauchy form on a target both must
    reproduce exactly: a similarity w = a z + b (the Cauchy map of a similarity is itself), at
    the given points; max |Σ C_j w_j - (a z + b)| per map, relative to the cage diameter."""
    a, b = 1.3 * np.exp(0.4j), 0.2 - 0.1j
    z = _complex(points)
    w = a * _complex(cage.vertices) + b
    exact = a * z + b
    out = {"cauchy": float(np.abs(cauchy_coordinates(cage, points) @ w - exact).max() / cage.diameter)}
    for formulation in FORMULATIONS:
        C = complex_coordinates(bem("biharmonic_bem", cage, formulation)(points), cage)
        out[f"complex_biharmonic_{formulation}"] = float(np.abs(C @ w - exact).max() / cage.diameter)
    return out


def _whys(measured, readings, similarity) -> dict:
    """Category and why of the claims that fail, from the measured numbers."""
    out = {}
    for formulation in FORMULATIONS:
        key = f"complex_biharmonic_{formulation}"
        m = measured[key]
        prof = m["distortion_profile"]
        depths = ", ".join(f"{float(k):.2%}: {v['mean']:.3f}" for k, v in prof.items())
        row = ", ".join(f"{k.replace(' (verdict)', '')}: {r[key]['band_mean']:.3f}" for k, r in readings.items())
        passing = [k for k, r in readings.items() if r[key]["band_mean"] <= BAND_MEAN_MAX]
        check = (f"the complex coordinates reproduce a similarity target to "
                 f"{similarity[key]:.1g} of the diameter, as green's Cauchy form does "
                 f"({similarity['cauchy']:.1g}), and the complex sum equals the biharmonic map with "
                 f"similarity d to {m['complex_vs_similarity_map_max_abs']:.1g}")
        out[labelled("Complex biharmonic coordinates stay near-conformal close to the boundary",
                     formulation)] = ("setup" if passing else "metric", (
            f"The boundary Jacobians are similarities (the distortion tends to 1 at the edges: mean "
            f"{depths} of the diameter inside), but it grows fast inward because the target "
            f"stretches neighbouring edges unequally; {check}. The 5% band (fixed beforehand) mean "
            f"per target reading (twist, pull): {row}"
            + (f": within 1.1 only for {', '.join(passing)}, so the verdict depends on how far the "
               f"paper's star is deformed, which it gives only as a picture."
               if passing else f": above 1.1 for every reading; the 'vicinity' where the map is "
                               f"near-conformal is a layer of about 0.5% of the diameter (the depth "
                               f"profile, measured after the band's outcome was seen), which a 5% "
                               f"band does not measure. Readings other than the verdict are "
                               f"quick-size runs.")))
        if m["boundary_miss_rel"] > ON_BOUNDARY_REL:
            out[labelled("Complex biharmonic coordinates interpolate the boundary", formulation)] = ("method", (
                f"A finding about the paper's Sec. 4.3 recipe, not about the complex coordinates: "
                f"with it the boundary misses the target by {m['boundary_miss_rel']:.2%} of the "
                f"diameter, against {measured['complex_biharmonic_consistent']['boundary_miss_rel']:.1e} "
                f"with the consistent formulation (the recipe's α are off by its discretisation "
                f"error; hermite_properties)."))
    return out


def _explanation(measured) -> str:
    parts = []
    for key, m in measured.items():
        cd = m["conformal_distortion"]
        parts.append(f"{key}: miss {m['boundary_miss_rel']:.3g} of the diameter; distortion max {cd['max']:.4g}, "
                     f"mean {cd['mean']:.4g}, band mean {cd['band_mean']:.4g} (max {cd['band_max']:.4g}), "
                     f"away from the band mean {cd['away_mean']:.4g}; min det J {cd['min_det']:.3g}, "
                     f"inverted sample triangles {m['inverted_triangles']:.2%}.")
    for key, m in measured.items():
        if key.startswith("complex"):
            prof = ", ".join(f"{float(k):.2%}: {v['mean']:.3f}" for k, v in m["distortion_profile"].items())
            parts.append(f"Secondary (added after the outcomes were seen, no claim), {key}: mean distortion "
                         f"at a depth (fraction of the source diameter) inside the open edges: {prof}. The "
                         f"boundary Jacobians are similarities, but the target stretches neighbouring edges "
                         f"unequally (s_j alternates between the two values of parameters.edge_stretch), so "
                         f"the distortion grows quickly away from the boundary.")
    return " ".join(parts)
