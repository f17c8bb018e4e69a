"""Where the point-to-point view puts its control points: the shape's principal axis and
the deepest point of its cross-sections there (:func:`default_control_points`), or the points
given on the command line (:func:`parse_points`).

Default control points: three points along the shape's principal axis (largest second moment
of area), at the area quantiles ``AXIS_QUANTILES`` (1/8, 1/2, 7/8) along it, each the point of
the shape's cross-section there that lies farthest from the boundary.  For the built-in
rectangle this gives (0.5, 0.5), (2, 0.5) and (3.5, 0.5).
"""

from __future__ import annotations

import numpy as np

import coords
import coords.p2p as p2p
from coords.geometry import area_centroid, signed_area

#: Area quantiles along the principal axis of the default control points.
AXIS_QUANTILES = (0.125, 0.5, 0.875)
#: The principal axis is taken as the x axis when the two second moments of area agree to this
#: relative tolerance (squares, regular stars, the flower: every direction is principal).
ISOTROPY_TOLERANCE = 1e-6


def _second_moments(vertices):
    """Area, centroid and the (2, 2) central second moments of area / area of a polygon."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    a = x * yn - xn * y
    area = signed_area(vertices)  # signed: the ratios below do not depend on the orientation
    cx, cy = area_centroid(vertices, area)
    sxx = ((x * x + x * xn + xn * xn) * a).sum() / (12.0 * area) - cx * cx
    syy = ((y * y + y * yn + yn * yn) * a).sum() / (12.0 * area) - cy * cy
    sxy = ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * a).sum() / (24.0 * area) - cx * cy
    return abs(area), np.array([cx, cy]), np.array([[sxx, sxy], [sxy, syy]])


def principal_axis(cage: coords.Cage) -> np.ndarray:
    """Unit direction of largest second moment of the shape's area (the x axis when the
    moments are isotropic to ``ISOTROPY_TOLERANCE``), signed so that its larger component
    (x on a tie) is positive."""
    _, _, moments = _second_moments(cage.vertices)
    values, vectors = np.linalg.eigh(moments)
    if values[1] - values[0] <= ISOTROPY_TOLERANCE * max(abs(values[1]), 1e-300):
        return np.array([1.0, 0.0])
    u = vectors[:, 1]
    lead = 0 if abs(u[0]) >= abs(u[1]) - 1e-12 else 1
    return u if u[lead] > 0 else -u


def _crossings(vertices, u, s):
    """(len(s), m) sorted positions along w = u⊥ where the lines {x·u = s} cross the polygon
    (``inf`` pads rows with fewer crossings); a vertex on a line counts once (half-open rule)."""
    w = np.array([-u[1], u[0]])
    su, tw = vertices @ u, vertices @ w
    sa, sb = su, np.roll(su, -1)
    ta, tb = tw, np.roll(tw, -1)
    s = np.asarray(s, dtype=float)[:, None]
    crosses = (sa[None] > s) != (sb[None] > s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ta[None] + (s - sa[None]) / (sb - sa)[None] * (tb - ta)[None]
    return np.sort(np.where(crosses, t, np.inf), axis=1)


def _chords(crossings):
    """(n, k, 2) intervals [t0, t1] inside the polygon from sorted crossings (NaN padded)."""
    if crossings.shape[1] % 2:
        crossings = np.pad(crossings, ((0, 0), (0, 1)), constant_values=np.inf)
    lo, hi = crossings[:, 0::2], crossings[:, 1::2]
    valid = np.isfinite(lo) & np.isfinite(hi)
    return np.where(valid[..., None], np.stack([lo, hi], axis=-1), np.nan)


def default_control_points(cage: coords.Cage, quantiles=AXIS_QUANTILES, resolution: int = 2048,
                           samples: int = 64) -> np.ndarray:
    """Control points along the shape's principal axis (the rule of ``--points``' default).

    Let u be :func:`principal_axis` and A(s) the area of the part of the shape with x·u <= s.
    For each quantile q, the cross-section line x·u = s_q with A(s_q) = q A cuts the shape in
    one or more chords; the point is the one of these chords farthest from the boundary
    (sampled: ``2 samples - 1`` points per chord, its midpoint among them; on a plateau of
    equal distances, the plateau's middle sample).  Points of open
    chords lie strictly inside, also for non-convex shapes whose centroid or axis leaves the
    shape (the comb, the pants); for the rectangle the points are the chords' midpoints.

    Parameters
    ----------
    cage : Cage
    quantiles : sequence of float in (0, 1)
    resolution : int
        Slices of the numerical integration of A(s).
    samples : int
        Sample density along the chords.

    Returns
    -------
    (len(quantiles), 2) float
        Ordered along u.
    """
    v = cage.vertices
    u = principal_axis(cage)
    w = np.array([-u[1], u[0]])
    s0, s1 = (v @ u).min(), (v @ u).max()
    edges = np.linspace(s0, s1, resolution + 1)
    mids = 0.5 * (edges[:-1] + edges[1:])
    lengths = np.nansum(np.diff(_chords(_crossings(v, u, mids)), axis=-1)[..., 0], axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths * np.diff(edges))])
    s = np.interp(np.asarray(quantiles, dtype=float) * cumulative[-1], cumulative, edges)
    points = []
    fractions = np.linspace(0.0, 1.0, 2 * samples + 1)[1:-1]  # odd count: chord midpoints included
    for sk, chords in zip(s, _chords(_crossings(v, u, s))):
        chords = chords[np.isfinite(chords[:, 0])]
        t = (chords[:, :1] + fractions[None] * (chords[:, 1:] - chords[:, :1])).ravel()
        candidates = sk * u + t[:, None] * w
        distance = cage.boundary_distance(candidates)
        deepest = np.flatnonzero(distance >= distance.max() - 1e-9 * cage.diameter)
        points.append(candidates[deepest[len(deepest) // 2]])  # a plateau: its middle sample
    return p2p.control_points_array(cage, np.array(points))


def parse_points(text: str) -> np.ndarray:
    """``"x,y;x,y;..."`` -> (b, 2) float (spaces and a trailing ``;`` allowed).

    Raises
    ------
    ValueError
        Naming the first malformed pair.
    """
    pairs = [part.strip() for part in str(text).strip().rstrip(";").split(";")]
    if not pairs or pairs == [""]:
        raise ValueError(f"--points: expected 'x,y;x,y;...', got {text!r}")
    out = []
    for k, pair in enumerate(pairs):
        try:
            x, y = (float(c) for c in pair.split(","))
        except ValueError:
            raise ValueError(f"--points: pair {k} is {pair!r}, expected two numbers 'x,y' "
                             f"(points are separated by ';')") from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise ValueError(f"--points: pair {k} is {pair!r}, not finite")
        out.append((x, y))
    return np.array(out)


__all__ = ["AXIS_QUANTILES", "principal_axis", "default_control_points", "parse_points"]
