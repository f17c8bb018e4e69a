"""Paper Fig. 10: a square mapped to an L; whole (harmonic) vs split into two triangles.

Set-up (fixed before any outcome was seen): the square [0, 2]² with vertices A(0,0), B(2,0),
P(2,1), C(2,2), Q(1,2), D(0,2) goes to the L (0,0), (2,0), (2,1), (1,1), (1,2), (0,2): the
corner C goes to the re-entrant corner.  Split along the diagonal A–C (mapped to the segment
(0,0)–(1,1)) into the triangles ABPC and ACQD (P and Q are flat vertices), each mapped on its
own to its quadrilateral of the L.  Harmonic: ``harmonic_bem``; biharmonic: ``biharmonic_bem``
with d_j = n̂'_j on every edge (Sec. 5.1), which gives identical normal derivatives on both
sides of the seam (J n = d on one side, J(-n) = -d on the other).  Both BEM schemes at their
defaults in both formulations (the accurate default ``formulation="consistent"``, sub-edges of
at most 0.06 of the cage radius, and the paper's recipe ``formulation="paper"``, 3 virtual
vertices per edge); one row of the figure and one set of claims each.

Metrics, on measurement samples apart from the texture mesh of the pictures
(``_measure.measurement_sample``: grid-cell centres one step inside, boundary samples, their
Delaunay triangles): spill = fraction of mapped sample points outside the target; fold-over on
interior samples and inverted triangles; the Jacobian jump across the seam, ‖J₁ - J₂‖ / ‖J‖ at
seam points, from the exact one-sided limits.  A jump below 5% counts as continuous up to
discretisation.  For the biharmonic map the jump is also measured under refinement (consistent:
half and a quarter of the default max_subedge_length; paper's recipe: 7 and 15 virtual vertices per edge), to show
whether it is a discretisation error that refinement removes (reported, not claimed; quick mode
only the first of these).  Seam points lie off every virtual vertex of both triangles' schemes,
where derivatives are refused.  "Bijective" means no folded interior sample, no inverted
triangle and no spilled sample (threshold 0, as first fixed); how far the spilled samples land
outside is reported beside it (``spill_distance_max``).  The claims count interior samples
outside the target and triangles with an interior vertex, a metric stated after the
all-samples count had been seen: boundary samples land off the target edges by the BEM's value
error, which is not a fold (the all-samples count is kept beside each claim,
``non_bijective_fraction_all_samples``).
"""

from __future__ import annotations

import numpy as np

import coords
from coords.deform import cage_map, orthogonal_derivatives
from coords.compare import metrics
from coords.compare.plotting import (DEFECT_COLOR, SOURCE_COLOR, TARGET_COLOR, checker_mesh, draw_cage, draw_deformed,
                              figure_title, plt)
from ._common import (FORMULATIONS, LABELS, bem, bem_settings, claim, explain, labelled, ladders,
                      off_virtual_vertices, write_result)
from ._measure import measurement_sample

NAME = "l_split_seam"
PAPER = ("Figure 10: A square (top-left) is deformed using harmonic coordinates (top-right). Note how "
         "the interior of the square spills outside the target cage. We then split the square into "
         "two triangles, mapping each part separately and gluing the results back together. Both "
         "harmonic (bottom-left) and biharmonic (bottom-right) coordinates result in a bijective map. "
         "However, harmonic is only C0 along the seam while biharmonic is C1.")
SQUARE = np.array([[0, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2]], float)
L_SHAPE = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
PARTS = {"lower": [0, 1, 2, 3], "upper": [0, 3, 4, 5]}  # indices into SQUARE / L_SHAPE
JUMP_TOL = 0.05
#: The figure's checker squares (the square has side 2).
PERIOD = 0.25
#: How the bijectivity claims are measured: on the interior (:func:`_non_bijective`); the same
#: counts over all samples are reported beside them (:func:`_non_bijective_all`).
BIJECTIVE_NOTE = ("max of fold_fraction (interior samples), inverted_triangles_off_boundary "
                  "(triangles with an interior vertex) and spill_fraction_interior (interior samples "
                  "outside the target); non_bijective_fraction_all_samples: the first metric")


def _seam_points(n):
    """Points s C (0 < s < 1) on the diagonal A-C, away from its ends."""
    t = (np.arange(n) + 0.5) / n * 0.9 + 0.05
    return t[:, None] * SQUARE[3]  # A = origin, C = (2, 2)


