"""One policy for iterative solves that stop short of convergence.

Every scheme and p2p method with an iterative step (``bbw``'s active set, the lightning fits,
``arap``, ``thickness``, ``bbw_lbs``'s weights) takes the option ``not_converged``
(:data:`coords.options.NOT_CONVERGED`):

* ``"raise"`` (the default): :class:`NotConverged` is raised, carrying what was computed in
  ``.result`` (the built scheme, the p2p deformer, or the last iterate of a p2p solve), so a
  long computation is not lost;
* ``"warn"``: a :class:`ConvergenceWarning` is issued and the result returned as usual.

Raising is the default because a result that misses its own stopping test is not the method's
answer, and a warning is easily lost (it is shown once per call site, and scripts filter them);
whoever accepts the unconverged answer says so at the call site, and ``params`` records it.
"""

from __future__ import annotations

import warnings
from typing import Any


class NotConverged(RuntimeError):
    """An iterative solve stopped at its limit (iterations, basis size) short of convergence.

    Attributes
    ----------
    result : object
        What was computed, for inspection or use: the built scheme (a scheme's set-up), the
        deformer (a p2p method's set-up) or the :class:`~coords.p2p.P2PResult` of the last
        iterate (a p2p solve, ``converged`` False).
    """

    def __init__(self, message: str, result: Any):
        super().__init__(message)
        self.result = result


class ConvergenceWarning(UserWarning):
    """An iterative solve stopped short of convergence (issued with ``not_converged="warn"``)."""


def report(policy: str, message: str, result: Any, stacklevel: int = 3) -> None:
    """Apply the ``not_converged`` policy to a solve that did not converge.

    Parameters
    ----------
    policy : {"raise", "warn"}
    message : str
        Names the solver, its limit and what it achieved, and says how to get further.
    result : object
        Attached to :class:`NotConverged` as ``.result``.
    stacklevel : int
        Passed to :func:`warnings.warn`.

    Raises
    ------
    NotConverged
        If ``policy`` is ``"raise"``.
    """
    if policy == "warn":
        warnings.warn(message + " (not_converged='warn')", ConvergenceWarning, stacklevel=stacklevel)
        return
    raise NotConverged(message + "; pass not_converged='warn' to accept the result with a warning",
                       result)


__all__ = ["ConvergenceWarning", "NotConverged", "report"]
