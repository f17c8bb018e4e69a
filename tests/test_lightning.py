"""The lightning schemes: exact promises, the boundary residual they report, and its meaning.

``harmonic_lightning`` and ``biharmonic_lightning`` certify themselves by their boundary
residual (``scheme.residual``, measured on a check set three times denser than the fit).  These
tests check that the reported residual is what a user would measure on the boundary, that the
exact promises hold to rounding, and that the residual bounds the interior error where theory
says it does (the maximum principle for harmonic functions).  Column-by-column comparisons with
independent solutions are in ``test_reference_properties.py``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import Phase, given, settings

import coords
from coords import shapes
from coords.lightning.basis import Basis
from coords.lightning.fit import fit
from coords.lightning.scheme import DEFAULT_TOL
from conftest import built_scheme
from polygons import general_polygons

NAMES = ["harmonic_lightning", "biharmonic_lightning"]
CAGES = ["square", "l_shape", "star"]


built = built_scheme  # shared with test_contract (conftest)


def boundary_sample(cage: coords.Cage, n: int, seed: int):
    """n random points on the edges (away from nothing: t uniform in (0, 1)) and their hats."""
    rng = np.random.default_rng(seed)
    edge = rng.integers(0, cage.m, n)
    t = rng.uniform(0.0, 1.0, n)
    return cage.vertices[edge] + t[:, None] * cage.edges[edge], edge, t


@pytest.mark.parametrize("cage_name", CAGES)
@pytest.mark.parametrize("name", NAMES)
def test_reports_a_residual_below_its_tolerance(name, cage_name):
    """Measured (tol = 1e-8): harmonic 5.6e-16 / 4.2e-9 / 1.0e-9, biharmonic values 2.5e-10 /
    6.1e-9 / 1.9e-9 and normal derivatives 9.1e-10 / 7.8e-9 / 3.0e-9 on the square, L, star."""
    scheme = built(name, cage_name)
    assert scheme.params["tol"] == DEFAULT_TOL
    assert scheme.residual["value"] <= DEFAULT_TOL
    if scheme.hermite:
        assert scheme.residual["normal"] <= DEFAULT_TOL
    else:
        assert scheme.residual["normal"] is None
    assert scheme.history[-1]["columns"] >= scheme.n_columns or any(
        h["columns"] == scheme.n_columns for h in scheme.history)


@pytest.mark.parametrize("cage_name", CAGES)
@pytest.mark.parametrize("name", NAMES)
def test_the_reported_residual_is_what_the_boundary_shows(name, cage_name):
    """On 3000 random boundary points (not the check set) the data are met to the reported
    residual: within 2x, the check set being finite (measured ratios ≤ 1.0 on these cages)."""
    scheme = built(name, cage_name)
    cage = scheme.cage
    points, edge, t = boundary_sample(cage, 3000, seed=1)
    res = scheme(points, derivatives=1 if scheme.hermite else 0)
    hats = cage.hat_functions(edge, t)
    bound = 2.0 * scheme.residual["value"] + 1e-13
    assert np.abs(res.alpha - hats).max() <= bound
    assert np.abs(scheme(cage.vertices).alpha - np.eye(cage.m)).max() <= bound  # Lagrange
    if scheme.hermite:
        radius = float(np.abs(cage.vertices - cage.vertices.mean(axis=0)).max())
        assert np.abs(res.beta).max() <= bound * radius
        n = cage.normals[edge]
        dn_alpha = np.einsum("pjk,pk->pj", res.grad_alpha, n) * cage.edge_lengths[edge][:, None]
        dn_beta = np.einsum("pjk,pk->pj", res.grad_beta, n) - np.eye(cage.m)[edge]
        nbound = 2.0 * scheme.residual["normal"] + 1e-12
        assert np.abs(dn_alpha).max() <= nbound
        assert np.abs(dn_beta).max() <= nbound


@pytest.mark.parametrize("cage_name", CAGES)
@pytest.mark.parametrize("name", NAMES)
def test_partition_of_unity_and_identity_hold_to_rounding(name, cage_name):
    """1, x, y are in the span and the coefficients are corrected onto them (Eqs. 1-2, 5-6):
    measured ≤ 2e-13 inside, on the edges and at the vertices."""
    scheme = built(name, cage_name)
    cage = scheme.cage
    inside = cage.sample_interior(300, seed=2)
    on, _, _ = boundary_sample(cage, 200, seed=3)
    for points in (inside, on, cage.vertices):
        res = scheme(points)
        assert np.abs(res.alpha.sum(axis=1) - 1.0).max() <= 1e-12
        recon = res.alpha @ cage.vertices
        if res.beta is not None:
            recon = recon + res.beta @ cage.normals
        assert np.abs(recon - points).max() <= 1e-12 * cage.diameter


def test_harmonic_error_inside_is_bounded_by_the_boundary_residual():
    """Maximum principle: the error of a harmonic column anywhere inside is at most its largest
    boundary error.  The difference of the L's coordinates at tol = 1e-8 and at tol = 1e-5 is
    harmonic; inside it stays below the looser fit's boundary error on 3000 boundary points."""
    cage = coords.Cage(shapes.l_shape())
    fine = coords.make("harmonic_lightning", cage)
    with warnings.catch_warnings():
        warnings.simplefilter("error", coords.ConvergenceWarning)
        coarse = coords.make("harmonic_lightning", cage, tol=1e-5)
    points, edge, t = boundary_sample(cage, 3000, seed=4)
    boundary = np.abs(coarse(points).alpha - fine(points).alpha).max()
    inside = cage.sample_interior(2000, seed=5)
    interior = np.abs(coarse(inside).alpha - fine(inside).alpha).max()
    assert 0 < interior <= boundary * 1.01 + 2 * fine.residual["value"]


