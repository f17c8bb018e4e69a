"""As-rigid-as-possible and as-similar-as-possible mesh deformation with point handles.

Both methods triangulate the shape with the control points as mesh vertices
(:class:`~coords.p2p.mesh.HandleMesh`), fix those vertices at the targets and minimise a
distortion energy of the piecewise-linear map over the other vertices' positions; the map at
arbitrary points is the piecewise-linear interpolant of the deformed vertices.

* ``arap``: Σ_t A_t min_{R ∈ SO(2)} ‖J_t − R‖²_F (per-triangle rotations, Sorkine & Alexa 2007,
  "As-rigid-as-possible surface modeling", Eq. 3, in libigl's triangle-element form), by
  libigl's local/global iterations (``igl.arap_precomputation`` / ``igl.arap_solve``).
* ``asap``: Σ_t A_t min_{S similarity} ‖J_t − S‖²_F (Igarashi, Moscovich, Hughes 2005,
  "As-rigid-as-possible shape manipulation", the similarity step; Liu et al. 2008 call it ASAP),
  which is quadratic in the positions: one sparse solve, libigl's least-squares conformal map
  (``igl.lscm``, Lévy et al. 2002) with the handles as its fixed vertices.
"""

from __future__ import annotations

import igl
import numpy as np

from .._validate import integer, positive_real
from ..fem.linalg import checked_call
from ..options import NOT_CONVERGED, Option
from .base import Deformer, register
from .mesh import HandleMesh, jacobians, rotation_angles, triangle_areas, vertices_option

#: Default mesh size: fast enough for interactive tests (the benchmark asks for 5000).
DEFAULT_VERTICES = 2000


def arap_energy(mesh, areas: np.ndarray, U: np.ndarray) -> float:
    """Σ_t A_t min_{R ∈ SO(2)} ‖J_t − R‖²_F of the piecewise-linear map ``mesh.vertices -> U``.

    With J = [[a, b], [c, d]] the nearest rotation has angle atan2(c − b, a + d), and the
    minimum is ‖J‖²_F − 2 √((a + d)² + (c − b)²) + 2 (closed-form 2D polar decomposition).
    libigl's ``ARAP_ENERGY_TYPE_ELEMENTS`` (its default for 2D triangle meshes) is this energy
    written with cotangent weights, Σ_t Σ_{ij ∈ t} ½ cot θ_ij |(u_i − u_j) − R_t(v_i − v_j)|².

    Parameters
    ----------
    mesh : CageMesh
    areas : (f,) float
        Rest triangle areas.
    U : (n, 2) float
        Deformed vertex positions.

    Returns
    -------
    float
    """
    J = jacobians(mesh, U)
    angle = rotation_angles(J)
    c, s = np.cos(angle), np.sin(angle)
    # ‖J − R‖² as a sum of squares (the closed form cancels to ~1e-16 at a rigid J)
    per = ((J[:, 0, 0] - c) ** 2 + (J[:, 0, 1] + s) ** 2 + (J[:, 1, 0] - s) ** 2
           + (J[:, 1, 1] - c) ** 2)
    return float(areas @ per)


def asap_energy(mesh, areas: np.ndarray, U: np.ndarray) -> float:
    """Σ_t A_t min_{S similarity} ‖J_t − S‖²_F = Σ_t A_t ½((a − d)² + (b + c)²).

    The nearest similarity to J = [[a, b], [c, d]] is [[x, −y], [y, x]] with x = (a + d)/2,
    y = (c − b)/2; what remains is J's anti-conformal part.  This equals Σ_t A_t (½‖J_t‖² −
    det J_t), the least-squares conformal energy that ``igl.lscm`` minimises.

    Parameters
    ----------
    mesh : CageMesh
    areas : (f,) float
    U : (n, 2) float

    Returns
    -------
    float
    """
    J = jacobians(mesh, U)
    per = 0.5 * ((J[:, 0, 0] - J[:, 1, 1]) ** 2 + (J[:, 0, 1] + J[:, 1, 0]) ** 2)
    return float(areas @ per)


class _MeshDeformer(Deformer):
    """Shared set-up: the handle mesh, its areas and the map (interpolated deformed vertices)."""

    def _build_mesh(self, vertices: int) -> None:
        self.context = f"p2p method {self.name!r} (vertices={vertices})"
        self.handle_mesh = HandleMesh(self.cage, self.control_points, vertices, self.context)
        self.areas = triangle_areas(self.handle_mesh.mesh)

    def _mapper(self, U: np.ndarray):
        handle_mesh = self.handle_mesh
        return lambda points: handle_mesh.interpolate(U, points)

    def _fields(self, U, targets, energy, iterations, converged) -> dict:
        residual = float(np.abs(U[self.handle_mesh.handles] - targets).max())
        return {"residual": residual, "energy": energy, "iterations": iterations,
                "converged": converged, "_mapper": self._mapper(U), "state": {"U": U}}


