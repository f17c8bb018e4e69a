"""Finite-element schemes (harmonic_fem, biharmonic_fem, bbw) and the coords.fem package.

Real libigl calls throughout; meshes that make libigl fail are built by hand.
"""

from __future__ import annotations

import warnings

import igl
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import coords
from coords import evaluation, fem, shapes
from coords.cage import INSIDE
from conftest import interior_points
from fem_checks import triangle_centroids
from coords.compare.accuracy import reflex_corner_points
from conftest import interior_points

FEM_SCHEMES = ["harmonic_fem", "biharmonic_fem", "bbw"]
ALL_FEM_SCHEMES = FEM_SCHEMES + ["biharmonic_plate"]
# a hand-made mesh of the unit square: 4 corners, centre, 4 edge midpoints, 8 triangles
SQUARE_V = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5],
                     [0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5]], float)
SQUARE_F = np.array([[0, 5, 4], [5, 1, 4], [1, 6, 4], [6, 2, 4],
                     [2, 7, 4], [7, 3, 4], [3, 8, 4], [8, 0, 4]])


@pytest.fixture(scope="module")
def built():
    cache = {}

    def get(name, cage_name="l_shape", reverse=False, **options):
        key = (name, cage_name, reverse, tuple(sorted(options.items())))
        if key not in cache:
            v = shapes.builtin.vertices(cage_name)
            cache[key] = coords.make(name, v[::-1] if reverse else v, **options)
        return cache[key]

    return get


def square_cage():
    return coords.Cage(shapes.square())


# ---------------------------------------------------------------------- promises on both orientations
@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("name", FEM_SCHEMES)
def test_promises_hold_for_both_orientations(built, name, reverse):
    scheme = built(name, "l_shape", reverse)
    cage, tol = scheme.cage, scheme.tolerance
    assert cage.is_ccw != reverse
    pts = interior_points(cage, 500, seed=11)
    res = scheme(pts)
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= tol
    if scheme.linear_precision:
        recon = res.alpha @ cage.vertices + (0 if res.beta is None else res.beta @ cage.normals)
        assert np.abs(recon - pts).max() <= tol * cage.diameter
    if scheme.nonnegative:
        assert res.alpha.min() >= -tol
    at_vertices = scheme(cage.vertices)
    assert np.array_equal(at_vertices.alpha, np.eye(cage.m))
    epts, edge, t = cage.edge_points([0.013, 0.25, 0.5, 0.9])
    on_edges = scheme(epts)
    # on the edges the P1 interpolant is the hat function: one rounding (measured 1.1e-16)
    assert np.abs(on_edges.alpha - cage.hat_functions(edge, t)).max() <= 1e-15
    if scheme.hermite:
        assert not on_edges.beta.any() and not at_vertices.beta.any()


@pytest.mark.parametrize("name", FEM_SCHEMES)
def test_clockwise_cage_gives_the_same_coordinates(built, name):
    """Reversing the vertex order only permutes the coordinates (Triangle makes the same mesh).
    biharmonic_fem's σ is measured from the other edge of each vertex then, which changes it by
    a linear function that the remainder's solve reproduces to rounding (measured 1.5e-12)."""
    ccw, cw = built(name, "l_shape"), built(name, "l_shape", reverse=True)
    pts = interior_points(ccw.cage, 200, seed=12)
    a, b = ccw(pts), cw(pts)
    tol = 1e-12 if ccw.singularities is None else 5e-12
    assert np.abs(a.alpha - b.alpha[:, ::-1]).max() <= tol
    if a.beta is not None:  # edge k of the reversed cage is edge m - 2 - k of the original
        m = ccw.cage.m
        assert np.abs(a.beta[:, [(m - 2 - k) % m for k in range(m)]] - b.beta).max() <= tol


def test_biharmonic_identity_pins_the_inward_normal_sign(built):
    """Σ α_j v_j + β_j n_j = x with the inward normals; with outward normals it fails badly."""
    for reverse in (False, True):
        scheme = built("biharmonic_fem", "star", reverse)
        cage = scheme.cage
        pts = interior_points(cage, 300, seed=13)
        res = scheme(pts)
        inward = res.alpha @ cage.vertices + res.beta @ cage.normals
        outward = res.alpha @ cage.vertices - res.beta @ cage.normals
        assert np.abs(inward - pts).max() <= scheme.tolerance * cage.diameter
        assert np.abs(outward - pts).max() > 1e-2 * cage.diameter
        # and the gradient of the reproduction is the identity matrix (piecewise constant)
        grad = scheme(pts, derivatives=1)
        jac = (np.einsum("nmd,mk->nkd", grad.grad_alpha, cage.vertices)
               + np.einsum("nmd,mk->nkd", grad.grad_beta, cage.normals))
        # per-triangle gradients of the reproduced identity: rounding of the solve (measured 3.5e-12)
        assert np.abs(jac - np.eye(2)).max() <= 1e-9


