"""The boundary element method: closed forms, derivatives, boundary limits, accuracy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import coords
from coords import shapes
from coords.bem.kernels import basis_functions, basis_values, edge_integrals, value_scratch
from coords.bem import consistent, subdivision
from coords.bem.scheme import default_subedge_length
from coords.compare.accuracy import edge_residuals as hermite_residuals
from conftest import built_scheme, interior_points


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
        # closed forms vs quad (epsrel 1e-12), both at rounding here: 150x the measured 6.7e-16
        assert np.abs(got[i] - want).max() <= 1e-13, (x[i], y[i], got[i] - want)


def test_sign_convention_pins_identity():
    """ψ_H = +((c - x)L2 + x L1 - 2c + 2yA)/4π: with it, φ_H x + ψ_H n reproduces the identity
    (Green's third identity for the linear function), which the extracted text's minus sign breaks."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 30)
    out = _basis(cage, pts, order=0)
    phi_h, psi_h = out["phi_h"][0], out["psi_h"][0]
    # Green's third identity from closed forms: rounding (measured 4.4e-16)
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
    # [Φ_BH | Ψ_BH | Φ_H | Ψ_H | bubbles | slopes] for sub = 1
    buf = np.empty((ncomp, len(pts), 6 * cage.m))
    out = basis_functions(*args, order, True, 1, buf, True)
    n = cage.m
    names = ("phi_b", "psi_b", "phi_h", "psi_h", "bubble_h", "slope_h")
    return {key: out[:, :, i * n:(i + 1) * n] for i, key in enumerate(names)}


def test_bubble_and_slope_layers_match_quadrature():
    """The two higher-order layers of the consistent BEM: the double layer of the bubble
    4t(1 - t) and the single layer of t - 1/2 on every edge, against scipy quadrature."""
    cage = coords.Cage([[0, 0], [1.3, 0], [0.4, 1.1]])
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.uniform(-1, 2, 12), rng.uniform(-1, 2, 12)])
    pts = pts[cage.boundary_distance(pts) > 1e-3]
    code = np.zeros(len(pts), np.int64)
    out = _basis(cage, pts, 0, code=code, index=-np.ones(len(pts), np.int64))
    for p, x in enumerate(pts):
        for j in range(cage.m):
            a, e, c, n = cage.vertices[j], cage.tangents[j], cage.edge_lengths[j], cage.normals[j]
            local = (x - a) @ e
            brk = [local] if 0 < local < c else None

            def integral(f):
                return quad(f, 0, c, points=brk, limit=200, epsabs=1e-14, epsrel=1e-12)[0]

            def distance(s):
                return x - (a + s * e)

            bubble = integral(lambda s: 4 * (s / c) * (1 - s / c) * (n @ distance(s))
                              / (2 * np.pi * (distance(s) @ distance(s))))
            slope = integral(lambda s: (s / c - 0.5) * np.log(np.linalg.norm(distance(s))) / (2 * np.pi))
            # closed forms vs quad (epsrel 1e-12), both at rounding: 450x the measured 2.2e-16
            assert abs(out["bubble_h"][0, p, j] - bubble) < 1e-13
            assert abs(out["slope_h"][0, p, j] - slope) < 1e-13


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
        # hat-weighted closed forms vs quad (epsrel 1e-12), both at rounding (measured 8.3e-17)
        assert np.abs(out["phi_h"][0, p] - phi_h).max() < 1e-13
        assert np.abs(out["phi_b"][0, p] - phi_b).max() < 1e-13


@pytest.mark.parametrize("block", ["phi_h", "psi_h", "phi_b", "psi_b", "bubble_h", "slope_h"])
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
        # central differences, h = 1e-5: truncation ~h² plus rounding ~1e-16/h (measured 1.5e-9)
        assert np.abs(fd_grad - exact[1 + axis]).max() < 1e-7
        # second derivatives from differences of the analytic gradient
        fd_hess = (plus[1:3] - minus[1:3]) / (2 * h)
        hess = exact[[3, 4]] if axis == 0 else exact[[4, 5]]
        # same differences of the analytic gradient (measured 1.8e-8 relative)
        assert np.abs(fd_hess - hess).max() < 1e-6 * (1 + np.abs(hess).max())