@pytest.mark.parametrize("name", NAMES)
def test_orientation_and_relabelling_permute_columns(name):
    """The clockwise cage (reversed vertex order) gives the same functions, columns permuted:
    vertex j of the reversed cage is m-1-j, its edge j is edge m-2-j of the original."""
    v = shapes.l_shape()
    ccw, cw = built(name, "l_shape"), coords.make(name, v[::-1].copy())
    points = ccw.cage.sample_interior(100, seed=6)
    a, b = ccw(points), cw(points)
    m = len(v)
    # the reversed cage is fitted anew, each fit within tol = 1e-8: 10x tol (measured 2.3e-12, 4.1e-12·diam)
    assert np.abs(a.alpha - b.alpha[:, ::-1]).max() <= 1e-7
    if a.beta is not None:
        edge_of_reversed = (m - 2 - np.arange(m)) % m  # reversed edge j is original edge m-2-j
        perm = np.empty(m, dtype=int)
        perm[edge_of_reversed] = np.arange(m)
        assert np.abs(a.beta - b.beta[:, perm]).max() <= 1e-7 * ccw.cage.diameter


def test_vertex_logs_are_analytic_inside():
    """exp(ℓ_k) = z - v_k at every point inside, on edges and at other vertices (one branch of
    log(z - v_k) with its cut outside the cage), on a non-convex cage."""
    scheme = built("biharmonic_lightning", "l_shape")
    basis: Basis = scheme._fit.basis
    cage = scheme.cage
    points = np.vstack([cage.sample_interior(200, seed=7), boundary_sample(cage, 100, seed=8)[0],
                        cage.vertices])
    code, index, _ = cage.classify(points)
    z = ((points[:, 0] + 1j * points[:, 1]) - scheme._fit.centre) / scheme._fit.scale
    ell, dz = basis.geometry.vertex_logs(z, code, index)
    ok = dz != 0
    # exp of a complex log: rounding (measured 2.7e-15)
    assert np.abs(np.exp(ell[ok]) - dz[ok]).max() <= 1e-13


@pytest.mark.parametrize("name", NAMES)
def test_derivatives_match_finite_differences(name):
    """Analytic gradients and Hessians (complex derivatives of the Goursat terms) against
    fourth-order central differences at interior points of the L, step 1e-3 (truncation
    ~h⁴, rounding ~1e-11/h).  Measured: gradients ≤ 1.4e-8, Hessians ≤ 3.5e-8."""
    scheme = built(name, "l_shape")
    points = scheme.cage.sample_interior(20, seed=9)
    h = 1e-3
    res = scheme(points, derivatives=2)
    for k, e in enumerate(np.eye(2)):
        f = {j: scheme(points + j * h * e, derivatives=1) for j in (-2, -1, 1, 2)}

        def fd(attr):
            return (8 * (getattr(f[1], attr) - getattr(f[-1], attr))
                    - (getattr(f[2], attr) - getattr(f[-2], attr))) / (12 * h)
        assert np.abs(fd("alpha") - res.grad_alpha[..., k]).max() <= 1e-7
        assert np.abs(fd("grad_alpha") - res.hess_alpha[..., k]).max() <= 1e-6
        if res.beta is not None:
            assert np.abs(fd("beta") - res.grad_beta[..., k]).max() <= 1e-7


