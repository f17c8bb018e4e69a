"""What the point-to-point experiments (paper Sec. 5.4, Figs. 1, 7, 9, 11) share: a scripted,
warm-started drag per method, Jacobians of any map by central differences, and the panels.

Jacobians are taken by central differences of ``result.map`` (step ``FD_STEP`` × diameter)
for every method alike, so that the mesh methods (piecewise linear, whose Jacobian jumps
between triangles) and the smooth ones are measured by the same rule at the same points.
"""

from __future__ import annotations

import numpy as np

import coords.p2p as p2p
from coords.compare.plotting import HANDLE_COLOR, TARGET_COLOR, checker_mesh, draw_cage, draw_deformed, figure_title

#: Central-difference step for map Jacobians, relative to the shape's diameter.
FD_STEP = 1e-4


def drag(deformer, frames) -> tuple[p2p.P2PResult, list[dict]]:
    """Solve for each (b, 2) target array in ``frames`` in turn, warm-started from the previous
    frame; returns the last result and per-frame iterations / residual / seconds."""
    result, log = None, []
    for targets in frames:
        result = deformer.solve(targets, warm_start=result)
        log.append({"iterations": result.iterations, "residual": result.residual,
                    "seconds": result.seconds, "energy": result.energy})
    return result, log


def run_methods(methods, cage, points, frames, measure) -> tuple[dict, dict, dict]:
    """Every method dragged through ``frames`` (``drag``) from the control ``points``.

    Parameters
    ----------
    methods : sequence of str
        ``coords.p2p`` method names.
    cage : Cage
    points : (b, 2) float
        Control points.
    frames : list of (b, 2) float
        Targets of the control points, frame by frame.
    measure : callable
        ``measure(result, log) -> dict``: the experiment's measurements of one method's last
        result (``log``: the per-frame list of ``drag``).

    Returns
    -------
    measured : dict
        Per method, ``measure``'s dict plus ``residual`` (of the last frame) and ``drag`` (log).
    results : dict
        Per method, the last ``P2PResult``.
    deformers : dict
        Per method, its deformer (to solve the rest pose for the source panel).
    """
    measured, results, deformers = {}, {}, {}
    for method in methods:
        deformers[method] = p2p.make(method, cage, points)
        result, log = drag(deformers[method], frames)
        results[method] = result
        measured[method] = {**measure(result, log), "residual": result.residual, "drag": log}
    return measured, results, deformers


#: How the point-to-point experiments describe the scheme behind ``thickness`` (our method).
THICKNESS_SCHEME = "biharmonic_bem (defaults)"


def result_dict(paper: str, shape: str, setup: str, points, frames, methods, quick: bool,
                measured: dict, claims: list, **parameters) -> dict:
    """The result of a point-to-point experiment for ``_common.write_result``: the paper's text,
    the set-up (shape, control points, last targets, steps, methods, ``parameters``), the
    measurements and the claims."""
    return {
        "paper": paper,
        "parameters": {"shape": shape, "setup": setup, "control_points": points,
                       "targets": frames[-1], "steps": len(frames), "methods": methods,
                       **parameters, "thickness_scheme": THICKNESS_SCHEME, "quick": quick},
        "measured": measured, "claims": claims,
    }


def jacobians(result: p2p.P2PResult, points: np.ndarray, diameter: float) -> np.ndarray:
    """(N, 2, 2) Jacobians ``J[n, a, b] = ∂f_a/∂x_b`` of ``result.map`` by central differences;
    ``points`` must lie at least ``FD_STEP`` × diameter inside the shape."""
    h = FD_STEP * diameter
    columns = []
    for axis in (0, 1):
        shift = np.zeros(2)
        shift[axis] = h
        columns.append((result.map(points + shift) - result.map(points - shift)) / (2 * h))
    return np.stack(columns, axis=-1)


def circle_points(centre: np.ndarray, radius: float, count: int = 24) -> np.ndarray:
    """(count, 2) points on a circle."""
    angle = 2 * np.pi * np.arange(count) / count
    return centre + radius * np.column_stack([np.cos(angle), np.sin(angle)])


def jacobian_spread(jac: np.ndarray) -> float:
    """max ‖J - J̄‖_F / ‖J̄‖_F over a set of Jacobians (J̄ their mean): 0 for a locally affine
    map; around a point where the map is smooth it is O(radius); a kink or a spike at the
    point (the Jacobian has no limit there) keeps it O(1) however small the circle."""
    mean = jac.mean(axis=0)
    return float(np.linalg.norm(jac - mean, axis=(1, 2)).max() / np.linalg.norm(mean))


def draw_result(ax, cage, tri, result, title, show_cage=True):
    """One panel: the checkerboard of ``tri`` (a ``coords.compare.plotting.checker_mesh``) at its
    mapped position, the control points' targets, and the target cage of cage-based methods."""
    draw_deformed(ax, tri, result.map(tri.points))
    if show_cage and result.target_vertices is not None:
        draw_cage(ax, result.target_vertices, color=TARGET_COLOR, lw=0.8)
    ax.plot(result.targets[:, 0], result.targets[:, 1], "o", color=HANDLE_COLOR, ms=5)
    ax.set_title(title)


def draw_panels(axes, cage, tri, deformers, points, results, titles, xlim, ylim, suptitle, figure, top):
    """The figure of a point-to-point experiment: the source panel (the ``thickness`` deformer
    with the control points left where they are) and one panel per method in ``titles``
    (method -> title; the target cage drawn for ``thickness``, the cage-based one), all with the
    same axis limits, under the figure title ``suptitle`` with the paper's ``figure`` number
    (the panels laid out below ``top``, a fraction of the figure height)."""
    rest = deformers["thickness"].solve(points)
    draw_result(axes[0], cage, tri, rest, "source", show_cage=False)
    for ax, (method, title) in zip(axes[1:], titles.items()):
        draw_result(ax, cage, tri, results[method], title, show_cage=method == "thickness")
    for ax in axes:
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
    fig = axes[0].figure
    figure_title(fig, suptitle, figure)
    fig.tight_layout(rect=(0, 0, 1, top))


def sample_mesh(cage, quick: bool, period: float):
    """The plotting mesh, a checkerboard of squares of side ``period`` (its vertices are for
    drawing, not for measuring)."""
    return checker_mesh(cage, period, 50 if quick else 140)


def polyline_length(curve: np.ndarray) -> float:
    """Length of a polyline (N, 2)."""
    return float(np.linalg.norm(np.diff(curve, axis=0), axis=1).sum())


def turning_angle(curve: np.ndarray) -> float:
    """Total absolute turning (degrees) of a polyline (N, 2)."""
    seg = np.diff(curve, axis=0)
    angle = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    return float(np.degrees(np.abs(np.diff(angle)).sum()))


def area_ratio(result, points: np.ndarray, diameter: float) -> float:
    """Mean det J over (uniform) samples of a region: its area after / before."""
    return float(np.mean(np.linalg.det(jacobians(result, points, diameter))))


def segment(a, b, count: int = 40) -> np.ndarray:
    """(count, 2) points from a to b."""
    s = np.linspace(0.0, 1.0, count)[:, None]
    return (1 - s) * np.asarray(a, float) + s * np.asarray(b, float)
