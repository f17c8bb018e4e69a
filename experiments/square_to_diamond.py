"""Paper Fig. 8: the unit square mapped to a diamond; harmonic vs biharmonic s_j = 1 vs AHAP.

Set-up (fixed before any outcome was seen): the unit square with its edge midpoints as extra
vertices (8 vertices), so that the target is not an affine image of the source; the target is
the diamond whose tips are the square's edge midpoints, the square's corners going to the
midpoints of the diamond's edges.  Harmonic: ``harmonic_bem``; biharmonic: ``biharmonic_bem``
with d_j = n̂'_j (Sec. 5.1) and with the AHAP choice of s_j (Sec. 5.3); both BEM schemes at their
defaults in both formulations (the accurate default ``formulation="consistent"`` and the paper's
recipe ``formulation="paper"``, 3 virtual vertices per edge), one row of the figure and one set
of claims each.  The AHAP energy is each formulation's own discrete Laplacian operator.

Metrics: boundary shear = largest angle between J n_j and the target normal at points 2% of
the edge length inside each edge (threshold 5°: below it the map is 'aligned with the
boundary', above it 'shears'); fold-over = fraction of interior samples with det J <= 0;
inverted triangles = fraction of the measurement triangulation's triangles whose image is
inverted.  The measurement samples (``_measure.measurement_sample``: the centres of a 120-cell
grid per side one step inside, boundary samples, their Delaunay triangulation) are apart from
the texture mesh, which is for the pictures only.  Quick mode is the full run (the samples
decide the bijectivity claims and are the domain-integral AHAP energy's quadrature; a coarser
texture mesh, then also the sample, changed a verdict).
"""

from __future__ import annotations

import numpy as np

import coords
from coords.deform import ahap_derivatives, cage_map, orthogonal_derivatives
from compare import metrics
from compare.plotting import draw_cage, draw_deformed, plt, render_mesh
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, labelled, write_result
from ._measure import SHEAR_DEG, SHEAR_DEPTH, edge_shear, measurement_sample, shear_claim

NAME = "square_to_diamond"
PAPER = ("Figure 8: The unit square is mapped to a diamond shape: Harmonic coordinates produce "
         "shears near the boundary. A biharmonic map with s_j = 1 (Section 5.1) overlaps itself "
         "in the middle. A biharmonic As-Harmonic-As-Possible map (Section 5.3) is smooth, "
         "bijective, and perfectly aligned with the boundary.")
#: Density of the measurement samples (points along the side) and of the texture mesh.
MEASURE_RESOLUTION = 120
PLOT_RESOLUTION = 120

