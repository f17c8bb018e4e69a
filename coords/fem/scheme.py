"""Common base of the finite-element schemes: mesh once, solve once, interpolate per chunk."""

from __future__ import annotations

import numpy as np

import numbers

from .._validate import choice, positive_real
from ..cage import INSIDE, ON_VERTEX, Cage
from ..options import Derived, Option
from ..scheme import Scheme
from .mesh import CageMesh, hat_values
from .meshing import triangulate
from .singular import VertexSingularities

#: Default triangle-area bound, as a fraction of the cage area: about 3200 triangles (the
#: option ``max_triangle_area`` is relative to diameter²; its default is this times
#: area / diameter²).  Measured on the
#: unit square (points 0.1 diameters inside, against area/64000): the FEM error is 5e-4 for
#: biharmonic α (harmonic 1.7e-4), 50x below the difference between biharmonic_bem's default
#: and a refined BEM, at an interactive set-up (docs/schemes.md, "Set-up cost").  area/8000
#: quarters the error for 4x the triangles.  (Measured on ungraded meshes; graded ones have
#: 1.1-6x more triangles on the built-in cages.)
DEFAULT_AREA_FRACTION = 1 / 2000
#: Refuse area bounds that would make more triangles than this (memory, minutes of solving).
MAX_TRIANGLES = 2_000_000
# Triangle makes about this many triangles per (cage area / area bound) with a 30° bound (measured
# on the built-in cages: 1.55-1.6).
_TRIANGLES_PER_AREA = 1.6


def default_max_triangle_area(cage: Cage) -> float:
    """The default ``max_triangle_area`` of ``cage``: :data:`DEFAULT_AREA_FRACTION` × area /
    diameter²."""
    return cage.area * DEFAULT_AREA_FRACTION / cage.diameter**2


MAX_TRIANGLE_AREA = Option(
    Derived(lambda scheme, params: default_max_triangle_area(scheme.cage),
            "cage area / 2000, over diameter²"), positive_real,
    "upper bound on the triangle areas / cage diameter²",
)


def _renamed_max_area(scheme) -> str:
    return (f"use max_triangle_area, relative to the cage diameter² instead of absolute "
            f"(max_area=a is max_triangle_area=a/{scheme.cage.diameter**2:.6g} for this cage: "
            f"a / diameter²)")


#: The former names of the mesh options (raising, with the replacement).
RENAMED_MESH_OPTIONS = {"max_area": _renamed_max_area}


def validate_grading(value, name: str = "grading") -> float:
    """Validate a grading exponent μ: a real number with 0 <= μ < 1."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not (0.0 <= value < 1.0):  # also rejects NaN
        raise ValueError(
            f"{name} must satisfy 0 <= {name} < 1 (mesh size ~ h·(r/R)^{name} near the cage "
            f"vertices; 0: no grading), got {value!r}"
        )
    return value


# Why the FEM schemes grade by default: max error at points >= 2% of the diameter inside
# (coords.compare.accuracy.band_points) against coords.compare.reference (level 2 for the plate,
# level 1 for harmonic), ungraded -> grading 0.75 at the default max_triangle_area: L harmonic_fem
# 1.5e-2 -> 1.1e-3, biharmonic_fem 2.5e-2 -> 1.8e-3, biharmonic_plate 2.4e-2 -> 1.3e-3; pants
# 3.0e-2 -> 1.6e-3, 6.7e-2 -> 4.6e-3, 5.5e-2 -> 3.2e-3; random 10-gon (337°) 3.9e-2 -> 1.0e-3,
# 4.4e-2 -> 4.1e-3, 4.2e-2 -> 3.6e-3; for 1.8-2.1x the triangles (11x on the 10-gon, whose
# narrow parts get the width bound).
def grading_option(default: float) -> Option:
    """The ``grading`` option of a finite-element scheme, with the scheme's own default."""
    return Option(default, validate_grading,
                  "exponent μ in [0, 1) of the mesh size h·(r/R)^μ near every cage vertex "
                  "(r: distance to the vertex, R: half its shorter edge); 0: no grading")


