"""Green coordinates (Lipman, Levin, Cohen-Or 2008) and the Cauchy form (Weber et al. 2009)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec

import coords
from coords import shapes
from coords.schemes.green import cauchy_coordinates, deformation_data
from conftest import interior_points, oriented_cages
from polygons import polygons

NAME = "green"


CAGES = oriented_cages()
IDS = [c[0] for c in CAGES]


def complex_of(p):
    return p[..., 0] + 1j * p[..., 1]


def sample(cage, seed=0):
    """Interior points, points on the edges (with edge and t) and the vertices."""
    y, e, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    return interior_points(cage, 200, seed=seed), y, e, t


def quad_coordinates(cage, x, rho):
    """Eqs. (1)-(2) by scipy.integrate.quad_vec, G = -(1/2π) log(|x - y| / ρ)."""
    m = cage.m
    alpha, beta = np.zeros(m), np.zeros(m)
    for k in range(m):
        a, e, n, c = cage.vertices[k], cage.edges[k], cage.normals[k], cage.edge_lengths[k]
        s0 = float(np.clip(np.dot(x - a, e) / np.dot(e, e), 1e-9, 1 - 1e-9))

        def integrand(s):
            d = a + s * e - x
            r2 = d @ d
            dG = -(d @ n) / r2 / (2 * np.pi)  # ∂G/∂n_y with the inward normal
            G = -np.log(np.sqrt(r2) / rho) / (2 * np.pi)
            return np.array([(1 - s) * dG, s * dG, -G]) * c

        val, _ = quad_vec(integrand, 0.0, 1.0, epsabs=1e-15, epsrel=1e-13, points=[s0], limit=400)
        alpha[k] += val[0]
        alpha[(k + 1) % m] += val[1]
        beta[k] = val[2]
    return alpha, beta


@pytest.mark.parametrize("name, v", [CAGES[2], CAGES[5]], ids=["l_shape", "star-cw"])
def test_values_match_scipy_quadrature_of_the_definitions(name, v):
    cage = coords.Cage(v)
    scheme = coords.make(NAME, cage)
    y, e, _ = cage.edge_points([0.3])
    pts = np.vstack([interior_points(cage, 4, seed=2), (y + 1e-4 * cage.diameter * cage.normals[e])[:3]])
    res = scheme(pts)
    for x, a, b in zip(pts, res.alpha, res.beta):
        qa, qb = quad_coordinates(cage, x, rho=2 * cage.radius)
        # quad_vec asked for epsrel 1e-13 (its own error target) with a 10x margin: measured 8.4e-15 (α)
        assert np.abs(a - qa).max() <= 1e-12
        # same quadrature target for β (measured 2.2e-16·diameter)
        assert np.abs(b - qb).max() <= 1e-12 * cage.diameter


def test_length_unit_only_shifts_beta_by_edge_lengths():
    """Another unit ρ' adds c_k log(ρ/ρ')/2π to β_k (module docstring); here ρ' = 1."""
    cage = coords.Cage(shapes.l_shape())
    x = np.array([0.4, 0.7])
    b = coords.make(NAME, cage)([x]).beta[0]
    _, qb = quad_coordinates(cage, x, rho=1.0)
    shift = cage.edge_lengths * np.log(2 * cage.radius) / (2 * np.pi)
    # same quadrature target as above (measured 8.3e-17)
    assert np.abs(b + shift - qb).max() <= 1e-12


@pytest.mark.parametrize("name, v", CAGES, ids=IDS)
def test_partition_of_unity_and_linear_precision(name, v):
    """Σ φ = 1 and Σ φ_i v_i + Σ ψ_k n_k = x inside, on edges and at vertices."""
    cage = coords.Cage(v)
    scheme = coords.make(NAME, cage)
    inside, y, _, _ = sample(cage)
    near = y + 1e-12 * cage.diameter * cage.normals[cage.edge_points([0.1, 0.37, 0.5, 0.83])[1]]
    near = near[cage.contains(near, boundary=False)]
    for pts in (inside, near, y, cage.vertices):
        res = scheme(pts)
        # measured worst over 300 random polygons: 2.8e-14 (on edges)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= scheme.tolerance
        recon = res.alpha @ cage.vertices + res.beta @ cage.normals
        assert np.abs(recon - pts).max() <= scheme.tolerance * cage.diameter