def test_laplacians_of_basis_functions():
    """ΔG_BH = G_H gives ΔΦ_BH = Φ_H and ΔΨ_BH = Ψ_H; the harmonic blocks are harmonic."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 40, seed=4)
    out = _basis(cage, pts, 2)
    lap = {k: v[3] + v[5] for k, v in out.items()}
    # ΔG_BH = G_H holds in the closed forms: rounding, 1000x the measured 1.1e-16
    assert np.abs(lap["phi_b"] - out["phi_h"][0]).max() < 1e-13
    assert np.abs(lap["psi_b"] - out["psi_h"][0]).max() < 1e-13
    for key in ("phi_h", "psi_h", "bubble_h", "slope_h"):
        # harmonic blocks: Laplacian of closed forms, rounding (measured 0)
        assert np.abs(lap[key]).max() < 1e-13, key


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
            # O(δ log δ) continuity with a constant 50 (measured 2.5% of the bound)
            assert np.abs(near[key][0] - exact[key][0]).max() < 50 * delta * (1 + abs(np.log(delta)))


def test_fast_value_path_matches_general_kernel():
    """The three-pass value kernel equals the general one, also on edges right next to their
    ends (where the neighbours' coordinates come from the position along the edge)."""
    cage = coords.Cage(shapes.comb())
    system = coords.make("biharmonic_bem", cage).system
    refined = system.refined
    near = [refined.vertices[j] + t * refined.edges[j] for j in range(0, refined.m, 5)
            for t in (1e-13, 1e-9, 0.37, 1 - 1e-12)]
    pts_unit = np.vstack([(interior_points(cage, 200) - system.shift) / system.scale, near])
    code = np.concatenate([np.zeros(200, np.int64), np.ones(len(near), np.int64)])[-len(pts_unit):]
    code[:len(pts_unit) - len(near)] = 0
    index = np.concatenate([-np.ones(len(pts_unit) - len(near), np.int64),
                            np.repeat(np.arange(0, refined.m, 5), 4)])
    buffers = system.basis_buffer(len(pts_unit), 0)
    fast = basis_values(pts_unit, code, index, *system._kernel_args, True, 1, buffers["basis"],
                        buffers["scratch"], True).copy()
    general = basis_functions(pts_unit, code, index, *system._kernel_args, 0, True, 1,
                              np.empty_like(buffers["basis"]), True)
    # the same formulas in another order: rounding, with cancellation next to edge ends (measured 4.8e-13)
    assert np.abs(fast - general).max() < 1e-12
    # the scratch is overwritten before it is read: garbage in it changes nothing
    garbage = np.full_like(value_scratch(len(pts_unit), refined.m), np.nan)
    again = basis_values(pts_unit, code, index, *system._kernel_args, True, 1,
                         np.full_like(buffers["basis"], np.nan), garbage, True)
    assert np.array_equal(again, fast)


def boundary_and_near_points(cage, distances):
    """Points 1e-14..1e-5 (relative) off three points of every edge, next to every vertex
    along its outgoing edge, and along every vertex's inner bisector."""
    pts = []
    for d in distances:
        s = d * cage.diameter
        for e in range(cage.m):
            for t in (0.3137, 0.5, 0.77):
                pts.append(cage.vertices[e] + t * cage.edges[e] + s * cage.normals[e])
            pts.append(cage.vertices[e] + s * cage.tangents[e])
            bisector = cage.normals[e] + cage.normals[e - 1]
            pts.append(cage.vertices[e] + s * bisector / np.linalg.norm(bisector))
    pts = np.array(pts)
    return pts[cage.contains(pts)]


@pytest.mark.parametrize("name,options", [("biharmonic_bem", {}),
                                          ("biharmonic_bem", {"formulation": "paper"}),
                                          ("harmonic_bem", {})])
@pytest.mark.parametrize("cage_name", ["l_shape", "comb", "flower"])
def test_exact_promises_hold_at_any_distance_from_the_boundary(name, options, cage_name):
    """Partition of unity and identity reproduction <= 1e-10 at 1e-14..1e-5 (relative) from
    edges and vertices, in the rows as solved (``project_rows = False``: the projection of
    :mod:`coords.affine` would restore them whatever the solve did).  Measured before the fix:
    2e-5 at 1e-13 off an edge, 7e-5 at 1e-13 from a vertex along an edge (the angle of the edge
    ending there lost digits).  The projected rows meet them to rounding (1e-14: measured
    <= 1.8e-15 on the L, rectangle and comb) and differ from the raw ones by no more than the
    raw violation (a least-norm correction: it cannot move a value further)."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    scheme = coords.make(name, cage, **options)
    pts = boundary_and_near_points(cage, [1e-14, 1e-13, 1e-11, 1e-9, 1e-7, 1e-5])

    def violations(res):
        recon = res.alpha @ cage.vertices + (0 if res.beta is None else res.beta @ cage.normals)
        return np.abs(res.alpha.sum(axis=1) - 1).max(), np.abs(recon - pts).max() / cage.diameter

    projected = scheme(pts)
    scheme.project_rows = False
    raw = scheme(pts)
    raw_pu, raw_identity = violations(raw)
    assert raw_pu <= 1e-10 and raw_identity <= 1e-10, (raw_pu, raw_identity)
    assert max(violations(projected)) <= 1e-14, violations(projected)
    moved = np.abs(projected.alpha - raw.alpha).max()
    # the correction is the violation spread over the m or 2m columns (times the inverse of
    # the constraints' Gram matrix, O(1) in diameter units): 10x leaves room for that factor
    assert moved <= 10 * max(raw_pu, raw_identity) + 1e-15, (moved, raw_pu, raw_identity)


# ----------------------------------------------------------------- the schemes
FORMULATIONS = [{}, {"formulation": "paper"}]


@pytest.mark.parametrize("options", FORMULATIONS, ids=["consistent", "paper"])
def test_hessians_match_finite_differences(options):
    scheme = coords.make("biharmonic_bem", shapes.l_shape(), **options)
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
            # central differences, h = 1e-5: truncation ~h² plus rounding ~1e-16/h (measured 3.4e-8 relative)
            assert np.abs(fd - want).max() < 1e-6 * (1 + np.abs(want).max())


@pytest.mark.parametrize("options", FORMULATIONS, ids=["consistent", "paper"])
def test_laplacian_of_the_coordinates_is_harmonic(options):
    """Δ²α = 0 and Δ²β = 0: the Laplacian satisfies the mean-value property on small circles
    (it is not zero: Δα is a genuinely harmonic, non-constant function), and harmonic_bem's
    own Laplacian vanishes."""
    scheme = coords.make("biharmonic_bem", shapes.star(), **options)
    centres = interior_points(scheme.cage, 12, seed=6, margin=0.1)
    rho, k = 0.02, 48
    ring = np.vstack([c + rho * np.column_stack([np.cos(a), np.sin(a)])
                      for c in centres for a in [2 * np.pi * np.arange(k) / k]])
    for field in ("hess_alpha", "hess_beta"):
        lap = lambda pts: np.einsum("nmaa->nm", getattr(scheme(pts, derivatives=2), field))  # noqa: E731
        at_centre, on_ring = lap(centres), lap(ring).reshape(len(centres), k, -1).mean(axis=1)
        assert np.abs(at_centre).max() > 1e-2
        # a 48-point ring mean of a harmonic function is spectrally accurate: rounding, 170x the
        # measured 5.9e-15 relative (1.1e-13 against Laplacians up to 19.5)
        assert np.abs(on_ring - at_centre).max() < 1e-12 * np.abs(at_centre).max()
    harm = coords.make("harmonic_bem", shapes.star())(centres, derivatives=2)
    # harmonic_bem's own Laplacian from closed forms: rounding, 370x the measured 2.7e-15
    assert np.abs(np.einsum("nmaa->nm", harm.hess_alpha)).max() < 1e-12


@pytest.mark.parametrize("name,options", [("biharmonic_bem", {}),
                                          ("biharmonic_bem", {"formulation": "paper"}),
                                          ("harmonic_bem", {})], ids=["consistent", "paper", "harmonic"])
@pytest.mark.parametrize("cage_name", ["l_shape", "star"])
def test_derivatives_on_edges_are_inner_limits(name, options, cage_name):
    """Values, gradients and Hessians evaluated exactly on an edge (away from vertices and
    virtual vertices) are the limits of those at δ inside: the differences fall at rate 1 in δ
    (1e-4..1e-6 of the diameter), not to a constant.  Measured by this loop: rates 1.0 for the
    gradients and Hessians of all three (differences 4.9e-5..5.4e-3 at 1e-6), values 1.0-2.0."""
    scheme = coords.make(name, shapes.builtin.vertices(cage_name), **options)
    cage = scheme.cage
    # edge parameters that are no virtual vertex of either formulation
    on, edge, _ = cage.edge_points([0.1234, 0.3721, 0.6173, 0.8642])
    exact = scheme(on, derivatives=2)
    distances = np.array([1e-4, 1e-5, 1e-6])
    fields = ["alpha", "grad_alpha", "hess_alpha"]
    if scheme.hermite:
        fields += ["beta", "grad_beta", "hess_beta"]
    diffs = {f: [] for f in fields}
    for d in distances:
        near = scheme(on + d * cage.diameter * cage.normals[edge], derivatives=2)
        for f in fields:
            diffs[f].append(np.abs(getattr(near, f) - getattr(exact, f)).max())
    for f in fields:
        rate = np.polyfit(np.log(distances), np.log(diffs[f]), 1)[0]
        assert rate >= 0.9, (f, diffs[f], rate)


def biharmonic_test_function(p):
    """A smooth biharmonic function (harmonic + r² x + cubic) and its gradient."""
    x, y = p[:, 0], p[:, 1]
    f = np.exp(x) * np.cos(y) + x**3 * y - x * y**3 + (x * x + y * y) * x
    g = np.column_stack([np.exp(x) * np.cos(y) + 3 * x * x * y - y**3 + 3 * x * x + y * y,
                         -np.exp(x) * np.sin(y) + x**3 - 3 * x * y * y + 2 * x * y])
    return f, g


@pytest.mark.parametrize("options", [{"min_subedges_per_edge": 1},
                                     {"formulation": "paper", "virtual_vertices_per_edge": 0}],
                         ids=["consistent", "paper"])
@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star"])
def test_convergence_to_exact_biharmonic_solution(cage_name, options):
    """Refining the cage (data sampled from an exact biharmonic function: the pl/pc data then
    converge to it at O(h²)), the interior max error falls at a fitted rate >= 1.8 in the edge
    length.  Measured: consistent 2.0-2.3, paper 1.9-2.1."""
    base = coords.Cage(shapes.builtin.vertices(cage_name) * (0.6 if cage_name == "star" else 0.5))
    pts = interior_points(base, 1500, seed=7)
    errors, sizes = [], []
    for r in (3, 7, 15, 31):
        cage = coords.Cage(base.refine(r).cage.vertices)
        f_exact, _ = biharmonic_test_function(pts)
        f_vertices, _ = biharmonic_test_function(cage.vertices)
        d = cage.normal_derivative_data(lambda q: biharmonic_test_function(q)[1], nodes=10)
        res = coords.make("biharmonic_bem", cage, **options)(pts)
        errors.append(np.abs(res.interpolate(f_vertices, d) - f_exact).max())
        sizes.append(cage.edge_lengths.max())
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert rate >= 1.8, (errors, rate)


@pytest.mark.parametrize("options", [{"min_subedges_per_edge": 1},
                                     {"formulation": "paper", "virtual_vertices_per_edge": 0}],
                         ids=["consistent", "paper"])
def test_harmonic_bem_converges_to_exact_harmonic_function(options):
    base = coords.Cage(shapes.star() * 0.6)
    pts = interior_points(base, 1500, seed=8)
    exact = lambda q: np.exp(q[:, 0]) * np.cos(q[:, 1])  # noqa: E731
    errors, sizes = [], []
    for r in (1, 3, 7, 15):
        cage = coords.Cage(base.refine(r).cage.vertices)
        res = coords.make("harmonic_bem", cage, **options)(pts)
        errors.append(np.abs(res.interpolate(exact(cage.vertices)) - exact(pts)).max())
        sizes.append(cage.edge_lengths.max())
    assert np.polyfit(np.log(sizes), np.log(errors), 1)[0] >= 1.8, errors


# Targets at the default refinement (requirements, not measurements; docs/bem_accuracy.md, "Targets
# of the work"): the normal-derivative residuals 0.02, the values those of α and β/diameter at 2% of
# the diameter inside (5e-3, 2e-3).  Measured at the defaults (python -m experiments.bem_accuracy
# --cages square l_shape star comb pants): |e|·|∂α/∂n| 3.4e-4, 3.3e-4, 8.8e-4, 5.7e-3, 2.4e-3,
# |∂β/∂n - δ| <= 8.7e-4, |α - hat| <= 1.9e-4, |β|/|e| <= 1.5e-4.
HERMITE_TARGETS = {"alpha_hat": 5e-3, "beta": 2e-3, "dalpha_dn": 0.02, "dbeta_dn": 0.02}
#: (multiple of the default max_subedge_length, gap_factor): twice the default sub-edge length
#: and gap factor, then the defaults.
HERMITE_LEVELS = ((2.0, 0.2), (1.0, 0.1))


def subedge(cage, factor: float) -> float:
    """``factor`` times the default ``max_subedge_length`` of ``cage`` (0.06 of its radius)."""
    return factor * default_subedge_length(coords.as_cage(cage))


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star", "comb", "pants"])
def test_hermite_conditions_converge_on_the_edges(cage_name):
    """Paper Eq. (7) beyond the vertices, at t = 0.3-0.7 of every edge: the residuals of the
    values and of the normal derivatives are discretisation errors, so halving the sub-edge
    length (and the gap factor) must shrink every one of them at a rate >= 0.8, and at the
    defaults they meet the issue's targets.  Measured by this loop (printed on failure), rates
    of alpha_hat/beta/dalpha_dn/dbeta_dn: square 3.1/3.2/1.7/1.7, L 1.3/2.3/1.5/1.1, star
    1.1/2.3/1.2/1.2, comb 1.4/1.3/2.1/2.1, pants 0.93/3.3/2.1/4.7."""
    cage = shapes.builtin.vertices(cage_name)
    levels = [hermite_residuals(coords.make("biharmonic_bem", cage, max_subedge_length=subedge(cage, h),
                                            gap_factor=g)) for h, g in HERMITE_LEVELS]
    rates = {key: np.log2(levels[0][key] / levels[1][key]) for key in levels[0]}
    assert min(rates.values()) >= 0.8, (rates, levels)
    for key, target in HERMITE_TARGETS.items():
        assert levels[1][key] <= target, (key, levels[1])


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star", "comb", "pants"])
def test_harmonic_bem_edge_error_and_negativity_converge(cage_name):
    """harmonic_bem meets the hat functions on the edges and α >= 0 (true harmonic coordinates
    are non-negative) only up to its discretisation error, so both defects must fall under
    refinement: from twice to half the default sub-edge length (gap factor 0.2 to 0.05) max |α - hat| on
    the edges falls at a rate >= 1 and the negative part of α at interior points too.
    Measured by this loop: edge error 1.9e-4/1.3e-3/2.7e-4/5.5e-4/4.6e-3 -> 2.6e-5/6.6e-5/
    1.7e-5/4.8e-5/1.7e-4 (square, L, star, comb, pants; rates 1.4-2.4); min α -7.9e-4 (L),
    -1.7e-4 (star), -5.8e-4 (comb), -1.8e-4 (pants) -> -4.4e-5, -8.4e-6, -5.0e-5, -8.7e-6
    (rates 1.8-2.2); the square is non-negative at both levels."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    pts, edge, t = cage.edge_points([0.1, 0.3, 0.5, 0.7, 0.9])
    inner = interior_points(cage, 2000, seed=1)
    edge_errors, negative = [], []
    for h, g in ((2.0, 0.2), (0.5, 0.05)):
        scheme = coords.make("harmonic_bem", cage, max_subedge_length=subedge(cage, h), gap_factor=g)
        edge_errors.append(np.abs(scheme(pts).alpha - cage.hat_functions(edge, t)).max())
        negative.append(max(0.0, -scheme(inner).alpha.min()))
    assert np.log(edge_errors[0] / edge_errors[1]) / np.log(4) >= 1, edge_errors
    if negative[0] > 0:
        assert negative[1] <= negative[0] / 4, negative


@pytest.mark.parametrize("cage_name", ["l_shape", "comb"])
def test_harmonic_bem_paper_formulation_edge_error_is_large_and_falls_slowly(cage_name):
    """The paper's formulation leaves a large edge error (0.13 on the L, 0.15 on the comb at its
    3 virtual vertices) and negative α (-0.038, -0.056); both fall, slowly, with more virtual
    vertices.  Measured by this loop at 3 and 12 virtual vertices (4 and 13 sub-edges per
    edge): edge error 0.133 -> 0.038 (L), 0.150 -> 0.042 (comb), rates 1.06, 1.08; min α
    -0.038 -> -0.014, -0.056 -> -0.018.  The rule: rate >= 0.8 in the sub-edge length and
    the edge error at 3 virtual vertices above 0.05 (the finding the consistent formulation
    fixes; it is 1e-4 there)."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    pts, edge, t = cage.edge_points([0.1, 0.3, 0.5, 0.7, 0.9])
    inner = interior_points(cage, 2000, seed=1)
    errors, lowest = [], []
    for k in (3, 12):
        scheme = coords.make("harmonic_bem", cage, formulation="paper", virtual_vertices_per_edge=k)
        errors.append(np.abs(scheme(pts).alpha - cage.hat_functions(edge, t)).max())
        lowest.append(scheme(inner).alpha.min())
    assert errors[0] > 0.05, errors
    assert np.log(errors[0] / errors[1]) / np.log(13 / 4) >= 0.8, errors
    assert lowest[0] < 0 and lowest[0] < lowest[1] <= 0, lowest


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "comb"])
def test_paper_formulation_misses_the_normal_derivative_conditions(cage_name):
    """The finding the consistent formulation fixes: with the paper's two-stage solve the
    normal-derivative conditions fail by 0.2-2 (measured: square 0.18/0.31, L 0.26/0.32,
    comb 2.1/0.33 for |e|∂α/∂n and ∂β/∂n - δ) at the paper's 3 virtual vertices."""
    residuals = hermite_residuals(coords.make("biharmonic_bem", shapes.builtin.vertices(cage_name),
                                              formulation="paper"))
    assert residuals["dalpha_dn"] > 0.1 and residuals["dbeta_dn"] > 0.2, residuals


def test_paper_formulation_is_the_two_stage_solve_of_section_4_3():
    """formulation='paper' computes A = pinv(Ψ_H)(S - Φ_H), M = Φ_BH + Ψ_BH A,
    B = pinv(M)(S - Φ_H) W, C = -pinv(M) Ψ_H E and α = φ_H W + ζ B, β = ψ_H E + ζ C,
    ζ = φ_BH + ψ_BH A (paper Eqs. 17-19), followed by the Lagrange recombination; rebuilt
    here from the kernels with numpy's pinv."""
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage, formulation="paper", virtual_vertices_per_edge=1)
    system = scheme.system
    refined = system.refined
    n, m = refined.m, cage.m
    # collocation: refined vertices and one point inside each refined edge
    pts = np.vstack([refined.vertices, refined.vertices + 0.5 * refined.edges])
    code = np.concatenate([np.full(n, 2), np.full(n, 1)])
    index = np.tile(np.arange(n), 2)
    tt = np.concatenate([np.zeros(n), np.full(n, 0.5)])
    S = np.zeros((2 * n, n))
    S[np.arange(2 * n), index] += 1 - tt
    S[np.arange(2 * n), (index + 1) % n] += tt
    B = basis_functions(pts, code, index, *system._kernel_args, 0, True, 1, np.empty((1, 2 * n, 4 * n)))[0]
    phiB, psiB, phiH, psiH = (B[:, i * n:(i + 1) * n] for i in range(4))
    W = system.refinement.vertex_map.toarray()
    E = system.refinement.edge_map.toarray()
    A = np.linalg.pinv(psiH) @ (S - phiH)
    M = phiB + psiB @ A
    Bm, Cm = np.linalg.pinv(M) @ (S - phiH) @ W, -np.linalg.pinv(M) @ psiH @ E
    x = interior_points(cage, 30, seed=3)
    ux = (x - system.shift) / system.scale
    bx = basis_functions(ux, np.zeros(len(x), np.int64), -np.ones(len(x), np.int64),
                         *system._kernel_args, 0, True, 1, np.empty((1, len(x), 4 * n)))[0]
    zeta = bx[:, :n] + bx[:, n:2 * n] @ A
    alpha = bx[:, 2 * n:3 * n] @ W + zeta @ Bm
    beta = bx[:, 3 * n:] @ E + zeta @ Cm
    # the recombination with the same formulas at the vertices
    verts = system.unit.vertices
    bv = basis_functions(verts, np.full(m, 2), np.arange(m) * 2, *system._kernel_args, 0, True, 1,
                         np.empty((1, m, 4 * n)))[0]
    zv = bv[:, :n] + bv[:, n:2 * n] @ A
    T, P = bv[:, 2 * n:3 * n] @ W + zv @ Bm, bv[:, 3 * n:] @ E + zv @ Cm
    alpha_l = alpha @ np.linalg.inv(T)
    beta_l = (beta - alpha_l @ P) * system.scale
    res = scheme(x)
    # the same Eqs. 17-19 rebuilt with numpy's pinv: conditioning-amplified rounding, 360x the
    # measured 2.8e-15 (β 1.8e-15)
    assert np.abs(res.alpha - alpha_l).max() < 1e-12
    assert np.abs(res.beta - beta_l).max() < 1e-12 * cage.diameter


