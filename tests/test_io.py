"""coords.io: cages from SVG, DXF, JSON and CSV files, read back with real trimesh."""

from __future__ import annotations

import json

import numpy as np
import pytest

import coords
from coords import shapes
from coords.io import DEFAULT_RELATIVE_TOLERANCE, cage_from_argument, load_cage

L_SHAPE = shapes.l_shape()


def svg(tmp_path, body: str, name: str = "drawing.svg"):
    path = tmp_path / name
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="400" height="400">{body}</svg>')
    return path


def points_attr(vertices) -> str:
    return " ".join(f"{x:g},{y:g}" for x, y in vertices)


def canonical(vertices) -> np.ndarray:
    """Counter-clockwise, starting at the smallest (x, y): the order load_cage gives drawings."""
    v = np.asarray(vertices, dtype=float)
    if coords.Cage(v).signed_area < 0:
        v = v[::-1]
    return np.roll(v, -int(np.lexsort((v[:, 1], v[:, 0]))[0]), axis=0)


def distance_to_polygon(points, polygon) -> np.ndarray:
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    t = np.clip(np.einsum("nmk,mk->nm", points[:, None] - a, e) / np.einsum("mk,mk->m", e, e), 0, 1)
    return np.linalg.norm(points[:, None] - (a + t[..., None] * e), axis=2).min(axis=1)


# ------------------------------------------------------------------------------- SVG
def test_svg_polygon_is_read_with_y_flipped(tmp_path):
    cage = load_cage(svg(tmp_path, f'<polygon points="{points_attr(L_SHAPE)}"/>'))
    assert isinstance(cage, coords.Cage)
    # SVG's y axis points down: the outline comes back mirrored into y-up coordinates
    np.testing.assert_array_equal(cage.vertices, canonical(L_SHAPE * [1, -1]))
    assert cage.is_ccw


def test_svg_orientation_and_start_vertex_do_not_matter(tmp_path):
    ccw = load_cage(svg(tmp_path, f'<polygon points="{points_attr(L_SHAPE)}"/>', "a.svg"))
    cw = load_cage(svg(tmp_path, f'<polygon points="{points_attr(L_SHAPE[::-1])}"/>', "b.svg"))
    shifted = load_cage(svg(tmp_path, f'<path d="M {points_attr(np.roll(L_SHAPE, 2, axis=0))} Z"/>', "c.svg"))
    np.testing.assert_array_equal(cw.vertices, ccw.vertices)
    np.testing.assert_array_equal(shifted.vertices, ccw.vertices)


def test_svg_path_with_quadratic_bezier_is_sampled_within_tolerance(tmp_path):
    # a square whose right side bulges out along a quadratic Bézier (control point (180, 50))
    path = svg(tmp_path, '<path d="M 0 0 L 100 0 Q 180 50 100 100 L 0 100 Z"/>')
    t = np.linspace(0, 1, 2001)[:, None]
    p0, p1, p2 = np.array([100.0, 0]), np.array([180.0, 50]), np.array([100.0, 100])
    exact = ((1 - t) ** 2 * p0 + 2 * t * (1 - t) * p1 + t**2 * p2) * [1, -1]
    counts = []
    for tolerance in (None, 1.0, 0.05):
        cage = load_cage(path, tolerance=tolerance)
        tol = tolerance or DEFAULT_RELATIVE_TOLERANCE * np.hypot(140, 100)
        assert distance_to_polygon(exact, cage.vertices).max() <= tol
        corners = {(0.0, 0.0), (100.0, 0.0), (100.0, -100.0), (0.0, -100.0)}
        assert corners <= set(map(tuple, cage.vertices.tolist()))
        # the other vertices are samples of the curve
        samples = cage.vertices[cage.vertices[:, 0] > 100.0]
        assert len(samples) == cage.m - 4
        # nearest of 2001 curve samples (spacing about 0.1): within half a spacing (measured 0.045)
        assert np.linalg.norm(samples[:, None] - exact[None], axis=2).min(axis=1).max() < 0.05
        counts.append(cage.m)
    assert counts[1] < counts[0] < counts[2]  # finer tolerance, more vertices
    assert counts[0] <= 40  # not trimesh's default of >= 60 points for one quadratic


