"""A sweep file's schema (its Monte Carlo laws and named metrics, as pydantic models) and
the one-line messages of its mistakes, which name the key path, the value, and the names
a mistyped one may have meant. :mod:`armtrack.studies.sweep` reads files through these."""

from __future__ import annotations

import typing
from typing import Literal

from pydantic import BaseModel, Field, ValidationError, model_validator

from armtrack._schema import StrictModel
from armtrack._validate import did_you_mean, unknown_name
from armtrack.scenario.metrics import KIND_KEYS, METRIC_KINDS

__all__ = ["Distribution", "MonteCarloModel", "MetricEntry"]


# ------------------------------------------------------------------------------ schema


class Distribution(StrictModel):
    """One uncertain parameter: ``dist`` with its numbers, applied ``relative`` (value =
    nominal·(1 + x)), as a ``factor`` (nominal·x) or ``absolute`` (x itself; for the
    centre of mass and the initial error an offset from nominal)."""

    dist: Literal["uniform", "normal", "lognormal"] = "uniform"
    apply: Literal["relative", "factor", "absolute"] = "relative"
    low: float | None = None
    high: float | None = None
    mean: float = 0.0
    std: float | None = Field(default=None, ge=0)
    mu: float = 0.0
    sigma: float | None = Field(default=None, ge=0)
    joints: list[int] | None = None
    axes: list[Literal["x", "y", "z"]] | None = None

    @model_validator(mode="after")
    def _check(self):
        if self.dist == "uniform":
            if self.low is None or self.high is None:
                raise ValueError("uniform needs low and high")
            if not self.high > self.low:
                raise ValueError(f"high must be > low, got low = {self.low}, high = {self.high}")
        elif self.dist == "normal":
            if self.std is None:
                raise ValueError("normal needs std (and optional mean, low, high)")
        else:
            if self.sigma is None:
                raise ValueError("lognormal needs sigma (and optional mu, low, high)")
        if self.low is not None and self.high is not None and not self.high > self.low:
            raise ValueError(f"high must be > low, got low = {self.low}, high = {self.high}")
        if self.joints is not None and not self.joints:
            raise ValueError("joints must not be empty")
        return self


class MonteCarloModel(StrictModel):
    samples: int = Field(ge=1)
    seed: int = Field(default=0, ge=0)
    link_mass: Distribution | None = None
    com_offset: Distribution | None = None
    coulomb_friction: Distribution | None = None
    viscous_friction: Distribution | None = None
    payload: Distribution | None = None
    disturbance_amplitude: Distribution | None = None
    initial_error: Distribution | None = None
    #: offset added to each joint's disturbance phase [rad] (apply = "absolute")
    disturbance_phase: Distribution | None = None
    #: offset added to every joint of every interior reference waypoint [rad] (apply =
    #: "absolute"; the first waypoint, which sets q(0), and the last stay)
    reference_waypoints: Distribution | None = None


class MetricEntry(StrictModel):
    kind: Literal[METRIC_KINDS]  # type: ignore[valid-type]
    window_s: list[float] | None = None
    joints: list[int] | None = None
    event_s: float | None = Field(default=None, ge=0)
    span_s: float | None = Field(default=None, gt=0)
    threshold_rad: float | None = Field(default=None, gt=0)
    after_s: float = Field(default=0.0, ge=0)
    band_nm: float | None = Field(default=None, gt=0)
    hold_s: float = Field(default=0.1, ge=0)

    @model_validator(mode="after")
    def _check(self):
        given = {k for k in self.model_fields_set if k not in ("kind", "joints", "window_s")}
        allowed = set(KIND_KEYS.get(self.kind, ()))
        extra = given - allowed
        if extra:
            raise ValueError(f"{sorted(extra)[0]} does not apply to kind {self.kind!r}")
        if self.kind in ("jump_error", "recovery_time", "approx_response_time") and self.event_s is None:
            raise ValueError(f"kind {self.kind!r} needs event_s")
        if self.kind == "recovery_time" and self.span_s is None:
            raise ValueError("kind 'recovery_time' needs span_s (the window after the event)")
        if self.kind in ("jump_error", "convergence_time", "recovery_time", "approx_response_time") \
                and self.window_s is not None:
            raise ValueError(f"window_s does not apply to kind {self.kind!r}")
        if self.window_s is not None and (len(self.window_s) != 2 or not self.window_s[1] > self.window_s[0]):
            raise ValueError(f"window_s must be [start, end] with end > start, got {self.window_s}")
        if self.joints is not None and not self.joints:
            raise ValueError("joints must not be empty")
        return self


# ------------------------------------------------------------------------------ errors
def _where(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif str(part).startswith(("function-", "literal[")) or str(part) in ("float", "int", "list[float]"):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


# What each enumerated key names, for "unknown distribution 'x'".
_CHOICE_NAMES = {"dist": "distribution", "apply": "way to apply", "kind": "metric kind", "axes": "axis"}


def _model_at(root, loc):
    """The model holding the key at ``loc`` (for suggestions), or None."""
    model = root
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        f = model.model_fields.get(part)
        inner = [a for a in (f.annotation, *typing.get_args(f.annotation)) if isinstance(a, type)
                 and issubclass(a, BaseModel)] if f else []
        if not inner:
            return None
        model = inner[0]
    return model


def _fmt(prefix: str, err: ValidationError, root=None) -> str:
    first = err.errors()[0]
    where = ".".join(p for p in (prefix, _where(first["loc"])) if p)
    kind = first["type"]
    loc = tuple(p for p in first["loc"] if not str(p).startswith(("function-", "literal[")))
    model = _model_at(root, loc) if root is not None and loc else None
    if kind == "extra_forbidden":
        return f"{where}: unknown key" + (did_you_mean(loc[-1], model.model_fields) if model else "")
    if kind == "literal_error" and model is not None and isinstance(first.get("input"), str):
        f = model.model_fields.get(str(loc[-1]))
        choices = typing.get_args(f.annotation) if f else ()
        choices = typing.get_args(choices[0]) if choices and not isinstance(choices[0], str) else choices
        if choices:
            return unknown_name(where, _CHOICE_NAMES.get(str(loc[-1]), "value"), first["input"], choices)
    if kind == "missing":
        return f"{where}: required key is missing"
    msg = first["msg"].replace("Input should be", "must be").replace("Value error, ", "")
    msg = msg.replace("greater than or equal to", ">=").replace("greater than", ">")
    if first["type"] == "value_error":
        return f"{where}: {msg}"
    return f"{where}: {msg}, got {first.get('input')!r}"
