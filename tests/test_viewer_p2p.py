"""coords.compare.viewer.p2p: the point-to-point view, rendered off screen with real pyvista."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
pv.OFF_SCREEN = True

import matplotlib.pyplot as plt  # noqa: E402
import vtk  # noqa: E402

import coords  # noqa: E402
import coords.p2p as p2p  # noqa: E402
from coords.compare.viewer import p2p as viewer_p2p  # noqa: E402
import cli_checks  # noqa: E402
from cli_checks import distinct_colours  # noqa: E402

RECTANGLE = coords.Cage(coords.shapes.rectangle())
SMALL_ARGS = ["--resolution", "20", "--window-size", "400x300"]
SMALL = {"resolution": 20, "window_size": (400, 300), "off_screen": True}


@pytest.fixture(scope="module")
def rectangle_view():
    view = viewer_p2p.build_view("rectangle", "thickness", **SMALL)
    yield view
    view.close()


def one_error_line(capsys, argv, pattern):
    """cli(argv) fails with status 2 and exactly one stderr line matching ``pattern``."""
    return cli_checks.one_error_line(capsys, viewer_p2p.cli, argv, "viewer.p2p", pattern)


# ------------------------------------------------------------------ default control points
def test_default_control_points_of_the_rectangle_are_ends_and_middle():
    # ends and middle of an axis-aligned rectangle: exact (measured 0); rtol=0, or
    # assert_allclose's default rtol=1e-7 would decide
    np.testing.assert_allclose(viewer_p2p.default_control_points(RECTANGLE),
                               [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]], rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", sorted(coords.shapes.BUILTIN))
def test_default_control_points_are_strictly_inside_and_distinct(name):
    cage = coords.Cage(coords.shapes.builtin.vertices(name))
    points = viewer_p2p.default_control_points(cage)
    assert points.shape == (3, 2)
    assert (cage.boundary_distance(points) > 0.05 * cage.diameter).all()
    u = viewer_p2p.principal_axis(cage)
    assert np.all(np.diff(points @ u) > 0)  # ordered along the axis


def test_principal_axis_of_the_l_shape_is_its_diagonal():
    u = viewer_p2p.principal_axis(coords.Cage(coords.shapes.l_shape()))
    # principal axis of the L from a 2x2 eigenproblem: rounding (measured 1.1e-16)
    np.testing.assert_allclose(abs(u), [2**-0.5, 2**-0.5], atol=1e-12)


def test_parse_points():
    np.testing.assert_array_equal(viewer_p2p.parse_points(" 0.5,0.5; 2, 0.5 ;"), [[0.5, 0.5], [2, 0.5]])


# ------------------------------------------------------------------ off-screen images
def test_screenshot_writes_a_non_blank_png_of_the_requested_size(tmp_path, capsys):
    target = tmp_path / "rectangle.png"
    assert viewer_p2p.main(["--cage", "rectangle", "--method", "thickness", "--screenshot", str(target),
                          *SMALL_ARGS]) == 0
    assert "wrote" in capsys.readouterr().out
    image = plt.imread(target)
    assert image.shape[:2] == (300, 400)
    rgb = (image[..., :3] * 255).round().astype(int)
    assert distinct_colours(rgb) > 20
    assert np.all(rgb == rgb[0, 0], axis=-1).mean() < 0.9  # not just the background
    dark = np.all(np.abs(rgb - [0x3D, 0x6F, 0xA8]) < 12, axis=-1)
    assert dark.mean() > 0.02  # the checkerboard's dark squares
    red = np.all(np.abs(rgb - [0xE4, 0x57, 0x2E]) < 60, axis=-1)
    assert red.sum() > 30  # the control points


def test_replay_writes_frames_and_a_warm_started_drag_log(tmp_path, capsys):
    out = tmp_path / "drag"
    # a drag of 0.5 (0.12 diameter) in 3 frames: the default 0.25 diameter in 3 frames is a
    # larger jump per frame than a mouse drag makes (it takes 6, 10 and 16 iterations)
    assert viewer_p2p.main(["--cage", "rectangle", "--method", "thickness", "--replay", "3", "--out", str(out),
                          "--drag", "0,0.5", *SMALL_ARGS]) == 0
    capsys.readouterr()
    frames = sorted(out.glob("frame_*.png"))
    assert [f.name for f in frames] == ["frame_000.png", "frame_001.png", "frame_002.png"]
    log = json.loads((out / "drag.json").read_text())
    assert log["method"] == "thickness" and log["steps"] == 3 and log["warm_started"]
    assert len(log["frames"]) == 3
    for record in log["frames"]:
        # thickness meets its constraints to rounding here (measured 6.1e-14·diameter; step tolerance 1e-9)
        assert record["residual"] <= 1e-9 * RECTANGLE.diameter
        assert record["seconds"] > 0
    assert all(r["iterations"] <= 8 for r in log["frames"][1:]), log["frames"]
    # the first control point moves linearly to its full displacement
    # targets interpolated linearly between frames: exact thirds up to rounding (measured 0;
    # rtol=0, or the default rtol=1e-7 would decide)
    np.testing.assert_allclose(log["frames"][-1]["targets"][0], [0.5, 1.0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(log["frames"][0]["targets"][0], [0.5, 0.5 + 0.5 / 3], rtol=0, atol=1e-14)
    images = [plt.imread(f) for f in frames]
    assert all(np.abs(a - b).mean() > 1e-3 for a, b in zip(images, images[1:]))


@pytest.mark.parametrize("method", p2p.available())
def test_every_method_replays_a_short_drag(method, tmp_path, rectangle_view):
    view = rectangle_view if method == "thickness" else viewer_p2p.build_view("rectangle", method, **SMALL)
    try:
        start = len(view.history)
        records = view.replay(2, tmp_path, drag=(0.0, 0.2))
        assert len(view.history) == start + 2
        # replayed solves meet the targets to rounding (measured 1.1e-14·diameter)
        assert all(r["residual"] <= 1e-9 * RECTANGLE.diameter for r in records)
        assert len(list(tmp_path.glob("frame_*.png"))) == 2
        # the replayed map meets the targets to the methods' constraint tolerance, as the
        # residual above (measured 1e-14; rtol=0: the default rtol=1e-7 decided before)
        np.testing.assert_allclose(view.result.map(view.control_points), view.targets, rtol=0,
                                   atol=1e-9 * RECTANGLE.diameter)
    finally:
        if view is not rectangle_view:
            view.close()


def test_sphere_widget_drag_solves_warm_started_and_redraws(rectangle_view):
    widgets = rectangle_view.add_widgets()
    assert len(widgets) == len(rectangle_view.control_points)
    before = rectangle_view.screenshot()
    solves = len(rectangle_view.history)
    # what dragging does: the widget moves, VTK fires its interaction event
    widgets[1].SetCenter(2.0, 0.7, 0.3)
    widgets[1].InvokeEvent(vtk.vtkCommand.InteractionEvent)
    assert len(rectangle_view.history) == solves + 1
    # the widget's dragged centre is stored as given (measured 0); default rtol
    np.testing.assert_allclose(rectangle_view.targets[1], [2.0, 0.7])
    assert widgets[1].GetCenter()[2] == pytest.approx(0.04)  # held in the plane
    assert rectangle_view.result.iterations <= 8
    assert np.abs(rectangle_view.screenshot().astype(int) - before).mean() > 0.5


def test_a_failed_solve_in_the_window_keeps_the_previous_state(rectangle_view):
    view = viewer_p2p.build_view("rectangle", "thickness", options={"scheme": rectangle_view.deformer.scheme,
                                                            "max_iterations": 1}, **SMALL)
    try:
        previous = view.result
        assert view.move(0, (0.5, 1.5)) is None
        assert view.result is previous
        np.testing.assert_array_equal(view.targets, view.control_points)
        assert "NotConverged" in view.status
    finally:
        view.close()


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("argv, pattern", [
    (["--method", "nope"], r"unknown p2p method 'nope'; available: .*thickness.*vhm"),
    (["--cage", "nope"], r"cage 'nope' is neither a built-in cage \(.*rectangle.*\) nor an existing file"),
    (["--points", "1,0.5;3"], r"--points: pair 1 is '3', expected two numbers 'x,y'"),
    (["--points", "0.5,0.5;9,9"], r"--points: control_points must lie strictly inside the cage: row 1, "
                                  r"\[9.0, 9.0\], is outside it"),
    (["--replay", "x"], r"argument --replay: invalid int value: 'x'"),
    (["--replay", "3"], r"--replay needs --out DIR"),
    (["--drag", "0,1", "--screenshot", "a.png"], r"--drag only applies with --replay"),
    (["--screenshot", "a.png", "--replay", "2"], r"not allowed with argument"),
])
def test_errors_are_one_line_and_status_2(capsys, argv, pattern):
    one_error_line(capsys, argv, pattern)


def test_unknown_and_unavailable_methods_are_usage_errors(monkeypatch):
    with pytest.raises(ValueError, match=r"^unknown p2p method 'nope'; available: .*vhm.* \(see --list\)$"):
        viewer_p2p.method_name("nope")
    # a method whose module failed to import, as the registry records it
    monkeypatch.setitem(p2p.METHODS._declared, "broken", "no_such_module")
    monkeypatch.setitem(p2p.METHODS._failed, "broken", "importing no_such_module failed")
    with pytest.raises(ValueError, match=r"^p2p method 'broken' is unavailable: importing no_such_module "
                                         r"failed \(see --list\)$"):
        viewer_p2p.method_name("broken")


def test_not_converged_is_one_line_and_status_2(capsys, tmp_path):
    one_error_line(capsys, ["--replay", "1", "--out", str(tmp_path), "--option", "max_iterations=1",
                            *SMALL_ARGS], r"p2p method 'thickness' did not converge in \d+ iterations over "
                                          r"\d+ continuation step attempts \(max_iterations=1 per step")
    log = json.loads((tmp_path / "drag.json").read_text())
    assert log["frames"] == [] and "NotConverged" in log["error"]


def test_list(capsys):
    assert viewer_p2p.main(["--list"]) == 0
    out = capsys.readouterr().out
    for name in p2p.available():
        assert f"  {name}" in out
    assert "  rectangle  (18 vertices)" in out


# ------------------------------------------------------------------ no display
def test_no_window_is_an_error_that_says_how_to_get_images(capsys, monkeypatch):
    cli_checks.no_window_is_an_error(capsys, monkeypatch, viewer_p2p.cli, ["--cage", "rectangle"], "viewer.p2p",
                                     r"--screenshot FILE.*--replay STEPS --out DIR")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY decides only on Linux")
def test_no_display_from_the_command_line():
    cli_checks.no_display_from_the_command_line("compare.viewer.p2p", ["--cage", "rectangle"], "viewer.p2p")
