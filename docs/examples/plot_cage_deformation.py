"""
Deform a shape with a cage
==========================

A cage-based map sends a point x to f(x) = Σ α_j(x) f_j + β_j(x) d_j (paper Eq. 4): f_j the
target vertices, d_j the normal derivatives.  With ``orthogonal_derivatives`` (Sec. 5.1,
s_j = 1) d_j is the unit normal of each target edge, so the map keeps right angles at the
target boundary: the checker lines leave it square.  ``mean_value`` has no β: its map is
Σ α_j f_j, and its checker lines meet the target edges at the angles interpolation gives.
"""

import matplotlib.pyplot as plt
import numpy as np

import coords
from coords.deform import cage_map, orthogonal_derivatives
from coords.compare.plotting import checker_mesh, draw_cage, draw_deformed

# the unit square with its edge midpoints as vertices (8 vertices, 8 edges)
cage = coords.Cage([[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [0.5, 1], [0, 1], [0, 0.5]])
# the target: the top midpoint pulled up, the right midpoint pushed in
target = cage.vertices.copy()
target[5] += [0.0, 0.35]
target[3] += [-0.2, 0.0]

# the square triangulated along the lines of a checkerboard of 0.125 squares (the texture)
tri = checker_mesh(cage, period=0.125, resolution=40)
points = tri.points

biharmonic = coords.make("biharmonic_bem", cage)
schemes = {"biharmonic, s_j = 1": biharmonic, "mean value": coords.make("mean_value", cage)}


def deform(scheme, x, derivatives=0):
    """The map of ``scheme`` to ``target`` at points x (d_j only for schemes with β)."""
    d = orthogonal_derivatives(cage, target) if scheme.hermite else None
    return cage_map(scheme, x, target, d, derivatives=derivatives)


# the drawing mesh has points on the cage vertices, where derivatives are not defined:
# the Jacobians come from interior samples
interior = cage.sample_interior(500)
maps = {label: (deform(s, points), deform(s, interior, derivatives=1)) for label, s in schemes.items()}

# %%
# The checkerboard of the square, drawn at its images; the red polygon is the target cage.
fig, axes = plt.subplots(1, 3, figsize=(10, 3.6))
draw_deformed(axes[0], tri, points)
draw_cage(axes[0], cage, color="r")
axes[0].set_title("rest")
for ax, (label, (drawn, sampled)) in zip(axes[1:], maps.items()):
    draw_deformed(ax, tri, drawn.image)
    draw_cage(ax, target, color="r")
    det = np.linalg.det(sampled.jacobian)
    ax.set_title(f"{label}\nmin det J = {det.min():.2f}")
plt.show()
