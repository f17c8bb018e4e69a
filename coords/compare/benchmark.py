"""Timings in one run: the BEM coordinates against igl.mvc (mode ``bem``, the default), cached
deformation frames (mode ``frame``), or the point-to-point drag of the giraffe (mode ``p2p``).

    python -m compare.benchmark [bem] [--grid 512] [--vertices 100] [--repeat 3] [--formulation consistent]
    python -m compare.benchmark [bem] ... --random-seeds 3 [--random-vertices 100]
    python -m compare.benchmark frame [--grid 512] [--vertices 100] [--frames 50] [--recompute 1]
    python -m compare.benchmark p2p [--steps 20] [--arap-vertices 5000] [--first K]
    python -m compare.benchmark p2p-robustness [--drags 20] [--seed 0]
    python -m compare.benchmark lightning [--grid 512] [--vertices 100] [--repeat 3] [--no-giraffe]
    python -m compare.benchmark setup [--repeat 3] [--seeds 1]

``bem``: prints wall times (best of ``--repeat``) and the ratios set as targets:
``biharmonic_bem`` precompute + evaluation <= 0.5 x igl.mvc (:data:`BEM_TARGET`), and
``mean_value`` >= 5x faster than igl.mvc; and, for comparison, the evaluation with the
single-level far field (every box fitting all its far columns, the scheme before the
multilevel one of :mod:`coords.bem.farfield`) and term by term (without the box expansions).
``--random-seeds K`` adds seeded random star-shaped and random simple cages of
``--random-vertices`` vertices (:func:`run_random`): per cage the set-up, the evaluation (also
single-level and term by term) and igl.mvc, their ratios and the
worst over the seeds.  Kernels are compiled (and cached) before timing.  igl.mvc runs on one core; our
evaluation uses all of them (``coords.evaluation.NUM_THREADS``), so the ratio depends on the
machine and on its load: run it on an idle machine.

``frame`` (:func:`run_frame`): frames per second of :class:`coords.deform.CachedCageMap`
for ``biharmonic_bem`` against mean value coordinates cached the same way (the ceiling) and
against recomputing the coordinates every frame; target >= 100 fps for ours.

``p2p`` (:func:`run_p2p`): the scripted drag ``coords.shapes.packaged.drag("giraffe", "fig7", k,
steps)``, k = 1..steps (101 cage vertices, 202 unknowns, 6 control points), every solve
warm-started from the previous frame; medians and 95th percentiles over the steps.  Ours
(``thickness``, ``biharmonic_bem`` at its defaults, its solve on one BLAS thread): the build,
the solve, and separately ``result.map`` of the sample points.  libigl ARAP on a mesh of
``--arap-vertices`` vertices as interactive applications run it: ``igl.arap_precomputation``
once, then warm-started from the previous frame with k local/global iterations per frame
(k = 1, 3, 10, 100: :data:`ARAP_ITERATIONS`), and at matched accuracy (the fewest iterations
per frame that bring every vertex within 1e-2 or 1e-3 of the diameter of the truly converged
solve of the same frame, found with the reference in hand, which no application has:
:data:`ARAP_ACCURACIES`); each row with its distance to that converged solve and its time
over ours.  ``mls_rigid`` and ``mls_similarity``: the solve plus ``result.map`` of the sample
points (their map is the whole work).  The sample points are as many uniform interior points
of the giraffe as the ARAP mesh has vertices.  Targets: ours <= 10 ms per step (median), and
ours <= ARAP at matched accuracy 1e-2.  ``--first K`` times only the first K steps of the drag
(a short run at the same resolution).  The kernels are compiled before timing; the times
depend on the machine and its load.

``lightning`` (:func:`run_lightning`): set-up time of ``harmonic_lightning`` and
``biharmonic_lightning`` on the flower cage of ``--vertices`` and their evaluation on the grid
over igl.mvc on the same points (target <= 1); then the set-up targets
(:func:`run_lightning_setup`, :data:`LIGHTNING_SETUP_TARGETS`): <= 1 s on the 32-vertex flower
(best of ``--repeat``) and <= 10 s on the 101-vertex giraffe (once; ``--no-giraffe`` leaves it
out), wall and CPU seconds with the achieved residual.  The set-up of a 100-vertex cage takes
minutes.

``setup`` (:func:`run_setup`): the set-up time of ``biharmonic_bem`` at its defaults on the
32-vertex flower (target <= 0.1 s), the giraffe (101 vertices, target <= 2 s), both best of
``--repeat`` beside their first run, and ``--seeds`` random star-shaped 100-vertex cages
(:func:`random_star_cage`, target <= 5 s) timed once (minutes each), with their sub-edges and the size
of the least-squares system, on the BLAS threads the set-up uses
(:func:`coords._blas.setup_threads`).

``p2p-robustness`` (:func:`run_robustness`): seeded random drags (``--drags`` per shape, 10
warm-started frames each) of the bar, the giraffe and the snake: per method the fraction of
frames that raise NotConverged, the fraction of final frames with inverted triangles and the
median time per frame; ``thickness`` both at its defaults and with ``injective=True`` (row
``thickness[inj]``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import coords
from coords import _progress, shapes
from coords._progress import heartbeat
from coords._validate import choice, integer
from coords.geometry import triangle_doubled_areas


def grid_points(cage: coords.Cage, n: int) -> np.ndarray:
    """Interior points of an n x n grid over the cage's bounding box (margin 2%)."""
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pad = 0.02 * (hi - lo)
    xs = np.linspace(lo[0] - pad[0], hi[0] + pad[0], n)
    ys = np.linspace(lo[1] - pad[1], hi[1] + pad[1], n)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return np.ascontiguousarray(grid[cage.contains(grid, boundary=False)])


def _timed(fn):
    """(fn(), its wall time in seconds)."""
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _best_output(fn, repeat):
    """(the last output of fn(), the best wall time of ``repeat`` calls)."""
    times = []
    for _ in range(repeat):
        out, seconds = _timed(fn)
        times.append(seconds)
    return out, min(times)


def _best(fn, repeat):
    """The best wall time of ``repeat`` calls of fn()."""
    return _best_output(fn, repeat)[1]


def _changes(a, b, diameter: float) -> np.ndarray:
    """(N,) largest |Δα| and |Δβ| / diameter per point between two evaluations."""
    change = np.abs(a.alpha - b.alpha).max(axis=1)
    if a.beta is not None:
        change = np.maximum(change, np.abs(a.beta - b.beta).max(axis=1) / diameter)
    return change


#: Points (those with the largest change) at which the term-by-term rounding is measured.
NOISE_POINTS = 2000


def _largest_change(scheme, points, fast, direct) -> tuple[float, float]:
    """(largest change between the expanded and the term-by-term values, and the term-by-term
    values' own rounding there: their largest change when the :data:`NOISE_POINTS` points of
    largest change move by one ulp (relative), in α and β / diameter)."""
    diameter = scheme.cage.diameter
    change = _changes(fast, direct, diameter)
    worst = np.argsort(change)[-NOISE_POINTS:]
    base = _term_by_term(scheme, points[worst])
    noise = max(float(_changes(_term_by_term(scheme, points[worst] * (1 + f * np.finfo(float).eps)),
                               base, diameter).max()) for f in (2, -2))
    return float(change.max()), noise


def bem_setup(grid: int, vertices: int, repeat: int) -> tuple[coords.Cage, np.ndarray]:
    """The cage and grid points of the bem benchmark, after checking its sizes.

    Raises
    ------
    ValueError
        If ``vertices`` < 3 (no cage), ``repeat`` < 1 (nothing timed), ``grid`` < 2, or the grid
        has no interior point (timings of no work: their ratios mean nothing).
    TypeError
        If one of them is not an integer.
    """
    integer(vertices, "vertices", minimum=3)
    integer(repeat, "repeat", minimum=1)
    integer(grid, "grid", minimum=2)
    cage = coords.Cage(shapes.flower(vertices))
    points = grid_points(cage, grid)
    if len(points) == 0:
        raise ValueError(f"grid: a {grid}x{grid} grid has no point inside the cage; use a larger grid")
    return cage, points


