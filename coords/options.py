"""Keyword options of schemes and p2p methods: :class:`Option` and the one resolver behind both.

A scheme (:class:`coords.Scheme`) and a p2p method (:class:`coords.p2p.Deformer`) each declare
their accepted options as a dict of :class:`Option`; :func:`resolve_options` checks the given
keywords against it and returns every option's validated value, defaults included (the
``params`` of the built object).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Option:
    """An option of a scheme or p2p method: its default, a validator ``(value, name) -> value``
    and a description."""

    default: Any
    validate: Callable[[Any, str], Any]
    doc: str


def resolve_options(declared: dict[str, Option], given: dict[str, Any], owner: str) -> dict[str, Any]:
    """Every declared option's value: the given one or the default, through its validator.

    Parameters
    ----------
    declared : dict[str, Option]
        The accepted options, in the order ``params`` lists them.
    given : dict[str, Any]
        The keywords passed by the caller.
    owner : str
        What takes the options, for the message (``"scheme 'mean_value'"``).

    Returns
    -------
    dict[str, Any]
        Name -> validated value, in the order of ``declared``.

    Raises
    ------
    ValueError
        For a keyword not in ``declared`` (the message lists the allowed ones with their
        defaults), or from a validator.
    TypeError
        From a validator.
    """
    unknown = sorted(set(given) - set(declared))
    if unknown:
        allowed = ", ".join(f"{k} (default {o.default!r})" for k, o in declared.items()) or "none"
        raise ValueError(f"unknown option(s) {', '.join(map(repr, unknown))} for {owner}; allowed: {allowed}")
    return {key: opt.validate(given.get(key, opt.default), key) for key, opt in declared.items()}


__all__ = ["Option", "resolve_options"]
