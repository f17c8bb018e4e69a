"""The p2p view's scripted drag, off screen: frames and per-frame solve times.

``--replay STEPS --out DIR`` (:func:`replay`): control point ``--drag-point`` (default 0)
moves linearly by ``--drag dx,dy`` (default ``(0, DRAG_FRACTION * diameter)``) over STEPS
frames, frame k at the fraction (k + 1) / STEPS of the displacement, every solve warm-started
from the previous one (frame 0 from the rest state).  It writes ``frame_000.png``, ... and
``drag.json`` with the per-frame targets, iterations, residual, energy and seconds of the solve
(plus, for reference, the seconds of ``res.map`` on the mesh and of the scene update, rendering
excluded).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from coords._validate import integer

#: Default scripted drag: the first control point moves up by this fraction of the diameter.
DRAG_FRACTION = 0.25


def replay(view, steps: int, out, drag=None, point: int = 0) -> list[dict]:
    """Replay the scripted drag (module docstring) on ``view``, a
    :class:`~coords.compare.viewer.p2p.view.P2PView`: writes ``frame_%03d.png`` and
    ``drag.json`` into ``out``; returns the per-frame records.  A failed solve ends the replay:
    the frames so far and the error are still written to ``drag.json``, then it re-raises."""
    steps = integer(steps, "steps", minimum=1)
    point = integer(point, "drag point", minimum=0)
    if point >= len(view.control_points):
        raise ValueError(f"--drag-point {point}: there are only {len(view.control_points)} "
                         f"control points (0 to {len(view.control_points) - 1})")
    drag = (np.array([0.0, DRAG_FRACTION * view.cage.diameter]) if drag is None
            else np.asarray(drag, dtype=float))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rest = view.targets.copy()
    records, error = [], None
    try:
        for k in range(steps):
            targets = rest.copy()
            targets[point] += (k + 1) / steps * drag
            start = time.perf_counter()
            r = view.solve(targets, render=False)  # the screenshot renders
            redraw = time.perf_counter() - start - r.seconds
            name = f"frame_{k:03d}.png"
            view.screenshot(str(out / name))
            records.append({"frame": k, "file": name, "targets": targets.tolist(),
                            "iterations": int(r.iterations), "residual": float(r.residual),
                            "energy": float(r.energy), "seconds": float(r.seconds),
                            "map_seconds": float(view.map_seconds),
                            "redraw_seconds": float(redraw)})
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        summary = {
            "cage_vertices": view.cage.vertices.tolist(), "method": view.method,
            "options": {k: (v if isinstance(v, (int, float, str, type(None))) else repr(v))
                        for k, v in view.deformer.params.items()},
            "diameter": float(view.cage.diameter),
            "control_points": view.control_points.tolist(), "drag_point": point,
            "drag": drag.tolist(), "steps": steps, "warm_started": True,
            "rest": {"iterations": int(view.history[0].iterations),
                     "residual": float(view.history[0].residual),
                     "seconds": float(view.history[0].seconds)},
            "frames": records,
        }
        if error is not None:
            summary["error"] = error
        (out / "drag.json").write_text(json.dumps(summary, indent=1))
    return records
