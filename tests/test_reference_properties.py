"""Every registered scheme against an independent solution of its own problem.

The contract tests (``test_contract.py``) check invariants — partition of unity, linear
precision, Lagrange, edge interpolation — that a scheme with wrong values can keep: mean value
α with β = 0 passes them all posing as ``biharmonic_bem`` (α off by 0.25-0.56 on the six
polygons of ``python tests/test_reference_properties.py``), and so does mean value α plus a
term orthogonal to the invariants posing as ``harmonic_bem`` (off by 0.77-1.15), or
``biharmonic_bem`` with α changed by 5% (``tests/wrong_schemes.py``).  Here, for every name
in ``coords.available()`` (parametrised, so a newly registered scheme is included and fails
until it gets an entry in :data:`CHECKS`), α and β are compared column by column, on random
simple polygons (2-opt untangled, mostly neither convex nor star-shaped), with a solution of
the same problem by a different method (``tests/references.py``):

==================  ==========================================================================
scheme              reference
==================  ==========================================================================
biharmonic_bem      Morley clamped plate (``coords.compare.reference.clamped_plate_reference``)
biharmonic_fem      the same (mixed P1 method against the Morley element)
biharmonic_plate    ``biharmonic_bem`` (the Morley reference *is* this scheme at its defaults)
harmonic_bem        graded P2 (``coords.compare.reference.harmonic_reference``)
harmonic_fem        the same (P1 against P2)
mean_value          ``igl.mvc``
green               adaptive quadrature of the boundary integrals (``scipy.integrate.quad_vec``)
hermite_mean_value  Gauss-Legendre quadrature over the ray directions θ
harmonic_lightning  graded P2, to the P2's own bound (1e-4)
biharmonic_lightning Morley clamped plate, to the plate's own bound
bbw                 bounded least squares on the scheme's mesh (``lsq_linear``, BVLS) + energy
igl_biharmonic      the Crouzeix-Raviart system re-assembled and solved with ``spsolve``
==================  ==========================================================================

Each tolerance is the documented accuracy of the scheme plus the measured accuracy of its
reference (the reference's own error estimate is checked too).  ``python
tests/test_reference_properties.py`` prints the measured errors of every scheme (and of the
wrong schemes) on six random polygons (5-8 vertices, seeds 0-5); ``pytest -s`` prints them for
the property test's examples.  Accuracy on large cages and near the
boundary is the business of ``test_bem_accuracy.py``; this file is one small but discriminating
check per scheme.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import igl
import numpy as np
import pytest
from hypothesis import Phase, given, settings

import coords
import references as ref
import wrong_schemes
from conftest import interior_points
from polygons import first_well_shaped, general_polygons

# ---------------------------------------------------------------------------- tolerances
#: The Morley reference at level 0 (area / 2000, graded, σ subtracted): its error estimate,
#: α and β/diameter at >= 2% of the diameter, is at most 6.2e-3 on cages of 6-40 vertices
#: (``python -m experiments.reference_accuracy --level 0 --kind plate``, coords/compare/reference.py).
PLATE_REFERENCE_ERROR = 6.2e-3
#: biharmonic_bem's α at >= 2%: the target is 5e-3 (``ALPHA_BOUNDS`` in tests/test_bem_accuracy.py,
#: met there against lightning on six random 5-8-gons, at most 3.6e-3); 6e-3 is the bound the
#: Morley comparison on random 6-40-gons measured before that test was replaced, and a sample,
#: not a bound (a random 17-gon is 6.3e-3 off against two references, docs/bem_accuracy.md);
#: β / diameter 2e-3 (``BETA_BOUNDS``).
#: biharmonic_fem and biharmonic_plate at their default meshes (level 0) are held to the same.
#: Measured α / β (``python tests/test_reference_properties.py``, six polygons): bem 3.7e-4 to
#: 5.0e-3 / up to 2.7e-4, fem 4.8e-4 to 2.1e-3 / up to 1.7e-4, plate against the BEM the same
#: as bem (the Morley reference is the plate scheme at its defaults); reference estimates 3.2e-4
#: to 3.4e-3.
BIHARMONIC_ALPHA = 6e-3
BIHARMONIC_BETA = 2e-3
#: graded P2 at level 0: estimate 1.1e-5 to 3.6e-5 on the six polygons of ``python
#: tests/test_reference_properties.py`` (at most 4.4e-5 on other 5-9-gons); 1e-4 leaves room.
P2_REFERENCE_ERROR = 1e-4
#: harmonic_bem and harmonic_fem against a converged reference at >= 2%: 5e-3 (``ALPHA_BOUNDS``
#: of tests/test_bem_accuracy.py; measured there 8.3e-5 and 1.4e-3; here 7.5e-6 to 1.5e-4 and
#: 4.8e-4 to 1.2e-3).
HARMONIC_ALPHA = 5e-3
#: two closed forms: rounding (tests/test_mean_value.py holds them to the same).
MEAN_VALUE = 1e-12
#: quad_vec is asked for 1e-13 absolute per edge integral; measured up to 2.2e-16 (α) and
#: 9.2e-17 (β / diameter) from the closed forms (``python tests/test_reference_properties.py``).
GREEN = 1e-11
#: the θ-quadrature (64 nodes x 16 panels between consecutive vertex directions) against itself
#: at 48 x 8 (its error estimate, checked): at most 2.4e-11 on the polygons of ``python
#: tests/test_reference_properties.py`` (24 x 4 was 5e-8 off on a pentagon); the scheme's own
#: error is 5.6e-16 at its default order (coords/schemes/hermite_mean_value.py).
HERMITE_MEAN_VALUE_REFERENCE = 1e-10
#: the scheme against that reference: 10x the reference's bound (the scheme's own error is 5.6e-16)
HERMITE_MEAN_VALUE = 1e-9
#: libigl's active set stops when successive iterates differ by less than 1e-7
#: (coords/fem/solve.py, _bbw_kkt_residual); measured 1.9e-15 to 8.3e-15 from BVLS (``python
#: tests/test_reference_properties.py``).
BBW = 1e-7
#: rounding of the bilaplacian solves: the scheme's documented tolerance (coords/schemes/
#: igl_biharmonic.py); measured 2.3e-12 to 5.6e-11 from the re-assembled system (``python
#: tests/test_reference_properties.py``).
WANG = 1e-8
#: The lightning schemes' own error is their boundary residual, ≤ 1e-6 at the options below
#: (docs/lightning.md); held to their reference's bound plus that.
LIGHTNING = 1e-6
#: Bounded fits for the property test (cost: seconds per polygon); a fit stopped short of tol
#: is accepted with a warning, and held to LIGHTNING above.
LIGHTNING_OPTIONS = {"max_columns": 1500, "not_converged": "warn"}
#: BBW are evaluated on a small mesh (area / 200, about 190 vertices) for the dense BVLS solve.
BBW_AREA_FRACTION = 200


# ---------------------------------------------------------------------------- points
def reference_points(cage: coords.Cage) -> np.ndarray:
    """Up to 40 random points at least 4% of the diameter inside (2% for thin polygons): the
    finite-element references' errors are stated at >= 2%."""
    for margin in (0.04, 0.02):
        pts = interior_points(cage, 40, seed=0, margin=margin * cage.diameter)
        if len(pts) >= 10:
            return np.ascontiguousarray(pts)
    raise AssertionError(f"fewer than 10 points 2% inside the cage {cage.vertices.tolist()}")


