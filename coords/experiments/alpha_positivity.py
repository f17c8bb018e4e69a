"""How often are the α coordinates non-negative?  A sweep over random polygons, one dask task each.

Paper (Weber, Poranne, Gotsman 2012, Sec. 3/Fig. 3): biharmonic α "tend to be positive in the
majority of cases".  This study measures it.

Set-up (fixed before any outcome was seen):

* Generator: ``polygon(seed, index, size, kind)`` below, from ``coords.random_polygons``.  Polygon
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
* Samples: ``cage.sample_interior(SAMPLES=300, seed=polygon seed)``, keeping the points at
  least ``MARGIN_REL`` = 1% of the cage diameter from the boundary (``cage.boundary_distance``).
* Schemes: ``biharmonic_bem`` in the consistent formulation and in the paper's recipe
  (``formulation="paper"`` at its defaults), ``mean_value``, ``hermite_mean_value``,
  ``harmonic_bem`` (consistent) and ``igl_biharmonic`` (libigl's Wang et al. 2015 point-handle
  coordinates, a different method with the same name), each at its defaults except that the
  consistent BEM schemes use ``subedge_length`` = ``SUBEDGE_LENGTH`` = 0.25 instead of the
  library's 0.06: with 0.06 the set-up of a 32-gon takes ~18 s (1242 sub-edges) and the sweep
  would not fit in minutes on 2 cores; on a 32-gon probe the positive fraction was 0.526 at
  0.06, 0.12 and 0.531 at 0.25 (the sign pattern of α is a coarse property).
* Per polygon and scheme: ``positive_fraction`` = mean over samples x and columns j of
  [α_j(x) >= 0]; ``all_positive_fraction`` = fraction of samples where every α_j(x) >= 0;
  ``min_alpha`` = the most negative α_j(x).  Per scheme, over polygons: the median and mean of
  ``positive_fraction``, the mean of ``all_positive_fraction``, the fraction of polygons with
  any α < 0 (``any_negative_fraction``) and with any α < -``NEGATIVE_TOL`` = -1e-3
  (``any_below_tolerance_fraction``: negatives beyond discretisation noise, e.g. of the
  harmonic BEM, whose exact α are positive), the minimum of ``min_alpha``; also per kind.
  ``positive_fraction_tol`` (and its median) counts α >= -1e-3 instead: where exact α are
  exponentially small (far from vertex j in a non-convex polygon), the strict sign test counts
  discretisation noise; the claims use the strict test, fixed beforehand.

Claims (thresholds fixed before running): "biharmonic α tend to be positive in the majority of
cases" holds for a formulation if the median over polygons of ``positive_fraction`` exceeds
``MAJORITY`` = 0.5; one claim for the consistent formulation (the library default) and one for
the paper's recipe.  Every other scheme's numbers are in ``measured``.

Dask: one task per polygon (``polygon_task``, a pure function of (seed, index, size, kind)
returning a small dict of numbers), gathered in index order, so the result does not depend on
the scheduler or the number of workers.  Default: a ``LocalCluster(n_workers=2,
threads_per_worker=1, processes=True)``; quick mode defaults to dask's synchronous scheduler
(no cluster start-up).  ``python -m experiments alpha_positivity --scheduler ADDRESS`` (or
``python -m experiments.alpha_positivity --scheduler ADDRESS``) sends the same tasks to an
existing ``dask.distributed`` scheduler; ``--scheduler sync|threads`` uses
dask's local schedulers.

Full run: ``POLYGONS`` = 60 polygons; quick mode: the first ``QUICK_POLYGONS`` = 8 of the same
sequence with sizes capped at 24 (``QUICK_MAX_SIZE``), same claims.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

NAME = "alpha_positivity"
PAPER = ("Sec. 3: the biharmonic coordinates α 'tend to be positive in the majority of cases' "
         "(no proof of positivity).")
SEED = 2012
MIN_SIZE, MAX_SIZE = 4, 64
KINDS = ("convex", "star", "simple")
SAMPLES = 300
MARGIN_REL = 0.01
SUBEDGE_LENGTH = 0.25
MAJORITY = 0.5
#: How long to wait for a remote dask scheduler before giving up (dask's duration string).
CONNECT_TIMEOUT = "5s"
NEGATIVE_TOL = 1e-3
POLYGONS = 60
QUICK_POLYGONS = 8
#: own options that change what is computed -> their value in the committed full run: a run
#: with another value is not the committed result and, without --out, writes to the git-ignored
#: paper_figs/quick/ (``--scheduler`` only decides where the same tasks run)
SETUP_OPTIONS = {"polygons": POLYGONS}
QUICK_MAX_SIZE = 24
WELL_SHAPED = {"min_rel": 0.01, "min_angle_deg": 5.0}

#: label -> (registered scheme, options)
SCHEMES = {
    "biharmonic_bem (consistent)": ("biharmonic_bem", {"formulation": "consistent",
                                                       "subedge_length": SUBEDGE_LENGTH}),
    "biharmonic_bem (paper)": ("biharmonic_bem", {"formulation": "paper"}),
    "mean_value": ("mean_value", {}),
    "hermite_mean_value": ("hermite_mean_value", {}),
    "harmonic_bem (consistent)": ("harmonic_bem", {"formulation": "consistent",
                                                   "subedge_length": SUBEDGE_LENGTH}),
    "igl_biharmonic": ("igl_biharmonic", {}),
}
BIHARMONIC = {"consistent": "biharmonic_bem (consistent)", "paper": "biharmonic_bem (paper)"}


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
    from coords.random_polygons import first_well_shaped, random_star_polygon, well_shaped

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


def polygon_task(seed: int, index: int, size: int, kind: str) -> dict:
    """Positivity numbers of every scheme on polygon ``index``: a pure function of its arguments
    (single-threaded BLAS, as on a dask.distributed worker, so that the dense solves round the
    same way in the client process and on any worker)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _polygon_task(seed, index, size, kind)


