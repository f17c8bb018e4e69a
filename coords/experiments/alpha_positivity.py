"""How often are the α coordinates non-negative, beyond each scheme's measured error?  A sweep over
random polygons, one dask task each.

Paper (Weber, Poranne, Gotsman 2012, Sec. 3/Fig. 3): biharmonic α "tend to be positive in the
majority of cases".  This study measures it.

Set-up (the generator, samples and strict counts fixed before any outcome was seen; the
noise-aware metric added after the strict count was seen to score the provably non-negative
harmonic coordinates 0.66-1.0, i.e. to count discretisation noise):

* Generator: ``polygon(seed, index, size, kind)`` below, from ``coords.shapes.random``.  Polygon
  ``index`` of a sweep with master ``SEED`` = 2012 has size ``sizes(SEED, n)[index]`` (drawn
  uniformly from 4..64 by ``np.random.default_rng(SEED)``) and kind ``KINDS[index % 3]``:

  - ``"convex"``: the vertices of ``random_star_polygon`` projected onto the unit circle (random
    angular gaps, points in convex position), redrawn until ``well_shaped``;
  - ``"star"``: ``random_star_polygon`` (star-shaped, generally non-convex), redrawn until
    ``well_shaped``;
  - ``"simple"``: ``first_well_shaped`` (2-opt untangled random simple polygons, often neither
    convex nor star-shaped).

  Each polygon's own seed is ``SeedSequence([SEED, index])``'s first 32-bit word, so polygon
  ``index`` does not depend on the number of polygons or on the scheduler.  ``well_shaped`` is
  called with ``first_well_shaped``'s tolerances (1% of the diameter, 5°).
* Samples: ``cage.sample_interior(SAMPLES=300, seed=polygon seed)`` (uniform in the area), keeping
  the points at least ``MARGIN_REL`` = 1% of the cage diameter from the boundary
  (``cage.boundary_distance``): 201-291 of the 300 are kept on the committed sweep.  Means over
  the samples are therefore area fractions (of the polygon less that margin).
* Schemes, each at the library's defaults: ``biharmonic_bem`` in the consistent formulation and in
  the paper's recipe (``formulation="paper"``), ``mean_value``, ``hermite_mean_value``,
  ``harmonic_bem`` (consistent) and ``igl_biharmonic`` (libigl's Wang et al. 2015 point-handle
  coordinates, a different method with the same name).

The noise: ε of a scheme on a polygon is its estimated error there, ``SAFETY`` = 2 times the
maximum over the samples x and columns j of |α_j(x) - α_j^coarse(x)|, against a solve ``COARSENING``-fold coarser (:data:`COARSE`:
the consistent BEM with sub-edges twice as long (also across narrow gaps), the paper's recipe with 1 virtual vertex per edge
instead of 3, Hermite mean value with 6 quadrature nodes instead of 12, igl_biharmonic on a mesh of
4x the default triangle area); ``mean_value`` is closed form (ε = 0, the strict sign).  The
coarser solve's error bounds the default's if the error falls under refinement; that is checked
on three polygons of the sweep (:data:`CALIBRATION`, one of each kind, 8-18 vertices) against
:data:`REFERENCES` -- the lightning schemes (``biharmonic_lightning``, ``harmonic_lightning``:
independent rational fits whose boundary residual is 1e-8-1e-6) for the BEM, the refined scheme
for the others -- as ``measured["noise"]["error_over_estimate"]`` (largest true error / ε; at
most 1 if ε bounds the error).

Per polygon and scheme, with ε that scheme's error:

* ``positive_area_fraction`` (the noise-aware metric): the sign is judged only where
  |α_j(x)| > ε; of those (x, j), the fraction with α_j(x) > 0, i.e. Σ_j area{α_j > ε} /
  Σ_j area{|α_j| > ε};  ``decided_fraction``: the fraction of (x, j) with |α_j(x)| > ε;
* ``negative_mass`` = Σ_j ∫ min(α_j, 0) / Σ_j ∫ |α_j| (a number in (-1/2, 0]: Σ_j α_j = 1) and
  ``negative_mass_beyond_noise``, the same with only the values α_j < -ε in the numerator;
  ``measurably_negative``: some α_j(x) < -ε;
* the strict counts, kept: ``positive_fraction`` = mean over (x, j) of [α_j(x) >= 0],
  ``all_positive_fraction`` = fraction of samples where every α_j(x) >= 0, ``min_alpha``.

Per scheme, over polygons: medians and means of these, the fraction of polygons that are
measurably negative, and the same per kind.  The metric's check (``measured["metric_check"]``,
tested): the harmonic coordinates (exact α >= 0 on every polygon) must be measurably negative on
no polygon, and mean value coordinates on no convex polygon.

Claims (threshold fixed with the study): "biharmonic α tend to be positive in the majority of
cases" holds for a formulation if the median over polygons of ``positive_area_fraction`` exceeds
``MAJORITY`` = 0.5; one claim for the consistent formulation (the library default) and one for
the paper's recipe.  The strict median (``median_positive_fraction``) is reported beside it.

Dask: one task per polygon (``polygon_task``, a pure function of (seed, index, size, kind)
returning a small dict of numbers; before them, one ``calibration_task`` per calibration polygon),
gathered in index order, so the result does not depend on the scheduler or the number of
workers.  Default: a ``LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``
(``--workers N``: N processes instead); quick mode defaults to dask's synchronous scheduler (no
cluster start-up) unless ``--workers`` is given.  Each finished polygon is appended to
``OUT/timings/alpha_positivity_progress.jsonl``; ``--resume`` reuses the rows there and computes
only the others (a long sweep stopped early goes on where it stopped).  ``python -m experiments
alpha_positivity --scheduler ADDRESS`` (or ``python -m experiments.alpha_positivity --scheduler
ADDRESS``) sends the same tasks to an existing ``dask.distributed`` scheduler; ``--scheduler
sync|threads`` uses dask's local schedulers.  ``python -m experiments.alpha_positivity --scaling
N`` times N and 2N polygons on a fresh 2-worker local cluster and extrapolates the cost of a
10,000-polygon sweep, from the wall times and from the tasks' CPU times (:func:`scaling`; written
to the git-ignored timings folder).

Full run: ``POLYGONS`` = 9 polygons, the committed run (``--polygons N`` for another count,
written to the git-ignored ``paper_figs/quick/`` unless ``--out`` is given).  The 200-polygon sweep
is committed beside it, in ``paper_figs/alpha_positivity_200/`` (``--polygons 200 --out
paper_figs/alpha_positivity_200``: about an hour of CPU at the library's defaults, so not part of
``python -m experiments``; cost per polygon and memory: docs/findings.md); quick mode: the first ``QUICK_POLYGONS`` = 6 of the same
sequence with sizes capped at ``QUICK_MAX_SIZE`` = 12, checked on the first 2 (``QUICK_CALIBRATION``), same claims.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from contextlib import contextmanager

import numpy as np

NAME = "alpha_positivity"
PAPER = ("Sec. 3: the biharmonic coordinates α 'tend to be positive in the majority of cases' "
         "(no proof of positivity).")
SEED = 2012
MIN_SIZE, MAX_SIZE = 4, 64
KINDS = ("convex", "star", "simple")
SAMPLES = 300
MARGIN_REL = 0.01
MAJORITY = 0.5
#: How long to wait for a remote dask scheduler before giving up (dask's duration string).
CONNECT_TIMEOUT = "5s"
#: the committed full run (see the module docstring for why not 200)
POLYGONS = 9
#: own options that change what is computed -> their value in the committed full run: a run
#: with another value is not the committed result and, without --out, writes to the git-ignored
#: paper_figs/quick/ (``--scheduler`` only decides where the same tasks run)
SETUP_OPTIONS = {"polygons": POLYGONS}
#: Polygons of the sweep on which ε is checked against the references: an 18-vertex star, an
#: 8-vertex convex and an 8-vertex simple polygon (indices 1, 3, 17), one of each kind, picked
#: for the references' cost (the lightning fits on larger simple polygons, 25-31 vertices, take
#: minutes each).
CALIBRATION = (1, 3, 17)
QUICK_POLYGONS = 6
QUICK_CALIBRATION = (0, 1)
QUICK_MAX_SIZE = 12
#: The sweep whose cost ``--scaling`` extrapolates.
SCALING_TARGET = 10_000
WELL_SHAPED = {"min_rel": 0.01, "min_angle_deg": 5.0}

#: label -> (registered scheme, options): every scheme at the library's defaults
SCHEMES = {
    "biharmonic_bem (consistent)": ("biharmonic_bem", {"formulation": "consistent"}),
    "biharmonic_bem (paper)": ("biharmonic_bem", {"formulation": "paper"}),
    "mean_value": ("mean_value", {}),
    "hermite_mean_value": ("hermite_mean_value", {}),
    "harmonic_bem (consistent)": ("harmonic_bem", {"formulation": "consistent"}),
    "igl_biharmonic": ("igl_biharmonic", {}),
}
BIHARMONIC = {"consistent": "biharmonic_bem (consistent)", "paper": "biharmonic_bem (paper)"}
HARMONIC = "harmonic_bem (consistent)"
#: The coarser solves (COARSENING times coarser) and the references of the calibration
#: (COARSENING times finer, or independent).
COARSENING = 4
#: ε = SAFETY x max |α - α_coarse|: the coarse solves' difference alone fell short of the true
#: error by up to a factor 1.24 on a first 12-vertex check (the consistent BEM's error does not
#: halve with every halving of the sub-edges near corners); the calibration reports the margin.
SAFETY = 2.0
#: label -> options of the coarser solve whose difference from the default solve (times SAFETY)
#: is the scheme's estimated error ε on a polygon; None: closed form, ε = 0.  The BEM with sub-edges
#: twice as long (consistent; library defaults 0.06 of the radius and, across narrow gaps, 0.1
#: of the gap: with the gap refinement kept, a 33-vertex simple polygon's harmonic α went to
#: -1.1e-5 against an estimate of 7.6e-6) or one virtual vertex per
#: edge instead of 3 (paper's recipe), Hermite mean value with 6 instead of 12 quadrature nodes,
#: igl_biharmonic on a mesh of COARSENING times the default triangle area (a value "k x default"
#: is that multiple of the option's default on each polygon, filled in by :func:`scaled_default`).
COARSE = {
    "biharmonic_bem (consistent)": {"max_subedge_length": "2 x default", "gap_factor": 0.2},
    "biharmonic_bem (paper)": {"virtual_vertices_per_edge": 1},
    "mean_value": None,
    "hermite_mean_value": {"quadrature_order": 6},
    "harmonic_bem (consistent)": {"max_subedge_length": "2 x default", "gap_factor": 0.2},
    "igl_biharmonic": {"max_triangle_area": f"{COARSENING} x default"},
}
#: label -> (reference scheme, options) the error is measured against on the calibration
#: polygons: the lightning schemes (independent rational fits, boundary residual 1e-8-1e-6) for
#: the BEM, the refined scheme for the others (Hermite mean value with 48 quadrature nodes,
#: igl_biharmonic at 1/COARSENING of the default triangle area).  A lightning fit that stops
#: short of tol=1e-8 still sits far below the BEM errors: accepted (``not_converged="warn"``).
REFERENCES = {
    "biharmonic_bem (consistent)": ("biharmonic_lightning", {"not_converged": "warn"}),
    "biharmonic_bem (paper)": ("biharmonic_lightning", {"not_converged": "warn"}),
    "mean_value": None,
    "hermite_mean_value": ("hermite_mean_value", {"quadrature_order": 48}),
    "harmonic_bem (consistent)": ("harmonic_lightning", {"not_converged": "warn"}),
    "igl_biharmonic": ("igl_biharmonic", {"max_triangle_area": f"1/{COARSENING} x default"}),
}


def scaled_default(name: str, cage, options: dict) -> dict:
    """``options`` with every value "k x default" replaced by k times the option's default on
    ``cage`` (``max_subedge_length`` and ``max_triangle_area``, whose defaults depend on it)."""
    from fractions import Fraction

    from coords.bem.scheme import default_subedge_length
    from coords.fem.scheme import default_max_triangle_area

    defaults = {"max_subedge_length": default_subedge_length,
                "max_triangle_area": default_max_triangle_area}
    out = dict(options)
    for key, value in options.items():
        if isinstance(value, str) and value.endswith(" x default"):
            out[key] = float(Fraction(value.split(" x ")[0])) * defaults[key](cage)
    return out


# ---------------------------------------------------------------- the generator
def polygon_seed(seed: int, index: int) -> int:
    """The seed of polygon ``index`` of the sweep with master ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0])