# ---------------------------------------------------------------------- against libigl and the BEM
def test_natural_boundary_reproduces_igl_harmonic_k2(built):
    """boundary='natural' is libigl's k = 2 weights, never subtracted (its ``singular`` reads
    'none'); they are the α of the unsubtracted clamped solve."""
    natural = built("biharmonic_fem", "star", boundary="natural")
    clamped = built("biharmonic_fem", "star", singular="none")
    mesh = natural.mesh
    reference = igl.harmonic(mesh.vertices, mesh.triangles, mesh.boundary, mesh.boundary_hats, 2)
    # ours and libigl's harmonic solve of the same system: rounding (measured 1.7e-12)
    assert np.abs(natural.nodal["alpha"] - reference).max() <= 1e-10
    assert natural.params["singular"] == "none" and natural.singularities is None
    assert "singular='none'" in natural.context
    # the clamped α has zero normal derivative too: the same α, only β is added
    # the same α in both (measured 0)
    assert np.abs(clamped.nodal["alpha"] - natural.nodal["alpha"]).max() <= 1e-12
    assert not natural.hermite and not natural.linear_precision
    assert type(natural).hermite and clamped.hermite
    pts = interior_points(natural.cage, 100, seed=14)
    res = natural(pts)
    assert res.beta is None
    recon = res.alpha @ natural.cage.vertices
    assert np.abs(recon - pts).max() > 1e-2  # not linearly precise without β


def test_refinement_brings_fem_closer_to_bem():
    """FEM and BEM coordinates agree better as both are refined (interior points of the square).

    Measured (max over 400 points at least 0.1 diameters inside; BEM virtual vertices 3, 7,
    15, 31 with FEM triangle areas at most area/250, /1000, /4000, /16000): biharmonic α 2.7e-2, 1.2e-2,
    1.1e-2, 8.4e-3; β/diameter 1.7e-2, 1.2e-2, 9.8e-3, 7.8e-3; harmonic 2.2e-3, 4.3e-4,
    1.3e-4, 2.3e-5.  The FEM alone converges at O(h²) (biharmonic α 1.7e-3, 5.0e-4, 1.2e-4
    against area/64000 at area/500, /2000, /8000); the biharmonic BEM, whose hat data are
    incompatible with zero normal derivatives at the corners, converges slowly and dominates.
    """
    cage = square_cage()
    pts = interior_points(cage, 400, seed=7, margin=0.1 * cage.diameter)
    diffs = []
    for virtual, fraction in [(3, 250), (15, 4000)]:
        area = cage.area / fraction / cage.diameter**2
        bem = coords.make("biharmonic_bem", cage, min_subedges_per_edge=virtual + 1)(pts)
        fem_ = coords.make("biharmonic_fem", cage, max_triangle_area=area)(pts)
        hbem = coords.make("harmonic_bem", cage, min_subedges_per_edge=virtual + 1)(pts)
        hfem = coords.make("harmonic_fem", cage, max_triangle_area=area)(pts)
        diffs.append((np.abs(fem_.alpha - bem.alpha).max(),
                      np.abs(fem_.beta - bem.beta).max() / cage.diameter,
                      np.abs(hfem.alpha - hbem.alpha).max()))
    (a0, b0, h0), (a1, b1, h1) = diffs
    assert a1 < 0.5 * a0 and a1 < 2e-2
    assert b1 < 0.7 * b0 and b1 < 2e-2
    assert h1 < 0.1 * h0 and h1 < 2e-4


def test_harmonic_fem_matches_harmonic_bem_away_from_corners(built):
    scheme = built("harmonic_fem", "square")
    pts = interior_points(scheme.cage, 200, seed=8, margin=0.1 * scheme.cage.diameter)
    bem = coords.make("harmonic_bem", scheme.cage, min_subedges_per_edge=16)(pts)
    # the FEM's O(h²) error at this mesh, as measured in the test above (measured 1.6e-4)
    assert np.abs(scheme(pts).alpha - bem.alpha).max() < 5e-4


