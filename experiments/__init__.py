"""The checkout's ``python -m experiments ...`` and ``python -m experiments.alpha_positivity``.

The code is :mod:`coords.experiments` (installed with the wheel, also as the console script
``coords-experiments``); this folder only keeps the checkout's commands, and is not part of the
wheel (see ``compare/__init__.py``).
"""
