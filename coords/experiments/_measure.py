"""Measurements several experiments share: the Eq. 7 residuals on the edges, fitted rates, the
scheme variants a study runs, the boundary-shear samples, and the measurement samples.

The measurement samples are kept apart from the plotting mesh (``coords.compare.plotting.checker_mesh``):
the pictures may change resolution without moving a number, and the numbers come from samples
whose construction and counts are stated in each experiment's JSON (``Sample.describe``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay

import coords
from coords.geometry import triangle_doubled_areas
from coords.deform import cage_map, target_normals
from coords.compare import metrics
from coords.compare.plotting import SOURCE_COLOR, TARGET_COLOR, draw_cage, draw_deformed, figure_title
from ._common import FORMULATIONS, LABELS, claim, off_virtual_vertices

# ---------------------------------------------------------------- Hermite residuals (Eq. 7)
#: Edge parameters of the residual samples (8 per edge); the 0.013 offset keeps them off the
#: dyadic parameters where refinement ladders put virtual vertices.
TS = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9]) + 0.013
#: The inside measurement of the normal derivatives, relative to the edge length.
DEPTH = 1e-3


def residuals(scheme) -> dict:
    """The Eq. 7 residuals of one scheme at the points ``TS`` of every edge (off its virtual
    vertices): ``lagrange`` max |α_j(v_i) - δ_ij|; ``alpha_hat`` max |α - hat| on the edges;
    ``beta`` max |β_j| / |e_j| (schemes with β); ``dalpha_dn`` max |e_j| |∂α/∂n| and
    ``dbeta_dn`` max |∂β_j/∂n - δ_ij| at ``DEPTH`` |e| inside (Hermite schemes with
    derivatives), with ``_edge`` variants as boundary limits on the edges (BEM schemes, whose
    derivatives on an edge are limits of the representation); ``edge_points`` the count."""
    cage = scheme.cage
    m = cage.m
    pts, edge, t = cage.edge_points(TS)
    keep = off_virtual_vertices([scheme], edge, t)
    pts, edge, t = pts[keep], edge[keep], t[keep]
    hats = cage.hat_functions(edge, t)
    with_grad = scheme.max_derivative >= 1 and scheme.hermite
    res = scheme(pts)
    out = {"lagrange": float(np.abs(scheme(cage.vertices).alpha - np.eye(m)).max()),
           "alpha_hat": float(np.abs(res.alpha - hats).max()),
           "edge_points": int(len(pts))}
    if res.beta is not None:
        out["beta"] = float(np.abs(res.beta / cage.edge_lengths).max())
    if with_grad:
        n = cage.normals[edge]
        places = {"": pts + DEPTH * cage.edge_lengths[edge, None] * n}
        if "formulation" in scheme.options:  # BEM: genuine boundary limits on the edges
            places["_edge"] = pts
        for suffix, where in places.items():
            res = scheme(where, derivatives=1)
            out["dalpha_dn" + suffix] = float(
                np.abs(np.einsum("nmk,nk->nm", res.grad_alpha, n) * cage.edge_lengths).max())
            dbn = np.einsum("nmk,nk->nm", res.grad_beta, n)
            dbn[np.arange(len(where)), edge] -= 1.0
            out["dbeta_dn" + suffix] = float(np.abs(dbn).max())
    return out


def fitted_rate(h, values) -> float | None:
    """Least-squares slope of log(values) against log(h) over the positive values (None if
    fewer than two are positive).

    Parameters
    ----------
    h, values : (L,) array_like
    """
    h, values = np.asarray(h, float), np.asarray(values, float)
    ok = values > 0
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(h[ok]), np.log(values[ok]), 1)[0])


def polygon_diameter(v) -> float:
    """Largest distance between two of the (m, 2) vertices ``v`` (the polygon's diameter; the
    ``Cage.diameter`` of the same polygon is its bounding box's diagonal)."""
    v = np.asarray(v, float)
    return float(np.linalg.norm(v[:, None] - v[None], axis=2).max())


# ---------------------------------------------------------------- which variants a study runs
def has_formulations(name: str) -> bool:
    """Whether scheme ``name`` takes the BEM's ``formulation`` option (read from its class)."""
    return "formulation" in coords.scheme_class(name).options


def variants(names) -> list:
    """(key, scheme name, formulation or None) for every scheme: a scheme with the
    ``formulation`` option once per formulation in ``_common.FORMULATIONS`` (key
    ``NAME/FORMULATION``), any other once (key ``NAME``)."""
    out = []
    for name in names:
        if has_formulations(name):
            out += [(f"{name}/{f}", name, f) for f in FORMULATIONS]
        else:
            out.append((name, name, None))
    return out


def variant_label(key: str) -> str:
    """Readable label of a variant key: ``"biharmonic_bem (paper's recipe)"``."""
    name, _, formulation = key.partition("/")
    return f"{name} ({LABELS[formulation]})" if formulation else name


# ---------------------------------------------------------------- boundary shear
#: Boundary-shear samples: edge parameters, and the depth inside the edge (× its length).
SHEAR_TS = (0.25, 0.5, 0.75)
SHEAR_DEPTH = 0.02


def edge_shear(scheme, target, d=None, depth: float = SHEAR_DEPTH, ts=SHEAR_TS) -> np.ndarray:
    """Largest boundary shear (degrees, ``coords.compare.metrics.boundary_shear``) per edge of the
    map (``scheme``, ``target``, ``d``) at the parameters ``ts`` of every edge, ``depth`` times
    the edge length inside.

    Returns
    -------
    (m,) float
    """
    cage = scheme.cage
    on, edge, _ = cage.edge_points(ts)
    pts = on + depth * cage.edge_lengths[edge, None] * cage.normals[edge]
    jac = cage_map(scheme, pts, target, d, derivatives=1).jacobian
    angle = metrics.boundary_shear(jac, cage.normals[edge], target_normals(cage, target)[edge])
    return angle.reshape(cage.m, -1).max(axis=1)



#: Boundary shear (degrees, :func:`edge_shear`) above which a map counts as shearing.
SHEAR_DEG = 5.0


def shear_claim(text: str, measured: dict, shears: bool, **extra) -> dict:
    """The claim ``text`` that a map shears on the boundary (``shears``: its measured
    ``boundary_shear_deg_max`` exceeds :data:`SHEAR_DEG`) or stays aligned with it (at most
    :data:`SHEAR_DEG`); ``extra`` as in ``_common.claim``."""
    value = measured["boundary_shear_deg_max"]
    holds = value > SHEAR_DEG if shears else value <= SHEAR_DEG
    return claim(text, "boundary_shear_deg_max", value, SHEAR_DEG, holds, **extra)

# ---------------------------------------------------------------- measurement samples
#: Interior measurement samples keep at least this many grid steps from the boundary: the
#: texture grid the verdicts were first fixed on kept one step on axis-parallel edges, and a
#: sample next to an edge measures the discretisation's boundary error, not the map's interior.
MARGIN_STEPS = 1.0


@dataclass(frozen=True)
class Sample:
    """Measurement samples of a cage's domain, apart from the plotting mesh.

    Attributes
    ----------
    points : (N, 2) float
        Boundary samples (every vertex and equally spaced points along every edge) followed by
        the interior samples.
    interior : (N,) bool
        Which of ``points`` are interior samples.
    triangles : (T, 3) int
        Counter-clockwise Delaunay triangles of ``points`` inside the cage (for counting
        inverted triangles of a map).
    step : float
        Grid step (user's units).
    """

    points: np.ndarray
    interior: np.ndarray
    triangles: np.ndarray
    step: float

    @property
    def inner(self) -> np.ndarray:
        """(n, 2) the interior samples."""
        return self.points[self.interior]

    def describe(self) -> dict:
        """How the samples were made and their counts, for an experiment's JSON."""
        return {"kind": "cell centres of a square grid at least margin x step inside, equally "
                        "spaced boundary samples, Delaunay triangles",
                "step": self.step, "margin": MARGIN_STEPS * self.step,
                "interior": int(self.interior.sum()), "boundary": int((~self.interior).sum()),
                "triangles": int(len(self.triangles))}


def measurement_sample(cage: coords.Cage, resolution: int) -> Sample:
    """Measurement samples on a grid of ``resolution`` cells along the longer side of the
    bounding box: the cell centres strictly inside and at least ``MARGIN_STEPS`` steps from the
    boundary (the plotting grid of ``coords.compare.plotting.render_mesh`` has its points on the cell
    corners, so no sample is a plotting vertex), boundary samples at most one step apart, and
    their Delaunay triangulation (triangles whose centroid lies outside the cage, or of
    negligible area, dropped).

    Cell centres rather than random samples: the domain sums (e.g. the AHAP energy of
    ``coords.deform.ahap_derivatives``) are then the midpoint rule and keep the cage's
    symmetries; nothing random, so nothing to seed.
    """
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    step = float((hi - lo).max()) / resolution
    xs = np.arange(lo[0] + step / 2, hi[0], step)
    ys = np.arange(lo[1] + step / 2, hi[1], step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    grid = grid[cage.contains(grid, boundary=False)]
    inner = grid[cage.boundary_distance(grid) >= MARGIN_STEPS * step * (1 - 1e-9)]
    per_edge = np.maximum(1, np.ceil(cage.edge_lengths / step).astype(int))
    boundary = np.vstack([cage.vertices[j] + np.arange(k)[:, None] / k * cage.edges[j]
                          for j, k in enumerate(per_edge)])
    pts = np.vstack([boundary, inner])
    tri = Delaunay(pts).simplices
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    area = 0.5 * triangle_doubled_areas(pts, tri)
    tri = np.where((area < 0)[:, None], tri[:, [0, 2, 1]], tri)
    # collinear samples (boundary, grid rows) can give slivers of (near) zero area: they would
    # count as inverted before any map is applied
    keep = (np.abs(area) > 1e-9 * step**2) & cage.contains((a + b + c) / 3, boundary=False)
    interior = np.zeros(len(pts), dtype=bool)
    interior[len(boundary):] = True
    return Sample(pts, interior, tri[keep], step)


# ---------------------------------------------------------------- figures
def draw_maps(axes, tri, source, target, images, titles, name: str, suptitle: str, figure, top: float) -> None:
    """The figure of cage deformations: the source panel (the checkerboard of the plotting mesh
    ``tri``, a ``coords.compare.plotting.checker_mesh``, in place and the cage ``source``, titled
    ``source (name)``), then one panel per key of ``titles`` (key -> title): the checkerboard at
    ``images[key]`` (the mapped vertices of ``tri``, (N, 2)) and the target cage (vertices
    ``target``); the figure titled ``suptitle`` with the paper's ``figure`` number (the panels
    laid out below ``top``, a fraction of the figure height).
    """
    draw_deformed(axes[0], tri, tri.points)
    draw_cage(axes[0], source, color=SOURCE_COLOR)
    axes[0].set_title(f"source ({name})")
    for ax, (key, title) in zip(axes[1:], titles.items()):
        draw_deformed(ax, tri, images[key])
        draw_cage(ax, target, color=TARGET_COLOR)
        ax.set_title(title)
    fig = axes[0].figure
    figure_title(fig, suptitle, figure)
    fig.tight_layout(rect=(0, 0, 1, top))