def _column_errors(name, got, want, scale=1.0) -> np.ndarray:
    """(m,) max |got - want| / scale per column."""
    assert got is not None, f"{name}: the scheme has no values to compare"
    assert got.shape == want.shape, (name, got.shape, want.shape)
    return np.abs(got - want).max(axis=0) / scale


def _compare(scheme, points, alpha, beta, alpha_tol, beta_tol, what) -> dict:
    """Column-wise comparison; raises AssertionError naming the scheme and the worst column."""
    res = scheme(points)
    errors = {"alpha": _column_errors("alpha", res.alpha, alpha)}
    if beta is not None:
        assert scheme.hermite and res.beta is not None, \
            f"{scheme.name}: the reference has β ({what}) but the scheme does not"
        errors["beta"] = _column_errors("beta", res.beta, beta, scheme.cage.diameter)
    for key, tol in (("alpha", alpha_tol), ("beta", beta_tol)):
        if key in errors:
            worst = int(np.argmax(errors[key]))
            assert errors[key][worst] <= tol, (
                f"{scheme.name}: column {worst} of {key} is {errors[key][worst]:.3g} from {what} "
                f"(tolerance {tol:.3g}; every column: {np.array2string(errors[key], precision=2)})")
    return {key: float(e.max()) for key, e in errors.items()}


