"""Compile the numba kernels once, ahead of their first use.

numba compiles a kernel the first time it is called with new argument types and keeps the
machine code in its cache (``cache=True``, next to the source).  On a fresh install that first
call is slow (the BEM and Hermite kernels take longest to compile; docs/development.md, "Tests"),
and every process that starts before the cache is written compiles again.
``python -m coords.kernels.warmup`` compiles them all; ``--group NAME`` compiles one of
:data:`GROUPS`, so that two processes can share the work (``tests/conftest.py`` runs the
groups side by side before pytest-xdist starts its workers, which then load the cache).

Each group builds its schemes on the L-shaped cage and evaluates them, with every derivative
order they provide, at interior points, at points on the edges and on the vertices, from a
writable and from a read-only array (numba compiles a separate version for each).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

#: group -> the schemes it compiles (balanced: each is about half of the compile time; the
#: BEM kernels are shared, so the second group builds its BEM schemes last, by when the first
#: has usually cached them)
GROUPS = {
    "bem": ("biharmonic_bem:paper", "harmonic_bem", "biharmonic_bem"),
    "others": ("mean_value", "hermite_mean_value", "green", "harmonic_fem", "biharmonic_bem"),
}


def _points(cage) -> list[tuple[np.ndarray, bool]]:
    """(points, whether derivatives may be asked there): derivatives are not defined on the
    vertices."""
    inside = cage.sample_interior(40, seed=0)
    t = np.array([0.2718, 0.6180])  # off the virtual vertices of the BEM's refinement
    on_edges = (cage.vertices[:, None, :] * (1 - t)[None, :, None]
                + np.roll(cage.vertices, -1, axis=0)[:, None, :] * t[None, :, None]).reshape(-1, 2)
    read_only = np.vstack([inside, on_edges])
    read_only.setflags(write=False)
    return [(inside, True), (np.vstack([inside, on_edges]), True), (read_only, True),
            (np.vstack([inside, cage.vertices]), False), (cage.vertices, False)]


def compile_group(name: str) -> float:
    """Build and evaluate the schemes of ``GROUPS[name]``; returns the seconds it took.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`GROUPS`.
    """
    if name not in GROUPS:
        raise ValueError(f"group must be one of {sorted(GROUPS)}, got {name!r}")
    import coords
    from coords import shapes

    start = time.perf_counter()
    cage = coords.Cage(shapes.builtin.vertices("l_shape"))
    point_sets = _points(cage)
    for entry in GROUPS[name]:
        scheme_name, _, formulation = entry.partition(":")
        options = {"formulation": formulation} if formulation else {}
        scheme = coords.make(scheme_name, cage, **options)
        for points, derivatives in point_sets:
            for order in range(scheme.max_derivative + 1 if derivatives else 1):
                scheme(points, derivatives=order)
    cage.contains(point_sets[2][0])
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m coords.kernels.warmup", description=__doc__.splitlines()[0])
    parser.add_argument("--group", choices=sorted(GROUPS), action="append",
                        help="compile only this group (repeatable; default: all)")
    args = parser.parse_args(argv)
    for name in args.group or GROUPS:
        print(f"{name}: {compile_group(name):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
