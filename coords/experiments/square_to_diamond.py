"""Paper Fig. 8: the unit square mapped to a diamond; harmonic vs biharmonic s_j = 1 vs AHAP.

Set-up (fixed before any outcome was seen): the unit square with its edge midpoints as extra
vertices (8 vertices), so that the target is not an affine image of the source; the target is
the diamond whose tips are the square's edge midpoints, the square's corners going to the
midpoints of the diamond's edges.  Harmonic: ``harmonic_bem``; biharmonic: ``biharmonic_bem``
with d_j = n̂'_j (Sec. 5.1) and with the AHAP choice of s_j (Sec. 5.3); both BEM schemes at their
defaults in both formulations (the accurate default ``formulation="consistent"`` and the paper's
recipe ``formulation="paper"``, 3 virtual vertices per edge), one row of the figure and one set
of claims each.  The AHAP energy is each formulation's own discrete Laplacian operator (the
paper's literal Eq. 20, ``ahap_derivatives``' default); beside it the domain-integral variant
and, for the consistent formulation, Eq. 20 without the vertex singular parts
(``energy="regular"``, finite for the exact coordinates; added after the literal energy's
outcome was seen).  ``checks`` holds the independent checks: NNLS against
scipy.optimize.lsq_linear, Δf against finite differences of the map, the energies of s = 1
along the refinement ladder, and fold and shear against a uniform s.

Metrics: boundary shear = largest angle between J n_j and the target normal at points 2% of
the edge length inside each edge (threshold 5°: below it the map is 'aligned with the
boundary', above it 'shears'); fold-over = fraction of interior samples with det J <= 0 (marked in the figure);
inverted triangles = fraction of the measurement triangulation's triangles whose image is
inverted; the bijectivity claims count only triangles with an interior vertex (the ones with
three boundary vertices sit at the square's corners, which every boundary-interpolating map
flattens onto a straight target segment: zero area, inverted by rounding; the raw fraction is
kept beside as ``inverted_triangles_all``).  The measurement samples (``_measure.measurement_sample``: the centres of a 120-cell
grid per side one step inside, boundary samples, their Delaunay triangulation) are apart from
the texture mesh, which is for the pictures only.  Quick mode is the full run (the samples
decide the bijectivity claims and are the domain-integral AHAP energy's quadrature; a coarser
texture mesh, then also the sample, changed a verdict).
"""

from __future__ import annotations

import numpy as np

import coords
from scipy.optimize import lsq_linear

from coords.deform import (edge_quadrature, ahap_derivatives, ahap_system, cage_map,
                           orthogonal_derivatives, vertex_singular_laplacian)
from coords.compare import metrics
from coords.compare.plotting import TARGET_COLOR, checker_mesh, draw_cage, draw_deformed, figure_title, mark_folds, plt, readable
from ._common import FORMULATIONS, LABELS, bem, bem_settings, claim, explain, labelled, write_result
from ._measure import SHEAR_DEG, SHEAR_DEPTH, edge_shear, measurement_sample, shear_claim

NAME = "square_to_diamond"
PAPER = ("Figure 8: The unit square is mapped to a diamond shape: Harmonic coordinates produce "
         "shears near the boundary. A biharmonic map with s_j = 1 (Section 5.1) overlaps itself "
         "in the middle. A biharmonic As-Harmonic-As-Possible map (Section 5.3) is smooth, "
         "bijective, and perfectly aligned with the boundary.")
#: Density of the measurement samples (points along the side) and of the texture mesh.
MEASURE_RESOLUTION = 120
PLOT_RESOLUTION = 120
#: Half-size of the figure's zoom on the folded samples (the square has side 1).
FOLD_ZOOM = 0.08

