"""Bounded biharmonic weights with point handles + linear blend skinning (Jacobson et al. 2011).

Jacobson, Baran, Popović, Sorkine, "Bounded biharmonic weights for real-time deformation",
SIGGRAPH 2011: each control point p_i is a point handle with a weight w_i minimising the
Laplacian energy ½∫(Δw_i)² subject to w_i(p_j) = δ_ij and 0 ≤ w_i ≤ 1 (their Eq. 2-4, natural
boundary conditions on the shape's outline), and the shape deforms by linear blend skinning
(their Eq. 1):

    f(x) = Σ_i w_i(x) T_i x,    T_i x = s_i R_i (x − p_i) + q_i,

i.e. the affine transformation of handle i is chosen so that it takes p_i to q_i; with
w_i(p_j) = δ_ij, f(p_i) = q_i.  The user drags the handles (translations); the rotations R_i
and scales s_i are either set by hand or fitted automatically (:class:`BBWLBS`).
"""

from __future__ import annotations

import copy

import igl
import numpy as np

from .._validate import as_real_array, integer
from ..fem.linalg import checked_call
from ..fem.solve import laplacian_and_mass
from ..options import NOT_CONVERGED, Derived, Option
from .arap import DEFAULT_VERTICES, arap_energy
from .base import Deformer, register
from .fit import fit_similarity
from .mesh import HandleMesh, triangle_areas, vertices_option

#: Relative KKT residual above which a point-handle BBW column is taken as not converged.
#: coords.fem's 3e-9 (cage-vertex handles) flags libigl's converged point-handle weights:
#: measured 7.0e-9 on shapes.rectangle at 5000 vertices with no iteration limit (the weights identical
#: from max_iterations = 50 on), against >= 6.9e-5 when stopped at max_iterations = 10 (rectangle,
#: L; 600-5000 vertices).  A stop just short of the optimum can pass: the rectangle at 2000
#: vertices, max_iterations = 50 gives 5.1e-9 with weights 1.7e-7 from the converged ones (2.7e-3 at 10).
KKT_TOLERANCE = 3e-8
#: Automatic rotation modes.
AUTO_MODES = ("auto", "auto_scale")


def _rotations(value, name):
    """'auto', 'auto_scale', or a 1-D sequence of finite angles in radians (as a tuple)."""
    if isinstance(value, str):
        if value not in AUTO_MODES:
            raise ValueError(f"{name} must be 'auto', 'auto_scale' or an array of b angles in "
                             f"radians; got {value!r}")
        return value
    angles = as_real_array(value, name)
    if np.ndim(value) != 1 or angles.ndim != 1 or not np.isfinite(angles).all():
        raise ValueError(f"{name} must be a 1-D array of finite angles (radians, one per control "
                         f"point), got shape {np.shape(value)}")
    return tuple(float(a) for a in angles)


def _scales(value, name):
    """A 1-D sequence of finite positive scales (as a tuple)."""
    scales = as_real_array(value, name)
    if (np.ndim(value) != 1 or scales.ndim != 1 or not np.isfinite(scales).all()
            or (scales <= 0).any()):
        raise ValueError(f"{name} must be a 1-D array of finite numbers > 0 (one per "
                         f"control point), got {np.asarray(value).tolist()!r}")
    return tuple(float(s) for s in scales)


def _hand_set(rotations) -> bool:
    return not isinstance(rotations, str)