@pytest.mark.parametrize("name, v", [CAGES[2], CAGES[7]], ids=["l_shape", "comb-cw"])
def test_boundary_values_are_the_inner_limits(name, v):
    """Values and derivatives on edges, and values at vertices, are the limits from inside."""
    cage = coords.Cage(v)
    scheme = coords.make(NAME, cage)
    y, e, _ = cage.edge_points([0.1, 0.5, 0.83])
    lim = scheme(y, derivatives=2)
    errors = []
    for d in (1e-6, 1e-9):
        res = scheme(y + d * cage.diameter * cage.normals[e], derivatives=2)
        D = cage.diameter
        errors.append(max(np.abs(res.alpha - lim.alpha).max(), np.abs(res.beta - lim.beta).max() / D,
                          np.abs(res.grad_alpha - lim.grad_alpha).max() * D,
                          np.abs(res.grad_beta - lim.grad_beta).max(),
                          np.abs(res.hess_alpha - lim.hess_alpha).max() * D * D,
                          np.abs(res.hess_beta - lim.hess_beta).max() * D))
    # linear convergence (Hessian error times diameter² dominates): measured 9.4e-3 and 9.4e-6
    # (comb), 3.6e-4 and 3.6e-7 (L) at distances 1e-6 and 1e-9
    assert errors[0] <= 5e-2 and errors[1] <= 2e-3 * errors[0]
    k = np.arange(cage.m)
    bis = cage.normals[k] + cage.normals[k - 1]
    bis /= np.linalg.norm(bis, axis=1)[:, None]
    at = scheme(cage.vertices)
    errors = []
    for d in (1e-4, 1e-8):
        p = cage.vertices + d * cage.diameter * bis
        ok = cage.contains(p, boundary=False)
        res = scheme(p[ok])
        errors.append(max(np.abs(res.alpha - at.alpha[ok]).max(),
                          np.abs(res.beta - at.beta[ok]).max() / cage.diameter))
    # about O(distance log distance): measured 1.3e-3 and 2.5e-7 (comb), 7.3e-4 and 1.3e-7 (L)
    assert errors[0] <= 1e-2 and errors[1] <= 1e-3 * errors[0]


def test_not_interpolating():
    """Green coordinates do not have the Lagrange property (why lagrange=False)."""
    cage = coords.Cage(shapes.square())
    res = coords.make(NAME, cage)(cage.vertices)
    assert np.abs(res.alpha - np.eye(4)).max() > 0.1
    assert np.abs(res.beta).max() > 0.01


# ---------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("name, v", [CAGES[1], CAGES[4], CAGES[7]], ids=["square-cw", "star", "comb-cw"])
def test_derivatives_match_finite_differences_and_are_harmonic(name, v):
    cage = coords.Cage(v)
    scheme = coords.make(NAME, cage)
    pts = interior_points(cage, 40, seed=4, margin=0.02 * cage.diameter)
    h = 1e-6 * cage.diameter
    res = scheme(pts, derivatives=2)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = scheme(pts + step, derivatives=1), scheme(pts - step, derivatives=1)
        for key in ("alpha", "beta"):
            grad = getattr(res, "grad_" + key)
            fd = (getattr(plus, key) - getattr(minus, key)) / (2 * h)
            # central differences, h = 1e-6·diameter: rounding ~1e-16/h dominates; 220x the
            # measured 1.1e-10 (gradient), 230x the measured 2.9e-9 (Hessian)
            assert np.abs(fd - grad[..., axis]).max() <= 1e-8 * (1 + np.abs(grad).max())
            hess = getattr(res, "hess_" + key)
            fd = (getattr(plus, "grad_" + key) - getattr(minus, "grad_" + key)) / (2 * h)
            assert np.abs(fd - hess[..., axis, :]).max() <= 1e-7 * (1 + np.abs(hess).max())
    for hess in (res.hess_alpha, res.hess_beta):
        # Laplacian of the closed-form Hessian, rounding only: 1200x the measured 8.1e-16 relative
        # (5.3e-15 against Hessians up to 5.6)
        assert np.abs(hess[..., 0, 0] + hess[..., 1, 1]).max() <= 1e-12 * (1 + np.abs(hess).max())


