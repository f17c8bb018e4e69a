"""Evidence behind the explanations of failing claims (issue 19) that the experiments' JSONs do
not hold themselves: each test is what a ``why`` cites."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import coords
from coords import shapes
from coords.experiments._common import off_virtual_vertices

COMMITTED = Path(__file__).resolve().parent.parent / "paper_figs"


def _smooth_residual(cage, max_subedge_length):
    """max |∂f/∂n - d| at three points of every edge for f = x e^x cos y (hermite_properties)."""
    def grad(p):
        x, y = p[:, 0], p[:, 1]
        e = np.exp(x)
        return np.column_stack([(1 + x) * e * np.cos(y), -x * e * np.sin(y)])

    d = cage.normal_derivative_data(grad, 8)
    f = cage.vertices[:, 0] * np.exp(cage.vertices[:, 0]) * np.cos(cage.vertices[:, 1])
    scheme = coords.make("biharmonic_bem", cage, max_subedge_length=max_subedge_length)
    pts, edge, t = cage.edge_points([0.3, 0.513, 0.7])
    keep = off_virtual_vertices([scheme], edge, t)
    pts, edge = pts[keep], edge[keep]
    dn = np.einsum("nk,nk->n", scheme(pts, derivatives=1).gradient(f, d), cage.normals[edge])
    return float(np.abs(dn - d[edge]).max())


def test_smooth_data_residual_falls_with_the_subedge_length_on_a_fixed_cage():
    """hermite_properties' smooth-data rate claim refines the cage and the sub-edges together
    (about 6 sub-edges per edge at every level), where the consistent residual does not fall;
    on a fixed cage (the 16-edge square) it falls with the sub-edge length, by more than 2x per
    halving (measured 2.7e-3, 1.0e-3, 3.7e-4)."""
    cage = coords.Cage(coords.Cage(shapes.square()).refine(3).cage.vertices)
    residuals = [_smooth_residual(cage, s) for s in (0.03, 0.015, 0.0075)]  # of the diameter
    assert residuals[0] > 2 * residuals[1] > 4 * residuals[2]


def test_bem_fem_differences_are_within_the_sum_of_the_errors():
    """fem_vs_bem's 'below the larger of the two errors' fails where the two errors are alike;
    the bound two approximations of one solution obey, the sum of their errors, holds for every
    function, cage and BEM formulation at the finest level of the committed table."""
    table = json.loads((COMMITTED / "fem_vs_bem.json").read_text())["table"]
    checked = 0
    for kind, functions in table.items():
        for cages in functions.values():
            for entry in cages.values():
                finest = entry["rows"][-1]
                fem = finest[f"{kind}_fem"]["max"]
                for key, value in finest.items():
                    if key.endswith("_fem_difference_max"):
                        bem = finest[key.removesuffix("_fem_difference_max")]["max"]
                        assert value <= bem + fem, (kind, key, value, bem, fem)
                        checked += 1
    assert checked >= 20