@pytest.mark.parametrize("cage_name", ["l_shape", "star", "comb"])
def test_harmonic_fem_meshes_satisfy_the_maximum_principle(built, cage_name):
    """Non-negativity rests on ≥ 0 cotangent weights in the interior rows (-L_II an M-matrix)."""
    mesh = built("harmonic_fem", cage_name).mesh
    L, _ = fem.laplacian_and_mass(mesh, "test")
    rows = L[mesh.interior].tocoo()
    # cotangent weights ≥ 0 up to rounding on a Delaunay mesh
    assert rows.data[mesh.interior[rows.row] != rows.col].min() >= -1e-12


# ---------------------------------------------------------------------- graded meshes
def test_grading_reduces_the_error_next_to_a_reflex_corner():
    """Against the level-1 references (estimated errors 9e-6 harmonic, 7.5e-5 biharmonic), at 97
    points 0.1-0.35 from the L's reflex corner: harmonic_fem 1.5e-2 ungraded (3196 triangles),
    1.3e-3 with the default grading 0.75 (5798); biharmonic_fem 7.5e-3 and 7.8e-4 (α and
    β/diameter; 2.6e-2 and 1.6e-3 unsubtracted); biharmonic_plate 1.0e-2 and 2.2e-4 (2.4e-2
    and 1.4e-3): ``python -m experiments.singular_convergence --reflex-corner --grading 0 0.75
    --level 1``."""
    from coords.compare.reference import clamped_plate_reference, harmonic_reference

    cage, pts = reflex_corner_points()
    assert len(pts) == 97
    harmonic = harmonic_reference(cage, pts, level=1)
    plate = clamped_plate_reference(cage, pts, level=1)
    for name, ref in (("harmonic_fem", harmonic), ("biharmonic_fem", plate), ("biharmonic_plate", plate)):
        errors = []
        for grading in (0.0, None):
            options = {} if grading is None else {"grading": grading}
            res = coords.make(name, cage, **options)(pts)
            err = np.abs(res.alpha - ref.alpha).max()
            if res.beta is not None:
                err = max(err, np.abs(res.beta - ref.beta).max() / cage.diameter)
            errors.append(err)
        assert errors[1] <= 0.15 * errors[0] and errors[1] <= 2e-3, (name, errors)


