"""Experiments: one module per figure or study.

:data:`EXPERIMENTS` are the paper's figures and the studies with claims, each with
``run(out_dir, quick=False) -> dict``: ``python -m experiments`` runs them all (``--quick`` for
a reduced version, ``--out DIR``, ``--list``); each writes ``NAME.png`` and ``NAME.json`` into
``paper_figs/`` by default, or into the git-ignored ``paper_figs/quick/`` with ``--quick``.  A
module may add its own options with ``add_arguments(parser)`` (see
:mod:`coords.experiments.__main__`).

:data:`STUDIES` are the measurement studies behind the numbers of the docs and docstrings
(accuracy against the references, mesh convergence, ...), each a command line
``main(argv=None)`` that prints its tables: ``python -m experiments.NAME`` from the checkout.
"""

from __future__ import annotations

import types

from coords.registry import Registry

#: experiment name -> module (imported only when run: no work at import time)
EXPERIMENTS = {
    "biharmonic_fields": "coords.experiments.biharmonic_fields",
    "square_to_diamond": "coords.experiments.square_to_diamond",
    "bar_bending": "coords.experiments.bar_bending",
    "l_split_seam": "coords.experiments.l_split_seam",
    "square_self_maps": "coords.experiments.square_self_maps",
    "hermite_properties": "coords.experiments.hermite_properties",
    "fem_vs_bem": "coords.experiments.fem_vs_bem",
    "scheme_report": "coords.experiments.scheme_report",
    "bar_three_points": "coords.experiments.bar_three_points",
    "giraffe_arap_asap": "coords.experiments.giraffe_arap_asap",
    "giraffe_vhm": "coords.experiments.giraffe_vhm",
    "snake_bbw": "coords.experiments.snake_bbw",
    "pants_deformation": "coords.experiments.pants_deformation",
    "star_complex": "coords.experiments.star_complex",
    "alpha_positivity": "coords.experiments.alpha_positivity",
}


#: study name -> module (each with ``main(argv=None)``; imported only when run)
STUDIES = {
    "bem_accuracy": "coords.experiments.bem_accuracy",
    "reference_accuracy": "coords.experiments.reference_accuracy",
    "singular_convergence": "coords.experiments.singular_convergence",
    "lightning_agreement": "coords.experiments.lightning_agreement",
    "bem_lightning": "coords.experiments.bem_lightning",
    "igl_biharmonic_flags": "coords.experiments.igl_biharmonic_flags",
}


#: the registry of experiments (:mod:`coords.registry`), filled from :data:`EXPERIMENTS`
REGISTRY = Registry("experiment",
                    lambda obj: isinstance(obj, types.ModuleType) and callable(getattr(obj, "run", None)),
                    "a module with a run(out_dir, quick=False) function", modules_are_entries=True)
for _name, _module in EXPERIMENTS.items():
    REGISTRY.declare(_name, _module)

#: the registry of studies, filled from :data:`STUDIES`
STUDY_REGISTRY = Registry("study",
                          lambda obj: isinstance(obj, types.ModuleType) and callable(getattr(obj, "main", None)),
                          "a module with a main(argv=None) function", modules_are_entries=True)
for _name, _module in STUDIES.items():
    STUDY_REGISTRY.declare(_name, _module)


def load(name: str, study: bool = False):
    """The module of experiment ``name``, or of study ``name`` with ``study=True`` (imported now).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the available ones).
    ImportError
        If the module fails to import (the message gives the reason).
    """
    return (STUDY_REGISTRY if study else REGISTRY).get(name)