def test_normal_derivative_columns_need_first_derivatives():
    basis: Basis = built("harmonic_lightning", "square")._fit.basis
    z = np.array([0.1 + 0.1j])
    with pytest.raises(ValueError, match=r"normal needs order=1, got order=0"):
        basis.interleaved_columns(z, np.zeros(1, int), np.zeros(1, int), 0, normal=np.ones(1, complex))


def test_the_solve_matches_a_rank_revealing_one():
    """The blocked-QR solve (with gelsy on the trailing block of R where its diagonal is
    negligible) gives the least-squares residual of scipy's gelsy on the same system: on the
    star's last adaptive step, and with a duplicated column (an exactly singular R)."""
    import scipy.linalg
    from coords.lightning.fit import Samples, _solve, _system, local_lengths
    scheme = built("biharmonic_lightning", "star")
    basis = scheme._fit.basis
    v = basis.geometry.vertices
    samples = Samples(v, basis.geometry.sign, local_lengths(v), np.full(len(v), 8), basis.degree, 3)
    A, b = _system(basis, samples, True)
    for matrix in (A, np.column_stack([A, A[:, 5]])):
        x = _solve(matrix, b)
        norms = np.linalg.norm(matrix, axis=0)
        y, *_ = scipy.linalg.lstsq(matrix / norms, b, lapack_driver="gelsy", cond=1e-15)
        mine, theirs = np.abs(matrix @ x - b).max(), np.abs(matrix / norms @ y - b).max()
        # the least-squares residual of a rank-revealing solve, 1.5x plus rounding (measured 67% of the bound)
        assert np.isfinite(x).all() and mine <= 1.5 * theirs + 1e-13


MISSED = (r"biharmonic_lightning: boundary residual .* did not reach tol=1e-08 within "
          r"max_columns=150 \(basis of \d+ columns after \d+ steps\); raise max_columns or tol")


def test_a_fit_that_misses_its_tolerance_raises_with_the_built_scheme():
    with pytest.raises(coords.NotConverged, match=MISSED + "; pass not_converged='warn' to accept") as info:
        coords.make("biharmonic_lightning", shapes.l_shape(), max_columns=150)
    scheme = info.value.result
    assert max(scheme.residual.values()) > 1e-8 and scheme.params["max_columns"] == 150
    assert scheme([[0.5, 0.5]]).alpha.shape == (1, 6)


def test_a_fit_that_misses_its_tolerance_warns_on_request():
    with pytest.warns(coords.ConvergenceWarning, match=MISSED + r" \(not_converged='warn'\)"):
        scheme = coords.make("biharmonic_lightning", shapes.l_shape(), max_columns=150,
                             not_converged="warn")
    assert max(scheme.residual.values()) > 1e-8


@pytest.mark.parametrize("options, error, message", [
    ({"tol": 0.0}, ValueError, r"tol must be a finite number > 0, got 0.0"),
    ({"tol": 1.5}, ValueError, r"tol must be < 1 \(a boundary residual relative to the data\), got 1.5"),
    ({"tol": "1e-8"}, TypeError, r"tol must be a real number, got str"),
    ({"max_columns": 10}, ValueError, r"max_columns must be >= 50, got 10"),
    ({"max_columns": 2.5}, TypeError, r"max_columns must be an integer, got float 2.5"),
    ({"poles": 3}, ValueError, r"unknown option\(s\) 'poles' for scheme 'harmonic_lightning'"),
    ({"not_converged": "ignore"}, ValueError, r"not_converged must be one of 'raise', 'warn'; got 'ignore'"),
])
def test_bad_options_are_refused(options, error, message):
    with pytest.raises(error, match=message):
        coords.make("harmonic_lightning", shapes.square(), **options)


def test_fit_history_records_every_step():
    result = fit(coords.Cage(shapes.square()), biharmonic=False, tol=1e-8, max_columns=4000)
    steps = result.history
    assert steps and all(set(s) >= {"poles", "degree", "columns", "rows", "value", "normal"}
                         for s in steps)
    assert [s["columns"] for s in steps] == sorted(s["columns"] for s in steps)
    assert result.residual["value"] == min(s["value"] for s in steps)