def point_handle_bbw(handle_mesh: HandleMesh, context: str,
                     max_iterations: int) -> tuple[np.ndarray, str | None]:
    """Bounded biharmonic weights of point handles at the mesh vertices ``handle_mesh.handles``.

    ``igl.bbw`` (active set) minimises ``w_iᵀ Q w_i``, ``Q = L M⁻¹ L`` (cotangent Laplacian,
    Voronoi masses, natural boundary conditions on the outline) with ``w_i = δ_ij`` at the
    handles and ``0 ≤ w_i ≤ 1``.  libigl ignores ``partition_unity`` and reports no convergence,
    so, as :func:`coords.fem.bbw` does for cage vertices, the rows are normalised here and the KKT
    conditions of every column checked (:data:`KKT_TOLERANCE`, looser than coords.fem's: see
    there).  Restarting ``igl.bbw`` from ``W0`` cannot confirm convergence instead: in 2.6.3 a
    restart with ``W0`` = a converged result and ``max_iter=2`` returns the 2-iteration result
    from scratch (measured), i.e. ``W0`` is not used as a warm start.

    Parameters
    ----------
    handle_mesh : HandleMesh
    context : str
    max_iterations : int
        libigl's active-set iteration limit (>= 2).

    Returns
    -------
    weights : (n, b) float
        Rows sum to one; row ``handles[i]`` is e_i exactly.
    failure : str or None
        If a column violates its optimality conditions (libigl stopped at ``max_iterations``),
        the message saying so (the deformer applies its ``not_converged`` policy).
    """
    mesh, h = handle_mesh.mesh, handle_mesh.handles
    b = len(h)
    w = checked_call(context, f"libigl bbw (max_iterations={max_iterations})", igl.bbw,
                     mesh.vertices, mesh.triangles, h, np.eye(b), max_iter=max_iterations)
    if not np.isfinite(w).all():
        raise RuntimeError(f"{context}: igl.bbw gave non-finite weights")
    residual = _kkt_residual(mesh, context, w, h)
    failure = None
    if (residual > KKT_TOLERANCE).any():
        failure = (f"{context}: libigl's active-set solver stopped at its iteration limit "
                   f"(max_iterations={max_iterations}) before converging for "
                   f"{(residual > KKT_TOLERANCE).sum()} of {b} handles (largest relative KKT "
                   f"residual {residual.max():.3g}); raise max_iterations")
    w = np.clip(w, 0.0, None)  # the active set stops with weights down to -4e-10
    w = w / w.sum(axis=1, keepdims=True)
    w[h] = np.eye(b)
    return w, failure


def _kkt_residual(mesh, context: str, w: np.ndarray, handles: np.ndarray) -> np.ndarray:
    """(b,) relative KKT violation of ``min wᵀQw, w_h = e_i, 0 ≤ w ≤ 1`` per column.

    The scaling of :func:`coords.fem.solve._bbw_kkt_residual`, with the free rows being every
    vertex but the handles (the outline is free here).
    """
    L, mass = laplacian_and_mass(mesh, context)
    Q = (L.multiply(1.0 / mass[None, :]).tocsr() @ L).tocsr()
    free = np.setdiff1d(np.arange(mesh.n), handles)
    Qf = Q[free]
    wf = w[free]
    gradient = Qf @ w
    sign = np.where(wf <= 0, -1.0, np.where(wf >= 1, 1.0, 0.0))
    dual = np.where(sign == 0, np.abs(gradient), np.maximum(sign * gradient, 0.0))
    dual /= np.outer(abs(Qf) @ np.ones(mesh.n), np.abs(w).max(axis=0))
    primal = np.maximum(np.maximum(-wf, wf - 1.0), 0.0)
    return np.maximum(dual.max(axis=0, initial=0.0), primal.max(axis=0, initial=0.0))


