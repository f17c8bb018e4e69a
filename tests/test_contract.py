"""One contract for every registered scheme; each scheme's declared promises choose the checks.

A scheme registered anywhere in ``coords.schemes`` is picked up automatically.
"""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from conftest import built_scheme, interior_points

SCHEMES = coords.available()
CONTRACT_CAGES = ["square", "l_shape", "star"]


built = built_scheme  # shared with the other modules (conftest)


@pytest.fixture(params=SCHEMES)
def name(request):
    return request.param


@pytest.fixture(params=CONTRACT_CAGES)
def cage_name(request):
    return request.param


# Every scheme's promises, pinned: the contract below turns a False flag into a skip, so
# without this table switching a flag off would silently drop that scheme's checks.  Changing a
# row is a deliberate decision (say why in the commit); a new scheme needs a new row.
PROMISES = {
    #                   edge_int. hermite lagrange linear nonneg. max_d smooth
    "bbw":              (True,  False, True,  False, True,  1, False),
    "biharmonic_bem":   (False, True,  True,  True,  False, 2, True),
    "biharmonic_fem":   (True,  True,  True,  True,  False, 1, False),
    "biharmonic_lightning": (False, True, False, True, False, 2, True),
    "biharmonic_plate": (True,  True,  True,  True,  False, 2, False),
    "green":            (False, True,  False, True,  False, 2, True),
    "harmonic_bem":     (False, False, True,  True,  False, 2, True),
    "harmonic_fem":     (True,  False, True,  True,  True,  1, False),
    "harmonic_lightning": (False, False, False, True, False, 2, True),
    "hermite_mean_value": (True, True, True,  True,  False, 1, True),
    "igl_biharmonic":   (False, False, True,  True,  False, 1, False),
    "mean_value":       (True,  False, True,  True,  False, 1, True),
}
PROMISE_FLAGS = ("edge_interpolating", "hermite", "lagrange", "linear_precision", "nonnegative",
                 "max_derivative", "smooth")


def test_registry_lists_scheme(name):
    cls = coords.scheme_class(name)
    assert cls.name == name
    assert isinstance(cls.hermite, bool) and isinstance(cls.lagrange, bool)
    assert cls.max_derivative in (0, 1, 2)


def test_every_scheme_has_a_row_in_the_promise_table():
    missing = sorted(set(SCHEMES) - set(PROMISES))
    assert not missing, (f"scheme(s) {missing} have no row in tests/test_contract.py::PROMISES; "
                         f"add one listing {PROMISE_FLAGS}")
    gone = sorted(set(PROMISES) - set(SCHEMES))
    assert not gone, f"PROMISES lists unregistered scheme(s) {gone}; remove their rows"


def test_promise_flags_are_the_pinned_ones(name):
    if name not in PROMISES:
        pytest.fail(f"scheme {name!r} has no row in tests/test_contract.py::PROMISES; add one")
    cls = coords.scheme_class(name)
    declared = {flag: getattr(cls, flag) for flag in PROMISE_FLAGS}
    pinned = dict(zip(PROMISE_FLAGS, PROMISES[name]))
    changed = {f: (pinned[f], declared[f]) for f in PROMISE_FLAGS if pinned[f] != declared[f]}
    assert not changed, f"{name}: promise flag(s) changed (pinned, declared): {changed}"


def test_shapes_and_immutability(name, cage_name):
    scheme = built(name, cage_name)
    pts = interior_points(scheme.cage, 50)
    res = scheme(pts)
    m = scheme.cage.m
    assert res.alpha.shape == (len(pts), m)
    if scheme.hermite:
        assert res.beta.shape == (len(pts), m)
    else:
        assert res.beta is None
    assert np.isfinite(res.alpha).all()
    with pytest.raises(ValueError):
        res.alpha[0, 0] = 1.0  # read-only
    assert res.inside.all()


def test_partition_of_unity_and_identity(name, cage_name):
    """Paper Eqs. (5)-(6) (or (1)-(2)) at interior points."""
    scheme = built(name, cage_name)
    cage = scheme.cage
    pts = interior_points(cage, 300, seed=1)
    res = scheme(pts)
    # each scheme's declared tolerance, its promise (worst measured 7.7% of it)
    tol = scheme.tolerance
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= tol
    if scheme.linear_precision:
        recon = res.alpha @ cage.vertices
        if res.beta is not None:
            recon = recon + res.beta @ cage.normals
        assert np.abs(recon - pts).max() <= tol * cage.diameter


def _at_vertices(cage):
    """The vertices and the Lagrange values there, α_i(v_j) = δ_ij."""
    return cage.vertices, np.eye(cage.m)


def _on_edges(cage):
    """Points along every edge and the hat functions there (α linear along each edge)."""
    pts, edge, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    return pts, cage.hat_functions(edge, t)


@pytest.mark.parametrize("promise, where", [("lagrange", _at_vertices), ("edge_interpolating", _on_edges)],
                         ids=["lagrange_at_vertices", "edge_interpolation"])