@pytest.mark.parametrize("name", ["l_shape", "comb"])
def test_clockwise_and_relabelled_cages_permute_columns(name):
    v = shapes.builtin.vertices(name)
    m = len(v)
    cage = coords.Cage(v)
    pts = np.vstack([interior_points(cage, 50, seed=5), cage.vertices, cage.edge_points([0.3])[0]])
    base = coords.make(NAME, v)(pts)
    rev = coords.make(NAME, v[::-1].copy())(pts)
    vmap, emap = m - 1 - np.arange(m), (m - 2 - np.arange(m)) % m
    # relabelling reorders the same floating-point sums: rounding (measured 3.9e-16 α, 2.2e-16·diameter β)
    assert np.abs(rev.alpha - base.alpha[:, vmap]).max() <= 1e-13
    assert np.abs(rev.beta - base.beta[:, emap]).max() <= 1e-13 * cage.diameter
    for shift in (1, 4):
        rolled = coords.make(NAME, np.roll(v, -shift, axis=0))(pts)
        # rolling the vertex order: rounding as above (measured 3.1e-16 α, 2.8e-16·diameter β)
        assert np.abs(rolled.alpha - np.roll(base.alpha, -shift, axis=1)).max() <= 1e-13
        assert np.abs(rolled.beta - np.roll(base.beta, -shift, axis=1)).max() <= 1e-13 * cage.diameter


# ---------------------------------------------------------------------- Green map and Cauchy
@pytest.mark.parametrize("name, v", CAGES, ids=IDS)
def test_cauchy_coordinates_equal_the_green_map(name, v):
    cage = coords.Cage(v)
    scheme = coords.make(NAME, cage)
    inside, y, _, _ = sample(cage, seed=6)
    pts = np.vstack([inside, y, cage.vertices])
    C = cauchy_coordinates(cage, pts)
    z, zv = complex_of(pts), complex_of(cage.vertices)
    assert C.shape == (len(pts), cage.m) and C.dtype == complex
    # Cauchy form, direct closed-form sums: rounding (measured 4.5e-16 Σ C, 7.4e-16·diameter C z)
    assert np.abs(C.sum(axis=1) - 1).max() <= 1e-13
    assert np.abs(C @ zv - z).max() <= 1e-13 * cage.diameter
    rng = np.random.default_rng(len(name))
    target = cage.vertices + 0.2 * cage.diameter * rng.normal(size=cage.vertices.shape)
    green = scheme.deform(pts, target)
    # the Green map and the Cauchy form, two closed forms of one map: rounding (measured 1.4e-15·diameter)
    assert np.abs(C @ complex_of(target) - complex_of(green)).max() <= 1e-12 * cage.diameter
    # C_j = α_j + σ i (β_{j-1}/c_{j-1} - β_j/c_j)  (paper Sec. 5.2)
    res = scheme(pts)
    c = cage.edge_lengths
    sigma = 1.0 if cage.is_ccw else -1.0
    from_green = res.alpha + sigma * 1j * (np.roll(res.beta / c, 1, axis=1) - res.beta / c)
    # Sec. 5.2 identity between two closed forms: rounding, 580x the measured 5.2e-16
    assert np.abs(from_green - C).max() <= 3e-13


