"""What every experiment shares: output files with parameters and versions, and claims.

Each experiment writes ``NAME.json`` (parameters, measured values, claims and the libraries'
release versions) and ``NAME.png`` beside it; both are committed and do not change when the
experiment is run again with the same libraries. What changes from run to run -- wall-clock
timings, the time of the run, the libraries' full (patch) versions -- goes to
``timings/NAME.json`` (and timing figures to ``timings/NAME.png``) under the same output folder,
which git ignores.
"""

from __future__ import annotations

import json
import platform
import re
import time
from importlib import metadata
from pathlib import Path

import numpy as np

PACKAGES = ("numpy", "scipy", "libigl", "numba", "matplotlib", "trimesh", "pyvista")


#: Where the volatile part of each run goes, relative to the output folder (git ignores it).
TIMINGS_DIR = "timings"


def versions() -> dict:
    """Full library versions of this run, e.g. ``{"numpy": "2.1.3", ...}`` (None: not installed)."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


#: Keys that hold wall-clock measurements, wherever they sit in a result: ``seconds``,
#: ``precompute_seconds``, ``median_ms_per_frame``, ``fem_over_bem_time_at_1e-3``, ...
TIMING_KEY = re.compile(r"(^|_)(seconds|ms|time)(_|$)")


def split_timings(result):
    """``(result without its timing keys, the timings at the same paths)``.

    Walks dicts and lists; a dict entry whose key matches :data:`TIMING_KEY` moves to the
    timings, with the dicts and lists around it (lists keep their length, entries without
    timings become ``None``)."""
    if isinstance(result, dict):
        kept, timings = {}, {}
        for key, value in result.items():
            if isinstance(key, str) and TIMING_KEY.search(key):
                timings[key] = value
                continue
            kept[key], inner = split_timings(value)
            if inner is not None:
                timings[key] = inner
        return kept, (timings or None)
    if isinstance(result, (list, tuple)):
        pairs = [split_timings(v) for v in result]
        inner = [t for _, t in pairs]
        return [k for k, _ in pairs], (inner if any(t is not None for t in inner) else None)
    return result, None


def release_versions() -> dict:
    """The libraries' release (major.minor) versions, e.g. ``{"numpy": "2.1", ...}``: what the
    committed JSON records, so a patch release does not rewrite every file."""
    return {name: None if full is None else ".".join(full.split(".")[:2])
            for name, full in versions().items()}


def claim(text: str, metric: str, value: float, threshold: float, holds: bool, **extra) -> dict:
    """One measured claim: ``holds`` is decided by the caller from value and threshold."""
    entry = {"claim": text, "metric": metric, "value": float(value), "threshold": float(threshold),
             "holds": bool(holds)}
    entry.update(extra)
    return entry


#: Why a claim of the paper fails here, one of four, with what each means (the
#: docs' failures page shows these texts).
CATEGORY_MEANINGS = {
    "implementation": "our code was wrong (found by an independent check; then fixed: a failing "
                      "claim should not stay here)",
    "setup": "the paper does not give the figure's set-up numerically; under another plausible "
             "reading, fixed before measuring, the claim holds (the readings are reported)",
    "metric": "the measured quantity did not capture what the claim says; a better one is "
              "reported beside it",
    "method": "the claim fails with correct code, a fitting metric and every reasonable set-up: "
              "a finding about the paper",
}
CATEGORIES = tuple(CATEGORY_MEANINGS)


def explain(claims: list, whys: dict) -> list:
    """Attach a ``category`` (one of :data:`CATEGORIES`) and a one-paragraph ``why`` to the
    claims that fail (a claim that holds is left as it is).

    Parameters
    ----------
    claims : list of dict
        Claims as made by :func:`claim`; changed in place (and returned).
    whys : dict
        Claim text -> ``(category, why)``.  Every text must be one of the claims' (a renamed
        claim must not leave its explanation behind unnoticed).

    Raises
    ------
    ValueError
        For a text that names no claim, an unknown category or an empty why.
    """
    by_text = {c["claim"]: c for c in claims}
    for text, (category, why) in whys.items():
        if text not in by_text:
            raise ValueError(f"whys: no claim {text!r} among the claims")
        if category not in CATEGORIES:
            raise ValueError(f"whys: category of {text!r} must be one of {', '.join(CATEGORIES)}, "
                             f"got {category!r}")
        if not str(why).strip():
            raise ValueError(f"whys: the why of {text!r} is empty")
        if not by_text[text]["holds"]:  # only failing claims are explained
            by_text[text]["category"] = category
            by_text[text]["why"] = " ".join(str(why).split())
    return claims


def category_counts(claims) -> dict:
    """Failing claims per category (:data:`CATEGORIES`, then ``unexplained``)."""
    counts = dict.fromkeys(CATEGORIES + ("unexplained",), 0)
    for c in claims:
        if not c["holds"]:
            counts[c.get("category") or "unexplained"] += 1
    return counts


def module_whys(name: str) -> dict:
    """The ``WHY`` dict (claim text -> (category, why)) of experiment ``name``'s module, or {}."""
    from . import EXPERIMENTS

    if name not in EXPERIMENTS:
        return {}
    from . import load

    return dict(getattr(load(name), "WHY", {}) or {})


