"""Paper Fig. 10: a square mapped to an L; whole (harmonic) vs split into two triangles.

Set-up (fixed before any outcome was seen): the square [0, 2]² with vertices A(0,0), B(2,0),
P(2,1), C(2,2), Q(1,2), D(0,2) goes to the L (0,0), (2,0), (2,1), (1,1), (1,2), (0,2): the
corner C goes to the re-entrant corner.  Split along the diagonal A–C (mapped to the segment
(0,0)–(1,1)) into the triangles ABPC and ACQD (P and Q are flat vertices), each mapped on its
own to its quadrilateral of the L.  Harmonic: ``harmonic_bem``; biharmonic: ``biharmonic_bem``
(defaults) with d_j = n̂'_j on every edge (Sec. 5.1), which gives identical normal derivatives
on both sides of the seam (J n = d on one side, J(-n) = -d on the other).

Metrics: spill = fraction of mapped sample points outside the target; fold-over on interior
samples and inverted texture triangles; the Jacobian jump across the seam, ‖J₁ - J₂‖ / ‖J‖ at
seam points, from the exact one-sided limits.  A jump below 5% counts as continuous up to
discretisation.  For the biharmonic map the jump is also measured with more virtual vertices
(7 and 15 per edge), to show whether it is a discretisation error that refinement removes.
"""

from __future__ import annotations

import numpy as np

import coords
from coords.cage import INSIDE
from coords.deform import cage_map, orthogonal_derivatives
from compare import metrics
from compare.plotting import draw_cage, draw_deformed, plt, render_mesh
from ._common import claim, write_result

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


def _seam_points(n):
    # off the virtual vertices (t = j/4) and the ends
    t = (np.arange(n) + 0.5) / n * 0.9 + 0.05
    t = t[np.abs(t * 4 - np.round(t * 4)) > 1e-3]
    return t[:, None] * SQUARE[3]  # A = origin, C = (2, 2)


