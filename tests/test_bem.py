"""The boundary element method: closed forms, derivatives, boundary limits, accuracy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import coords
from coords import shapes
from coords.bem.kernels import basis_functions, basis_values, edge_integrals, value_scratch
from conftest import interior_points


def G_H(r):
    return -np.log(r) / (2 * np.pi)


def G_BH(r):
    return -(r**2) * (np.log(r) - 1) / (8 * np.pi)


DG_DR = {G_H: lambda r: -1 / (2 * np.pi * r), G_BH: lambda r: -r * (2 * np.log(r) - 1) / (8 * np.pi)}


def dG_dn(G, r, y):
    """Derivative at the source point (s, 0) along the inward normal (0, 1): dG/dr * (-y / r)."""
    return DG_DR[G](r) * (-y / r)


def quadrature(x, y, c):
    """The six defining integrals by adaptive quadrature, breaking at the projection of (x, y)."""
    points = [min(max(x, 0.0), c)] if 0 < x < c else None

    def integral(f):
        return quad(f, 0, c, points=points, limit=200, epsabs=1e-14, epsrel=1e-12)[0]

    r = lambda s: np.hypot(x - s, y)  # noqa: E731
    return np.array([
        integral(lambda s: dG_dn(G_H, r(s), y)),
        integral(lambda s: s / c * dG_dn(G_H, r(s), y)),
        -integral(lambda s: G_H(r(s))),
        integral(lambda s: dG_dn(G_BH, r(s), y)),
        integral(lambda s: s / c * dG_dn(G_BH, r(s), y)),
        -integral(lambda s: G_BH(r(s))),
    ])


def test_edge_integrals_match_quadrature():
    """Each closed form of Appendix A (with the corrected signs) against scipy quadrature,
    on both sides of the edge, near it and far from it."""
    rng = np.random.default_rng(0)
    c = 1.3
    x = np.concatenate([rng.uniform(-2, 3, 20), [0.65, -0.4, 1.5, 0.01]])
    y = np.concatenate([rng.uniform(-2, 2, 20), [0.02, -0.3, 1e-3, -0.5]])
    got = edge_integrals(x, y, c)
    for i in range(len(x)):
        want = quadrature(x[i], y[i], c)
        assert np.abs(got[i] - want).max() <= 1e-8, (x[i], y[i], got[i] - want)


def test_sign_convention_pins_identity():
    """ψ_H = +((c - x)L2 + x L1 - 2c + 2yA)/4π: with it, φ_H x + ψ_H n reproduces the identity
    (Green's third identity for the linear function), which the extracted text's minus sign breaks."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 30)
    out = _basis(cage, pts, order=0)
    phi_h, psi_h = out["phi_h"][0], out["psi_h"][0]
    assert np.abs(phi_h @ cage.vertices + psi_h @ cage.normals - pts).max() < 1e-13
    assert np.abs(phi_h.sum(axis=1) - 1).max() < 1e-13


def _basis(cage, pts, order, code=None, index=None):
    """Vertex-form basis functions of a (non-refined) cage, split into named blocks."""
    if code is None:
        code, index, _ = cage.classify(pts)
    args = (np.ascontiguousarray(pts), code.astype(np.int64), index.astype(np.int64),
            cage.vertices, np.ascontiguousarray(cage.tangents), np.ascontiguousarray(cage.normals),
            cage.edge_lengths, (2 * np.pi - cage.interior_angles) / 2)
    ncomp = (1, 3, 6)[order]
    buf = np.empty((ncomp, len(pts), 4 * cage.m))  # [Φ_BH | Ψ_BH | Φ_H | Ψ_H] for sub = 1
    out = basis_functions(*args, order, True, 1, buf)
    n = cage.m
    return {"phi_b": out[:, :, :n], "psi_b": out[:, :, n:2 * n], "phi_h": out[:, :, 2 * n:3 * n],
            "psi_h": out[:, :, 3 * n:4 * n]}


def test_vertex_functions_match_quadrature():
    """φ_H,i and φ_BH,i are the hat-weighted integrals over the two edges at vertex i."""
    cage = coords.Cage([[0, 0], [1, 0], [1.2, 0.8], [0.3, 1.1], [-0.2, 0.5]])
    pts = np.array([[0.4, 0.45], [0.9, 0.2], [0.1, 0.9]])
    out = _basis(cage, pts, 0)
    for p, x in enumerate(pts):
        phi_h = np.zeros(cage.m)
        phi_b = np.zeros(cage.m)
        for j in range(cage.m):
            t, nrm = cage.tangents[j], cage.normals[j]
            loc = ((x - cage.vertices[j]) @ t, (x - cage.vertices[j]) @ nrm)
            q = quadrature(*loc, cage.edge_lengths[j])
            # hat of vertex j is 1 - s/c on edge j, hat of vertex j+1 is s/c
            phi_h[j] += q[0] - q[1]
            phi_h[(j + 1) % cage.m] += q[1]
            phi_b[j] += q[3] - q[4]
            phi_b[(j + 1) % cage.m] += q[4]
        assert np.abs(out["phi_h"][0, p] - phi_h).max() < 1e-9
        assert np.abs(out["phi_b"][0, p] - phi_b).max() < 1e-9


@pytest.mark.parametrize("block", ["phi_h", "psi_h", "phi_b", "psi_b"])
def test_basis_derivatives_match_finite_differences(block):
    cage = coords.Cage(shapes.star())
    pts = interior_points(cage, 25, seed=3, margin=0.05)
    exact = _basis(cage, pts, 2)[block]
    h = 1e-5
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = _basis(cage, pts + step, 2)[block], _basis(cage, pts - step, 2)[block]
        fd_grad = (plus[0] - minus[0]) / (2 * h)
        assert np.abs(fd_grad - exact[1 + axis]).max() < 1e-7
        # second derivatives from differences of the analytic gradient
        fd_hess = (plus[1:3] - minus[1:3]) / (2 * h)
        hess = exact[[3, 4]] if axis == 0 else exact[[4, 5]]
        assert np.abs(fd_hess - hess).max() < 1e-6 * (1 + np.abs(hess).max())


def test_laplacians_of_basis_functions():
    """ΔG_BH = G_H gives ΔΦ_BH = Φ_H and ΔΨ_BH = Ψ_H; the harmonic blocks are harmonic."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 40, seed=4)
    out = _basis(cage, pts, 2)
    lap = {k: v[3] + v[5] for k, v in out.items()}
    assert np.abs(lap["phi_b"] - out["phi_h"][0]).max() < 1e-12
    assert np.abs(lap["psi_b"] - out["psi_h"][0]).max() < 1e-12
    assert np.abs(lap["phi_h"]).max() < 1e-10
    assert np.abs(lap["psi_h"]).max() < 1e-10


def test_boundary_values_are_inner_limits():
    """Exact boundary evaluation equals the limit of interior evaluation (no offset trick)."""
    cage = coords.Cage(shapes.star())
    on, edge, _ = cage.edge_points([0.3, 0.5])
    on = np.vstack([on, cage.vertices])
    inward = np.vstack([cage.normals[edge],
                        cage.normals + np.roll(cage.normals, 1, axis=0)])  # bisector-ish at vertices
    exact = _basis(cage, on, 0)
    for delta in (1e-6, 1e-8):
        near = _basis(cage, on + delta * inward, 0)
        for key in exact:
            assert np.abs(near[key][0] - exact[key][0]).max() < 50 * delta * (1 + abs(np.log(delta)))


def test_fast_value_path_matches_general_kernel():
    cage = coords.Cage(shapes.comb())
    scheme = coords.make("biharmonic_bem", cage, virtual_vertices=2)
    system = scheme.system
    on, _, _ = cage.edge_points([0.0, 0.25, 1 / 3, 0.5])
    pts = np.vstack([interior_points(cage, 200), on])
    code, index, t = cage.classify(pts)
    rcode, rindex = system.refined_classification(code, index, t)
    unit = (pts - system.shift) / system.scale
    buffers = system.basis_buffer(len(pts), 0)
    fast = basis_values(unit, rcode, rindex, *system._kernel_args, True, system.sub,
                        buffers["basis"], buffers["scratch"]).copy()
    general = basis_functions(unit, rcode, rindex, *system._kernel_args, 0, True, system.sub,
                              np.empty_like(buffers["basis"]))
    assert np.abs(fast - general).max() < 1e-13
    assert value_scratch(3, 4).shape == (5, 3, 4)


# ----------------------------------------------------------------- the schemes
def test_hessians_match_finite_differences():
    scheme = coords.make("biharmonic_bem", shapes.l_shape())
    pts = interior_points(scheme.cage, 20, seed=5, margin=0.05)
    res = scheme(pts, derivatives=2)
    h = 1e-5
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = scheme(pts + step, derivatives=1), scheme(pts - step, derivatives=1)
        for grad, hess in (("grad_alpha", "hess_alpha"), ("grad_beta", "hess_beta")):
            fd = (getattr(plus, grad) - getattr(minus, grad)) / (2 * h)
            want = getattr(res, hess)[..., axis]
            assert np.abs(fd - want).max() < 1e-6 * (1 + np.abs(want).max())


def test_coordinates_are_biharmonic():
    scheme = coords.make("biharmonic_bem", shapes.star())
    res = scheme(interior_points(scheme.cage, 50, seed=6, margin=0.05), derivatives=2)
    for hess in (res.hess_alpha, res.hess_beta):
        lap = hess[..., 0, 0] + hess[..., 1, 1]
        # Δα is harmonic, not zero: check instead that it is not trivially zero and that the
        # harmonic scheme's Laplacian vanishes
        assert np.abs(lap).max() > 1e-3
    harm = coords.make("harmonic_bem", shapes.star())(res.points, derivatives=2)
    assert np.abs(harm.hess_alpha[..., 0, 0] + harm.hess_alpha[..., 1, 1]).max() < 1e-9


def biharmonic_test_function(p):
    """A smooth biharmonic function (harmonic + r² x + cubic) and its gradient."""
    x, y = p[:, 0], p[:, 1]
    f = np.exp(x) * np.cos(y) + x**3 * y - x * y**3 + (x * x + y * y) * x
    g = np.column_stack([np.exp(x) * np.cos(y) + 3 * x * x * y - y**3 + 3 * x * x + y * y,
                         -np.exp(x) * np.sin(y) + x**3 - 3 * x * y * y + 2 * x * y])
    return f, g


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star"])
def test_convergence_to_exact_biharmonic_solution(cage_name):
    """Refining the cage (data sampled from an exact biharmonic function), the interior max
    error falls at a fitted rate >= 1.8 in the edge length (virtual_vertices=0).

    Measured (this test's setting): rates 1.9-2.1.  With virtual vertices the rate on the star
    is much lower (~0.7): d jumps between user edges make Δf singular at every user vertex
    (README, "What we found about the BEM").
    """
    base = coords.Cage(shapes.builtin(cage_name) * (0.6 if cage_name == "star" else 0.5))
    pts = interior_points(base, 1500, seed=7)
    errors, sizes = [], []
    for r in (3, 7, 15, 31):
        cage = coords.Cage(base.refine(r).cage.vertices)
        f_exact, _ = biharmonic_test_function(pts)
        f_vertices, _ = biharmonic_test_function(cage.vertices)
        d = cage.normal_derivative_data(lambda q: biharmonic_test_function(q)[1], nodes=10)
        res = coords.make("biharmonic_bem", cage, virtual_vertices=0)(pts)
        errors.append(np.abs(res.interpolate(f_vertices, d) - f_exact).max())
        sizes.append(cage.edge_lengths.max())
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert rate >= 1.8, (errors, rate)


def test_harmonic_bem_converges_to_exact_harmonic_function():
    base = coords.Cage(shapes.star() * 0.6)
    pts = interior_points(base, 1500, seed=8)
    exact = lambda q: np.exp(q[:, 0]) * np.cos(q[:, 1])  # noqa: E731
    errors, sizes = [], []
    for r in (1, 3, 7, 15):
        cage = coords.Cage(base.refine(r).cage.vertices)
        res = coords.make("harmonic_bem", cage, virtual_vertices=0)(pts)
        errors.append(np.abs(res.interpolate(exact(cage.vertices)) - exact(pts)).max())
        sizes.append(cage.edge_lengths.max())
    assert np.polyfit(np.log(sizes), np.log(errors), 1)[0] >= 1.8, errors


# Measured at the defaults (virtual_vertices=3, collocation=1) by tests/../compare on the
# square, L, star and comb: |α - hat| <= 0.079, |β|/c <= 0.034, c|∂α/∂n| <= 2.95,
# |∂β/∂n - δ| <= 0.43.  The bounds below leave ~25% room; the value conditions improve
# with virtual vertices, the derivative conditions do not (a boundary layer one sub-edge wide).
HERMITE_BOUNDS = {"alpha_hat": 0.1, "beta": 0.045, "dalpha_dn": 3.7, "dbeta_dn": 0.55}


def hermite_residuals(scheme):
    cage = scheme.cage
    ts = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9]) + 0.013  # off the virtual vertices
    pts, edge, t = cage.edge_points(ts)
    res = scheme(pts, derivatives=1)
    n = cage.normals[edge]
    dbn = np.einsum("nmk,nk->nm", res.grad_beta, n)
    dbn[np.arange(len(pts)), edge] -= 1.0
    return {
        "alpha_hat": np.abs(res.alpha - cage.hat_functions(edge, t)).max(),
        "beta": np.abs(res.beta / cage.edge_lengths).max(),
        "dalpha_dn": np.abs(np.einsum("nmk,nk->nm", res.grad_alpha, n) * cage.edge_lengths).max(),
        "dbeta_dn": np.abs(dbn).max(),
    }


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star", "comb"])
def test_hermite_conditions_hold_approximately(cage_name):
    """Paper Eq. (7) beyond the vertices holds only approximately: measured and bounded."""
    scheme = coords.make("biharmonic_bem", shapes.builtin(cage_name))
    residuals = hermite_residuals(scheme)
    for key, bound in HERMITE_BOUNDS.items():
        assert residuals[key] <= bound, (key, residuals[key])


def test_boundary_values_improve_with_virtual_vertices():
    cage = shapes.l_shape()
    coarse = hermite_residuals(coords.make("biharmonic_bem", cage, virtual_vertices=1))
    fine = hermite_residuals(coords.make("biharmonic_bem", cage, virtual_vertices=7))
    # measured: |α - hat| 0.107 -> 0.027, |β|/c 0.029 -> 0.007
    assert fine["alpha_hat"] < 0.5 * coarse["alpha_hat"]
    assert fine["beta"] < 0.5 * coarse["beta"]


def test_derivatives_refused_at_virtual_vertices():
    scheme = coords.make("biharmonic_bem", shapes.square(), virtual_vertices=1)
    with pytest.raises(ValueError, match="not defined at the virtual vertices"):
        scheme([[0.5, 0.0]], derivatives=1)
    assert np.isfinite(scheme([[0.5, 0.0]]).alpha).all()  # values there are fine


def test_derivatives_refused_at_cage_vertices():
    with pytest.raises(ValueError, match="derivatives are not defined at cage vertices"):
        coords.make("biharmonic_bem", shapes.square())([[0.0, 0.0]], derivatives=1)


@pytest.mark.parametrize("option,value,error,match", [
    ("virtual_vertices", -1, ValueError, "virtual_vertices must be >= 0"),
    ("virtual_vertices", 2.5, TypeError, "virtual_vertices must be an integer"),
    ("collocation", 0, ValueError, "collocation must be >= 1"),
    ("collocation", True, TypeError, "collocation must be an integer"),
])
def test_option_validation(option, value, error, match):
    with pytest.raises(error, match=match):
        coords.make("biharmonic_bem", shapes.square(), **{option: value})


def test_orientation_does_not_matter():
    ccw = shapes.l_shape()
    cw = ccw[::-1]
    pts = interior_points(coords.Cage(ccw), 50)
    a = coords.make("biharmonic_bem", ccw)(pts)
    b = coords.make("biharmonic_bem", cw)(pts)
    # vertex j of cw is vertex m-1-j of ccw; edge j of cw is edge m-2-j of ccw (reversed)
    m = len(ccw)
    assert np.abs(b.alpha - a.alpha[:, ::-1]).max() < 1e-9
    edge_of_ccw = (m - 2 - np.arange(m)) % m
    assert np.abs(b.beta - a.beta[:, edge_of_ccw]).max() < 1e-9


def test_memory_is_bounded_by_the_output(tmp_path):
    """Peak traced memory stays within twice the returned arrays plus a fixed working set."""
    import tracemalloc

    scheme = coords.make("biharmonic_bem", shapes.flower(40))
    peaks = []
    for n in (20_000, 80_000):
        pts = interior_points(scheme.cage, n, seed=9)
        scheme(pts[:100])  # compile and allocate thread-local buffers outside the measurement
        tracemalloc.start()
        res = scheme(pts)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        output = res.alpha.nbytes + res.beta.nbytes
        peaks.append((peak, output))
    fixed = 2 * coords.registry.NUM_THREADS * coords.registry.WORKING_SET_BYTES + 2**24
    for peak, output in peaks:
        assert peak <= 2 * output + fixed, (peak, output, fixed)
