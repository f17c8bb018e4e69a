"""Experiments: one module per figure or study, each with ``run(out_dir, quick=False) -> dict``.

``python -m experiments`` runs them all (``--quick`` for a reduced version, ``--out DIR``,
``--list``); each writes ``NAME.png`` and ``NAME.json`` into ``paper_figs/`` by default, or into
the git-ignored ``paper_figs/quick/`` with ``--quick``.  A module may add its own options with
``add_arguments(parser)`` (see :mod:`experiments.__main__`).
"""

from __future__ import annotations

import types

from coords._registry import Registry

#: experiment name -> module (imported only when run: no work at import time)
EXPERIMENTS = {
    "biharmonic_fields": "experiments.biharmonic_fields",
    "square_to_diamond": "experiments.square_to_diamond",
    "bar_bending": "experiments.bar_bending",
    "l_split_seam": "experiments.l_split_seam",
    "square_self_maps": "experiments.square_self_maps",
    "hermite_properties": "experiments.hermite_properties",
    "fem_vs_bem": "experiments.fem_vs_bem",
    "scheme_report": "experiments.scheme_report",
    "bar_three_points": "experiments.bar_three_points",
    "giraffe_arap_asap": "experiments.giraffe_arap_asap",
    "giraffe_vhm": "experiments.giraffe_vhm",
    "snake_bbw": "experiments.snake_bbw",
    "pants_deformation": "experiments.pants_deformation",
    "star_complex": "experiments.star_complex",
    "alpha_positivity": "experiments.alpha_positivity",
}


#: the registry of experiments (:mod:`coords._registry`), filled from :data:`EXPERIMENTS`
REGISTRY = Registry("experiment",
                    lambda obj: isinstance(obj, types.ModuleType) and callable(getattr(obj, "run", None)),
                    "a module with a run(out_dir, quick=False) function", modules_are_entries=True)
for _name, _module in EXPERIMENTS.items():
    REGISTRY.declare(_name, _module)


def load(name: str):
    """The module of experiment ``name`` (imported now).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the available ones).
    ImportError
        If the experiment's module fails to import (the message gives the reason).
    """
    return REGISTRY.get(name)