#: One shrink step of the random-polygon tests costs two adaptive fits, and their strategy
#: draws a seed (nothing meaningful shrinks): a failure reports the drawn polygon's seed and
#: size at once instead of shrinking for minutes.
NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)


# Measured numbers of the two tests below stand in comments, outside the functions: hypothesis
# derives the ci profile's examples from the test's source, docstring included.
# Harmonic, angles >= 5°: <= 9.6e-9 over 70 draws (a 7.8° spike beside a 350° notch among
# them), bases of at most 975 columns.
@settings(max_examples=10, deadline=None, phases=NO_SHRINK)
@given(vertices=general_polygons(4, 7, min_angle=5.0))
def test_harmonic_fits_meet_the_target_on_random_polygons(vertices):
    """Random simple polygons with angles ≥ 5° (the target class): harmonic fits meet
    tol = 1e-8."""
    assert coords.make("harmonic_lightning", vertices).residual["value"] <= DEFAULT_TOL


# Biharmonic, angles >= 15°: <= 8.1e-8 over 55 draws (bases of at most 1470 columns); a 4-gon
# with a 19° vertex once stopped at 7.9e-8, and just outside the class a 5-gon with a 14.9°
# spike beside a 230° vertex at 1.0e-7: the bound is 3x that.  Sharper spikes beside a reflex
# vertex make a fit cost minutes (a hexagon with a 7.8° spike beside a 350° notch needs 6644
# columns for 5.7e-7; 3190 for a 7.7° spike beside a 289° vertex), so that part of the 5°
# class is measured in docs/lightning.md, not drawn here.
@pytest.mark.slow
@settings(max_examples=8, deadline=None, phases=NO_SHRINK)
@given(vertices=general_polygons(4, 7, min_angle=15.0))
def test_biharmonic_residual_on_random_polygons(vertices):
    """Random simple polygons with angles ≥ 15°: biharmonic fits reach 3e-7 (values and
    c·∂u/∂n); 1e-8 is the target (the shortfall: docs/lightning.md)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", coords.ConvergenceWarning)
        biharmonic = coords.make("biharmonic_lightning", vertices, not_converged="warn")
    assert max(biharmonic.residual.values()) <= 3e-7


def test_expanded_evaluation_matches_term_by_term():
    """Inside, the coordinates come from Taylor expansions of F and G on boxes
    (coords.lightning.expansion); they agree with the basis evaluated term by term on a grid
    over the L (two thirds of its points in boxes), values, gradients and Hessians.  Measured
    (harmonic / biharmonic): values 5.8e-15 / 2.5e-12, gradients 1.8e-13 / 7.9e-11, Hessians
    3.1e-11 / 1.4e-8 against Hessians up to 200-300 (7e-11 of them)."""
    from coords.compare.benchmark import grid_points
    from coords.lightning import expansion
    from coords.lightning.fit import CHUNK_FLOATS, evaluate
    for name in NAMES:
        scheme = built(name, "l_shape")
        cage, fitted = scheme.cage, scheme._fit
        points = grid_points(cage, 200)
        code, index, _ = cage.classify(points)
        z = ((points[:, 0] + 1j * points[:, 1]) - fitted.centre) / fitted.scale
        c = expansion.complex_coefficients(fitted.basis.full_coefficients(fitted.coefficients))
        boxed = sum(len(b[0]) for b in expansion.expanded_boxes(fitted.basis, c, z, CHUNK_FLOATS))
        assert boxed >= 0.5 * len(points)
        fast = evaluate(fitted, points, code, index, 2)
        slow = evaluate(fitted, points, code, index, 2, expand=False)
        assert np.abs(fast[0] - slow[0]).max() <= 1e-10
        for d in range(1, 6):
            assert np.abs(fast[d] - slow[d]).max() <= 1e-9 * np.abs(slow[d]).max()


def test_rows_come_back_in_the_callers_order():
    """The scheme evaluates in Z-order (boxes in whole chunks) and returns the caller's order:
    a shuffled call gives the shuffled rows, and a refusal names the caller's row."""
    scheme = built("biharmonic_lightning", "l_shape")
    points = scheme.cage.sample_interior(1500, seed=10)
    perm = np.random.default_rng(11).permutation(len(points))
    a, b = scheme(points, derivatives=1), scheme(points[perm], derivatives=1)
    assert np.array_equal(b.points, points[perm])
    for key in ("alpha", "beta", "grad_alpha", "grad_beta"):
        # rows fall into other boxes: expansion vs direct sums, within the expansion's error (measured 0 here)
        assert np.abs(getattr(a, key)[perm] - getattr(b, key)).max() <= 1e-9
    bad = points.copy()
    bad[700] = [10.0, 10.0]
    with pytest.raises(ValueError, match=r"1 of 1500 points lie outside the cage.*row 700"):
        scheme(bad)