def test_green_map_reproduces_similarities_and_uses_edge_stretch():
    cage = coords.Cage(shapes.star())
    scheme = coords.make(NAME, cage)
    pts = interior_points(cage, 100, seed=9)
    angle, scale, shift = 0.7, 2.5, np.array([1.0, -3.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    target = scale * cage.vertices @ rot.T + shift
    # a similarity is reproduced exactly: rounding ~1e-16·scale·|shift| (measured 1.3e-15)
    assert np.abs(scheme.deform(pts, target) - (scale * pts @ rot.T + shift)).max() <= 1e-12
    f, d = deformation_data(cage, target)
    assert np.array_equal(f, target)
    # d_k = s_k n'_k: the target's unit normal times |e'_k| / |e_k|
    # the stretched target normal, a direct formula (measured 8.9e-16; default rtol=1e-5 dominates atol)
    assert np.allclose(d, scale * cage.normals @ rot.T, rtol=0, atol=1e-14)
    assert np.allclose(np.linalg.norm(d, axis=1), scale, rtol=0, atol=1e-14)  # the same formula


# ---------------------------------------------------------------------- errors
def test_deformation_data_validates_the_target():
    cage = coords.Cage(shapes.square())
    scheme = coords.make(NAME, cage)
    with pytest.raises(ValueError, match=r"target must have shape \(4, 2\), one target vertex "
                                         r"per cage vertex, got shape \(3, 2\)"):
        deformation_data(cage, shapes.square()[:3])
    with pytest.raises(ValueError, match="target must be finite"):
        scheme.deform([[0.5, 0.5]], np.full((4, 2), np.nan))
    with pytest.raises(TypeError, match="target must be an array of real numbers, got dtype complex"):
        deformation_data(cage, np.zeros((4, 2), dtype=complex))
    with pytest.raises(TypeError, match="cage must be a Cage"):
        deformation_data(None, shapes.square())


def test_cauchy_coordinates_validate_points():
    cage = coords.Cage(shapes.l_shape())
    with pytest.raises(ValueError, match=r"1 of 2 points lie outside the cage \(first: row 1"):
        cauchy_coordinates(cage, [[0.5, 0.5], [1.5, 1.5]])
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        cauchy_coordinates(cage, [0.5, 0.5])
    with pytest.raises(ValueError, match="points must be finite"):
        cauchy_coordinates(cage, [[np.inf, 0.5]])


# ---------------------------------------------------------------------- properties
@settings(max_examples=10)
@given(polygons(3, 12), st.integers(0, 2**16))
def test_property_cauchy_equals_green_map(v, seed):
    cage = coords.Cage(v)
    rng = np.random.default_rng(seed)
    pts = np.vstack([interior_points(cage, 40, seed=seed), cage.edge_points([0.25, 0.6])[0]])
    target = cage.vertices + 0.3 * cage.diameter * rng.normal(size=cage.vertices.shape)
    green = coords.make(NAME, cage).deform(pts, target)
    C = cauchy_coordinates(cage, pts)
    # two closed forms on random polygons: rounding (measured 1.3e-15·diameter over the hypothesis examples)
    assert np.abs(C @ complex_of(target) - complex_of(green)).max() <= 1e-12 * cage.diameter
    assert np.abs(C.sum(axis=1) - 1).max() <= 1e-12


@settings(max_examples=10)
@given(polygons(3, 12))
def test_property_harmonic_and_gradients_sum_to_zero(v):
    cage = coords.Cage(v)
    pts = interior_points(cage, 30, seed=3)
    res = coords.make(NAME, cage)(pts, derivatives=2)
    D = cage.diameter
    # Σ∇α = 0 and ∇(Σαv+βn) = I from closed forms: rounding, about 300x and 500x the measured
    # 3.1e-15 and 1.8e-15 over the ci profile's examples
    assert np.abs(res.grad_alpha.sum(axis=1)).max() * D <= 1e-12
    # ∇(Σ α v + Σ β n) = identity matrix
    jac = (np.einsum("nmk,mi->nik", res.grad_alpha, cage.vertices)
           + np.einsum("nmk,mi->nik", res.grad_beta, cage.normals))
    assert np.abs(jac - np.eye(2)).max() <= 1e-12
    for hess in (res.hess_alpha * D * D, res.hess_beta * D):
        # Laplacian of the closed-form Hessians: rounding, 500x the measured 1.9e-15 relative
        # (2.0e-13 against scaled Hessians up to 100)
        assert np.abs(hess[..., 0, 0] + hess[..., 1, 1]).max() <= 1e-12 * (1 + np.abs(hess).max())
