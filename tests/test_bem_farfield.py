"""Values of the BEM schemes from local expansions on boxes (coords.bem.farfield, coords.expansion)
against the term-by-term evaluation, and the shared two-circle fit on its own."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import expansion, shapes
from coords.bem import farfield
from coords.compare.benchmark import grid_points, random_star_cage

EPS = np.finfo(float).eps


def _served(monkeypatch):
    """Count the rows FarField.values serves (a wrapper around the real method)."""
    count = {"rows": 0}
    original = farfield.FarField.values

    def values(self, fitted, centre, radius, z, points):
        count["rows"] += len(z)
        return original(self, fitted, centre, radius, z, points)

    monkeypatch.setattr(farfield.FarField, "values", values)
    return count


def _direct(scheme, points, **kwargs):
    scheme.expand_interior = False
    try:
        return scheme(points, **kwargs)
    finally:
        scheme.expand_interior = True


def _self_noise(scheme, points):
    """Largest change of the term-by-term α, β / diameter when the points move by one ulp
    (relative): the rounding of the term-by-term sums themselves."""
    base = _direct(scheme, points)
    worst = 0.0
    for factor in (1 + 2 * EPS, 1 - 2 * EPS):
        moved = _direct(scheme, points * factor)
        worst = max(worst, np.abs(moved.alpha - base.alpha).max())
        if base.beta is not None:
            worst = max(worst, np.abs(moved.beta - base.beta).max() / scheme.cage.diameter)
    return worst


CAGES = {
    "flower32": lambda: shapes.flower(32),
    "comb": lambda: shapes.builtin.vertices("comb"),
    "random star 24": lambda: random_star_cage(24, 3),
    "random simple 12": lambda: shapes.random.first_well_shaped(5, 12),
}


#: (scheme, cage) pairs whose check takes 1.5-3.5 s: slow, so that -m "not slow" stays under 2 min
SLOW = {("biharmonic_bem", "random simple 12"), ("harmonic_bem", "random simple 12"),
        ("biharmonic_bem", "comb")}


@pytest.mark.parametrize("scheme_name, name", [
    pytest.param(s, n, marks=pytest.mark.slow) if (s, n) in SLOW else (s, n)
    for s in ("biharmonic_bem", "harmonic_bem") for n in CAGES])
def test_expanded_values_agree_with_term_by_term(name, scheme_name, monkeypatch):
    """On a 160 x 160 grid (every point strictly inside), the values served from the
    expansions agree with the term-by-term ones to the rounding of the term-by-term sums
    (measured by moving the points one ulp: 1e-12 on the flower, 1e-10 on random cages whose
    sums cancel more), in α and β / diameter; at least a fifth of the points are served (else
    the comparison would test little)."""
    cage = coords.Cage(CAGES[name]())
    scheme = coords.make(scheme_name, cage)
    points = grid_points(cage, 160)
    count = _served(monkeypatch)
    fast = scheme(points)
    ref = _direct(scheme, points)
    assert count["rows"] >= 0.2 * len(points)
    diff = np.abs(fast.alpha - ref.alpha).max()
    if scheme.hermite:
        diff = max(diff, np.abs(fast.beta - ref.beta).max() / cage.diameter)
    worst = np.argsort(np.abs(fast.alpha - ref.alpha).max(axis=1))[-400:]
    noise = _self_noise(scheme, points[worst])
    assert diff <= max(2e-12, 3.0 * noise), (diff, noise)
    # the exact promises hold on the served rows as on the others
    assert np.abs(fast.alpha.sum(axis=1) - 1).max() < 1e-12
    recon = fast.alpha @ cage.vertices + (0 if fast.beta is None else fast.beta @ cage.normals)
    assert np.abs(recon - points).max() < 1e-12 * cage.diameter


def test_boundary_points_and_derivatives_are_term_by_term(monkeypatch):
    """Points on the boundary (here edge midpoints and vertices, mixed with many interior
    ones) and every derivative request go the term-by-term path: identical to it."""
    cage = coords.Cage(shapes.flower(32))
    scheme = coords.make("biharmonic_bem", cage)
    inner = grid_points(cage, 200)
    boundary = np.vstack([cage.vertices, cage.vertices + 0.5 * cage.edges])
    points = np.vstack([inner, boundary])
    count = _served(monkeypatch)
    served_points = []
    counted = farfield.FarField.values

    def values(self, fitted, centre, radius, z, pts):
        served_points.append(np.array(pts))
        return counted(self, fitted, centre, radius, z, pts)

    monkeypatch.setattr(farfield.FarField, "values", values)
    fast = scheme(points)
    assert count["rows"] > 0
    served_points = np.vstack(served_points)
    # no boundary point is served by a series: each lies on the cage, every served one inside
    assert (cage.boundary_distance(served_points) > 0).all()
    assert not (np.abs(served_points[:, None] - boundary[None]).sum(axis=2) == 0).any()
    # the boundary rows are the term-by-term values; not bit for bit, since they are computed
    # in another batch (with the interior points the boxes left), whose BLAS blocking rounds
    # differently: measured 4.4e-13 apart
    ref = _direct(scheme, boundary)
    np.testing.assert_allclose(fast.alpha[len(inner):], ref.alpha, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fast.beta[len(inner):], ref.beta, rtol=0, atol=1e-11 * cage.diameter)
    served = count["rows"]
    d1 = scheme(inner, derivatives=1)
    assert count["rows"] == served  # no expansion for derivatives
    ref1 = _direct(scheme, inner, derivatives=1)
    for key in ("alpha", "beta", "grad_alpha", "grad_beta"):
        np.testing.assert_array_equal(getattr(d1, key), getattr(ref1, key))


def test_outside_points(monkeypatch):
    """outside='nan' gives NaN rows there and expansions inside; outside='raise' refuses
    with the term-by-term path's message."""
    cage = coords.Cage(shapes.flower(32))
    scheme = coords.make("biharmonic_bem", cage)
    inner = grid_points(cage, 200)
    points = np.vstack([inner, [[10.0, 10.0]]])
    count = _served(monkeypatch)
    res = scheme(points, outside="nan")
    assert count["rows"] > 0
    assert np.isnan(res.alpha[-1]).all() and not res.inside[-1]
    assert np.isfinite(res.alpha[:-1]).all()
    with pytest.raises(ValueError, match="outside the cage.*row 1024.*outside='nan'"):
        scheme(np.vstack([inner[:1024], [[10.0, 10.0]]]))


