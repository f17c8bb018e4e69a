"""coords.compare.viewer (the coordinate-function view) and its shared scene/cli modules, rendered off
screen with real pyvista."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
pv.OFF_SCREEN = True

import matplotlib.pyplot as plt  # noqa: E402

import coords  # noqa: E402
from coords import shapes  # noqa: E402
from coords.compare.viewer import cli as vcli, field, p2p as viewer_p2p, scene as vscene  # noqa: E402
from coords.compare.viewer.cli import check_png  # noqa: E402
from coords.deform import cage_map, orthogonal_derivatives  # noqa: E402
from coords.compare.plotting import render_mesh  # noqa: E402
import cli_checks  # noqa: E402
from cli_checks import distinct_colours  # noqa: E402

SMALL = {"resolution": 16, "window_size": (400, 300)}
SMALL_ARGS = ["--resolution", "16", "--window-size", "400x300"]


@pytest.fixture
def view():
    view = field.build_view("l_shape", vertex=3, **SMALL)
    yield view
    view.close()




def difference(a, b) -> float:
    return float(np.abs(a.astype(int) - b.astype(int)).mean())


def test_image_is_not_trivial(view):
    image = view.screenshot()
    assert image.shape == (300, 400, 3)
    assert distinct_colours(image) > 200
    background = np.all(image == image[0, 0], axis=-1).mean()
    assert background < 0.85
    # the α_3 bump is drawn in the red half of the diverging map
    red = (image[..., 0] > 150) & (image[..., 2] < 90)
    assert red.sum() > 200


def test_image_changes_with_vertex_scheme_and_kind(view):
    first = view.screenshot()
    view.select(vertex=0)
    other_vertex = view.screenshot()
    view.select(scheme="mean_value")
    other_scheme = view.screenshot()
    view.select(scheme="biharmonic_bem", edge=2)
    beta = view.screenshot()
    assert (view.scheme, view.kind, view.index) == ("biharmonic_bem", "edge", 2)
    for image in (other_vertex, other_scheme, beta):
        assert difference(first, image) > 1.0
    assert difference(other_vertex, other_scheme) > 0.5
    view.select(vertex=3)
    # the same scene rendered again: identical pixels (measured 0)
    assert difference(first, view.screenshot()) < 1e-9  # back to the first view, same image


def test_field_is_the_scheme_column(view):
    res = coords.make("biharmonic_bem", view.cage)(view.mesh.points[:, :2])
    # the view shows the scheme's own column: the same evaluation (measured 0)
    np.testing.assert_allclose(view.field(), res.alpha[:, 3], rtol=0, atol=1e-12)
    view.select(edge=4)
    np.testing.assert_allclose(view.field(), res.beta[:, 4], rtol=0, atol=1e-12)


def test_deformation_panel_and_toggle():
    view = field.build_view("l_shape", edge=2, deform=True, resolution=16, window_size=(600, 300))
    try:
        deformed = view.screenshot()
        panel = deformed[:, 400:]
        dark = np.all(np.abs(panel.astype(int) - [0x3D, 0x6F, 0xA8]) < 12, axis=-1)
        assert dark.mean() > 0.05  # the checkerboard's dark squares
        view.select(deformed=False)
        source = view.screenshot()
        assert difference(deformed[:, 400:], source[:, 400:]) > 0.5
        # the field panels are not redrawn (measured 0)
        assert difference(deformed[:, :400], source[:, :400]) < 1e-9  # the field panels stay
    finally:
        view.close()


def test_target_cage_rule():
    cage = coords.Cage(shapes.l_shape())
    target = field.target_cage(cage, vertex=3)
    moved = target.vertices - cage.vertices
    # a displacement set by formula: rounding (measured 5.6e-17)
    np.testing.assert_allclose(np.linalg.norm(moved[3]), field.DISPLACEMENT * cage.radius)
    assert np.count_nonzero(np.linalg.norm(moved, axis=1)) == 1
    assert not cage.contains(target.vertices[3:4])[0]  # outward
    target = field.target_cage(cage, edge=0)
    np.testing.assert_allclose(target.vertices[[0, 1]] - cage.vertices[[0, 1]],
                               -field.DISPLACEMENT * cage.radius * cage.normals[[0, 0]])
    # comb: edge 3 is a tooth side facing a 0.3 wide gap, the full move would cross the next
    # tooth, so the displacement is halved until the target is simple
    comb = coords.Cage(shapes.comb())
    target = field.target_cage(comb, edge=3)
    shift = np.linalg.norm(target.vertices[3] - comb.vertices[3])
    assert 0 < shift < 0.3 < field.DISPLACEMENT * comb.radius


def test_target_cage_raises_instead_of_returning_the_source_cage():
    # comb edge 3: the full move and its first halving cross the next tooth (see above)
    comb = coords.Cage(shapes.comb())
    with pytest.raises(ValueError, match=r"target_cage: moving edge 3 outward makes the cage "
                                         r"self-intersect even after 0 halvings"):
        field.target_cage(comb, edge=3, halvings=0)
    # the number of halvings decides: find the first count that works, one fewer fails
    works = next(k for k in range(1, 21) if _target_or_none(comb, k) is not None)
    with pytest.raises(ValueError, match=rf"even after {works - 1} halvings"):
        field.target_cage(comb, edge=3, halvings=works - 1)
    shift = np.linalg.norm(_target_or_none(comb, works).vertices[3] - comb.vertices[3])
    # halved displacements: powers of two, rounding (measured 2.8e-17)
    np.testing.assert_allclose(shift, field.DISPLACEMENT * comb.radius / 2**works)


def _target_or_none(cage, halvings):
    try:
        return field.target_cage(cage, edge=3, halvings=halvings)
    except ValueError:
        return None


def test_target_cage_argument_errors():
    cage = coords.Cage(shapes.l_shape())
    with pytest.raises(ValueError, match=r"target_cage needs a vertex or an edge to move, got neither"):
        field.target_cage(cage)
    with pytest.raises(ValueError, match=r"vertex=1 and edge=2 were both given"):
        field.target_cage(cage, vertex=1, edge=2)
    with pytest.raises(ValueError, match=r"edge=6 is out of range: the cage has 6 edges"):
        field.target_cage(cage, edge=6)
    with pytest.raises(ValueError, match=r"halvings must be >= 0"):
        field.target_cage(cage, vertex=0, halvings=-1)


@pytest.mark.parametrize("scheme", ["biharmonic_bem", "mean_value"])
def test_deformation_is_the_cage_map_with_orthogonal_derivatives(scheme):
    view = field.build_view("l_shape", scheme=scheme, vertex=3, deform=True, resolution=12,
                            window_size=(600, 300))
    try:
        target = view.target()
        built = coords.make(scheme, view.cage)
        d = orthogonal_derivatives(view.cage, target.vertices) if built.hermite else None
        expected = cage_map(built, view.points, target.vertices, d, derivatives=0).image
        # the view's map is cage_map at the same points (measured 0)
        np.testing.assert_allclose(view.deformation(), expected, rtol=0, atol=1e-12)
        # the map interpolates the target: the moved vertex lands on its new position
        k = int(np.argmin(np.linalg.norm(view.points - view.cage.vertices[3], axis=1)))
        # the mesh vertex nearest the cage vertex sits on it: Lagrange to rounding, 300x the
        # measured 3.3e-14 (rtol=0: assert_allclose's default rtol=1e-7 would decide)
        np.testing.assert_allclose(view.deformation()[k], target.vertices[3], rtol=0, atol=1e-11)
    finally:
        view.close()


def test_triangulation_to_polydata_honours_the_mask():
    cage = coords.Cage(shapes.l_shape())
    tri = render_mesh(cage, 12)
    mesh = vscene.triangulation_to_polydata(tri)
    assert mesh.n_cells == int((~tri.mask).sum())
    centroids = mesh.points[mesh.regular_faces].mean(axis=1)[:, :2]
    assert cage.contains(centroids, boundary=False).all()


def test_widgets_drive_the_scene():
    view = field.build_view("l_shape", vertex=3, deform=True, resolution=12, window_size=(600, 300))
    try:
        widgets = view.add_widgets()
        scheme_slider, index_slider = widgets["scheme"], widgets["index"]
        index_slider.GetRepresentation().SetValue(1.2)
        index_slider.InvokeEvent("InteractionEvent")
        assert (view.kind, view.index) == ("vertex", 1)
        beta = widgets["beta"]
        beta.GetRepresentation().SetState(1)
        beta.InvokeEvent("StateChangedEvent")
        assert (view.kind, view.index) == ("edge", 1)
        names = coords.available()
        scheme_slider.GetRepresentation().SetValue(names.index("mean_value"))
        scheme_slider.InvokeEvent("EndInteractionEvent")
        # mean value has no β: the viewer falls back to α and says so
        assert (view.scheme, view.kind) == ("mean_value", "vertex")
        assert "no beta" in view.status
        assert beta.GetRepresentation().GetState() == 0
        # ticking β for a scheme without β is refused: a message, and the box unticks
        beta.GetRepresentation().SetState(1)
        beta.InvokeEvent("StateChangedEvent")
        assert view.status == "mean_value has no beta coordinates"
        assert (view.kind, beta.GetRepresentation().GetState()) == ("vertex", 0)
        deformed = widgets["deformed"]
        deformed.GetRepresentation().SetState(0)
        deformed.InvokeEvent("StateChangedEvent")
        assert view.deformed is False
        assert distinct_colours(view.screenshot()) > 100
    finally:
        view.close()


def test_main_screenshot_writes_png(tmp_path):
    target = tmp_path / "field.png"
    assert field.main(["--cage", "l_shape", "--vertex", "3", *SMALL_ARGS, "--screenshot", str(target)]) == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = plt.imread(target)
    assert image.shape[:2] == (300, 400)
    assert distinct_colours((image[..., :3] * 255).astype(np.uint8)) > 200


def test_main_reads_a_cage_file(tmp_path):
    outline = tmp_path / "outline.svg"
    outline.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 100 0 Q 160 50 100 100 '
                       'L 0 100 Z"/></svg>')
    target = tmp_path / "svg.png"
    assert field.main(["--cage", str(outline), "--edge", "1", "--deform", "--resolution", "12",
                         "--window-size", "600x300", "--screenshot", str(target)]) == 0
    assert plt.imread(target).shape[:2] == (300, 600)


def test_main_out_names_the_png_after_cage_scheme_and_index(tmp_path, capsys):
    out = tmp_path / "figs"
    assert field.main(["--cage", "square", "--scheme", "mean_value", "--vertex", "2", *SMALL_ARGS,
                       "--out", str(out)]) == 0
    written = out / "field_square_mean_value_vertex2.png"
    assert f"wrote {written}" in capsys.readouterr().out
    assert plt.imread(written).shape[:2] == (300, 400)


def test_folded_triangles_and_diverging_colours():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    source = coords.geometry.triangle_doubled_areas(points, faces)
    # doubled areas of unit right triangles: exact (measured 0)
    np.testing.assert_allclose(source, [1.0, 1.0])
    mapped = points.copy()
    mapped[3] = [0.2, 0.2]  # pulls the second triangle through its opposite edge
    np.testing.assert_array_equal(vscene.folded_triangles(source, mapped, faces), [False, True])
    lut, (lo, hi) = vscene.diverging_lut([-0.01, 0.0, 1.0])
    assert (lo, hi) == (-vscene.MIN_SIDE, 1.0)  # the tiny negative side is widened to 10 %
    assert np.all(np.asarray(lut.map_value(0.0)[:3]) > 0.94)  # white at 0 (RGB in [0, 1])
    red, blue = np.asarray(lut.map_value(1.0)[:3]), np.asarray(lut.map_value(lo)[:3])
    assert red[0] > 0.3 > red[2] and blue[2] > 0.3 > blue[0]  # each extreme saturated in its colour


def test_check_png(tmp_path):
    assert check_png(tmp_path / "a.PNG", "--frame") == tmp_path / "a.PNG"
    with pytest.raises(ValueError, match=r"--frame: directory .* does not exist"):
        check_png(tmp_path / "missing" / "a.png", "--frame")
    with pytest.raises(ValueError, match=r"--frame must name a .png file, got"):
        check_png(tmp_path / "a.jpg", "--frame")


@pytest.mark.parametrize("build", [field.build_view, viewer_p2p.build_view])
def test_both_views_check_the_window_size_alike(build):
    with pytest.raises(ValueError, match=r"window_size must be \(width, height\), got \(400,\)"):
        build("square", window_size=(400,))
    with pytest.raises(TypeError, match=r"window_size must be an integer, got float 400.5"):
        build("square", window_size=(400.5, 300))
    with pytest.raises(ValueError, match=r"window_size must be >= 50, got 20"):
        build("square", window_size=(20, 300))


@pytest.mark.parametrize("build, default", [
    (field.build_view, (field.PANEL_SIZE[0] * 2, field.PANEL_SIZE[1])),
    (viewer_p2p.build_view, viewer_p2p.WINDOW_SIZE)])
def test_both_views_take_no_window_size_as_their_default(build, default):
    view = build("square", resolution=10, window_size=None, off_screen=True)
    try:
        assert tuple(view.plotter.window_size) == tuple(default)
    finally:
        view.close()


def test_window_pixels_and_cage_arguments():
    assert vcli.window_pixels(np.array([400, 300])) == (400, 300)  # numpy integers are integers
    assert vcli.window_pixels(None) is None
    cage = coords.Cage(shapes.square())
    assert vcli.cage(cage) is cage
    np.testing.assert_array_equal(vcli.cage(shapes.l_shape()).vertices, vcli.cage("l_shape").vertices)


def test_main_list(capsys):
    assert field.main(["--list"]) == 0
    out = capsys.readouterr().out
    for name in coords.available() + sorted(shapes.BUILTIN):
        assert name in out
    assert "biharmonic_bem  (beta)" in out


def test_errors(tmp_path):
    png = ["--screenshot", str(tmp_path / "x.png"), *SMALL_ARGS]
    no_beta = r"edge=1 asks for a beta field, but scheme 'mean_value' has no beta"
    with pytest.raises(ValueError, match=no_beta):
        field.main(["--scheme", "mean_value", "--edge", "1", *png])
    with pytest.raises(ValueError, match=r"vertex=6 is out of range: the cage has 6 vertices \(0 to 5\)"):
        field.main(["--vertex", "6", *png])
    with pytest.raises(ValueError, match=r"edge=-1 is out of range: the cage has 6 edges"):
        field.main(["--edge", "-1", *png])
    with pytest.raises(ValueError, match=r"unknown scheme 'nope'; available: "):
        field.main(["--scheme", "nope", *png])
    with pytest.raises(ValueError, match=r"cage 'nope' is neither a built-in cage \(comb, flower"):
        field.main(["--cage", "nope", *png])
    with pytest.raises(ValueError, match=r"--screenshot: directory .* does not exist"):
        field.main(["--screenshot", str(tmp_path / "missing" / "x.png")])
    with pytest.raises(ValueError, match=r"--screenshot must name a .png file"):
        field.main(["--screenshot", str(tmp_path / "x.jpg")])
    with pytest.raises(ValueError, match=r"vertex=1 and edge=2 were both given; choose one"):
        field.build_view("l_shape", vertex=1, edge=2, **SMALL)
    with pytest.raises(TypeError, match=r"vertex must be an integer"):
        field.build_view("l_shape", vertex=1.5, **SMALL)
    with pytest.raises(ValueError, match=r"resolution must be >= 4"):
        field.build_view("l_shape", resolution=2)
    with pytest.raises(ValueError, match=r"argument --edge: not allowed with argument --vertex"):
        field.main(["--vertex", "1", "--edge", "2"])  # argparse's error, raised, not printed
    cage_file = tmp_path / "c.json"
    cage_file.write_text(json.dumps(shapes.square().tolist()))
    with pytest.raises(ValueError, match=r"loop=1 is out of range"):
        field.main(["--cage", str(cage_file), "--loop", "1", *png])


# ------------------------------------------------------------------ command line errors
def one_error_line(capsys, argv, pattern):
    """cli(argv) returns 2 with exactly one stderr line ``viewer: error: ...`` matching ``pattern``."""
    return cli_checks.one_error_line(capsys, field.cli, argv, "viewer", pattern)


def test_no_window_is_an_error_that_says_to_use_screenshot(capsys, monkeypatch):
    cli_checks.no_window_is_an_error(capsys, monkeypatch, field.cli, ["--cage", "l_shape"], "viewer",
                                     r"--screenshot FILE")


def test_cli_reports_other_mistakes_as_one_line(capsys, tmp_path):
    one_error_line(capsys, ["--scheme", "nope"], r"unknown scheme 'nope'; available: ")
    one_error_line(capsys, ["--cage", "nope", "--screenshot", str(tmp_path / "x.png")],
                   r"cage 'nope' is neither a built-in cage")


def test_cli_reports_argparse_errors_as_one_line(capsys):
    one_error_line(capsys, ["--vertex", "1", "--edge", "2"], r"argument --edge: not allowed with argument --vertex")
    one_error_line(capsys, ["--window-size", "big"], r"argument --window-size: expected WIDTHxHEIGHT")


def test_cli_screenshot_still_works(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    target = tmp_path / "x.png"
    assert field.cli(["--cage", "square", *SMALL_ARGS, "--screenshot", str(target)]) == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY decides only on Linux")
def test_no_display_from_the_command_line():
    cli_checks.no_display_from_the_command_line("compare.viewer", ["--cage", "l_shape"], "viewer")
