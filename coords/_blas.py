"""BLAS threads of the dense set-ups (the BEM's least squares).

A set-up runs its dense algebra on one BLAS thread (:func:`serial_setup`), and only its one large
factorisation on more (:func:`large_factorisation`).  More OpenBLAS threads do not pay on the
small and mid-sized matrices of a set-up (their start-up and synchronisation outweigh the work
on a 2-core machine), and where other processes keep the cores busy the waiting threads make
every call several times slower; a QR with thousands of columns is where a second thread
gains.  The measurements are in docs/schemes.md ("Set-up cost").  :data:`CONTROLLER` is the
package's one ThreadpoolController (the thickness deformer's solve limits BLAS through it too).
"""

from __future__ import annotations

import contextlib
import contextvars

from threadpoolctl import ThreadpoolController

from . import evaluation

#: numpy's and scipy's BLAS, found once (finding the libraries costs milliseconds per call).
CONTROLLER = ThreadpoolController()
#: A factorisation with at least this many columns runs on :func:`setup_threads` threads (below
#: it, two threads were measured no faster than one; docs/schemes.md).
PARALLEL_COLUMNS = 2000

# the threads a large factorisation may use inside serial_setup (None outside one)
_ALLOWED = contextvars.ContextVar("coords_setup_threads", default=None)


def setup_threads() -> int:
    """BLAS threads a set-up may use: coords.evaluation.NUM_THREADS (the COORDS_NUM_THREADS
    environment variable, default all cores), but never more than BLAS has now, so that a
    set-up inside the evaluation pool (BLAS on one thread) or under a user's threadpoolctl limit
    does not oversubscribe the cores."""
    current = [lib["num_threads"] for lib in CONTROLLER.select(user_api="blas").info()]
    return max(1, min([evaluation.NUM_THREADS] + current))


@contextlib.contextmanager
def serial_setup():
    """BLAS on one thread while the block runs; :func:`large_factorisation` inside it may use
    the :func:`setup_threads` found on entry.

    Yields
    ------
    int
        Those threads.
    """
    allowed = setup_threads()
    token = _ALLOWED.set(allowed)
    try:
        with CONTROLLER.limit(limits=1, user_api="blas"):
            yield allowed
    finally:
        _ALLOWED.reset(token)


@contextlib.contextmanager
def large_factorisation(columns: int):
    """Inside :func:`serial_setup`, BLAS on its allowed threads while the block runs if the
    matrix factorised has at least :data:`PARALLEL_COLUMNS` columns; otherwise (or outside a
    serial set-up) BLAS is left as it is."""
    allowed = _ALLOWED.get()
    if allowed is None or allowed == 1 or columns < PARALLEL_COLUMNS:
        yield
        return
    with CONTROLLER.limit(limits=allowed, user_api="blas"):
        yield
