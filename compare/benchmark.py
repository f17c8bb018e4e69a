"""Time biharmonic_bem and mean_value against igl.mvc on the same points, in one run.

    python -m compare.benchmark [--grid 512] [--vertices 100] [--repeat 3] [--formulation consistent]

Prints wall times (best of ``--repeat``) and the ratios set as targets: ``biharmonic_bem``
precompute + evaluation <= igl.mvc, and ``mean_value`` >= 5x faster than igl.mvc.  Kernels are
compiled (and cached) before timing.  igl.mvc runs on one core; our evaluation uses all of them
(``coords.registry.NUM_THREADS``), so the ratio depends on the machine and on its load: run it
on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import time

import igl
import numpy as np

import coords


def benchmark_cage(m: int) -> np.ndarray:
    """A non-convex, star-shaped 'flower' cage with m vertices inside [-1.3, 1.3]²."""
    theta = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    radius = 1.0 + 0.3 * np.cos(5.0 * theta)
    return np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])


def grid_points(cage: coords.Cage, n: int) -> np.ndarray:
    """Interior points of an n x n grid over the cage's bounding box (margin 2%)."""
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pad = 0.02 * (hi - lo)
    xs = np.linspace(lo[0] - pad[0], hi[0] + pad[0], n)
    ys = np.linspace(lo[1] - pad[1], hi[1] + pad[1], n)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return np.ascontiguousarray(grid[cage.contains(grid, boundary=False)])


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def run(grid: int = 512, vertices: int = 100, repeat: int = 3, formulation: str = "consistent") -> dict:
    """Run the benchmark and return the timings (seconds) and ratios."""
    cage = coords.Cage(benchmark_cage(vertices))
    points = grid_points(cage, grid)
    options = {"formulation": formulation}
    # warm-up: compile the numba kernels outside the timed region
    coords.make("biharmonic_bem", cage, **options)(points[:10])
    coords.make("mean_value", cage)(points[:10])
    V = np.ascontiguousarray(cage.vertices)

    t_mvc = _best(lambda: igl.mvc(points, V), repeat)
    t_mv = _best(lambda: coords.make("mean_value", cage)(points), repeat)
    t_pre = _best(lambda: coords.make("biharmonic_bem", cage, **options), repeat)
    scheme = coords.make("biharmonic_bem", cage, **options)
    t_eval = _best(lambda: scheme(points), repeat)
    system = scheme.system
    return {
        "points": len(points), "vertices": vertices, "formulation": formulation,
        "sub_edges": system.n, "threads": coords.registry.NUM_THREADS, "cores": os.cpu_count(),
        "igl_mvc": t_mvc, "mean_value": t_mv,
        "biharmonic_bem_precompute": t_pre, "biharmonic_bem_evaluate": t_eval,
        "ratio_bem_over_mvc": (t_pre + t_eval) / t_mvc,
        "ratio_mvc_over_mean_value": t_mvc / t_mv,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m compare.benchmark",
        description="Time biharmonic_bem (precompute + evaluation) and mean_value against "
                    "igl.mvc on the interior points of a grid over a flower-shaped cage.")
    parser.add_argument("--grid", type=int, default=512,
                        help="points per side of the grid over the cage's bounding box (512)")
    parser.add_argument("--vertices", type=int, default=100,
                        help="vertices of the flower cage (100)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="timings per measurement; the best is reported (3)")
    parser.add_argument("--formulation", choices=("consistent", "paper"), default="consistent",
                        help="biharmonic_bem formulation (consistent)")
    args = parser.parse_args(argv)
    r = run(args.grid, args.vertices, args.repeat, args.formulation)
    print(f"{r['points']} interior points of a {args.grid}x{args.grid} grid, "
          f"{r['vertices']}-vertex cage, formulation {r['formulation']!r} ({r['sub_edges']} "
          f"sub-edges), {r['threads']} threads on {r['cores']} cores")
    print(f"  igl.mvc                       {r['igl_mvc']:8.3f} s")
    print(f"  mean_value                    {r['mean_value']:8.3f} s")
    print(f"  biharmonic_bem precompute     {r['biharmonic_bem_precompute']:8.3f} s")
    print(f"  biharmonic_bem evaluate       {r['biharmonic_bem_evaluate']:8.3f} s")
    print(f"  (bem precompute + evaluate) / igl.mvc = {r['ratio_bem_over_mvc']:.2f}   (target <= 1)")
    print(f"  igl.mvc / mean_value                  = {r['ratio_mvc_over_mean_value']:.1f}   (target >= 5)")


if __name__ == "__main__":
    main()
