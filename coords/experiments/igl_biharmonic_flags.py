"""Measure igl_biharmonic's promise flags: ``python -m experiments.igl_biharmonic_flags``.

Partition of unity and identity errors (mesh vertices and 300 interior points), Lagrange error,
smallest and largest nodal value, largest |α − hat| on the edges, set-up time; over the built-in
cages (both orientations), finer and graded meshes, 20 random star and 10 random simple polygons.
The numbers in :class:`coords.schemes.igl_biharmonic.IglBiharmonic`'s docstring come from here.
"""
import argparse
import time

import numpy as np
import coords
from coords import shapes
from coords.shapes.random import random_star_polygon, first_well_shaped

def measure(label, v, **opt):
    t0 = time.perf_counter()
    s = coords.make("igl_biharmonic", v, **opt)
    setup = time.perf_counter() - t0
    c = s.cage
    W = s.nodal["alpha"]; V = s.mesh.vertices * s.scale + s.center
    pts = c.sample_interior(1200, seed=1, oversample=1)[:300]
    r = s(pts)
    pou = max(abs(W.sum(1) - 1).max(), abs(r.alpha.sum(1) - 1).max())
    lin = max(abs(W @ c.vertices - V).max(), abs(r.alpha @ c.vertices - pts).max()) / c.diameter
    lag = abs(s(c.vertices).alpha - np.eye(c.m)).max()
    ep, e, t = c.edge_points([0.1, 0.37, 0.5, 0.83])
    edge = abs(s(ep).alpha - c.hat_functions(e, t)).max()
    print(f"{label:12s} m={c.m:3d} n={s.mesh.n:6d} pou={pou:.2e} lin={lin:.2e} lag={lag:.1e} "
          f"min={W.min():+.3e} max={W.max():.4f} edge_dev={edge:.2e} setup={setup:.2f}s", flush=True)
    return pou, lin, W.min()

def main(argv=None) -> int:
    """Print one line per cage and the worst values (module docstring); returns 0."""
    argparse.ArgumentParser(prog="python -m experiments.igl_biharmonic_flags",
                            description=__doc__.split("\n\n")[0]).parse_args(argv)
    out = []
    for name in shapes.BUILTIN:
        out.append(measure(name, shapes.builtin.vertices(name)))
        out.append(measure(name + "-cw", shapes.builtin.vertices(name)[::-1].copy()))
    for name in ["square", "l_shape", "star"]:
        cage = coords.Cage(shapes.builtin.vertices(name))
        out.append(measure(name + "-fine", shapes.builtin.vertices(name),
                           max_triangle_area=cage.area / 32000 / cage.diameter**2))
        out.append(measure(name + "-g.75", shapes.builtin.vertices(name), grading=0.75))
    rng = np.random.default_rng(0)
    for i in range(20):
        out.append(measure(f"star{i}", random_star_polygon(rng, int(rng.integers(5, 16)))))
    for i in range(10):
        out.append(measure(f"simple{i}", first_well_shaped(i, int(5 + i))))
    a = np.array(out)
    print(f"WORST pou={a[:,0].max():.2e} lin={a[:,1].max():.2e} min={a[:,2].min():+.3e} (largest min {a[:,2].max():+.3e})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
