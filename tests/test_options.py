"""The option conventions of coords.options: one unit for resolution lengths (the cage diameter),
resolved defaults in ``params``, one name for iteration limits, one convergence policy
(coords.convergence), renamed options refused with their replacement named."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import coords
import coords.p2p as p2p
from coords import shapes
from coords.bem.scheme import DEFAULT_SUBEDGE_RADII, default_subedge_length
from coords.convergence import report
from coords.fem.scheme import DEFAULT_AREA_FRACTION
from coords.options import Derived, Option, resolve_options

#: Every scheme and p2p method with an iterative step, hence a ``not_converged`` option: the
#: active set of bbw (scheme and p2p weights), the adaptive lightning fits, ARAP's local/global
#: iterations, the thickness SQP.  Pinned: a new iterative method needs a row here.
ITERATIVE = {"bbw", "biharmonic_lightning", "harmonic_lightning", "arap", "bbw_lbs", "thickness"}


def declarations():
    """(kind, name, class) of every registered scheme and p2p method."""
    out = [("scheme", name, coords.scheme_class(name)) for name in coords.available()]
    return out + [("p2p method", name, p2p.method_class(name)) for name in p2p.available()]


# ---------------------------------------------------------------- the resolver
def test_resolver_resolves_derived_defaults_and_conditional_options():
    class Subject:
        size = 4

    declared = {
        "mode": Option("a", lambda v, n: v, "a or b"),
        "count": Option(Derived(lambda s, p: 2 * s.size, "twice the size"), lambda v, n: int(v), "n",
                        ("mode", ("a",))),
        "odd": Option(1, lambda v, n: v, "only for odd counts", ("count", lambda c: c % 2 == 1),
                      "odd counts"),
    }
    assert resolve_options(declared, {}, "thing", Subject()) == {"mode": "a", "count": 8}
    assert resolve_options(declared, {"count": 3}, "thing", Subject()) == {"mode": "a", "count": 3, "odd": 1}
    assert resolve_options(declared, {"mode": "b"}, "thing", Subject()) == {"mode": "b"}
    with pytest.raises(ValueError, match=r"count applies only to mode='a'; thing has mode='b', which "
                                         r"takes mode$"):
        resolve_options(declared, {"mode": "b", "count": 2}, "thing", Subject())
    with pytest.raises(ValueError, match=r"odd applies only to odd counts; thing has count=8, which "
                                         r"takes mode, count$"):
        resolve_options(declared, {"odd": 3}, "thing", Subject())
    with pytest.raises(ValueError, match=r"unknown option\(s\) 'size' for thing; allowed: mode "
                                         r"\(default 'a'\), count \(default <twice the size>\), odd"):
        resolve_options(declared, {"size": 1}, "thing", Subject())
    renamed = {"number": "use count", "total": lambda s: f"use count (here {s.size})"}
    with pytest.raises(ValueError, match=r"^option 'number' of thing was renamed: use count$"):
        resolve_options(declared, {"number": 1}, "thing", Subject(), renamed)
    with pytest.raises(ValueError, match=r"^option 'total' of thing was renamed: use count \(here 4\)$"):
        resolve_options(declared, {"total": 1}, "thing", Subject(), renamed)


# ---------------------------------------------------------------- names
@pytest.mark.parametrize("kind, name, cls", declarations(), ids=lambda v: v if isinstance(v, str) else "")
def test_option_names_follow_the_conventions(kind, name, cls):
    """Iteration limits are ``max_iterations``; nothing is called alpha (α are the coordinates);
    the iterative methods, and only they, take ``not_converged``; every renamed option is no
    longer declared and its message names a declared option."""
    names = set(cls.options)
    assert not {n for n in names if "iter" in n} - {"max_iterations"}, names
    assert "alpha" not in names and "beta" not in names
    assert ("not_converged" in names) == (name in ITERATIVE), names
    for old in cls.renamed_options:
        assert old not in names
    for old, hint in cls.renamed_options.items():
        text = hint if isinstance(hint, str) else hint(OnTheL())
        assert any(n in text for n in names), (old, text)


class OnTheL:
    """What a renamed option's message reads of the object being built: its cage."""

    cage = coords.Cage(shapes.l_shape())


