"""The least-squares rotation / similarity fit of control points (coords.p2p.fit)."""

from __future__ import annotations

import numpy as np

from coords.p2p.fit import fit_similarity


def rotation(theta):
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def kabsch(source, target):
    """Independent rigid fit: SVD of the cross-covariance, reflections excluded."""
    ps, qs = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((target - qs).T @ (source - ps))
    r = u @ np.diag([1.0, np.linalg.det(u @ vt)]) @ vt
    return r, qs - ps @ r.T


def test_exact_motions_are_recovered():
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, size=(5, 2))
    q = 2.5 * p @ rotation(2.2).T + [1.0, -4.0]
    similarity = fit_similarity(p, q, scale=True)
    # closed-form fit of exactly similar point sets: rounding ~1e-16·scale·|shift| (measured 4.4e-16)
    assert np.allclose(similarity.matrix, 2.5 * rotation(2.2), rtol=0, atol=1e-13)
    assert np.allclose(similarity.shift, [1.0, -4.0], rtol=0, atol=1e-13)
    assert abs(similarity.a - 2.5 * np.exp(2.2j)) < 1e-13
    rigid = fit_similarity(p, q)
    # a unit complex number normalised by its modulus: rounding (measured 0)
    assert abs(abs(rigid.a) - 1.0) < 1e-15
    assert np.allclose(rigid.matrix, rotation(2.2), rtol=0, atol=1e-13)


def test_rigid_fit_of_noisy_points_equals_kabsch():
    rng = np.random.default_rng(7)
    for b in (2, 3, 8):
        p = rng.uniform(-1, 1, size=(b, 2))
        q = p @ rotation(rng.uniform(-3, 3)).T + rng.normal(size=2) + 0.2 * rng.normal(size=(b, 2))
        ours = fit_similarity(p, q)
        r, t = kabsch(p, q)
        # the closed form and Kabsch's SVD agree to rounding (measured 0)
        assert np.allclose(ours.matrix, r, rtol=0, atol=1e-12)
        assert np.allclose(ours.shift, t, rtol=0, atol=1e-12)


def test_similarity_fit_of_noisy_points_solves_the_linear_least_squares_problem():
    """x -> [[a, -b], [b, a]] x + t is linear in (a, b, t_x, t_y): compare with lstsq."""
    rng = np.random.default_rng(8)
    p = rng.uniform(-1, 1, size=(6, 2))
    q = 0.7 * p @ rotation(0.4).T + 0.1 * rng.normal(size=(6, 2))
    rows = np.zeros((12, 4))
    rows[0::2] = np.column_stack([p[:, 0], -p[:, 1], np.ones(6), np.zeros(6)])
    rows[1::2] = np.column_stack([p[:, 1], p[:, 0], np.zeros(6), np.ones(6)])
    a, b, tx, ty = np.linalg.lstsq(rows, q.ravel(), rcond=None)[0]
    ours = fit_similarity(p, q, scale=True)
    # closed form vs numpy's least squares on the same rows: rounding (measured 1.1e-16)
    assert abs(ours.a - (a + 1j * b)) < 1e-13
    assert np.allclose(ours.shift, [tx, ty], rtol=0, atol=1e-13)


def test_undetermined_rotations_give_the_identity():
    p = np.array([[0.3, 0.5]])
    single = fit_similarity(p, [[2.0, 1.0]], scale=True)
    assert single.a == 1 and np.array_equal(single.matrix, np.eye(2))
    # one point: the shift is a difference of two numbers (measured 0)
    assert np.allclose(single.shift, [1.7, 0.5], rtol=0, atol=1e-15)
    # every target at one point: μ = 0, any rotation fits (with scale, a = 0 would; we keep 1)
    cross = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    collapsed = fit_similarity(cross, np.zeros((4, 2)))
    assert collapsed.a == 1 and np.array_equal(collapsed.shift, [0.0, 0.0])
    # the mirror image of a symmetric cross: μ = Σ conj(p̂) q̂ = 0 as well
    mirrored = fit_similarity(cross + 5.0, cross * [1.0, -1.0], scale=True)
    # a symmetric cross: exact shift (measured 0)
    assert mirrored.a == 1 and np.allclose(mirrored.shift, [-5.0, -5.0], rtol=0, atol=1e-15)