@register
class ARAP(_MeshDeformer):
    """As-rigid-as-possible deformation (Sorkine & Alexa 2007, Eq. 3) on a triangulated shape.

    The control points are mesh vertices fixed at their targets; libigl's local/global solver
    (``igl.arap_solve``, one call per iteration) alternates the best rotation of every triangle
    with a sparse Laplacian solve for the other vertices.  A cold solve starts from the rest
    mesh translated by the handles' mean displacement (so one control point gives the
    translation); a warm start from the previous result's deformed vertices.

    Other Parameters
    ----------------
    vertices : int, default 2000
        Approximate number of mesh vertices.
    max_iterations : int, default 2000
        Iteration limit (libigl's ``max_iter``); ARAP converges linearly and slowly (on the bar
        with 1681 vertices and a 0.3 rad rotation the step shrinks by ~0.94 per iteration).
    tolerance : float, default 1e-7
        Converged when no vertex moved more than ``tolerance * cage.diameter`` in the last
        iteration (the distance to the limit is then ~15x that, measured on the bar).
    not_converged : {"raise", "warn"}, default "raise"
        What a solve that reaches ``max_iterations`` does (:mod:`coords.convergence`).

    Notes
    -----
    What the result reports:

    * ``energy``: Σ_t A_t min_R ‖J_t − R‖²_F at the solution (:func:`arap_energy`; 0 for a rigid map).
    * ``residual``: max_i |U[handle_i] − q_i| (the handles are fixed: 0 up to rounding).
    * ``iterations``: local/global iterations run.
    """

    name = "arap"
    options = {
        "vertices": vertices_option(DEFAULT_VERTICES),
        "max_iterations": Option(2000, lambda v, n: integer(v, n, minimum=1, maximum=1_000_000),
                                 "iteration limit of the local/global solver (libigl's max_iter)"),
        "tolerance": Option(1e-7, positive_real,
                            "stop when the largest vertex step is below tolerance * diameter"),
        "not_converged": NOT_CONVERGED,
    }
    renamed_options = {"iterations": "use max_iterations (the same iteration limit)"}

    def _precompute(self, vertices, max_iterations, tolerance, not_converged):
        self._build_mesh(vertices)
        self.data = igl.ARAPData()
        # one local/global iteration per arap_solve call, so that convergence can be tested
        # (libigl runs exactly max_iter iterations with no stopping test; k calls with
        # max_iter = 1 give bit-for-bit the result of one call with max_iter = k, measured)
        self.data.max_iter = 1
        # arap_precomputation takes its handle indices as int32 in the 2.6.3 bindings (int64 is
        # rejected), unlike every other index argument
        checked_call(self.context, "libigl arap_precomputation", igl.arap_precomputation,
                     self.handle_mesh.vertices, self.handle_mesh.triangles, 2,
                     self.handle_mesh.handles.astype(np.int32), self.data)

    def _solve(self, targets, warm_start):
        if warm_start is not None:
            U = warm_start.state["U"].copy()
        else:
            # the rest mesh moved by the mean displacement of the handles: the energy is
            # translation invariant, and with one handle (every rotation about it is optimal)
            # this makes the answer the translation instead of wherever the iterations drift
            U = self.handle_mesh.vertices + (targets - self.control_points).mean(axis=0)
        U[self.handle_mesh.handles] = targets
        step_bound = self.params["tolerance"] * self.cage.diameter
        bc = np.ascontiguousarray(targets)
        converged, k = False, 0
        while k < self.params["max_iterations"]:
            new = checked_call(self.context, "libigl arap_solve", igl.arap_solve, bc, self.data, U)
            k += 1
            step = float(np.abs(new - U).max())
            U = new
            if not np.isfinite(step):
                raise RuntimeError(f"{self.context}: libigl arap_solve gave non-finite positions")
            if step <= step_bound:
                converged = True
                break
        return self._fields(U, targets, arap_energy(self.handle_mesh.mesh, self.areas, U), k,
                            converged)


@register
class ASAP(_MeshDeformer):
    """As-similar-as-possible deformation: the conformal energy with the handles fixed.

    Minimises Σ_t A_t min_S ‖J_t − S‖²_F over similarities S per triangle (Igarashi et al.
    2005, the first, similarity step of their two-step algorithm), which is the least-squares
    conformal energy Σ_t A_t (½‖J_t‖² − det J_t) (Lévy et al. 2002): one sparse linear solve,
    libigl's ``igl.lscm(V, F, b, bc)`` with the handles as ``b``.  A similarity of the targets
    gives that similarity of the shape (measured 4e-11 relative); a reflection of them does
    not give a reflection (the energy penalises orientation reversal).  With one control point
    the energy has no unique minimiser (every similarity fixing the target is optimal); the
    solve then returns the translation.

    Other Parameters
    ----------------
    vertices : int, default 2000
        Approximate number of mesh vertices.

    Notes
    -----
    What the result reports:

    * ``energy``: Σ_t A_t ½((a − d)² + (b + c)²) at the solution (:func:`asap_energy`).
    * ``residual``: max_i |U[handle_i] − q_i| (0: fixed vertices).
    * ``iterations``: 1.
    """

    name = "asap"
    options = {"vertices": vertices_option(DEFAULT_VERTICES)}

    def _precompute(self, vertices):
        self._build_mesh(vertices)

    def _solve(self, targets, warm_start):
        if self.b == 1:
            U = self.handle_mesh.vertices + (targets[0] - self.control_points[0])
        else:
            U, _ = checked_call(self.context, "libigl lscm", igl.lscm, self.handle_mesh.vertices,
                                self.handle_mesh.triangles, self.handle_mesh.handles,
                                np.ascontiguousarray(targets))
            if not np.isfinite(U).all():
                raise RuntimeError(f"{self.context}: libigl lscm gave non-finite positions")
            U = np.array(U, dtype=float)
            U[self.handle_mesh.handles] = targets  # libigl's fixed rows, exactly
        return self._fields(U, targets, asap_energy(self.handle_mesh.mesh, self.areas, U), 1, True)