@pytest.mark.parametrize("cage_name", ["l_shape", "pants", "star"])
def test_graded_meshes_meet_their_target_sizes(cage_name):
    """Every triangle is within its target area (the rounds' stopping rule), the mesh is much
    finer at the vertices than far from them, and still a 30° quality mesh except where the
    cage's own angles are smaller."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    max_area = cage.area / 2000
    mesh = fem.triangulate(cage, max_area, "test", grading=0.75)
    corners = mesh.vertices[mesh.triangles]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    areas = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    assert (areas <= fem.target_areas(cage, corners.mean(axis=1), max_area, 0.75)).all()
    at_vertex = np.isin(mesh.triangles, np.flatnonzero(cage.classify(mesh.vertices)[0] == 2)).any(axis=1)
    # graded: triangles at the vertices far below the maximum (measured 2.7e-9 vs 3.7e-5)
    assert areas[at_vertex].max() <= 0.05 * max_area
    lengths = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)
    cosines = np.einsum("tkd,tkd->tk", np.roll(corners, -1, axis=1) - corners, np.roll(corners, 1, axis=1) - corners)
    angles = np.degrees(np.arccos(np.clip(cosines / (lengths * np.roll(lengths, -1, axis=1)), -1, 1)))
    # angles from arccos: rounding margin 1e-6 degree
    small = angles.min(axis=1) < fem.MIN_ANGLE - 1e-6
    assert not small[~at_vertex].any() or np.degrees(cage.interior_angles).min() < fem.MIN_ANGLE


def test_graded_meshing_reports_rounds_that_do_not_finish(monkeypatch):
    from coords.fem import meshing

    monkeypatch.setattr(meshing, "_MAX_GRADING_ROUNDS", 1)
    with pytest.raises(RuntimeError, match=r"ctx: graded meshing did not finish in 1 rounds "
                                           r"\(\d+ of \d+ triangles still above their target area\)"):
        fem.triangulate(coords.Cage(shapes.l_shape()), 0.01, "ctx", grading=0.75)


def test_ungraded_mesh_is_one_triangle_call_on_the_cage():
    """grading = 0 keeps the former meshes: Triangle on the cage vertices alone."""
    cage = coords.Cage(shapes.l_shape())
    mesh = fem.triangulate(cage, cage.area / 2000, "test", grading=0.0)
    V, F, *_ = igl.triangle.triangulate(
        cage.vertices, np.column_stack([np.arange(6), (np.arange(6) + 1) % 6]).astype(np.int64),
        flags=f"pq{fem.MIN_ANGLE}a{cage.area / 2000:f}Q")
    assert np.array_equal(mesh.vertices, V) and np.array_equal(mesh.triangles, F)


@pytest.mark.parametrize("relabel", [lambda v: v[::-1], lambda v: np.roll(v, 3, axis=0),
                                     lambda v: np.roll(v[::-1], 5, axis=0)],
                         ids=["reversed", "rolled", "reversed-rolled"])
def test_relabelled_cages_get_the_same_graded_mesh(relabel):
    cage = coords.Cage(shapes.pants())
    a = fem.triangulate(cage, cage.area / 500, "test", grading=0.75)
    b = fem.triangulate(coords.Cage(relabel(shapes.pants())), cage.area / 500, "test", grading=0.75)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)


def test_local_widths_measure_channels_and_wedges():
    """Across the pants' gap-side legs and the comb's teeth: the distance between facing edges."""
    comb = coords.Cage(shapes.comb())  # teeth 0.3 wide
    width = fem.local_widths(comb, np.array([[0.15, 1.0], [0.1, 0.9]]))
    # comb teeth and unit square widths: exact (measured 0); bound 1e-14, ~50 ulp of 1
    assert np.allclose(width, 0.3, rtol=0, atol=1e-14)
    square = coords.Cage(shapes.square())
    assert np.allclose(fem.local_widths(square, np.array([[0.2, 0.5], [0.5, 0.3]])), 1.0, rtol=0, atol=1e-14)


# ---------------------------------------------------------------------- evaluation details
@pytest.mark.parametrize("name, options", [("harmonic_fem", {}), ("biharmonic_fem", {"singular": "none"}),
                                           ("biharmonic_fem", {})])
def test_values_at_mesh_vertices_and_edge_midpoints(built, name, options):
    """Points on interior mesh vertices and edges: the nodal values and their averages, plus σ
    where the scheme subtracts it (``nodal`` then holds the remainders)."""
    scheme = built(name, "star", **options)
    mesh = scheme.mesh
    to_caller = lambda q: scheme.center + scheme.scale * q  # noqa: E731

    def singular(q):
        if scheme.singularities is None:
            return {key: 0.0 for key in scheme.nodal}
        values = scheme.singularities.evaluate(q)[0]
        m = scheme.cage.m
        return {"alpha": values[:, :m], "beta": values[:, m:] * scheme.scale}

    q = mesh.vertices[mesh.interior]
    res = scheme(to_caller(q))
    # the nodal values plus σ at mesh vertices: rounding (measured 3.3e-15)
    assert np.abs(res.alpha - scheme.nodal["alpha"][mesh.interior] - singular(q)["alpha"]).max() <= 1e-13
    F = mesh.triangles
    a, b = F[:, 0], F[:, 1]
    inner = np.isin(a, mesh.interior) & np.isin(b, mesh.interior)
    a, b = a[inner], b[inner]
    q = 0.5 * (mesh.vertices[a] + mesh.vertices[b])
    res = scheme(to_caller(q), derivatives=1)
    sigma = singular(q)
    for key in scheme.nodal:
        want = 0.5 * (scheme.nodal[key][a] + scheme.nodal[key][b]) + sigma[key]
        # edge midpoints: mean of two nodal values plus σ, rounding (measured 3.1e-15)
        assert np.abs(getattr(res, key) - want).max() <= 1e-13 * (1 if key == "alpha" else scheme.scale)
    assert (scheme.singularities is None) == (options.get("singular") == "none" or name == "harmonic_fem")


@pytest.mark.parametrize("name", FEM_SCHEMES)
def test_gradients_are_the_triangle_gradients(built, name):
    """Finite differences inside one triangle (step 1e-5 x its size: biharmonic_fem adds the
    non-polynomial σ, whose Hessian varies like 1/r next to the cage vertices), and inner
    limits on the edges."""
    scheme = built(name, "l_shape")
    centroids, h = triangle_centroids(scheme, 37, 1e-5)
    res = scheme(centroids, derivatives=1)
    for axis, step in enumerate(np.eye(2)):
        fd = (scheme(centroids + h * step).alpha - scheme(centroids - h * step).alpha) / (2 * h)
        # central differences inside one triangle, h = 1e-5·size (measured 53% of the bound)
        assert np.abs(fd - res.grad_alpha[..., axis]).max() <= 1e-6 * (1 + np.abs(fd).max())
    cage = scheme.cage
    epts, edge, _ = cage.edge_points([0.213, 0.4871, 0.7719])  # off the mesh vertices
    on_edge = scheme(epts, derivatives=1)
    # 1e-11 inside: σ's gradient (biharmonic_fem) moves by its Hessian (~1/r) times the offset
    nearby = scheme(epts + 1e-11 * cage.normals[edge], derivatives=1)
    # σ's gradient 1e-11 inside moves by O(1e-11/r): measured 1e-10 relative
    assert np.abs(on_edge.grad_alpha - nearby.grad_alpha).max() <= 1e-9 * np.abs(nearby.grad_alpha).max()


def test_chunked_threaded_evaluation_matches(built, monkeypatch):
    scheme = built("biharmonic_fem", "l_shape")
    pts = np.random.default_rng(3).uniform(0, 2, (3000, 2))
    whole = scheme(pts, derivatives=1, outside="nan")
    monkeypatch.setattr(evaluation, "WORKING_SET_BYTES", 8 * 2048)  # many small chunks
    pieces = scheme(pts, derivatives=1, outside="nan")
    for key in ("alpha", "beta", "grad_alpha", "grad_beta"):
        assert np.array_equal(getattr(whole, key), getattr(pieces, key), equal_nan=True)
    assert np.isnan(whole.alpha[~whole.inside]).all() and np.isfinite(whole.alpha[whole.inside]).all()


def test_scale_and_translation_invariance(built):
    """The mesh is built in a normalised frame: extreme scales work (raw libigl gives NaN at 1e-100)."""
    base = built("biharmonic_fem", "l_shape")
    pts = interior_points(base.cage, 100, seed=15)
    s = 2.0**-330  # about 1e-99: an exact power of two keeps the normalised cage bitwise equal
    tiny = coords.make("biharmonic_fem", shapes.l_shape() * s + 3 * s)
    a, b = base(pts), tiny(pts * s + 3 * s, derivatives=1)
    # a power-of-two scale keeps the normalised frame bitwise: back-transform rounding (measured 2e-15)
    assert np.abs(a.alpha - b.alpha).max() <= 1e-14
    assert np.abs(a.beta * s - b.beta).max() <= 1e-14 * s
    assert np.abs(base(pts, derivatives=1).grad_alpha / s - b.grad_alpha).max() <= 1e-12 / s


def test_locate_accepts_points_off_the_mesh_by_rounding():
    cage = square_cage()
    mesh = fem.CageMesh(cage, SQUARE_V, SQUARE_F, "test")
    pts = np.array([[0.3, -1e-17], [0.8, 0.3]])  # the first is just outside the mesh
    tri = mesh.locate(pts, np.full(2, INSIDE), np.full(2, -1), np.zeros(2))
    assert tri.tolist() == [0, 2]
    assert mesh._best_triangle(pts).tolist() == [0, 2]  # the brute-force fallback agrees


def test_locate_falls_back_to_brute_force_beyond_the_nearest_candidates(monkeypatch):
    """With one candidate per point, points whose nearest centroid is not their triangle's are
    still located (by the brute-force fallback)."""
    from coords.fem import mesh as fem_mesh
    scheme = coords.make("harmonic_fem", shapes.l_shape(), max_triangle_area=0.00125)  # 0.01 / diameter²
    mesh = scheme.mesh
    # near a corner of each triangle, where the nearest centroid is often a neighbour's
    pts = mesh.vertices[mesh.triangles].mean(axis=1) * 0.1 + mesh.vertices[mesh.triangles[:, 0]] * 0.9
    inside = np.full(len(pts), INSIDE)
    want = mesh.locate(pts, inside, np.full(len(pts), -1), np.zeros(len(pts)))
    monkeypatch.setattr(fem_mesh, "_CANDIDATES", 1)
    assert (mesh._nearby_triangle(pts) < 0).any()
    got = mesh.locate(pts, inside, np.full(len(pts), -1), np.zeros(len(pts)))
    assert np.array_equal(got, want) and np.array_equal(want, np.arange(len(pts)))


def test_mesh_boundary_data():
    mesh = fem.CageMesh(square_cage(), SQUARE_V, SQUARE_F, "test")
    assert sorted(mesh.boundary.tolist()) == [0, 1, 2, 3, 5, 6, 7, 8] and mesh.interior.tolist() == [4]
    hats = dict(zip(mesh.boundary.tolist(), mesh.boundary_hats))
    assert hats[5].tolist() == [0.5, 0.5, 0, 0] and hats[3].tolist() == [0, 0, 0, 1]
    integrals = mesh.edge_integrals.toarray()  # ∫ φ_i over edge j: 1/4 at the ends, 1/2 in the middle
    assert integrals[:, 0].tolist() == [0.25, 0.25, 0, 0, 0, 0.5, 0, 0, 0]
    # sums of 1/4 + 1/2 + 1/4: exact (measured 0)
    np.testing.assert_array_equal(integrals.sum(axis=0), 1.0)


# ---------------------------------------------------------------------- bbw convergence
BBW_STOPPED = (r"scheme 'bbw' \(max_triangle_area=.*, max_iterations=5, not_converged='(raise|warn)'\): "
               r"libigl's active-set solver stopped at its iteration limit \(max_iterations=5\) "
               r"before converging for \d+ of 10 handles .*; raise max_iterations")


def test_bbw_raises_at_its_iteration_limit_with_the_built_scheme():
    with pytest.raises(coords.NotConverged, match=BBW_STOPPED + "; pass not_converged='warn'") as info:
        coords.make("bbw", shapes.star(), max_iterations=5)
    scheme = info.value.result
    assert isinstance(scheme, coords.scheme_class("bbw")) and scheme.params["max_iterations"] == 5
    assert np.array_equal(scheme(scheme.cage.vertices).alpha, np.eye(10))


def test_bbw_warns_at_its_iteration_limit_on_request():
    with pytest.warns(coords.ConvergenceWarning, match=BBW_STOPPED + r" \(not_converged='warn'\)"):
        scheme = coords.make("bbw", shapes.star(), max_iterations=5, not_converged="warn")
    assert scheme(scheme.cage.vertices).alpha.shape == (10, 10)


def test_library_bbw_applies_the_policy_with_the_weights():
    mesh = coords.make("harmonic_fem", shapes.star(), grading=0.0).mesh
    with pytest.raises(coords.NotConverged, match=r"ctx: libigl's active-set solver stopped") as info:
        fem.bbw(mesh, "ctx", 5)
    assert info.value.result.shape == (mesh.n, 10)
    with pytest.warns(coords.ConvergenceWarning, match=r"ctx: libigl's active-set solver stopped"):
        w = fem.bbw(mesh, "ctx", 5, not_converged="warn")
    assert np.array_equal(w, info.value.result)


def test_bbw_converges_silently_at_the_default():
    with warnings.catch_warnings():
        warnings.simplefilter("error", coords.ConvergenceWarning)
        coords.make("bbw", shapes.pants())


def test_libigl_bbw_weights_reach_both_bounds_inside_the_pants(built):
    """libigl enforces 0 ≤ w ≤ 1 (before the scheme normalises the rows): at the pants'
    crotch raw interior weights sit at the bound 1, elsewhere at 0."""
    scheme = built("bbw", "pants")
    raw = igl.bbw(scheme.mesh.vertices, scheme.mesh.triangles, scheme.mesh.boundary,
                  scheme.mesh.boundary_hats)
    assert raw[scheme.mesh.interior].max() == 1.0
    assert raw[scheme.mesh.interior].min() == 0.0


@pytest.mark.parametrize("cage_name", ["l_shape", "comb", "pants"])
def test_bbw_scheme_is_not_harmonic_fem(built, cage_name):
    """What tells the bbw scheme apart from harmonic_fem at the same interior points: its
    bound constraint is active, so many weights are exactly 0 (zero on whole regions; measured
    26% (L), 71% (comb), 42% (pants) of the values at 500 points), where harmonic coordinates
    are positive inside (strong maximum principle: none is 0); and BBW do not reproduce the
    identity (measured error 0.037, 0.015, 0.030 of the diameter) where harmonic_fem does to
    rounding (3e-15)."""
    bbw, harmonic = built("bbw", cage_name), built("harmonic_fem", cage_name)
    cage = bbw.cage
    pts = interior_points(cage, 500, seed=3)
    a_bbw, a_harm = bbw(pts).alpha, harmonic(pts).alpha
    assert (a_bbw == 0).mean() >= 0.1, (a_bbw == 0).mean()
    assert a_harm.min() > 0
    identity = lambda alpha: np.abs(alpha @ cage.vertices - pts).max() / cage.diameter  # noqa: E731
    # harmonic_fem reproduces the identity: rounding (measured 2.7e-15)
    assert identity(a_bbw) > 1e-2 and identity(a_harm) < 1e-12, (identity(a_bbw), identity(a_harm))


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize("name", ALL_FEM_SCHEMES)
@pytest.mark.parametrize("value, error, match", [
    ("big", TypeError, "max_triangle_area must be a real number"),
    (-1.0, ValueError, "max_triangle_area must be a finite number > 0"),
    (1e-9, ValueError, r"max_triangle_area=1e-09 would make at least .* triangles \(limit 2000000\); "
                       r"choose max_triangle_area >= 4e-07"),
])
def test_bad_max_triangle_area(name, value, error, match):
    with pytest.raises(error, match=match):
        coords.make(name, shapes.square(), max_triangle_area=value)


@pytest.mark.parametrize("name", ALL_FEM_SCHEMES)
def test_the_absolute_max_area_is_refused_naming_its_relative_replacement(name):
    """max_area (absolute) became max_triangle_area (relative to diameter²): refused, with the
    conversion for this cage (the L's diameter² is 8)."""
    with pytest.raises(ValueError, match=rf"option 'max_area' of scheme '{name}' was renamed: use "
                                         r"max_triangle_area, relative to the cage diameter² instead "
                                         r"of absolute \(max_area=a is max_triangle_area=a/8 for "
                                         r"this cage"):
        coords.make(name, shapes.l_shape(), max_area=0.01)


@pytest.mark.parametrize("value, error, match", [
    (1, ValueError, "max_iterations must be >= 2"),
    (2.5, TypeError, "max_iterations must be an integer"),
])
def test_bad_max_iterations(value, error, match):
    with pytest.raises(error, match=match):
        coords.make("bbw", shapes.square(), max_iterations=value)


def test_bbw_max_iter_is_refused_naming_max_iterations():
    with pytest.raises(ValueError, match=r"option 'max_iter' of scheme 'bbw' was renamed: use "
                                         r"max_iterations \(the same active-set iteration limit\)"):
        coords.make("bbw", shapes.square(), max_iter=100)


@pytest.mark.parametrize("name", ALL_FEM_SCHEMES)
@pytest.mark.parametrize("value, error, match", [
    ("0.5", TypeError, "grading must be a real number, got str '0.5'"),
    (True, TypeError, "grading must be a real number, got bool"),
    (1.0, ValueError, r"grading must satisfy 0 <= grading < 1 .*got 1.0"),
    (-0.25, ValueError, r"grading must satisfy 0 <= grading < 1 .*got -0.25"),
    (float("nan"), ValueError, r"grading must satisfy 0 <= grading < 1 .*got nan"),
])
def test_bad_grading(name, value, error, match):
    with pytest.raises(error, match=match):
        coords.make(name, shapes.square(), grading=value)


def test_bad_boundary_option():
    with pytest.raises(ValueError, match="boundary must be one of 'clamped', 'natural'; got 'free'"):
        coords.make("biharmonic_fem", shapes.square(), boundary="free")


@pytest.mark.parametrize("vertices, triangles, error, match", [
    (SQUARE_V[:, :1], SQUARE_F, ValueError, r"mesh vertices must have shape \(n, 2\)"),
    (SQUARE_V, SQUARE_F[:, :2], ValueError, r"mesh triangles must be a non-empty \(f, 3\) array"),
    (SQUARE_V, SQUARE_F + 1, ValueError, "indices into the 9 vertices"),
    (SQUARE_V, SQUARE_F[1:], RuntimeError, r"meshing failed: the triangles do not tile the cage .*total 0\.875"),
    (SQUARE_V, SQUARE_F[:, ::-1], RuntimeError, "do not tile the cage .smallest signed area -0.125"),
])
def test_bad_meshes(vertices, triangles, error, match):
    with pytest.raises(error, match=match):
        fem.CageMesh(square_cage(), vertices, triangles, "scheme 'x' (max_triangle_area=1)")


def test_mesh_boundary_off_the_cage_is_reported():
    """A non-conforming tiling: one half of the square split at the centre, the other not."""
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], float)
    F = np.array([[0, 1, 4], [1, 2, 4], [0, 2, 3]])
    with pytest.raises(RuntimeError, match=r"meshing failed: 3 mesh boundary edge\(s\) are not on the cage boundary"):
        fem.CageMesh(square_cage(), V, F, "x")