@pytest.mark.slow
def test_error_falls_with_the_sub_edge_length():
    """The consistent formulation converges under boundary refinement, against the L's
    accurate Morley-σ reference (estimate 3.4e-5 at these points), at gap_factor 0.2.
    Measured by this loop (points 8% inside; the lists are printed on failure): α
    2.4e-4, 6.0e-5 for 4 and 2 times the default sub-edge length (rate 2.0), then at the
    reference's level (4.3e-5, 3.2e-5); β/diameter 8.6e-5, 2.0e-5, 5.4e-6 for 4, 2, 1 times
    (rates 2.1, 1.9)."""
    from coords.compare.reference import clamped_plate_reference

    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 120, seed=9, margin=0.08 * cage.diameter)
    ref = clamped_plate_reference(cage, pts)
    assert ref.error <= 5e-5
    lengths = subedge(cage, 1.0) * np.array([4.0, 2.0, 1.0, 0.5])
    alpha, beta = [], []
    for h in lengths:
        # gap_factor 0.2: at the default (0.1) the gap rule already refines the coarse levels
        res = coords.make("biharmonic_bem", cage, max_subedge_length=float(h), gap_factor=0.2)(pts)
        alpha.append(np.abs(res.alpha - ref.alpha).max())
        beta.append(np.abs(res.beta - ref.beta).max() / cage.diameter)
    # rates where the BEM error is well above the reference's
    assert np.log(alpha[0] / alpha[1]) / np.log(2) >= 1.5, alpha
    assert np.polyfit(np.log(lengths[:3]), np.log(beta[:3]), 1)[0] >= 1.5, beta
    # finer: within the reference's own error
    assert max(alpha[2:]) <= 2 * ref.error, alpha