def run(out_dir, quick: bool = False) -> dict:
    res_mesh = 40 if quick else 120
    whole = coords.Cage(SQUARE)
    tri_whole = render_mesh(whole, res_mesh)
    pts_whole = np.column_stack([tri_whole.x, tri_whole.y])
    harmonic_whole = cage_map(coords.make("harmonic_bem", whole), pts_whole, L_SHAPE, derivatives=0)
    measured = {"whole_harmonic": {"spill_fraction": metrics.spill_fraction(harmonic_whole.image, L_SHAPE)}}

    seam = _seam_points(30 if quick else 80)
    fig, axes = plt.subplots(2, 2, figsize=(9, 9))
    draw_deformed(axes[0, 0], tri_whole, pts_whole, "circles", 0.25)
    draw_cage(axes[0, 0], SQUARE)
    axes[0, 0].plot(*np.array([SQUARE[0], SQUARE[3]]).T, "r--", lw=1)
    axes[0, 0].set_title("source (seam dashed)")
    draw_deformed(axes[0, 1], tri_whole, harmonic_whole.image, "circles", 0.25)
    draw_cage(axes[0, 1], L_SHAPE, color="tab:blue")
    axes[0, 1].set_title(f"harmonic, whole: spill {measured['whole_harmonic']['spill_fraction']:.1%}")
    for ax, kind in zip(axes[1], ("harmonic", "biharmonic")):
        jac_on, folds, inverted, spill = {}, [], [], []
        for part, idx in PARTS.items():
            cage = coords.Cage(SQUARE[idx])
            target = L_SHAPE[idx]
            scheme = coords.make(f"{kind}_bem", cage)
            d = orthogonal_derivatives(cage, target) if kind == "biharmonic" else None
            tri = render_mesh(cage, res_mesh)
            pts = np.column_stack([tri.x, tri.y])
            full = cage_map(scheme, pts, target, d, derivatives=0)
            interior = pts[cage.classify(pts)[0] == INSIDE]
            inner = cage_map(scheme, interior, target, d, derivatives=1)
            folds.append(metrics.fold_over(inner.jacobian)["fold_fraction"])
            inverted.append(metrics.self_overlap(full.image, tri.get_masked_triangles()))
            spill.append(metrics.spill_fraction(full.image, target))
            jac_on[part] = cage_map(scheme, seam, target, d, derivatives=1).jacobian
            draw_deformed(ax, tri, full.image, "circles", 0.25)
        jump = metrics.jacobian_jump(jac_on["lower"], jac_on["upper"])
        measured[f"split_{kind}"] = {
            "fold_fraction": max(folds), "inverted_triangles": max(inverted), "spill_fraction": max(spill),
            "seam_jump_max_rel": jump["max_relative"], "seam_jump_mean_rel": jump["mean_relative"],
        }
        draw_cage(ax, L_SHAPE, color="tab:blue")
        ax.plot([0, 1], [0, 1], "r--", lw=1)
        ax.set_title(f"{kind}, split: seam jump {jump['max_relative']:.1%}")
    refinement = {}
    for k in (7, 15):
        jac = {}
        for part, idx in PARTS.items():
            cage, target = coords.Cage(SQUARE[idx]), L_SHAPE[idx]
            scheme = coords.make("biharmonic_bem", cage, virtual_vertices=k)
            # seam points off the virtual vertices of this refinement as well
            ok = np.abs(seam[:, 0] / 2 * (k + 1) - np.round(seam[:, 0] / 2 * (k + 1))) > 1e-3
            jac[part] = cage_map(scheme, seam[ok], target, orthogonal_derivatives(cage, target)).jacobian
        refinement[str(k)] = metrics.jacobian_jump(jac["lower"], jac["upper"])
    measured["split_biharmonic"]["seam_jump_vs_virtual_vertices"] = refinement
    fig.suptitle("Square to L (paper Fig. 10)")
    fig.tight_layout()
    h, b = measured["split_harmonic"], measured["split_biharmonic"]

    def non_bijective(entry):
        """Largest of: folded interior samples, inverted texture triangles, spilled samples."""
        return max(entry["fold_fraction"], entry["inverted_triangles"], entry["spill_fraction"])

    claims = [
        claim("Mapped whole with harmonic coordinates, the square spills outside the target",
              "spill_fraction", measured["whole_harmonic"]["spill_fraction"], 0.0,
              measured["whole_harmonic"]["spill_fraction"] > 0),
        claim("Split, the harmonic map is bijective", "non_bijective_fraction", non_bijective(h), 0.0,
              non_bijective(h) == 0, note="max of fold_fraction, inverted_triangles, spill_fraction"),
        claim("Split, the biharmonic map is bijective", "non_bijective_fraction", non_bijective(b), 0.0,
              non_bijective(b) == 0, note="max of fold_fraction, inverted_triangles, spill_fraction"),
        claim("Split, the harmonic Jacobian jumps across the seam (only C0)", "seam_jump_max_rel",
              h["seam_jump_max_rel"], JUMP_TOL, h["seam_jump_max_rel"] > JUMP_TOL),
        claim("Split, the biharmonic Jacobian is continuous across the seam (C1)", "seam_jump_max_rel",
              b["seam_jump_max_rel"], JUMP_TOL, b["seam_jump_max_rel"] <= JUMP_TOL),
    ]
    explanation = (
        "The BEM meets the value conditions of Eq. 7 only approximately on the edges (|alpha - hat| "
        "~ 5% at 3 virtual vertices), so the split maps' boundaries miss their targets slightly and "
        "spill over them by a few percent; that is why neither split map counts as bijective here. "
        "The normal-derivative conditions fail in a boundary layer about one refined edge wide, so "
        "the two one-sided Jacobians on the seam differ although the prescribed d is identical; the "
        "jump does not shrink with more virtual vertices (seam_jump_vs_virtual_vertices).")
    result = {
        "paper": PAPER, "explanation": explanation,
        "parameters": {"square": SQUARE, "l_shape": L_SHAPE, "parts": PARTS, "jump_tolerance": JUMP_TOL,
                       "biharmonic_options": dict(coords.make("biharmonic_bem", SQUARE).params),
                       "seam_points": len(seam), "quick": quick},
        "measured": measured, "claims": claims,
    }
    return write_result(out_dir, NAME, result, fig)