def mesh_options(grading: float, **more: Option) -> dict[str, Option]:
    """The options of a finite-element scheme: ``max_triangle_area`` and ``grading`` (the
    scheme's default exponent; :class:`FEMScheme` documents both), then the scheme's own
    ``more``."""
    return {"max_triangle_area": MAX_TRIANGLE_AREA, "grading": grading_option(grading), **more}


#: Values of the ``singular`` option of the biharmonic FEM schemes.
SINGULAR_CHOICES = ("subtract", "none")

SINGULAR = Option(
    "subtract", lambda value, name: choice(value, name, SINGULAR_CHOICES),
    "'subtract': solve for u - σ, σ the vertex singular functions Xφ, Yφ (coords.fem.singular), "
    "and add σ back; 'none': solve for u itself",
)


def vertex_singularities(mesh: CageMesh, context: str) -> VertexSingularities:
    """The singular parts σ for ``mesh``'s cage (its frame), with failures naming ``context``.

    Raises
    ------
    RuntimeError
        If no branch cut can be routed through the exterior from some vertex (a cage that
        nearly touches itself); ``singular='none'`` avoids σ.
    """
    try:
        return VertexSingularities(mesh.cage)
    except RuntimeError as exc:
        raise RuntimeError(f"{context}: the vertex singular functions could not be built: {exc}; "
                           f"pass singular='none' to solve without them") from exc


def estimated_triangles(cage: Cage, max_area: float) -> float:
    """Triangles an ungraded mesh gets, about 1.6 · area / max_area (``max_area`` in the cage's
    units: ``max_triangle_area · diameter²``): a lower bound for a graded
    one (measured: graded meshes with the default exponents have 1.1-6x more on the built-in
    cages, 10x more on random polygons with narrow parts)."""
    return _TRIANGLES_PER_AREA * cage.area / max_area


