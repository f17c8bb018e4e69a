"""
Make a scheme and look at its coordinates
=========================================

``coords.make(name, cage)`` does all the precomputation; calling the scheme evaluates the
coordinates at points.  Here the biharmonic coordinates of the L-shaped cage by the boundary
element method: α_j (one per vertex, paper Eq. 4) is 1 at its vertex and 0 at the others,
β_j (one per edge) vanishes on the boundary and has normal derivative δ_ij there (Eq. 7).
"""

import matplotlib.pyplot as plt
import numpy as np

import coords
from coords.compare.plotting import draw_cage, draw_field, render_mesh

cage = coords.Cage(coords.shapes.l_shape())
scheme = coords.make("biharmonic_bem", cage)
print(scheme)

# %%
# Evaluate on the points of a drawing mesh (grid points inside plus boundary samples).
tri = render_mesh(cage, resolution=50)
points = np.column_stack([tri.x, tri.y])
result = scheme(points)
print(result.alpha.shape, result.beta.shape)   # (N, m) each

# %%
# The exact promises hold to rounding: partition of unity (Eq. 6) and identity (Eq. 5).
print("max |Σα − 1| =", np.abs(result.alpha.sum(axis=1) - 1).max())
identity = result.alpha @ cage.vertices + result.beta @ cage.normals
print("max |Σα v + β n − x| =", np.abs(identity - points).max())

# %%
# α_0 and β_0 (the edge from vertex 0 to vertex 1); the dashed line is the zero level.
fig, axes = plt.subplots(1, 2, figsize=(8, 4))
for ax, values, label in [(axes[0], result.alpha[:, 0], "α_0"), (axes[1], result.beta[:, 0], "β_0")]:
    field = draw_field(ax, tri, values)
    draw_cage(ax, cage)
    ax.plot(*cage.vertices[0], "ko")
    ax.set_title(label)
    fig.colorbar(field, ax=ax, shrink=0.7)
plt.show()