def test_missing_cage_vertex_is_reported():
    """A straight-angle cage vertex that is not a mesh vertex would lose its hat function."""
    cage = coords.Cage([[0, 0], [0.3, 0], [1, 0], [1, 1], [0, 1]])
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    with pytest.raises(RuntimeError, match=r"meshing failed: cage vertex 1 is 0 mesh vertices \(expected exactly 1\)"):
        fem.CageMesh(cage, V, [[0, 1, 2], [0, 2, 3]], "x")


def unreferenced_vertex_mesh():
    """The hand-made square mesh plus one interior vertex that no triangle uses."""
    return fem.CageMesh(square_cage(), np.vstack([SQUARE_V, [[0.3, 0.6]]]), SQUARE_F, "ctx")


def test_libigl_failures_name_the_context():
    mesh = unreferenced_vertex_mesh()
    with pytest.raises(RuntimeError, match=r"ctx: libigl harmonic \(k=1\) failed: Failed to compute harmonic map"):
        fem.harmonic(mesh, "ctx")
    with pytest.raises(RuntimeError, match=r"ctx: libigl bbw \(max_iterations=100\) failed: bbw: failed to compute weights"):
        fem.bbw(mesh, "ctx", 100)


def test_singular_mass_matrix_is_reported():
    with pytest.raises(RuntimeError, match="ctx: the Voronoi mass matrix is singular: 1 of 10 mesh vertices"):
        fem.biharmonic(unreferenced_vertex_mesh(), "ctx")