@pytest.mark.parametrize("biharmonic", [False, True])
def test_the_fit_does_not_depend_on_the_evaluation_threads(monkeypatch, biharmonic):
    """The rows and the check-set residuals are built chunk by chunk on the evaluation threads
    (``coords.evaluation.run_chunks``); one thread and two give the same fit, bit for bit."""
    from coords import evaluation
    from coords.lightning import fit as fit_module
    cage = coords.Cage(shapes.builtin.vertices("l_shape"))
    # small chunks: tens of them in every row build and check (64 samples at least each)
    monkeypatch.setattr(fit_module, "FIT_CHUNK_FLOATS", 20_000)
    fits = []
    for threads in (1, 2):
        monkeypatch.setattr(evaluation, "NUM_THREADS", threads)
        fits.append(fit(cage, biharmonic, DEFAULT_TOL, 8000))
    np.testing.assert_array_equal(fits[0].coefficients, fits[1].coefficients)
    assert fits[0].history == fits[1].history


def test_benchmark_lightning_mode_times_both_schemes():
    """``python -m compare.benchmark lightning``: set-up and evaluation of both lightning
    schemes against igl.mvc on the same grid points, on a tiny cage."""
    from coords.compare import benchmark
    r = benchmark.run_lightning(grid=24, vertices=6, repeat=1)
    cage, points = benchmark.bem_setup(24, 6, 1)
    assert r["points"] == len(points) > 0 and r["igl_mvc"] > 0
    for name in benchmark.LIGHTNING_SCHEMES:
        x = r[name]
        assert x["setup"] > 0 and x["evaluate"] > 0 and x["columns"] > 0
        assert max(v for v in x["residual"].values() if v is not None) <= DEFAULT_TOL


def test_benchmark_lightning_setup_rows_carry_their_targets():
    """The set-up table of ``python -m compare.benchmark lightning``: one row per cage and
    scheme with the issue's target, on a tiny flower and without the giraffe."""
    from coords.compare import benchmark
    r = benchmark.run_lightning_setup(repeat=1, giraffe=False, flower_vertices=6)
    assert [(x["label"], x["scheme"]) for x in r["rows"]] == [
        ("flower 6", name) for name in benchmark.LIGHTNING_SCHEMES]
    for x in r["rows"]:
        assert x["target"] == benchmark.LIGHTNING_SETUP_TARGETS["flower"] == 1.0
        assert x["met"] == (x["seconds"] <= 1.0)
        assert x["seconds"] > 0 and x["cpu"] > 0 and x["columns"] > 0 and x["steps"] >= 1
        assert x["residual"] <= DEFAULT_TOL


@pytest.mark.parametrize("kwargs, error, message", [
    ({"repeat": 0}, ValueError, r"repeat must be >= 1, got 0"),
    ({"flower_vertices": 2}, ValueError, r"flower_vertices must be >= 3, got 2"),
    ({"repeat": 1.5}, TypeError, r"repeat must be an integer, got float 1.5"),
])
def test_benchmark_lightning_setup_refuses_bad_sizes(kwargs, error, message):
    from coords.compare import benchmark
    with pytest.raises(error, match=message):
        benchmark.run_lightning_setup(giraffe=False, **kwargs)


def test_benchmark_lightning_mode_refuses_a_cage_of_two_vertices(capsys):
    import cli_checks
    from coords.compare import benchmark
    cli_checks.usage_and_error_line(capsys, benchmark.main, ["lightning", "--vertices", "2"],
                                    "python -m compare.benchmark", r"--vertices must be >= 3, got 2")