def test_interpolates_where_promised(name, cage_name, promise, where):
    scheme = built(name, cage_name)
    if not getattr(scheme, promise):
        pytest.skip(f"{name} does not promise {promise}")
    pts, expected = where(scheme.cage)
    res = scheme(pts)
    # the declared tolerance (worst measured 0.1% of it at the vertices, 0.2% on the edges)
    assert np.abs(res.alpha - expected).max() <= scheme.tolerance
    if res.beta is not None:
        assert np.abs(res.beta).max() <= scheme.tolerance * scheme.cage.diameter


def test_nonnegative(name, cage_name):
    scheme = built(name, cage_name)
    if not scheme.nonnegative:
        pytest.skip(f"{name} does not promise non-negativity")
    res = scheme(interior_points(scheme.cage, 500, seed=2))
    # non-negative up to the declared tolerance
    assert res.alpha.min() >= -scheme.tolerance


def test_where_coordinates_without_the_promise_are_negative():
    """The contract skips non-negativity for schemes that do not promise it; this documents
    where they are negative.  Mean value coordinates are positive inside convex polygons
    (Floater 2003) but not on the non-convex L and pants.  Biharmonic coordinates (true
    clamped-plate Green's functions lack a maximum principle) are negative on the L and the
    pants, and three independent discretisations (BEM, Morley plate, FEM) find the same
    minimum at the same points, so it is the coordinates', not a discretisation's.  Measured
    at 1000 points: mean_value square +1.7e-5, L -9.9e-3, pants -0.235; biharmonic L -3.78e-2
    (bem, plate) / -3.79e-2 (fem), pants -0.129 for all three."""
    mins = {}
    for name, cage_name in [("mean_value", "square"), ("mean_value", "l_shape"), ("mean_value", "pants"),
                            *[(b, c) for b in ("biharmonic_bem", "biharmonic_plate", "biharmonic_fem")
                              for c in ("l_shape", "pants")]]:
        scheme = built(name, cage_name)
        mins[name, cage_name] = scheme(interior_points(scheme.cage, 1000, seed=2)).alpha.min()
    assert mins["mean_value", "square"] >= 0, mins
    assert mins["mean_value", "l_shape"] < -1e-3 and mins["mean_value", "pants"] < -0.1, mins
    for cage_name in ("l_shape", "pants"):
        found = [mins[b, cage_name] for b in ("biharmonic_bem", "biharmonic_plate", "biharmonic_fem")]
        assert max(found) < -0.01, (cage_name, found)
        # the FEM at its default mesh (area/2000) is the least accurate of the three: α error
        # 5.0e-4 on the square (test_fem.py::test_refinement_brings_fem_closer_to_bem); 4x that
        # the FEM's own error at its default mesh, 5e-4, times 4 (measured spread 2.4e-4)
        assert max(found) - min(found) <= 2e-3, (cage_name, found)


def test_derivative_shapes(name, cage_name):
    scheme = built(name, cage_name)
    pts = interior_points(scheme.cage, 20, seed=3)
    for order in range(1, scheme.max_derivative + 1):
        res = scheme(pts, derivatives=order)
        m = scheme.cage.m
        assert res.grad_alpha.shape == (len(pts), m, 2)
        if order == 2:
            assert res.hess_alpha.shape == (len(pts), m, 2, 2)
            # symmetric Hessians assembled from the same mixed partials (measured 0); np.allclose's defaults
            assert np.allclose(res.hess_alpha[..., 0, 1], res.hess_alpha[..., 1, 0])
        if scheme.hermite:
            assert res.grad_beta.shape == (len(pts), m, 2)
        # the derivatives of Σα = 1 vanish
        # Σ∇α = 0: the rounding of Σα = 1 over sizes ~1e-3·diameter (worst measured 3.2% of it)
        assert np.abs(res.grad_alpha.sum(axis=1)).max() <= 1e3 * scheme.tolerance / scheme.cage.diameter
    if scheme.max_derivative < 2:
        with pytest.raises(ValueError, match="derivatives up to order"):
            scheme(pts, derivatives=scheme.max_derivative + 1)


def test_gradient_matches_finite_differences(name, cage_name):
    scheme = built(name, cage_name)
    if scheme.max_derivative < 1 or not scheme.smooth:
        pytest.skip(f"{name} has no smooth derivatives")
    cage = scheme.cage
    h = 1e-6 * cage.diameter
    pts = interior_points(cage, 30, seed=4, margin=0.05 * cage.diameter)
    res = scheme(pts, derivatives=1)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = scheme(pts + step), scheme(pts - step)
        fd = (plus.alpha - minus.alpha) / (2 * h)
        scale = 1 + np.abs(res.grad_alpha[..., axis]).max()
        # central differences, h = 1e-6·diameter: O(h²) + O(ε/h) (worst measured 41% of the bound)
        assert np.abs(fd - res.grad_alpha[..., axis]).max() <= 1e-6 * scale
        if scheme.hermite:
            fd = (plus.beta - minus.beta) / (2 * h)
            scale = 1 + np.abs(res.grad_beta[..., axis]).max()
            assert np.abs(fd - res.grad_beta[..., axis]).max() <= 1e-6 * scale


