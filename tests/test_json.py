"""One rule for numbers in JSON: not finite -> null (armtrack._json)."""

import json
import math

import numpy as np

from armtrack._json import finite_or_none, json_ready


def test_non_finite_numbers_become_none_and_numpy_becomes_python():
    v = {"a": [1.0, math.inf, -math.inf, math.nan], "b": np.array([np.nan, 2.0]), 3: (np.int64(4), np.float32(0.5)),
         "c": np.bool_(True), "d": "inf", "e": None}
    out = json_ready(v)
    assert out == {"a": [1.0, None, None, None], "b": [None, 2.0], "3": [4, 0.5], "c": True, "d": "inf", "e": None}
    json.dumps(out, allow_nan=False)
    assert type(out["3"][0]) is int and type(out["c"]) is bool


def test_finite_or_none():
    assert finite_or_none(np.float64(1.5)) == 1.5 and finite_or_none(math.inf) is None and finite_or_none("nan") is None