# ---------------------------------------------------------------------------- the checks
def check_against_clamped_plate(scheme, points) -> dict:
    """α, β against the Morley clamped plate at level 0 (for biharmonic_bem, biharmonic_fem)."""
    reference = ref.plate_reference(scheme.cage, points)
    assert reference.error <= PLATE_REFERENCE_ERROR, ("reference not converged", reference.error)
    out = _compare(scheme, points, reference.alpha, reference.beta,
                   BIHARMONIC_ALPHA + PLATE_REFERENCE_ERROR, BIHARMONIC_BETA + PLATE_REFERENCE_ERROR,
                   "the Morley clamped plate")
    return out | {"reference estimate": reference.error}


def check_against_biharmonic_bem(scheme, points) -> dict:
    """α, β against biharmonic_bem (for biharmonic_plate: the Morley reference is the scheme
    itself at its defaults)."""
    alpha, beta = ref.scheme_values("biharmonic_bem", scheme.cage, points)
    return _compare(scheme, points, alpha, beta, BIHARMONIC_ALPHA + PLATE_REFERENCE_ERROR,
                    BIHARMONIC_BETA + PLATE_REFERENCE_ERROR, "biharmonic_bem")


def check_against_p2(scheme, points) -> dict:
    """α against graded P2 harmonic coordinates at level 0 (harmonic_bem, harmonic_fem)."""
    reference = ref.harmonic_p2_reference(scheme.cage, points)
    assert reference.error <= P2_REFERENCE_ERROR, ("reference not converged", reference.error)
    out = _compare(scheme, points, reference.alpha, None, HARMONIC_ALPHA + P2_REFERENCE_ERROR,
                   None, "graded P2 harmonic coordinates")
    return out | {"reference estimate": reference.error}


def check_lightning_against_clamped_plate(scheme, points) -> dict:
    """biharmonic_lightning against the Morley plate: within the plate's error bound plus the
    lightning's."""
    reference = ref.plate_reference(scheme.cage, points)
    assert reference.error <= PLATE_REFERENCE_ERROR, ("reference not converged", reference.error)
    tol = PLATE_REFERENCE_ERROR + LIGHTNING
    out = _compare(scheme, points, reference.alpha, reference.beta, tol, tol,
                   "the Morley clamped plate")
    return out | {"reference estimate": reference.error, "residual": scheme.residual}


def check_lightning_against_p2(scheme, points) -> dict:
    """harmonic_lightning against graded P2: within the P2 reference's bound plus the
    lightning's (the P2 bound is 50x tighter than the BEM's and FEM's tolerance)."""
    reference = ref.harmonic_p2_reference(scheme.cage, points)
    assert reference.error <= P2_REFERENCE_ERROR, ("reference not converged", reference.error)
    out = _compare(scheme, points, reference.alpha, None, P2_REFERENCE_ERROR + LIGHTNING, None,
                   "graded P2 harmonic coordinates")
    return out | {"reference estimate": reference.error, "residual": scheme.residual}


def check_against_igl_mvc(scheme, points) -> dict:
    """α against libigl's mean value coordinates (``coords/schemes/mean_value.py`` is its own
    closed form, no libigl; the points are far from igl.mvc's 7e-6 snapping band)."""
    assert scheme.cage.boundary_distance(points).min() > 1e-4 * scheme.cage.diameter
    alpha = igl.mvc(points, np.ascontiguousarray(scheme.cage.vertices))
    return _compare(scheme, points, alpha, None, MEAN_VALUE, None, "igl.mvc")


def check_against_green_quadrature(scheme, points) -> dict:
    alpha, beta = ref.green_quadrature(scheme.cage, points)
    return _compare(scheme, points, alpha, beta, GREEN, GREEN, "quadrature of the Green integrals")


def check_against_direction_quadrature(scheme, points) -> dict:
    alpha, beta = ref.hermite_mean_value_by_directions(scheme.cage, points)
    coarse = ref.hermite_mean_value_by_directions(scheme.cage, points, nodes=48, splits=8)
    estimate = max(np.abs(alpha - coarse[0]).max(), np.abs(beta - coarse[1]).max() / scheme.cage.diameter)
    assert estimate <= HERMITE_MEAN_VALUE_REFERENCE, ("reference not converged", estimate)
    return {"reference estimate": estimate} | _compare(scheme, points, alpha, beta, HERMITE_MEAN_VALUE, HERMITE_MEAN_VALUE,
                    "the θ-integrals of Dyken and Floater")


