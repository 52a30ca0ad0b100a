"""Boundary validation shared by every layer (private).

One module, one message grammar. Every message reads::

    <arg>[<index>] (joint <j>): must be <rule>, got <value>

with the index and the 1-based joint only where they apply, for example
``dq0[1] (joint 2): must be finite, got nan``, ``lam: must be > 0, got -1.0``,
``q: must have shape (6,), got shape (5,)``, ``v0: must be numbers, got str 'fast'``.
Wrong types raise :class:`~armtrack.errors.InputTypeError`, everything else
:class:`~armtrack.errors.InputError` (both caught by the CLI as one line, exit 2).

One calling convention: the value first, then its name, then the rule as keywords
(``check_scalar(gamma_w, "gamma_w", gt=0.0)``, ``joint_vector(q0, "q0", n)``). ``as_*``
convert array-likes, ``check_*`` check parameters of frozen dataclasses. File schemas
(scenario, sweep and tune files) are pydantic models on one strict base,
:class:`armtrack._schema.StrictModel`: extra keys forbidden, no type coercion, frozen.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from armtrack.errors import InputError, InputTypeError

__all__ = [
    "as_array", "as_float_array", "as_limit_array", "as_scalar", "check_choice", "check_count", "check_int",
    "check_limit", "check_scalar", "check_vector", "check_workers", "renamed_keywords", "did_you_mean", "fmt_value", "increasing_times",
    "joint_vector", "readonly", "unknown_name", "where", "waypoint_array",
]


# ------------------------------------------------------------------------------ grammar
def fmt_value(v: Any) -> str:
    """A value as it appears after ``got``: plain Python reprs (``-1.0``, ``nan``, ``'x'``)."""
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        v = v.item()
    if isinstance(v, np.ndarray):
        return repr(v.tolist())
    return repr(v)


def where(name: str, index: tuple[int, ...] | int | None = None, joint_axis: int | None = None) -> str:
    """``name``, ``name[i]`` or ``name[i, j] (joint j+1)`` (``joint_axis``: which index is the joint)."""
    if index is None:
        return name
    idx = (index,) if isinstance(index, (int, np.integer)) else tuple(index)
    out = name + "[" + ", ".join(str(int(i)) for i in idx) + "]"
    if joint_axis is not None and len(idx) > joint_axis:
        out += f" (joint {int(idx[joint_axis]) + 1})"
    return out


def _fail(name: str, rule: str, value: Any, index=None, joint_axis: int | None = None, *, got: str | None = None):
    raise InputError(f"{where(name, index, joint_axis)}: must be {rule}, got {got if got is not None else fmt_value(value)}")


def _shape_text(shape) -> str:
    return "(" + ", ".join("n" if s == -1 else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _first(mask: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def _check_finite(a: np.ndarray, name: str, joint_axis: int | None) -> None:
    bad = ~np.isfinite(a)
    if bad.any():
        if a.ndim == 0:
            _fail(name, "finite", a.item())
        i = _first(bad)
        _fail(name, "finite", a[i], i, joint_axis)


def did_you_mean(name: Any, valid) -> str:
    """``" (did you mean 'x'?)"`` when one of ``valid`` is close to ``name``, else ``""``.

    The one suggestion rule of every enumerated name (controllers, planners, robots, event
    and metric kinds, file keys, grid keys, command-line choices): difflib's closest match
    (ratio >= 0.6), compared without case; the suggestion is spelled as in ``valid``.
    """
    import difflib

    valid = [str(v) for v in valid]
    lower = {v.lower(): v for v in valid}
    hint = difflib.get_close_matches(str(name).lower(), list(lower), n=1)
    return f" (did you mean {lower[hint[0]]!r}?)" if hint else ""


def unknown_name(where: str, what: str, name: Any, valid) -> str:
    """``"<where>: unknown <what> 'x' (did you mean 'y'?); valid: a, b"``: the message of
    an unknown enumerated name."""
    valid = [str(v) for v in valid]
    return f"{where}: unknown {what} {name!r}{did_you_mean(name, valid)}; valid: {', '.join(valid)}"


# --------------------------------------------------------------------------- conversions
def as_float_array(value, name: str, what: str = "numbers") -> np.ndarray:
    """``value`` as a new float64 array (any shape, non-finite allowed), or :class:`InputTypeError`."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InputTypeError(f"{name}: must be {what}, got {type(value).__name__} {value!r}")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name}: must be {what}, got {type(value).__name__} ({exc})") from None


