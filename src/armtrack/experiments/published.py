"""The paper's published numbers, read from ``published_values.toml`` (docs/method.md §8).

One data file in the package holds every number the paper publishes about its
evaluation, each table citing the paper's table or section in its ``source`` key. This
module reads it and hands out plain Python values shaped for the tables that put ours
beside the paper's. ``nan`` in the file (no number published) becomes ``None``.

Examples
--------
>>> from armtrack.experiments import published
>>> published.table3()["afnnc"]
(0.0002, 0.0006, 5e-05)
>>> published.source("load_change.table3")
'Table 3: [jump error at t = 5 s, jump error at t = 17 s, steady-state error]'
"""

from __future__ import annotations

import copy
import functools
import tomllib
from importlib import resources

from armtrack._json import json_ready

__all__ = [
    "DATA_FILE",
    "CONTROLLERS",
    "PAPER_CONTROLLERS",
    "PLANNERS",
    "REFERENCE_CONTROLLERS",
    "load",
    "get",
    "source",
    "paper_name",
    "rectangle",
    "table1",
    "table2",
    "sensitivity",
    "friction_bands",
    "table3",
    "fnn_response",
]

#: Name of the data file inside ``armtrack.experiments``.
DATA_FILE = "published_values.toml"
#: The paper's four controllers (armtrack names), its own (AFNNC) first: the one list that
#: ``compare``, ``reproduce`` and the claims use.
PAPER_CONTROLLERS = ("afnnc", "rbf", "ntsm", "smc")
#: Our reference controllers, run beside the paper's four (not in the paper).
REFERENCE_CONTROLLERS = ("ctc", "pd")
#: The paper's four in Table 3's order of rows.
CONTROLLERS = ("rbf", "afnnc", "ntsm", "smc")
#: The paper's three planners (armtrack names).
PLANNERS = ("cubic", "quintic", "bspline5")


@functools.cache
def _parsed() -> dict:
    text = resources.files("armtrack.experiments").joinpath(DATA_FILE).read_text(encoding="utf-8")
    return tomllib.loads(text)


_clean = json_ready  # nan (no published number) -> None, recursively (the one rule, armtrack._json)


def load() -> dict:
    """The whole data file as a fresh nested dict (``nan`` -> ``None``)."""
    return _clean(copy.deepcopy(_parsed()))


def get(path: str):
    """One entry by dotted key path, e.g. ``get("rectangle.max_cartesian_error_cm")``.

    Raises
    ------
    KeyError
        naming the first missing part of ``path``.
    """
    node = load()
    for i, part in enumerate(path.split(".")):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(f"published values: no entry {'.'.join(path.split('.')[: i + 1])!r}")
        node = node[part]
    return node


def source(path: str) -> str:
    """The paper's table/section that an entry cites (its ``source`` key)."""
    entry = get(path)
    if not isinstance(entry, dict) or "source" not in entry:
        raise KeyError(f"published values: entry {path!r} has no source")
    return entry["source"]


def paper_name(name: str) -> str:
    """The paper's name for an armtrack planner or controller (``smc`` -> ``MAC``)."""
    return _parsed()["names"].get(name, name)  # a string from the cached file: no copy of the whole file


def _methods(entry: dict, keys) -> dict:
    return {k: entry[k] for k in keys if k in entry}


def rectangle() -> dict:
    """Sec. 3.1 and Table 1, keyed like :data:`armtrack.experiments.rectangle.PAPER`.

    Keys: ``max_cartesian_error_cm``, ``joint1_displacement_change_rad``,
    ``joint1_velocity_band_rad_s`` ({planner: value}, quintic's band is not published),
    ``mean_position_error_rad``, ``mean_velocity_error_rad_s`` ({planner: [6 joints]}).
    """
    d = load()
    r, t1 = d["rectangle"], d["table1"]
    out = {
        "max_cartesian_error_cm": _methods(r["max_cartesian_error_cm"], PLANNERS),
        "joint1_displacement_change_rad": _methods(r["joint1_displacement_change_rad"], PLANNERS),
        "joint1_velocity_band_rad_s": {
            k: v for k, v in _methods(r["joint1_velocity_band_rad_s"], PLANNERS).items() if v is not None
        },
        "mean_position_error_rad": _methods(t1["mean_position_error_rad"], PLANNERS),
        "mean_velocity_error_rad_s": _methods(t1["mean_velocity_error_rad_s"], PLANNERS),
    }
    return out


def table1() -> dict:
    """Table 1 and its summary sentences: ``{"mean_position_error_rad": {planner: [6]}, ...}``."""
    t1 = load()["table1"]
    return {
        "mean_position_error_rad": _methods(t1["mean_position_error_rad"], PLANNERS),
        "mean_velocity_error_rad_s": _methods(t1["mean_velocity_error_rad_s"], PLANNERS),
        "summary": {k: v for k, v in t1["summary"].items() if k != "source"},
    }


def table2() -> dict:
    """Table 2's three settings per row: ``w_init``, ``gamma_w``, ``gamma_c`` (= Γ_κ), ``c_init``, ``kappa_init``."""
    return {k: v for k, v in load()["table2"].items() if k != "source"}


def sensitivity() -> dict:
    """Sec. 3.2's figures (Fig. 6-8), each entry with its ``source``."""
    return load()["sensitivity"]


def friction_bands() -> dict[str, tuple]:
    """Sec. 3.3 friction-step bands ±x [rad]: ``{controller: (joint 1, joint 2)}``, None = not given."""
    b = load()["friction_step"]["band_rad"]
    return {c: tuple(b[c]) for c in CONTROLLERS if c in b}


def table3() -> dict[str, tuple[float, float, float]]:
    """Table 3 [rad]: ``{controller: (jump at 5 s, jump at 17 s, steady state)}``, rows in the paper's order."""
    t = load()["load_change"]["table3"]
    return {c: tuple(t[c]) for c in CONTROLLERS}


def fnn_response() -> dict:
    """Sec. 3.3 FNN approximation: ``{"response_time_s": 0.03, "error_band_nm": 2.0}``."""
    r = load()["load_change"]["fnn_response"]
    return {"response_time_s": r["response_time_s"], "error_band_nm": r["error_band_nm"]}