def test_box_near_the_boundary_falls_back():
    """A box straddling the comb's teeth has more near sub-edges than NEAR_FRACTION allows:
    no expansion (its points are evaluated term by term); a box in the comb's spine, clear
    of its teeth, gets one whose near field is small."""
    cage = coords.Cage(shapes.builtin.vertices("comb"))
    scheme = coords.make("biharmonic_bem", cage)
    far = scheme._farfield
    # the whole comb in one box: every sub-edge near
    assert far.near(0j, 1.0) is None
    assert far.fit(np.array([0j]), 1.0) == [None]
    z = far.edge_a[0]  # a cage vertex, in the box frame
    near = far.near(z, 1e-3)
    assert 0 in near.vertices and len(near.rows) > 0  # its own corner functions and sub-edges
    assert len(near.rows) < 0.05 * far.K.shape[0]


def test_circle_fit_reproduces_biharmonic_and_rejects_singular():
    """The two-circle fit of coords.expansion on known functions: a biharmonic one
    (|z|² Re z³ + Re e^z + x) is reproduced to 1e-14 inside the box; one with a singularity
    just outside the second circle (Re 1/(z - z0), |z0| = 1.3 r) fails the tail check."""
    rng = np.random.default_rng(0)
    centre, radius = 0.1 + 0.2j, 0.3
    nodes = expansion.circle_nodes(np.array([centre]), radius, True)

    def smooth(z):
        return (np.abs(z) ** 2 * (z**3).real + np.exp(z).real + z.real)[..., None]

    def singular(z):
        return (1.0 / (z - centre - 1.3 * radius)).real[..., None]

    (fit,) = expansion.circle_coefficients(smooth(nodes))
    assert fit is not None
    t = (rng.uniform(-1, 1, 200) + 1j * rng.uniform(-1, 1, 200)) / np.sqrt(2)
    got = expansion.circle_series(fit, t)
    assert np.abs(got - smooth(centre + radius * t)).max() < 1e-14
    assert expansion.circle_coefficients(singular(nodes)) == [None]
    # harmonic: one circle
    h_nodes = expansion.circle_nodes(np.array([centre]), radius, False)
    (h_fit,) = expansion.circle_coefficients(np.exp(h_nodes).real[..., None])
    assert h_fit[1] is None
    assert np.abs(expansion.circle_series(h_fit, t)[:, 0] - np.exp(centre + radius * t).real).max() < 1e-14