# ---------------------------------------------------------------- units and resolved defaults
def test_resolution_lengths_are_relative_to_the_diameter():
    """The same relative options give the same discretisation at any scale: a BEM sub-edge is at
    most max_subedge_length x diameter, a mesh triangle at most max_triangle_area x diameter²."""
    base = shapes.l_shape()
    for scale in (1.0, 37.0):
        cage = coords.Cage(base * scale)
        bem = coords.make("harmonic_bem", cage, max_subedge_length=0.05)
        longest = bem.system.refined.edge_lengths.max() * bem.system.scale
        assert longest <= 0.05 * cage.diameter * (1 + 1e-12)
        assert bem.system.n == coords.make("harmonic_bem", base, max_subedge_length=0.05).system.n
        fem = coords.make("harmonic_fem", cage, max_triangle_area=2e-3, grading=0.0)
        tri = fem.mesh.vertices[fem.mesh.triangles] * fem.scale  # back in the cage's units
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        areas = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        assert areas.max() <= 2e-3 * cage.diameter**2 * (1 + 1e-9)
        assert len(fem.mesh.triangles) == len(coords.make("harmonic_fem", base, max_triangle_area=2e-3,
                                                          grading=0.0).mesh.triangles)


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star"])
def test_derived_defaults_are_the_documented_rules(cage_name):
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    bem = coords.make("biharmonic_bem", cage)
    assert bem.params["max_subedge_length"] == DEFAULT_SUBEDGE_RADII * cage.radius / cage.diameter
    fem = coords.make("harmonic_fem", cage)
    assert fem.params["max_triangle_area"] == cage.area * DEFAULT_AREA_FRACTION / cage.diameter**2
    if cage_name == "square":  # radius = diameter / 2
        assert bem.params["max_subedge_length"] == pytest.approx(0.03, rel=1e-15)
        assert fem.params["max_triangle_area"] == pytest.approx(1 / 4000, rel=1e-15)


def test_the_default_sub_edges_do_not_change_when_the_cage_is_rotated():
    """The bounding-box diameter changes under rotation, the radius does not: the default
    max_subedge_length (0.06 radius / diameter) changes with it so that the sub-edges stay."""
    cage = coords.Cage(shapes.l_shape())
    turn = np.array([[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]])
    rotated = coords.Cage(cage.vertices @ turn.T)
    a, b = coords.make("biharmonic_bem", cage), coords.make("biharmonic_bem", rotated)
    assert abs(rotated.diameter / cage.diameter - 1) > 0.05
    assert a.params["max_subedge_length"] != b.params["max_subedge_length"]
    assert a.system.n == b.system.n
    assert np.abs(a.system.tpar - b.system.tpar).max() < 1e-12


def test_params_of_a_formulation_hold_only_its_options():
    consistent = coords.make("biharmonic_bem", shapes.square())
    paper = coords.make("biharmonic_bem", shapes.square(), formulation="paper")
    assert list(consistent.params) == ["formulation", "max_subedge_length", "gap_factor",
                                       "min_subedges_per_edge", "corner_modes", "filter_cutoff",
                                       "collocation"]
    assert paper.params == {"formulation": "paper", "virtual_vertices_per_edge": 3, "collocation": 1}
    assert repr(paper) == ("BiharmonicBEM(Cage(m=4, ccw, area=1), formulation='paper', "
                           "virtual_vertices_per_edge=3, collocation=1)")


def test_min_subedges_is_a_lower_bound_and_virtual_vertices_exact():
    """min_subedges_per_edge: at least that many sub-edges on every edge (more where the lengths
    ask); virtual_vertices_per_edge: exactly that many virtual vertices on every edge."""
    cage = coords.Cage(shapes.l_shape())
    at_least = coords.make("harmonic_bem", cage, min_subedges_per_edge=5)
    counts = np.diff(at_least.system.edge_first)
    assert counts.min() >= 5 and counts.max() > 5
    exact = coords.make("harmonic_bem", cage, formulation="paper", virtual_vertices_per_edge=4)
    assert (np.diff(exact.system.edge_first) == 5).all()


