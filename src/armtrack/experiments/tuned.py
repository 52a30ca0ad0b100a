"""Each controller's own gains for the comparisons, read from ``tuned_gains.toml``.

The file (written by the tuner) maps experiment -> controller -> dotted scenario
overrides, with a ``[meta]`` table: the armtrack version and command that produced it,
the tuner's seed, and per experiment the objective (``metric``, ``aggregate``,
``definition_sha256``: the hash of the objective metric's definition). ``meta.placeholder
= true`` marks a file that holds the shipped gains, not tuned ones.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from armtrack.errors import InputError

__all__ = ["TunedGains", "load", "definition_sha256", "EXPERIMENTS"]

#: The experiments a tuned-gains file covers.
EXPERIMENTS = ("friction_step", "load_change")


@dataclass(frozen=True)
class TunedGains:
    """A tuned-gains file, read.

    Attributes
    ----------
    source : where it was read from (a path, or ``package:tuned_gains.toml``)
    placeholder : True for a file holding the shipped gains
    seed : the tuner's seed (the draws of ``reproduce`` must use another)
    meta : the whole ``[meta]`` table
    overrides : ``{experiment: {controller: {dotted key: value}}}``
    """

    source: str
    placeholder: bool
    seed: int | None
    meta: dict = field(repr=False)
    overrides: dict = field(repr=False)


def load(path=None, controllers=None) -> TunedGains:
    """Read ``path`` (default the file shipped in :mod:`armtrack.experiments`).

    Raises
    ------
    InputError
        naming the key, when an experiment or one of ``controllers`` is missing or an
        override is not a dotted ``section.key``.
    """
    if path is None:
        text = resources.files("armtrack.experiments").joinpath("tuned_gains.toml").read_text(encoding="utf-8")
        source = "package:tuned_gains.toml"
    else:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"tuned gains: file {str(p)!r} does not exist")
        text, source = p.read_text(encoding="utf-8"), str(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"tuned gains: {source}: not valid TOML ({exc})") from None
    meta = data.get("meta", {})
    over = {}
    for exp in EXPERIMENTS:
        table = data.get(exp)
        if not isinstance(table, dict):
            raise InputError(f"tuned gains: {source}: no [{exp}.<controller>] table; give each controller's overrides")
        for c in controllers or table:
            if c not in table:
                raise InputError(f"tuned gains: {source}: [{exp}.{c}] is missing")
            for key in table[c]:
                if key.count(".") < 1 or key.split(".", 1)[0] not in ("gains", "controller", "plant"):
                    raise InputError(f"tuned gains: {source}: [{exp}.{c}] key {key!r} is not a dotted override "
                                     "such as \"gains.kd\" or \"controller.gamma_w\"")
        over[exp] = {c: dict(table[c]) for c in (controllers or table)}
    seed = meta.get("seed")
    return TunedGains(source, bool(meta.get("placeholder", False)), seed if isinstance(seed, int) else None, meta, over)


def definition_sha256(metric: str, spec: dict, aggregate: str) -> str:
    """The hash of an objective's definition: the metric's name, its spec (kind, window,
    joints...) and the aggregate over draws, as canonical JSON."""
    text = json.dumps({"metric": metric, "spec": spec, "aggregate": aggregate}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