def _notched_cage() -> np.ndarray:
    """The random 12-gon with a 9.8° spike beside a 350° notch (the two share an edge)."""
    from coords.shapes.random import first_well_shaped
    return first_well_shaped(0, 12, 0.01, 5.0)


def test_samples_resolve_the_bumps_of_poles_in_a_narrow_notch():
    """Each bisector pole p of a vertex makes a bump of width dist(p, edge) on the adjacent
    edges; around the pole's foot (its distance d from the vertex) consecutive fitting samples
    must be closer than that width.  At the 350° notch of the random 12-gon the width is
    0.085 d, five times below the spacing of uniformly clustered samples."""
    from coords.lightning.fit import (Samples, _normalised, _poles, interior_angles,
                                      local_lengths)
    cage = coords.Cage(_notched_cage())
    v, _, _ = _normalised(cage)
    sign = 1.0 if cage.is_ccw else -1.0
    m, ell = len(v), local_lengths(v)
    assert np.degrees(interior_angles(v, sign)).max() > 350.0
    n_poles = np.full(m, 20)
    samples = Samples(v, sign, ell, n_poles, 20, 3)
    poles, scales, owners = _poles(v, sign, ell, n_poles)
    e = np.roll(v, -1) - v
    checked = 0
    for p, d, k in zip(poles, scales, owners):
        for j, t_vertex in ((k, 0.0), ((k - 1) % m, 1.0)):  # the two edges at vertex k
            c = abs(e[j])
            foot = abs(t_vertex - d / c)  # parameter of the point at distance d from v_k
            if not 0.0 < foot < 0.5:
                continue
            t = np.sort(samples.t[samples.edge == j])
            along = np.clip(((p - v[j]) * np.conj(e[j])).real / c**2, 0.0, 1.0)
            width = abs(p - (v[j] + along * e[j]))  # distance of p to edge j
            gap = np.diff(t)[np.clip(np.searchsorted(t, foot) - 1, 0, len(t) - 2)] * c
            assert gap < width, (k, j, d, gap, width)
            checked += 1
    assert checked > 100


def test_edge_poles_are_graded_along_a_thin_spike():
    """Beyond the vertex's pole reach, edge poles on the two edges of the 9.8° spike sit at
    feet whose spacing follows the local width (about w / EDGE_DENSITY), i.e. geometrically in
    the distance to the tip; every pole is outside the cage."""
    from coords.lightning.fit import (EDGE_DENSITY, _normalised, edge_poles, edge_widths,
                                      interior_angles, local_lengths)
    cage = coords.Cage(_notched_cage())
    v, centre, scale = _normalised(cage)
    sign = 1.0 if cage.is_ccw else -1.0
    m, ell = len(v), local_lengths(v)
    tip = int(np.argmin(interior_angles(v, sign)))
    poles, scales, owners, feet = edge_poles(v, sign, ell, np.full(m, EDGE_DENSITY))
    points = np.column_stack([poles.real, poles.imag]) * scale + [centre.real, centre.imag]
    assert not cage.contains(points).any()
    j = (tip - 1) % m  # the edge that ends at the tip
    t = np.sort(feet[owners == j])
    s = (1.0 - t) * abs(v[tip] - v[j])  # distance of the feet to the tip
    near = s < 0.5 * abs(v[tip] - v[j])
    spacing = np.abs(np.diff(s))[near[1:]]
    width = edge_widths(v, j, t[1:])[near[1:]]
    assert near.sum() >= 5
    assert np.all((spacing > 0.3 * width / EDGE_DENSITY) & (spacing < 3.0 * width / EDGE_DENSITY))


def test_vertex_terms_keep_their_gradient_next_to_the_vertex():
    """The gradient of x'φ and y'φ at 1e-7 from a vertex, from the basis, against the closed
    form ``∇(x'φ) = (φ - x'y'/r², x'²/r²)``, ``∇(y'φ) = (-y'²/r², φ + x'y'/r²)`` in the local
    coordinates: to 1e-12 (evaluating z̄F' - v̄F' instead of (z̄ - v̄)F' loses eps |v| / r ~ 1e-9)."""
    from coords.geometry import INSIDE
    basis = built("biharmonic_lightning", "l_shape")._fit.basis
    v, m = basis.geometry.vertices, basis.geometry.m
    for k in range(m):
        inward = -(np.roll(v, -1)[k] - v[k] + np.roll(v, 1)[k] - v[k])
        inward *= 1e-7 / abs(inward)
        z = np.array([v[k] + inward])
        code, index = np.array([INSIDE]), np.array([0])
        h, hx, hy = basis.terms(z, code, index, 1)
        T = h.shape[1]
        phi = basis.geometry.vertex_logs(z, code, index)[0][0, k].imag
        d = z[0] - v[k]
        x, y, r2 = d.real, d.imag, abs(d) ** 2
        got = np.array([[hx[0, T - 2 * m + 2 * k].imag, hy[0, T - 2 * m + 2 * k].imag],
                        [hx[0, T - 2 * m + 2 * k + 1].imag, hy[0, T - 2 * m + 2 * k + 1].imag]])
        want = np.array([[phi - x * y / r2, x * x / r2], [-y * y / r2, phi + x * y / r2]])
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max(), (k, got, want)