def test_svg_cubic_bezier_and_arc(tmp_path):
    path = svg(tmp_path, '<path d="M 0 0 C 30 -40 70 40 100 0 L 100 50 A 50 50 0 0 1 0 50 Z"/>')
    cage = load_cage(path, tolerance=0.1)
    # the arc is the lower half circle of radius 50 about (50, 50) (SVG coordinates)
    on_arc = cage.vertices[cage.vertices[:, 1] < -50.0 - 1e-9]
    # arc samples are placed on the circle by cos/sin: rounding (measured 1.4e-16 relative)
    np.testing.assert_allclose(np.hypot(on_arc[:, 0] - 50, -on_arc[:, 1] - 50), 50.0, rtol=1e-12)
    step = 2 * np.arccos(1 - 0.1 / 50)
    assert len(on_arc) == int(np.ceil(np.pi / step)) - 1  # interior arc samples only


def test_svg_circle_and_rect(tmp_path):
    path = svg(tmp_path, '<circle cx="100" cy="100" r="80"/><rect x="300" y="0" width="40" height="20"/>')
    circle = load_cage(path, loop=0)
    # circle samples placed by cos/sin: rounding (measured 1.1e-15 relative)
    np.testing.assert_allclose(np.hypot(*(circle.vertices - [100, -100]).T), 80.0, rtol=1e-12)
    size = np.hypot(340 - 20, 180 - 0)
    step = 2 * np.arccos(1 - DEFAULT_RELATIVE_TOLERANCE * size / 80)
    assert circle.m == int(np.ceil(2 * np.pi / step))
    rect = load_cage(path, loop=1)
    np.testing.assert_array_equal(rect.vertices, [[300, -20], [340, -20], [340, 0], [300, 0]])


def test_multi_loop_svg_numbers_loops_by_decreasing_area(tmp_path):
    body = ('<rect x="0" y="0" width="10" height="10"/>'
            '<rect x="100" y="0" width="50" height="50"/>'
            '<polygon points="200,0 230,0 230,20"/>')
    path = svg(tmp_path, body)
    areas = [load_cage(path, loop=k).area for k in range(3)]
    assert areas == [2500.0, 300.0, 100.0]
    with pytest.raises(ValueError, match=r"loop=3 is out of range: .* has 3 closed loops \(numbered 0 to 2"):
        load_cage(path, loop=3)
    with pytest.raises(ValueError, match=r"loop=-1 is out of range"):
        load_cage(path, loop=-1)


def test_svg_with_a_hole_is_rejected_but_a_separate_outline_loads(tmp_path):
    body = ('<path d="M 0 0 L 100 0 L 100 100 L 0 100 Z M 30 30 L 30 70 L 70 70 L 70 30 Z"/>'
            '<rect x="200" y="0" width="20" height="20"/>')
    path = svg(tmp_path, body)
    # loops by area: 0 the outer square, 1 its hole (40 x 40), 2 the separate square (20 x 20)
    with pytest.raises(ValueError, match=r"loop 1 lies inside loop 0 \(a hole\).*without holes"):
        load_cage(path, loop=0)
    with pytest.raises(ValueError, match=r"loop 1 lies inside loop 0 \(it is a hole, or an island"):
        load_cage(path, loop=1)
    separate = load_cage(path, loop=2)
    assert separate.area == 400.0


def test_crossing_and_touching_loops_are_rejected(tmp_path):
    two_rects = '<rect x="0" y="0" width="10" height="10"/><rect x="5" y="5" width="20" height="20"/>'
    crossing = svg(tmp_path, two_rects, "x.svg")
    with pytest.raises(ValueError, match=r"loops 0 and 1 cross each other"):
        load_cage(crossing)
    two_triangles = '<polygon points="0,0 10,0 10,10"/><polygon points="10,10 20,10 20,30"/>'
    touching = svg(tmp_path, two_triangles, "t.svg")
    with pytest.raises(ValueError, match=r"loops 0 and 1 share the point \(10, 10\)"):
        load_cage(touching)


def test_open_curve_is_rejected(tmp_path):
    path = svg(tmp_path, '<path d="M 0 0 L 100 0 L 100 100 L 0 100"/>')
    message = r"1 open curve\(s\), which cannot be cages .*from \(0, 0\) to \(0, 100\).*'Z'"
    with pytest.raises(ValueError, match=message):
        load_cage(path)


