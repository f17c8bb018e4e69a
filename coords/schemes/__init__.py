"""Coordinate schemes, one per module; importing this package registers them all.

Every module in this package is imported, so a new scheme only needs its own file with a
``@register``-decorated :class:`coords.Scheme` subclass.
"""

import importlib
import pkgutil

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
