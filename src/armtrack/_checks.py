"""Boundary validation shared by every layer (messages name the argument, index and value)."""

from __future__ import annotations

import numpy as np

from armtrack.errors import InputError, InputTypeError


def as_float_array(value, name: str, what: str = "numbers") -> np.ndarray:
    """``value`` as a new float64 array, or :class:`InputTypeError` naming ``name``."""
    if isinstance(value, (str, bytes)):
        raise InputTypeError(f"{name}: expected {what}, got {type(value).__name__} {value!r}")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name}: expected {what}, got {type(value).__name__} ({exc})") from None


def joint_vector(value, name: str, n: int) -> np.ndarray:
    """A finite float64 vector of one value per joint; a scalar is broadcast.

    Raises :class:`InputError` naming ``name``, the joint and the value.
    """
    v = np.array(value, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(f"{name}: expected shape ({n},) (one value per joint), got {v.shape}")
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] (joint {bad[0] + 1}): must be finite, got {v[bad[0]]}")
    return v