def test_self_intersecting_outline_raises_the_cage_error(tmp_path):
    path = svg(tmp_path, '<polygon points="0,0 10,10 10,0 0,10"/>')
    message = r"\(loop 0\) is not a valid cage: vertices: the polygon is not simple"
    with pytest.raises(ValueError, match=message):
        load_cage(path)


def test_empty_and_malformed_svg(tmp_path):
    with pytest.raises(ValueError, match=r"contains no lines or curves"):
        load_cage(svg(tmp_path, "", "empty.svg"))
    bad = tmp_path / "bad.svg"
    bad.write_text("<svg><path d='M 0 0 L 1 0'")  # truncated XML
    with pytest.raises(ValueError, match=r"trimesh could not read the drawing"):
        load_cage(bad)


# ------------------------------------------------------------------------------- DXF
def test_dxf_written_by_trimesh_is_read_back(tmp_path):
    import trimesh
    from trimesh.path.entities import Arc, Line

    # a D: three straight sides and a circular arc through (2.5, 0.5) closing the right side
    vertices = np.array([[2.0, 1.0], [0.0, 1.0], [0.0, 0.0], [2.0, 0.0], [2.5, 0.5]])
    drawing = trimesh.path.Path2D(entities=[Line([0, 1, 2, 3]), Arc([3, 4, 0])], vertices=vertices)
    path = tmp_path / "d.dxf"
    drawing.export(str(path))
    cage = load_cage(path, tolerance=1e-3)
    corners = cage.vertices[np.isin(cage.vertices[:, 0], [0.0])]
    assert len(corners) == 2 and cage.is_ccw
    arc = cage.vertices[cage.vertices[:, 0] > 2.0]
    # DXF text round trip of the arc samples at full precision: rounding, 230x the measured
    # 4.4e-16 relative
    np.testing.assert_allclose(np.hypot(arc[:, 0] - 2.0, arc[:, 1] - 0.5), 0.5, rtol=1e-13)
    # a polygon inscribed in the arc at tolerance 1e-3 misses area of that order (measured 4.3e-4 relative)
    assert cage.area == pytest.approx(2.0 + np.pi * 0.25 / 2, rel=1e-3)


# ------------------------------------------------------------------------------- JSON / CSV
@pytest.mark.parametrize("payload", [L_SHAPE.tolist(), {"vertices": L_SHAPE.tolist()}])
def test_json_vertex_lists(tmp_path, payload):
    path = tmp_path / "cage.json"
    path.write_text(json.dumps(payload))
    np.testing.assert_array_equal(load_cage(path).vertices, L_SHAPE)
    # file order is kept, including a clockwise one
    path.write_text(json.dumps(L_SHAPE[::-1].tolist()))
    cage = load_cage(path)
    np.testing.assert_array_equal(cage.vertices, L_SHAPE[::-1])
    assert not cage.is_ccw


def test_json_errors(tmp_path):
    path = tmp_path / "cage.json"
    path.write_text("[[0, 0], [1, 0]")
    with pytest.raises(ValueError, match=r"is not valid JSON"):
        load_cage(path)
    path.write_text(json.dumps({"points": [[0, 0]]}))
    with pytest.raises(ValueError, match=r"must have a 'vertices' key .*found keys \['points'\]"):
        load_cage(path)
    path.write_text(json.dumps(3))
    with pytest.raises(ValueError, match=r"expected a list of \[x, y\] pairs .*got a JSON int"):
        load_cage(path)
    path.write_text(json.dumps([[0, 0, 0], [1, 0, 0], [0, 1, 0]]))
    with pytest.raises(ValueError, match=r"must be a list of \[x, y\] pairs, got an array of shape \(3, 3\)"):
        load_cage(path)
    path.write_text(json.dumps([["a", "b"], [1, 0], [0, 1]]))
    with pytest.raises(TypeError, match=r"vertices in .* must be an array of real numbers"):
        load_cage(path)
    path.write_text(json.dumps([[0, 0], [1, 0]]))
    with pytest.raises(ValueError, match=r"is not a valid cage: a cage needs at least 3 distinct vertices"):
        load_cage(path)
    path.write_text(json.dumps(L_SHAPE.tolist()))
    with pytest.raises(ValueError, match=r"loop=1 is out of range: .* has 1 closed loop \(index 0\)"):
        load_cage(path, loop=1)