def test_non_finite_libigl_results_are_reported():
    """At 1e-100 scale libigl's cotangents overflow: NaN, reported with the context, never returned."""
    s = 1e-100
    mesh = fem.CageMesh(coords.Cage(shapes.square() * s), SQUARE_V * s, SQUARE_F, "ctx")
    with pytest.raises(RuntimeError, match=r"ctx: igl.harmonic \(k=1\) gave \d+ non-finite value"):
        fem.harmonic(mesh, "ctx")
    with pytest.raises(RuntimeError, match=r"ctx: igl.cotmatrix gave \d+ non-finite value"):
        fem.biharmonic(mesh, "ctx")


# ---------------------------------------------------------------------- random polygons
@st.composite
def star_polygons(draw):
    """Star-shaped (hence simple) polygons with 4-8 vertices, either orientation."""
    n = draw(st.integers(4, 8))
    gaps = np.array(draw(st.lists(st.floats(0.5, 1.0), min_size=n, max_size=n)))
    radii = np.array(draw(st.lists(st.floats(0.35, 1.0), min_size=n, max_size=n)))
    theta = 2 * np.pi * np.cumsum(gaps) / gaps.sum()
    v = np.column_stack([radii * np.cos(theta), radii * np.sin(theta)])
    return v[::-1] if draw(st.booleans()) else v