def sizes(seed: int, n: int, max_size: int = MAX_SIZE) -> list[int]:
    """Vertex counts of the first n polygons (uniform on MIN_SIZE..MAX_SIZE, capped at max_size)."""
    drawn = np.random.default_rng(seed).integers(MIN_SIZE, MAX_SIZE + 1, size=n)
    return [int(min(s, max_size)) for s in drawn]


def schedule(seed: int, n: int, max_size: int = MAX_SIZE) -> list[tuple[int, int, int, str]]:
    """(seed, index, size, kind) of every polygon of the sweep."""
    return [(int(seed), i, s, KINDS[i % len(KINDS)]) for i, s in enumerate(sizes(seed, n, max_size))]


def polygon(seed: int, index: int, size: int, kind: str) -> np.ndarray:
    """(size, 2) vertices of polygon ``index`` (see the module docstring)."""
    from coords.shapes.random import first_well_shaped, random_star_polygon, well_shaped

    s = polygon_seed(seed, index)
    if kind == "simple":
        return first_well_shaped(s, size, **WELL_SHAPED)
    if kind not in ("convex", "star"):
        raise ValueError(f"unknown polygon kind {kind!r}; available: {', '.join(KINDS)}")
    rng = np.random.default_rng(s)
    while True:
        v = random_star_polygon(rng, size)
        if kind == "convex":
            v = v / np.linalg.norm(v, axis=1)[:, None]
        if well_shaped(v, **WELL_SHAPED):
            return v


