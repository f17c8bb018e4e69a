r"""Eigenvalues and modes of the clamped wedge: the free singular functions of a cage vertex.

In the local frame of a vertex of interior angle θ (polar angle φ ∈ [0, θ] from the outgoing
edge), ``r^(1+λ) F_λ(φ)`` are the clamped-wedge eigenmodes of the biharmonic equation (zero
value and normal derivative on both rays): ``F = A F_A + B F_B`` with

    F_A = cos((1+λ)φ) - cos((1-λ)φ),    F_B = sin((1+λ)φ) - (1+λ) sin((1-λ)φ)/(1-λ),

and λ a root of ``D(λ) = F_A(θ) F_B'(θ) - F_B(θ) F_A'(θ)`` (equivalently of
``sin²(λθ) = λ² sin²θ`` without its trivial root λ = 1; this basis stays regular at λ = 1, which
is a genuine root where tan θ = θ, θ ≈ 257.45°).  Roots may be complex; the real and imaginary
parts of a complex mode are two real modes.  Modes with Re λ < 1 have an unbounded Laplacian
(reflex corners); those with Re λ < 2 have a non-Lipschitz one.

The harmonic counterparts, the Dirichlet modes ``r^(kπ/θ) sin(kπφ/θ)``, need no root finding.
"""

from __future__ import annotations

import numpy as np

#: Default search bounds for the eigenvalues' real parts (biharmonic λ, harmonic ν).  Below 2
#: the Laplacian (biharmonic) or the normal derivative (harmonic) of a mode is not Lipschitz,
#: which the piecewise-linear / piecewise-constant boundary densities cannot follow.
BIHARMONIC_LAMBDA_MAX = 2.0
HARMONIC_NU_MAX = 2.0


def _trigonometry(lam, phi, small_below):
    """p = 1 + λ, q = 1 - λ, cos/sin of pφ and qφ, x = qφ and sinc x (``1 - x²/6`` where
    ``|x| < small_below``, with ``small`` that mask and ``safe`` = x elsewhere, 1 there)."""
    p, q = 1.0 + lam, 1.0 - lam
    cp, sp_ = np.cos(p * phi), np.sin(p * phi)
    cq, sq = np.cos(q * phi), np.sin(q * phi)
    x = q * phi
    small = np.abs(x) < small_below
    safe = np.where(small, 1.0, x)
    sinc = np.where(small, 1.0 - x * x / 6.0, sq / safe)
    return p, q, cp, sp_, cq, sq, x, small, safe, sinc


def _fab(lam, phi):
    """F_A, F_B and their first two φ-derivatives (complex), each of shape broadcast(lam, phi)."""
    p, q, cp, sp_, cq, sq, _, _, _, sinc = _trigonometry(lam, phi, 1e-6)
    FA = cp - cq
    FA1 = -p * sp_ + q * sq
    FA2 = -p * p * cp + q * q * cq
    FB = sp_ - p * phi * sinc
    FB1 = p * cp - p * cq
    FB2 = -p * p * sp_ + p * q * sq
    return (FA, FA1, FA2), (FB, FB1, FB2)


def _det_newton_step(lam, theta):
    """``D(λ)`` and the Newton step ``D / D'`` (λ-derivative in closed form), broadcast shape.

    ``D = F_A F_B' - F_B F_A'`` at φ = θ (module docstring); with p = 1 + λ, q = 1 - λ and
    x = qθ, ``d/dλ`` of ``cos pθ, sin pθ`` is ``-θ sin pθ, θ cos pθ`` and of ``cos qθ, sin qθ``
    is ``θ sin qθ, -θ cos qθ``; ``F_B = sin pθ - pθ sinc x``.
    """
    p, q, cp, sp_, cq, sq, x, small, safe, sinc = _trigonometry(lam, theta, 1e-4)
    # sinc'(x) = (x cos x - sin x) / x², -x/3 + x³/30 near 0
    dsinc = np.where(small, -x / 3.0 + x ** 3 / 30.0, (x * cq - sq) / (safe * safe))
    A, A1 = cp - cq, -p * sp_ + q * sq
    B, B1 = sp_ - p * theta * sinc, p * (cp - cq)
    dA = -theta * (sp_ + sq)
    dA1 = -sp_ - p * theta * cp - sq - q * theta * cq
    dB = theta * cp - theta * sinc + p * theta * theta * dsinc
    dB1 = cp - cq - p * theta * (sp_ + sq)
    D = A * B1 - B * A1
    dD = dA * B1 + A * dB1 - dB * A1 - B * dA1
    return D, D / np.where(dD == 0, 1.0, dD)


def _det(lam, theta):
    return _det_newton_step(lam, theta)[0]