@pytest.mark.parametrize("header", ["", "x,y\n", "# an L\n\nx, y\n"])
def test_csv_with_and_without_header(tmp_path, header):
    path = tmp_path / "cage.csv"
    path.write_text(header + "\n".join(f"{x}, {y}" for x, y in L_SHAPE) + "\n\n")
    np.testing.assert_array_equal(load_cage(path).vertices, L_SHAPE)


def test_csv_errors(tmp_path):
    path = tmp_path / "cage.csv"
    path.write_text("x,y\n0,0\n1,0,7\n1,1\n")
    with pytest.raises(ValueError, match=r"cage.csv, line 3: expected two numbers 'x,y', got '1,0,7'"):
        load_cage(path)
    path.write_text("x,y\n0,0\nx,y\n")
    with pytest.raises(ValueError, match=r"line 3: expected two numbers"):
        load_cage(path)
    path.write_text("x,y\n")
    with pytest.raises(ValueError, match=r"holds no vertices"):
        load_cage(path)


# ------------------------------------------------------------------------------- arguments
def test_argument_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"path: no such file: .*missing.svg"):
        load_cage(tmp_path / "missing.svg")
    with pytest.raises(TypeError, match=r"path must be a str or os.PathLike, got int"):
        load_cage(3)
    other = tmp_path / "cage.obj"
    other.write_text("v 0 0 0\n")
    message = r"unsupported file type '.obj'; expected one of .svg, .dxf, .json, .csv"
    with pytest.raises(ValueError, match=message):
        load_cage(other)
    path = tmp_path / "cage.json"
    path.write_text(json.dumps(L_SHAPE.tolist()))
    with pytest.raises(TypeError, match=r"loop must be an integer"):
        load_cage(path, loop=1.0)
    with pytest.raises(ValueError, match=r"tolerance must be a finite number > 0"):
        load_cage(path, tolerance=0.0)
    with pytest.raises(TypeError, match=r"tolerance must be a real number"):
        load_cage(path, tolerance="fine")


def test_cage_from_argument(tmp_path):
    np.testing.assert_array_equal(cage_from_argument("l_shape").vertices, L_SHAPE)
    path = tmp_path / "cage.json"
    path.write_text(json.dumps(shapes.star().tolist()))
    np.testing.assert_array_equal(cage_from_argument(str(path)).vertices, shapes.star())
    np.testing.assert_array_equal(cage_from_argument(path).vertices, shapes.star())
    names = ", ".join(sorted(shapes.BUILTIN))
    message = rf"cage 'nope' is neither a built-in cage \({names}\) nor an existing file"
    with pytest.raises(ValueError, match=message):
        cage_from_argument("nope")
    with pytest.raises(ValueError, match=r"loop=1 was given, but 'square' is a built-in cage"):
        cage_from_argument("square", loop=1)
    with pytest.raises(TypeError, match=r"cage must be a built-in cage name or a file path, got int"):
        cage_from_argument(5)


def test_exported_and_usable(tmp_path):
    assert coords.load_cage is load_cage and "load_cage" in coords.__all__
    cage = load_cage(svg(tmp_path, '<path d="M 0 0 L 100 0 Q 180 50 100 100 L 0 100 Z"/>'))
    res = coords.make("mean_value", cage)(np.array([[50.0, -50.0]]))
    # partition of unity of mean value coordinates: rounding (measured 0)
    np.testing.assert_allclose(res.alpha.sum(), 1.0, rtol=1e-12)


def test_reading_a_drawing_without_trimesh_says_which_extra_installs_it(tmp_path, monkeypatch):
    """The core install leaves trimesh out (the ``io`` extra): reading an SVG then says so."""
    import sys

    path = svg(tmp_path, f'<polygon points="{points_attr(L_SHAPE)}"/>')
    monkeypatch.setitem(sys.modules, "trimesh", None)  # as if it were not installed
    with pytest.raises(ImportError, match=r"reading \.svg files needs trimesh, which the core "
                                          r"install leaves out: pip install 'coords\[io\]'"):
        load_cage(path)