def test_fast_term_paths_match_their_definitions():
    """The shortcuts of the basis evaluation against the definitions, on the L's fits at
    interior and boundary points: the harmonic corner powers as powers of (z - v)^(π/θ)
    against exp(ν ℓ) and the normal derivative ``n ∂_z h + n̄ ∂_z̄ h`` against
    ``n_x h_x + n_y h_y`` (both to 1e-13 of the largest term), and the block sums of the
    Goursat parts against ``F @ c``, ``G @ c`` (to 1e-13 of the largest sum)."""
    from coords.lightning import basis as B, expansion
    for name in NAMES:
        scheme = built(name, "l_shape")
        cage, fitted = scheme.cage, scheme._fit
        b = fitted.basis
        pts = np.vstack([cage.sample_interior(200, seed=12), boundary_sample(cage, 100, seed=13)[0]])
        code, index, _ = cage.classify(pts)
        z = ((pts[:, 0] + 1j * pts[:, 1]) - fitted.centre) / fitted.scale
        normal = np.exp(1j * np.random.default_rng(14).uniform(0, 2 * np.pi, len(z)))
        h, hx, hy = b.terms(z, code, index, 1)
        _, dn = b._fill(z, code, index, 1, normal)
        want = normal.real[:, None] * hx + normal.imag[:, None] * hy
        assert np.abs(dn - want).max() <= 1e-13 * np.abs(want).max()
        if not b.biharmonic:
            ell, dz = b.geometry.vertex_logs(z, code, index)
            wk = b.wedge_vertex
            slow_path = B._powers

            def refuse(*args):  # the fast path must not fall back to one exp per term
                raise AssertionError("_harmonic_powers fell back to _powers")
            with pytest.MonkeyPatch.context() as mp:
                mp.setattr(B, "_powers", refuse)
                fast = B._harmonic_powers(ell[:, wk], (dz == 0)[:, wk], b.wedge_exponent, wk, 2,
                                          1.0 / dz[:, wk])
            assert B._powers is slow_path
            slow = B._powers(ell[:, wk], (dz == 0)[:, wk], b.wedge_exponent, 2, 1.0 / dz[:, wk])
            assert fast[0].shape[1] > 0
            for f, s in zip(fast, slow):
                assert np.abs(f - s).max() <= 1e-13 * np.abs(s).max()
        inner = code == coords.geometry.INSIDE
        c = expansion.complex_coefficients(b.full_coefficients(fitted.coefficients))
        F, G = b.goursat(z[inner], code[inner], index[inner])
        Fc, Gc = b.goursat_sums(z[inner], code[inner], index[inner], c)
        assert np.abs(Gc - G @ c).max() <= 1e-13 * np.abs(G @ c).max()
        assert (F is None) == (Fc is None)
        if F is not None:
            assert np.abs(Fc - F @ c).max() <= 1e-13 * np.abs(F @ c).max()


def test_the_solve_in_place_equals_the_copying_one():
    """``_solve(A, b, overwrite=True)`` (the fit's call: scales and factorises A in place)
    gives the bits of the copying solve."""
    from coords.lightning.fit import Samples, _solve, _system, local_lengths
    basis = built("biharmonic_lightning", "l_shape")._fit.basis
    v = basis.geometry.vertices
    samples = Samples(v, basis.geometry.sign, local_lengths(v), np.full(len(v), 8), basis.degree, 3)
    A, b = _system(basis, samples, True)
    assert A.flags.f_contiguous
    copied = _solve(A, b)
    assert np.array_equal(copied, _solve(A, b, overwrite=True))
