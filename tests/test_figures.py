"""The figures' checker textures (coords.compare.plotting.checker_mesh, draw_deformed) and the bar's
width metric of Fig. 1 (coords.experiments.bar_three_points.width_ratios)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import coords  # noqa: E402
from coords.compare.plotting import CHECKER_COLORS, checker_mesh, draw_deformed, render_mesh  # noqa: E402
from coords.geometry import triangle_doubled_areas  # noqa: E402
from coords.experiments.bar_three_points import cross_section_ratios, width_ratios  # noqa: E402

SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]
L_SHAPE = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]


def _star(seed=3, m=13):
    """A seeded star-shaped polygon with irregular angles and radii (edges at every slope)."""
    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0, 2 * np.pi, m))
    radius = rng.uniform(0.4, 1.0, m)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]) + [0.03, -0.07]


CASES = {  # name: (vertices, period); the square and the L have edges and vertices on the lines
    "square": (SQUARE, 0.1), "L": (L_SHAPE, 0.25), "star": (_star(), 0.17),
    "star clockwise": (_star()[::-1], 0.17), "bar": (coords.shapes.packaged.load("bar").vertices, 0.25),
}


@pytest.mark.parametrize("name", CASES)
def test_checker_mesh_tiles_the_cage_with_triangles_inside_one_square(name):
    vertices, period = CASES[name]
    cage = coords.Cage(vertices)
    mesh = checker_mesh(cage, period, 60)
    points = mesh.points
    areas = 0.5 * triangle_doubled_areas(points, mesh.triangles)
    assert (areas > 0).all()  # counter-clockwise, none degenerate
    # triangle areas of a mesh summing to the polygon's: rounding (measured 0)
    np.testing.assert_allclose(areas.sum(), cage.area, rtol=1e-12)
    assert cage.contains(points[mesh.triangles].mean(axis=1), boundary=False).all()
    # every vertex of a triangle lies in the closed checker square of its centroid
    corners = points[mesh.triangles] / period
    cell = np.floor(corners.mean(axis=1))[:, None, :]
    # grid corners are multiples of the period up to rounding
    assert ((corners >= cell - 1e-9) & (corners <= cell + 1 + 1e-9)).all()
    expected = (cell[:, 0].astype(int).sum(axis=1)) % 2
    np.testing.assert_array_equal(mesh.parity, expected)
    # the outlines of the square pieces cover the cage, each with its square's colour
    outline_area = sum(0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
                       for p in (points[loop] for loop in mesh.loops))
    # shoelace of the mesh's outline loops: rounding (measured 4.4e-16 relative)
    np.testing.assert_allclose(outline_area, cage.area, rtol=1e-12)
    for loop, parity in zip(mesh.loops, mesh.loop_parity):
        inside = np.floor(points[loop].mean(axis=0) / period)
        if coords.Cage(points[loop]).contains(points[loop].mean(axis=0)[None], boundary=False)[0]:
            assert int(inside.sum()) % 2 == parity
    # about as many vertices as the field-drawing mesh of the same resolution
    assert 0.6 < len(mesh.x) / len(render_mesh(cage, 60).x) < 1.4


def test_checker_lines_are_mesh_edges():
    """Points along every checker line inside the L lie on mesh edges: no triangle crosses a line."""
    cage, period = coords.Cage(L_SHAPE), 0.25
    mesh = checker_mesh(cage, period, 40)
    finder = mesh.get_trifinder()
    for x in np.arange(period, 2, period):
        ys = np.linspace(0.01, 1.99, 400)
        line = np.column_stack([np.full_like(ys, x), ys])
        line = line[cage.contains(line, boundary=False)]
        for side in (-1e-7, 1e-7):  # just left and right of the line: squares of both colours
            found = finder(line[:, 0] + side, line[:, 1])
            assert (found >= 0).all()
            cells = np.floor((line + [side, 0]) / period).astype(int)
            np.testing.assert_array_equal(mesh.parity[found], cells.sum(axis=1) % 2)


def test_drawn_checkerboard_is_exact_away_from_the_lines():
    """The identity image of the unit square, rendered at 200 x 200 pixels: every pixel more
    than 1.5 pixels from a checker line has its square's colour exactly (a colour per triangle
    of a mesh that ignores the lines puts wrong colours up to a triangle's size away)."""
    mesh = checker_mesh(coords.Cage(SQUARE), 0.25, 40)
    fig = plt.figure(figsize=(2, 2), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    draw_deformed(ax, mesh, mesh.points)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[::-1, :, :3].astype(int)  # row 0 at y = 0
    plt.close(fig)
    centre = (np.arange(200) + 0.5) / 200
    x, y = np.meshgrid(centre, centre)
    parity = (np.floor(x / 0.25) + np.floor(y / 0.25)).astype(int) % 2
    colours = np.array([matplotlib.colors.to_rgb(c) for c in CHECKER_COLORS]) * 255
    expected = np.rint(colours[parity]).astype(int)

    def away(u):  # pixel distance to the nearest line u = k/4
        return np.abs(u * 4 - np.rint(u * 4)) * 50

    far = (away(x) > 1.5) & (away(y) > 1.5)
    assert np.abs(rgb[far] - expected[far]).max() <= 1


def test_checker_mesh_refuses_bad_input():
    cage = coords.Cage(SQUARE)
    with pytest.raises(TypeError, match="cage must be a coords.Cage, got list"):
        checker_mesh(SQUARE, 0.1)
    for period in (0, -0.1, float("nan"), "0.1", True):
        with pytest.raises(ValueError, match="period must be a positive finite number, got"):
            checker_mesh(cage, period)
    for resolution in (3, 10.0, True):
        with pytest.raises(ValueError, match="resolution must be an integer >= 4, got"):
            checker_mesh(cage, 0.1, resolution)
    with pytest.raises(ValueError, match="period must leave at most 10\\^6 checker squares over the cage"):
        checker_mesh(cage, 1e-4)


def test_draw_deformed_refuses_other_meshes_and_images():
    mesh = checker_mesh(coords.Cage(SQUARE), 0.25, 10)
    fig, ax = plt.subplots()
    plain = mtri.Triangulation(mesh.x, mesh.y, mesh.triangles)
    with pytest.raises(TypeError, match="mesh must be a CheckerMesh .* got Triangulation"):
        draw_deformed(ax, plain, mesh.points)
    with pytest.raises(ValueError, match=rf"image must have shape \({len(mesh.x)}, 2\) .* got \(3, 2\)"):
        draw_deformed(ax, mesh, np.zeros((3, 2)))
    plt.close(fig)


class _Map:
    """A map given by a function, as the bar metrics call it (``map((N, 2)) -> (N, 2)``)."""

    def __init__(self, f):
        self.map = f


STATIONS = np.linspace(1.0, 9.0, 17)


def test_width_of_a_rigid_motion_is_the_bar_width():
    c, s = np.cos(0.7), np.sin(0.7)
    rigid = _Map(lambda p: p @ np.array([[c, s], [-s, c]]) + [3.0, -2.0])
    # a rigid map keeps widths: rounding (measured 1e-15)
    np.testing.assert_allclose(width_ratios(rigid, STATIONS), 1.0, atol=1e-12)


def test_width_sees_shear_that_vertical_sections_miss():
    """(x, y) -> (x, y + k x): every vertical segment keeps its length, the bar's width
    shrinks to 1/sqrt(1 + k²)."""
    k = 0.5
    shear = _Map(lambda p: np.column_stack([p[:, 0], p[:, 1] + k * p[:, 0]]))
    # exact shear ratio 1/√(1+k²): rounding (measured 7.4e-16 relative)
    np.testing.assert_allclose(width_ratios(shear, STATIONS), 1 / np.sqrt(1 + k**2), rtol=1e-12)
    np.testing.assert_allclose(cross_section_ratios(shear, STATIONS), 1.0, rtol=1e-12)


def test_width_of_a_bar_wrapped_on_a_circle_and_of_a_scaled_bar():
    """Wrapped around a circle (radial sections, every width kept; not affine) and scaled by 1.2."""
    R = 4.0
    wrap = _Map(lambda p: np.column_stack([(R + p[:, 1]) * np.sin(p[:, 0] / R),
                                           (R + p[:, 1]) * np.cos(p[:, 0] / R)]))
    # radial sections keep every width; the metric samples the curved image (measured 9.5e-7 relative)
    np.testing.assert_allclose(width_ratios(wrap, STATIONS), 1.0, rtol=1e-5)
    # uniform scaling: exact (measured 0)
    np.testing.assert_allclose(width_ratios(_Map(lambda p: 1.2 * p), STATIONS), 1.2, rtol=1e-12)


def test_width_of_mls_rigid_on_the_fig1_drag():
    """Issue 18: MLS (rigid) moves the bar's vertical sections almost rigidly (their length
    changes by 1e-4) yet changes its width by more than 5%; the width metric sees it."""
    from coords.shapes import packaged

    from coords.experiments._p2p import drag

    cage, points = packaged.load("bar"), packaged.control_points("bar", "three")
    result, _ = drag(coords.p2p.make("mls_rigid", cage, points),
                     [packaged.drag("bar", "three", k, 10) for k in range(1, 11)])
    # MLS rigid keeps vertical sections to 1e-4 (docstring; measured 1.1e-4)
    assert np.abs(cross_section_ratios(result, STATIONS) - 1).max() < 1e-3
    assert np.abs(width_ratios(result, STATIONS) - 1).max() > 0.05
