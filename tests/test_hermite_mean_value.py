"""Hermite mean value coordinates (Dyken and Floater 2009): formulas, quadrature, Hermite limits.

Run this file as a script (``cd tests && python test_hermite_mean_value.py``) to print the
quadrature-accuracy table quoted in the scheme's docstring.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec

import coords
from coords import shapes
from conftest import interior_points, oriented_cages
from polygons import polygons

NAME = "hermite_mean_value"
DEFAULT_ORDER = coords.scheme_class(NAME).options["quadrature_order"].default


def make(vertices, **options):
    return coords.make(NAME, vertices, **options)


CAGES = oriented_cages()


def near_points(cage, distance, ts=(0.1, 0.37, 0.5, 0.83)):
    """Points at ``distance`` (relative to the diameter) inside every edge, with edge and t."""
    y, e, t = cage.edge_points(ts)
    p = y + distance * cage.diameter * cage.normals[e]
    keep = cage.contains(p, boundary=False)
    return p[keep], y[keep], e[keep], t[keep]


# ---------------------------------------------------------------------- the formulas
@pytest.mark.parametrize("name, v", CAGES, ids=[c[0] for c in CAGES])
def test_J_is_twice_the_normal_derivative_of_mean_value(name, v):
    """Eq. (4) against mean_value's exact on-edge gradient: J_i = 2 ∂λ_i/∂n."""
    cage = coords.Cage(v)
    scheme = make(cage)
    mv = coords.make("mean_value", cage)
    ts = np.array([0.02, 0.3, 0.5, 0.77, 0.98])
    for k in range(cage.m):
        y = cage.vertices[k] + ts[:, None] * cage.edges[k]
        grad = mv(y, derivatives=1).grad_alpha
        assert (mv.cage.classify(y)[0] == 1).all()
        dn = grad @ cage.normals[k]
        J = scheme.boundary_J(k, ts)
        # Eq. (4) and mean_value's on-edge gradient, two closed forms: rounding (measured 2.4e-14 relative)
        assert np.abs(J / 2 - dn).max() <= 1e-11 * (1 + np.abs(dn).max())
        # the identities that make partition of unity and linear precision exact
        # closed-form identities: rounding (measured 3.6e-15 of |J|)
        assert np.abs(J.sum(axis=1)).max() <= 1e-12 * np.abs(J).max()
        assert np.abs(J @ cage.vertices - 2 * cage.normals[k]).max() <= 1e-12 * np.abs(J).max()


def test_J_at_edge_end_points_is_the_one_sided_limit():
    cage = coords.Cage(shapes.l_shape())
    scheme = make(cage)
    for k in range(cage.m):
        ends = scheme.boundary_J(k, [0.0, 1.0])
        close = scheme.boundary_J(k, [1e-9, 1 - 1e-9])
        # J at 1e-9 from an end differs from the end value by O(1e-9) (measured 4.9e-9 of |J|)
        assert np.abs(ends - close).max() <= 1e-7 * np.abs(ends).max()


def reference_coordinates(scheme, x):
    """α, β of Eqs. (1)-(3) with scipy's adaptive quadrature of K[J_i] (break point at the
    projection of x on each edge) and the closed-form mean value coordinates."""
    cage = scheme.cage
    v, m = cage.vertices, cage.m
    sigma = 1.0 if cage.is_ccw else -1.0
    s = v - x
    r = np.hypot(*s.T)
    sn = np.roll(s, -1, axis=0)
    cross = s[:, 0] * sn[:, 1] - s[:, 1] * sn[:, 0]
    theta = np.arctan2(cross, np.einsum("ij,ij->i", s, sn))
    tau = sigma * np.tan(theta / 2)
    w = (np.roll(tau, 1) + tau) / r
    phi = w.sum()
    K = np.zeros(m)
    for k in range(m):
        e = cage.edges[k]
        s0 = float(np.clip(np.dot(x - v[k], e) / np.dot(e, e), 1e-9, 1 - 1e-9))

        def integrand(t, k=k, e=e):
            return scheme.boundary_J(k, [t])[0] / np.hypot(*(v[k] + t * e - x)) ** 3

        val, _ = quad_vec(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, points=[s0], limit=400)
        K += sigma * cross[k] * val
    alpha = w / phi - K / phi**2
    beta = 2 * tau * (1 / r + 1 / np.roll(r, -1)) / phi**2
    return alpha, beta