def run(grid: int = 512, vertices: int = 100, repeat: int = 3, formulation: str = "consistent") -> dict:
    """Run the benchmark and return the timings (seconds) and ratios.

    Raises
    ------
    ValueError, TypeError
        For sizes :func:`bem_setup` refuses, or an unknown ``formulation``.
    """
    import igl  # here, not at the top: only this baseline calls libigl directly

    cage, points = bem_setup(grid, vertices, repeat)
    choice(formulation, "formulation", ("consistent", "paper"))
    options = {"formulation": formulation}
    # warm-up: compile the numba kernels outside the timed region
    coords.make("biharmonic_bem", cage, **options)(points[:10])
    coords.make("mean_value", cage)(points[:10])
    V = np.ascontiguousarray(cage.vertices)

    t_mvc = _best(lambda: igl.mvc(points, V), repeat)
    t_mv = _best(lambda: coords.make("mean_value", cage)(points), repeat)
    t_pre = _best(lambda: coords.make("biharmonic_bem", cage, **options), repeat)
    scheme = coords.make("biharmonic_bem", cage, **options)
    fast, t_eval = _best_output(lambda: scheme(points), repeat)
    t_single = (_best(lambda: _single_level(scheme, points), repeat)
                if scheme._farfield is not None else None)
    direct, t_direct = _best_output(lambda: _term_by_term(scheme, points), repeat)
    system = scheme.system
    return {
        "points": len(points), "vertices": vertices, "formulation": formulation,
        "sub_edges": system.n, "threads": coords.evaluation.NUM_THREADS, "cores": os.cpu_count(),
        "igl_mvc": t_mvc, "mean_value": t_mv,
        "biharmonic_bem_precompute": t_pre, "biharmonic_bem_evaluate": t_eval,
        "biharmonic_bem_single_level": t_single, "biharmonic_bem_term_by_term": t_direct,
        "ratio_evaluate_over_mvc": t_eval / t_mvc,
        **dict(zip(("expanded_vs_term_by_term", "term_by_term_rounding"),
                   _largest_change(scheme, points, fast, direct))),
        "ratio_bem_over_mvc": (t_pre + t_eval) / t_mvc,
        "ratio_mvc_over_mean_value": t_mvc / t_mv,
    }


def _single_level(scheme, points):
    """``scheme(points)`` with the single-level far field (every box fits all its far
    columns on its circles, :attr:`coords.bem.farfield.FarField.multilevel` False: the
    evaluation before the multilevel far field)."""
    scheme._farfield.multilevel = False
    try:
        return scheme(points)
    finally:
        scheme._farfield.multilevel = True


def _term_by_term(scheme, points):
    """``scheme(points)`` with every point evaluated term by term (no box expansions: the
    evaluation before :mod:`coords.bem.farfield`)."""
    scheme.expand_interior = False
    try:
        return scheme(points)
    finally:
        scheme.expand_interior = True


#: Target of (set-up + evaluation) / igl.mvc on the grid of a 100-vertex cage (issue 18).
BEM_TARGET = 0.5
#: The random cage families of the bem mode: label -> vertices(m, seed).
RANDOM_CAGES = {
    "random star": lambda m, seed: random_star_cage(m, seed),
    "random simple": lambda m, seed: shapes.random.random_simple_polygon(np.random.default_rng(seed), m),
}


def run_random(grid: int = 512, vertices: int = 100, seeds: int = 3, repeat: int = 1) -> dict:
    """``biharmonic_bem`` (defaults) on seeded random cages (:data:`RANDOM_CAGES`, seeds
    0 .. seeds-1) against igl.mvc on the interior points of each cage's grid: the set-up (once),
    the evaluation (best of ``repeat``, and once term by term) and igl.mvc (best of ``repeat``).

    Returns
    -------
    dict
        ``rows``: per cage ``label``, ``vertices``, ``sub_edges``, ``points``, ``setup``,
        ``evaluate``, ``single_level`` (the evaluation with the single-level far field, best
        of ``repeat``), ``term_by_term``, ``igl_mvc`` (s), ``ratio_evaluate`` (evaluate / igl.mvc)
        and ``ratio`` ((setup + evaluate) / igl.mvc), ``change`` (largest |Δα|, |Δβ| / diameter
        between the expanded and the term-by-term values) and ``rounding`` (the term-by-term
        values' own change when those points move by one ulp, :func:`_largest_change`);
        ``worst``: per family the largest
        ``ratio_evaluate`` and ``ratio`` over its seeds.

    Raises
    ------
    ValueError, TypeError
        ``grid`` < 2, ``vertices`` < 3, ``seeds`` < 1 or ``repeat`` < 1.
    """
    import igl

    integer(grid, "grid", minimum=2)
    integer(vertices, "vertices", minimum=3)
    integer(seeds, "seeds", minimum=1)
    integer(repeat, "repeat", minimum=1)
    square = coords.Cage(shapes.square())
    coords.make("biharmonic_bem", square)(grid_points(square, 64))  # compile outside the timing
    rows = []
    for label, make_vertices in RANDOM_CAGES.items():
        for seed in range(seeds):
            cage = coords.Cage(make_vertices(vertices, seed))
            points = grid_points(cage, grid)
            V = np.ascontiguousarray(cage.vertices)
            t_mvc = _best(lambda: igl.mvc(points, V), repeat)
            scheme, t_setup = _timed(lambda: coords.make("biharmonic_bem", cage))
            fast, t_eval = _best_output(lambda: scheme(points), repeat)
            t_single = _best(lambda: _single_level(scheme, points), repeat)
            direct, t_direct = _timed(lambda: _term_by_term(scheme, points))
            rows.append({"label": f"{label} {seed}", "family": label, "vertices": cage.m,
                         "sub_edges": scheme.system.n, "points": len(points), "setup": t_setup,
                         "evaluate": t_eval, "single_level": t_single, "term_by_term": t_direct,
                         "igl_mvc": t_mvc,
                         "ratio_evaluate": t_eval / t_mvc, "ratio": (t_setup + t_eval) / t_mvc,
                         **dict(zip(("change", "rounding"),
                                    _largest_change(scheme, points, fast, direct)))})
            del scheme, fast, direct
    worst = {label: {key: max(r[key] for r in rows if r["family"] == label)
                     for key in ("ratio_evaluate", "ratio")} for label in RANDOM_CAGES}
    return {"grid": grid, "threads": coords.evaluation.NUM_THREADS, "cores": os.cpu_count(),
            "rows": rows, "worst": worst}


def print_random(r: dict) -> None:
    """The random cages' table, their worst ratios and the target."""
    print(f"biharmonic_bem on random cages, interior points of a {r['grid']}x{r['grid']} grid each, "
          f"{r['threads']} threads on {r['cores']} cores; set-up once, evaluate best of --repeat")
    print(f"  {'cage':<17}{'vertices':>9}{'sub-edges':>10}{'points':>8}{'set-up':>9}{'evaluate':>10}"
          f"{'single-level':>13}{'term-by-term':>13}{'igl.mvc':>9}{'eval/mvc':>10}"
          f"{'(set-up+eval)/mvc':>19}{'change':>9}{'rounding':>10}")
    for row in r["rows"]:
        print(f"  {row['label']:<17}{row['vertices']:9d}{row['sub_edges']:10d}{row['points']:8d}"
              f"{row['setup']:9.2f}{row['evaluate']:10.2f}{row['single_level']:13.2f}"
              f"{row['term_by_term']:13.2f}"
              f"{row['igl_mvc']:9.2f}{row['ratio_evaluate']:10.2f}{row['ratio']:19.2f}"
              f"{row['change']:9.1e}{row['rounding']:10.1e}")
    print("  (seconds; single-level: the evaluation with every box fitting all its far columns; "
          "change: largest |Δα|, |Δβ| / diameter, expanded against term by term; "
          "rounding: the term-by-term values' own change there when the points move by one ulp)")
    for label, worst in r["worst"].items():
        print(f"  worst {label}: evaluate / igl.mvc = {worst['ratio_evaluate']:.2f}, "
              f"(set-up + evaluate) / igl.mvc = {worst['ratio']:.2f}   (target <= {BEM_TARGET:g})")


#: The lightning schemes the ``lightning`` mode times.
LIGHTNING_SCHEMES = ("harmonic_lightning", "biharmonic_lightning")


def run_lightning(grid: int = 512, vertices: int = 100, repeat: int = 3) -> dict:
    """Set-up time of each lightning scheme (once: it is the long part) and its evaluation on
    the grid (best of ``repeat``) against igl.mvc on the same points, in one run.

    Raises
    ------
    ValueError, TypeError
        For sizes :func:`bem_setup` refuses.
    """
    import igl

    cage, points = bem_setup(grid, vertices, repeat)
    V = np.ascontiguousarray(cage.vertices)
    out = {"points": len(points), "vertices": vertices, "threads": coords.evaluation.NUM_THREADS,
           "cores": os.cpu_count(), "igl_mvc": _best(lambda: igl.mvc(points, V), repeat)}
    for name in LIGHTNING_SCHEMES:
        # a fit that stops short of its tol is timed all the same; its residual is reported
        scheme, setup = _timed(lambda: coords.make(name, cage, not_converged="warn"))
        out[name] = {"setup": setup, "columns": scheme.n_columns, "residual": scheme.residual,
                     "evaluate": _best(lambda: scheme(points), repeat)}
    return out