# Schemes with smooth second derivatives (the flags are pinned in PROMISES, so none drops out
# silently); piecewise elements are checked inside one element in their own test files.
SMOOTH_HESSIANS = [n for n in SCHEMES
                   if coords.scheme_class(n).max_derivative == 2 and coords.scheme_class(n).smooth]


@pytest.mark.parametrize("hessian_scheme", SMOOTH_HESSIANS)
def test_hessian_matches_finite_differences_of_the_gradient(hessian_scheme, cage_name):
    """Hessian values (not only their shape), and Coordinates.hessian of interpolated data:
    central differences of the analytic gradient, for every smooth scheme that provides
    second derivatives."""
    scheme = built(hessian_scheme, cage_name)
    cage = scheme.cage
    h = 1e-5 * cage.diameter
    pts = interior_points(cage, 20, seed=6, margin=0.05 * cage.diameter)
    res = scheme(pts, derivatives=2)
    fields = [("grad_alpha", "hess_alpha")] + ([("grad_beta", "hess_beta")] if scheme.hermite else [])
    shifted = []  # (plus, minus) per axis, reused for the interpolated data below
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = scheme(pts + step, derivatives=1), scheme(pts - step, derivatives=1)
        shifted.append((plus, minus))
        for grad, hess in fields:
            fd = (getattr(plus, grad) - getattr(minus, grad)) / (2 * h)
            want = getattr(res, hess)[..., axis]
            # central differences: O(h²) truncation, O(ε/h) rounding of the gradient
            assert np.abs(fd - want).max() <= 1e-6 * (1 + np.abs(want).max()), (grad, axis)
    assert np.array_equal(res.hess_alpha[..., 0, 1], res.hess_alpha[..., 1, 0])
    # Coordinates.hessian of interpolated data against differences of Coordinates.gradient
    rng = np.random.default_rng(7)
    f = rng.normal(size=(cage.m, 2))
    d = rng.normal(size=(cage.m, 2)) if scheme.hermite else None
    hess = res.hessian(f, d)
    assert hess.shape == (len(pts), 2, 2, 2)
    assert np.array_equal(res.hessian(f[:, 0], None if d is None else d[:, 0]), hess[:, 0])
    for axis, (plus, minus) in enumerate(shifted):
        fd = (plus.gradient(f, d) - minus.gradient(f, d)) / (2 * h)
        # differences of the interpolated gradient, h = 1e-5·diameter (worst measured 4.4% of the bound)
        assert np.abs(fd - hess[..., axis]).max() <= 1e-6 * (1 + np.abs(hess).max())


def test_outside_points(name):
    scheme = built(name, "l_shape")
    pts = np.array([[0.5, 0.5], [1.5, 1.5], [5.0, 5.0]])  # the last two are outside the L
    with pytest.raises(ValueError, match="2 of 3 points lie outside"):
        scheme(pts)
    res = scheme(pts, outside="nan")
    assert res.inside.tolist() == [True, False, False]
    assert np.isnan(res.alpha[1:]).all() and np.isfinite(res.alpha[0]).all()


def test_interpolate_reproduces_affine_data(name, cage_name):
    scheme = built(name, cage_name)
    if not scheme.linear_precision:
        pytest.skip(f"{name} does not reproduce linear functions")
    cage = scheme.cage
    pts = interior_points(cage, 40, seed=5)
    res = scheme(pts)
    f = np.column_stack([cage.vertices @ [2.0, -1.0] + 3.0, cage.vertices @ [0.5, 4.0]])
    d = np.column_stack([cage.normals @ [2.0, -1.0], cage.normals @ [0.5, 4.0]]) if scheme.hermite else None
    got = res.interpolate(f, d)
    want = np.column_stack([pts @ [2.0, -1.0] + 3.0, pts @ [0.5, 4.0]])
    assert got.shape == (len(pts), 2)
    # affine data of size ~5 reproduced to the declared tolerance (worst measured 0.3% of this bound)
    assert np.abs(got - want).max() <= 10 * scheme.tolerance * cage.diameter * 5


def test_unknown_option_is_rejected(name):
    with pytest.raises(ValueError, match=f"unknown option.*'bogus'.*{name}"):
        coords.make(name, shapes.square(), bogus=1)


def test_params_are_the_values_used(name):
    """``params`` holds every option's resolved value (never a None placeholder), ``repr`` shows
    them, and giving them back builds the same scheme: the same params and, bit for bit, the
    same coordinates."""
    scheme = built(name, "square")
    assert None not in scheme.params.values(), scheme.params
    for key, value in scheme.params.items():
        assert f"{key}={value!r}" in repr(scheme)
    again = coords.make(name, shapes.square(), **scheme.params)
    assert again.params == scheme.params
    pts = interior_points(scheme.cage, 20, seed=3)
    assert np.array_equal(again(pts).alpha, scheme(pts).alpha)
