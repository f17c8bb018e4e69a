"""One registry type for everything the project looks up by name.

Schemes (:func:`coords.make`), p2p methods (:func:`coords.p2p.make`), experiments
(:func:`coords.experiments.load`), built-in polygons (:func:`coords.shapes.builtin.vertices`) and
packaged shapes (:func:`coords.shapes.packaged.load`) are each a :class:`Registry`: the same registration
checks, the same error messages, and the same record of entries whose module failed to import.

An entry is either registered directly (:meth:`Registry.register`, usable as a class decorator)
or declared as provided by a module (:meth:`Registry.declare`), which is imported when the entry
is first needed (or all at once by :meth:`Registry.load_all`).  A declared module that raises
``ImportError`` (a missing backend: libigl, scikit-fem, numba, ...) does not propagate: its names
are recorded with the reason in :meth:`Registry.unavailable`, dropped from
:meth:`Registry.names`, and looking one up raises ``ImportError`` with that reason.  Any other
exception in a module is a bug and propagates.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable, Iterator


class Registry:
    """Names -> entries of one kind.

    Parameters
    ----------
    kind : str
        What an entry is, as the messages say it ("scheme", "p2p method", ...).
    accepts : callable
        ``accepts(obj) -> bool``: whether ``obj`` may be registered.
    expected : str
        What ``accepts`` requires, for the ``TypeError`` ("a subclass of coords.Scheme").
    name_of : callable, optional
        The name of an entry registered without an explicit name (default: its ``name``
        attribute).
    modules_are_entries : bool
        A declared module is itself the entry (experiments); otherwise importing it must
        register the declared names (schemes, p2p methods).
    """

    def __init__(self, kind: str, accepts: Callable[[Any], bool], expected: str, *,
                 name_of: Callable[[Any], Any] | None = None, modules_are_entries: bool = False):
        self.kind = kind
        self._accepts = accepts
        self._expected = expected
        self._name_of = name_of or (lambda obj: getattr(obj, "name", None))
        self._modules_are_entries = modules_are_entries
        self._entries: dict[str, Any] = {}
        self._declared: dict[str, str] = {}  # name -> module that provides it
        self._failed: dict[str, str] = {}  # name -> why its module did not import
        self._errors: dict[str, ImportError] = {}  # name -> that ImportError (its traceback)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self)})"

    # -------------------------------------------------------------- filling
    def register(self, obj, name: str | None = None):
        """Add ``obj`` under ``name`` (default: its name) and return it (a class decorator).

        Registering the same object twice under one name is a no-op.

        Raises
        ------
        TypeError
            If ``obj`` is not what this registry accepts.
        ValueError
            If the name is not a non-empty string or is taken by another entry.
        """
        if not self._accepts(obj):
            raise TypeError(f"register expects {self._expected}, got {obj!r}")
        if name is None:
            name = self._name_of(obj)
        if not isinstance(name, str) or not name:
            what = f"class {obj.__name__}" if isinstance(obj, type) else repr(obj)
            raise ValueError(f"{self.kind} {what} must define a non-empty string 'name'")
        if name in self._entries and self._entries[name] is not obj:
            taken = self._entries[name]
            raise ValueError(f"a {self.kind} named {name!r} is already registered "
                             f"({getattr(taken, '__name__', repr(taken))})")
        self._entries[name] = obj
        self._failed.pop(name, None)
        self._errors.pop(name, None)
        return obj

    def unregister(self, name: str) -> None:
        """Remove the entry ``name`` (for tests that register a temporary one)."""
        self.get(name)  # unknown names raise as in a lookup
        self._entries.pop(name)
        self._declared.pop(name, None)

    def declare(self, name: str, module: str) -> None:
        """Record that importing ``module`` provides the entry ``name`` (imported on first use)."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"declare expects a non-empty string name for a {self.kind}, got {name!r}")
        if name in self._declared and self._declared[name] != module:
            raise ValueError(f"a {self.kind} named {name!r} is already declared in "
                             f"{self._declared[name]}")
        self._declared[name] = module

    def load_all(self) -> None:
        """Import every declared module now (failures are recorded, not raised)."""
        for name in list(self._declared):
            if name not in self._entries and name not in self._failed:
                self._load(name)

    def _load(self, name: str) -> None:
        """Import the module declared for ``name``; record the failure for all its names."""
        module = self._declared[name]
        try:
            loaded = importlib.import_module(module)
        except ImportError as exc:  # a missing backend: the rest of the registry still works
            reason = f"importing {module} failed: {type(exc).__name__}: {exc}"
            for other, source in self._declared.items():
                if source == module and other not in self._entries:
                    self._failed[other], self._errors[other] = reason, exc
            return
        if self._modules_are_entries:
            self.register(loaded, name)
        elif name not in self._entries:
            self._failed[name] = f"{module} imported but registered no {self.kind} named {name!r}"

    # -------------------------------------------------------------- looking up
    def names(self) -> list[str]:
        """Names of the entries that work (registered, or declared and not failed), sorted."""
        return sorted((set(self._entries) | set(self._declared)) - set(self._failed))

    def unavailable(self) -> dict[str, str]:
        """Declared names whose module failed to import -> the reason, sorted by name."""
        return dict(sorted(self._failed.items()))

    def get(self, name: str):
        """The entry ``name``, importing its module first if it is only declared.

        Raises
        ------
        ValueError
            For an unknown name (the message lists the available ones).
        ImportError
            For a name whose module failed to import (the message gives the reason).
        """
        if isinstance(name, str) and name not in self._entries and name in self._declared \
                and name not in self._failed:
            self._load(name)
        if isinstance(name, str) and name in self._failed:
            raise ImportError(f"{self.kind} {name!r} is unavailable: {self._failed[name]}") \
                from self._errors.get(name)
        if not isinstance(name, str) or name not in self._entries:
            missing = f"; unavailable: {', '.join(sorted(self._failed))}" if self._failed else ""
            raise ValueError(f"unknown {self.kind} {name!r}; available: "
                             f"{', '.join(self.names())}{missing}")
        return self._entries[name]

    def __contains__(self, name) -> bool:
        """Whether ``name`` is available (see :meth:`names`)."""
        return isinstance(name, str) and name in self.names()

    def __iter__(self) -> Iterator[str]:
        """The available names in the order they were declared or registered."""
        order = dict.fromkeys([*self._declared, *self._entries])
        return iter([n for n in order if n not in self._failed])

    def __len__(self) -> int:
        return len(self.names())


