"""
Compare two schemes' accuracy
=============================

Harmonic coordinates solve Δα_j = 0 with α_j the hat function on the boundary (paper Eqs. 1-2).
Two schemes compute them: ``harmonic_bem`` (boundary elements) and ``harmonic_fem``
(piecewise-linear finite elements, Joshi et al. 2007).  We measure both against an
independent reference, ``coords.compare.reference.harmonic_reference`` (quadratic finite elements at
two refinement levels, which also estimate their own error).
"""

import matplotlib.pyplot as plt
import numpy as np

import coords
from coords.compare.reference import harmonic_reference

cage = coords.Cage(coords.shapes.l_shape())
# points at least 5% of the diameter from the boundary (the reference's error estimate holds
# there; next to the vertices every discretisation has its largest error)
points = cage.sample_interior(400, seed=0)
points = points[cage.boundary_distance(points) > 0.05 * cage.diameter]

reference = harmonic_reference(cage, points, level=1)
print(f"reference error estimate: {reference.error:.1e}")

errors = {}
for name in ["harmonic_bem", "harmonic_fem"]:
    alpha = coords.make(name, cage)(points).alpha
    errors[name] = np.abs(alpha - reference.alpha).max(axis=0)    # per column j
    print(f"{name}: max |α − reference| = {errors[name].max():.1e}")

# %%
# The error of each column α_j, vertex by vertex.
fig, ax = plt.subplots(figsize=(6, 3.5))
width = 0.4
for k, (name, e) in enumerate(errors.items()):
    ax.bar(np.arange(cage.m) + (k - 0.5) * width, e, width, label=name)
ax.axhline(reference.error, color="k", ls="--", lw=0.8, label="reference's own error")
ax.set_yscale("log")
ax.set_xlabel("vertex j")
ax.set_ylabel("max |α_j − reference|")
ax.legend()
fig.tight_layout()
plt.show()
