"""The window's widgets and their callbacks (the commands add them only for a window).

* :func:`add_field_widgets` -- sliders and check boxes of the coordinate view
  (:class:`coords.compare.viewer.field.FieldView`);
* :func:`add_control_point_widgets` -- one sphere widget per control point of the p2p view
  (:class:`coords.compare.viewer.p2p.view.P2PView`).

A widget cannot refuse a value, so a request the view refuses (an exception) becomes a status
message in the view and the previous picture stays.
"""

from __future__ import annotations

import coords

from .scene import with_z

#: Height of the control-point spheres above the (z = 0) shape.
SPHERE_Z = 0.04


def _guarded(view, **request) -> bool:
    """``view.select(**request)``; a refused request becomes ``view.show_status``. Returns
    whether it was accepted."""
    try:
        view.select(**request)
        return True
    except Exception as exc:  # noqa: BLE001  (a scheme that fails to build must not end the window)
        view.show_status(f"{type(exc).__name__}: {exc}")
        return False


def add_field_widgets(view) -> dict:
    """Sliders for the scheme and the index, check boxes for β and the deformed view.

    They sit at the bottom of panel 1, whose view is moved up to make room.  pyvista places
    slider ends in coordinates normalised to the panel, check boxes in window pixels (panel
    1 starts at the window's left edge, so these are panel pixels too).

    Parameters
    ----------
    view : coords.compare.viewer.field.FieldView

    Returns
    -------
    dict of str to vtk widget
        ``"scheme"`` and ``"index"`` (sliders), ``"beta"`` and, with a deformation panel,
        ``"deformed"`` (check boxes).
    """
    p = view.plotter
    names = coords.available()
    width, height = p.window_size
    panel_width = width // view.panels
    widgets = {}

    def sync_beta_box():
        # after a refusal the β box must show what is drawn
        widgets["beta"].GetRepresentation().SetState(int(view.kind == "edge"))

    def on_scheme(name):
        if view.kind == "edge" and not coords.scheme_class(name).hermite:
            # fall back to the vertex field, and say so
            if _guarded(view, scheme=name, vertex=view.index):
                view.show_status(f"{name} has no beta: showing alpha_{view.index}")
        else:
            _guarded(view, scheme=name)
        if "beta" in widgets:
            sync_beta_box()

    def on_index(value):
        index = int(round(value))
        if index != view.index:
            _guarded(view, **{view.kind: index})

    def on_beta(flag):
        if flag and not coords.scheme_class(view.scheme).hermite:
            view.show_status(f"{view.scheme} has no beta coordinates")
        else:
            _guarded(view, **{"edge" if flag else "vertex": view.index})
        sync_beta_box()

    # pyvista calls a slider's callback once on creation, which draws and changes the
    # active panel: select panel 1 before each widget
    p.subplot(0, 0)
    widgets["scheme"] = p.add_text_slider_widget(on_scheme, names, value=names.index(view.scheme),
                                                 pointa=(0.05, 0.22), pointb=(0.62, 0.22), style="modern")
    p.subplot(0, 0)
    widgets["index"] = p.add_slider_widget(on_index, rng=[0, view.cage.m - 1], value=view.index,
                                           title="vertex / edge index", fmt="%.0f", pointa=(0.05, 0.06),
                                           pointb=(0.62, 0.06), style="modern", interaction_event="always")
    size, x = 20, int(0.68 * panel_width)
    boxes = [("beta", "beta (edge)", on_beta, view.kind == "edge")]
    if view.deform:
        boxes.append(("deformed", "deformed", lambda flag: _guarded(view, deformed=flag), view.deformed))
    for row, (key, text, callback, value) in enumerate(boxes):
        y = int(0.05 * height) + row * (size + 10)
        p.subplot(0, 0)
        widgets[key] = p.add_checkbox_button_widget(callback, value=value, position=(x, y), size=size)
        p.add_text(text, position=(x + size + 6, y + 2), font_size=9, name=f"{key} label")
    # move the cage up, out of the widgets' way
    p.subplot(0, 0)
    (x0, y0), (x1, y1) = view.cage.vertices.min(axis=0), view.cage.vertices.max(axis=0)
    p.reset_camera(bounds=(x0, x1, y0 - 0.5 * (y1 - y0), y1, 0.0, 0.0))
    p.camera.zoom(0.9)
    return widgets


def add_control_point_widgets(view, color: str, radius: float) -> list:
    """One sphere widget per control point of ``view``, at its target; dragging one calls
    ``view.move(index, (x, y))``, with the sphere held at height ``SPHERE_Z``.

    Parameters
    ----------
    view : coords.compare.viewer.p2p.view.P2PView
    color : str
    radius : float
        Sphere radius in shape units.

    Returns
    -------
    list of vtkSphereWidget
        In control-point order.
    """
    def on_move(center, index, widget):
        if abs(center[2] - SPHERE_Z) > 1e-12:  # keep the spheres in the plane
            widget.SetCenter(center[0], center[1], SPHERE_Z)
        view.move(index, center[:2])

    widgets = view.plotter.add_sphere_widget(
        on_move, center=with_z(view.targets, SPHERE_Z), radius=radius, color=color,
        selected_color="gold", pass_widget=True, test_callback=False, interaction_event="always")
    return list(widgets) if isinstance(widgets, (list, tuple)) else [widgets]