def test_corner_function_subset_matches_full():
    """CornerFunctions.subset/evaluate_subset give exactly the full evaluation's columns of
    the chosen vertices (the near field of a box uses them)."""
    cage = coords.Cage(random_star_cage(24, 3))
    corners = coords.make("biharmonic_bem", cage).system.corners
    points = np.random.default_rng(1).uniform(-0.1, 0.1, (40, 2))
    full = corners.evaluate(points, 0)[0]
    for vertices in ([0, 5, 6, 23], [23], list(range(cage.m))):
        arguments, columns = corners.subset(vertices)
        assert set(corners.column_vertices()[columns]) <= set(vertices)
        assert len(columns) == np.isin(corners.column_vertices(), vertices).sum()
        np.testing.assert_array_equal(corners.evaluate_subset(arguments, len(columns), points),
                                      full[:, columns])


def test_shift_series_reexpands_exactly():
    """coords.expansion.shift_series: a biharmonic function's two-circle series about a parent
    box, re-expanded about a child box's centre (δ = 0.5 e^{iπ/4}, σ = 1/2), gives the
    function on the child box to 1e-14, as the child's own fit does; harmonic likewise.  The
    shift's columns sum in absolute value to (|δ| + σ)^n (no amplification)."""
    rng = np.random.default_rng(2)
    centre, radius = 0.1 + 0.2j, 0.3
    child_centre = centre + radius * 0.5 * np.exp(0.25j * np.pi)

    def u(z):
        w = z - 0.05j
        return np.stack([(np.abs(w) ** 2 * (w**3).real + np.exp(w).real + w.real),
                         (np.abs(w) ** 2 * np.exp(w).imag + (1.0 / (w - 2.0)).real)], axis=-1)

    (parent,) = expansion.circle_coefficients(u(expansion.circle_nodes(np.array([centre]), radius, True)))
    delta = (child_centre - centre) / radius
    shifted = expansion.shift_series(parent, delta, 0.5)
    assert shifted[0].shape[0] == parent[0].shape[0] + 1
    s = (rng.uniform(-1, 1, 300) + 1j * rng.uniform(-1, 1, 300)) / np.sqrt(2)
    exact = u(child_centre + 0.5 * radius * s)
    assert np.abs(expansion.circle_series(shifted, s) - exact).max() < 1e-14
    (h_parent,) = expansion.circle_coefficients(
        np.exp(expansion.circle_nodes(np.array([centre]), radius, False)).real[..., None])
    h_shifted = expansion.shift_series(h_parent, delta, 0.5)
    assert h_shifted[1] is None
    h_exact = np.exp(child_centre + 0.5 * radius * s).real
    assert np.abs(expansion.circle_series(h_shifted, s)[:, 0] - h_exact).max() < 1e-14
    M = expansion.shift_matrix(30, delta, 0.5)
    np.testing.assert_allclose(np.abs(M).sum(axis=0), (abs(delta) + 0.5) ** np.arange(30), rtol=1e-12)
    # sums of two series about one centre
    total = expansion.add_series(shifted, parent)
    np.testing.assert_allclose(expansion.circle_series(total, s),
                               expansion.circle_series(shifted, s) + expansion.circle_series(parent, s),
                               rtol=0, atol=1e-14)


def _levels_record(monkeypatch):
    """Per prepared level, {key: (near columns, interaction columns fitted, has series)} (a
    wrapper around the real Levels.prepare and FarField.fit_columns)."""
    record, fitted = [], {}
    prepare, fit_columns = farfield.Levels.prepare, farfield.FarField.fit_columns

    def fit_columns_(self, centres, radius, chosen):
        for c, ch in zip(centres, chosen):
            fitted.setdefault((round(radius, 12), complex(c)), self.column_count(ch))
        return fit_columns(self, centres, radius, chosen)

    def prepare_(self, centres, radius):
        prepare(self, centres, radius)
        keys = self._keys(centres, self.side)
        record.append({key: (self.far.column_count(self.boxes[key].near),
                             fitted.get((round(radius, 12), complex(c))),
                             self.boxes[key].series is not None)
                       for key, c in zip(keys, centres)})

    monkeypatch.setattr(farfield.Levels, "prepare", prepare_)
    monkeypatch.setattr(farfield.FarField, "fit_columns", fit_columns_)
    return record