def print_lightning(r: dict) -> None:
    print(f"{r['points']} interior points of a grid over a {r['vertices']}-vertex flower cage, "
          f"{r['threads']} evaluation threads on {r['cores']} cores")
    print(f"  igl.mvc                         {r['igl_mvc']:8.3f} s")
    for name in LIGHTNING_SCHEMES:
        x = r[name]
        residual = max(v for v in x["residual"].values() if v is not None)
        print(f"  {name:22s} set-up {x['setup']:8.2f} s ({x['columns']} columns, residual "
              f"{residual:.1e}); evaluate {x['evaluate']:7.3f} s = {x['evaluate'] / r['igl_mvc']:.2f} "
              f"x igl.mvc (target <= 1)")


#: The lightning set-up targets (issue 17): label -> seconds.
LIGHTNING_SETUP_TARGETS = {"flower": 1.0, "giraffe": 10.0}
#: Vertices of the lightning set-up benchmark's flower.
LIGHTNING_SETUP_FLOWER_VERTICES = 32


def run_lightning_setup(repeat: int = 3, giraffe: bool = True,
                        flower_vertices: int = LIGHTNING_SETUP_FLOWER_VERTICES) -> dict:
    """Set-up time of both lightning schemes at their defaults against the targets of
    :data:`LIGHTNING_SETUP_TARGETS`: the flower of ``flower_vertices`` (best of ``repeat``) and
    the giraffe (once: a minute or more), on the BLAS threads the caller has.

    Returns
    -------
    dict
        ``cores`` and ``rows``: per cage and scheme a dict with ``label``, ``scheme``,
        ``vertices``, ``columns``, ``steps`` (adaptive steps), ``residual`` (the largest of
        the achieved residuals), ``seconds`` (wall), ``cpu`` (CPU seconds of the process, all
        threads), ``target`` and ``met`` (wall time within the target).

    Raises
    ------
    ValueError, TypeError
        ``repeat`` < 1 or ``flower_vertices`` < 3.
    """
    integer(repeat, "repeat", minimum=1)
    integer(flower_vertices, "flower_vertices", minimum=3)
    cages = [(f"flower {flower_vertices}", shapes.flower(flower_vertices),
              LIGHTNING_SETUP_TARGETS["flower"], repeat)]
    if giraffe:
        cages.append(("giraffe", np.asarray(shapes.packaged.load("giraffe").vertices),
                      LIGHTNING_SETUP_TARGETS["giraffe"], 1))
    rows = []
    for label, vertices, target, times in cages:
        cage = coords.Cage(vertices)
        for name in LIGHTNING_SCHEMES:
            best = (np.inf, np.inf)
            for _ in range(times):
                cpu = time.process_time()
                scheme, seconds = _timed(lambda: coords.make(name, cage, not_converged="warn"))
                best = min(best, (seconds, time.process_time() - cpu))
            rows.append({"label": label, "scheme": name, "vertices": cage.m,
                         "columns": scheme.n_columns, "steps": len(scheme.history),
                         "residual": max(v for v in scheme.residual.values() if v is not None),
                         "seconds": best[0], "cpu": best[1], "target": target,
                         "met": best[0] <= target})
            del scheme
    return {"cores": os.cpu_count(), "rows": rows}


def _print_target_table(columns, rows) -> None:
    """A set-up table: one line per row, its ``columns`` ((title, key, width, format): strings
    left-aligned, numbers right-aligned with the format) and whether it met its target."""
    print("  " + "".join(f"{title:<{width}}" if fmt == "s" else f"{title:>{width}}"
                         for title, _, width, fmt in columns) + "  met")
    for row in rows:
        print("  " + "".join(f"{row[key]:<{width}}" if fmt == "s" else f"{row[key]:{width}{fmt}}"
                             for _, key, width, fmt in columns)
              + f"  {'yes' if row['met'] else 'NO'}")


def print_lightning_setup(r: dict) -> None:
    """The lightning set-up table and its targets."""
    print(f"lightning set-up at the defaults, {r['cores']} cores")
    _print_target_table([("cage", "label", 11, "s"), ("scheme", "scheme", 22, "s"),
                         ("columns", "columns", 8, "d"), ("steps", "steps", 6, "d"),
                         ("residual", "residual", 10, ".1e"), ("set-up [s]", "seconds", 12, ".2f"),
                         ("cpu [s]", "cpu", 9, ".2f"), ("target [s]", "target", 12, ".1f")], r["rows"])


def random_star_cage(m: int, seed: int) -> np.ndarray:
    """(m, 2) vertices of a seeded random star-shaped cage: angular gaps uniform in [0.2, 1]
    (normalised to 2π), radii uniform in [0.55, 1], so with sharp spikes and narrow gaps."""
    rng = np.random.default_rng(seed)
    return shapes.random.star_polygon(rng.uniform(0.2, 1.0, m), rng.uniform(0.55, 1.0, m))


#: The set-up benchmark's cages: (label, target seconds); the random ones are
#: ``random star <seed>``.
SETUP_TARGETS = {"flower": 0.1, "giraffe": 2.0, "random star": 5.0}
#: Vertices of the set-up benchmark's flower and random cages.
SETUP_FLOWER_VERTICES, SETUP_RANDOM_VERTICES = 32, 100


def setup_cages(seeds: int = 1, random_vertices: int = SETUP_RANDOM_VERTICES, giraffe: bool = True):
    """[(label, vertices, target seconds)] of the set-up benchmark (:data:`SETUP_TARGETS`)."""
    cages = [(f"flower {SETUP_FLOWER_VERTICES}", shapes.flower(SETUP_FLOWER_VERTICES),
              SETUP_TARGETS["flower"])]
    if giraffe:
        cages.append(("giraffe", np.asarray(shapes.packaged.load("giraffe").vertices),
                      SETUP_TARGETS["giraffe"]))
    cages += [(f"random star {seed}", random_star_cage(random_vertices, seed), SETUP_TARGETS["random star"])
              for seed in range(seeds)]
    return cages


def run_setup(repeat: int = 3, seeds: int = 1, random_vertices: int = SETUP_RANDOM_VERTICES,
              giraffe: bool = True) -> dict:
    """Set-up time of ``biharmonic_bem`` (defaults) on the cages of :func:`setup_cages`: the
    flower and the giraffe best of ``repeat``, the random cages (minutes each) once; the first
    run of each is also reported, since it pays for fresh memory (the process's first large
    arrays: transparent huge pages compacted on demand cost seconds on the giraffe).

    Returns
    -------
    dict
        ``threads`` (BLAS threads of the set-up), ``cores``, ``rows``: per cage a dict with
        ``label``, ``vertices``, ``sub_edges``, ``unknowns`` (columns of the least-squares
        system: Laplacian densities and mode coefficients), ``seconds`` (wall, best run), ``cpu``
        (CPU seconds of the process, all threads, of that run: on a loaded machine the wall time
        is not the work), ``first`` (wall of the first run), ``target``, ``met`` (best wall time
        within the target).

    Raises
    ------
    ValueError, TypeError
        ``repeat`` < 1, ``seeds`` < 0 or ``random_vertices`` < 3.
    """
    from coords._blas import setup_threads

    integer(repeat, "repeat", minimum=1)
    integer(seeds, "seeds", minimum=0)
    integer(random_vertices, "random_vertices", minimum=3)
    coords.make("biharmonic_bem", shapes.square())  # compile the kernels outside the timing
    rows = []
    for k, (label, vertices, target) in enumerate(setup_cages(seeds, random_vertices, giraffe)):
        cage = coords.Cage(vertices)
        runs = []
        for _ in range(1 if label.startswith("random") else repeat):
            cpu = time.process_time()
            scheme, seconds = _timed(lambda: coords.make("biharmonic_bem", cage))
            runs.append((seconds, time.process_time() - cpu))
        best = min(runs)
        system = scheme.system
        rows.append({"label": label, "vertices": cage.m, "sub_edges": system.n,
                     "unknowns": 2 * system.n + system.corners.n_modes, "seconds": best[0],
                     "cpu": best[1], "first": runs[0][0], "target": target,
                     "met": best[0] <= target})
        del scheme, system
    return {"threads": setup_threads(), "cores": os.cpu_count(), "rows": rows}


def print_setup(r: dict) -> None:
    """The set-up table and its targets."""
    print(f"biharmonic_bem set-up at the defaults, BLAS on {r['threads']} threads, {r['cores']} cores")
    _print_target_table([("cage", "label", 18, "s"), ("vertices", "vertices", 9, "d"),
                         ("sub-edges", "sub_edges", 11, "d"), ("unknowns", "unknowns", 10, "d"),
                         ("set-up [s]", "seconds", 12, ".2f"), ("cpu [s]", "cpu", 9, ".2f"),
                         ("first [s]", "first", 11, ".2f"), ("target [s]", "target", 12, ".1f")],
                        r["rows"])
    print("  set-up: best run; first: the first run, which also pays for the process's fresh memory")


