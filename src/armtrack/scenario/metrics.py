"""The one metric vocabulary: what to measure of a run, over which window, on which joints.

Every command measures a run here: ``simulate``'s ``metrics.json``, ``compare``, the
studies' run records and ``reproduce``. A *named metric* has a ``kind`` (one of
:data:`METRIC_KINDS`, each a function of :mod:`armtrack.sim.metrics`), its window or
event, and the joints it looks at. :func:`default_metric_specs` is the set every run is
measured with when nothing else is named; its names carry their unit
(:data:`DEFAULT_METRICS` documents them). :func:`measure` evaluates specs on one
:class:`~armtrack.sim.SimResult` and returns a flat, JSON-ready dict::

    {"band_rad": 1.2e-4, "band_rad.j1": 1.2e-4, "band_rad.j2": 3.0e-5, ...}

``name`` is the max over the selected joints (a scalar metric such as ``control_effort``
has only that entry) and ``name.j<k>`` the value on joint ``k`` (1-based). A value that
cannot be computed (a window the run never reached, an estimate the controller does not
have, an error that never settled) is ``None``; a ``None`` on any selected joint makes
the max ``None`` too, so that a run that never converged never looks best.

Kinds and their keys (``window_s = [start, end]`` in s; omitted: the default below):

==================== ================================================ =====================
kind                 keys                                             default window
==================== ================================================ =====================
initial_abs_error    (none: |e(0)|)                                   first sample
max_abs_error        window_s                                         whole run
mean_abs_error       window_s                                         whole run
rms_error            window_s                                         scenario band window
band                 window_s                                         scenario band window
band_p95             window_s (95th percentile of |e|)                scenario band window
steady_state         window_s                                         scenario steady-state
jump_error           event_s (required), span_s                       [event, event + span]
convergence_time     threshold_rad, after_s                           after ``after_s``
recovery_time        event_s, span_s (required), threshold_rad        [event, event + span)
approx_response_time event_s (required), band_nm, hold_s              after the event
approx_error_max     window_s (max |F − F̂|, N·m)                      scenario band window
control_effort       window_s (scalar, ∫‖τ‖² dt)                      whole run
chattering           window_s (total variation of τ per s)            whole run
saturated_fraction   window_s (fraction of steps with τ at the limit) whole run
==================== ================================================ =====================

Omitted ``span_s``, ``threshold_rad`` and ``band_nm`` come from the scenario's
``[metrics]`` table (``jump_span_s``, ``convergence_threshold_rad``,
``approximation_band_nm``); ``hold_s`` defaults to 0.1 s and ``after_s`` to 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from armtrack._json import finite_or_none
from armtrack.errors import ArmtrackError, InputError
from armtrack.sim import metrics as M

__all__ = ["DEFAULT_METRICS", "KINDS", "METRIC_KINDS", "MetricKind", "SCALAR_KINDS", "SCALAR_METRICS", "MetricSpec", "default_windows", "default_metric_specs", "measure",
           "resolve_specs", "run_metrics", "settling_time"]

@dataclass(frozen=True)
class MetricKind:
    """One row of :data:`KINDS`: how a metric kind is evaluated and resolved.

    ``evaluate(result, spec)`` gives a per-joint array (n,) or a float; ``keys`` are the
    keys the kind accepts besides ``kind``, ``joints`` and ``window_s``; ``window`` is its
    default window (``"band"``, ``"steady_state"`` or ``None``: the whole run);
    ``defaults`` maps a key left out to the ``[metrics]`` setting filling it; ``scalar``:
    one value per run (no ``name.j<k>`` entries)."""

    evaluate: Callable
    keys: tuple[str, ...] = ()
    window: str | None = None
    defaults: dict = field(default_factory=dict)
    scalar: bool = False


def _approx_response_time(result, s):
    if not result.has_estimate:
        return np.full(result.n_dof, np.nan)
    return M.response_time(result, s.event_s, s.band_nm, s.hold_s)


#: Every metric kind, in one table: kind -> :class:`MetricKind` (function, keys, default window).
KINDS: dict[str, MetricKind] = {
    "initial_abs_error": MetricKind(lambda r, s: M.initial_abs_error(r)),
    "max_abs_error": MetricKind(lambda r, s: M.max_abs_error(r, s.window_s)),
    "mean_abs_error": MetricKind(lambda r, s: M.mean_abs_error(r, s.window_s)),
    "rms_error": MetricKind(lambda r, s: M.rms_error(r, s.window_s), window="band"),
    "band": MetricKind(lambda r, s: M.band(r, s.window_s), window="band"),
    "band_p95": MetricKind(lambda r, s: M.band_p95(r, s.window_s), window="band"),
    "steady_state": MetricKind(lambda r, s: M.steady_state_error(r, s.window_s), window="steady_state"),
    "jump_error": MetricKind(lambda r, s: M.jump_error(r, s.event_s, s.span_s), keys=("event_s", "span_s"),
                             defaults={"span_s": "jump_span_s"}),
    "convergence_time": MetricKind(lambda r, s: M.convergence_time(r, s.threshold_rad, s.after_s),
                                   keys=("threshold_rad", "after_s"),
                                   defaults={"threshold_rad": "convergence_threshold_rad"}),
    "recovery_time": MetricKind(lambda r, s: M.recovery_time(r, s.event_s, s.threshold_rad, s.span_s),
                                keys=("event_s", "span_s", "threshold_rad"),
                                defaults={"threshold_rad": "convergence_threshold_rad"}),
    "approx_response_time": MetricKind(_approx_response_time, keys=("event_s", "band_nm", "hold_s"),
                                       defaults={"band_nm": "approximation_band_nm"}),
    "approx_error_max": MetricKind(lambda r, s: M.approximation_error_max(r, s.window_s), window="band"),
    "control_effort": MetricKind(lambda r, s: M.control_effort(r, s.window_s), scalar=True),
    "chattering": MetricKind(lambda r, s: M.chattering(r, s.window_s)),
    "saturated_fraction": MetricKind(lambda r, s: M.saturated_fraction(r, s.window_s), scalar=True),
}
#: The metric kinds' names (:data:`KINDS`' keys).
METRIC_KINDS = tuple(KINDS)
#: Keys each kind accepts besides ``kind`` and ``joints`` (the kinds with any; from :data:`KINDS`).
KIND_KEYS = {k: row.keys for k, row in KINDS.items() if row.keys}
#: The kinds with one value per run.
SCALAR_KINDS = tuple(k for k, row in KINDS.items() if row.scalar)


@dataclass(frozen=True)
class MetricSpec:
    """One named metric. ``joints`` are 1-based joint numbers (None: every joint)."""

    name: str
    kind: str
    window_s: tuple[float, float | None] | None = None
    joints: tuple[int, ...] | None = None
    event_s: float | None = None
    span_s: float | None = None
    threshold_rad: float | None = None
    after_s: float = 0.0
    band_nm: float | None = None
    hold_s: float = 0.1

    def as_dict(self) -> dict:
        out = {"kind": self.kind}
        for key in ("window_s", "joints") + KIND_KEYS.get(self.kind, ()):
            v = getattr(self, key)
            if v is not None:
                out[key] = list(v) if isinstance(v, tuple) else v
        return out


def settling_time(scenario) -> float:
    """Start of the settled part of a run [s]: ``[metrics] settling_time_s``, default
    min(1 s, half the run); the start offset has decayed by then."""
    s = getattr(scenario.model.metrics, "settling_time_s", None)
    return min(1.0, 0.5 * scenario.options.duration_s) if s is None else float(s)


def default_windows(scenario) -> tuple[tuple, tuple]:
    """``(band_window, steady_state_window)`` of a scenario: its ``[metrics]`` windows,
    else band from the settling time (:func:`settling_time`) to the end, and the steady
    state over the 4 s before the last event (or the last quarter of the run)."""
    m = scenario.model.metrics
    t_end = scenario.options.duration_s
    ev = sorted(e.time_s for e in scenario.events)
    band_w = tuple(m.band_window_s) if m.band_window_s else (settling_time(scenario), None)
    if m.steady_state_window_s:
        ss_w = tuple(m.steady_state_window_s)
    elif ev:
        ss_w = (max(0.0, ev[-1] - 4.0), ev[-1])
    else:
        ss_w = (0.75 * t_end, None)
    return band_w, ss_w


#: The default metrics, by name: what each measures. ``@<t>s`` names one per event time.
DEFAULT_METRICS = {
    "initial_abs_error_rad": "|e(0)|, the start offset",
    "max_abs_error_rad": "max |e| after the settling time",
    "max_abs_error_whole_run_rad": "max |e| over the whole run, the start included",
    "rms_error_rad": "RMS of e over the band window",
    "band_rad": "max |e| over the band window",
    "steady_state_error_rad": "max |e| over the steady-state window",
    "jump_error_rad@<t>s": "max |e| over [t, t + jump_span_s] after the event at t",
    "convergence_time_s": "first time |e| stays below convergence_threshold_rad",
    "control_effort_n2m2s": "∫‖τ‖² dt over the whole run (scalar)",
    "chattering_nm_per_s": "total variation of τ per second, whole run",
    "saturated_fraction": "share of control steps with a torque at its limit, whole run (scalar)",
    "approximation_error_max_nm": "max |F − F̂| over the band window (estimating controllers)",
    "approximation_response_time_s@<t>s": "time after the event at t until |F − F̂| stays within approximation_band_nm",
}


#: The default metrics with one value per run (the others have one per joint).
SCALAR_METRICS = ("control_effort_n2m2s", "saturated_fraction")


def default_metric_specs(scenario, *, estimate: bool = True) -> tuple[MetricSpec, ...]:
    """The metrics every run is measured with when nothing else is named
    (:data:`DEFAULT_METRICS`); ``estimate=False`` leaves out the two about F̂."""
    # an event at the very end has no span after it to measure
    events = sorted({e.time_s for e in scenario.events if e.time_s < scenario.options.duration_s})
    specs = [
        MetricSpec("initial_abs_error_rad", "initial_abs_error"),
        MetricSpec("max_abs_error_rad", "max_abs_error", window_s=(settling_time(scenario), None)),
        MetricSpec("max_abs_error_whole_run_rad", "max_abs_error"),
        MetricSpec("rms_error_rad", "rms_error"),
        MetricSpec("band_rad", "band"),
        MetricSpec("steady_state_error_rad", "steady_state"),
        *(MetricSpec(f"jump_error_rad@{t:g}s", "jump_error", event_s=t) for t in events),
        MetricSpec("convergence_time_s", "convergence_time"),
        MetricSpec("control_effort_n2m2s", "control_effort"),
        MetricSpec("chattering_nm_per_s", "chattering"),
        MetricSpec("saturated_fraction", "saturated_fraction"),
    ]
    if estimate:
        specs.append(MetricSpec("approximation_error_max_nm", "approx_error_max"))
        specs += [MetricSpec(f"approximation_response_time_s@{t:g}s", "approx_response_time", event_s=t)
                  for t in events]
    return resolve_specs(specs, scenario)


def resolve_specs(specs, scenario) -> tuple[MetricSpec, ...]:
    """Fill each spec's omitted window, span, threshold and band from ``scenario``.

    Raises
    ------
    InputError
        For a joint the robot does not have, a window, ``event_s`` or ``after_s`` at or
        after the end of the scenario's run (it would measure nothing), or a window that
        ends after it.
    """
    m = scenario.model.metrics
    band_w, ss_w = default_windows(scenario)
    n = scenario.robot.dof
    out = []
    for s in specs:
        row = KINDS.get(s.kind) or MetricKind(None)  # an unknown kind measures None (measure)
        ch: dict[str, Any] = {}
        if s.window_s is None and row.window is not None:
            ch["window_s"] = {"band": band_w, "steady_state": ss_w}[row.window]
        for key, setting in row.defaults.items():
            if getattr(s, key) is None:
                ch[key] = getattr(m, setting)
        _check_inside_run(s, scenario.options.duration_s)
        if s.joints is not None and any(not 1 <= j <= n for j in s.joints):
            bad = next(j for j in s.joints if not 1 <= j <= n)
            raise InputError(f"metrics.{s.name}.joints: joint {bad} does not exist (the robot has {n} joints, from 1)")
        out.append(replace(s, **ch))
    return tuple(out)


def _check_inside_run(s: MetricSpec, duration_s: float) -> None:
    """A window, event or start at or after the run's end would only ever measure None; a
    window that ends after it would be recorded as measured where the run never was."""
    end = f"at or after the end of the run (duration_s = {duration_s:g} s)"
    if s.window_s is not None and s.window_s[0] >= duration_s:
        raise InputError(f"metrics.{s.name}.window_s: starts at {s.window_s[0]:g} s, {end}; "
                         f"must start before it, got {list(s.window_s)!r}")
    if s.window_s is not None and s.window_s[1] is not None and s.window_s[1] > duration_s + 1e-9:
        raise InputError(f"metrics.{s.name}.window_s: ends at {s.window_s[1]:g} s, after the end of the run "
                         f"(duration_s = {duration_s:g} s); must end by it, got {list(s.window_s)!r}")
    for key in ("event_s", "after_s"):
        v = getattr(s, key)
        if v is not None and key in KIND_KEYS.get(s.kind, ()) and v >= duration_s:
            raise InputError(f"metrics.{s.name}.{key}: {v:g} s is {end}; must be before it")


_finite = finite_or_none  # a metric that is not finite is None (the one JSON rule, armtrack._json)


def _evaluate(result, s: MetricSpec):
    """Per-joint array (n,) or a float (the kind's function in :data:`KINDS`)."""
    row = KINDS.get(s.kind)
    if row is None:
        raise InputError(f"metric kind {s.kind!r} unknown; valid: {', '.join(METRIC_KINDS)}")
    return row.evaluate(result, s)


def measure(result, specs) -> dict[str, float | None]:
    """Evaluate resolved ``specs`` on ``result``: ``{name: max over joints, name.j<k>: …}``.

    A window the (stopped) run never reached gives ``None``, never an error.
    """
    out: dict[str, float | None] = {}
    n = result.n_dof
    for s in specs:
        try:
            v = _evaluate(result, s) if len(result) else None
        except ArmtrackError:
            v = None
        if v is None or np.ndim(v) == 0:
            out[s.name] = None if v is None else _finite(v)
            continue
        joints = s.joints or tuple(range(1, n + 1))
        vals = [_finite(v[j - 1]) for j in joints]
        out[s.name] = None if any(x is None for x in vals) else max(vals)
        for j, x in zip(joints, vals):
            out[f"{s.name}.j{j}"] = x
    return out


def run_metrics(result, scenario) -> dict:
    """The default metrics of one run (:func:`default_metric_specs`) as a JSON-ready dict
    of per-joint lists, as ``simulate``'s ``metrics.json`` and ``compare`` write them.

    Each value is the per-joint view of the metric of the same name in a study's run
    record: ``out["band_rad"][k - 1] == measure(...)["band_rad.j<k>"]``; a scalar metric
    is the same float. Per-event metrics are grouped by event time:
    ``out["jump_error_rad"]["5"]`` is ``jump_error_rad@5s``.
    """
    specs = default_metric_specs(scenario, estimate=result.has_estimate)
    flat = measure(result, specs)
    n = scenario.robot.dof

    def view(name):
        if f"{name}.j1" not in flat:
            return flat.get(name)
        return [flat[f"{name}.j{j}"] for j in range(1, n + 1)]

    m = scenario.model.metrics
    band_w, ss_w = default_windows(scenario)
    events = sorted({e.time_s for e in scenario.events})
    out = {
        "controller": result.controller,
        "status": result.status.value,
        "message": result.message,
        "reference_outside_limits": bool(result.info.get("reference_outside_limits", False)),
        "windows_s": {"band": list(band_w), "steady_state": list(ss_w), "jump_span": m.jump_span_s,
                      "settled": [settling_time(scenario), None]},
        "convergence_threshold_rad": m.convergence_threshold_rad,
    }
    for spec in specs:
        name, at, _ = spec.name.partition("@")
        if at:
            out.setdefault(name, {})[f"{spec.event_s:g}"] = view(spec.name)
        else:
            out[name] = view(name)
    for name in ("jump_error_rad",) + (("approximation_response_time_s",) if result.has_estimate else ()):
        out.setdefault(name, {f"{t:g}": None for t in events})
    if result.has_estimate:
        out["approximation_band_nm"] = m.approximation_band_nm
    return out