#: Significant digits kept in the JSON files: far below any claim's tolerance, and enough above
#: double precision that last-bit differences (threaded BLAS sums in another order) do not
#: rewrite a committed file.
DIGITS = 12


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(f"{float(obj):.{DIGITS}g}")
    return obj


def _save(figure, path: Path) -> None:
    import matplotlib.pyplot as plt

    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_result(out_dir, name: str, result: dict, figure=None, timing_figure=None) -> dict:
    """Write one experiment's output into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created if missing).
    name : str
        The experiment's name: the files are ``NAME.json`` and ``NAME.png``.
    result : dict
        Parameters, measured values and claims. Entries whose key names a wall-clock measurement
        (:data:`TIMING_KEY`) are moved to ``timings/NAME.json`` (with the time of the run and the
        full library versions); the rest must be deterministic for given libraries.
    figure : matplotlib Figure, optional
        Saved as ``NAME.png`` (and closed).
    timing_figure : matplotlib Figure, optional
        A figure drawn from the timings, saved as ``timings/NAME.png``.

    Returns
    -------
    dict
        The result as given, timings included, with ``experiment``, ``versions`` and ``figure``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    volatile = out / TIMINGS_DIR
    volatile.mkdir(exist_ok=True)
    full = dict(result)
    result, timings = split_timings(full)
    result.setdefault("experiment", name)
    result["versions"] = release_versions()
    if figure is not None:
        _save(figure, out / f"{name}.png")
        result["figure"] = f"{name}.png"
    run = {"experiment": name, "written": time.strftime("%Y-%m-%d %H:%M:%S"),
           "versions": versions(), "timings": timings or {}}
    if timing_figure is not None:
        _save(timing_figure, volatile / f"{name}.png")
        run["figure"] = f"{TIMINGS_DIR}/{name}.png"
    (out / f"{name}.json").write_text(json.dumps(_jsonable(result), indent=2) + "\n")
    (volatile / f"{name}.json").write_text(json.dumps(_jsonable(run), indent=2) + "\n")
    return {**full, **{k: result[k] for k in ("experiment", "versions", "figure") if k in result}}


# ---------------------------------------------------------------- the two BEM formulations
#: The BEM formulations the method experiments show side by side: the library's accurate
#: default, and the paper's own two-stage recipe (Sec. 4.3; coords.bem.system.PaperSystem).
FORMULATIONS = ("consistent", "paper")
#: How claims, metrics and figure panels name them.
LABELS = {"consistent": "consistent", "paper": "paper's recipe"}
#: Refinement ladders: the consistent formulation refines the largest sub-edge length from
#: twice its default to a quarter of it, the paper's the equally spaced virtual vertices per edge.
SUBEDGE_FACTORS = (2.0, 1.0, 0.5, 0.25)
PAPER_LADDER = (1, 3, 7, 15)


def ladders(cage) -> dict:
    """The refinement ladders of both formulations on ``cage``: formulation -> list of option
    dicts (``max_subedge_length`` is relative to the diameter, so its steps depend on the cage:
    :data:`SUBEDGE_FACTORS` times the default, rounded to 12 digits)."""
    from coords.bem.scheme import default_subedge_length
    from coords.cage import as_cage

    default = default_subedge_length(as_cage(cage))
    return {"consistent": [{"max_subedge_length": float(f"{f * default:.12g}")} for f in SUBEDGE_FACTORS],
            "paper": [{"virtual_vertices_per_edge": k} for k in PAPER_LADDER]}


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
    """The options of a BEM scheme as used (``params``: those of its formulation, defaults
    resolved), its number of sub-edges and its h."""
    p = dict(scheme.params)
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
