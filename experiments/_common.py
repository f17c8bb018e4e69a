"""What every experiment shares: output files with parameters and versions, and claims."""

from __future__ import annotations

import json
import platform
import time
from importlib import metadata
from pathlib import Path

import numpy as np

PACKAGES = ("numpy", "scipy", "libigl", "numba", "matplotlib", "trimesh", "pyvista")


def versions() -> dict:
    """Library versions of this run (for the JSON beside each figure)."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def claim(text: str, metric: str, value: float, threshold: float, holds: bool, **extra) -> dict:
    """One measured claim: ``holds`` is decided by the caller from value and threshold."""
    entry = {"claim": text, "metric": metric, "value": float(value), "threshold": float(threshold),
             "holds": bool(holds)}
    entry.update(extra)
    return entry


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_result(out_dir, name: str, result: dict, figure=None) -> dict:
    """Write ``NAME.json`` (and ``NAME.png`` from a matplotlib figure) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = dict(result)
    result.setdefault("experiment", name)
    result["versions"] = versions()
    result["written"] = time.strftime("%Y-%m-%d %H:%M:%S")
    if figure is not None:
        figure.savefig(out / f"{name}.png", dpi=110)
        import matplotlib.pyplot as plt

        plt.close(figure)
        result["figure"] = f"{name}.png"
    (out / f"{name}.json").write_text(json.dumps(_jsonable(result), indent=2) + "\n")
    return result


# ---------------------------------------------------------------- the two BEM formulations
#: The BEM formulations the method experiments show side by side: the library's accurate
#: default, and the paper's own two-stage recipe (Sec. 4.3; coords.bem.system.PaperSystem).
FORMULATIONS = ("consistent", "paper")
#: How claims, metrics and figure panels name them.
LABELS = {"consistent": "consistent", "paper": "paper's recipe"}
#: Refinement ladders: the consistent formulation refines with the largest sub-edge length
#: (relative to the cage radius), the paper's with equally spaced virtual vertices per edge.
LADDERS = {"consistent": [{"subedge_length": s} for s in (0.12, 0.06, 0.03, 0.015)],
           "paper": [{"virtual_vertices": k} for k in (1, 3, 7, 15)]}


def bem(name: str, cage, formulation: str = "consistent", **options):
    """``coords.make(name, cage, formulation=formulation, **options)`` for a BEM scheme."""
    import coords

    return coords.make(name, cage, formulation=formulation, **options)


def labelled(text: str, formulation: str) -> str:
    """A claim or panel text with its formulation: ``"text (consistent)"``."""
    return f"{text} ({LABELS[formulation]})"


def largest_subedge(scheme) -> float:
    """Largest sub-edge length of a BEM scheme's refined cage, in the user's units (its h)."""
    system = scheme.system
    return float(system.refined.edge_lengths.max() * system.scale)


def bem_settings(scheme) -> dict:
    """The options of a BEM scheme with the library defaults filled in, and its h."""
    from coords.bem import scheme as bem_scheme

    p = dict(scheme.params)
    if p["formulation"] == "paper":
        p["virtual_vertices"] = (bem_scheme.PAPER_VIRTUAL_VERTICES if p["virtual_vertices"] is None
                                 else p["virtual_vertices"])
        p.pop("subedge_length"), p.pop("gap_factor")
    else:
        for key, default in (("virtual_vertices", bem_scheme.DEFAULT_VIRTUAL_VERTICES),
                             ("subedge_length", bem_scheme.DEFAULT_SUBEDGE_LENGTH),
                             ("gap_factor", bem_scheme.DEFAULT_GAP_FACTOR)):
            if p[key] is None:
                p[key] = default
    p["sub_edges"] = int(scheme.system.n)
    p["largest_subedge"] = largest_subedge(scheme)
    return p


def off_virtual_vertices(schemes, edges, t, margin: float = 1e-6) -> np.ndarray:
    """Mask of the edge points (edge index, parameter t) that lie at least ``margin`` (in edge
    parameter) from every virtual vertex of every given BEM scheme (where derivatives are
    refused: ``scheme.system.virtual_vertex_parameters``)."""
    edges = np.asarray(edges)
    t = np.asarray(t, dtype=float)
    ok = np.ones(len(t), dtype=bool)
    for scheme in schemes:
        system = getattr(scheme, "system", None)
        if system is None or not hasattr(system, "virtual_vertex_parameters"):
            continue
        params = system.virtual_vertex_parameters
        for j in np.unique(edges):
            rows = edges == j
            if len(params[j]):
                ok[rows] &= np.abs(t[rows, None] - params[j][None, :]).min(axis=1) > margin
    return ok
