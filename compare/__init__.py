"""The checkout's ``python -m compare.MODULE`` commands.

The code is :mod:`coords.compare` (installed with the wheel); this folder holds only the entry
points the README and the docs name, each running the ``main`` of its ``coords.compare`` module.
It is not part of the wheel: a top-level ``compare`` in site-packages would take a generic name
(pyproject.toml, ``[tool.setuptools.packages.find]``).
"""