#: The frame benchmark's target: frames per second of ours (cached, float64).
FRAME_TARGET_FPS = 100.0
#: Frames whose images the frame benchmark compares (float32 against float64, cached against
#: recomputed): the first ones.
COMPARED_FRAMES = 10


def frame_targets(cage: coords.Cage, frames: int, seed: int = 0) -> list[np.ndarray]:
    """``frames`` seeded random target cages: the cage rotated by up to 0.3 rad, scaled by
    0.8-1.2, with every vertex moved by a smooth random field of 5% of the diameter."""
    rng = np.random.default_rng(seed)
    theta = np.linspace(0.0, 2.0 * np.pi, cage.m, endpoint=False)
    out = []
    for _ in range(frames):
        angle, scale = rng.uniform(-0.3, 0.3), rng.uniform(0.8, 1.2)
        c, s = np.cos(angle), np.sin(angle)
        wave = sum(rng.normal(size=(1, 2)) * np.cos(k * theta + rng.uniform(0, 2 * np.pi))[:, None]
                   for k in range(1, 4))
        out.append(scale * cage.vertices @ np.array([[c, -s], [s, c]]).T
                   + 0.05 / 3 * cage.diameter * wave)
    return out


def frame_setup(grid: int, vertices: int, frames: int, recompute: int) -> tuple[coords.Cage, np.ndarray]:
    """The cage and grid points of the frame benchmark (as :func:`bem_setup`), after checking
    ``frames`` >= 1 and ``recompute`` >= 1 (frames timed cached, and recomputed).

    Raises
    ------
    ValueError, TypeError
    """
    integer(frames, "frames", minimum=1)
    integer(recompute, "recompute", minimum=1)
    return bem_setup(grid, vertices, 1)


def run_frame(grid: int = 512, vertices: int = 100, frames: int = 50, recompute: int = 1) -> dict:
    """Frames per second of the cached cage map (:class:`coords.deform.CachedCageMap`).

    On the interior points of a ``grid`` x ``grid`` grid over the ``vertices``-vertex flower
    cage, for ``frames`` seeded random target cages (:func:`frame_targets`): ours
    (``biharmonic_bem`` at its defaults, d = orthogonal_derivatives of each target, updated
    every frame) cached in float64 and float32; ``mean_value`` cached the same way (no β: half
    the stored columns, the ceiling); and both recomputed each frame by
    :func:`coords.deform.cage_map` (``recompute`` frames timed).  Times per frame are medians.

    Returns
    -------
    dict
        ``points``, ``vertices``, ``threads``, ``cores``, ``frames``; ``bem_setup`` (s);
        per variant ``bem_float64``, ``bem_float32``, ``mvc_float64``, ``mvc_float32``: a dict
        with ``build`` (s), ``frame`` (s, median), ``fps``, ``nbytes``;
        ``bem_recompute`` / ``mvc_recompute``: ``frame`` (s, median) and ``fps``;
        ``float32_error``: max over the first :data:`COMPARED_FRAMES` frames and points of |image (float32) - image (float64)|
        over the cage diameter, for ours and mean value (``bem`` / ``mvc``);
        ``cached_vs_recomputed``: the same for the float64 cache against ``cage_map`` (over the
        recomputed frames among them);
        ``ours_within_target``: ours (float64) >= :data:`FRAME_TARGET_FPS`.
    """
    from coords.deform import CachedCageMap, cage_map, orthogonal_derivatives

    cage, points = frame_setup(grid, vertices, frames, recompute)
    targets = frame_targets(cage, frames)
    # warm-up: compile the kernels outside the timed region
    warm = coords.make("biharmonic_bem", cage)
    CachedCageMap(warm, points[:10], derivative_rule=orthogonal_derivatives).frame(targets[0])
    CachedCageMap(coords.make("mean_value", cage), points[:10], dtype="float32").frame(targets[0])
    few = points[:min(len(points), 4000)]  # several chunks: the threaded evaluation path
    cage_map(warm, few, targets[0], orthogonal_derivatives(cage, targets[0]), derivatives=0)
    cage_map(coords.make("mean_value", cage), few, targets[0], derivatives=0)

    bem, bem_setup_seconds = _timed(lambda: coords.make("biharmonic_bem", cage))
    mvc = coords.make("mean_value", cage)
    out = {"points": len(points), "vertices": vertices, "frames": frames, "recompute": recompute,
           "threads": coords.evaluation.NUM_THREADS, "cores": os.cpu_count(),
           "bem_setup": bem_setup_seconds}
    images = {}
    for name, scheme, rule in (("bem", bem, orthogonal_derivatives), ("mvc", mvc, None)):
        for dtype in ("float64", "float32"):
            cache, build = _timed(lambda: CachedCageMap(scheme, points, derivative_rule=rule, dtype=dtype))
            seconds, kept = [], []
            for target in targets:
                image, t = _timed(lambda: cache.frame(target).image)
                seconds.append(t)
                if len(kept) < COMPARED_FRAMES:  # bounded memory: N x 2 floats per frame kept
                    kept.append(image)
            images[name, dtype] = kept
            per = _median(seconds)
            out[f"{name}_{dtype}"] = {"build": build, "frame": per, "fps": 1.0 / per, "nbytes": cache.nbytes}
            del cache
        per, errors = [], []
        for target in targets[:min(recompute, COMPARED_FRAMES)]:
            d = orthogonal_derivatives(cage, target) if scheme.hermite else None
            mapped, t = _timed(lambda: cage_map(scheme, points, target, d, derivatives=0).image)
            per.append(t)
            errors.append(np.abs(mapped - images[name, "float64"][len(per) - 1]).max())
        out[f"{name}_recompute"] = {"frame": _median(per), "fps": 1.0 / _median(per)}
        out.setdefault("cached_vs_recomputed", {})[name] = float(max(errors)) / cage.diameter
        out.setdefault("float32_error", {})[name] = float(max(
            np.abs(a - b).max() for a, b in zip(images[name, "float32"], images[name, "float64"]))) / cage.diameter
    out["ours_within_target"] = out["bem_float64"]["fps"] >= FRAME_TARGET_FPS
    return out


def print_frame(r: dict) -> None:
    """The frame table and its target check."""
    print(f"deformation frames: {r['points']} interior points of a grid, {r['vertices']}-vertex "
          f"flower cage, {r['frames']} random target cages ({r['recompute']} recomputed); "
          f"{r['threads']} threads on {r['cores']} cores; biharmonic_bem set-up "
          f"{r['bem_setup']:.2f} s")
    print(f"  {'method':<44}{'build [s]':>10}{'frame [ms]':>12}{'fps':>9}{'memory [MB]':>13}")
    rows = (("bem_float64", "biharmonic_bem cached float64 (ours)"),
            ("bem_float32", "biharmonic_bem cached float32"),
            ("mvc_float64", "mean_value cached float64 (ceiling)"),
            ("mvc_float32", "mean_value cached float32"))
    for key, label in rows:
        v = r[key]
        print(f"  {label:<44}{v['build']:10.2f}{1e3 * v['frame']:12.2f}{v['fps']:9.1f}"
              f"{v['nbytes'] / 1e6:13.1f}")
    for key, label in (("bem_recompute", "biharmonic_bem recomputed (cage_map)"),
                       ("mvc_recompute", "mean_value recomputed (cage_map)")):
        v = r[key]
        print(f"  {label:<44}{'':10}{1e3 * v['frame']:12.2f}{v['fps']:9.2f}")
    b, m = r["bem_float64"], r["mvc_float64"]
    print(f"  ours cached / mean value cached (time per frame, float64) = {b['frame'] / m['frame']:.2f}; "
          f"recomputed / cached = {r['bem_recompute']['frame'] / b['frame']:.0f}x")
    print(f"  float32 storage: largest image change / diameter = {r['float32_error']['bem']:.1e} (ours), "
          f"{r['float32_error']['mvc']:.1e} (mean value); cached float64 vs cage_map: "
          f"{r['cached_vs_recomputed']['bem']:.1e}")
    ok = {True: "yes", False: "NO"}
    single = r["bem_float32"]["fps"]
    print(f"  ours {b['fps']:.1f} fps (float64) >= {FRAME_TARGET_FPS:.0f} fps: {ok[r['ours_within_target']]}; "
          f"float32 {single:.1f} fps >= {FRAME_TARGET_FPS:.0f} fps: {ok[single >= FRAME_TARGET_FPS]}")


