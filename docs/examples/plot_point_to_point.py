"""
A point-to-point drag
=====================

Point-to-point deformation (paper Sec. 5.4): the user moves a few control points and the
method finds a map that takes them there.  ``thickness`` is the paper's method (cage map with
unit target normals, minimising Eq. 22 subject to f(p_i) = q_i); ``mls_rigid`` is moving
least squares (Schaefer et al. 2006) for comparison.  The drag is the packaged bar's: its
middle control point moves up by 2 in steps, each solve warm-started from the previous one.
"""

import matplotlib.pyplot as plt

import coords.p2p as p2p
from coords.shapes import packaged
from coords.compare.plotting import checker_mesh, draw_cage, draw_deformed

cage = packaged.load("bar")                          # 44 vertices, [0, 10] x [0, 1]
points = packaged.control_points("bar", "three")     # (3, 2)
steps = 4

# the bar triangulated along the lines of a checkerboard of 0.5 squares (the texture)
tri = checker_mesh(cage, period=0.5, resolution=80)
samples = tri.points

fig, axes = plt.subplots(2, 1, figsize=(8, 5))
for ax, name in zip(axes, ["thickness", "mls_rigid"]):
    deformer = p2p.make(name, cage, points)
    result = None
    for step in range(1, steps + 1):
        result = deformer.solve(packaged.drag("bar", "three", step, steps), warm_start=result)
    print(f"{name}: residual {result.residual:.1e}, energy {result.energy:.3g}, "
          f"{result.iterations} iterations in the last step")
    draw_deformed(ax, tri, result.map(samples))
    targets = packaged.drag("bar", "three", steps, steps)
    ax.plot(targets[:, 0], targets[:, 1], "ro")
    if result.target_vertices is not None:
        draw_cage(ax, result.target_vertices, color="r", lw=0.6)
    ax.set_title(name)
plt.show()