def _mesh_vertices(scheme):
    """The scheme's mesh (its discrete problem lives there) and its interior vertices in the
    caller's units."""
    mesh = getattr(scheme, "mesh", None)
    assert mesh is not None, f"{scheme.name}: a mesh-based reference needs the scheme's mesh"
    return mesh, mesh.vertices * scheme.scale + scheme.center


def check_bbw_against_bounded_least_squares(scheme, points) -> dict:
    """At the mesh vertices: the normalised minimiser from BVLS, and its energy is at least the
    unconstrained biharmonic minimiser's (the bounds only add constraints)."""
    mesh, world = _mesh_vertices(scheme)
    w, energy = ref.bbw_by_bounded_least_squares(mesh.vertices, mesh.triangles, mesh.boundary,
                                                 mesh.boundary_hats)
    free = ref.unconstrained_biharmonic_energy(mesh.vertices, mesh.triangles, mesh.boundary,
                                               mesh.boundary_hats)
    # bounded minimum ≥ the free one, up to the solves' rounding
    assert (energy >= free * (1 - 1e-9)).all(), ("bounded energy below the unconstrained", energy, free)
    rows = mesh.interior
    return _compare(scheme, world[rows], w[rows], None, BBW, None, "BVLS on the same mesh")


def check_against_crouzeix_raviart_solve(scheme, points) -> dict:
    mesh, world = _mesh_vertices(scheme)
    w = ref.wang_point_handles(mesh.vertices, mesh.triangles, mesh.cage_vertex_rows)
    inside = np.flatnonzero(scheme.cage.contains(world, boundary=False))
    return _compare(scheme, world[inside], w[inside], None, WANG, None,
                    "the re-assembled Crouzeix-Raviart system")


@dataclass(frozen=True)
class Check:
    """How to build the scheme for its check (options from the cage) and the check itself."""

    run: Callable[[coords.Scheme, np.ndarray], dict]
    options: Callable[[coords.Cage], dict] = lambda cage: {}


#: scheme name -> its reference check.  A registered scheme without an entry fails
#: test_every_scheme_has_a_reference_check.
CHECKS = {
    "biharmonic_bem": Check(check_against_clamped_plate),
    "biharmonic_fem": Check(check_against_clamped_plate),
    "biharmonic_plate": Check(check_against_biharmonic_bem),
    "harmonic_bem": Check(check_against_p2),
    "harmonic_fem": Check(check_against_p2),
    "harmonic_lightning": Check(check_lightning_against_p2, lambda cage: LIGHTNING_OPTIONS),
    "biharmonic_lightning": Check(check_lightning_against_clamped_plate,
                                  lambda cage: LIGHTNING_OPTIONS),
    "mean_value": Check(check_against_igl_mvc),
    "green": Check(check_against_green_quadrature),
    "hermite_mean_value": Check(check_against_direction_quadrature),
    "bbw": Check(check_bbw_against_bounded_least_squares,
                 lambda cage: {"max_triangle_area": cage.area / BBW_AREA_FRACTION / cage.diameter**2}),
    "igl_biharmonic": Check(check_against_crouzeix_raviart_solve),
}


def check_for(name: str) -> Check:
    """The check of ``name`` (a wrong scheme gets the check of the scheme it poses as)."""
    key = getattr(coords.scheme_class(name), "poses_as", name)
    if key not in CHECKS:
        pytest.fail(f"scheme {name!r} has no reference check: add an independent solution of its "
                    f"problem to CHECKS in tests/test_reference_properties.py")
    return CHECKS[key]


def run_check(name: str, vertices) -> dict:
    cage = coords.Cage(vertices)
    check = check_for(name)
    scheme = coords.make(name, cage, **check.options(cage))
    return check.run(scheme, reference_points(cage))


SCHEMES = coords.available()
#: their fits take 10-60 s on these polygons: marked slow
LIGHTNING_SCHEMES = ("harmonic_lightning", "biharmonic_lightning")
#: few, derandomized examples (the profile of conftest.py); no shrinking: a polygon is drawn
#: from a seed, so shrinking would only redo the references on other random polygons
PROPERTY = settings(max_examples=3, phases=[Phase.explicit, Phase.reuse, Phase.generate])


# ---------------------------------------------------------------------------- the tests
@pytest.mark.parametrize("name", SCHEMES)
def test_every_scheme_has_a_reference_check(name):
    check_for(name)


def test_a_scheme_without_a_reference_check_fails(monkeypatch):
    monkeypatch.delitem(CHECKS, "green")
    with pytest.raises(pytest.fail.Exception, match="'green' has no reference check: add"):
        check_for("green")


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in LIGHTNING_SCHEMES
                                  else n for n in SCHEMES])
