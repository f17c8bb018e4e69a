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