def _polygon_task(seed: int, index: int, size: int, kind: str) -> dict:
    import coords

    cage = coords.Cage(polygon(seed, index, size, kind))
    pts = cage.sample_interior(SAMPLES, seed=polygon_seed(seed, index))
    pts = pts[cage.boundary_distance(pts) >= MARGIN_REL * cage.diameter]
    out = {"index": int(index), "size": int(size), "kind": kind, "samples": int(len(pts)),
           "convex": bool(np.all(cage.interior_angles <= np.pi + 1e-12)), "schemes": {}}
    for label, (name, options) in SCHEMES.items():
        alpha = coords.make(name, cage, **options)(pts).alpha
        nonneg = alpha >= 0
        out["schemes"][label] = {"positive_fraction": float(nonneg.mean()),
                                 "positive_fraction_tol": float((alpha >= -NEGATIVE_TOL).mean()),
                                 "all_positive_fraction": float(nonneg.all(axis=1).mean()),
                                 "min_alpha": float(alpha.min())}
    return out


# ---------------------------------------------------------------- the dask sweep
LOCAL_SCHEDULERS = ("sync", "synchronous", "threads")


def sweep(tasks, scheduler=None) -> list[dict]:
    """``polygon_task`` on every (seed, index, size, kind), one dask task each, in task order.

    scheduler: None (a 2-process LocalCluster), "sync"/"synchronous" or "threads" (dask's local
    schedulers) or the address of a running dask.distributed scheduler.  A scheduler that cannot
    be reached raises ``ValueError`` naming ``scheduler``."""
    import dask

    delayed = [dask.delayed(polygon_task, pure=True)(*t) for t in tasks]
    if scheduler in LOCAL_SCHEDULERS:
        return list(dask.compute(*delayed, scheduler="sync" if scheduler.startswith("sync") else "threads"))
    from distributed import Client, LocalCluster

    if scheduler is None:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            return list(client.gather(client.compute(delayed)))
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(f"scheduler: expected None, {', '.join(LOCAL_SCHEDULERS)} or a scheduler "
                         f"address such as tcp://host:8786, got {scheduler!r}")
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(f"scheduler: cannot connect to dask scheduler {scheduler!r}: {reason}") from None
    with client:
        return list(client.gather(client.compute(delayed)))


# ---------------------------------------------------------------- summary, figure, result
def summarize(rows: list[dict]) -> dict:
    measured = {}
    for label in SCHEMES:
        pf = np.array([r["schemes"][label]["positive_fraction"] for r in rows])
        ap = np.array([r["schemes"][label]["all_positive_fraction"] for r in rows])
        mn = np.array([r["schemes"][label]["min_alpha"] for r in rows])
        tol = np.array([r["schemes"][label]["positive_fraction_tol"] for r in rows])
        entry = {"median_positive_fraction": float(np.median(pf)), "mean_positive_fraction": float(pf.mean()),
                 "median_positive_fraction_tol": float(np.median(tol)),
                 "min_positive_fraction": float(pf.min()),
                 "mean_all_positive_fraction": float(ap.mean()),
                 "any_negative_fraction": float((mn < 0).mean()),
                 "any_below_tolerance_fraction": float((mn < -NEGATIVE_TOL).mean()),
                 "min_alpha": float(mn.min()),
                 "median_min_alpha": float(np.median(mn)), "by_kind": {}}
        for kind in KINDS:
            k = np.array([r["kind"] == kind for r in rows])
            if k.any():
                entry["by_kind"][kind] = {"polygons": int(k.sum()),
                                          "median_positive_fraction": float(np.median(pf[k])),
                                          "median_positive_fraction_tol": float(np.median(tol[k])),
                                          "mean_all_positive_fraction": float(ap[k].mean()),
                                          "any_negative_fraction": float((mn[k] < 0).mean()),
                                          "any_below_tolerance_fraction": float((mn[k] < -NEGATIVE_TOL).mean()),
                                          "min_alpha": float(mn[k].min())}
        measured[label] = entry
    return measured