def _seam_jacobians(schemes, targets, seam):
    """One-sided Jacobians of the two parts at the seam points off every virtual vertex.  The
    seam is edge 3 (C -> A) of the lower triangle and edge 0 (A -> C) of the upper one."""
    s = seam[:, 0] / SQUARE[3, 0]
    ok = (off_virtual_vertices([schemes["lower"]], np.full(len(s), 3), 1 - s)
          & off_virtual_vertices([schemes["upper"]], np.zeros(len(s), int), s))
    jac = {}
    for part, idx in PARTS.items():
        d = orthogonal_derivatives(schemes[part].cage, targets[part]) if schemes[part].hermite else None
        jac[part] = cage_map(schemes[part], seam[ok], targets[part], d, derivatives=1).jacobian
    return jac, int(ok.sum())


def _non_bijective(entry):
    """Largest of: folded interior samples, inverted measurement triangles with an interior vertex,
    interior samples mapped outside the target (boundary samples only measure the BEM's value
    error off the target edges, and a triangle of three boundary samples no fold)."""
    return max(entry["fold_fraction"], entry["inverted_triangles_off_boundary"],
               entry["spill_fraction_interior"])


def _non_bijective_all(entry):
    """Over all samples, boundary ones included: folded interior samples, inverted triangles,
    spilled samples (reported, not claimed: see :func:`_non_bijective`)."""
    return max(entry["fold_fraction"], entry["inverted_triangles"], entry["spill_fraction"])


#: Grid resolution of the measurement samples, in quick mode too: the claimed fractions count
#: boundary samples, whose share of a sample grows like 1/resolution (a 40 grid gave 3x the
#: 120 grid's fraction), so only the pictures are coarser in quick mode.
MEASUREMENT_RESOLUTION = 120


