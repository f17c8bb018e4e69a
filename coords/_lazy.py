"""Submodules reachable as attributes of their package without importing them eagerly
(PEP 562): ``import coords; coords.p2p.make(...)`` works, and only the first access
pays for the import."""

from __future__ import annotations

import importlib


def submodule_attributes(package: str, names, namespace: dict):
    """The module-level ``__getattr__`` and ``__dir__`` of ``package`` that import its
    submodule ``NAME`` for ``NAME`` in ``names`` on first access.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : sequence of str
        Its submodules reachable as attributes.
    namespace : dict
        The package's ``globals()`` (listed by ``__dir__`` with ``names``).

    Returns
    -------
    (callable, callable)
        ``__getattr__(name)``, raising AttributeError for any other name, and ``__dir__()``.
    """
    names = tuple(names)

    def __getattr__(name: str):
        if name in names:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__