@settings(max_examples=5)
@given(vertices=star_polygons(), seed=st.integers(0, 1000))
def test_random_polygons(vertices, seed):
    cage = coords.Cage(vertices)
    pts = interior_points(cage, 200, seed=seed)
    for name in FEM_SCHEMES:
        with warnings.catch_warnings():
            warnings.simplefilter("error", coords.ConvergenceWarning)
            # bbw: libigl's active set can need more than its default 100 iterations on these
            # polygons (one handle stopped at 100 with a KKT residual 7e-9 in a full-suite run);
            # this test is about the invariants, so it gives the solver room to converge
            extra = {"max_iterations": 1000} if name == "bbw" else {}
            scheme = coords.make(name, cage, max_triangle_area=cage.area / 500 / cage.diameter**2,
                                 **extra)
        tol = scheme.tolerance
        res = scheme(pts)
        # each scheme's declared tolerance (measured 1.1e-13, 3.4e-14·diameter)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= tol, name
        if scheme.linear_precision:
            recon = res.alpha @ cage.vertices + (0 if res.beta is None else res.beta @ cage.normals)
            assert np.abs(recon - pts).max() <= tol * cage.diameter, name
        if scheme.nonnegative:
            assert res.alpha.min() >= -tol, name
        at_vertices = scheme(cage.vertices)
        assert np.array_equal(at_vertices.alpha, np.eye(cage.m)), name
        if scheme.hermite:
            assert not at_vertices.beta.any()