#: (angle rounded to 1e-12, bound) -> roots, for :func:`clamped_wedge_eigenvalues`
_EIGENVALUE_CACHE: dict = {}
_EIGENVALUE_CACHE_SIZE = 4096


def clamped_wedge_eigenvalues(theta, lambda_max: float = BIHARMONIC_LAMBDA_MAX):
    """Eigenvalues λ (0 < Re λ < lambda_max, Im λ >= 0) of the clamped wedge of angle θ.

    Roots of ``D(λ)`` (module docstring) by Newton's method (closed-form derivative) from a
    grid of complex starting points, all angles at once, deduplicated and sorted by real part.
    Results are cached by angle and bound.

    Parameters
    ----------
    theta : float or (k,) float
    lambda_max : float or (k,) float

    Returns
    -------
    (p,) complex, or a list of them for array input
    """
    scalar = np.ndim(theta) == 0
    thetas = np.atleast_1d(np.asarray(theta, dtype=float))
    bounds = np.broadcast_to(np.asarray(lambda_max, dtype=float), thetas.shape)
    keys = [(round(float(t), 12), float(b)) for t, b in zip(thetas, bounds)]
    todo = sorted({k for k in keys if k not in _EIGENVALUE_CACHE})
    if todo:
        if len(_EIGENVALUE_CACHE) + len(todo) > _EIGENVALUE_CACHE_SIZE:
            _EIGENVALUE_CACHE.clear()
        found = _newton_roots(np.array([k[0] for k in todo]), np.array([k[1] for k in todo]))
        _EIGENVALUE_CACHE.update(zip(todo, found))
    out = [_EIGENVALUE_CACHE[k].copy() for k in keys]
    return out[0] if scalar else out


def _newton_roots(thetas, bounds):
    """Roots for (k,) angles and (k,) bounds: list of (p,) complex (see the caller)."""
    top = float(bounds.max(initial=0.0))
    # roots are spaced ~π/θ apart along the real axis with |Im| < ~2: a grid finer than that
    re = np.arange(0.02, top + 0.6, 0.15)
    im = np.linspace(0.0, 2.4, 9)
    start = (re[:, None] + 1j * im[None, :]).ravel()
    lam = np.tile(start, (len(thetas), 1)).ravel()
    th = np.repeat(thetas, len(start))
    active = np.arange(len(lam))
    with np.errstate(all="ignore"):
        for _ in range(40):
            _, step = _det_newton_step(lam[active], th[active])
            step = np.nan_to_num(step)
            big = np.abs(step) > 0.5
            step = np.where(big, 0.5 * step / np.where(big, np.abs(step), 1), step)
            lam[active] -= step
            # converged points stay where they are (further steps would be below rounding)
            active = active[np.abs(step) > 1e-15 * (1.0 + np.abs(lam[active]))]
            if not active.size:
                break
        residual = np.abs(_det(lam, th))
    lam, residual = lam.reshape(len(thetas), -1), residual.reshape(len(thetas), -1)
    out = []
    for values, res, bound in zip(lam, residual, bounds):
        ok = (res < 1e-9) & (values.real > 1e-3) & (values.real < bound) & (values.imag > -1e-9)
        values = values[ok]
        values = np.where(np.abs(values.imag) < 1e-9, values.real + 0j, values)
        # candidates that agree to 1e-7 are one root (a few distinct ones are left to compare)
        _, first = np.unique(np.round(values.real, 7) + 1j * np.round(values.imag, 7), return_index=True)
        roots: list[complex] = []
        for value in sorted(values[first], key=lambda z: (round(z.real, 6), z.imag)):
            if all(abs(value - r) > 1e-6 for r in roots):
                roots.append(complex(value))
        out.append(np.array(roots, dtype=complex))
    return out


def _mode_coefficients(lam, theta):
    """(A, B) of the normalised mode: null vector of [[F_A, F_B], [F_A', F_B']] at θ, scaled so
    that max |A F_A + B F_B| over [0, θ] is 1."""
    (A, A1, _), (B, B1, _) = _fab(lam, theta)
    # pick the better-conditioned row
    coeffs = (B, -A) if abs(A) + abs(B) >= abs(A1) + abs(B1) else (B1, -A1)
    phi = np.linspace(0, theta, 64)
    (FA, _, _), (FB, _, _) = _fab(lam, phi)
    F = coeffs[0] * FA + coeffs[1] * FB
    scale = F[np.argmax(np.abs(F))]
    return coeffs[0] / scale, coeffs[1] / scale


__all__ = ["BIHARMONIC_LAMBDA_MAX", "HARMONIC_NU_MAX", "clamped_wedge_eigenvalues"]
