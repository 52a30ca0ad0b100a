"""Named metrics (armtrack.scenario.metrics): values against numpy on a synthetic run,
joint selection and max over joints, None where a value cannot be computed, defaults."""

import tomllib

import numpy as np
import pytest

from armtrack.errors import InputError
from armtrack.scenario import builtin_scenario_path, parse_scenario, resolve
from armtrack.scenario.metrics import DEFAULT_METRICS, MetricSpec, default_metric_specs, measure, resolve_specs
from armtrack.sim import SimResult


def _result():
    t = np.arange(0, 1.0 + 1e-9, 1e-3)
    e = np.column_stack([0.01 * np.exp(-5 * t) * np.sin(20 * t), 0.02 * np.exp(-3 * t)])
    z = np.zeros_like(e)
    tau = np.column_stack([np.sin(7 * t), np.cos(3 * t)])
    return SimResult(t=t, q=e, dq=z, q_ref=z, dq_ref=z, ddq_ref=z, tau=tau, tau_command=tau,
                     saturated=np.zeros_like(e, bool), f_true=z, f_hat=np.full_like(e, np.nan))


def test_values_against_numpy():
    r = _result()
    t, e = r.t, np.abs(r.e)
    w = (t >= 0.2 - 1e-12) & (t < 0.5 - 1e-12)
    m = measure(r, [
        MetricSpec("e1", "mean_abs_error", window_s=(0.2, 0.5), joints=(1,)),
        MetricSpec("ss", "steady_state", window_s=(0.2, 0.5)),
        MetricSpec("rms", "rms_error", window_s=(0.2, 0.5)),
        MetricSpec("jump", "jump_error", event_s=0.3, span_s=0.1),
        MetricSpec("effort", "control_effort"),
        MetricSpec("chat", "chattering", joints=(2,)),
    ])
    assert m["e1"] == m["e1.j1"] == pytest.approx(e[w, 0].mean(), rel=1e-14)
    assert "e1.j2" not in m
    assert m["ss.j1"] == e[w, 0].max() and m["ss.j2"] == e[w, 1].max() and m["ss"] == e[w].max()
    assert m["rms.j2"] == pytest.approx(np.sqrt(np.mean(r.e[w, 1] ** 2)), rel=1e-14)
    wj = (t >= 0.3 - 1e-12) & (t < 0.4 + 1e-9 - 1e-12)
    assert m["jump"] == e[wj].max()
    assert m["effort"] == pytest.approx(np.sum(r.tau ** 2) * 1e-3, rel=1e-12)
    assert m["chat"] == m["chat.j2"] == pytest.approx(np.abs(np.diff(r.tau[:, 1])).sum() / 1.0, rel=1e-12)


def test_missing_values_are_none_and_spoil_the_max():
    r = _result()
    m = measure(r, [
        MetricSpec("conv", "convergence_time", threshold_rad=5e-4),
        MetricSpec("late", "band", window_s=(2.0, 3.0)),
        MetricSpec("resp", "approx_response_time", event_s=0.5, band_nm=1.0),
    ])
    # joint 1 settles below 0.5 mrad (|e1| <= 0.01 e^{-5t}: by 0.6 s); joint 2 (0.02 e^{-3t} >= 1 mrad) never does
    above = np.flatnonzero(np.abs(r.e[:, 0]) >= 5e-4)
    assert m["conv.j1"] == r.t[above[-1] + 1] and m["conv.j2"] is None and m["conv"] is None
    assert m["late"] is None  # a window the run never reached
    assert m["resp"] is None and m["resp.j1"] is None  # no estimate


def test_defaults_from_the_scenario():
    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    sc = resolve(parse_scenario(d))
    specs = {s.name: s for s in default_metric_specs(sc)}
    assert specs["steady_state_error_rad"].window_s == (13.0, 17.0)
    assert specs["band_rad"].window_s == (1.0, 22.0)
    assert specs["max_abs_error_rad"].window_s == (1.0, None)  # after the settling time
    assert specs["max_abs_error_whole_run_rad"].window_s is None
    assert specs["jump_error_rad@5s"].event_s == 5.0 and specs["jump_error_rad@17s"].span_s == 0.5
    assert specs["convergence_time_s"].threshold_rad == 1e-3
    # every default name is documented, and every documented name is made
    documented = {k.replace("<t>", "5") for k in DEFAULT_METRICS} | {k.replace("<t>", "17") for k in DEFAULT_METRICS}
    assert set(specs) <= documented
    assert {k for k in DEFAULT_METRICS if "<t>" not in k} <= set(specs)
    with pytest.raises(InputError, match="metrics.e.joints: joint 3 does not exist"):
        resolve_specs([MetricSpec("e", "band", joints=(3,))], sc)


def test_jump_span_from_the_scenario_is_the_window_measured():
    """``[metrics] jump_span_s`` is the window after each event, not more: the error peaks
    between span and 2·span after the event and must not be seen."""
    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    d["metrics"]["jump_span_s"] = 0.2
    sc = resolve(parse_scenario(d))
    t_ev = sorted(e.time_s for e in sc.events)[0]
    name = f"jump_error_rad@{t_ev:g}s"
    specs = [s for s in default_metric_specs(sc) if s.name == name]
    assert len(specs) == 1
    t = np.arange(0, sc.options.duration_s + 1e-9, 1e-3)
    bump = 5e-3 * np.exp(-0.5 * ((t - t_ev - 0.3) / 0.01) ** 2)  # 0.3 s after: between span and 2·span
    ramp = 1e-3 * np.clip(t - t_ev, 0.0, 0.5)
    e = np.column_stack([ramp + bump, 0.5 * ramp])
    z = np.zeros_like(e)
    r = SimResult(t=t, q=e, dq=z, q_ref=z, dq_ref=z, ddq_ref=z, tau=z, tau_command=z,
                  saturated=np.zeros_like(e, bool), f_true=z, f_hat=np.full_like(e, np.nan))
    m = measure(r, specs)
    assert m[f"{name}.j1"] == pytest.approx(2e-4 + 5e-3 * np.exp(-50), rel=1e-6)
    assert m[f"{name}.j2"] == pytest.approx(1e-4, rel=1e-6)