def samples(seed: int, index: int, cage) -> np.ndarray:
    """(n, 2) interior samples of polygon ``index``: SAMPLES uniform draws, those at least
    MARGIN_REL of the diameter from the boundary kept."""
    pts = cage.sample_interior(SAMPLES, seed=polygon_seed(seed, index))
    return pts[cage.boundary_distance(pts) >= MARGIN_REL * cage.diameter]


def _single_threaded(function, *args):
    """``function(*args)`` with one BLAS thread, as on a dask.distributed worker, so that the
    dense solves round the same way in the client process and on any worker."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return function(*args)


# ---------------------------------------------------------------- the noise
def coarse_options(label: str, cage) -> dict | None:
    """Options of the coarser solve whose difference from the default estimates ``label``'s error
    on ``cage`` (:data:`COARSE`; None: closed form)."""
    options = COARSE[label]
    if options is None:
        return None
    name, base = SCHEMES[label]
    return {**base, **scaled_default(name, cage, options)}


def alphas(cage, pts) -> dict:
    """label -> (α at the defaults, ε): every scheme's (n, m) α at ``pts`` and its estimated error
    on this polygon, SAFETY x max |α - α_coarse| over the samples and columns (0 for a closed
    form)."""
    import coords

    out = {}
    for label, (name, options) in SCHEMES.items():
        alpha = coords.make(name, cage, **options)(pts).alpha
        coarse = coarse_options(label, cage)
        eps = 0.0 if coarse is None else SAFETY * float(np.abs(alpha - coords.make(name, cage, **coarse)(pts).alpha).max())
        out[label] = alpha, eps
    return out


def calibration_task(seed: int, index: int, size: int, kind: str) -> dict:
    """On polygon ``index``: each scheme's error max_{x, j} |α_j(x) - α_j^ref(x)| against
    :data:`REFERENCES` beside its estimate ε (:func:`alphas`): a pure function of its arguments."""
    return _single_threaded(_calibration_task, seed, index, size, kind)


def _calibration_task(seed, index, size, kind):
    import coords
    from coords.convergence import ConvergenceWarning

    cage = coords.Cage(polygon(seed, index, size, kind))
    pts = samples(seed, index, cage)
    references, out = {}, {}
    for label, (alpha, eps) in alphas(cage, pts).items():
        ref = REFERENCES[label]
        if ref is None:
            continue
        ref_name, ref_options = ref
        ref_options = scaled_default(ref_name, cage, ref_options)
        key = (ref_name, tuple(sorted(ref_options.items())))
        if key not in references:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)  # accepted: REFERENCES
                references[key] = coords.make(ref_name, cage, **ref_options)(pts).alpha
        out[label] = {"error": float(np.abs(alpha - references[key]).max()), "estimate": eps}
    return {"index": int(index), "size": int(size), "kind": kind, "samples": int(len(pts)), "schemes": out}


# ---------------------------------------------------------------- per polygon
def sign_numbers(alpha: np.ndarray, eps: float) -> dict:
    """The positivity numbers of one scheme's (n, m) α on one polygon's area samples, with ε the
    scheme's error (module docstring).  ``positive_area_fraction`` is None where no value is
    above the noise."""
    alpha = np.asarray(alpha, dtype=float)
    decided = np.abs(alpha) > eps
    negative = alpha < -eps
    total = np.abs(alpha).sum()
    nonneg = alpha >= 0
    return {"positive_area_fraction": float((alpha[decided] > 0).mean()) if decided.any() else None,
            "decided_fraction": float(decided.mean()),
            "negative_mass": float(np.minimum(alpha, 0).sum() / total),
            # summed like negative_mass (same order), so that it is never below it by rounding
            "negative_mass_beyond_noise": float(np.where(negative, alpha, 0.0).sum() / total),
            "measurably_negative": bool(negative.any()),
            "positive_fraction": float(nonneg.mean()),
            "all_positive_fraction": float(nonneg.all(axis=1).mean()),
            "min_alpha": float(alpha.min())}


def polygon_task(seed: int, index: int, size: int, kind: str) -> dict:
    """Positivity numbers of every scheme on polygon ``index`` (:func:`sign_numbers`, with each
    scheme's estimated error ε on this polygon, :func:`alphas`): a pure function of its
    arguments."""
    return _single_threaded(_polygon_task, seed, index, size, kind)


def _polygon_task(seed, index, size, kind):
    import coords

    cage = coords.Cage(polygon(seed, index, size, kind))
    pts = samples(seed, index, cage)
    out = {"index": int(index), "size": int(size), "kind": kind, "samples": int(len(pts)),
           "convex": bool(np.all(cage.interior_angles <= np.pi + 1e-12)), "schemes": {}}
    for label, (alpha, eps) in alphas(cage, pts).items():
        out["schemes"][label] = {"epsilon": eps, **sign_numbers(alpha, eps)}
    return out


def timed_polygon_task(seed: int, index: int, size: int, kind: str) -> dict:
    """:func:`polygon_task` with its own wall and CPU time (``task_seconds``,
    ``task_cpu_seconds``: moved to the git-ignored timings by ``write_result``)."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = polygon_task(seed, index, size, kind)
    out["task_seconds"] = time.perf_counter() - wall
    out["task_cpu_seconds"] = time.process_time() - cpu
    return out


# ---------------------------------------------------------------- the dask sweep
LOCAL_SCHEDULERS = ("sync", "synchronous", "threads")


#: Worker processes of the default local cluster.
WORKERS = 2


def _check_workers(workers, scheduler) -> int:
    """``workers`` as an int (None: :data:`WORKERS`): a positive integer, and only for the default
    local cluster."""
    if workers is None:
        return WORKERS
    if not isinstance(workers, (int, np.integer)) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers: expected a positive integer, got {workers!r}")
    if scheduler is not None:
        raise ValueError(f"workers: sets the size of the default local cluster; with scheduler "
                         f"{scheduler!r} the workers are that scheduler's (give one or the other)")
    return int(workers)


@contextmanager
def computing(scheduler=None, workers: int | None = None, on_done=None):
    """A function ``compute(jobs) -> list`` that runs ``function(*args)`` for every job
    ``(function, args)``, one dask task each, all submitted at once, results in job order; the
    cluster (if any) lives as long as the ``with`` block.

    scheduler: None (a LocalCluster of ``workers`` single-threaded processes), "sync"/"synchronous"
    or "threads" (dask's local schedulers) or the address of a running dask.distributed scheduler.
    A scheduler that cannot be reached raises ``ValueError`` naming ``scheduler``; ``workers``
    (None: :data:`WORKERS`) given with a ``scheduler`` raises ``ValueError`` naming ``workers``.
    ``on_done(position, result)``, if given, is called in the client as each job finishes (in
    job order for the local schedulers), so that a long sweep leaves its finished rows behind."""
    import dask

    workers = _check_workers(workers, scheduler)

    def delayed(jobs):
        return [dask.delayed(function, pure=True)(*args) for function, args in jobs]

    if scheduler in LOCAL_SCHEDULERS:
        name = "sync" if scheduler.startswith("sync") else "threads"

        def compute_locally(jobs):
            results = list(dask.compute(*delayed(jobs), scheduler=name))
            for position, result in enumerate(results if on_done is not None else ()):
                on_done(position, result)
            return results

        yield compute_locally
        return
    from distributed import Client, LocalCluster, as_completed

    def compute_on(client):
        def compute(jobs):
            futures = client.compute(delayed(jobs))
            if on_done is None:
                return list(client.gather(futures))
            positions = {}
            for i, future in enumerate(futures):
                positions.setdefault(future.key, []).append(i)
            results = [None] * len(futures)
            for future in as_completed(futures):  # each result fetched once, as it finishes
                result = future.result()
                for i in positions.pop(future.key, ()):
                    results[i] = result
                    on_done(i, result)
            return results
        return compute

    if scheduler is None:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            yield compute_on(client)
        return
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(f"scheduler: expected None, {', '.join(LOCAL_SCHEDULERS)} or a scheduler "
                         f"address such as tcp://host:8786, got {scheduler!r}")
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(f"scheduler: cannot connect to dask scheduler {scheduler!r}: {reason}") from None
    with client:
        yield compute_on(client)


def sweep(tasks, scheduler=None, function=None) -> list[dict]:
    """``function(*task)`` (default :func:`polygon_task`, tasks (seed, index, size, kind))
    for every task, one dask task each, in task order, on ``scheduler`` (:func:`computing`)."""
    function = polygon_task if function is None else function
    with computing(scheduler) as compute:
        return compute([(function, t) for t in tasks])


# ---------------------------------------------------------------- summary, figure, result
#: Per-polygon numbers summarised over polygons by their median.
MEDIANS = ("epsilon", "positive_area_fraction", "decided_fraction", "negative_mass", "negative_mass_beyond_noise",
           "positive_fraction", "min_alpha")


def _summary(rows: list[dict], label: str) -> dict:
    numbers = [r["schemes"][label] for r in rows]
    out = {"polygons": len(rows)}
    for key in MEDIANS:
        values = np.array([n[key] for n in numbers if n[key] is not None], dtype=float)
        out[f"median_{key}"] = float(np.median(values)) if len(values) else None
    paf = [n["positive_area_fraction"] for n in numbers if n["positive_area_fraction"] is not None]
    out["undecided_polygons"] = len(numbers) - len(paf)
    out["mean_positive_area_fraction"] = float(np.mean(paf)) if paf else None
    out["min_positive_area_fraction"] = float(np.min(paf)) if paf else None
    out["mean_positive_fraction"] = float(np.mean([n["positive_fraction"] for n in numbers]))
    out["mean_all_positive_fraction"] = float(np.mean([n["all_positive_fraction"] for n in numbers]))
    out["measurably_negative_fraction"] = float(np.mean([n["measurably_negative"] for n in numbers]))
    out["any_negative_fraction"] = float(np.mean([n["min_alpha"] < 0 for n in numbers]))
    out["min_alpha"] = float(min(n["min_alpha"] for n in numbers))
    return out


def summarize(rows: list[dict]) -> dict:
    """Per scheme: the summaries over all polygons and per kind."""
    measured = {}
    for label in SCHEMES:
        entry = {**_summary(rows, label), "max_epsilon": max(r["schemes"][label]["epsilon"] for r in rows),
                 "by_kind": {}}
        for kind in KINDS:
            sel = [r for r in rows if r["kind"] == kind]
            if sel:
                entry["by_kind"][kind] = _summary(sel, label)
        measured[label] = entry
    return measured


def metric_check(rows: list[dict]) -> dict:
    """Polygons on which coordinates that are provably non-negative come out measurably
    negative (must be none): the harmonic BEM everywhere, mean value on the convex polygons;
    beside them the strict count (any α < 0)."""
    convex = [r for r in rows if r["convex"]]
    return {"harmonic_measurably_negative": sum(r["schemes"][HARMONIC]["measurably_negative"] for r in rows),
            "harmonic_strictly_negative": sum(r["schemes"][HARMONIC]["min_alpha"] < 0 for r in rows),
            "harmonic_min_positive_area_fraction": min(r["schemes"][HARMONIC]["positive_area_fraction"]
                                                       for r in rows),
            "harmonic_min_strict_positive_fraction": min(r["schemes"][HARMONIC]["positive_fraction"]
                                                         for r in rows),
            "convex_polygons": len(convex),
            "mean_value_convex_measurably_negative": sum(r["schemes"]["mean_value"]["measurably_negative"]
                                                         for r in convex)}


def _kept_range(rows) -> str:
    kept = [r["samples"] for r in rows]
    return f"{min(kept)}–{max(kept)}" if min(kept) != max(kept) else f"{kept[0]}"


def figure(rows: list[dict]):
    """(a) per-polygon positive area fraction beyond noise, with the strict count beside it;
    (b) negative mass beyond noise and strict; (c) the most negative α against polygon size,
    with each scheme's -ε."""
    from coords.compare.plotting import plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    labels = list(SCHEMES)
    ticks = [f"{lab}\nmedian ε = {np.median([r['schemes'][lab]['epsilon'] for r in rows]):.1g}"
             for lab in labels]
    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(17, 7), layout="constrained",
                                        gridspec_kw={"width_ratios": [1.15, 1, 1.25]})
    pos = np.arange(1, len(labels) + 1)

    def paired(ax, key_aware, key_strict):
        aware = [[r["schemes"][lab][key_aware] for r in rows if r["schemes"][lab][key_aware] is not None]
                 or [np.nan] for lab in labels]
        strict = [[r["schemes"][lab][key_strict] for r in rows] for lab in labels]
        for data, shift, colour in ((aware, 0.18, "C0"), (strict, -0.18, "0.65")):
            ax.boxplot(data, positions=pos + shift, widths=0.3, orientation="horizontal", showmeans=False,
                       patch_artist=True, manage_ticks=False,
                       boxprops={"facecolor": colour, "alpha": 0.8}, medianprops={"color": "k"},
                       flierprops={"markersize": 3})
        ax.set_yticks(pos, ticks, fontsize=8)
        ax.set_ylim(0.4, len(labels) + 0.6)
        ax.invert_yaxis()
        ax.grid(True, axis="x", lw=0.3, alpha=0.6)

    paired(ax0, "positive_area_fraction", "positive_fraction")
    ax0.axvline(MAJORITY, color="r", ls="--", lw=1)
    ax0.set_xlabel("per-polygon area fraction where α_j > 0")
    ax0.set_title("(a) sign of α_j: beyond noise vs strict", fontsize=10)
    ax0.legend(handles=[Patch(color="C0", label="judged only where |α_j| > ε"),
                        Patch(color="0.65", label="strict count (α_j ≥ 0)"),
                        Line2D([], [], color="r", ls="--", label=f"majority ({MAJORITY})")],
               loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)
    paired(ax1, "negative_mass_beyond_noise", "negative_mass")
    ax1.set_yticks(pos, [""] * len(labels))
    ax1.set_xlabel("negative mass Σ_j ∫min(α_j, 0) / Σ_j ∫|α_j|")
    ax1.set_title("(b) negative mass: beyond noise (α_j < −ε) vs all", fontsize=10)
    ax1.legend(handles=[Patch(color="C0", label="only α_j < −ε counted"), Patch(color="0.65", label="all α_j < 0")],
               loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8)
    markers = {"convex": "o", "star": "^", "simple": "s"}
    for c, lab in enumerate(labels):
        for kind, mk in markers.items():
            sel = [r for r in rows if r["kind"] == kind]
            ax2.scatter([r["size"] for r in sel], [r["schemes"][lab]["min_alpha"] for r in sel],
                        marker=mk, s=16, color=f"C{c}", alpha=0.7)
    ax2.set_yscale("symlog", linthresh=1e-4)
    ax2.axhline(0, color="k", lw=0.8)
    ax2.set_xlabel("polygon size (vertices)")
    ax2.set_ylabel("most negative α_j(x) over the samples (symlog)")
    ax2.set_title("(c) most negative α_j(x) on each polygon vs its size", fontsize=10)
    handles = [Line2D([], [], color=f"C{c}", marker="o", ls="none", label=lab) for c, lab in enumerate(labels)]
    handles += [Line2D([], [], color="0.3", marker=mk, ls="none", label=kind) for kind, mk in markers.items()]
    ax2.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3)
    kinds = ", ".join(f"{sum(r['kind'] == k for r in rows)} {k}" for k in KINDS)
    fig.suptitle(f"Positivity of α (paper Sec. 3, Fig. 3): {len(rows)} random polygons "
                 f"({min(r['size'] for r in rows)}–{max(r['size'] for r in rows)} vertices; {kinds}), "
                 f"{SAMPLES} samples drawn, {_kept_range(rows)} kept ≥ {MARGIN_REL:.0%} of the diameter inside; "
                 f"\nε = a scheme's estimated error on the polygon ({SAFETY:g} max |α − α_coarser|, checked against "
                 f"lightning / refined references)", fontsize=10)
    return fig


