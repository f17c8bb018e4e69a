"""Keyword options of schemes and p2p methods: :class:`Option` and the one resolver behind both.

A scheme (:class:`coords.Scheme`) and a p2p method (:class:`coords.p2p.Deformer`) each declare
their accepted options as a dict of :class:`Option`; :func:`resolve_options` checks the given
keywords against it and returns every option's validated value, defaults included (the
``params`` of the built object, which its ``repr`` shows).  ``params`` never holds a
placeholder: a default that depends on the cage (:class:`Derived`) is resolved to its number.

Conventions shared by every declaration (docs/conventions.md, "Options"):

* **Lengths** that set a resolution are relative to the cage's diameter D (``cage.diameter``,
  the bounding-box diagonal), **areas** relative to D²: ``max_subedge_length=0.03`` means
  sub-edges of at most 0.03 D, ``max_triangle_area=1e-3`` triangles of at most 1e-3 D².
  Counts (mesh vertices, samples, sub-edges per edge) are plain counts.
* **Iteration limits** are called ``max_iterations``.
* **Non-convergence** is governed by ``not_converged`` (:data:`NOT_CONVERGED`, default
  ``"raise"``; :mod:`coords.convergence`).
* A **renamed** option raises ``ValueError`` naming its replacement (:func:`resolve_options`,
  ``renamed``); nothing is aliased silently.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ._validate import choice
from .convergence import report


@dataclass(frozen=True)
class Derived:
    """A default computed for the object being built (its cage, its control points).

    ``compute(owner, params) -> value`` gets the scheme or deformer (``cage`` and, for a
    deformer, ``control_points`` set) and the options resolved before this one; the value
    then goes through the option's validator like a given one.  ``doc`` says the rule
    (shown where the allowed options are listed).
    """

    compute: Callable[[Any, dict], Any]
    doc: str

    def __repr__(self) -> str:
        return f"<{self.doc}>"


@dataclass(frozen=True)
class Option:
    """An option of a scheme or p2p method.

    Attributes
    ----------
    default : value or Derived
        The value used when the option is not given.
    validate : callable
        ``(value, name) -> value``; raises ``TypeError``/``ValueError`` naming the option.
    doc : str
        One line: what it sets, in which unit.
    applies : (str, tuple or callable) or None
        ``(other, values)``: the option exists only when the earlier-declared option ``other``
        has one of ``values``, or makes ``values(value)`` true (otherwise it is absent from
        ``params``, and giving it is an error).
    applies_doc : str
        Says when it applies, for the error message (default: ``other='value'``).
    """

    default: Any
    validate: Callable[[Any, str], Any]
    doc: str
    applies: tuple[str, Any] | None = None
    applies_doc: str = ""

    def applies_to(self, params: dict) -> bool:
        """Whether the option applies, given the options resolved before it."""
        if self.applies is None:
            return True
        other, values = self.applies
        if other not in params:  # the option it depends on does not apply either
            return False
        value = params[other]
        return bool(values(value)) if callable(values) else value in values


#: Values of the ``not_converged`` option: raise :class:`coords.convergence.NotConverged`
#: (default) or warn with :class:`coords.convergence.ConvergenceWarning` and return the result.
NOT_CONVERGED_CHOICES = ("raise", "warn")

NOT_CONVERGED = Option(
    "raise", lambda value, name: choice(value, name, NOT_CONVERGED_CHOICES),
    "'raise': NotConverged (carrying the result) when an iterative solve stops short of "
    "convergence; 'warn': a ConvergenceWarning and the result")


def resolve_options(declared: dict[str, Option], given: dict[str, Any], owner: str,
                    subject: Any = None, renamed: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every declared option's value: the given one or the default, through its validator.

    Parameters
    ----------
    declared : dict[str, Option]
        The accepted options, in the order ``params`` lists them.
    given : dict[str, Any]
        The keywords passed by the caller.
    owner : str
        What takes the options, for the message (``"scheme 'mean_value'"``).
    subject : object, optional
        The object being built, passed to :class:`Derived` defaults.
    renamed : dict[str, str or callable], optional
        Former option name -> what replaces it: a sentence naming the new option and its unit,
        or ``subject -> sentence`` (to give the conversion for this cage).

    Returns
    -------
    dict[str, Any]
        Name -> validated value, in the order of ``declared``, for the options that apply.

    Raises
    ------
    ValueError
        For a renamed keyword (naming the replacement), a keyword not in ``declared`` (the
        message lists the allowed ones with their defaults), a keyword given where it does
        not apply (``Option.applies``), or from a validator.
    TypeError
        From a validator.
    """
    for key in given:
        if renamed and key in renamed and key not in declared:
            hint = renamed[key]
            hint = hint(subject) if callable(hint) else hint
            raise ValueError(f"option {key!r} of {owner} was renamed: {hint}")
    unknown = sorted(set(given) - set(declared))
    if unknown:
        allowed = ", ".join(f"{k} (default {o.default!r})" for k, o in declared.items()) or "none"
        raise ValueError(f"unknown option(s) {', '.join(map(repr, unknown))} for {owner}; allowed: {allowed}")
    params: dict[str, Any] = {}
    for key, opt in declared.items():
        if not opt.applies_to(params):
            if key in given:
                other, values = opt.applies
                when = opt.applies_doc or " or ".join(f"{other}={v!r}" for v in values)
                here = [k for k, o in declared.items() if k in params or o.applies_to(params)]
                raise ValueError(f"{key} applies only to {when}; {owner} has {other}="
                                 f"{params.get(other)!r}, which takes {', '.join(here)}")
            continue
        if key in given:
            value = given[key]
        elif isinstance(opt.default, Derived):
            value = opt.default.compute(subject, dict(params))
        else:
            value = opt.default
        params[key] = opt.validate(value, key)
    return params


def set_up(subject: Any, given: dict[str, Any], owner: str) -> None:
    """The construction shared by schemes and p2p methods, on ``subject`` (the object being built).

    Resolves ``given`` against ``subject.options`` (:func:`resolve_options`, with
    ``subject.renamed_options``) into ``subject.params``, runs ``subject._precompute(**params)``,
    and applies the ``not_converged`` policy (:func:`coords.convergence.report`) when the set-up
    left a message in ``subject.convergence_failure``.

    Parameters
    ----------
    subject : Scheme or Deformer
    given : dict[str, Any]
        The keywords passed to the constructor.
    owner : str
        What takes the options, for the messages (``"scheme 'mean_value'"``).

    Raises
    ------
    ValueError, TypeError
        From :func:`resolve_options`.
    NotConverged
        If the set-up stopped short of convergence and ``not_converged`` is ``"raise"``.
    """
    subject.params = resolve_options(subject.options, given, owner, subject, subject.renamed_options)
    subject._precompute(**subject.params)
    if subject.convergence_failure is not None:
        # stacklevel 4: the warning names the constructor's caller, past this function
        report(subject.params["not_converged"], subject.convergence_failure, subject, stacklevel=4)


__all__ = ["Derived", "NOT_CONVERGED", "NOT_CONVERGED_CHOICES", "Option", "resolve_options", "set_up"]
