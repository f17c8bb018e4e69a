"""Input validation shared by every public entry point.

Every check raises ``TypeError`` (wrong kind of object) or ``ValueError`` (right kind, wrong
content) with a message that names the argument and says what was expected.  Nothing here
uses ``assert``.
"""

from __future__ import annotations

import numbers

import numpy as np


def as_real_array(value, name: str) -> np.ndarray:
    """Convert ``value`` to a float64 ndarray, rejecting complex, boolean and object input."""
    try:
        array = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(f"{name} must be an array of real numbers; could not convert it: {exc}") from exc
    if array.dtype == object or array.dtype.kind not in "iuf":
        raise TypeError(
            f"{name} must be an array of real numbers, got dtype {array.dtype}"
        )
    return np.ascontiguousarray(array, dtype=np.float64)


def points_array(value, name: str = "points") -> np.ndarray:
    """Validate an (N, 2) array of finite points; a single point of shape (2,) is not accepted."""
    array = as_real_array(value, name)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got shape {array.shape}")
    bad = ~np.isfinite(array).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name} must be finite: {int(bad.sum())} row(s) contain NaN or inf (first at row {first})"
        )
    return array


def integer(value, name: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """Validate an integer option (bools are rejected: ``True`` is not a count)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {value}")
    return value


def positive_real(value, name: str) -> float:
    """Validate a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def choice(value, name: str, allowed) -> str:
    """Validate a string option against a fixed set of allowed values."""
    if not isinstance(value, str) or value not in allowed:
        listed = ", ".join(repr(a) for a in sorted(allowed))
        raise ValueError(f"{name} must be one of {listed}; got {value!r}")
    return value


def data_array(value, name: str, m: int) -> tuple[np.ndarray, bool]:
    """Validate per-vertex or per-edge data of shape (m,) or (m, k).

    Returns the data as a float64 array of shape (m, k) and whether the input was 1-D.
    """
    array = as_real_array(value, name)
    if array.ndim not in (1, 2):
        raise ValueError(f"{name} must have shape ({m},) or ({m}, k), got shape {array.shape}")
    if array.shape[0] != m:
        # the shape as given, not as reshaped to (m, k) below
        raise ValueError(
            f"{name} must have one row per cage vertex/edge: expected shape ({m},) or ({m}, k), "
            f"got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite")
    squeeze = array.ndim == 1
    return (array[:, None] if squeeze else array), squeeze