#: The p2p benchmark's target: seconds per warm-started solve of ours (median over the drag).
P2P_TARGET_SECONDS = 0.010
#: The p2p benchmark's shape and control-point set.
P2P_SHAPE, P2P_SETUP = "giraffe", "fig7"
#: The MLS variants timed (solve plus mapping the sample points per step).
P2P_MLS = ("mls_rigid", "mls_similarity")
#: Local/global iterations per frame of the interactive ARAP rows (libigl's default is 10,
#: its tutorial's 100).
ARAP_ITERATIONS = (1, 3, 10, 100)
#: Accuracies (largest vertex distance to the converged solve of the same frame, relative to
#: the diameter) of the matched-accuracy ARAP rows; the first is the target's.
ARAP_ACCURACIES = (1e-2, 1e-3)
#: The converged ARAP reference stops when one more iteration moves no vertex by more than
#: this times the diameter.  ARAP's linear rate on the giraffe is ~0.9975 per iteration, so the
#: distance to the limit is then ~400x that, 4e-7: 2500x below the tightest accuracy asked.
REFERENCE_STEP = 1e-9
#: Iterations the matched-accuracy search may spend on one frame.
MATCHED_CAP = 20_000


def _median(values) -> float:
    return float(np.median(values))


def _p95(values) -> float:
    return float(np.percentile(values, 95))