def finished_rows(progress, jobs) -> list:
    """For every job ``(what, task)`` (``what`` "calibration" or "polygon", ``task`` (seed, index,
    size, kind)), its row from the progress log ``progress`` (a path; lines
    ``{what: row}``) if the log has one for the same index, size and kind, else None.  A line
    that does not parse (cut short when a sweep was stopped) is skipped."""
    import json
    from pathlib import Path

    found = {}
    path = Path(progress)
    for line in path.read_text().splitlines() if path.exists() else ():
        try:
            ((what, row),) = json.loads(line).items()
            found[(what, row["index"], row["size"], row["kind"])] = row
        except (ValueError, AttributeError, KeyError, TypeError):
            continue
    return [found.get((what, task[1], task[2], task[3])) for what, task in jobs]


def study(out_dir, quick: bool = False, scheduler=None, polygons: int | None = None,
          workers: int | None = None, resume: bool = False) -> dict:
    """The calibration, the sweep and their outputs; ``run`` with a choice of scheduler, polygon
    count and local-cluster size.  Each polygon's row is appended to
    ``out_dir/timings/alpha_positivity_progress.jsonl`` as it finishes (git-ignored; a sweep
    stopped early leaves the rows it finished); ``resume``: the rows already in that log are
    reused (:func:`finished_rows`; the tasks are pure functions of their arguments, so the
    result is the same as without) and only the others computed."""
    import json
    from pathlib import Path

    from ._common import claim, write_result

    n = polygons if polygons is not None else (QUICK_POLYGONS if quick else POLYGONS)
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise ValueError(f"polygons: expected a positive integer, got {n!r}")
    cluster_size = _check_workers(workers, scheduler)
    if scheduler is None and quick and workers is None:
        scheduler = "sync"
    max_size = QUICK_MAX_SIZE if quick else MAX_SIZE
    chosen = QUICK_CALIBRATION if quick else CALIBRATION
    calibration_polygons = [schedule(SEED, max(chosen) + 1, max_size)[i] for i in chosen]
    k = len(chosen)
    tasks = schedule(SEED, int(n), max_size)
    print(f"{NAME}: {n} polygons and the references on {k} of them, {len(tasks) + k} dask tasks ...",
          flush=True)
    progress = Path(out_dir) / "timings" / f"{NAME}_progress.jsonl"
    jobs = [("calibration", t) for t in calibration_polygons] + [("polygon", t) for t in tasks]
    done = finished_rows(progress, jobs) if resume else [None] * len(jobs)
    todo = [i for i, row in enumerate(done) if row is None]
    if resume:
        print(f"{NAME}: --resume: {len(jobs) - len(todo)} of {len(jobs)} tasks from {progress}", flush=True)

    def log(position, row):
        with progress.open("a") as stream:
            stream.write(json.dumps({jobs[todo[position]][0]: row}) + "\n")

    functions = {"calibration": calibration_task, "polygon": timed_polygon_task}
    start = time.perf_counter()
    if todo:
        with computing(scheduler, workers, on_done=log) as compute:
            # the log is started once the scheduler is reached: a refused option writes nothing
            progress.parent.mkdir(parents=True, exist_ok=True)
            if not resume:
                progress.write_text("")
            # one submission: the calibration (the slow lightning references) runs beside the sweep
            for i, row in zip(todo, compute([(functions[jobs[i][0]], jobs[i][1]) for i in todo])):
                done[i] = row
    elapsed = time.perf_counter() - start
    calibration, rows = done[:k], done[k:]
    measured = summarize(rows)
    measured["samples_per_polygon"] = {"drawn": SAMPLES, "min": min(r["samples"] for r in rows),
                                       "max": max(r["samples"] for r in rows)}
    measured["noise"] = {
        "how": f"ε of a scheme on a polygon: {SAFETY:g} x max over the samples x and columns j of "
               "|α_j(x) - α_j^coarse(x)|, "
               "the coarser solve of COARSE (0: closed form); checked on the calibration polygons "
               "(CALIBRATION) against the references: error = max |α_j - α_j^ref|, which ε must "
               "bound (error_over_estimate <= 1)",
        "coarse": {lab: None if o is None else {"scheme": SCHEMES[lab][0], **o} for lab, o in COARSE.items()},
        "references": {lab: None if ref is None else {"scheme": ref[0], **ref[1]}
                       for lab, ref in REFERENCES.items()},
        "mesh_coarsening": (f"igl_biharmonic coarse: max_triangle_area = {COARSENING} x default; "
                            f"reference: default / {COARSENING}"),
        "calibration": calibration,
        "error_over_estimate": {lab: max((c["schemes"][lab]["error"] / c["schemes"][lab]["estimate"]
                                          if c["schemes"][lab]["estimate"] > 0 else float("inf"))
                                         for c in calibration) for lab in SCHEMES if REFERENCES[lab] is not None}}
    measured["metric_check"] = metric_check(rows)
    claims = []
    for formulation, label in BIHARMONIC.items():
        value = measured[label]["median_positive_area_fraction"]
        claims.append(claim(f"biharmonic α tend to be positive in the majority of cases ({formulation})",
                            "median over polygons of the area fraction where α_j > 0, the sign judged "
                            "only where |α_j| exceeds the scheme's measured error ε",
                            np.nan if value is None else value, MAJORITY,
                            value is not None and value > MAJORITY,
                            strict_median_positive_fraction=measured[label]["median_positive_fraction"],
                            median_epsilon=measured[label]["median_epsilon"]))
    result = {
        "paper": PAPER,
        "parameters": {"seed": SEED, "polygons": int(n), "full_run_polygons": POLYGONS,
                       "calibration_polygons": list(chosen), "sizes": [t[2] for t in tasks],
                       "kinds": [t[3] for t in tasks], "size_range": [MIN_SIZE, max_size],
                       "samples": SAMPLES, "margin_rel": MARGIN_REL, "well_shaped": WELL_SHAPED,
                       "schemes": {key: {"scheme": v[0], **v[1]} for key, v in SCHEMES.items()},
                       "scheduler": f"LocalCluster(n_workers={cluster_size}, threads_per_worker=1)"
                       if scheduler is None else str(scheduler), "quick": bool(quick)},
        "measured": measured,
        "per_polygon": rows,
        "sweep_seconds": elapsed,
        "claims": claims,
    }
    return write_result(out_dir, NAME, result, figure(rows))