@PROPERTY
@given(vertices=general_polygons(5, 8))
def test_matches_an_independent_solution(name, vertices):
    """α (and β) of the scheme at its defaults against its reference, column by column."""
    print(name, run_check(name, vertices))


# ---------------------------------------------------------------------------- tests of the tests
#: a fixed random non-convex hexagon, for the direct tests of the checks
HEXAGON = first_well_shaped(0, 6, 0.02, 8.0)


@pytest.mark.parametrize("cls", wrong_schemes.CLASSES, ids=lambda c: c.name)
def test_the_checks_reject_the_wrong_schemes(cls):
    """The check of the scheme a wrong one poses as raises on it (also on a 5% error of α), and
    passes the real one on the same polygon (so it does not fail for another reason)."""
    check = CHECKS[cls.poses_as]
    cage = coords.Cage(HEXAGON)
    points = reference_points(cage)
    check.run(coords.make(cls.poses_as, cage), points)
    with pytest.raises(AssertionError, match=f"{cls.name}: column .* from"):
        check.run(cls(cage), points)


@pytest.mark.parametrize("cls", wrong_schemes.CLASSES, ids=lambda c: c.name)
def test_the_wrong_schemes_keep_the_invariants(cls):
    """Why the reference checks are needed: partition of unity, linear precision and Lagrange
    hold for the wrong schemes to rounding (the contract's own checks; the full contract is run
    on them in test_a_run_with_the_wrong_schemes_registered)."""
    for seed, m in [(0, 6), (3, 9)]:
        cage = coords.Cage(first_well_shaped(seed, m, 0.02, 8.0))
        scheme = cls(cage)
        pts = interior_points(cage, 200, seed=1)
        res = scheme(pts)
        recon = res.alpha @ cage.vertices + (0 if res.beta is None else res.beta @ cage.normals)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= cls.tolerance
        assert np.abs(recon - pts).max() <= cls.tolerance * cage.diameter
        assert np.abs(scheme(cage.vertices).alpha - np.eye(m)).max() <= cls.tolerance


def test_wrong_harmonic_needs_four_vertices():
    with pytest.raises(ValueError, match="needs at least 4 vertices, got 3"):
        wrong_schemes.WrongHarmonic([[0, 0], [1, 0], [0, 1]])


def _pytest(*args) -> subprocess.CompletedProcess:
    env = dict(os.environ, COORDS_TEST_WRONG_SCHEMES="1", OMP_NUM_THREADS="1")
    root = Path(__file__).resolve().parents[1]
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
                          cwd=root, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("COORDS_TEST_WRONG_SCHEMES") == "1",
                    reason="already inside the run with the wrong schemes")
def test_a_run_with_the_wrong_schemes_registered():
    """With ``COORDS_TEST_WRONG_SCHEMES=1`` (tests/conftest.py registers them) the property test
    fails on every wrong scheme, while the generic contract tests pass on them (all but the
    pinned promise table, which fails any scheme without a row: the wrong schemes have none)."""
    names = " or ".join(wrong_schemes.NAMES)
    run = _pytest("tests/test_reference_properties.py", "-k",
                  f"test_matches_an_independent_solution and ({names})")
    out = run.stdout + run.stderr
    assert run.returncode == 1, out
    for name in wrong_schemes.NAMES:
        assert f"FAILED tests/test_reference_properties.py::test_matches_an_independent_solution[{name}]" in out, out
    assert f"{len(wrong_schemes.NAMES)} failed" in out, out
    contract = _pytest("tests/test_contract.py", "-k", f"({names}) and not pinned")
    assert contract.returncode == 0 and " passed" in contract.stdout, contract.stdout + contract.stderr


# ---------------------------------------------------------------------------- measurements
def main() -> None:
    """Print every check's measured errors (and its reference's error estimate) on a few
    random polygons: the numbers behind the tolerances above."""
    wrong_schemes.register_all()
    for seed, m in [(0, 6), (1, 8), (2, 5), (3, 7), (4, 7), (5, 6)]:
        vertices = first_well_shaped(seed, m, 0.02, 8.0)
        print(f"seed {seed}, {m} vertices")
        for name in coords.available():
            try:
                print(f"  {name:20s}", {k: f"{v:.2g}" for k, v in run_check(name, vertices).items()})
            except AssertionError as error:
                print(f"  {name:20s} FAILS: {str(error)[:150]}")


if __name__ == "__main__":
    main()