@register
class BBWLBS(Deformer):
    """Point-handle bounded biharmonic weights + linear blend skinning (Jacobson et al. 2011).

    Precomputation: a Triangle mesh with the control points as vertices
    (:class:`~coords.p2p.mesh.HandleMesh`) and the normalised BBW weights of one point handle
    per control point (:func:`point_handle_bbw`).  Solve: per-handle transformations
    ``T_i x = a_i (x − p_i) + q_i``, a_i = s_i R_i, blended at the mesh vertices; the map at other
    points interpolates the weights piecewise-linearly and blends, so f(p_i) = q_i (up to the
    rounding of the barycentric coordinates, ~1e-16).

    Other Parameters
    ----------------
    vertices : int, default 2000
        Approximate number of mesh vertices.
    max_iterations : int, default 100
        libigl's active-set iteration limit for the weights.
    not_converged : {"raise", "warn"}, default "raise"
        What weights stopped at ``max_iterations`` short of the optimum do
        (:mod:`coords.convergence`; :class:`~coords.p2p.NotConverged` carries the deformer).
    rotations : "auto", "auto_scale" or (b,) angles, default "auto"
    scales : (b,) positive numbers, default all 1
        Only with hand-set angles.
    refit_rounds : int, default 10
        Only with automatic rotations: refit rounds (exactly that many; 0: the global fit only).

    Notes
    -----
    **Rotations.** The BBW paper's point handles carry full affine transformations that the
    user sets; this benchmark's users only drag them, so the rotations must come from
    somewhere:

    * ``rotations=<b angles>`` (radians), ``scales=<b numbers>`` (default 1): set by hand.  The
      same weights with other hand-set values: :meth:`with_rotations` (no recomputation).
    * ``rotations="auto"`` (``"auto_scale"``): **our reading**, not a statement from the paper
      (which we could not consult): a weighted Procrustes fit.  Start from the rotation
      (similarity) that best maps the control points onto the targets as a whole (least
      squares; identity for b = 1); then ``refit_rounds`` times: deform the mesh by LBS,
      U = Σ_i w_i T_i V, and refit each handle's rotation (and, for "auto_scale", a uniform
      scale) as the best fit of the rest vertices about p_i to the deformed ones about q_i,
      weighted by w_i times the vertex's Voronoi area:
      ``a_i = argmin Σ_v m_v w_i(v) |a (V_v − p_i) − (U_v − q_i)|²`` over rotations (similarities);
      in complex numbers, with μ_i = Σ_v m_v w_i(v) conj(V_v − p_i)(U_v − q_i),
      R_i = μ_i/|μ_i| and s_i = |μ_i| / Σ_v m_v w_i(v) |V_v − p_i|².  A rigid motion (similarity)
      of all targets is then reproduced exactly: the start is that motion, and it is a fixed
      point of the refits.

    What the result reports:

    * ``energy``: the ARAP energy Σ_t A_t min_R ‖J_t − R‖²_F of the LBS-deformed mesh
      (:func:`coords.p2p.arap.arap_energy`), so that it compares with ``arap``.
    * ``residual``: max_i |f(p_i) − q_i|.
    * ``iterations``: refit rounds run (0 for hand-set rotations).
    """

    name = "bbw_lbs"
    options = {
        "vertices": vertices_option(DEFAULT_VERTICES),
        "max_iterations": Option(100, lambda v, n: integer(v, n, minimum=2, maximum=100_000),
                                 "active-set iteration limit of igl.bbw"),
        "not_converged": NOT_CONVERGED,
        "rotations": Option("auto", _rotations,
                            "'auto', 'auto_scale', or one angle per control point (radians)"),
        "scales": Option(Derived(lambda deformer, params: (1.0,) * deformer.b, "1 per control point"),
                         _scales, "one scale > 0 per control point",
                         ("rotations", _hand_set), "hand-set rotations (an array of angles)"),
        "refit_rounds": Option(10, lambda v, n: integer(v, n, minimum=0, maximum=10_000),
                               "refit rounds of the automatic rotations",
                               ("rotations", AUTO_MODES)),
    }
    renamed_options = {
        "max_iter": "use max_iterations (the same active-set iteration limit)",
        "fit_iterations": "use refit_rounds (the same count: exactly that many refits, not a limit)",
    }

    def _precompute(self, vertices, max_iterations, not_converged, rotations, scales=None,
                    refit_rounds=None):
        self._check_rotations(rotations, scales)
        self.context = (f"p2p method {self.name!r} (vertices={vertices}, "
                        f"max_iterations={max_iterations})")
        self.handle_mesh = HandleMesh(self.cage, self.control_points, vertices, self.context)
        self.weights, self.convergence_failure = point_handle_bbw(
            self.handle_mesh, self.context, max_iterations)
        self.areas = triangle_areas(self.handle_mesh.mesh)
        _, self.mass = laplacian_and_mass(self.handle_mesh.mesh, self.context)
        V = self.handle_mesh.vertices
        p = self.control_points
        # rest vertices about each handle, complex (n, b), and the fit's denominators (b,)
        self._offsets = (V[:, 0, None] - p[None, :, 0]) + 1j * (V[:, 1, None] - p[None, :, 1])
        self._fit_weights = self.mass[:, None] * self.weights
        self._fit_norms = (self._fit_weights * np.abs(self._offsets) ** 2).sum(axis=0)

    def _check_rotations(self, rotations, scales, name: str = "rotations") -> None:
        if isinstance(rotations, str):
            return
        if len(rotations) != self.b:
            raise ValueError(f"{name} must have one angle per control point: expected "
                             f"{self.b}, got {len(rotations)}")
        if len(scales) != self.b:
            raise ValueError(f"scales must have one value per control point: expected {self.b}, "
                             f"got {len(scales)}")

    def with_rotations(self, angles, scales=None) -> "BBWLBS":
        """The same deformer (shared mesh and weights) with hand-set rotations and scales.

        Parameters
        ----------
        angles : (b,) array_like
            Rotation of each handle, radians.
        scales : (b,) array_like or None
            Uniform scale of each handle (None: 1).

        Returns
        -------
        BBWLBS
            A new deformer (its own results; warm starts do not cross between the two).
        """
        rotations = _rotations(angles, "angles")
        if isinstance(rotations, str):
            raise ValueError(f"angles must be an array of b angles in radians, got {angles!r}")
        scales = (1.0,) * self.b if scales is None else _scales(scales, "scales")
        self._check_rotations(rotations, scales, "angles")
        other = copy.copy(self)
        params = {k: v for k, v in self.params.items() if k not in ("rotations", "scales", "refit_rounds")}
        other.params = dict(params, rotations=rotations, scales=scales)
        return other

    # ------------------------------------------------------------------ solve
    def _blend(self, a: np.ndarray, targets: np.ndarray, weights: np.ndarray, points: np.ndarray):
        """LBS f(x) = Σ_i w_i(x) (a_i (x − p_i) + q_i) for (N, 2) points with (N, b) weights."""
        z = points[:, 0] + 1j * points[:, 1]
        pc = self.control_points[:, 0] + 1j * self.control_points[:, 1]
        qc = targets[:, 0] + 1j * targets[:, 1]
        f = z * (weights @ a) + weights @ (qc - a * pc)
        return np.column_stack([f.real, f.imag])

    def _transforms(self, targets: np.ndarray):
        """(b,) complex a_i = s_i R_i and the number of refit rounds."""
        rotations = self.params["rotations"]
        if not isinstance(rotations, str):
            return np.asarray(self.params["scales"]) * np.exp(1j * np.asarray(rotations)), 0
        with_scale = rotations == "auto_scale"
        # start: the global least-squares rotation (or similarity) of the control points onto
        # the targets, the identity when it is undetermined (one point, or μ = 0)
        a = np.full(self.b, fit_similarity(self.control_points, targets, with_scale).a)
        V = self.handle_mesh.vertices
        for _ in range(self.params["refit_rounds"]):
            U = self._blend(a, targets, self.weights, V)
            moved = (U[:, 0, None] - targets[None, :, 0]) + 1j * (U[:, 1, None] - targets[None, :, 1])
            mu = (self._fit_weights * np.conj(self._offsets) * moved).sum(axis=0)
            size = np.abs(mu)
            # a handle whose fit is degenerate (μ = 0) keeps its previous transformation
            fitted = mu / np.where(self._fit_norms > 0, self._fit_norms, 1.0) if with_scale \
                else mu / np.where(size > 0, size, 1.0)
            a = np.where(size > 0, fitted, a)
        return a, self.params["refit_rounds"]

    def _solve(self, targets, warm_start):
        a, rounds = self._transforms(targets)
        U = self._blend(a, targets, self.weights, self.handle_mesh.vertices)
        handle_mesh, weights = self.handle_mesh, self.weights

        def mapper(points):
            return self._blend(a, targets, handle_mesh.interpolate(weights, points), points)

        residual = float(np.abs(mapper(self.control_points) - targets).max())
        return {"residual": residual, "energy": arap_energy(handle_mesh.mesh, self.areas, U),
                "iterations": rounds, "converged": True, "_mapper": mapper,
                "state": {"U": U, "transforms": a}}


__all__ = ["AUTO_MODES", "BBWLBS", "KKT_TOLERANCE", "point_handle_bbw"]
