"""Validation: each condition of the Hermite property (paper Eq. 7), for every scheme, under
refinement.

For every registered scheme and the cages square (convex), L-shape, star and comb, at many
boundary points (8 per edge, off the BEM's virtual vertices), as the scheme is refined along
its own ladder (virtual vertices for BEM, ``max_area`` for FEM, quadrature for Hermite mean
value):

* ``lagrange``   max |α_j(v_i) - δ_ij|
* ``alpha_hat``  max |α_j - hat_j| on the edges
* ``beta``       max |β_j| / |e_j| on the edges                       (schemes with β)
* ``dalpha_dn``  max |e_j| |∂α_i/∂n| at 1e-3 |e_j| inside the edges    (schemes with β and ∇)
* ``dbeta_dn``   max |∂β_j/∂n - δ_ij| at 1e-3 |e_i| inside edge i       (schemes with β and ∇)

plus, for ``biharmonic_bem``, the profile of ∂β_0/∂n along the inward normal from the midpoint
of the square's edge 0 (where the boundary layer shows), and the same residual for smooth data
(f = x e^x cos y, d its normal derivative averaged per edge) on refined squares.  Rates are
fitted slopes of log(residual) against log(h) (h: refined edge length, or √max_area).
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes
from compare.plotting import plt
from ._common import claim, write_result

NAME = "hermite_properties"
CAGES = ("square", "l_shape", "star", "comb")
TS = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9]) + 0.013
DEPTH = 1e-3  # derivative conditions are measured this far inside, relative to the edge length


def ladders(cage: coords.Cage) -> dict:
    """Refinement ladder per scheme: list of (option dict, h)."""
    c = cage.edge_lengths.max()
    bem = [({"virtual_vertices": k}, c / (k + 1)) for k in (1, 3, 7, 15)]
    # ungraded FEM meshes (grading=0), as when the committed results were made: h is then the
    # mesh size everywhere
    fem = [({"max_area": f * cage.area, "grading": 0.0}, np.sqrt(f * cage.area))
           for f in (1e-2, 3e-3, 1e-3, 3e-4)]
    # Hermite mean value: the quadrature order (its "h" is 1/order; only the quadrature error
    # of the values can change with it, the boundary limits are exact)
    hmv = [({"quadrature_order": q}, 1.0 / q) for q in (4, 6, 8, 12)]
    return {
        "biharmonic_bem": bem, "harmonic_bem": bem,
        # biharmonic_fem without the subtracted vertex singularities, as committed
        "biharmonic_fem": [({**options, "singular": "none"}, h) for options, h in fem],
        "harmonic_fem": fem, "bbw": fem[:3],
        "hermite_mean_value": hmv,
    }


def residuals(scheme) -> dict:
    cage = scheme.cage
    m = cage.m
    pts, edge, t = cage.edge_points(TS)
    hats = cage.hat_functions(edge, t)
    with_grad = scheme.max_derivative >= 1 and scheme.hermite
    res = scheme(pts)
    out = {"lagrange": float(np.abs(scheme(cage.vertices).alpha - np.eye(m)).max()),
           "alpha_hat": float(np.abs(res.alpha - hats).max())}
    if res.beta is not None:
        out["beta"] = float(np.abs(res.beta / cage.edge_lengths).max())
    if with_grad:
        # derivatives are measured just inside (DEPTH x edge length), not on the edge: a scheme
        # may return the Hermite conditions themselves as its on-edge limits (hermite_mean_value
        # does), and then an on-edge measurement would only read them back
        n = cage.normals[edge]
        inner = pts + DEPTH * cage.edge_lengths[edge, None] * n
        res = scheme(inner, derivatives=1)
        out["dalpha_dn"] = float(np.abs(np.einsum("nmk,nk->nm", res.grad_alpha, n) * cage.edge_lengths).max())
        dbn = np.einsum("nmk,nk->nm", res.grad_beta, n)
        dbn[np.arange(len(pts)), edge] -= 1.0
        out["dbeta_dn"] = float(np.abs(dbn).max())
    return out


def fitted_rate(h, values) -> float | None:
    h, values = np.asarray(h, float), np.asarray(values, float)
    ok = values > 0
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(h[ok]), np.log(values[ok]), 1)[0])


def normal_profile(quick: bool) -> dict:
    """∂β_0/∂n (should be 1) at distances δ·c inside the midpoint of the square's edge 0."""
    depths = [1e-4, 1e-3, 1e-2, 5e-2, 1e-1]
    out = {}
    for k in ((3, 15) if quick else (3, 7, 15, 31)):
        scheme = coords.make("biharmonic_bem", shapes.square(), virtual_vertices=k)
        pts = np.array([[0.5 + 0.013, dd] for dd in depths])
        out[str(k)] = scheme(pts, derivatives=1).grad_beta[:, 0, 1].tolist()
    return {"depths_rel": depths, "dbeta0_dn_by_virtual_vertices": out}