def run(out_dir, quick: bool = False, scheduler=None, polygons: int | None = None,
        workers: int | None = None, resume: bool = False) -> dict:
    """The sweep (:func:`study`); ``scheduler``, ``polygons``, ``workers`` and ``resume`` are
    this experiment's own options (:func:`add_arguments`)."""
    return study(out_dir, quick=quick, scheduler=scheduler, polygons=polygons, workers=workers,
                 resume=resume)


def extrapolate(seconds: dict, tasks_timed: dict, target: int, workers: int) -> dict:
    """The two extrapolations of :func:`scaling` from its two runs: ``seconds`` {N: wall seconds}
    (two counts N1 < N2), ``tasks_timed`` {N: [{"seconds", "cpu_seconds"} per polygon]}.

    ``target_seconds`` = a + b ``target`` with t(N) = a + b N through the two runs;
    ``target_cpu_seconds`` = ``target`` x the mean task CPU time of the N2 run, and
    ``target_wall_per_worker_seconds`` = that / ``workers``."""
    (n1, t1), (n2, t2) = sorted(seconds.items())
    per_polygon = (t2 - t1) / (n2 - n1)
    overhead = t1 - per_polygon * n1
    cpu = float(np.mean([t["cpu_seconds"] for t in tasks_timed[n2]]))
    return {"polygons": [n1, n2], "wall_seconds": [t1, t2],
            "per_polygon_seconds": per_polygon, "overhead_seconds": overhead,
            "target_polygons": int(target), "target_seconds": overhead + per_polygon * target,
            "cpu_seconds_per_polygon": cpu,
            "task_seconds_per_polygon": float(np.mean([t["seconds"] for t in tasks_timed[n2]])),
            "target_cpu_seconds": cpu * target, "target_wall_per_worker_seconds": cpu * target / workers,
            "tasks": [tasks_timed[n1], tasks_timed[n2]]}


