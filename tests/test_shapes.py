"""coords.shapes: one namespace, distinct names; the packaged point-to-point shapes
(coords/shapes/data, made by tools/make_shapes.py), their control points and scripted drags."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import coords
from coords import shapes
from coords.cage import INSIDE
from coords.shapes import packaged
from tools import make_shapes

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "coords" / "shapes" / "data"

# name -> (vertex count range, bounding box (lo, hi) within 0.1, min interior angle in degrees,
# max / min edge length)
EXPECTED = {
    # the bar's edges are all 0.5 long: max/min ratio 1 up to rounding
    "bar": ((44, 44), ([0.0, 0.0], [10.0, 1.0]), 89.9, 1.0 + 1e-9),
    "giraffe": ((90, 110), None, 15.0, 6.0),
    "snake": ((80, 120), None, 15.0, 6.0),
}


def canonical(vertices) -> np.ndarray:
    """Counter-clockwise, starting at the smallest (x, y): the order load_cage gives drawings."""
    v = np.asarray(vertices, dtype=float)
    if coords.Cage(v).signed_area < 0:
        v = v[::-1]
    return np.roll(v, -int(np.lexsort((v[:, 1], v[:, 0]))[0]), axis=0)


@pytest.fixture(scope="module", params=packaged.NAMES)
def shape(request):
    return request.param, packaged.load(request.param)


def test_shape_names():
    assert packaged.NAMES == ("bar", "giraffe", "snake")
    assert tuple(make_shapes.SHAPES) == packaged.NAMES


def test_one_namespace_with_one_meaning_per_name():
    """Built-in and packaged names do not overlap (the 18-vertex rectangle is not the paper's
    44-vertex bar); the built-in polygons are names of coords.shapes too."""
    assert set(shapes.BUILTIN) == {"square", "l_shape", "star", "pants", "comb", "flower", "rectangle"}
    assert not set(shapes.BUILTIN) & set(packaged.NAMES)
    assert shapes.builtin.vertices("rectangle").shape == (18, 2)
    assert packaged.load("bar").m == 44
    for name in shapes.BUILTIN:
        assert getattr(shapes, name) is shapes.BUILTIN.get(name)
        np.testing.assert_array_equal(shapes.builtin.vertices(name), getattr(shapes, name)())
        assert coords.Cage(shapes.builtin.vertices(name)).is_ccw


def test_the_library_does_not_import_the_generator():
    """tools/make_shapes.py is outside the package; the library reads only the SVG files."""
    done = subprocess.run([sys.executable, "-c", "import sys, coords, coords.shapes, coords.experiments.snake_bbw\n"
                           "print(sorted(m for m in sys.modules if 'make_shapes' in m or m.startswith('tools')))"],
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_loads_as_simple_polygon_with_stated_quality(shape):
    name, cage = shape
    (lo_count, hi_count), box, min_angle, max_ratio = EXPECTED[name]
    assert isinstance(cage, coords.Cage)  # Cage validates simplicity
    assert lo_count <= cage.m <= hi_count
    assert np.degrees(cage.interior_angles.min()) >= min_angle
    lengths = cage.edge_lengths
    assert lengths.max() / lengths.min() <= max_ratio
    if box is not None:
        # stored coordinates of the box corners: exact (measured 0)
        np.testing.assert_allclose(cage.vertices.min(axis=0), box[0], atol=1e-12)
        np.testing.assert_allclose(cage.vertices.max(axis=0), box[1], atol=1e-12)


def test_bar_edges():
    cage = packaged.load("bar")
    # equal edges of the bar: exact (measured 0); default rtol
    np.testing.assert_allclose(cage.edge_lengths, 0.5)
    assert cage.is_ccw


def test_giraffe_size():
    v = packaged.load("giraffe").vertices
    height = v[:, 1].max() - v[:, 1].min()
    assert 5.7 <= height <= 6.3
    assert v[:, 1].min() == 0.0  # standing on y = 0
    # the body (above the legs, below the neck) is about 4 long
    band = v[(v[:, 1] > 2.7) & (v[:, 1] < 3.4)]
    assert 3.6 <= band[:, 0].max() - band[:, 0].min() <= 4.8


def test_giraffe_legs_thin_but_not_slivers():
    v = packaged.load("giraffe").vertices
    # a horizontal cut at mid-leg height crosses four legs, each 0.25 to 0.45 wide
    y = 1.2
    a, b = v, np.roll(v, -1, axis=0)
    cross = (a[:, 1] - y) * (b[:, 1] - y) < 0
    t = (y - a[cross, 1]) / (b[cross, 1] - a[cross, 1])
    xs = np.sort(a[cross, 0] + t * (b[cross, 0] - a[cross, 0]))
    assert len(xs) == 8
    widths = xs[1::2] - xs[::2]
    assert np.all((widths >= 0.25) & (widths <= 0.45)), widths


def test_snake_band_width():
    cage = packaged.load("snake")
    s = np.linspace(2.0, 7.5, 12)
    centre = packaged.centre_line(s, packaged.snake_heading)
    assert cage.classify(centre)[0].tolist() == [INSIDE] * len(s)
    # constant-width body: the centre line is half a width from the outline
    # the outline is a polygon sampled along a curve: its distance to the centre line varies (measured 0.01)
    np.testing.assert_allclose(cage.boundary_distance(centre), packaged.SNAKE_BODY, atol=0.02)
    # the head is wider than the body
    assert packaged.snake_half_width(packaged.SNAKE_LENGTH) > 1.5 * packaged.SNAKE_BODY


def test_loaded_vertices_equal_make_shapes_geometry(shape):
    name, cage = shape
    expected = make_shapes.SHAPES[name]()
    assert cage.vertices.shape == expected.shape
    # the packaged file is the generator's output: exact (measured 0)
    np.testing.assert_allclose(cage.vertices, canonical(expected), rtol=0, atol=1e-12)


def test_svg_is_one_plain_closed_path():
    for name in packaged.NAMES:
        text = (DATA / f"{name}.svg").read_text()
        assert text.count("<path") == 1 and text.count(" Z\"") == 1
        assert not any(cmd in text.split('d="')[1].split('"')[0] for cmd in "CcQqAaSsTtHhVv")


def test_make_shapes_regenerates_identical_svgs(tmp_path):
    subprocess.run([sys.executable, str(ROOT / "tools" / "make_shapes.py"), str(tmp_path)], check=True,
                   cwd=tmp_path, capture_output=True)
    for name in packaged.NAMES:
        assert (tmp_path / f"{name}.svg").read_bytes() == (DATA / f"{name}.svg").read_bytes(), name


def test_svgs_are_package_resources():
    for name in packaged.NAMES:
        assert resources.files("coords.shapes").joinpath("data", f"{name}.svg").is_file()
        assert packaged.data_file(name).read_bytes() == (DATA / f"{name}.svg").read_bytes()


def _all_setups():
    return [(n, s) for n in packaged.NAMES for s in packaged.setups(n)]


@pytest.mark.parametrize("name, setup", _all_setups())
def test_control_points_strictly_inside_and_distinct(name, setup):
    cage = packaged.load(name)
    p = packaged.control_points(name, setup)
    assert p.ndim == 2 and p.shape[1] == 2 and len(p) >= 1
    assert cage.classify(p)[0].tolist() == [INSIDE] * len(p)
    assert cage.boundary_distance(p).min() > 0.05
    gaps = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    assert gaps[~np.eye(len(p), dtype=bool)].min() > 0.5
    coords.p2p.control_points_array(cage, p)  # the deformers' own validation accepts them


def test_setup_names_and_sizes():
    assert packaged.setups("bar") == ["three"]
    assert set(packaged.setups("giraffe")) == {"fig7", "fig7_bend", "fig9"}
    assert packaged.setups("snake") == ["fig11"]
    assert len(packaged.control_points("bar", "three")) == 3
    assert len(packaged.control_points("giraffe", "fig7")) == 6
    assert len(packaged.control_points("giraffe", "fig7_bend")) == 7
    np.testing.assert_array_equal(packaged.control_points("giraffe", "fig7_bend")[:6],
                                  packaged.control_points("giraffe", "fig7"))
    assert 4 <= len(packaged.control_points("giraffe", "fig9")) <= 6
    assert 4 <= len(packaged.control_points("snake", "fig11")) <= 6


def test_bar_three_points():
    np.testing.assert_array_equal(packaged.control_points("bar", "three"),
                                  [[0.5, 0.5], [5.0, 0.5], [9.5, 0.5]])


def test_snake_points_on_centre_line():
    s = np.array(packaged.SNAKE_ARC_LENGTHS)
    # control points stored to 4 decimals (measured 4.2e-5 from the centre line)
    np.testing.assert_allclose(packaged.control_points("snake", "fig11"),
                               packaged.centre_line(s, packaged.snake_heading), atol=1e-4)


def test_control_points_returns_a_copy():
    p = packaged.control_points("bar", "three")
    p[:] = 0.0
    assert packaged.control_points("bar", "three")[1, 0] == 5.0


@pytest.mark.parametrize("name, setup", _all_setups())
def test_drag_starts_at_rest(name, setup):
    rest = packaged.control_points(name, setup)
    for steps in (1, 7, 20):
        np.testing.assert_array_equal(packaged.drag(name, setup, 0, steps), rest)
        assert packaged.drag(name, setup, steps, steps).shape == rest.shape


def test_drag_bar():
    # drag steps are exact fractions of the displacement (measured 0)
    np.testing.assert_allclose(packaged.drag("bar", "three", 10, 10),
                               [[0.5, 0.5], [5.0, 2.5], [9.5, 0.5]], atol=1e-15)
    np.testing.assert_allclose(packaged.drag("bar", "three", 5, 10)[1], [5.0, 1.5])


def test_drag_giraffe():
    rest = packaged.control_points("giraffe", "fig7")
    d = packaged.drag("giraffe", "fig7", 4, 4) - rest
    # displacements set by formula: rounding (measured ≤ 4.4e-16)
    np.testing.assert_allclose(np.hypot(*d[0]), 1.5)
    assert d[0, 0] > 0 and d[0, 1] > 0  # head up and forward
    assert d[2, 0] < 0  # tail back
    np.testing.assert_array_equal(d[[1, 3, 4, 5]], 0.0)
    d = packaged.drag("giraffe", "fig7_bend", 4, 4) - packaged.control_points("giraffe", "fig7_bend")
    np.testing.assert_allclose(d[:6], packaged.drag("giraffe", "fig7", 4, 4) - rest)
    np.testing.assert_allclose(d[6], [-0.6, 0.0])
    rest = packaged.control_points("giraffe", "fig9")
    d = packaged.drag("giraffe", "fig9", 3, 3) - rest
    np.testing.assert_allclose(np.hypot(*d[0]), 1.0)
    assert d[0, 1] < 0  # head down
    # head moves towards the body: the neck gets shorter
    neck_base = packaged.control_points("giraffe", "fig7")[1]
    assert np.hypot(*(rest[0] + d[0] - neck_base)) < np.hypot(*(rest[0] - neck_base)) - 0.9
    np.testing.assert_allclose(d[1:5], [[0.0, 0.3]] * 4)
    np.testing.assert_allclose(np.hypot(*d[5]), 0.5)


def test_drag_snake_keeps_spacing_and_straightens():
    rest = packaged.control_points("snake", "fig11")
    final = packaged.drag("snake", "fig11", 8, 8)
    half = packaged.drag("snake", "fig11", 4, 8)
    # mean preserved by the drag: rounding, 240x the measured 4.2e-17
    np.testing.assert_allclose(final.mean(axis=0), rest.mean(axis=0), rtol=0, atol=1e-14)
    # the points follow the centre line at fixed arc lengths (the body keeps its length): a
    # chord is at most the arc between its points, and for these gentle bends not much less
    arcs = np.diff(packaged.SNAKE_ARC_LENGTHS)
    for p in (rest, half, final):
        gap = np.hypot(*np.diff(p, axis=0).T)
        # chord ≤ arc, the arc lengths being stored rounded: 1e-3 margin
        assert np.all(gap <= arcs + 1e-3) and np.all(gap >= 0.75 * arcs)
    # the S has a sign change of turning along the points, the C none
    def turn(p):
        e = np.diff(p, axis=0)
        return np.sign(e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0])
    assert len(set(turn(rest))) == 2 and len(set(turn(final))) == 1
    assert not np.allclose(half, rest) and not np.allclose(half, final)


def test_load_unknown_name():
    with pytest.raises(ValueError, match=r"unknown shape 'horse'.*bar, giraffe, snake"):
        packaged.load("horse")
    with pytest.raises(ValueError, match="unknown shape"):
        packaged.setups("horse")
    with pytest.raises(ValueError, match="unknown shape"):
        packaged.control_points("horse", "three")


def test_unknown_setup():
    with pytest.raises(ValueError, match=r"unknown control-point setup 'fig1'.*'giraffe'.*fig7"):
        packaged.control_points("giraffe", "fig1")
    with pytest.raises(ValueError, match="unknown control-point setup"):
        packaged.drag("bar", "four", 0, 1)


def test_drag_step_validation():
    with pytest.raises(ValueError, match="step must be <= 3"):
        packaged.drag("bar", "three", 4, 3)
    with pytest.raises(ValueError, match="step must be >= 0"):
        packaged.drag("bar", "three", -1, 3)
    with pytest.raises(ValueError, match="steps must be >= 1"):
        packaged.drag("bar", "three", 0, 0)
    with pytest.raises(TypeError, match="step must be an integer"):
        packaged.drag("bar", "three", 0.5, 3)
