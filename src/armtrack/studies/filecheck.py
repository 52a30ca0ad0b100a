"""The first check of a sweep or tune file, before numba, scipy or Pinocchio is imported:
the file reads as TOML, its top level is a table of known keys, its name is a string and
its counts are integers, and the files it names exist. The full parse
(:meth:`armtrack.studies.Sweep.from_toml`, :meth:`armtrack.studies.TuneSpec.from_toml`)
checks the rest; both raise the errors defined here, with the same messages, so a mistake
reads the same whichever check finds it."""

from __future__ import annotations

import difflib
from pathlib import Path

from armtrack._files import missing_file, read_toml
from armtrack._validate import did_you_mean
from armtrack.errors import InputError

__all__ = ["SweepError", "TuneError", "SWEEP_KEYS", "TUNE_KEYS", "check_sweep_top", "check_tune_top",
           "check_sweep_file", "check_tune_file"]

#: A sweep file's top-level keys.
SWEEP_KEYS = ("name", "base", "controllers", "overrides", "grid", "monte_carlo", "metrics", "series")
#: A tune file's top-level keys.
TUNE_KEYS = ("name", "base", "sweep", "controllers", "overrides", "monte_carlo", "metrics", "objective",
             "constraints", "budget", "sampler", "search", "seed", "draws", "validation_draws", "validation_seed")


class SweepError(InputError):
    """A sweep file is invalid; the message names the key path and the value."""


class TuneError(InputError):
    """A tune file is invalid; the message names the key path and the value."""


def tune_did_you_mean(key: str, valid) -> str:
    """`` (did you mean 'x'?)`` for a close key, else the valid ones (tune files' wording)."""
    hint = difflib.get_close_matches(key, sorted(valid), n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else f"; valid: {', '.join(sorted(valid))}"


def check_sweep_top(data) -> None:
    """A sweep file's top level: a table of :data:`SWEEP_KEYS`."""
    if not isinstance(data, dict):
        raise SweepError(f"sweep: expected a table, got {type(data).__name__}")
    for key in data:
        if key not in SWEEP_KEYS:
            tip = did_you_mean(key, sorted(SWEEP_KEYS)) or f"; valid keys: {', '.join(sorted(SWEEP_KEYS))}"
            raise SweepError(f"{key}: unknown key{tip}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise SweepError(f"name: must be a string, got {name!r}")


def check_tune_top(data) -> str:
    """A tune file's top level: a table of :data:`TUNE_KEYS`, its name, its integer counts."""
    if not isinstance(data, dict):
        raise TuneError(f"tune: expected a table, got {type(data).__name__}")
    for key in data:
        if key not in TUNE_KEYS:
            raise TuneError(f"{key}: unknown key{tune_did_you_mean(key, TUNE_KEYS)}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise TuneError(f"name: must be a string, got {name!r}")
    for key in ("seed", "draws", "validation_draws", "validation_seed"):
        v = data.get(key)
        if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < (1 if "draws" in key else 0)):
            raise TuneError(f"{key}: must be an integer >= {1 if 'draws' in key else 0}, got {v!r}")
    return name


def _base_file(data: dict, folder: Path, error: type[InputError]) -> None:
    """The ``base`` scenario file named by path exists (the full parse's message)."""
    v = data.get("base")
    if isinstance(v, str):
        bp = Path(v) if Path(v).is_absolute() else folder / v
        if not bp.is_file():
            raise error(f"base: scenario {missing_file(bp)}")


def _checked_file(path, name: str, error: type[InputError], check_top) -> dict:
    p = Path(path)
    data = read_toml(p, name, error)
    check_top(data)
    _base_file(data, p.parent, error)
    return data


def check_sweep_file(path) -> dict:
    """Read a sweep file and check its top level (and that its ``base`` file exists);
    returns its contents."""
    return _checked_file(path, "sweep", SweepError, check_sweep_top)


def check_tune_file(path) -> dict:
    """Read a tune file and check its top level (and that its ``base`` file exists);
    returns its contents."""
    return _checked_file(path, "tune", TuneError, check_tune_top)