@pytest.mark.parametrize("name, v", [CAGES[2], CAGES[7]], ids=["l_shape", "comb-cw"])
def test_values_match_scipy_quadrature(name, v):
    """α, β against scipy.integrate.quad_vec of the defining integrals, inside and near edges."""
    cage = coords.Cage(v)
    scheme = make(cage)
    pts = np.vstack([interior_points(cage, 3, seed=11)] +
                    [near_points(cage, d, ts=(0.3,))[0][:2] for d in (1e-3, 1e-7)])
    res = scheme(pts)
    for x, a, b in zip(pts, res.alpha, res.beta):
        ra, rb = reference_coordinates(scheme, x)
        # quad_vec asked for epsrel 1e-13: measured 3.3e-16 (α), 5.9e-17·diameter (β)
        assert np.abs(a - ra).max() <= 1e-13
        assert np.abs(b - rb).max() <= 1e-14 * cage.diameter


# ---------------------------------------------------------------------- quadrature accuracy
def accuracy_sample(cage, rng):
    """Interior points and points 1e-2 ... 1e-12 (relative) from edges and vertices."""
    sets = {"interior": interior_points(cage, 200, seed=7)}
    m = cage.m
    for d in (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
        e = rng.integers(0, m, 40)
        t = rng.uniform(0.02, 0.98, 40)
        p = cage.vertices[e] + t[:, None] * cage.edges[e] + d * cage.diameter * cage.normals[e]
        k = rng.integers(0, m, 10)
        bis = cage.normals[k] + cage.normals[k - 1]
        pv = cage.vertices[k] + d * cage.diameter * bis / np.linalg.norm(bis, axis=1)[:, None]
        q = np.vstack([p, pv])
        sets[f"{d:g}"] = q[cage.contains(q, boundary=False)]
    return sets


def quadrature_errors(orders, cage_names=("square", "l_shape", "star", "comb"), reference=40, n_sets=None):
    """Max |α - α_ref| and max |∇α - ∇α_ref| (and β's) per order and distance class, the
    reference being the same scheme with ``quadrature_order=reference``."""
    rng = np.random.default_rng(0)
    values = {o: {} for o in orders}
    grads = {o: {} for o in orders}
    for name in cage_names:
        cage = coords.Cage(shapes.builtin.vertices(name))
        sets = accuracy_sample(cage, rng)
        if n_sets is not None:
            sets = dict(list(sets.items())[:n_sets])
        ref = make(cage, quadrature_order=reference)
        refs = {k: ref(p, derivatives=1) for k, p in sets.items()}
        for o in orders:
            scheme = make(cage, quadrature_order=o)
            for k, p in sets.items():
                r, rr = scheme(p, derivatives=1), refs[k]
                ea = max(np.abs(r.alpha - rr.alpha).max(), np.abs(r.beta - rr.beta).max() / cage.diameter)
                eg = max(np.abs(r.grad_alpha - rr.grad_alpha).max() * cage.diameter,
                         np.abs(r.grad_beta - rr.grad_beta).max())
                values[o][k] = max(values[o].get(k, 0.0), ea)
                grads[o][k] = max(grads[o].get(k, 0.0), eg)
    return values, grads


def test_quadrature_converges_and_default_is_at_rounding_level():
    """The measured table of the docstring, on two cages and the interior and 1e-2 classes."""
    orders = (4, 8, DEFAULT_ORDER)
    values, grads = quadrature_errors(orders, cage_names=("l_shape", "comb"), n_sets=2)
    worst = {o: max(values[o].values()) for o in orders}
    assert worst[4] > 1e3 * worst[8] > 0  # measured 1.3e-6 and 2.1e-11
    assert worst[DEFAULT_ORDER] <= 1e-14  # measured 6e-16
    assert max(grads[DEFAULT_ORDER].values()) <= 1e-12  # gradient (times diameter): 3e-14


# ---------------------------------------------------------------------- identities, orientation
@pytest.mark.parametrize("name, v", CAGES, ids=[c[0] for c in CAGES])
def test_identities_inside_near_and_on_the_boundary(name, v):
    cage = coords.Cage(v)
    scheme = make(cage)
    y, e, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    sets = [interior_points(cage, 200, seed=3), near_points(cage, 1e-12)[0], y, cage.vertices]
    for pts in sets:
        res = scheme(pts)
        # measured worst over 300 random polygons: 5e-15 (Σα) and 4e-15 (identity)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= scheme.tolerance
        recon = res.alpha @ cage.vertices + res.beta @ cage.normals
        assert np.abs(recon - pts).max() <= scheme.tolerance * cage.diameter
    on = scheme(y)
    # on the edges the Hermite limit is the hat function: rounding (measured 6e-16)
    assert np.abs(on.alpha - cage.hat_functions(e, t)).max() <= scheme.tolerance
    assert np.abs(on.beta).max() == 0.0
    at = scheme(cage.vertices)
    assert np.array_equal(at.alpha, np.eye(cage.m)) and not at.beta.any()


@pytest.mark.parametrize("name", ["l_shape", "comb"])
def test_clockwise_and_relabelled_cages_permute_columns(name):
    v = shapes.builtin.vertices(name)
    m = len(v)
    cage = coords.Cage(v)
    inner = interior_points(cage, 50, seed=5)
    pts = np.vstack([inner, near_points(cage, 1e-9)[0]])
    base = make(v)(pts)
    # reversed order: vertex j is old vertex m-1-j, edge j is old edge m-2-j
    rev = make(v[::-1].copy())(pts)
    vmap, emap = m - 1 - np.arange(m), (m - 2 - np.arange(m)) % m
    # relabelling reorders the same sums: rounding, 300x the measured 3.3e-16 α and 400x the
    # measured 2.5e-17·diameter β
    assert np.abs(rev.alpha - base.alpha[:, vmap]).max() <= 1e-13
    assert np.abs(rev.beta - base.beta[:, emap]).max() <= 1e-14 * cage.diameter
    # gradients away from the boundary (near it rounding grows like 1e-16 diameter / distance)
    g_base, g_rev = make(v)(inner, derivatives=1), make(v[::-1].copy())(inner, derivatives=1)
    # interior gradients: rounding (350x the measured 2.8e-13 α·diameter, 500x the measured 2e-15 β)
    assert np.abs(g_rev.grad_alpha - g_base.grad_alpha[:, vmap]).max() * cage.diameter <= 1e-10
    assert np.abs(g_rev.grad_beta - g_base.grad_beta[:, emap]).max() <= 1e-12
    for shift in (1, 3):
        rolled = make(np.roll(v, -shift, axis=0))(pts)
        # rolling the vertex order: rounding, as above (measured 2.2e-16 α, 2.5e-17·diameter β)
        assert np.abs(rolled.alpha - np.roll(base.alpha, -shift, axis=1)).max() <= 1e-13
        assert np.abs(rolled.beta - np.roll(base.beta, -shift, axis=1)).max() <= 1e-14 * cage.diameter


# ---------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("name, v", [CAGES[1], CAGES[4], CAGES[7]], ids=["square-cw", "star", "comb-cw"])
@pytest.mark.parametrize("distance", [None, 1e-3])
def test_gradient_matches_finite_differences(name, v, distance):
    """Central differences at interior points and 1e-3 (relative) from the edges."""
    cage = coords.Cage(v)
    scheme = make(cage)
    if distance is None:
        pts, h = interior_points(cage, 40, seed=8, margin=0.02 * cage.diameter), 1e-6
    else:
        pts, h = near_points(cage, distance)[0], 1e-8
    h *= cage.diameter
    res = scheme(pts, derivatives=1)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = scheme(pts + step), scheme(pts - step)
        for key, fd in (("alpha", (plus.alpha - minus.alpha) / (2 * h)),
                        ("beta", (plus.beta - minus.beta) / (2 * h))):
            grad = getattr(res, "grad_" + key)[..., axis]
            # central differences, h = 1e-6 or 1e-8 diameter: rounding ~1e-16/h (measured 1.5e-8)
            assert np.abs(fd - grad).max() <= 2e-6 * (1 + np.abs(grad).max())


def test_gradient_on_edges_is_the_limit_from_inside():
    """On open edges the gradient is the Hermite limit; interior gradients converge to it."""
    cage = coords.Cage(shapes.l_shape())
    scheme = make(cage)
    previous = None
    for d in (1e-4, 1e-6):
        p, y, e, t = near_points(cage, d)
        lim = scheme(y, derivatives=1)
        res = scheme(p, derivatives=1)
        err = max(np.abs(res.grad_alpha - lim.grad_alpha).max(), np.abs(res.grad_beta - lim.grad_beta).max())
        # linear convergence: measured 6.3e-3 and 6.3e-5 (62.8 d)
        assert err <= 100 * d
        if previous is not None:
            assert err <= 2e-2 * previous
        previous = err


# ---------------------------------------------------------------------- Hermite conditions
@pytest.mark.parametrize("name, v", CAGES + [("pants", shapes.pants())],
                         ids=[c[0] for c in CAGES] + ["pants"])
def test_hermite_conditions_at_the_boundary(name, v):
    """g → f and ∂g/∂n → d for single coordinates, at O(δ) from δ = 1e-4 to 1e-6 diameter.

    The residuals |α - hat|, |β|/diameter and |∂α/∂n|, |∂β_j/∂n - δ_jk| at edge parameters
    0.1, 0.37, 0.5, 0.83 are measured at three distances and their fitted rate in δ must be 1:
    a constant error (the limits missed) gives rate 0, a single distance cannot tell the two
    apart.  Measured by this loop (errors and rate are printed on failure): rates 0.999-1.003
    for every cage and both residuals, value residual 1.0 δ (β_k ≈ δ·diameter next to edge
    k), slope residual C δ with C = 33 (square), 63 (L), 391 (star), 278 (comb), 500 (pants).
    """
    cage = coords.Cage(v)
    scheme = make(cage)
    distances = np.array([1e-4, 1e-5, 1e-6])
    value_errors, slope_errors = [], []
    for d in distances:
        p, y, e, t = near_points(cage, d)
        res = scheme(p, derivatives=1)
        n = cage.normals[e]
        value_errors.append(max(np.abs(res.alpha - cage.hat_functions(e, t)).max(),
                                np.abs(res.beta).max() / cage.diameter))
        dadn = np.einsum("nmk,nk->nm", res.grad_alpha, n)
        dbdn = np.einsum("nmk,nk->nm", res.grad_beta, n)
        target = np.zeros_like(dbdn)
        target[np.arange(len(e)), e] = 1.0
        slope_errors.append(max(np.abs(dadn).max(), np.abs(dbdn - target).max()))
    for errors in (value_errors, slope_errors):
        rate = np.polyfit(np.log(distances), np.log(errors), 1)[0]
        assert 0.9 <= rate <= 1.1, (errors, rate)
    # the values meet the limit to first order with constant 1 (β), not merely at some rate
    assert max(np.array(value_errors) / distances) <= 1.1, value_errors


# ---------------------------------------------------------------------- options and errors
def test_quadrature_order_is_validated():
    square = shapes.square()
    with pytest.raises(ValueError, match="quadrature_order must be >= 2, got 1"):
        make(square, quadrature_order=1)
    with pytest.raises(ValueError, match="quadrature_order must be <= 64, got 65"):
        make(square, quadrature_order=65)
    with pytest.raises(TypeError, match="quadrature_order must be an integer, got float 8.0"):
        make(square, quadrature_order=8.0)
    with pytest.raises(TypeError, match="quadrature_order must be an integer, got bool"):
        make(square, quadrature_order=True)


def test_boundary_J_arguments_are_validated():
    scheme = make(shapes.square())
    with pytest.raises(ValueError, match="edge must be <= 3, got 4"):
        scheme.boundary_J(4, [0.5])
    with pytest.raises(TypeError, match="edge must be an integer"):
        scheme.boundary_J(1.0, [0.5])
    with pytest.raises(ValueError, match=r"s must have shape \(K,\), got shape \(1, 2\)"):
        scheme.boundary_J(0, [[0.5, 0.5]])
    with pytest.raises(ValueError, match=r"s must hold finite edge parameters in \[0, 1\]"):
        scheme.boundary_J(0, [1.5])
    with pytest.raises(ValueError, match=r"s must hold finite edge parameters in \[0, 1\]"):
        scheme.boundary_J(0, [np.nan])
    with pytest.raises(TypeError, match="s must be an array of real numbers"):
        scheme.boundary_J(0, ["a"])


# ---------------------------------------------------------------------- properties
@settings(max_examples=10)
@given(polygons(3, 10))
def test_property_default_quadrature_matches_a_finer_one(v):
    cage = coords.Cage(v)
    pts = np.vstack([interior_points(cage, 30, seed=1), near_points(cage, 1e-5, ts=(0.4,))[0]])
    coarse = make(cage)(pts, derivatives=1)
    fine = make(cage, quadrature_order=32)(pts, derivatives=1)
    # quadrature order 16 vs 32 at rounding level (measured 3.3e-16 α, 1.0e-11 gradient·diameter
    # over the ci profile's examples)
    assert np.abs(coarse.alpha - fine.alpha).max() <= 1e-13
    assert np.abs(coarse.grad_alpha - fine.grad_alpha).max() * cage.diameter <= 1e-10


@settings(max_examples=10)
@given(polygons(3, 10), st.integers(0, 2**16))
def test_property_hermite_interpolation_of_random_data(v, seed):
    """g = Σ α f + β d: g → f (piecewise linear) and ∂g/∂n → d, converging linearly."""
    cage = coords.Cage(v)
    rng = np.random.default_rng(seed)
    f, d = rng.normal(size=cage.m), rng.normal(size=cage.m)
    scheme = make(cage)
    errs = []
    for dist in (1e-5, 1e-7):
        p, y, e, t = near_points(cage, dist, ts=(0.25, 0.5, 0.75))
        res = scheme(p, derivatives=1)
        g = res.interpolate(f, d)
        slope = np.einsum("nk,nk->n", res.gradient(f, d), cage.normals[e])
        # g → f at O(distance) with distances ≤ 1e-5 (measured 4.3e-5)
        assert np.abs(g - cage.hat_functions(e, t) @ f).max() <= 1e-3
        errs.append(np.abs(slope - d[e]).max())
    # linear convergence from 1e-5 to 1e-7 gives 0.01; 0.05 and 1e-8 as margin (measured 20% of the bound)
    assert errs[1] <= 0.05 * errs[0] + 1e-8


# ---------------------------------------------------------------------- the measured table
def print_quadrature_table(orders=(4, 6, 8, 10, 12, 16)):
    """Print the accuracy table of the docstring (max over square, L, star and comb)."""
    values, grads = quadrature_errors(orders)
    classes = list(values[orders[0]])
    for title, table in (("max |α - α_40|, |β - β_40|/diam", values),
                         ("max |∇α - ∇α_40| diam, |∇β - ∇β_40|", grads)):
        print(title + "; columns: distance from the boundary (relative to the diameter)")
        print("order " + "".join(f"{c:>10}" for c in classes))
        for o in orders:
            print(f"{o:5d} " + "".join(f"{table[o][c]:10.1e}" for c in classes))


if __name__ == "__main__":
    print_quadrature_table()