@pytest.mark.parametrize("options", FORMULATIONS, ids=["consistent", "paper"])
def test_more_collocation_points_change_less_than_the_discretisation_error(options):
    """collocation=q solves the boundary equations in least squares at q points inside every
    sub-edge (besides the refined vertices): it reweights the same discretisation, so the
    coordinates move (the option is used), by less than their own error, estimated by the
    consistent BEM at half the default sub-edge length; and the exact promises still hold.
    Measured on the L at 300 points: consistent |α(3) - α(1)| 4.0e-6 vs error 2.4e-5, paper
    7.6e-3 vs 5.5e-2 (on the comb 5.6e-5 vs 2.8e-4 and 2.1e-2 vs 1.1e-1)."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 300, seed=9)
    accurate = coords.make("biharmonic_bem", cage, max_subedge_length=subedge(cage, 0.5),
                           gap_factor=0.05)(pts).alpha
    one = coords.make("biharmonic_bem", cage, collocation=1, **options)
    three = coords.make("biharmonic_bem", cage, collocation=3, **options)
    a1, a3 = one(pts).alpha, three(pts).alpha
    change, error = np.abs(a3 - a1).max(), np.abs(a1 - accurate).max()
    assert 1e-9 < change < error, (change, error)
    res = three(np.vstack([pts, cage.vertices]))
    # the scheme's declared exactness tolerance (measured 1.2e-13 Σα, 1.4e-13 identity)
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= three.tolerance
    recon = res.alpha @ cage.vertices + res.beta @ cage.normals
    assert np.abs(recon - np.vstack([pts, cage.vertices])).max() <= three.tolerance * cage.diameter
    # Lagrange property at the vertices, at the same declared tolerance (measured 7.1e-14)
    assert np.abs(res.alpha[len(pts):] - np.eye(cage.m)).max() <= three.tolerance


def test_derivatives_refused_at_virtual_vertices():
    scheme = coords.make("biharmonic_bem", shapes.square(), formulation="paper", virtual_vertices_per_edge=1)
    with pytest.raises(ValueError, match="not defined at the virtual vertices"):
        scheme([[0.5, 0.0]], derivatives=1)
    # values there are fine: continuous, the limit from inside and along the edge (the
    # differences at 1e-8 are 5e-10 and 1.1e-8: O(distance))
    at = scheme([[0.5, 0.0]]).alpha
    for near in ([0.5, 1e-8], [0.5 + 1e-8, 0.0], [0.5 - 1e-8, 0.0]):
        assert np.abs(scheme([near]).alpha - at).max() <= 1e-6, near
    consistent_scheme = coords.make("biharmonic_bem", shapes.square())
    t = consistent_scheme.system.virtual_vertex_parameters[0][0]
    with pytest.raises(ValueError, match="scheme.system.virtual_vertex_parameters"):
        consistent_scheme([[t, 0.0]], derivatives=1)


def test_derivatives_refused_at_cage_vertices():
    with pytest.raises(ValueError, match=r"derivatives are not defined at cage vertices .*; 1 "
                                         r"point\(s\) lie on one \(first: row 1, \[0\.0, 0\.0\]\)"):
        coords.make("biharmonic_bem", shapes.square())([[0.5, 0.5], [0.0, 0.0]], derivatives=1)


@pytest.mark.parametrize("option,value,error,match", [
    ("formulation", "pinv", ValueError, "formulation must be one of 'consistent', 'paper'"),
    ("min_subedges_per_edge", 0, ValueError, "min_subedges_per_edge must be >= 1"),
    ("min_subedges_per_edge", 2.5, TypeError, "min_subedges_per_edge must be an integer"),
    ("max_subedge_length", 0.0, ValueError, "max_subedge_length must be a finite number > 0"),
    ("max_subedge_length", "long", TypeError, "max_subedge_length must be a real number"),
    ("gap_factor", -1.0, ValueError, "gap_factor must be a finite number > 0"),
    ("collocation", 0, ValueError, "collocation must be >= 1"),
    ("collocation", True, TypeError, "collocation must be an integer"),
])
def test_option_validation(option, value, error, match):
    with pytest.raises(error, match=match):
        coords.make("biharmonic_bem", shapes.square(), **{option: value})


@pytest.mark.parametrize("option", ["max_subedge_length", "gap_factor", "min_subedges_per_edge"])
def test_consistent_only_options_are_refused_with_the_paper_formulation(option):
    with pytest.raises(ValueError, match=f"{option} applies only to formulation='consistent'; "
                                         f"scheme 'biharmonic_bem' has formulation='paper', which "
                                         f"takes formulation, virtual_vertices_per_edge, collocation"):
        coords.make("biharmonic_bem", shapes.square(), formulation="paper", **{option: 1})


def test_paper_only_options_are_refused_with_the_consistent_formulation():
    with pytest.raises(ValueError, match="virtual_vertices_per_edge applies only to formulation='paper'; "
                                         "scheme 'harmonic_bem' has formulation='consistent', which "
                                         "takes formulation, max_subedge_length, gap_factor, "
                                         "min_subedges_per_edge, corner_modes, collocation"):
        coords.make("harmonic_bem", shapes.square(), virtual_vertices_per_edge=3)


def test_paper_validation_of_its_virtual_vertices():
    with pytest.raises(ValueError, match="virtual_vertices_per_edge must be >= 0"):
        coords.make("biharmonic_bem", shapes.square(), formulation="paper", virtual_vertices_per_edge=-1)


@pytest.mark.parametrize("options", FORMULATIONS, ids=["consistent", "paper"])
def test_orientation_does_not_matter(options):
    ccw = shapes.l_shape()
    cw = ccw[::-1]
    pts = interior_points(coords.Cage(ccw), 50)
    a = coords.make("biharmonic_bem", ccw, **options)(pts)
    b = coords.make("biharmonic_bem", cw, **options)(pts)
    # vertex j of cw is vertex m-1-j of ccw; edge j of cw is edge m-2-j of ccw (reversed)
    m = len(ccw)
    # orientation only reorders the refinement's sums: rounding, 200x the measured 1.5e-13 α
    # (4.8e-14 β)
    assert np.abs(b.alpha - a.alpha[:, ::-1]).max() < 3e-11
    edge_of_ccw = (m - 2 - np.arange(m)) % m
    assert np.abs(b.beta - a.beta[:, edge_of_ccw]).max() < 3e-11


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
    fixed = 2 * coords.evaluation.NUM_THREADS * coords.evaluation.WORKING_SET_BYTES + 2**24
    for peak, output in peaks:
        assert peak <= 2 * output + fixed, (peak, output, fixed)


# ----------------------------------------------------------------- the filtered solve
def _svd_filter(A, b, mu_factor=1.0):
    """The Tikhonov filter σ/(σ² + μ²) by a dense SVD of the equilibrated A, μ = TSVD_CUTOFF x
    σ_max (times ``mu_factor``), refined once with the same operator: the former solve."""
    norms = np.linalg.norm(A, axis=0)
    scaled = A / norms
    u, s, vt = np.linalg.svd(scaled, full_matrices=False)
    mu = mu_factor * consistent.TSVD_CUTOFF * s[0]
    filt = (s / (s * s + mu * mu))[:, None]
    x = vt.T @ (filt * (u.T @ b))
    x += vt.T @ (filt * (u.T @ (b - scaled @ x)))
    return x / norms[:, None]


def test_filtered_solve_is_the_svd_tikhonov_filter():
    """The QR-based solve (consistent._solve with regularise, one factorisation for all the
    nested column sets, σ_max by Lanczos) equals the SVD filter on every column set blended by
    the column weights, to rounding: with singular values 1 .. 1e-14 (the filter acts on
    half of them) the relative differences are 1.5e-8 (blend) and 1.7e-8 (all columns), as
    large as the SVD filter's own change when the rows are permuted (2.1e-8, ~ (σ_max/μ) ε);
    a μ 1% off changes the solution by 9e-3, so the comparison can fail."""
    rng = np.random.default_rng(3)
    K, N = 600, 260  # N above LANCZOS_MIN_SIZE: σ_max by Lanczos for the full set
    u, _ = np.linalg.qr(rng.standard_normal((K, N)))
    v, _ = np.linalg.qr(rng.standard_normal((N, N)))
    A = (u * np.logspace(0, -14, N)) @ v.T * rng.uniform(0.1, 10.0, N)  # unequal column norms
    b = rng.standard_normal((K, 4))
    weight = np.ones(N)
    weight[[7, 100, 250]] = 0.4
    weight[[30, 200]] = 0.75
    got = consistent._solve(A, b, regularise=True, weight=weight)
    want = np.zeros_like(got)
    for top, bottom in ((1.0, 0.75), (0.75, 0.4), (0.4, 0.0)):
        cols = np.flatnonzero(weight >= top)
        want[cols] += (top - bottom) * _svd_filter(A[:, cols], b)
    scale = np.abs(want).max()
    tolerance = 1e-6
    assert np.abs(got - want).max() <= tolerance * scale, np.abs(got - want).max() / scale
    off = _svd_filter(A, b, mu_factor=1.01)
    plain = consistent._solve(A, b, regularise=True)
    assert np.abs(plain - _svd_filter(A, b)).max() <= tolerance * np.abs(plain).max()
    assert np.abs(off - _svd_filter(A, b)).max() > 100 * tolerance * np.abs(plain).max()


def test_filtered_solve_with_exact_combinations_is_the_svd_filter_and_zero_on_them():
    """With ``exact`` (combinations of the right-hand sides that are 0 up to rounding, as
    constant and linear data are in the biharmonic system) the solve takes its refinement step
    from the factors and overwrites A: it still equals the SVD filter refined once (to the
    filter's rounding sensitivity, as the test above; measured 5.8e-9 relative), and those
    combinations of the solution are 0 to rounding of the solution's size (2.2e-16), where the
    plain solve leaves ~(σ_max/μ) ε (1.7e-10)."""
    rng = np.random.default_rng(5)
    K, N, k = 600, 260, 6
    u, _ = np.linalg.qr(rng.standard_normal((K, N)))
    v, _ = np.linalg.qr(rng.standard_normal((N, N)))
    A = (u * np.logspace(0, -14, N)) @ v.T * rng.uniform(0.1, 10.0, N)
    exact = rng.standard_normal((k, 2))
    # right-hand sides with b @ exact = 0 up to rounding: b = c (I - exact P)
    b = rng.standard_normal((K, k))
    b -= (b @ exact) @ np.linalg.pinv(exact)
    weight = np.ones(N)
    weight[-3:] = 0.4  # the columns in weight order: A itself is factorised
    want = np.zeros((N, k))
    for top, bottom in ((1.0, 0.4), (0.4, 0.0)):
        cols = np.flatnonzero(weight >= top)
        want[cols] += (top - bottom) * _svd_filter(A[:, cols], b)
    plain = consistent._solve(A, b, regularise=True, weight=weight)
    Af = np.asfortranarray(A)
    got = consistent._solve(Af, b, regularise=True, weight=weight, exact=exact)
    scale = np.abs(want).max()
    assert np.abs(got - want).max() <= 1e-6 * scale, np.abs(got - want).max() / scale
    assert np.abs(got @ exact).max() <= 1e-13 * scale, np.abs(got @ exact).max() / scale
    assert np.abs(plain @ exact).max() > 1e-12 * scale  # what the step leaves without exact
    assert not np.array_equal(Af, A)  # factorised in place 
    solver = consistent._Tikhonov(np.asfortranarray(A), overwrite=True)
    with pytest.raises(ValueError, match="factorised in place .* solves only with exact"):
        solver.solve(b)


def test_filtered_solve_of_a_wide_system_is_the_svd_tikhonov_filter():
    """More columns than rows (many corner modes on few sub-edges): the solve pads the rows
    with zeros (the same least-squares problem) and still equals the SVD filter; without the
    padding LAPACK's tpqrt refused the trapezoidal R."""
    rng = np.random.default_rng(4)
    K, N = 120, 300
    u, _ = np.linalg.qr(rng.standard_normal((K, K)))
    v, _ = np.linalg.qr(rng.standard_normal((N, K)))
    A = (u * np.logspace(0, -14, K)) @ v.T  # singular values across the cut-off μ
    b = rng.standard_normal((K, 3))
    got = consistent._solve(A, b, regularise=True)
    want = _svd_filter(A, b)
    # the filter's own rounding sensitivity is ~(σ_max/μ) ε = 1e-8 (measured 5.9e-8 relative
    # here); 1e-6 as in the test above; a μ 1% off moves it by 8.4e-3
    assert np.abs(got - want).max() <= 1e-6 * np.abs(want).max()
    off = _svd_filter(A, b, mu_factor=1.01)
    assert np.abs(off - want).max() > 1e-4 * np.abs(want).max()


def test_setup_runs_on_one_blas_thread_and_its_large_factorisation_on_setup_threads(monkeypatch):
    """The set-up's dense algebra runs on one BLAS thread, and only a factorisation of at least
    coords._blas.PARALLEL_COLUMNS columns on setup_threads(): min(COORDS_NUM_THREADS, BLAS's
    current threads), so a set-up inside a one-thread BLAS limit (the evaluation pool's) stays
    on one thread, and COORDS_NUM_THREADS caps it."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from coords import _blas

    def blas_threads():
        return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}

    seen = {"solve": [], "geqrf": []}
    solve, geqrf = consistent._solve, consistent.lapack.dgeqrf

    def spy_solve(*args, **kwargs):
        seen["solve"].append(blas_threads())
        return solve(*args, **kwargs)

    def spy_geqrf(*args, **kwargs):
        seen["geqrf"].append(blas_threads())
        return geqrf(*args, **kwargs)

    monkeypatch.setattr(consistent, "_solve", spy_solve)
    monkeypatch.setattr(consistent.lapack, "dgeqrf", spy_geqrf)
    with threadpool_limits(limits=2, user_api="blas"):
        monkeypatch.setattr(coords.evaluation, "NUM_THREADS", 2)
        assert _blas.setup_threads() == 2
        coords.make("biharmonic_bem", shapes.square())  # 44 columns: below PARALLEL_COLUMNS
        monkeypatch.setattr(_blas, "PARALLEL_COLUMNS", 1)
        coords.make("biharmonic_bem", shapes.square())
        with threadpool_limits(limits=1, user_api="blas"):
            assert _blas.setup_threads() == 1
            coords.make("biharmonic_bem", shapes.square())
        monkeypatch.setattr(coords.evaluation, "NUM_THREADS", 1)
        assert _blas.setup_threads() == 1
        coords.make("biharmonic_bem", shapes.square())
        assert blas_threads() == {2}
    assert seen["solve"] == [{1}] * 4, seen
    assert seen["geqrf"] == [{1}, {2}, {1}, {1}], seen


def test_benchmark_setup_mode_times_the_cages():
    """``python -m compare.benchmark setup``: one row per cage with its sizes and set-up time
    against its target (here the flower and two small random stars; the giraffe and the
    100-vertex stars are the command's defaults)."""
    from coords.compare import benchmark

    r = benchmark.run_setup(repeat=2, seeds=2, random_vertices=7, giraffe=False)
    assert [row["label"] for row in r["rows"]] == ["flower 32", "random star 0", "random star 1"]
    for row in r["rows"]:
        assert row["seconds"] > 0 and row["cpu"] > 0 and row["sub_edges"] >= 2 * row["vertices"]
        # the flower's best of two is at most its first run; a random cage runs once
        assert row["seconds"] <= row["first"] if row["label"] == "flower 32" else row["seconds"] == row["first"]
        assert row["unknowns"] >= 2 * row["sub_edges"]
        assert row["met"] == (row["seconds"] <= row["target"])
    star = coords.Cage(benchmark.random_star_cage(100, 0))
    radii = np.linalg.norm(star.vertices, axis=1)
    assert star.m == 100 and 0.55 <= radii.min() and radii.max() <= 1.0


@pytest.mark.parametrize("argv,message", [(["setup", "--seeds", "-1"], "--seeds must be >= 0, got -1"),
                                          (["setup", "--repeat", "0"], "--repeat must be >= 1, got 0")])
def test_benchmark_setup_mode_refuses_nothing_to_time(capsys, argv, message):
    import cli_checks
    from coords.compare import benchmark

    cli_checks.usage_and_error_line(capsys, benchmark.main, argv, "python -m compare.benchmark", message)


# ----------------------------------------------------------------- sub-edges
def test_sub_edges_are_shorter_across_a_neck():
    """A polygon with a neck 2% of its diameter wide gets sub-edges of about gap_factor times
    the gap there, and the maximum length elsewhere; every edge gets its minimum count."""
    neck = coords.Cage([[0, 0], [1, 0], [1, 0.45], [0.55, 0.49], [1, 0.53], [1, 1], [0, 1]])
    h = 0.1
    params = subdivision.subedge_parameters(neck, h, 0.2, 2)
    lengths = [np.diff(np.concatenate([p, [1.0]])) * c for p, c in zip(params, neck.edge_lengths)]
    assert all(len(p) >= 2 and p[0] == 0 and np.all(np.diff(p) > 0) for p in params)
    # sub-edge lengths from parameter differences: rounding margin 1e-4 relative
    assert max(lc.max() for lc in lengths) <= h * 1.0001
    # the vertex of the neck (3) faces edge 6 (x = 0) across 0.55, and edges 2/3 face each
    # other across the 0.04 gap next to vertex 3
    assert lengths[2].min() < 0.2 * 0.1 and lengths[3].min() < 0.2 * 0.1
    square = coords.Cage(shapes.square())
    uniform = subdivision.subedge_parameters(square, h, 0.2, 1)
    # uniform split into tenths: rounding (default rtol 1e-5)
    assert all(np.allclose(np.diff(np.concatenate([p, [1]])), 0.1) for p in uniform)


# ----------------------------------------------------------------- corner modes
def test_rich_corner_modes_are_closer_to_the_lightning_coordinates():
    """corner_modes='rich' (modes at every vertex, to higher exponents) against the lightning
    fits (boundary residual ~1e-8) on the star, at points >= 2% of the diameter inside: measured
    biharmonic α 1.6e-4 -> 1.0e-6, harmonic 1.9e-5 -> 1.9e-8 (docs/bem_accuracy.md); the
    exact promises stay at the scheme's tolerance."""
    cage = coords.Cage(shapes.star())
    pts = cage.sample_interior(1600, seed=0)
    pts = pts[cage.boundary_distance(pts) >= 0.02 * cage.diameter][:400]
    for name, light, gain, bound in (("biharmonic_bem", "biharmonic_lightning", 50, 5e-6),
                                     ("harmonic_bem", "harmonic_lightning", 100, 1e-6)):
        ref = built_scheme(light, "star")(pts).alpha  # shared with test_contract, test_lightning
        stepped = np.abs(coords.make(name, cage)(pts).alpha - ref).max()
        scheme = coords.make(name, cage, corner_modes="rich")
        res = scheme(pts)
        rich = np.abs(res.alpha - ref).max()
        # the measured gains are 160x and 1000x; the bounds are 5x above the measured values
        assert rich * gain <= stepped and rich <= bound, (name, stepped, rich)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= scheme.tolerance


def test_corner_modes_are_refused_by_name():
    with pytest.raises(ValueError, match="corner_modes must be one of 'rich', 'stepped'; got 'all'"):
        coords.make("biharmonic_bem", shapes.square(), corner_modes="all")
    with pytest.raises(ValueError, match=r"corner_modes must be one of \('stepped', 'rich'\), got 'all'"):
        consistent.ConsistentSystem(coords.Cage(shapes.square()), True, max_subedge_length=0.03,
                                    gap_factor=0.1, min_subedges_per_edge=2, collocation=1,
                                    corner_modes="all")


def test_a_harmonic_system_with_more_unknowns_than_equations_is_refused():
    """Rich modes on the 32-vertex flower's short edges outnumber the collocation rows of the
    harmonic system (pivoted QR, no filter): a ValueError that says what to change."""
    with pytest.raises(ValueError, match=r"has more unknowns than equations: use shorter "
                                         r"sub-edges \(max_subedge_length\) or corner_modes='stepped'"):
        coords.make("harmonic_bem", shapes.flower(32), corner_modes="rich")


def test_affine_projection_in_place_is_the_stacked_projection():
    """``AffineProjection.project_in_place`` (the BEM's, on α and β blocks) gives the rows of
    ``project`` on the stacked [α | β] (the lightning schemes'), and the result meets Eqs. 5-6
    (rounding: 1e-13 on unit-size random rows)."""
    from coords.affine import AffineProjection

    cage = coords.Cage(shapes.builtin.vertices("l_shape"))
    rng = np.random.default_rng(0)
    alpha, beta = rng.standard_normal((7, cage.m)), rng.standard_normal((7, cage.m))
    target = AffineProjection.targets(rng.random((7, 2)), 0)[0]
    for with_normals in (True, False):
        affine = AffineProjection(cage, with_normals)
        stacked = affine.project(np.hstack([alpha, beta]) if with_normals else alpha, target)
        a, b = alpha.copy(), beta.copy() if with_normals else None
        affine.project_in_place(a, b, target)
        together = np.hstack([a, b]) if with_normals else a
        assert np.abs(together - stacked).max() <= 1e-13
        assert np.abs(together @ affine.constraints - target).max() <= 1e-13