def figure(rows: list[dict]):
    from coords.compare.plotting import plt

    labels = list(SCHEMES)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(14, 5.5))
    data = [[r["schemes"][lab]["positive_fraction"] for r in rows] for lab in labels]
    ax0.boxplot(data, orientation="horizontal", showmeans=True)
    ax0.set_yticks(range(1, len(labels) + 1), labels)
    ax0.axvline(MAJORITY, color="r", ls="--", lw=1, label=f"majority threshold {MAJORITY}")
    ax0.set_xlabel("per-polygon fraction of (sample, j) with α_j ≥ 0")
    ax0.set_title(f"{len(rows)} random polygons (4–64 vertices), {SAMPLES} samples each")
    ax0.legend(loc="lower left", fontsize=8)
    markers = {"convex": "o", "star": "^", "simple": "s"}
    for c, lab in enumerate(labels):
        for kind, mk in markers.items():
            sel = [r for r in rows if r["kind"] == kind]
            ax1.scatter([r["size"] for r in sel], [r["schemes"][lab]["min_alpha"] for r in sel],
                        marker=mk, s=18, color=f"C{c}", alpha=0.75,
                        label=lab if kind == "convex" else None)
    ax1.set_yscale("symlog", linthresh=1e-4)
    ax1.axhline(0, color="k", lw=0.8)
    ax1.set_xlabel("polygon size (vertices); marker: ○ convex, △ star, □ simple")
    ax1.set_ylabel("most negative α over the samples (symlog)")
    ax1.set_title("most negative α vs polygon size")
    ax1.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def study(out_dir, quick: bool = False, scheduler=None, polygons: int | None = None) -> dict:
    """The sweep and its outputs; ``run`` with a choice of scheduler and polygon count."""
    from ._common import claim, write_result

    n = polygons if polygons is not None else (QUICK_POLYGONS if quick else POLYGONS)
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise ValueError(f"polygons: expected a positive integer, got {n!r}")
    if scheduler is None and quick:
        scheduler = "sync"
    tasks = schedule(SEED, int(n), QUICK_MAX_SIZE if quick else MAX_SIZE)
    start = time.perf_counter()
    rows = sweep(tasks, scheduler)
    elapsed = time.perf_counter() - start
    measured = summarize(rows)
    measured["samples_per_polygon"] = {"min": min(r["samples"] for r in rows),
                                       "max": max(r["samples"] for r in rows)}
    claims = []
    for formulation, label in BIHARMONIC.items():
        value = measured[label]["median_positive_fraction"]
        claims.append(claim(f"biharmonic α tend to be positive in the majority of cases ({formulation})",
                            "median over polygons of the fraction of (sample, j) with α_j >= 0",
                            value, MAJORITY, value > MAJORITY))
    result = {
        "paper": PAPER,
        "parameters": {"seed": SEED, "polygons": int(n), "sizes": [t[2] for t in tasks],
                       "kinds": [t[3] for t in tasks], "size_range": [MIN_SIZE, QUICK_MAX_SIZE if quick else MAX_SIZE],
                       "samples": SAMPLES, "margin_rel": MARGIN_REL, "well_shaped": WELL_SHAPED,
                       "schemes": {k: {"scheme": v[0], **v[1]} for k, v in SCHEMES.items()},
                       "scheduler": "LocalCluster(n_workers=2, threads_per_worker=1)" if scheduler is None
                       else str(scheduler), "quick": bool(quick)},
        "measured": measured,
        "per_polygon": rows,
        "sweep_seconds": elapsed,
        "claims": claims,
    }
    return write_result(out_dir, NAME, result, figure(rows))


def run(out_dir, quick: bool = False, scheduler=None, polygons: int | None = None) -> dict:
    """The sweep (:func:`study`); ``scheduler`` and ``polygons`` are this experiment's own
    options (:func:`add_arguments`)."""
    return study(out_dir, quick=quick, scheduler=scheduler, polygons=polygons)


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
    args = parser.parse_args(argv)
    off_setup = args.polygons is not None and args.polygons != POLYGONS
    out = output_folder(args.out, args.quick or off_setup)
    reason = unwritable_reason(out)
    if reason is not None:
        parser.error(f"--out: {reason}")
    if off_setup and not args.quick and args.out is None:
        print(f"--polygons {args.polygons} without --out: not the committed set-up, writing to {out} "
              "(git-ignored)", flush=True)
    try:
        with heartbeat("alpha_positivity", stream=sys.stdout):  # a line every 30 s
            result = study(out, quick=args.quick, scheduler=args.scheduler, polygons=args.polygons)
    except ValueError as exc:
        if str(exc).startswith("scheduler:"):
            parser.error(f"--{exc}")
        raise
    for c in result["claims"]:
        print(f"{c['claim']}: {c['value']:.3f} vs {c['threshold']} -> {'holds' if c['holds'] else 'does not hold'}")
    print(f"{result['parameters']['polygons']} polygons in {result['sweep_seconds']:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
