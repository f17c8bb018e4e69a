"""The point-to-point baselines: arap, asap, mls_rigid, mls_similarity, bbw_lbs (real libigl).

Each method is checked against exact answers: identity targets give the identity, a
translation / rigid motion / similarity of all targets gives that motion of the whole shape for
the methods that reproduce it, f(p_i) = q_i, warm starts agree with cold solves, and every
error message of the new code is raised.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import coords
import coords.p2p as p2p
from coords import shapes
from coords.p2p import bbw_lbs as bbw_module
from coords.p2p import mls as mls_module
from coords.p2p.arap import arap_energy, asap_energy
from coords.p2p.mesh import HandleMesh, triangle_areas

# Small meshes keep the file fast; the methods' defaults (2000) and the benchmark's 5000 only
# change accuracy of the mesh methods, not the exact properties tested here.
VERTICES = 600
MESH_METHODS = {"arap": {"vertices": VERTICES}, "asap": {"vertices": VERTICES},
                "bbw_lbs": {"vertices": VERTICES}}
ALL = ["arap", "asap", "mls_rigid", "mls_similarity", "bbw_lbs"]
RIGID = ["arap", "mls_rigid", "bbw_lbs"]          # reproduce rigid motions of the targets
SIMILAR = ["asap", "mls_similarity", "bbw_lbs_scale"]  # reproduce similarities
# ARAP is iterative: converged to a step of 1e-7 * diameter, the distance to the limit is ~15x that
TOL = {"arap": 1e-4}
# direct (non-iterative) methods reproduce these maps to rounding: measured ≤ 1.3e-12·diameter
EXACT = 1e-9

SHAPES = {
    "rectangle": (shapes.rectangle, [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]]),
    "l_shape": (shapes.l_shape, [[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [0.3, 0.2]]),
}


def rotation(angle, scale=1.0):
    c, s = np.cos(angle), np.sin(angle)
    return scale * np.array([[c, -s], [s, c]])


_CACHE: dict = {}


def deformer(method, shape):
    """One deformer per (method, shape) for the whole file (the precomputation is the slow part)."""
    key = (method, shape)
    if key not in _CACHE:
        factory, points = SHAPES[shape]
        options = dict(MESH_METHODS.get(method.replace("_scale", ""), {}))
        name = method
        if method == "bbw_lbs_scale":
            name, options["rotations"] = "bbw_lbs", "auto_scale"
        _CACHE[key] = p2p.make(name, factory(), points, **options)
    return _CACHE[key]


def samples(shape, n=300):
    return coords.Cage(SHAPES[shape][0]()).sample_interior(n, seed=1)


def tol(method):
    return TOL.get(method, EXACT)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ALL + ["bbw_lbs_scale"])
def test_identity_targets_give_identity(method, shape):
    d = deformer(method, shape)
    x = samples(shape)
    result = d.solve(d.control_points)
    assert np.abs(result.map(x) - x).max() <= EXACT
    # interpolation at the control points: rounding (measured 1.1e-16 residual, 900x; the energy,
    # a sum of squares, 1.5e-26: its root 1.2e-13 is 800x below the bound's)
    assert result.residual <= 1e-13
    assert abs(result.energy) <= 1e-20


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ALL + ["bbw_lbs_scale"])
def test_control_points_reach_targets(method, shape):
    d = deformer(method, shape)
    q = d.control_points + np.random.default_rng(0).normal(scale=0.15, size=d.control_points.shape)
    result = d.solve(q)
    # hard constraints: rounding, 900x the measured 1.1e-16 residual and distance
    assert result.residual <= 1e-13
    assert np.abs(result.map(d.control_points) - q).max() <= 1e-13
    assert result.energy > 0


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ALL + ["bbw_lbs_scale"])
def test_translation(method, shape):
    d = deformer(method, shape)
    x = samples(shape)
    shift = np.array([0.7, -0.3])
    result = d.solve(d.control_points + shift)
    assert np.abs(result.map(x) - (x + shift)).max() <= tol(method) * d.cage.diameter


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", RIGID)
def test_rigid_motion_of_targets(method, shape):
    d = deformer(method, shape)
    x = samples(shape)
    A, t = rotation(0.4), np.array([0.2, -0.1])
    result = d.solve(d.control_points @ A.T + t)
    assert np.abs(result.map(x) - (x @ A.T + t)).max() <= tol(method) * d.cage.diameter
    # ARAP stops at a step of 1e-7·diameter, so its energy stays above zero (measured 1.1e-11)
    assert result.energy <= 1e-8 if method == "arap" else result.energy <= 1e-20


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", SIMILAR)
def test_similarity_of_targets(method, shape):
    d = deformer(method, shape)
    x = samples(shape)
    A, t = rotation(-0.7, 1.6), np.array([-0.4, 0.3])
    result = d.solve(d.control_points @ A.T + t)
    assert np.abs(result.map(x) - (x @ A.T + t)).max() <= EXACT * d.cage.diameter
    if method == "bbw_lbs_scale":  # reports the ARAP energy: ‖sR − R‖² = 2 (s − 1)² per unit area
        # closed-form energy 2(s-1)² per unit area: rounding (measured rel 7.7e-16)
        assert result.energy == pytest.approx(d.cage.area * 2 * 0.6 ** 2, rel=1e-12)
    else:
        # a similarity has zero energy for these methods: rounding (measured 3e-26, a sum of
        # squares: its root 1.7e-13 is 180x below the bound's)
        assert result.energy <= 1e-21


@pytest.mark.parametrize("method", ["arap", "mls_rigid"])
def test_rigid_methods_do_not_scale(method):
    # a uniform scaling of the targets is not a rigid motion: the rigid methods must not return it
    d = deformer(method, "rectangle")
    x = samples("rectangle")
    result = d.solve(1.5 * d.control_points)
    assert np.abs(result.map(x) - 1.5 * x).max() > 0.05
    assert result.energy > 0.01


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ALL)
def test_warm_start_matches_cold(method, shape):
    d = deformer(method, shape)
    x = samples(shape)
    bend = np.zeros_like(d.control_points)
    bend[1] = [0.0, 0.5]
    previous = d.solve(d.control_points + 0.5 * bend)
    cold = d.solve(d.control_points + bend)
    warm = d.solve(d.control_points + bend, warm_start=previous)
    assert np.abs(warm.map(x) - cold.map(x)).max() <= tol(method) * d.cage.diameter
    # the same minimum from two starts: positions agree to tol(method), so the energy, stationary
    # at the minimum, to its square, 1e-8 (measured rel 3.3e-11; ARAP's positions 2.7e-7)
    assert warm.energy == pytest.approx(cold.energy, rel=1e-8)
    if method == "arap":
        assert warm.iterations < cold.iterations  # it does start from the previous frame
        again = d.solve(d.control_points + bend, warm_start=cold)
        assert again.iterations == 1


@pytest.mark.parametrize("method", ALL)
def test_one_control_point_translates(method):
    options = MESH_METHODS.get(method, {})
    d = p2p.make(method, shapes.l_shape(), [[0.5, 0.5]], **options)
    x = samples("l_shape")
    result = d.solve([[0.9, 0.2]])
    assert np.abs(result.map(x) - (x + [0.4, -0.3])).max() <= tol(method) * d.cage.diameter


@pytest.mark.parametrize("method", ["arap", "asap", "bbw_lbs"])
def test_mesh_map_rejects_outside_points(method):
    result = deformer(method, "l_shape").solve(deformer(method, "l_shape").control_points)
    with pytest.raises(ValueError, match=r"points must lie inside the shape: row 1"):
        result.map([[0.5, 0.5], [1.5, 1.5]])


def test_mesh_map_at_cage_vertices_and_edges():
    d = deformer("asap", "l_shape")
    A, t = rotation(0.3, 0.8), np.array([1.0, 2.0])
    result = d.solve(d.control_points @ A.T + t)
    x = np.vstack([d.cage.vertices, 0.5 * (d.cage.vertices + np.roll(d.cage.vertices, -1, 0))])
    assert np.abs(result.map(x) - (x @ A.T + t)).max() <= EXACT


# ---------------------------------------------------------------------------- the mesh helper
def test_handle_mesh():
    cage = coords.Cage(shapes.l_shape())
    points = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]])
    hm = HandleMesh(cage, points, 1000, "test")
    assert 750 <= hm.n <= 1300
    assert hm.handles.dtype == np.int64 and hm.triangles.dtype == np.int64
    np.testing.assert_array_equal(hm.vertices[hm.handles], points)
    np.testing.assert_array_equal(hm.vertices[hm.corner_vertices], cage.vertices)
    # triangle areas summing to the polygon's: rounding (measured 0)
    assert triangle_areas(hm.mesh).sum() == pytest.approx(cage.area, rel=1e-12)
    x = cage.sample_interior(200, seed=3)
    field = np.column_stack([x[:, 0] * 2 - x[:, 1], x[:, 1] + 1.0])  # linear: reproduced exactly
    nodal = np.column_stack([hm.vertices[:, 0] * 2 - hm.vertices[:, 1], hm.vertices[:, 1] + 1.0])
    # P1 interpolation reproduces linear fields: rounding (measured 8.9e-16)
    assert np.abs(hm.interpolate(nodal, x) - field).max() <= 1e-12


def test_handle_mesh_clockwise_cage():
    cw = coords.Cage(shapes.l_shape()[::-1])
    hm = HandleMesh(cw, np.array([[0.5, 0.5]]), 300, "test")
    np.testing.assert_array_equal(hm.vertices[hm.handles], [[0.5, 0.5]])


# ---------------------------------------------------------------------------- energies
def test_energies_of_known_maps():
    hm = deformer("arap", "l_shape").handle_mesh
    areas = triangle_areas(hm.mesh)
    V = hm.vertices
    A = rotation(0.9, 1.5)
    # ‖sR − R‖² = 2 (s − 1)² per unit area; a similarity has no anti-conformal part
    # closed-form energies of a similarity and a stretch (measured ≤ 1.5e-16 relative, 3.2e-29 ASAP)
    assert arap_energy(hm.mesh, areas, V @ A.T) == pytest.approx(3.0 * 2 * 0.25, rel=1e-12)
    # (the ASAP energy is a sum of squares: the root of 3.2e-29 is 180x below the bound's)
    assert asap_energy(hm.mesh, areas, V @ A.T) <= 1e-24
    stretch = V * [2.0, 1.0]  # J = diag(2, 1): ARAP 1 per unit area, ASAP ½(2 − 1)² = ½
    assert arap_energy(hm.mesh, areas, stretch) == pytest.approx(3.0, rel=1e-12)
    assert asap_energy(hm.mesh, areas, stretch) == pytest.approx(1.5, rel=1e-12)


def test_arap_energy_decreases_with_iterations():
    d = deformer("arap", "rectangle")
    bend = d.control_points + [[0.0, 0.0], [0.0, 0.8], [0.0, 0.0]]
    few = p2p.make("arap", shapes.rectangle(), d.control_points, vertices=VERTICES, max_iterations=3)
    with pytest.raises(p2p.NotConverged, match=r"p2p method 'arap' did not converge in 3 iterations "
                                               r"\(constraint residual .*, energy .*\); the last "
                                               r"iterate is in NotConverged.result; pass "
                                               r"not_converged='warn'") as info:
        few.solve(bend)
    early = info.value.result
    assert not early.converged and early.iterations == 3
    assert early.energy > d.solve(bend).energy
    # the same solve accepted with a warning returns that iterate
    warned = p2p.make("arap", shapes.rectangle(), d.control_points, vertices=VERTICES, max_iterations=3,
                      not_converged="warn")
    with pytest.warns(coords.ConvergenceWarning, match=r"'arap' did not converge in 3 iterations"):
        result = warned.solve(bend)
    assert not result.converged and result.energy == early.energy


def test_asap_is_not_worse_than_arap_in_its_own_energy():
    # asap minimises the conformal energy: arap's solution cannot do better in it
    a, s = deformer("arap", "l_shape"), deformer("asap", "l_shape")
    q = a.control_points + [[0.0, 0.0], [0.3, 0.4], [-0.2, 0.1], [0.0, 0.0]]
    U = a.solve(q).state["U"]
    # asap minimises this energy: its value is at most arap's, up to rounding
    assert s.solve(q).energy <= asap_energy(a.handle_mesh.mesh, a.areas, U) + 1e-12


# ---------------------------------------------------------------------------- MLS
@pytest.mark.parametrize("method", ["mls_rigid", "mls_similarity"])
def test_mls_near_a_control_point_and_chunking(method, monkeypatch):
    d = deformer(method, "rectangle")
    q = d.control_points + [[0.0, 0.1], [0.2, 0.3], [0.0, -0.1]]
    result = d.solve(q)
    near = d.control_points + 1e-9
    # the MLS weights blow up at a control point: 1e-9 away it is reached to O(1e-9·|∇|) (measured 1.2e-9)
    assert np.abs(result.map(near) - q).max() <= 1e-7
    x = samples("rectangle", 500)
    whole = result.map(x)
    monkeypatch.setattr(mls_module, "_CHUNK_VALUES", 7)  # chunks of 2 points
    np.testing.assert_array_equal(result.map(x), whole)


def test_mls_weight_exponent_changes_the_map():
    p, x = SHAPES["rectangle"][1], samples("rectangle")
    q = np.array(p) + [[0.0, 0.0], [0.0, 0.6], [0.0, 0.0]]
    one = p2p.make("mls_similarity", shapes.rectangle(), p).solve(q).map(x)
    two = p2p.make("mls_similarity", shapes.rectangle(), p, weight_exponent=2.0).solve(q).map(x)
    assert np.abs(one - two).max() > 1e-3


def test_mls_energy_is_the_objective_at_the_cage_vertices():
    d = deformer("mls_similarity", "rectangle")
    q = d.control_points + [[0.0, 0.0], [0.0, 0.6], [0.0, 0.0]]
    p = d.control_points
    total = 0.0
    for v in d.cage.vertices:  # direct evaluation of Eq. 1 with the fitted similarity
        w = 1.0 / ((p - v) ** 2).sum(axis=1)
        ps, qs = w @ p / w.sum(), w @ q / w.sum()
        ph, qh = (p - ps) @ [1, 1j], (q - qs) @ [1, 1j]
        M = (w * np.conj(ph) * qh).sum() / (w * abs(ph) ** 2).sum()
        total += (w * abs(ph * M - qh) ** 2).sum()
    # direct evaluation of Eq. 1 in the same order of terms: rounding (measured rel 2e-16)
    assert d.solve(q).energy == pytest.approx(total, rel=1e-12)


# ---------------------------------------------------------------------------- BBW + LBS
def test_bbw_weights():
    d = deformer("bbw_lbs", "l_shape")
    w = d.weights
    assert w.min() >= 0 and w.max() <= 1
    # bounded biharmonic weights sum to one: rounding (measured 2.2e-16; rtol=0, or the default
    # rtol=1e-7 would decide)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(w[d.handle_mesh.handles], np.eye(d.b))


def test_bbw_hand_set_rotations():
    d = deformer("bbw_lbs", "l_shape")
    x = samples("l_shape")
    A, t = rotation(0.5, 1.2), np.array([0.1, 0.2])
    turned = d.with_rotations(np.full(d.b, 0.5), np.full(d.b, 1.2))
    assert turned.weights is d.weights and turned is not d
    result = turned.solve(d.control_points @ A.T + t)
    assert result.iterations == 0
    assert np.abs(result.map(x) - (x @ A.T + t)).max() <= EXACT
    # the constructor option gives the same
    direct = p2p.make("bbw_lbs", shapes.l_shape(), d.control_points, vertices=VERTICES,
                      rotations=[0.5] * d.b, scales=[1.2] * d.b)
    # the same LBS from the constructor option: exact (measured 0)
    np.testing.assert_allclose(direct.solve(d.control_points @ A.T + t).map(x), result.map(x),
                               atol=1e-14)
    # hand-set zero rotations with translated targets: pure LBS of translations
    moved = d.with_rotations(np.zeros(d.b)).solve(d.control_points + [[0.3, 0.0]] + [[0, 0]])
    assert np.abs(moved.map(x) - (x + [0.3, 0.0])).max() <= EXACT


def test_bbw_auto_rotations_follow_a_bend():
    d = deformer("bbw_lbs", "rectangle")
    q = d.control_points + [[0.0, 0.0], [0.0, 0.8], [0.0, 0.0]]
    angles = np.angle(d.solve(q).state["transforms"])
    # lifting the middle of the bar turns its left end counter-clockwise, its right end clockwise
    assert angles[0] > 0.1 and angles[2] < -0.1 and abs(angles[1]) < 0.05


BBW_STOPPED = (r"p2p method 'bbw_lbs' \(vertices=\d+, max_iterations=2\): libigl's active-set "
               r"solver stopped at its iteration limit \(max_iterations=2\) before converging for "
               r"\d+ of 4 handles .*; raise max_iterations")


def test_bbw_weights_that_stop_short_raise_with_the_deformer():
    with pytest.raises(p2p.NotConverged, match=BBW_STOPPED + "; pass not_converged='warn'") as info:
        p2p.make("bbw_lbs", shapes.l_shape(), SHAPES["l_shape"][1], vertices=VERTICES, max_iterations=2)
    deformer_ = info.value.result
    assert isinstance(deformer_, p2p.method_class("bbw_lbs"))
    targets = deformer_.control_points + 0.01
    assert deformer_.solve(targets).residual < 1e-9


def test_bbw_weights_that_stop_short_warn_on_request():
    with pytest.warns(coords.ConvergenceWarning, match=BBW_STOPPED + r" \(not_converged='warn'\)"):
        p2p.make("bbw_lbs", shapes.l_shape(), SHAPES["l_shape"][1], vertices=VERTICES, max_iterations=2,
                 not_converged="warn")


# ---------------------------------------------------------------------------- errors
@pytest.mark.parametrize("options, error, match", [
    ({"rotations": "spin"}, ValueError, r"rotations must be 'auto', 'auto_scale' or an array"),
    ({"rotations": [[0.1, 0.2]]}, ValueError, r"rotations must be a 1-D array of finite angles"),
    ({"rotations": [0.1, np.nan, 0.0]}, ValueError, r"rotations must be a 1-D array of finite"),
    ({"rotations": [0.1, 0.2]}, ValueError, r"rotations must have one angle per control point: "
                                            r"expected 3, got 2"),
    ({"rotations": ["a", "b", "c"]}, TypeError, r"rotations must be an array of real numbers"),
    ({"rotations": [0, 0, 0], "scales": [1.0, 2.0]}, ValueError,
     r"scales must have one value per control point: expected 3, got 2"),
    ({"rotations": [0, 0, 0], "scales": [1.0, 0.0, 1.0]}, ValueError,
     r"scales must be a 1-D array of finite numbers > 0"),
    ({"scales": [1.0, 1.0, 1.0]}, ValueError,
     r"scales applies only to hand-set rotations \(an array of angles\); p2p method 'bbw_lbs' has "
     r"rotations='auto', which takes vertices, max_iterations, not_converged, rotations, refit_rounds"),
    ({"rotations": [0, 0, 0], "refit_rounds": 3}, ValueError,
     r"refit_rounds applies only to rotations='auto' or rotations='auto_scale'; p2p method 'bbw_lbs' "
     r"has rotations=\(0.0, 0.0, 0.0\), which takes vertices, max_iterations, not_converged, "
     r"rotations, scales"),
    ({"max_iterations": 1}, ValueError, r"max_iterations must be >= 2"),
    ({"refit_rounds": -1}, ValueError, r"refit_rounds must be >= 0"),
    ({"max_iter": 100}, ValueError, r"option 'max_iter' of p2p method 'bbw_lbs' was renamed: use "
                                    r"max_iterations \(the same active-set iteration limit\)"),
    ({"fit_iterations": 10}, ValueError, r"option 'fit_iterations' of p2p method 'bbw_lbs' was "
                                         r"renamed: use refit_rounds \(the same count: exactly that "
                                         r"many refits, not a limit\)"),
    ({"not_converged": "silent"}, ValueError, r"not_converged must be one of 'raise', 'warn'"),
    ({"vertices": 5}, ValueError, r"vertices must be >= 10"),
])
def test_bbw_option_errors(options, error, match):
    with pytest.raises(error, match=match):
        p2p.make("bbw_lbs", shapes.rectangle(), SHAPES["rectangle"][1], **options)


def test_with_rotations_errors():
    d = deformer("bbw_lbs", "rectangle")
    with pytest.raises(ValueError, match=r"angles must have one angle per control point"):
        d.with_rotations([0.0])
    with pytest.raises(ValueError, match=r"angles must be a 1-D array of finite angles"):
        d.with_rotations(0.3)
    with pytest.raises(ValueError, match=r"scales must be a 1-D array"):
        d.with_rotations([0, 0, 0], [-1, 1, 1])
    with pytest.raises(ValueError, match=r"angles must be an array of b angles in radians, got 'auto'"):
        d.with_rotations("auto")


@pytest.mark.parametrize("method, options, error, match", [
    ("arap", {"max_iterations": 0}, ValueError, r"max_iterations must be >= 1"),
    ("arap", {"iterations": 10}, ValueError, r"option 'iterations' of p2p method 'arap' was renamed: "
                                             r"use max_iterations \(the same iteration limit\)"),
    ("arap", {"not_converged": 1}, ValueError, r"not_converged must be one of 'raise', 'warn'; got 1"),
    ("arap", {"tolerance": 0.0}, ValueError, r"tolerance must be a finite number > 0"),
    ("arap", {"tolerance": "small"}, TypeError, r"tolerance must be a real number"),
    ("arap", {"vertices": 2.5}, TypeError, r"vertices must be an integer"),
    ("asap", {"vertices": 3_000_000}, ValueError, r"vertices must be <= 2000000"),
    ("mls_rigid", {"weight_exponent": -1.0}, ValueError, r"weight_exponent must be a finite number > 0"),
    ("mls_similarity", {"weight_exponent": True}, TypeError, r"weight_exponent must be a real number"),
    ("mls_rigid", {"alpha": 2.0}, ValueError, r"option 'alpha' of p2p method 'mls_rigid' was renamed: use "
                                              r"weight_exponent \(the paper's alpha"),
])
def test_option_errors(method, options, error, match):
    with pytest.raises(error, match=match):
        p2p.make(method, shapes.rectangle(), SHAPES["rectangle"][1], **options)


def test_registered():
    assert set(ALL) <= set(p2p.available())


def test_no_warning_for_converged_weights_at_benchmark_size():
    # libigl's converged point-handle weights here have a KKT residual of 7e-9: above coords.fem's
    # tolerance, below bbw_lbs.KKT_TOLERANCE
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p2p.make("bbw_lbs", shapes.rectangle(), SHAPES["rectangle"][1], vertices=5000)