def run(out_dir, quick: bool = False) -> dict:
    res_mesh = 40 if quick else 120
    whole = coords.Cage(SQUARE)
    sample_whole = measurement_sample(whole, MEASUREMENT_RESOLUTION)
    tri_whole = checker_mesh(whole, PERIOD, res_mesh)  # for the pictures only
    pts_whole = tri_whole.points
    seam = _seam_points(30 if quick else 80)
    targets = {part: L_SHAPE[idx] for part, idx in PARTS.items()}
    # each part's cage, measurement samples and plotting mesh (pictures only), made once for
    # both kinds of map and both formulations
    parts = {}
    for part, idx in PARTS.items():
        cage = coords.Cage(SQUARE[idx])
        parts[part] = cage, measurement_sample(cage, MEASUREMENT_RESOLUTION), checker_mesh(cage, PERIOD, res_mesh)
    samples = {part: sample.describe() for part, (_, sample, _) in parts.items()}
    measured, claims, settings = {}, [], {}
    fig, axes = plt.subplots(len(FORMULATIONS), 4, figsize=(17, 5.1 * len(FORMULATIONS)), squeeze=False)
    for row, formulation in enumerate(FORMULATIONS):
        per = measured[formulation] = {}
        harmonic = bem("harmonic_bem", whole, formulation)
        harmonic_whole = cage_map(harmonic, sample_whole.points, L_SHAPE, derivatives=0)
        per["whole_harmonic"] = {"spill_fraction": metrics.spill_fraction(harmonic_whole.image, L_SHAPE)}
        draw_deformed(axes[row, 0], tri_whole, pts_whole)
        draw_cage(axes[row, 0], SQUARE, color=SOURCE_COLOR)
        axes[row, 0].plot(*np.array([SQUARE[0], SQUARE[3]]).T, "--", color=DEFECT_COLOR, lw=1)
        axes[row, 0].set_title(f"source (seam dashed)\n{LABELS[formulation]}")
        draw_deformed(axes[row, 1], tri_whole, cage_map(harmonic, pts_whole, L_SHAPE, derivatives=0).image)
        draw_cage(axes[row, 1], L_SHAPE, color=TARGET_COLOR)
        axes[row, 1].set_title(f"harmonic, whole ({LABELS[formulation]}):\n"
                               f"spill {per['whole_harmonic']['spill_fraction']:.1%}")
        for ax, kind in zip(axes[row, 2:], ("harmonic", "biharmonic")):
            folds, inverted, spill, spill_distance, schemes = [], [], [], [], {}
            inverted_in, spill_in = [], []
            for part, (cage, sample, tri) in parts.items():
                target = targets[part]
                scheme = schemes[part] = bem(f"{kind}_bem", cage, formulation)
                if kind == "biharmonic":
                    settings[formulation] = bem_settings(scheme)
                d = orthogonal_derivatives(cage, target) if kind == "biharmonic" else None
                full = cage_map(scheme, sample.points, target, d, derivatives=0)
                inner = cage_map(scheme, sample.inner, target, d, derivatives=1)
                folds.append(metrics.fold_over(inner.jacobian)["fold_fraction"])
                inverted.append(metrics.self_overlap(full.image, sample.triangles))
                spill.append(metrics.spill_fraction(full.image, target))
                reaching_in = sample.triangles[sample.interior[sample.triangles].any(axis=1)]
                inverted_in.append(metrics.self_overlap(full.image, reaching_in))
                spill_in.append(metrics.spill_fraction(full.image[sample.interior], target))
                target_cage = coords.Cage(target)
                outside = ~target_cage.contains(full.image, boundary=True)
                spill_distance.append(float(target_cage.boundary_distance(full.image[outside]).max())
                                      if outside.any() else 0.0)
                draw_deformed(ax, tri, cage_map(scheme, tri.points, target, d, derivatives=0).image)
            jac, used = _seam_jacobians(schemes, targets, seam)
            jump = metrics.jacobian_jump(jac["lower"], jac["upper"])
            per[f"split_{kind}"] = {
                "fold_fraction": max(folds), "inverted_triangles": max(inverted), "spill_fraction": max(spill),
                "spill_distance_max": max(spill_distance),
                "inverted_triangles_off_boundary": max(inverted_in), "spill_fraction_interior": max(spill_in),
                "seam_jump_max_rel": jump["max_relative"], "seam_jump_mean_rel": jump["mean_relative"],
                "seam_points_used": used,
            }
            draw_cage(ax, L_SHAPE, color=TARGET_COLOR)
            ax.plot([0, 1], [0, 1], "--", color=DEFECT_COLOR, lw=1)
            ax.set_title(f"{kind}, split ({LABELS[formulation]}):\nseam jump {jump['max_relative']:.1%}")
        refinement = {}
        # the parts are mirror images (about y = x): the same radius / diameter, the same ladder
        steps = ladders(SQUARE[PARTS["lower"]])[formulation]
        for options in steps[2:3] if quick else steps[2:]:
            schemes = {part: bem("biharmonic_bem", coords.Cage(SQUARE[idx]), formulation, **options)
                       for part, idx in PARTS.items()}
            jac, used = _seam_jacobians(schemes, targets, seam)
            refinement[", ".join(f"{k}={v}" for k, v in options.items())] = {
                **metrics.jacobian_jump(jac["lower"], jac["upper"]), "seam_points_used": used}
        per["split_biharmonic"]["seam_jump_under_refinement"] = refinement
        h, b = per["split_harmonic"], per["split_biharmonic"]

        def lab(text):
            return labelled(text, formulation)

        whole_spill = per["whole_harmonic"]["spill_fraction"]
        claims += [
            claim(lab("Mapped whole with harmonic coordinates, the square spills outside the target"),
                  "spill_fraction", whole_spill, 0.0, whole_spill > 0),
            claim(lab("Split, the harmonic map is bijective"), "non_bijective_fraction", _non_bijective(h),
                  0.0, _non_bijective(h) == 0, note=BIJECTIVE_NOTE,
                  non_bijective_fraction_all_samples=_non_bijective_all(h)),
            claim(lab("Split, the biharmonic map is bijective"), "non_bijective_fraction",
                  _non_bijective(b), 0.0, _non_bijective(b) == 0, note=BIJECTIVE_NOTE,
                  non_bijective_fraction_all_samples=_non_bijective_all(b)),
            claim(lab("Split, the harmonic Jacobian jumps across the seam (only C0)"), "seam_jump_max_rel",
                  h["seam_jump_max_rel"], JUMP_TOL, h["seam_jump_max_rel"] > JUMP_TOL),
            claim(lab("Split, the biharmonic Jacobian is continuous across the seam (C1)"),
                  "seam_jump_max_rel", b["seam_jump_max_rel"], JUMP_TOL, b["seam_jump_max_rel"] <= JUMP_TOL),
        ]
    figure_title(fig, "Square to L, whole and split along the dashed seam; top: consistent, bottom: "
                      "paper's recipe", 10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    result = {
        "paper": PAPER, "explanation": _explanation(measured),
        "parameters": {"square": SQUARE, "l_shape": L_SHAPE, "parts": PARTS, "jump_tolerance": JUMP_TOL,
                       "biharmonic_options": settings, "harmonic": "harmonic_bem (same formulation)",
                       "seam_points": len(seam), "samples": {"whole": sample_whole.describe(), **samples},
                       "quick": quick},
        "measured": measured, "claims": explain(claims, _whys(measured)),
    }
    return write_result(out_dir, NAME, result, fig)


def _whys(measured) -> dict:
    """Category and why of the claims that fail, from the measured numbers."""
    out = {}
    for f in FORMULATIONS:
        m = measured[f]
        for kind in ("harmonic", "biharmonic"):
            e = m[f"split_{kind}"]
            if _non_bijective(e) > 0:
                out[labelled(f"Split, the {kind} map is bijective", f)] = ("method", (
                    f"Measured on the interior (issue 19's metric: the first one also counted "
                    f"boundary samples landing off the target edges by the BEM's value error, up to "
                    f"{e['spill_distance_max']:.2g}, and triangles of three boundary samples): folded "
                    f"{e['fold_fraction']:.2%}, inverted triangles with an interior vertex "
                    f"{e['inverted_triangles_off_boundary']:.3%}, interior samples outside the target "
                    f"{e['spill_fraction_interior']:.3%}. With the paper's Sec. 4.3 recipe the value "
                    f"error is large enough to move interior samples out of the L (a finding about the "
                    f"recipe, not about split maps)."))
        b = m["split_biharmonic"]
        if b["seam_jump_max_rel"] > JUMP_TOL:
            ref = ", ".join(f"{k}: {v['max_relative']:.1%}" for k, v in b["seam_jump_under_refinement"].items())
            out[labelled("Split, the biharmonic Jacobian is continuous across the seam (C1)", f)] = ("method", (
                f"The seam jump measures how well J n = d holds on the seam from both sides; the "
                f"paper's Sec. 4.3 recipe imposes no normal-derivative condition (hermite_properties: "
                f"|∂β/∂n - δ| 0.29 on the edges), so the jump is {b['seam_jump_max_rel']:.1%} and stays "
                f"under refinement ({ref}), against "
                f"{measured['consistent']['split_biharmonic']['seam_jump_max_rel']:.1%} with the "
                f"consistent formulation: a finding about the recipe."))
    return out


def _explanation(measured) -> str:
    parts = []
    for f in FORMULATIONS:
        m = measured[f]
        h, b = m["split_harmonic"], m["split_biharmonic"]
        ref = "; ".join(f"{k}: {v['max_relative']:.1%}" for k, v in b["seam_jump_under_refinement"].items())
        parts.append(
            f"{LABELS[f]}: whole harmonic spill {m['whole_harmonic']['spill_fraction']:.1%}; split harmonic "
            f"fold {h['fold_fraction']:.2%}, inverted {h['inverted_triangles']:.2%}, spill "
            f"{h['spill_fraction']:.2%} (by at most {h['spill_distance_max']:.2g}), seam jump {h['seam_jump_max_rel']:.1%}; split biharmonic fold "
            f"{b['fold_fraction']:.2%}, inverted {b['inverted_triangles']:.2%}, spill "
            f"{b['spill_fraction']:.2%} (by at most {b['spill_distance_max']:.2g}), seam jump {b['seam_jump_max_rel']:.1%} (refined: {ref}).")
    split = [(f"{LABELS[f]} {kind}", measured[f][f"split_{kind}"]) for f in FORMULATIONS
             for kind in ("harmonic", "biharmonic")]
    folding = [f"{label} ({m['fold_fraction']:.2g})" for label, m in split if m["fold_fraction"] > 0]
    inverting = [f"{label} ({m['inverted_triangles']:.2g})" for label, m in split
                 if m["inverted_triangles"] > 0]
    folds = ("no interior sample folds" if not folding
             else "interior samples fold in " + ", ".join(folding))
    inverts = ("no measurement triangle inverts" if not inverting
               else "measurement triangles invert (fraction) in " + ", ".join(inverting))
    return (" ".join(parts) + " The spilled samples are the measurement samples on the cage "
            "edges: the BEM meets the value conditions of Eq. 7 only to its discretisation error, so "
            "boundary points land that far off the target edges, and a spill threshold of 0 counts "
            f"them; {folds}, and {inverts}. The seam jump of the "
            "biharmonic map measures how well the normal-derivative condition J n = d holds on the "
            "seam from both sides (jump 0 when it holds exactly).")