@pytest.mark.parametrize("method", ["thickness", "vhm", "bbw_lbs"])
def test_p2p_params_show_the_resolved_defaults(method):
    cage = coords.Cage(shapes.l_shape())
    points = [[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]]
    deformer = p2p.make(method, cage, points, **({"vertices": 300} if method == "bbw_lbs" else {}))
    assert None not in deformer.params.values()
    if method != "bbw_lbs":
        assert deformer.params["samples"] == 4 * cage.m and "samples=24" in repr(deformer)
    else:
        assert deformer.params["refit_rounds"] == 10 and "scales" not in deformer.params
        hand = p2p.make(method, cage, points, vertices=300, rotations=[0.0, 0.1, 0.2])
        assert hand.params["scales"] == (1.0, 1.0, 1.0) and "refit_rounds" not in hand.params
        assert deformer.with_rotations([0.0, 0.1, 0.2]).params == hand.params


# ---------------------------------------------------------------- renamed options
@pytest.mark.parametrize("options, match", [
    ({"virtual_vertices": 1}, r"option 'virtual_vertices' of scheme 'biharmonic_bem' was renamed: "
                              r"formulation='paper' takes virtual_vertices_per_edge \(exactly that many per "
                              r"edge\), formulation='consistent' min_subedges_per_edge \(at least that many "
                              r"sub-edges per edge: virtual_vertices \+ 1\)"),
    ({"formulation": "paper", "virtual_vertices": 3}, r"option 'virtual_vertices' .* was renamed"),
    ({"subedge_length": 0.06}, r"option 'subedge_length' of scheme 'biharmonic_bem' was renamed: use "
                               r"max_subedge_length, relative to the cage diameter instead of the radius "
                               r"\(subedge_length=s is max_subedge_length=s\*0.506897 for this cage"),
])
def test_renamed_bem_options_name_their_replacement(options, match):
    with pytest.raises(ValueError, match=match):
        coords.make("biharmonic_bem", shapes.l_shape(), **options)


def test_the_renamed_conversion_gives_the_old_discretisation():
    """The conversion the message gives for subedge_length reproduces the old sub-edges: s of the
    radius is s x radius / diameter of the diameter (0.06 of the radius is the default)."""
    cage = coords.Cage(shapes.l_shape())
    converted = coords.make("harmonic_bem", cage, max_subedge_length=0.06 * cage.radius / cage.diameter)
    default = coords.make("harmonic_bem", cage)
    assert np.array_equal(converted.system.tpar, default.system.tpar)


# ---------------------------------------------------------------- the convergence policy
def test_one_exception_and_one_warning_for_every_solver():
    assert issubclass(coords.NotConverged, RuntimeError)
    assert coords.NotConverged is p2p.NotConverged is coords.convergence.NotConverged
    assert coords.ConvergenceWarning is coords.fem.ConvergenceWarning
    with pytest.raises(coords.NotConverged, match=r"^stopped; pass not_converged='warn' to accept the "
                                                  r"result with a warning$") as info:
        report("raise", "stopped", result=42)
    assert info.value.result == 42
    with pytest.warns(coords.ConvergenceWarning, match=r"^stopped \(not_converged='warn'\)$"):
        report("warn", "stopped", result=42)


@pytest.mark.parametrize("kind, name, cls", [d for d in declarations() if d[1] in ITERATIVE],
                         ids=lambda v: v if isinstance(v, str) else "")
def test_every_iterative_method_raises_by_default(kind, name, cls):
    option = cls.options["not_converged"]
    assert option.default == "raise"
    with pytest.raises(ValueError, match=r"not_converged must be one of 'raise', 'warn'; got 'ignore'"):
        option.validate("ignore", "not_converged")


def test_a_converged_set_up_neither_raises_nor_warns():
    with warnings.catch_warnings():
        warnings.simplefilter("error", coords.ConvergenceWarning)
        scheme = coords.make("harmonic_lightning", shapes.square())
        deformer = p2p.make("arap", shapes.l_shape(), [[0.5, 0.5], [1.5, 0.5]], vertices=300)
        result = deformer.solve([[0.5, 0.5], [1.6, 0.6]])
    assert scheme.convergence_failure is None and result.converged