def as_array(x, name: str, shape: tuple[int, ...] | None = None, *, ndim: int | None = None,
             joint_axis: int | None = None) -> np.ndarray:
    """Convert ``x`` to a finite, contiguous float64 array, checking its shape.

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
    joint_axis : int, optional
        Which index is the joint, so that messages say ``(joint j)``.
    """
    a = as_float_array(x, name, "an array of numbers")
    if shape is not None:
        ok = a.ndim == len(shape) and all(s == -1 or s == t for s, t in zip(shape, a.shape))
        if not ok:
            raise InputError(f"{name}: must have shape {_shape_text(shape)}, got shape {a.shape}")
    elif ndim is not None and a.ndim != ndim:
        raise InputError(f"{name}: must be a {ndim}-D array, got shape {a.shape}")
    _check_finite(a, name, joint_axis)
    return np.ascontiguousarray(a)


def as_limit_array(x, name: str, n: int) -> np.ndarray:
    """One limit per joint, shape ``(n,)``: ±inf allowed (no limit), NaN is not."""
    a = as_float_array(x, name)
    if a.shape != (n,):
        raise InputError(f"{name}: must have shape ({n},), got shape {a.shape}")
    bad = np.isnan(a)
    if bad.any():
        j = _first(bad)
        _fail(name, "a number (inf for none)", a[j], j, 0)
    return a


def joint_vector(value, name: str, n: int) -> np.ndarray:
    """A finite float64 vector of one value per joint, shape ``(n,)``; a scalar is broadcast."""
    v = as_float_array(value, name)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(f"{name}: must have shape ({n},) (one value per joint), got shape {v.shape}")
    _check_finite(v, name, 0)
    return v


def waypoint_array(value, name: str = "waypoints") -> np.ndarray:
    """Waypoints as a finite float64 ``(m+1, n)`` array (a 1-D array is one joint), m ≥ 1."""
    Q = as_float_array(value, name, "a numeric array")
    if Q.ndim == 1:
        Q = Q[:, None]
    if Q.ndim != 2:
        raise InputError(f"{name}: must have shape (m+1, n_joints), got shape {Q.shape}")
    if Q.shape[0] < 2:
        raise InputError(f"{name}: must hold at least two waypoints, got {Q.shape[0]}")
    if Q.shape[1] < 1:
        raise InputError(f"{name}: must hold at least one joint, got shape {Q.shape}")
    _check_finite(Q, name, 1)
    return Q


def increasing_times(value, name: str, m1: int) -> np.ndarray:
    """Strictly increasing finite times [s], shape ``(m1,)``."""
    t = as_float_array(value, name, "a numeric array")
    if t.shape != (m1,):
        raise InputError(f"{name}: must have shape ({m1},) to match the waypoints, got shape {t.shape}")
    _check_finite(t, name, None)
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        _fail(name, "strictly increasing", None, i,
              got=f"{float(t[i])!r} after {name}[{i - 1}] = {float(t[i - 1])!r}")
    return t


def as_scalar(x, name: str, *, minimum: float | None = None) -> float:
    """Convert ``x`` to a finite float, optionally checking ``x >= minimum``."""
    if isinstance(x, (str, bytes, bool, np.bool_)) or x is None:
        raise InputTypeError(f"{name}: must be a number, got {type(x).__name__} {x!r}")
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name}: must be a number, got {type(x).__name__} {x!r}") from None
    if not np.isfinite(v):
        _fail(name, "finite", v)
    if minimum is not None and v < minimum:
        _fail(name, f">= {minimum:g}", v)
    return v