def test_multilevel_fits_only_the_interaction_lists(monkeypatch):
    """On the 32-vertex flower's 320 x 320 grid, from the third level on the boxes fit only
    the columns near their parent but not near them: on average fewer than half of their far
    columns at the third level and fewer than a quarter at the fourth (measured 46% and 18%;
    the single-level scheme fits all of them); each box's near set lies in its parent's."""
    cage = coords.Cage(shapes.flower(32))
    scheme = coords.make("biharmonic_bem", cage)
    total = scheme._farfield.total_columns
    record = _levels_record(monkeypatch)
    scheme(grid_points(cage, 320))
    assert len(record) == 4
    for level, bound in zip(record[2:], (0.5, 0.25)):
        far_columns = [total - near for near, _, _ in level.values()]
        fitted = [inter for _, inter, _ in level.values()]
        assert np.mean(fitted) < bound * np.mean(far_columns), (np.mean(fitted), np.mean(far_columns))
    for parents, children in zip(record, record[1:]):
        for (kx, ky), (near, _, _) in children.items():
            assert near <= parents[(kx // 2, ky // 2)][0]


@pytest.mark.slow
def test_failed_fits_fall_back_to_direct_fits(monkeypatch):
    """On a random simple 12-gon (biharmonic) some boxes' fits fail (retried directly, and
    failing again they have no series); their children are then fitted directly (every far
    column) and some of them are accepted, so their points are still served.  (Boxes that
    can be neither accepted nor have tried children are not fitted at all.)"""
    cage = coords.Cage(CAGES["random simple 12"]())
    scheme = coords.make("biharmonic_bem", cage)
    total = scheme._farfield.total_columns
    record = _levels_record(monkeypatch)
    scheme(grid_points(cage, 160))
    orphans = 0
    for parents, children in zip(record, record[1:]):
        for (kx, ky), (near, inter, ok) in children.items():
            if not parents[(kx // 2, ky // 2)][2] and inter is not None:  # None: not needed
                assert inter == total - near  # a direct fit
                orphans += ok
    assert orphans > 0


def test_single_level_far_field_agrees_too():
    """FarField.multilevel = False (every box fits all its far columns: the scheme the
    benchmark measures against) serves values within the same contract on the flower."""
    cage = coords.Cage(shapes.flower(32))
    scheme = coords.make("biharmonic_bem", cage)
    points = grid_points(cage, 160)
    scheme._farfield.multilevel = False
    try:
        single = scheme(points)
    finally:
        scheme._farfield.multilevel = True
    multi = scheme(points)
    ref = _direct(scheme, points)
    worst = np.argsort(np.abs(single.alpha - ref.alpha).max(axis=1))[-400:]
    noise = _self_noise(scheme, points[worst])
    for res in (single, multi):
        diff = max(np.abs(res.alpha - ref.alpha).max(),
                   np.abs(res.beta - ref.beta).max() / cage.diameter)
        assert diff <= max(2e-12, 3.0 * noise), (diff, noise)


def test_bem_benchmark_times_both_far_fields():
    """``python -m compare.benchmark bem`` on a small grid (run and run_random): positive
    times for the multilevel and the single-level far field and term by term, the ratios
    from them, and expanded values within 3x the term-by-term values' own rounding."""
    from coords.compare import benchmark

    r = benchmark.run(grid=96, vertices=16, repeat=1)
    for key in ("igl_mvc", "biharmonic_bem_precompute", "biharmonic_bem_evaluate",
                "biharmonic_bem_single_level", "biharmonic_bem_term_by_term"):
        assert np.isfinite(r[key]) and r[key] > 0, key
    assert r["ratio_evaluate_over_mvc"] == pytest.approx(r["biharmonic_bem_evaluate"] / r["igl_mvc"])
    assert r["expanded_vs_term_by_term"] <= max(2e-12, 3 * r["term_by_term_rounding"])
    rr = benchmark.run_random(grid=64, vertices=8, seeds=1, repeat=1)
    assert len(rr["rows"]) == 2
    for row in rr["rows"]:
        assert row["single_level"] > 0 and row["evaluate"] > 0
        assert row["ratio_evaluate"] == pytest.approx(row["evaluate"] / row["igl_mvc"])