def scaling(n: int, out_dir=None, target: int = SCALING_TARGET, workers: int | None = None) -> dict:
    """The cost of a ``target``-polygon sweep, extrapolated two ways from the first ``n`` and the
    first ``2n`` polygons of the sweep, each run timed on a fresh ``LocalCluster(n_workers=workers,
    threads_per_worker=1)`` (default :data:`WORKERS`; warmed up by two small tasks, so that
    start-up and compilation are not counted):

    * ``target_seconds``: wall time t(N) = a + b N fitted through the two runs;
    * ``target_cpu_seconds``: the mean task CPU time of the 2n polygons times ``target`` (what the
      sweep costs whatever the machine's load), and ``target_wall_per_worker_seconds``: that over
      the workers, the wall time of an idle cluster that keeps its workers busy.

    The per-polygon cost varies a lot (narrow polygons refine into many sub-edges), so both are
    means over the first 2n polygons, and the wall fit is decided by the slowest polygon when n is
    small.  The load averages (``os.getloadavg``) before and after each run are recorded.
    Written to ``out_dir/timings/alpha_positivity_scaling.json`` if ``out_dir`` is given."""
    import json
    import os
    from pathlib import Path

    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise ValueError(f"scaling: expected a positive integer, got {n!r}")
    size = _check_workers(workers, None)
    tasks = schedule(SEED, 2 * int(n))
    seconds, load, tasks_timed = {}, {}, {}
    for count in (int(n), 2 * int(n)):
        with computing(None, size) as compute:
            compute([(polygon_task, (SEED, 3, 8, "convex")), (polygon_task, (SEED, 4, 10, "star"))])  # warm-up
            before = os.getloadavg()
            start = time.perf_counter()
            rows = compute([(timed_polygon_task, t) for t in tasks[:count]])
            seconds[count] = time.perf_counter() - start
            load[count] = {"before": list(before), "after": list(os.getloadavg())}
            tasks_timed[count] = [{"seconds": r["task_seconds"], "cpu_seconds": r["task_cpu_seconds"]} for r in rows]
        print(f"{NAME} scaling: {count} polygons in {seconds[count]:.1f} s ({size} workers; load average "
              f"{load[count]['before'][0]:.1f} before, {load[count]['after'][0]:.1f} after)", flush=True)
    out = extrapolate(seconds, tasks_timed, target, size)
    if out["per_polygon_seconds"] <= 0:
        # the slowest polygon (narrow ones cost minutes) or the machine's load decided both
        # times: the fit says nothing
        print(f"{NAME} scaling: t({2 * n}) <= t({n}): no growth measured; use a larger N", flush=True)
    out = {"command": f"python -m experiments.alpha_positivity --scaling {n}"
                      + ("" if workers is None else f" --workers {size}"),
           "cluster": f"LocalCluster(n_workers={size}, threads_per_worker=1, processes=True)",
           "load_average": list(load.values()), **out,
           "sizes": [t[2] for t in tasks], "kinds": [t[3] for t in tasks]}
    if out_dir is not None:
        folder = Path(out_dir) / "timings"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{NAME}_scaling.json").write_text(json.dumps(out, indent=2) + "\n")
    return out