def smooth_data(quick: bool) -> dict:
    """|∂f/∂n - d| on the edges for smooth data on refined squares (math note Sec. 3)."""
    def grad(p):
        x, y = p[:, 0], p[:, 1]
        e = np.exp(x)
        return np.column_stack([(1 + x) * e * np.cos(y), -x * e * np.sin(y)])

    rows = []
    for r in (1, 3, 7, 15):
        cage = coords.Cage(coords.Cage(shapes.square()).refine(r).cage.vertices)
        d = cage.normal_derivative_data(grad, 8)
        f = cage.vertices[:, 0] * np.exp(cage.vertices[:, 0]) * np.cos(cage.vertices[:, 1])
        scheme = coords.make("biharmonic_bem", cage)
        pts, edge, _ = cage.edge_points([0.3, 0.513, 0.7])
        g = scheme(pts, derivatives=1).gradient(f, d)
        dn = np.einsum("nk,nk->n", g, cage.normals[edge])
        rows.append({"edges": cage.m, "h": float(cage.edge_lengths.max()),
                     "max_abs_dn_minus_d": float(np.abs(dn - d[edge]).max()),
                     "max_abs_d": float(np.abs(d).max())})
    return {"rows": rows, "rate": fitted_rate([r["h"] for r in rows], [r["max_abs_dn_minus_d"] for r in rows])}


def run(out_dir, quick: bool = False, cage=None, scheme: str | None = None) -> dict:
    """``cage``: (label, Cage) instead of the built-in four; ``scheme``: only this scheme."""
    # quick mode only shortens the finite-element ladders: everything the claims use is the same
    cages = {c: coords.Cage(shapes.builtin(c)) for c in CAGES} if cage is None else dict([cage])
    names = coords.available() if scheme is None else [scheme]
    table = {}
    for cage_name, cage_obj in cages.items():
        ladder = ladders(cage_obj)
        for name in names:
            steps = ladder.get(name, [({}, None)])
            if quick and "max_area" in steps[0][0]:
                steps = steps[:2]
            rows = []
            for options, h in steps:
                rows.append({"options": options, "h": h, **residuals(coords.make(name, cage_obj, **options))})
            entry = {"rows": rows}
            if steps[0][1] is not None:
                entry["rates"] = {key: fitted_rate([r["h"] for r in rows], [r[key] for r in rows])
                                  for key in rows[0] if key not in ("options", "h")}
            table.setdefault(name, {})[cage_name] = entry
    profile = normal_profile(quick)
    smooth = smooth_data(quick)

    conditions = ["alpha_hat", "beta", "dalpha_dn", "dbeta_dn"]
    fig, axes = plt.subplots(1, len(conditions), figsize=(16, 4))
    for ax, key in zip(axes, conditions):
        for name, per_cage in table.items():
            for cage_name, entry in per_cage.items():
                rows = entry["rows"]
                if key not in rows[0] or rows[0]["h"] is None:
                    continue
                ax.loglog([r["h"] for r in rows], [max(r[key], 1e-17) for r in rows], "o-",
                          label=f"{name}/{cage_name}", ms=3)
        ax.set_title(key)
        ax.set_xlabel("h")
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=6)
    fig.suptitle("Hermite conditions (Eq. 7) on the edges under refinement")
    fig.tight_layout()

    claims = []
    lagrange_schemes = [n for n in table if coords.scheme_class(n).lagrange]
    if lagrange_schemes:
        worst_lagrange = max(r["lagrange"] for n in lagrange_schemes for e in table[n].values() for r in e["rows"])
        claims.append(claim("α_j(v_i) = δ_ij for every scheme that promises it (Eq. 7)", "lagrange",
                            worst_lagrange, 1e-8, worst_lagrange <= 1e-8))
    bem = table.get("biharmonic_bem")
    finest = {key: max(e["rows"][-1][key] for e in bem.values()) for key in conditions} if bem else None
    claims += [] if bem is None else [
        claim("biharmonic_bem: β = 0 on the boundary (Eq. 7), at the finest level", "beta",
              finest["beta"], 1e-2, finest["beta"] <= 1e-2),
        claim("biharmonic_bem: α on the edges equals the hat functions, at the finest level", "alpha_hat",
              finest["alpha_hat"], 1e-2, finest["alpha_hat"] <= 1e-2),
        claim("biharmonic_bem: ∂α/∂n = 0 at the boundary (Eq. 7; 1e-3 |e| inside), at the finest level", "dalpha_dn",
              finest["dalpha_dn"], 5e-2, finest["dalpha_dn"] <= 5e-2),
        claim("biharmonic_bem: ∂β_j/∂n = δ_ij at the boundary (Eq. 7; 1e-3 |e| inside), at the finest level", "dbeta_dn",
              finest["dbeta_dn"], 5e-2, finest["dbeta_dn"] <= 5e-2),
    ]
    if bem is not None and smooth["rate"] is not None:
        claims.append(claim("biharmonic_bem: for smooth data ∂f/∂n → d on the edges (rate > 0.5)",
                            "rate", smooth["rate"], 0.5, smooth["rate"] > 0.5))
    result = {
        "parameters": {"cages": list(cages), "schemes": names, "edge_parameters": TS, "quick": quick,
                       "ladders": {n: [o for o, _ in l] for n, l in ladders(coords.Cage(shapes.square())).items()}},
        "table": table, "normal_profile": profile, "smooth_data": smooth, "claims": claims,
        "thresholds": "value conditions: 1e-2 (1% of a unit hat / of the edge length); derivative "
                      "conditions: 5e-2 (5% of a unit normal derivative)",
    }
    return write_result(out_dir, NAME, result, fig)