class FEMScheme(Scheme):
    """A scheme whose coordinates are piecewise-linear fields on a quality triangulation.

    Subclasses implement :meth:`_solve`, returning nodal ``alpha`` (and ``beta``) arrays.  All
    take ``max_triangle_area`` and ``grading`` (the mesh options of :func:`~coords.fem.meshing.triangulate`;
    each scheme chooses its default grading).  The
    mesh is built for a copy of the cage moved to its bounding-box centre and scaled to unit
    diameter (coordinates are invariant under similarity, β scales with length), so Triangle
    and libigl work at unit scale whatever the caller's units.

    Evaluation: interior points are located with matplotlib's trapezoid map and interpolated
    barycentrically; boundary points get the exact hat functions (and β = 0) — for schemes
    with ``edge_interpolating = False`` (a free boundary) only the cage vertices do, and
    points on the edges are interpolated like interior ones; gradients are
    the constant gradients of the triangle under the point (for ``ON_EDGE`` points the
    triangle on that stretch of the edge, i.e. the inner limit; for points on interior mesh
    edges the gradient of one of the adjacent triangles).  Schemes that subtract the vertex
    singularities (``singularities`` set by ``_solve``, :mod:`coords.fem.singular`) add σ and
    its analytic derivatives to the interpolated remainder.

    Other Parameters
    ----------------
    max_triangle_area : float, default cage area / 2000, over diameter²
        Upper bound on the triangle areas, relative to the squared cage diameter (about 3200
        triangles before grading by default; see :data:`DEFAULT_AREA_FRACTION`).
    grading : float, default: the scheme's
        Mesh size ``h·(r/R)^grading`` within R (half the shorter adjacent edge) of every cage
        vertex (:func:`coords.fem.triangulate`); 0: an ungraded Triangle mesh.

    Attributes
    ----------
    mesh : CageMesh
        The mesh, in the normalised frame ``(x - center) / scale``.
    center : (2,) float
    scale : float
    nodal : dict of str to (n, m) float
        ``alpha`` (and ``beta``, in the caller's units) at the mesh vertices, or their
        remainders ``u - σ`` when ``singularities`` is set.
    singularities : VertexSingularities or None
        The subtracted singular parts σ, in the mesh's frame (β per unit normal derivative
        there); None for the schemes and options that do not subtract them.
    """

    lagrange = True
    edge_interpolating = True
    max_derivative = 1
    smooth = False
    options = mesh_options(0.0)
    renamed_options = RENAMED_MESH_OPTIONS
    singularities = None

    def _precompute(self, max_triangle_area, grading, **options):
        cage = self.cage
        extra = "".join(f", {key}={value!r}" for key, value in options.items())
        self.context = (f"scheme {self.name!r} (max_triangle_area={max_triangle_area:.6g}, "
                        f"grading={grading:g}{extra})")
        estimate = estimated_triangles(cage, max_triangle_area * cage.diameter**2)
        if estimate > MAX_TRIANGLES:
            raise ValueError(
                f"{self.context}: max_triangle_area={max_triangle_area:.6g} would make at least "
                f"{estimate:.3g} triangles (limit {MAX_TRIANGLES}); choose max_triangle_area >= "
                f"{max_triangle_area * estimate / MAX_TRIANGLES:.3g}"
            )
        self.center, self.scale = cage.center, cage.diameter
        unit = Cage((cage.vertices - self.center) / self.scale)
        # the normalised frame has unit diameter: the relative area is the area there
        self.mesh: CageMesh = triangulate(unit, max_triangle_area, self.context, grading)
        self.nodal = self._solve(self.mesh, **options)
        if "beta" in self.nodal:
            self.nodal["beta"] = self.nodal["beta"] * self.scale

    #: For schemes with α only: ``weights(mesh, context, **options) -> (n, m)`` nodal α (the
    #: scheme's options besides the mesh ones by keyword), which the default :meth:`_solve` calls.
    weights = None

    def _solve(self, mesh: CageMesh, **options) -> dict[str, np.ndarray]:
        """Nodal coordinates on ``mesh``: ``{"alpha": (n, m)}`` and ``"beta"`` if hermite."""
        if self.weights is None:
            raise NotImplementedError
        return {"alpha": self.weights(mesh, self.context, **options)}

    def _floats_per_point(self, derivatives):
        # per field: the (3, m) corner values, the (m,) values and the (m, 2) gradients
        out = len(self.nodal) * self.cage.m * (4 + 2 * derivatives) + 16
        if self.singularities is not None:
            out += self.singularities.floats_per_point(derivatives)
        return out

    def _singular_parts(self, local, derivatives: int) -> dict[str, np.ndarray]:
        """σ at points in the mesh's frame, as ``{"alpha", "beta", "grad_alpha", ...}`` in the
        caller's units (β scales with length, so ∇β does not), or {} without singularities."""
        if self.singularities is None:
            return {}
        m = self.cage.m
        values, grads, hess = self.singularities.evaluate(local, derivatives)
        out = {"alpha": values[:, :m], "beta": values[:, m:] * self.scale}
        if derivatives >= 1:
            out["grad_alpha"], out["grad_beta"] = grads[:, :m] / self.scale, grads[:, m:]
        if derivatives >= 2:
            out["hess_alpha"], out["hess_beta"] = hess[:, :m] / self.scale**2, hess[:, m:] / self.scale
        return out

    def _evaluate(self, points, code, index, t, derivatives):
        local = (points - self.center) / self.scale
        tri = self.mesh.locate(local, code, index, t)
        # exact data where the scheme prescribes it: the whole boundary for the edge-interpolating
        # schemes, only the cage vertices for those with a free boundary (igl_biharmonic)
        boundary = np.flatnonzero(code != INSIDE if self.edge_interpolating else code == ON_VERTEX)
        singular = self._singular_parts(local, derivatives)
        out = {}
        for key, nodal in self.nodal.items():
            values, grads = self.mesh.interpolate(nodal, local, tri, derivatives)
            if key in singular:
                values += singular[key]
            # exact boundary data rather than its rounded interpolant
            values[boundary] = (hat_values(self.cage.m, code[boundary], index[boundary], t[boundary])
                                if key == "alpha" else 0.0)
            out[key] = values
            if grads is not None:
                out["grad_" + key] = grads / self.scale
                if key in singular:
                    out["grad_" + key] += singular["grad_" + key]
        return out