def readonly(a) -> np.ndarray:
    """Return a read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


# ------------------------------------------------------------------- parameter checks
def _is_real(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def check_scalar(value: Any, name: str, *, gt: float | None = None, ge: float | None = None,
                 lt: float | None = None, le: float | None = None, what: str = "a real number",
                 type_error: type[Exception] = InputTypeError) -> float:
    """Validate a finite real scalar (not bool) and return it as float. ``what`` names the
    type in the message of a wrong one, raised as ``type_error``; ``ge`` with ``le`` reads
    ``in [ge, le]``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if not _is_real(value):
        raise type_error(f"{name}: must be {what}, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        _fail(name, "finite", value)
    if ge is not None and le is not None and not ge <= v <= le:
        _fail(name, f"in [{ge:g}, {le:g}]", value)
    if gt is not None and not v > gt:
        _fail(name, f"> {gt:g}", value)
    if ge is not None and not v >= ge:
        _fail(name, f">= {ge:g}", value)
    if lt is not None and not v < lt:
        _fail(name, f"< {lt:g}", value)
    if le is not None and not v <= le:
        _fail(name, f"<= {le:g}", value)
    return v


def check_int(value: Any, name: str, *, ge: int | None = None) -> int:
    """Validate an integer (not bool)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputTypeError(f"{name}: must be an integer, got {value!r}")
    v = int(value)
    if ge is not None and v < ge:
        _fail(name, f">= {ge}", value)
    return v


def check_count(value: Any, name: str, *, ge: int = 1) -> int:
    """Validate a count: an integer (not bool) ``>= ge``, one message for a wrong type and a
    wrong value (``workers: must be an integer >= 1, got True``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) or value < ge:
        _fail(name, f"an integer >= {ge}", value)
    return int(value)


def check_workers(value: Any, name: str = "workers") -> int | None:
    """``None`` (the default: the caller picks) or a number of worker processes, an
    integer >= 1 (``True`` is refused): the one check of ``workers`` and ``--workers``."""
    return None if value is None else check_count(value, name)


def check_vector(value: Any, name: str, n: int, *, gt: float | None = None,
                 ge: float | None = None, per_joint: bool = True) -> np.ndarray:
    """Validate a scalar or length-``n`` vector; return a read-only float64 ``(n,)`` array.

    ``per_joint=False`` for vectors that are not indexed by joint (messages then omit
    ``(joint j)``).
    """
    jax = 0 if per_joint else None
    if isinstance(value, (bool, np.bool_)) or (
            isinstance(value, (list, tuple, np.ndarray)) and np.asarray(value).dtype == bool):
        raise InputTypeError(f"{name}: must be a number or a sequence of {n} numbers, got {value!r}")
    if _is_real(value) or (isinstance(value, np.ndarray) and value.ndim == 0):
        arr = np.full(n, check_scalar(value, name, gt=gt, ge=ge))  # a scalar is named without index
    else:
        try:
            arr = np.array(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputTypeError(f"{name}: must be a number or a sequence of {n} numbers, "
                                 f"got {value!r}") from None
        if arr.ndim != 1 or arr.shape[0] != n:
            raise InputError(f"{name}: must be a scalar or have shape ({n},), got shape {arr.shape}")
    _check_finite(arr, name, jax)
    for op, bound, ok in ((">", gt, lambda a, b: a > b), (">=", ge, lambda a, b: a >= b)):
        if bound is not None and not np.all(ok(arr, bound)):
            i = int(np.argmin(ok(arr, bound)))
            _fail(name, f"{op} {bound:g}", arr[i], i, jax)
    arr.setflags(write=False)
    return arr


def check_limit(value: Any, name: str, n: int) -> np.ndarray:
    """Validate an optional per-joint limit: None → inf; else > 0 (inf allowed), not NaN."""
    if value is None:
        arr = np.full(n, np.inf)
    else:
        try:
            arr = np.array(np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)))
        except (TypeError, ValueError):
            raise InputError(f"{name}: must be a number or a sequence of {n} numbers, got {value!r}") from None
        bad = np.isnan(arr) | (arr <= 0)
        if bad.any():
            if np.ndim(value) == 0:
                _fail(name, "> 0", arr[0])
            j = _first(bad)
            _fail(name, "> 0", arr[j], j, 0)
    arr.flags.writeable = False
    return arr


def renamed_keywords(**renames: str):
    """Decorate a function whose keywords were renamed (``old="new"``): calling it with an
    old name raises one line naming the new one (a :class:`TypeError`, as any unknown
    keyword does), instead of Python's bare "unexpected keyword argument"."""
    import functools

    def decorate(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    raise InputTypeError(f"{fn.__qualname__}(): the keyword {old!r} is now {new!r}")
            return fn(*args, **kwargs)

        return wrapper

    return decorate


def check_choice(value: Any, name: str, choices: tuple[str, ...]) -> str:
    """Validate a string option."""
    if not isinstance(value, str):
        raise InputTypeError(f"{name}: must be one of {list(choices)}, got {value!r}")
    if value not in choices:
        _fail(name, f"one of {list(choices)}", value)
    return value
