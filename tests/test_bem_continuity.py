"""The BEM coordinates depend continuously on the cage: no vertex angle switches the function set.

A pentagon whose apex angle θ is set exactly (the apex moves along the bisector of its fixed
neighbours) is swept through every angle where the vertex function set used to switch: σ from
30° (``coords.singular.policy.bem_sigma_weight``), the biharmonic mode bounds at bends |θ - π| of 20°,
30° and 60° and the former straight-vertex tolerance (2.865°), the harmonic S_θ band (20°), its
mode bound at 60° and its near-integer exponents (ν = kπ/θ within 0.03 of 2 or 3).  Across each
one (θ0 ± 0.001°) α and β must change no more than twice as much as over the same 0.002° step
beside it (θ0 + 0.001° -> θ0 + 0.003°).  For a continuous dependence the ratio is near 1
(measured 1.0-1.02); with the stepped rules it was 4-260 at 30°, 120°, 150°, 160°, 200°, 210°
and 240° (biharmonic) and 39-66 at 88.67° and 91.37° (harmonic), e.g. 8.1e-5 against 4.4e-7 for
α at 30°.

The functions fade in and out over narrow bands next to those angles, on the side where the
stepped rule attached nothing, so the same 0.002° step in the middle of each band (where the
fade is steepest) must not change the coordinates more than twice as much as beside the band
either (measured 0.35-1.37; σ faded over 0.25° instead of 1° gave 2.4 and 3.6).
"""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords.bem.consistent import FADE_BEND, INTEGER_FADE, INTEGER_TOL
from coords.singular import BEM_SIGMA_FADE, BEM_SIGMA_MIN_ANGLE

#: fixed points inside the pentagon for every apex angle swept here
POINTS = np.array([[0.75, 0.0], [0.8, 0.3], [1.2, -0.5], [0.9, -0.3], [1.0, 0.6], [1.4, 0.0]])
STEP = 0.001  # degrees
#: largest ratio of the change across a former threshold to the change beside it
RATIO = 2.0

STRAIGHT = np.degrees(0.05)
BIHARMONIC = [30.0, 120.0, 150.0, 160.0, 180.0 - STRAIGHT, 180.0 + STRAIGHT, 200.0, 210.0, 240.0]
HARMONIC = [180 / 2.03, 180 / 1.97, 120.0, 160.0, 180.0 - STRAIGHT, 180.0 + STRAIGHT, 200.0,
            240.0, 720 / 2.97, 540 / 2.03, 540 / 1.97]

#: (scheme, former threshold θ0, middle of its fade band), degrees
_BEND, _SIGMA = np.degrees(FADE_BEND), np.degrees(BEM_SIGMA_FADE)
_NU = INTEGER_TOL - INTEGER_FADE / 2  # |ν - n| in the middle of the near-integer fade
FADES = ([("biharmonic_bem", np.degrees(BEM_SIGMA_MIN_ANGLE), np.degrees(BEM_SIGMA_MIN_ANGLE) - _SIGMA / 2)]
         + [("biharmonic_bem", 180.0 + sign * bend, 180.0 + sign * (bend - _BEND / 2))
            for bend in (20.0, 30.0, 60.0) for sign in (-1, 1)]
         + [("harmonic_bem", 120.0, 120.0 + _BEND / 2), ("harmonic_bem", 240.0, 240.0 - _BEND / 2)]
         + [("harmonic_bem", k * 180.0 / (n + sign * INTEGER_TOL), k * 180.0 / (n + sign * _NU))
            for k, n, sign in ((1, 2, 1), (1, 2, -1), (4, 3, -1), (3, 2, 1), (3, 2, -1))])


def pentagon(theta_deg: float) -> np.ndarray:
    """(5, 2) counter-clockwise pentagon whose vertex 0 has interior angle ``theta_deg``."""
    x = -0.5 / np.tan(np.radians(theta_deg) / 2)
    return np.array([[x, 0.0], [0.0, -0.5], [1.5, -1.0], [1.5, 1.0], [0.0, 0.5]])


def values(theta_deg: float, scheme: str) -> list:
    res = coords.make(scheme, pentagon(theta_deg))(POINTS)
    return [res.alpha] if res.beta is None else [res.alpha, res.beta]


@pytest.mark.parametrize("scheme,theta0", [("biharmonic_bem", t) for t in BIHARMONIC]
                         + [("harmonic_bem", t) for t in HARMONIC])
def test_coordinates_are_continuous_across_former_thresholds(scheme, theta0):
    before, after, beside = (values(theta0 + k * STEP, scheme) for k in (-1, 1, 3))
    for name, a, b, c in zip(("alpha", "beta"), before, after, beside):
        across, next_to = np.abs(b - a).max(), np.abs(c - b).max()
        assert across <= RATIO * next_to, (name, across, next_to)


@pytest.mark.parametrize("scheme,theta0,middle", FADES)
def test_coordinates_change_gradually_inside_the_fades(scheme, theta0, middle):
    away = np.sign(theta0 - middle)  # beside the band: on the other side of θ0
    inside = [values(middle + k * STEP, scheme) for k in (-1, 1)]
    beside = [values(theta0 + k * away * STEP, scheme) for k in (1, 3)]
    for name, a, b, c, d in zip(("alpha", "beta"), *inside, *beside):
        within, next_to = np.abs(b - a).max(), np.abs(d - c).max()
        assert within <= RATIO * next_to, (name, within, next_to)