def _positive_int(text: str) -> int:
    """argparse type of ``--polygons``."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def add_arguments(parser) -> None:
    """This experiment's own options, for ``python -m experiments alpha_positivity`` and
    ``python -m experiments.alpha_positivity`` (the ``dest`` of each is a keyword of :func:`run`)."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="dask.distributed scheduler address (tcp://host:port), or sync/threads; "
                             "default: a local 2-process cluster (sync in --quick mode)")
    parser.add_argument("--polygons", type=_positive_int, metavar="N",
                        help=f"number of polygons (default {POLYGONS}, quick {QUICK_POLYGONS})")
    parser.add_argument("--workers", type=_positive_int, metavar="N",
                        help=f"worker processes of the local cluster (default {WORKERS}; "
                             "not with --scheduler)")
    parser.add_argument("--resume", action="store_true",
                        help="reuse the polygons already finished in OUT/timings/alpha_positivity_progress.jsonl "
                             "(a sweep stopped early) and compute only the others")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(str(message).split())}\n")


def main(argv=None) -> int:
    """``python -m experiments.alpha_positivity``: this experiment alone; returns the exit status.
    Command-line mistakes are one line ``python -m experiments.alpha_positivity: error: ...``
    and exit status 2 (``SystemExit``)."""
    from coords._progress import heartbeat

    from .__main__ import output_folder, unwritable_reason

    parser = _Parser(prog="python -m experiments.alpha_positivity", description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--quick", action="store_true",
                        help="reduced sweep, for tests; writes to paper_figs/quick/ (git-ignored) unless --out")
    parser.add_argument("--out", help="output folder (default: paper_figs/, or paper_figs/quick/ with --quick)")
    parser.add_argument("--scaling", type=_positive_int, metavar="N",
                        help=f"instead of the study: time N and 2N polygons on a local cluster (--workers, default {WORKERS}) "
                             f"and extrapolate to {SCALING_TARGET:,} (written to OUT/timings/)")
    args = parser.parse_args(argv)
    off_setup = args.polygons is not None and args.polygons != POLYGONS
    out = output_folder(args.out, args.quick or off_setup)
    reason = unwritable_reason(out)
    if reason is not None:
        parser.error(f"--out: {reason}")
    if off_setup and not args.quick and args.out is None and args.scaling is None:
        print(f"--polygons {args.polygons} without --out: not the committed set-up, writing to {out} "
              "(git-ignored)", flush=True)
    if args.scaling is not None:
        if args.scheduler is not None:
            parser.error("--scheduler: --scaling times its own fresh local clusters (size: --workers)")
        s = scaling(args.scaling, out, workers=args.workers)
        workers = s["cluster"].split("n_workers=")[1].split(",")[0]
        print(f"{s['cpu_seconds_per_polygon']:.1f} CPU s per polygon (mean of {s['polygons'][1]}) -> "
              f"{s['target_polygons']:,} polygons: {s['target_cpu_seconds'] / 3600:.1f} CPU h, "
              f"{s['target_wall_per_worker_seconds'] / 3600:.1f} h on {workers} idle workers")
        if s["per_polygon_seconds"] <= 0:
            return 1
        print(f"wall fit: {s['per_polygon_seconds']:.2f} s per polygon, {s['overhead_seconds']:.1f} s overhead -> "
              f"{s['target_polygons']:,} polygons: {s['target_seconds'] / 3600:.2f} h on {workers} workers")
        return 0
    try:
        with heartbeat("alpha_positivity", stream=sys.stdout):  # a line every 30 s
            result = study(out, quick=args.quick, scheduler=args.scheduler, polygons=args.polygons,
                           workers=args.workers, resume=args.resume)
    except ValueError as exc:
        if str(exc).startswith(("scheduler:", "workers:")):
            parser.error(f"--{exc}")
        raise
    for c in result["claims"]:
        print(f"{c['claim']}: {c['value']:.3f} vs {c['threshold']} -> {'holds' if c['holds'] else 'does not hold'}")
    print(f"{result['parameters']['polygons']} polygons in {result['sweep_seconds']:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