def class_registry(kind: str, base: type, public_name: str, module: str, lookup: str):
    """A registry of subclasses of ``base`` and the functions a module exposes for it.

    Parameters
    ----------
    kind : str
        What an entry is ("scheme", "p2p method").
    base : type
        The class every entry must subclass.
    public_name : str
        Its public name, for the ``TypeError`` ("coords.Scheme").
    module : str
        The module the functions belong to (their ``__module__``).
    lookup : str
        Name of the lookup function ("scheme_class", "method_class").

    Returns
    -------
    registry : Registry
    register, available, unavailable, lookup : callable
        ``register(cls)`` adds a class (a class decorator), ``available()`` and
        ``unavailable()`` are :meth:`Registry.names` and :meth:`Registry.unavailable`,
        ``lookup(name)`` is :meth:`Registry.get`, each documented for ``kind``.
    """
    expected = f"a subclass of {public_name}"
    registry = Registry(kind, lambda obj: isinstance(obj, type) and issubclass(obj, base), expected)

    def register(cls):
        return registry.register(cls)

    def available() -> list[str]:
        return registry.names()

    def unavailable() -> dict[str, str]:
        return registry.unavailable()

    def get(name: str):
        return registry.get(name)

    register.__doc__ = f"""Add a {kind} class to the registry (usable as a class decorator).

    Raises
    ------
    TypeError
        If ``cls`` is not {expected}.
    ValueError
        If it has no name or the name is taken.
    """
    available.__doc__ = (f"Names of the registered {kind}s that work here, sorted (see "
                         f":func:`unavailable`).")
    unavailable.__doc__ = (f"Built-in {kind}s whose module failed to import (a missing backend) "
                           f"-> the reason.")
    get.__doc__ = f"""The class registered under ``name``.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the available ones).
    ImportError
        For a built-in {kind} whose module failed to import (the message gives the reason).
    """
    get.__name__ = get.__qualname__ = lookup
    functions = (register, available, unavailable, get)
    for function in functions:
        function.__module__ = module
    return (registry, *functions)


__all__ = ["Registry", "class_registry"]
