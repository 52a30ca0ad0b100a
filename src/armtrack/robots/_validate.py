"""Input validation shared by the robots layer (private).

Every helper returns a fresh, contiguous float64 array and raises
:class:`armtrack.errors.InputTypeError` for things that are not numbers and
:class:`armtrack.errors.InputError` for wrong shapes or non-finite values. The
messages name the argument, the offending index and the value.
"""

from __future__ import annotations

import numpy as np

from armtrack.errors import InputError, InputTypeError


def _fmt_index(idx: tuple[int, ...]) -> str:
    return "[" + ", ".join(str(int(i)) for i in idx) + "]"


def as_array(x, name: str, shape: tuple[int, ...] | None = None, *, ndim: int | None = None) -> np.ndarray:
    """Convert ``x`` to a finite float64 array, checking its shape.

    Parameters
    ----------
    x : array_like
        The value given by the caller.
    name : str
        Argument name used in error messages.
    shape : tuple of int, optional
        Required exact shape; ``-1`` entries match any length.
    ndim : int, optional
        Required number of dimensions (used when ``shape`` is not given).

    Returns
    -------
    numpy.ndarray
        A new float64 array.
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise InputTypeError(f"{name}: expected an array of numbers, got {type(x).__name__} {x!r}")
    try:
        a = np.array(x, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(
            f"{name}: expected an array of numbers, got {type(x).__name__} ({exc})"
        ) from None
    if shape is not None:
        ok = a.ndim == len(shape) and all(s == -1 or s == t for s, t in zip(shape, a.shape))
        if not ok:
            want = "(" + ", ".join("n" if s == -1 else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
            raise InputError(f"{name}: expected shape {want}, got {a.shape}")
    elif ndim is not None and a.ndim != ndim:
        raise InputError(f"{name}: expected a {ndim}-D array, got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(np.argwhere(bad)[0])
        where = _fmt_index(idx) if a.ndim else ""
        raise InputError(f"{name}{where}: expected a finite number, got {a[idx] if a.ndim else a.item()}")
    return np.ascontiguousarray(a)


def as_scalar(x, name: str, *, minimum: float | None = None) -> float:
    """Convert ``x`` to a finite float, optionally checking ``x >= minimum``."""
    if isinstance(x, (str, bytes, bool)) or x is None:
        raise InputTypeError(f"{name}: expected a number, got {type(x).__name__} {x!r}")
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name}: expected a number, got {type(x).__name__} {x!r}") from None
    if not np.isfinite(v):
        raise InputError(f"{name}: expected a finite number, got {v}")
    if minimum is not None and v < minimum:
        raise InputError(f"{name}: expected a value >= {minimum}, got {v}")
    return v


def readonly(a) -> np.ndarray:
    """Return a read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out