class _Arap:
    """libigl ARAP as an interactive application runs it: ``igl.arap_precomputation`` once
    (the Laplacian factorised), then ``igl.arap_solve`` with ``max_iter`` local/global
    iterations per call (exactly that many: libigl has no stopping test)."""

    def __init__(self, handle_mesh):
        import igl

        self.igl, self.handle_mesh = igl, handle_mesh
        self.handles = handle_mesh.handles
        self.data = igl.ARAPData()
        start = time.perf_counter()
        igl.arap_precomputation(handle_mesh.vertices, handle_mesh.triangles, 2,
                                handle_mesh.handles.astype(np.int32), self.data)
        self.prefactor = time.perf_counter() - start

    def start(self, control_points, targets):
        """The cold start of ``coords.p2p`` ARAP: the rest mesh moved by the handles' mean
        displacement."""
        return self.handle_mesh.vertices + (targets - control_points).mean(axis=0)

    def iterate(self, U, targets, n: int):
        """``n`` iterations from U toward the frame ``targets``; returns (U, seconds)."""
        U = U.copy()
        U[self.handles] = targets
        bc = np.ascontiguousarray(targets)
        self.data.max_iter = int(n)
        cpu, begin = time.process_time(), time.perf_counter()
        out = self.igl.arap_solve(bc, self.data, U)
        self.last_cpu = time.process_time() - cpu
        return out, time.perf_counter() - begin

    def converged(self, U, targets, diameter):
        """A truly converged solve from U: rounds of 2 x 40 iterations, each followed by an
        Aitken extrapolation along the last difference (the error decays linearly, ~0.88 per
        40 iterations on the giraffe, so one mode dominates), until one iteration moves no
        vertex by more than ``REFERENCE_STEP`` x diameter.  Returns (U, iterations, step)."""
        total = 0
        while True:
            a, _ = self.iterate(U, targets, 40)
            b, _ = self.iterate(a, targets, 40)
            ratio = np.linalg.norm(b - a) / max(np.linalg.norm(a - U), 1e-300)
            U = b + (b - a) * (ratio / (1 - ratio)) if ratio < 1 else b
            new, _ = self.iterate(U, targets, 1)
            total += 81
            step = float(np.abs(new - U).max()) / diameter
            U = new
            if step <= REFERENCE_STEP:
                return U, total, step
            if total > 50 * MATCHED_CAP:
                raise RuntimeError(f"the ARAP reference did not converge in {total} iterations "
                                   f"(last step {step:.2e} x diameter)")

    def matched(self, U, targets, reference, diameter, accuracy):
        """The fewest iterations from U after which the distance to ``reference`` is at most
        ``accuracy`` x diameter (checked after each of the first 10, then every 10%: at most
        10% more than the fewest), then that many timed in one call.  Returns (U, iterations,
        seconds, distance)."""
        n, V = 0, U
        while True:
            step = 1 if n < 10 else max(1, n // 10)
            V, _ = self.iterate(V, targets, step)
            n += step
            if np.abs(V - reference).max() <= accuracy * diameter:
                break
            if n >= MATCHED_CAP:
                break
        out, seconds = self.iterate(U, targets, n)
        return out, n, seconds, float(np.abs(out - reference).max()) / diameter


def run_p2p(steps: int = 20, arap_vertices: int = 5000, first: int | None = None) -> dict:
    """Time the scripted giraffe drag (module docstring) and return the timings (seconds).

    Parameters
    ----------
    steps : int
        Steps of the drag (its resolution: ours does not converge on the giraffe in 2 or 3
        steps, measured).
    arap_vertices : int
        Approximate ARAP mesh size; as many sample points are mapped.
    first : int or None
        Time only the first ``first`` steps of the ``steps``-step drag (None: all of them).

    Returns
    -------
    dict
        ``steps``, ``timed_steps``, ``cage_vertices``, ``unknowns``, ``control_points``,
        ``arap_mesh_vertices``, ``sample_points``, ``threads``, ``cores``, ``diameter``;
        ``thickness`` (ours: ``build``, ``solve`` median, ``solve_p95``, ``cpu``: median CPU
        seconds of the solve (time.process_time: less sensitive to a loaded machine), ``map`` median,
        ``iterations`` median, ``edge_guard_steps``: timed steps whose result has the
        edge-collapse guard active); ``arap_reference`` (``prefactor``: seconds of
        ``igl.arap_precomputation``, ``iterations`` median per frame, ``step``: the largest
        final one-iteration step / diameter); ``arap`` a dict by row name, ``"k=K"`` for K in
        :data:`ARAP_ITERATIONS` and ``"accuracy=A"`` for A in :data:`ARAP_ACCURACIES`, each
        with ``solve`` median, ``solve_p95``, ``cpu`` median, ``cpu_ratio`` (its median CPU
        over ours), ``iterations`` (median), ``iterations_p95``,
        ``distance`` median, ``distance_p95``, ``distance_max`` (largest vertex distance to the
        converged solve of the same frame / diameter) and ``ratio`` (its median time over
        ours); ``mls_rigid`` / ``mls_similarity`` (``build``, ``solve_and_map`` median); the
        checks ``ours_within_target`` (ours' median solve <= :data:`P2P_TARGET_SECONDS`) and
        ``ours_not_slower_than_matched_arap`` (ours' median <= ARAP's at accuracy
        ``ARAP_ACCURACIES[0]``).
    """
    import coords.p2p as p2p
    from coords.shapes import packaged
    from coords.p2p.mesh import HandleMesh

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if first is not None and not 1 <= first <= steps:
        raise ValueError(f"first must be None or in 1..steps ({steps}), got {first!r}")
    cage = packaged.load(P2P_SHAPE)
    points = packaged.control_points(P2P_SHAPE, P2P_SETUP)
    frames = [packaged.drag(P2P_SHAPE, P2P_SETUP, k, steps) for k in range(1, (first or steps) + 1)]
    # warm-up: compile the numba kernels (and a first solve) outside the timed region, on the
    # bar (the giraffe's own build would double the benchmark's time)
    bar, bar_points = packaged.load("bar"), packaged.control_points("bar", "three")
    warm = p2p.make("thickness", bar, bar_points)
    warm.solve(bar_points).map(bar_points)

    handle_mesh = HandleMesh(cage, points, arap_vertices, f"p2p benchmark ARAP mesh (vertices={arap_vertices})")
    samples = np.ascontiguousarray(cage.sample_interior(handle_mesh.n, seed=0))
    diameter = cage.diameter
    out = {"steps": steps, "timed_steps": len(frames), "shape": P2P_SHAPE, "setup": P2P_SETUP, "cage_vertices": cage.m,
           "unknowns": 2 * cage.m, "control_points": len(points),
           "arap_mesh_vertices": handle_mesh.n, "sample_points": len(samples),
           "threads": coords.evaluation.NUM_THREADS, "cores": os.cpu_count(), "diameter": diameter}

    ours, build = _timed(lambda: p2p.make("thickness", cage, points))
    result, solves, cpus, maps, iterations, guarded = None, [], [], [], [], 0
    for targets in frames:
        cpu = time.process_time()
        result = ours.solve(targets, warm_start=result)
        cpus.append(time.process_time() - cpu)
        solves.append(result.seconds)
        iterations.append(result.iterations)
        guarded += result.edge_guard_active
        maps.append(_timed(lambda: result.map(samples))[1])
    out["thickness"] = {"build": build, "solve": _median(solves), "solve_p95": _p95(solves),
                        "cpu": _median(cpus),
                        "map": _median(maps), "iterations": _median(iterations),
                        "edge_guard_steps": int(guarded)}

    # libigl ARAP: the converged reference of every frame (warm-started from the previous
    # frame's), then the interactive rows, each warm-started along its own drag
    arap = _Arap(handle_mesh)
    U = arap.start(points, frames[0])
    references, counts, last_steps = [], [], []
    for targets in frames:
        U, count, step = arap.converged(U, targets, diameter)
        references.append(U)
        counts.append(count)
        last_steps.append(step)
    out["arap_reference"] = {"prefactor": arap.prefactor, "iterations": _median(counts),
                             "step": float(max(last_steps))}
    rows = {}

    def row(seconds, cpus, counts, distances):
        return {"solve": _median(seconds), "solve_p95": _p95(seconds), "cpu": _median(cpus),
                "cpu_ratio": _median(cpus) / out["thickness"]["cpu"],
                "iterations": _median(counts), "iterations_p95": _p95(counts),
                "distance": _median(distances), "distance_p95": _p95(distances),
                "distance_max": float(max(distances)),
                "ratio": _median(seconds) / out["thickness"]["solve"]}

    for k in ARAP_ITERATIONS:
        U, seconds, cpus, distances = arap.start(points, frames[0]), [], [], []
        for targets, reference in zip(frames, references):
            U, t = arap.iterate(U, targets, k)
            seconds.append(t)
            cpus.append(arap.last_cpu)
            distances.append(float(np.abs(U - reference).max()) / diameter)
        rows[f"k={k}"] = row(seconds, cpus, [k] * len(frames), distances)
    for accuracy in ARAP_ACCURACIES:
        U, seconds, cpus, counts, distances = arap.start(points, frames[0]), [], [], [], []
        for targets, reference in zip(frames, references):
            U, n, t, distance = arap.matched(U, targets, reference, diameter, accuracy)
            seconds.append(t)
            cpus.append(arap.last_cpu)
            counts.append(n)
            distances.append(distance)
        rows[f"accuracy={accuracy:g}"] = row(seconds, cpus, counts, distances)
    out["arap"] = rows

    for name in P2P_MLS:
        deformer, build = _timed(lambda: p2p.make(name, cage, points))
        result, steps_ = None, []

        def step(targets, previous):
            res = deformer.solve(targets, warm_start=previous)
            res.map(samples)
            return res

        for targets in frames:
            result, seconds = _timed(lambda: step(targets, result))
            steps_.append(seconds)
        out[name] = {"build": build, "solve_and_map": _median(steps_)}

    out["ours_within_target"] = out["thickness"]["solve"] <= P2P_TARGET_SECONDS
    matched = rows[f"accuracy={ARAP_ACCURACIES[0]:g}"]["solve"]
    out["ours_not_slower_than_matched_arap"] = out["thickness"]["solve"] <= matched
    return out


def print_p2p(r: dict) -> None:
    """The p2p table and its two target checks."""
    ms = 1e3
    timed = "" if r["timed_steps"] == r["steps"] else f" (the first {r['timed_steps']} timed)"
    print(f"p2p drag {r['shape']}/{r['setup']}: {r['steps']} warm-started steps{timed}, "
          f"{r['cage_vertices']} cage vertices ({r['unknowns']} unknowns), "
          f"{r['control_points']} control points; {r['sample_points']} sample points; "
          f"{r['threads']} threads on {r['cores']} cores")
    t, ref = r["thickness"], r["arap_reference"]
    print(f"  ours: thickness (biharmonic_bem), build {t['build']:.2f} s; per step solve median "
          f"{ms * t['solve']:.2f} ms, p95 {ms * t['solve_p95']:.2f} ms, CPU median {ms * t['cpu']:.2f} ms "
          f"(median {t['iterations']:g} "
          f"SQP iterations, converged: step <= 1e-9 x diameter; edge guard active in "
          f"{t['edge_guard_steps']} of {r['timed_steps']} steps); map samples median "
          f"{ms * t['map']:.2f} ms")
    print(f"  libigl ARAP, {r['arap_mesh_vertices']} vertices, prefactored once "
          f"({ref['prefactor']:.3f} s), warm-started; distance = largest vertex distance to the "
          f"converged solve of the same frame / diameter (converged: median {ref['iterations']:g} "
          f"iterations with extrapolation, last step <= {ref['step']:.1e})")
    print(f"  {'ARAP row':<22}{'iterations':>12}{'median [ms]':>13}{'p95 [ms]':>10}"
          f"{'distance med':>14}{'p95':>9}{'max':>9}{'ARAP/ours':>11}{'CPU ARAP/ours':>15}")
    for name, v in r["arap"].items():
        label = (f"{name[2:]} per frame" if name.startswith("k=")
                 else f"matched {name.split('=')[1]}")
        its = (f"{v['iterations']:g}" if name.startswith("k=")
               else f"{v['iterations']:g} (p95 {v['iterations_p95']:.0f})")
        print(f"  {label:<22}{its:>12}{ms * v['solve']:13.2f}{ms * v['solve_p95']:10.2f}"
              f"{v['distance']:14.1e}{v['distance_p95']:9.1e}{v['distance_max']:9.1e}{v['ratio']:11.2f}"
              f"{v['cpu_ratio']:15.2f}")
    for name in P2P_MLS:
        m = r[name]
        print(f"  {name + ' solve + map samples':<34} build {m['build']:.3f} s, per step "
              f"{ms * m['solve_and_map']:.2f} ms")
    ok = {True: "yes", False: "NO"}
    first = f"accuracy={ARAP_ACCURACIES[0]:g}"
    print(f"  ours per step {ms * t['solve']:.2f} ms <= {ms * P2P_TARGET_SECONDS:.0f} ms: "
          f"{ok[r['ours_within_target']]} (CPU time {ms * t['cpu']:.2f} ms <= "
          f"{ms * P2P_TARGET_SECONDS:.0f} ms: {ok[t['cpu'] <= P2P_TARGET_SECONDS]})")
    print(f"  ours per step {ms * t['solve']:.2f} ms <= ARAP at matched accuracy "
          f"{ARAP_ACCURACIES[0]:g} {ms * r['arap'][first]['solve']:.2f} ms: "
          f"{ok[r['ours_not_slower_than_matched_arap']]}")


#: The robustness protocol's shapes, methods and sizes.
ROBUST_SHAPES = ("bar", "giraffe", "snake")
ROBUST_METHODS = ("thickness", "thickness[inj]", "mls_rigid", "mls_similarity", "asap")
#: Rows of ``ROBUST_METHODS`` that are a method with options: label -> (method, options).
ROBUST_VARIANTS = {"thickness[inj]": ("thickness", {"injective": True})}
ROBUST_FRAMES = 10
ROBUST_POINTS = (2, 8)
ROBUST_MOVES = (0.05, 0.60)
#: Vertices of the mesh whose triangles are checked for inversion (and of ASAP's mesh).
ROBUST_MESH_VERTICES = 1000
#: Uniform random interior points where det J of the cage-based rows (``thickness``) is checked.
ROBUST_PROBES = 4000


def random_drag(cage, rng):
    """One random drag: b control points (uniform in ``ROBUST_POINTS``) inside the shape, at
    least 2% of the diameter from its boundary and from each other; a random non-empty subset of
    them moves, each by a uniformly random direction and a length uniform in ``ROBUST_MOVES`` x
    the diameter.  Returns (points (b, 2), final targets (b, 2))."""
    b = int(rng.integers(ROBUST_POINTS[0], ROBUST_POINTS[1] + 1))
    gap = 0.02 * cage.diameter
    pool = cage.sample_interior(40 * b, seed=int(rng.integers(2**31)))
    pool = pool[cage.boundary_distance(pool) > gap]
    points = []
    for p in pool:
        if all(np.hypot(*(p - q)) > gap for q in points):
            points.append(p)
        if len(points) == b:
            break
    points = np.array(points)
    moving = rng.permutation(len(points))[:int(rng.integers(1, len(points) + 1))]
    angle = rng.uniform(0, 2 * np.pi, len(moving))
    length = rng.uniform(*ROBUST_MOVES, len(moving)) * cage.diameter
    targets = points.copy()
    targets[moving] += length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    return points, targets


def run_robustness(drags: int = 20, seed: int = 0, shapes_: tuple = ROBUST_SHAPES,
                   methods: tuple = ROBUST_METHODS) -> dict:
    """The seeded random-drag protocol: per shape of ``ROBUST_SHAPES``, ``drags`` random drags
    (:func:`random_drag`) of ``ROBUST_FRAMES`` warm-started frames each (frame k at k/10 of the
    way), for every method of ``ROBUST_METHODS`` (``thickness`` at its defaults on one
    ``biharmonic_bem`` scheme per shape, ``thickness[inj]`` the same with ``injective=True``,
    ``asap`` on ``ROBUST_MESH_VERTICES`` vertices).
    ``shapes_`` and ``methods`` restrict the shapes and methods (subsets of ``ROBUST_SHAPES``
    and ``ROBUST_METHODS``).  The drags of a shape are drawn from a generator seeded with
    ``seed`` for that shape alone, so they depend neither on the other shapes nor on the
    methods: a run of one shape or one method reproduces its rows of the full run, and runs
    can be split across processes.

    A frame that raises NotConverged counts as such and the drag goes on from its last iterate
    (as an application would); any other error (e.g. ValueError) ends the drag and counts as
    ``failed``.  At the final frame, the vertices of a fixed ~``ROBUST_MESH_VERTICES``-vertex
    triangulation of the shape are mapped; a triangle is inverted when its image's signed area
    is <= 0.

    Returns
    -------
    dict
        ``drags``, ``frames``, ``seed``; ``shapes``: shape -> method -> ``not_converged``
        (fraction of frames), ``failed`` (drags ended by another error), ``inverted_frames``
        (fraction of final frames with an inverted triangle), ``inverted_triangles`` (mean
        fraction of inverted triangles over the final frames), ``seconds`` (wall time),
        ``step_ms`` (median wall time of a frame's solve, NotConverged frames included, in ms),
        ``folded_points`` (cage-based rows: mean fraction of ``ROBUST_PROBES`` uniform interior
        points where det J <= 0 at the final frame, the map's own folds; NaN for the others),
        ``folded_frames`` (cage-based rows: fraction of final frames with such a point).
    """
    import coords.p2p as p2p
    from coords.fem import triangulate
    from coords.p2p import NotConverged
    from coords.shapes import packaged

    integer(drags, "drags", minimum=1)
    unknown = sorted(set(shapes_) - set(ROBUST_SHAPES))
    if unknown:
        raise ValueError(f"shapes_ must be among {ROBUST_SHAPES}, got {unknown}")
    unknown = sorted(set(methods) - set(ROBUST_METHODS))
    if unknown or not methods:
        raise ValueError(f"methods must be a non-empty subset of {ROBUST_METHODS}, got {list(methods)}")
    out = {"drags": drags, "frames": ROBUST_FRAMES, "seed": seed, "shapes": {}}
    for shape in shapes_:
        cage = packaged.load(shape)
        mesh = triangulate(cage, cage.area / (1.2 * ROBUST_MESH_VERTICES), "robustness mesh")
        V, F = mesh.vertices, mesh.triangles
        scheme = coords.make("biharmonic_bem", cage)
        # the Jacobian of a cage map at fixed points is linear in (f, d): [∇α | ∇β] once per shape
        probes = cage.sample_interior(ROBUST_PROBES, seed=seed)
        grads = scheme(probes, derivatives=1)
        probe_gradients = np.concatenate([grads.grad_alpha, grads.grad_beta], axis=1)  # (P, 2m, 2)
        rng = np.random.default_rng(seed)  # per shape: its drags do not depend on the others
        plans = [random_drag(cage, rng) for _ in range(drags)]
        per = {}
        for label in [m for m in ROBUST_METHODS if m in methods]:
            method, extra = ROBUST_VARIANTS.get(label, (label, {}))
            options = {"thickness": {"scheme": scheme}, "asap": {"vertices": ROBUST_MESH_VERTICES}}.get(method, {})
            options = {**options, **extra}
            stalled = failed = inverted_frames = 0
            inverted, steps, folded = [], [], []
            begin = time.perf_counter()
            for points, final in plans:
                try:
                    deformer = p2p.make(method, cage, points, **options)
                    result = None
                    for k in range(1, ROBUST_FRAMES + 1):
                        try:
                            result = deformer.solve(points + k / ROBUST_FRAMES * (final - points),
                                                    warm_start=result)
                        except NotConverged as exc:
                            stalled += 1
                            result = exc.result
                        steps.append(result.seconds)
                    image = result.map(V)
                except (ValueError, FloatingPointError, np.linalg.LinAlgError, RuntimeError):
                    failed += 1
                    continue
                area = triangle_doubled_areas(image, F)
                share = float(np.mean(~(area > 0)))  # NaN images count as inverted
                inverted.append(share)
                inverted_frames += share > 0
                if method == "thickness":
                    jac = np.einsum("ka,pkb->pab", np.concatenate([result.target_vertices, result.d]),
                                    probe_gradients)
                    folded.append(float(np.mean(~(np.linalg.det(jac) > 0))))
            done = max(1, len(inverted))
            per[label] = {"not_converged": stalled / (drags * ROBUST_FRAMES), "failed": failed,
                          "inverted_frames": inverted_frames / done,
                          "inverted_triangles": float(np.mean(inverted)) if inverted else float("nan"),
                          "seconds": time.perf_counter() - begin,
                          "step_ms": 1e3 * float(np.median(steps)) if steps else float("nan"),
                          "folded_points": float(np.mean(folded)) if folded else float("nan"),
                          "folded_frames": float(np.mean(np.array(folded) > 0)) if folded else float("nan")}
        out["shapes"][shape] = per
    return out


def print_robustness(r: dict) -> None:
    """The robustness table."""
    print(f"p2p robustness: {r['drags']} random drags x {r['frames']} warm-started frames per "
          f"shape (seed {r['seed']}), {ROBUST_POINTS[0]}-{ROBUST_POINTS[1]} control points, "
          f"moves of {100 * ROBUST_MOVES[0]:.0f}-{100 * ROBUST_MOVES[1]:.0f}% of the diameter")
    print(f"  {'shape':<9}{'method':<16}{'NotConverged':>14}{'failed':>8}{'inverted':>10}"
          f"{'inv. triangles':>16}{'folded':>8}{'folded pts':>12}{'ms/step':>10}{'time [s]':>10}")
    for shape, per in r["shapes"].items():
        for method, v in per.items():
            print(f"  {shape:<9}{method:<16}{100 * v['not_converged']:13.1f}%{v['failed']:8d}"
                  f"{100 * v['inverted_frames']:9.1f}%{100 * v['inverted_triangles']:15.2f}%"
                  + (f"{'-':>8}{'-':>12}" if np.isnan(v['folded_points']) else
                     f"{100 * v['folded_frames']:7.1f}%{100 * v['folded_points']:11.2f}%")
                  + f"{v['step_ms']:10.1f}{v['seconds']:10.1f}")
    print("  NotConverged: % of frames; failed: drags ended by another error; inverted: % of "
          "final frames with an inverted triangle of a ~1000-vertex mesh; inv. triangles: mean % "
          f"of them; folded: % of final frames where det J <= 0 at one of {ROBUST_PROBES} random "
          "interior points (cage maps only), folded pts: mean % of those points; ms/step: median solve time of a frame; time: the whole method, "
          "builds included; thickness[inj]: thickness with injective=True")


#: mode -> the set-up that makes it slow, announced before it starts (:func:`slow_setup_warning`)
SLOW_SETUPS = {
    "p2p": "building the thickness deformer on the giraffe (a biharmonic_bem set-up over its "
           "101 edges) and the truly converged libigl ARAP solve of every frame (over a thousand "
           "local/global iterations each)",
    "p2p-robustness": "one biharmonic_bem set-up per shape (bar, giraffe, snake) and a thickness "
                      "deformer per random drag",
}


def slow_setup_warning(prog: str, what: str) -> None:
    """One line on stderr, before the work starts: the run is expected to take minutes, why,
    and that progress lines follow."""
    print(f"{prog}: warning: this takes minutes: {what}; a progress line follows every "
          f"{_progress.EVERY:g} s", file=sys.stderr, flush=True)


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status 0.

    While a mode runs, a progress line goes to stderr at least every 30 s
    (:func:`coords._progress.heartbeat`); the p2p modes first warn that their set-up is slow
    (:data:`SLOW_SETUPS`).

    Option values that leave nothing to time are refused before any work: the usage and one
    line ``python -m compare.benchmark: error: ...`` on stderr, exit status 2 (``SystemExit``).
    """
    parser = argparse.ArgumentParser(
        prog="python -m compare.benchmark",
        description="Mode bem (default): time biharmonic_bem (precompute + evaluation) and "
                    "mean_value against igl.mvc on the interior points of a grid over a "
                    "flower-shaped cage.  Mode frame: frames per second of cached cage maps "
                    "(biharmonic_bem against mean_value and against recomputing).  Mode p2p: "
                    "time a scripted, warm-started point-to-point drag of the giraffe with ours "
                    "(thickness), libigl ARAP (interactive settings and matched accuracy) and "
                    "MLS.  Mode p2p-robustness: NotConverged and inversions over seeded random "
                    "drags.  Mode setup: biharmonic_bem's set-up on a 32-vertex flower, the "
                    "giraffe and random star-shaped 100-vertex cages.")
    parser.add_argument("mode", nargs="?",
                        choices=("bem", "frame", "p2p", "p2p-robustness", "lightning", "setup"),
                        default="bem",
                        help="which benchmark: bem (coordinates vs igl.mvc, the default), frame "
                             "(cached deformation frames per second), p2p (the giraffe drag) or "
                             "p2p-robustness (seeded random drags) or lightning (the lightning "
                             "schemes' set-up, and their evaluation against igl.mvc; also --grid, "
                             "--vertices, --repeat, --no-giraffe) or setup (biharmonic_bem's set-up time; also "
                             "--repeat)")
    bem_group = parser.add_argument_group("bem mode")
    bem_group.add_argument("--grid", type=int, default=512,
                           help="points per side of the grid over the cage's bounding box (512)")
    bem_group.add_argument("--vertices", type=int, default=100,
                           help="vertices of the flower cage (100)")
    bem_group.add_argument("--repeat", type=int, default=3,
                           help="timings per measurement; the best is reported (3)")
    bem_group.add_argument("--formulation", choices=("consistent", "paper"), default="consistent",
                           help="biharmonic_bem formulation (consistent)")
    bem_group.add_argument("--random-seeds", type=int, default=0,
                           help="also time random star-shaped and random simple cages, seeds "
                                "0..RANDOM_SEEDS-1 each (0: the flower only); their set-up "
                                "takes minutes at 100 vertices")
    bem_group.add_argument("--random-vertices", type=int, default=100,
                           help="vertices of the random cages (100)")
    frame_group = parser.add_argument_group("frame mode (also --grid, --vertices)")
    frame_group.add_argument("--frames", type=int, default=50,
                             help="random target cages timed with the cached maps (50)")
    frame_group.add_argument("--recompute", type=int, default=1,
                             help="of them, frames timed recomputing the coordinates (1)")
    p2p_group = parser.add_argument_group("p2p mode")
    p2p_group.add_argument("--steps", type=int, default=20,
                           help="warm-started steps of the scripted giraffe drag (20)")
    p2p_group.add_argument("--arap-vertices", type=int, default=5000,
                           help="approximate mesh vertices of libigl ARAP; as many sample "
                                "points are mapped per step (5000)")
    p2p_group.add_argument("--first", type=int, default=None,
                           help="time only the first FIRST steps of the drag (default: all)")
    robust_group = parser.add_argument_group("p2p-robustness mode")
    robust_group.add_argument("--drags", type=int, default=20,
                              help="random drags per shape (20)")
    robust_group.add_argument("--seed", type=int, default=0, help="seed of the random drags (0)")
    robust_group.add_argument("--shapes", default=",".join(ROBUST_SHAPES),
                              help=f"comma-separated shapes, among {','.join(ROBUST_SHAPES)} (all)")
    robust_group.add_argument("--methods", default=",".join(ROBUST_METHODS),
                              help=f"comma-separated methods, among {','.join(ROBUST_METHODS)} (all; "
                                   "the drags do not depend on it)")
    lightning_group = parser.add_argument_group("lightning mode (also --grid, --vertices, --repeat)")
    lightning_group.add_argument("--giraffe", action=argparse.BooleanOptionalAction, default=True,
                                 help="time the lightning set-up on the giraffe too (a minute or "
                                      "more per scheme; default: yes)")
    setup_group = parser.add_argument_group("setup mode (also --repeat, for the flower)")
    setup_group.add_argument("--seeds", type=int, default=1,
                             help="random star-shaped 100-vertex cages, seeds 0..SEEDS-1 (1)")
    args = parser.parse_args(argv)
    # progress: a line on stderr every 30 s while a mode runs (stdout keeps only the tables)
    beat = heartbeat(f"{parser.prog} {args.mode}")
    if args.mode == "p2p-robustness":
        if args.drags < 1:
            parser.error(f"--drags must be >= 1, got {args.drags}")
        chosen = {}
        for name, known in (("shapes", ROBUST_SHAPES), ("methods", ROBUST_METHODS)):
            chosen[name] = tuple(x for x in getattr(args, name).split(",") if x)
            unknown = [x for x in chosen[name] if x not in known]
            if unknown or not chosen[name]:
                parser.error(f"--{name} must be a comma-separated list among {','.join(known)}, "
                             f"got {getattr(args, name)!r}")
        shapes_ = tuple(x for x in ROBUST_SHAPES if x in chosen["shapes"])  # the table's order
        slow_setup_warning(parser.prog, SLOW_SETUPS["p2p-robustness"])
        with beat:
            print_robustness(run_robustness(args.drags, args.seed, shapes_, chosen["methods"]))
        return 0
    if args.mode == "p2p":
        if args.steps < 1:
            parser.error(f"--steps must be >= 1, got {args.steps}")
        if args.arap_vertices < 10:
            parser.error(f"--arap-vertices must be >= 10, got {args.arap_vertices}")
        if args.first is not None and not 1 <= args.first <= args.steps:
            parser.error(f"--first must be in 1..--steps ({args.steps}), got {args.first}")
        slow_setup_warning(parser.prog, SLOW_SETUPS["p2p"])
        with beat:
            print_p2p(run_p2p(args.steps, args.arap_vertices, args.first))
        return 0
    if args.mode == "setup":
        for name, value, low in (("repeat", args.repeat, 1), ("seeds", args.seeds, 0)):
            if value < low:
                parser.error(f"--{name} must be >= {low}, got {value}")
        with beat:
            print_setup(run_setup(args.repeat, args.seeds))
        return 0
    if args.mode == "frame":
        try:
            frame_setup(args.grid, args.vertices, args.frames, args.recompute)
        except ValueError as exc:
            parser.error(f"--{exc}")
        with beat:
            print_frame(run_frame(args.grid, args.vertices, args.frames, args.recompute))
        return 0
    try:
        bem_setup(args.grid, args.vertices, args.repeat)
    except ValueError as exc:
        parser.error(f"--{exc}")
    for name, value, low in (("random-seeds", args.random_seeds, 0),
                             ("random-vertices", args.random_vertices, 3)):
        if value < low:
            parser.error(f"--{name} must be >= {low}, got {value}")
    if args.mode == "lightning":
        with beat:
            print_lightning(run_lightning(args.grid, args.vertices, args.repeat))
            print_lightning_setup(run_lightning_setup(args.repeat, args.giraffe))
        return 0
    with beat:
        r = run(args.grid, args.vertices, args.repeat, args.formulation)
    print(f"{r['points']} interior points of a {args.grid}x{args.grid} grid, "
          f"{r['vertices']}-vertex cage, formulation {r['formulation']!r} ({r['sub_edges']} "
          f"sub-edges), {r['threads']} threads on {r['cores']} cores")
    print(f"  igl.mvc                       {r['igl_mvc']:8.3f} s")
    print(f"  mean_value                    {r['mean_value']:8.3f} s")
    print(f"  biharmonic_bem precompute     {r['biharmonic_bem_precompute']:8.3f} s")
    print(f"  biharmonic_bem evaluate       {r['biharmonic_bem_evaluate']:8.3f} s")
    if r["biharmonic_bem_single_level"] is not None:
        print(f"  biharmonic_bem evaluate, single-level far field {r['biharmonic_bem_single_level']:8.3f} s "
              f"(multilevel / single-level = "
              f"{r['biharmonic_bem_evaluate'] / r['biharmonic_bem_single_level']:.2f})")
    print(f"  evaluate / igl.mvc                    = {r['ratio_evaluate_over_mvc']:.2f}")
    print(f"  (bem precompute + evaluate) / igl.mvc = {r['ratio_bem_over_mvc']:.2f}   (target <= {BEM_TARGET:g})")
    print(f"  igl.mvc / mean_value                  = {r['ratio_mvc_over_mean_value']:.1f}   (target >= 5)")
    print(f"  biharmonic_bem evaluate term by term (no box expansions) {r['biharmonic_bem_term_by_term']:8.3f} s; "
          f"largest |Δα|, |Δβ| / diameter from the expanded values {r['expanded_vs_term_by_term']:.1e} "
          f"(its own change under a one-ulp move {r['term_by_term_rounding']:.1e})")
    if args.random_seeds:
        with heartbeat(f"{parser.prog} {args.mode} (random cages)"):
            print_random(run_random(args.grid, args.random_vertices, args.random_seeds, args.repeat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
