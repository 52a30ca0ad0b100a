"""Numbers in JSON, one rule (private).

JSON has no NaN or infinity. Every JSON file armtrack writes (``results.json``,
``metrics.json``, ``comparison.json``, a study's store rows, ``tune_summary.json``) writes a
number that is not finite — no value, NaN, ±inf — as ``null``, and is dumped with
``allow_nan=False`` so nothing else slips through. :func:`json_ready` applies the rule.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["json_ready", "finite_or_none"]


def finite_or_none(x) -> float | None:
    """``float(x)``, or ``None`` where it is not finite (NaN, ±inf)."""
    x = float(x)
    return x if math.isfinite(x) else None


def json_ready(v):
    """``v`` with every non-finite float as ``None``, recursively: numpy scalars and arrays
    become Python numbers and lists, tuples become lists, dict keys strings."""
    if isinstance(v, dict):
        return {k if isinstance(k, str) else str(k): json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_ready(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_ready(v.tolist())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (float, np.floating)):
        return finite_or_none(v)
    if isinstance(v, np.integer):
        return int(v)
    return v