SOURCE = np.array([[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [0.5, 1], [0, 1], [0, 0.5]], float)
TARGET = np.array([[0.25, 0.25], [0.5, 0], [0.75, 0.25], [1, 0.5], [0.75, 0.75], [0.5, 1],
                   [0.25, 0.75], [0, 0.5]], float)


def run(out_dir, quick: bool = False) -> dict:
    cage = coords.Cage(SOURCE)
    # the same samples in quick mode: the domain-integral AHAP energy is summed over the
    # interior ones, and a single folded sample decides the bijectivity claims
    sample = measurement_sample(cage, MEASURE_RESOLUTION)
    interior = sample.inner
    tri = render_mesh(cage, PLOT_RESOLUTION)  # for the pictures only
    pts = np.column_stack([tri.x, tri.y])
    measured, claims, settings, ahap, sweeps = {}, [], {}, {}, {}
    fig, axes = plt.subplots(len(FORMULATIONS), 4, figsize=(16, 4.8 * len(FORMULATIONS)), squeeze=False)
    for row, formulation in enumerate(FORMULATIONS):
        harmonic = bem("harmonic_bem", cage, formulation)
        biharmonic = bem("biharmonic_bem", cage, formulation)
        settings[formulation] = bem_settings(biharmonic)
        d_unit = orthogonal_derivatives(cage, TARGET)
        d_ahap, s_ahap, energy = ahap_derivatives(biharmonic, TARGET)
        # the paper's variant "integrating over the entire domain"; added after the boundary
        # energy's outcome was seen, so it is reported beside it, never in its place
        d_dom, s_dom, energy_dom = ahap_derivatives(biharmonic, TARGET, "domain", interior)
        ahap[formulation] = {"ahap_s": s_ahap, "ahap_energy": energy, "ahap_domain_s": s_dom,
                             "ahap_domain_energy": energy_dom}
        maps = {
            "harmonic": (harmonic, None),
            "biharmonic_s1": (biharmonic, d_unit),
            "biharmonic_ahap": (biharmonic, d_ahap),
            "biharmonic_ahap_domain": (biharmonic, d_dom),
        }
        per = measured[formulation] = {}
        for ax, (key, (scheme, d)) in zip(axes[row], maps.items()):
            full = cage_map(scheme, sample.points, TARGET, d, derivatives=0)
            inner = cage_map(scheme, interior, TARGET, d, derivatives=1)
            shear = edge_shear(scheme, TARGET, d)
            per[key] = {
                "boundary_shear_deg_max": float(shear.max()), "boundary_shear_deg": shear,
                **metrics.fold_over(inner.jacobian),
                "inverted_triangles": metrics.self_overlap(full.image, sample.triangles),
                "conformal_distortion": metrics.conformal_distortion(inner.jacobian),
            }
            draw_deformed(ax, tri, cage_map(scheme, pts, TARGET, d, derivatives=0).image, "checker", 0.1)
            draw_cage(ax, TARGET, color="tab:red")
            ax.set_title(f"{key} ({LABELS[formulation]})\nshear {shear.max():.1f}°, "
                         f"folded {per[key]['fold_fraction']:.1%}", fontsize=10)
        h, s1, ah = per["harmonic"], per["biharmonic_s1"], per["biharmonic_ahap"]
        dom = per["biharmonic_ahap_domain"]

        def lab(text):
            return labelled(text, formulation)

        claims += [
            shear_claim(lab("Harmonic coordinates produce shears near the boundary"), h, shears=True),
            claim(lab("A biharmonic map with s_j = 1 overlaps itself in the middle"), "fold_fraction",
                  s1["fold_fraction"], 0.0, s1["fold_fraction"] > 0.0,
                  note="interior samples with det J <= 0"),
            claim(lab("The AHAP map is bijective (on the sample)"), "non_bijective_fraction",
                  max(ah["fold_fraction"], ah["inverted_triangles"]), 0.0,
                  max(ah["fold_fraction"], ah["inverted_triangles"]) == 0.0,
                  note="max of fold_fraction (interior samples) and inverted_triangles (measurement triangulation)"),
            shear_claim(lab("The AHAP map is aligned with the boundary"), ah, shears=False),
            claim(lab("Domain-integral AHAP variant: bijective (on the sample)"), "non_bijective_fraction",
                  max(dom["fold_fraction"], dom["inverted_triangles"]), 0.0,
                  max(dom["fold_fraction"], dom["inverted_triangles"]) == 0.0,
                  note="secondary: the paper's 'integrating over the entire domain' variant"),
            shear_claim(lab("Domain-integral AHAP variant: aligned with the boundary"), dom, shears=False,
                        note="secondary: the paper's 'integrating over the entire domain' variant"),
        ]
        sweep = {}
        LB, LC = biharmonic.laplacian_operator()
        for value in (0.0, 0.25, 0.5, 1.0, 1.5):
            dd = value * d_unit
            lap = np.column_stack([LB @ TARGET[:, k] + LC @ dd[:, k] for k in range(2)])
            sweep[str(value)] = float((lap**2).sum())
        sweeps[formulation] = sweep
    fig.suptitle("Square to diamond (paper Fig. 8); top: consistent, bottom: paper's recipe")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    result = {
        "paper": PAPER,
        "parameters": {"source": SOURCE, "target": TARGET, "harmonic": "harmonic_bem (same formulation)",
                       "biharmonic": settings, "shear_threshold_deg": SHEAR_DEG,
                       "shear_depth_rel": SHEAR_DEPTH, "samples": sample.describe(), "quick": quick},
        "ahap": ahap, "energy_vs_uniform_s": sweeps, "explanation": _explanation(measured, ahap, sweeps),
        "measured": measured, "claims": claims,
    }
    return write_result(out_dir, NAME, result, fig)


def _explanation(measured, ahap, sweeps) -> str:
    parts = []
    for f in FORMULATIONS:
        m, a = measured[f], ahap[f]
        parts.append(
            f"{LABELS[f]}: harmonic shear {m['harmonic']['boundary_shear_deg_max']:.1f}°; s_j = 1 folds "
            f"{m['biharmonic_s1']['fold_fraction']:.2%} of the interior samples (min det J "
            f"{m['biharmonic_s1'].get('min_det', float('nan')):.3g}), shear "
            f"{m['biharmonic_s1']['boundary_shear_deg_max']:.1f}°; AHAP (boundary energy) s = "
            f"{np.round(np.asarray(a['ahap_s'], float), 3).tolist()}, folds "
            f"{m['biharmonic_ahap']['fold_fraction']:.2%} (inverted triangles "
            f"{m['biharmonic_ahap']['inverted_triangles']:.2%}), shear "
            f"{m['biharmonic_ahap']['boundary_shear_deg_max']:.1f}°; domain AHAP s = "
            f"{np.round(np.asarray(a['ahap_domain_s'], float), 3).tolist()}, folds "
            f"{m['biharmonic_ahap_domain']['fold_fraction']:.2%} (inverted triangles "
            f"{m['biharmonic_ahap_domain']['inverted_triangles']:.3%}), shear "
            f"{m['biharmonic_ahap_domain']['boundary_shear_deg_max']:.1f}°; boundary energy for a "
            f"uniform s = 0, 0.25, 0.5, 1, 1.5: "
            f"{', '.join(f'{v:.3g}' for v in sweeps[f].values())}.")
    zero = all(np.allclose(np.asarray(ahap[f]["ahap_s"], float), 0) for f in FORMULATIONS)
    monotone = all(np.all(np.diff(list(sweeps[f].values())) > 0) for f in FORMULATIONS)
    if zero and monotone:
        parts.append(
            "In both formulations NNLS on the paper's boundary energy (Eq. 20 as ||l||^2 over the BEM "
            "Laplacian values at the refined vertices) returns s_j = 0 for every edge: that energy grows "
            "monotonically with a uniform s. Its largest terms sit at the cage vertices, where d jumps "
            "between edges and the Laplacian is singular; d = 0 removes the jumps. s = 0 gives J n = 0 "
            "on the boundary, a degenerate map that shears strongly near the edges (and folds there where "
            "fold_fraction > 0).")
    if all(measured[f]["biharmonic_s1"]["min_det"] > 0 for f in FORMULATIONS):
        parts.append("The s_j = 1 map does not fold in this set-up in either formulation (min det J > 0 "
                     "on every interior sample), so the paper's 'overlaps itself in the middle' is not "
                     "reproduced.")
    return " ".join(parts)