SOURCE = np.array([[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [0.5, 1], [0, 1], [0, 0.5]], float)
TARGET = np.array([[0.25, 0.25], [0.5, 0], [0.75, 0.25], [1, 0.5], [0.75, 0.75], [0.5, 1],
                   [0.25, 0.75], [0, 0.5]], float)


def run(out_dir, quick: bool = False) -> dict:
    cage = coords.Cage(SOURCE)
    # the same samples in quick mode: the domain-integral AHAP energy is summed over the
    # interior ones, and a single folded sample decides the bijectivity claims
    sample = measurement_sample(cage, MEASURE_RESOLUTION)
    interior = sample.inner
    # triangles with an interior vertex: the ones with all three vertices on the boundary sit
    # at the square's corners, which every boundary-interpolating map flattens onto a straight
    # target segment (zero image area, inverted by rounding); they measure no fold
    reaching_in = sample.triangles[sample.interior[sample.triangles].any(axis=1)]
    tri = checker_mesh(cage, 0.1, PLOT_RESOLUTION)  # for the pictures only
    pts = tri.points
    measured, claims, settings, ahap, sweeps, checks = {}, [], {}, {}, {}, {}
    fig, axes = plt.subplots(len(FORMULATIONS), 5, figsize=(20, 5.2 * len(FORMULATIONS)), squeeze=False)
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
        if formulation == "consistent":
            # Eq. 20 without the vertex singular parts: finite for the exact
            # coordinates; only the consistent formulation carries those parts
            d_reg, s_reg, energy_reg = ahap_derivatives(biharmonic, TARGET, "regular")
            ahap[formulation].update(ahap_regular_s=s_reg, ahap_regular_energy=energy_reg)
            maps["biharmonic_ahap_regular"] = (biharmonic, d_reg)
        checks[formulation] = _checks(cage, biharmonic, sample, formulation, interior)
        per = measured[formulation] = {}
        for ax, (key, (scheme, d)) in zip(axes[row], maps.items()):
            full = cage_map(scheme, sample.points, TARGET, d, derivatives=0)
            inner = cage_map(scheme, interior, TARGET, d, derivatives=1)
            shear = edge_shear(scheme, TARGET, d)
            det = np.linalg.det(inner.jacobian)
            per[key] = {
                "boundary_shear_deg_max": float(shear.max()), "boundary_shear_deg": shear,
                **metrics.fold_over(inner.jacobian),
                "inverted_triangles": metrics.self_overlap(full.image, sample.triangles),
                "inverted_triangles_off_boundary": metrics.self_overlap(full.image, reaching_in),
                "conformal_distortion": metrics.conformal_distortion(inner.jacobian),
            }
            per[key]["non_bijective_fraction"] = max(per[key]["fold_fraction"],
                                                     per[key]["inverted_triangles_off_boundary"])
            image = cage_map(scheme, pts, TARGET, d, derivatives=0).image
            draw_deformed(ax, tri, image)
            draw_cage(ax, TARGET, color=TARGET_COLOR)
            # the folded samples, where they land (the metric sees them), and a zoom on them
            mark_folds(ax, inner.image[det <= 0], FOLD_ZOOM, tri, image)
            ax.set_title(f"{readable(key)} ({LABELS[formulation]})\nshear {shear.max():.1f}°, "
                         f"folded {per[key]['fold_fraction']:.1%}")
        for ax in axes[row][len(maps):]:
            ax.axis("off")
        h, s1, ah = per["harmonic"], per["biharmonic_s1"], per["biharmonic_ahap"]
        dom = per["biharmonic_ahap_domain"]

        def lab(text):
            return labelled(text, formulation)

        claims += [
            shear_claim(lab("Harmonic coordinates produce shears near the boundary"), h, shears=True),
            claim(lab("A biharmonic map with s_j = 1 overlaps itself in the middle"), "fold_fraction",
                  s1["fold_fraction"], 0.0, s1["fold_fraction"] > 0.0,
                  note="interior samples with det J <= 0"),
            bijective_claim(lab("The AHAP map is bijective (on the sample)"), ah),
            shear_claim(lab("The AHAP map is aligned with the boundary"), ah, shears=False),
            bijective_claim(lab("Domain-integral AHAP variant: bijective (on the sample)"), dom,
                            note2="secondary: the paper's 'integrating over the entire domain' variant"),
            shear_claim(lab("Domain-integral AHAP variant: aligned with the boundary"), dom, shears=False,
                        note="secondary: the paper's 'integrating over the entire domain' variant"),
        ]
        if "biharmonic_ahap_regular" in per:
            reg = per["biharmonic_ahap_regular"]
            note = "Eq. 20 without the vertex singular parts (energy='regular'; issue 19)"
            claims += [bijective_claim(lab("Regular-energy AHAP variant: bijective (on the sample)"), reg,
                                       note2=note),
                       shear_claim(lab("Regular-energy AHAP variant: aligned with the boundary"), reg,
                                   shears=False, note=note)]
        sweep = {}
        LB, LC = biharmonic.laplacian_operator()
        for value in (0.0, 0.25, 0.5, 1.0, 1.5):
            dd = value * d_unit
            lap = np.column_stack([LB @ TARGET[:, k] + LC @ dd[:, k] for k in range(2)])
            sweep[str(value)] = float((lap**2).sum())
        sweeps[formulation] = sweep
    figure_title(fig, "Square to diamond; top: consistent, bottom: paper's recipe; blue: target cage, "
                      "magenta: folded samples", 8)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    result = {
        "paper": PAPER,
        "parameters": {"source": SOURCE, "target": TARGET, "harmonic": "harmonic_bem (same formulation)",
                       "biharmonic": settings, "shear_threshold_deg": SHEAR_DEG,
                       "shear_depth_rel": SHEAR_DEPTH, "samples": sample.describe(), "quick": quick},
        "ahap": ahap, "energy_vs_uniform_s": sweeps, "checks": checks,
        "explanation": _explanation(measured, ahap, sweeps),
        "measured": measured, "claims": explain(claims, _whys(measured, ahap, checks)),
    }
    return write_result(out_dir, NAME, result, fig)


def bijective_claim(text: str, measured: dict, note2: str | None = None) -> dict:
    """``non_bijective_fraction`` = max of the interior fold fraction and the inverted
    measurement triangles with an interior vertex (the raw inverted fraction beside it)."""
    note = ("max of fold_fraction (interior samples) and inverted_triangles_off_boundary "
            "(measurement triangles with an interior vertex)") + (f"; {note2}" if note2 else "")
    value = measured["non_bijective_fraction"]
    return claim(text, "non_bijective_fraction", value, 0.0, value == 0.0, note=note,
                 inverted_triangles_all=measured["inverted_triangles"])


#: Sample resolutions (cells along the side) of the domain-energy ladder in :func:`_checks`.
DOMAIN_RESOLUTIONS = (40, 80, 160)
#: Depths (relative to the edge length) of the shear profile in :func:`_checks`.
SHEAR_DEPTHS = (0.001, 0.005, 0.02)
#: Uniform stretches of the sweep in :func:`_checks` (fold onset and shear against s).
UNIFORM_S = (0.25, 0.5, 0.75, 1.0, 1.1, 1.15, 1.2, 1.25, 1.5, 2.0, 3.0)
#: Step of the finite differences (5-point Laplacian) and the two depths of the boundary
#: extrapolation, in the square's units; quadrature points this far from every vertex are
#: compared (the singular parts defeat a finite difference next to a vertex).
FD_STEP, FD_DEPTHS, FD_AWAY = 2e-4, (0.004, 0.008), 0.05


def _checks(cage, biharmonic, sample, formulation, interior) -> dict:
    """Independent checks of the AHAP machinery on this set-up: the NNLS against a
    bounded least-squares solve, the Laplacian against finite differences of the map, the
    energies along the refinement ladder, and fold and shear against a uniform s."""
    from ._common import ladders, largest_subedge
    from ._measure import fitted_rate

    out = {"nnls_vs_lsq_linear": {}}
    energies = ["boundary", "domain"] + (["regular"] if formulation == "consistent" else [])
    for energy in energies:
        A, b, _ = ahap_system(biharmonic, TARGET, energy, interior if energy == "domain" else None)
        _, s, e = ahap_derivatives(biharmonic, TARGET, energy, interior if energy == "domain" else None)
        q = lsq_linear(A, b, bounds=(0, np.inf), method="bvls", tol=1e-14)
        out["nnls_vs_lsq_linear"][energy] = {
            "s_difference_max": float(np.abs(q.x - s).max()),
            "energy_relative_difference": float(abs(2 * q.cost - e) / max(e, 1e-300))}
    # the energies of s = 1 under refinement: Eq. 20 grows, the regular one converges
    d1 = orthogonal_derivatives(cage, TARGET)
    ladder = {"h": [], "eq20": [], "regular": []}
    for options in ladders(cage)[formulation][:3]:
        scheme = bem("biharmonic_bem", cage, formulation, **options)
        LB, LC = scheme.laplacian_operator()
        ladder["h"].append(largest_subedge(scheme))
        ladder["eq20"].append(float(((LB @ TARGET + LC @ d1) ** 2).sum()))
        if formulation == "consistent":
            A, b, n = ahap_system(scheme, TARGET, "regular")
            ladder["regular"].append(float(((A @ np.ones(cage.m) - b) ** 2).sum()))
    ladder["eq20_rate"] = fitted_rate(ladder["h"], ladder["eq20"])
    out["energy_at_s1_vs_h"] = ladder
    # the domain integral of |Δf|² at s = 1 on finer and finer samples (mean times area): it
    # keeps growing, like log(1/step), because Δf ~ 1/r near the vertices
    res_ladder = {}
    for resolution in DOMAIN_RESOLUTIONS:
        inner = measurement_sample(cage, resolution).inner
        r = biharmonic(inner, derivatives=2)
        lap = (np.einsum("nmaa->nm", r.hess_alpha) @ TARGET + np.einsum("nmaa->nm", r.hess_beta) @ d1)
        res_ladder[str(resolution)] = float(cage.area * np.mean(np.sum(lap**2, axis=1)))
    out["domain_energy_at_s1_vs_resolution"] = res_ladder
    # second route: Δf by finite differences of the map (s = 1)
    def image(q):
        return cage_map(biharmonic, q, TARGET, d1, derivatives=0).image

    def fd_laplacian(q):
        h = FD_STEP
        return (image(q + [h, 0]) + image(q - [h, 0]) + image(q + [0, h]) + image(q - [0, h])
                - 4 * image(q)) / h**2

    def laplacian(q):
        res = biharmonic(q, derivatives=2)
        return (np.einsum("nmaa->nm", res.hess_alpha) @ TARGET
                + np.einsum("nmaa->nm", res.hess_beta) @ d1)

    inner = interior[:: max(1, len(interior) // 300)]
    fd, an = fd_laplacian(inner), laplacian(inner)
    out["interior_fd_laplacian_relative_difference_max"] = float(np.abs(fd - an).max() / np.abs(an).max())
    quad, edge, w = edge_quadrature(biharmonic)
    away = np.linalg.norm(quad[:, None] - SOURCE[None], axis=2).min(axis=1) > FD_AWAY
    quad, edge, w = quad[away], edge[away], w[away]
    n_in = cage.normals[edge]
    a, b = FD_DEPTHS
    extrapolated = (b * fd_laplacian(quad + a * n_in) - a * fd_laplacian(quad + b * n_in)) / (b - a)
    on_edge = laplacian(quad)
    out["boundary_fd_laplacian_relative_difference_max"] = float(
        np.abs(extrapolated - on_edge).max() / np.abs(on_edge).max())
    if formulation == "consistent":
        S0, S = vertex_singular_laplacian(cage, quad, TARGET)
        singular = S0 + np.einsum("j,njk->nk", np.ones(cage.m), S)
        ww = w / w.sum()
        e_fd = float(np.sum(ww[:, None] * (extrapolated - singular) ** 2))
        e_an = float(np.sum(ww[:, None] * (on_edge - singular) ** 2))
        out["regular_energy_away_from_vertices"] = {"analytic": e_an, "finite_differences": e_fd,
                                                    "relative_difference": abs(e_fd - e_an) / e_an}
    # fold onset and shear against a uniform s
    res = biharmonic(interior, derivatives=1)
    centre = biharmonic(np.array([[0.5, 0.5]]), derivatives=1)
    sweep = {}
    for value in UNIFORM_S:
        d = value * d1
        det = np.linalg.det(res.gradient(TARGET, d))
        folded = interior[det <= 0]
        sweep[str(value)] = {
            "fold_fraction": float(np.mean(det <= 0)), "min_det": float(det.min()),
            "boundary_shear_deg_max": float(edge_shear(biharmonic, TARGET, d).max()),
            # where the folds are: the nearest folded sample to the square's centre
            "fold_distance_from_centre_min": float(np.linalg.norm(folded - 0.5, axis=1).min())
            if len(folded) else None,
            "det_at_centre": float(np.linalg.det(centre.gradient(TARGET, d))[0])}
    out["uniform_s"] = sweep
    # alignment where the claim is about, the boundary itself: J n ∥ n' holds on the edges for
    # every s > 0 (Eq. 7), so the shear falls to 0 toward them; how fast it grows inward is
    # what the 2%-deep metric reads
    out["shear_deg_max_at_depth"] = {
        str(value): {str(depth): float(edge_shear(biharmonic, TARGET, value * d1, depth=depth).max())
                     for depth in SHEAR_DEPTHS}
        for value in (0.25, 1.0, 1.15, 1.5)}
    bijective = [float(k) for k, v in sweep.items() if v["fold_fraction"] == 0]
    out["largest_bijective_uniform_s"] = max(bijective)
    out["least_shear_of_a_bijective_uniform_s"] = min(
        v["boundary_shear_deg_max"] for v in sweep.values() if v["fold_fraction"] == 0)
    return out


def _whys(measured, ahap, checks) -> dict:
    """Category and why of every claim that fails here, from the measured numbers."""
    out = {}
    for f in FORMULATIONS:
        m, a, c = measured[f], ahap[f], checks[f]
        lab = lambda text: labelled(text, f)  # noqa: E731
        lad, nn = c["energy_at_s1_vs_h"], c["nnls_vs_lsq_linear"]
        sweep = c["uniform_s"]
        exact = checks["consistent"]["domain_energy_at_s1_vs_resolution"]  # carries the 1/r parts
        dom_ladder = ", ".join(f"{v:.4g}" for v in exact.values())
        near = {k: v["0.005"] for k, v in c["shear_deg_max_at_depth"].items()
                if sweep[k]["fold_fraction"] == 0}
        near_s = min(near, key=near.get)
        near_value = near[near_s]
        folding = [float(k) for k, v in sweep.items() if v["fold_fraction"] > 0]
        onset = f"{min(folding):g}" if folding else "none of the sweep"
        first_fold = sweep[str(min(folding))] if folding else {"fold_distance_from_centre_min": float("nan")}
        solver = (f"NNLS agrees with a bounded least-squares solve (scipy lsq_linear, BVLS) to "
                  f"{max(v['s_difference_max'] for v in nn.values()):.1g} in s")
        fd = (f"Δf agrees with finite differences of the map to "
              f"{c['interior_fd_laplacian_relative_difference_max']:.1g} (interior, relative) and "
              f"{c['boundary_fd_laplacian_relative_difference_max']:.1g} (boundary, extrapolated, "
              f"{FD_AWAY} from the vertices)")
        eq20 = ", ".join(f"{e:.4g}" for e in lad["eq20"])
        hs = ", ".join(f"{h:.3g}" for h in lad["h"])
        ah = m["biharmonic_ahap"]
        literal = (f"Eq. 20 as the paper discretises it is not a finite quantity of the exact "
                   f"coordinates: at s = 1 it is {eq20} for h = {hs} (grows like "
                   f"h^{lad['eq20_rate']:.2f}; for the exact coordinates Δf ~ 1/r on the boundary "
                   f"at every vertex where d jumps, and ∫ r^-2 ds diverges like 1/h), and its s-dependent part is dominated by those "
                   f"jumps, which s = 0 removes; NNLS returns s = {np.round(a['ahap_s'], 3).tolist()} "
                   f"({solver}; {fd}). s = 0 sets J n = 0 on the boundary")
        out[lab("The AHAP map is bijective (on the sample)")] = ("method", (
            f"{literal}, a degenerate map that folds {ah['fold_fraction']:.2%} of the interior "
            f"samples (min det J {ah['min_det']:.3g}). The code is checked and the metric sees the "
            f"folds (marked in the figure); the finding is about the literal Eq. 20."))
        out[lab("The AHAP map is aligned with the boundary")] = ("method", (
            f"{literal}, so J n has no direction there and the shear 2% inside is "
            f"{ah['boundary_shear_deg_max']:.1f}°. A finding about the literal Eq. 20."))
        s1 = m["biharmonic_s1"]
        out[lab("A biharmonic map with s_j = 1 overlaps itself in the middle")] = ("setup", (
            f"With the inscribed diamond (the square's edge midpoints as its tips, fixed "
            f"beforehand) the s_j = 1 map has min det J {s1['min_det']:.3g} > 0 on every interior "
            f"sample; of the uniform s {', '.join(sweep)} the first to fold is {onset} (largest "
            f"bijective one {c['largest_bijective_uniform_s']:g}), near the diamond's tips (nearest "
            f"folded sample {first_fold['fold_distance_from_centre_min']:.2f} from the centre); the "
            f"folds approach the middle only around s = 3 (det J at the centre "
            f"{sweep['3.0']['det_at_centre']:.2g} there, {sweep['2.0']['det_at_centre']:.2g} at s = 2). The map is linear in (target, d), so a "
            f"diamond k times the inscribed one with s = 1 is the inscribed one with s = 1/k: the "
            f"sweep covers every diamond size (the circumscribed diamond, k = 2, is s = 0.5: no "
            f"fold), and a fold in the middle needs a diamond about a third of the inscribed size. The paper gives its diamond only as a "
            f"picture."))
        dom = m["biharmonic_ahap_domain"]
        reach = (f"no bijective uniform s is aligned: the uniform s sweep folds from s = {onset} on "
                 f"and the least 2%-inside shear of a bijective uniform s is "
                 f"{c['least_shear_of_a_bijective_uniform_s']:.1f}° (s = "
                 f"{c['largest_bijective_uniform_s']:g}); 0.5% inside, the least shear of a "
                 f"bijective one is {near_value:.1f}° (s = {near_s}), but no AHAP energy picks it; "
                 f"by the set-up's symmetry every AHAP variant returns a uniform s")
        if not dom["non_bijective_fraction"] == 0:
            out[lab("Domain-integral AHAP variant: bijective (on the sample)")] = ("method", (
                f"The domain-integral variant picks s = {a['ahap_domain_s'][0]:.3g} and folds "
                f"{dom['fold_fraction']:.2%} of the samples."))
        out[lab("Domain-integral AHAP variant: aligned with the boundary")] = ("method", (
            f"The domain sum picks s = {a['ahap_domain_s'][0]:.3g} for every edge (Δf ~ 1/r inside "
            f"near each vertex, so the exact domain integral diverges too, like log(1/h): at s = 1 "
            f"the consistent formulation's is {dom_ladder} on samples of {', '.join(exact)} cells "
            f"per side, a constant step per halving, and the sample's resolution weighs the vertices); the map is bijective ({dom['fold_fraction']:.0%} "
            f"folded, no inverted triangle with an interior vertex), but with J n = "
            f"{a['ahap_domain_s'][0]:.2f} n' the shear 2% inside is {dom['boundary_shear_deg_max']:.1f}°; "
            f"{reach}."))
        if "biharmonic_ahap_regular" in m:
            reg = m["biharmonic_ahap_regular"]
            rl = ", ".join(f"{e:.4g}" for e in lad["regular"])
            chk = c["regular_energy_away_from_vertices"]
            regular = (f"Eq. 20 without the vertex singular parts is finite for the exact "
                       f"coordinates (at s = 1: {rl} for h = {hs}; away from the vertices it agrees "
                       f"with finite differences of the map to {chk['relative_difference']:.1g}) and "
                       f"picks s = {a['ahap_regular_s'][0]:.3g} for every edge")
            if reg["non_bijective_fraction"] > 0:
                out[lab("Regular-energy AHAP variant: bijective (on the sample)")] = ("method", (
                    f"{regular}; that stretch folds {reg['fold_fraction']:.2%} of the interior "
                    f"samples near the diamond's tips (min det J {reg['min_det']:.3g}): {reach}. "
                    f"Harmonicity (in any of the three energies) and bijectivity pull s apart here."))
            if reg["boundary_shear_deg_max"] > SHEAR_DEG:
                prof = c["shear_deg_max_at_depth"]["1.5"]
                out[lab("Regular-energy AHAP variant: aligned with the boundary")] = ("method", (
                    f"{regular}; the shear 2% inside is {reg['boundary_shear_deg_max']:.1f}°. On the "
                    f"edges themselves J n ∥ n' for every s > 0 (at s = 1.5 the shear is "
                    f"{', '.join(f'{v:.2f}° at {float(k):.1%}' for k, v in prof.items())} of the edge "
                    f"inside), so 'perfectly aligned' in the limit is automatic for d = s n' and the "
                    f"2%-deep metric (fixed beforehand) reads how fast it is lost inward; {reach}."))
    return out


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
