"""Sweep mistakes: metric windows after each grid point's end refused at load, and a
"did you mean" for every enumerated name and grid key."""

import copy

import pytest
from conftest import grid_sweep

from armtrack.studies import Sweep, SweepError


@pytest.mark.parametrize("entry, message", [
    ({"kind": "band", "window_s": [0.6, 1.0]}, "metrics.late.window_s: starts at 0.6 s, at or after the end of the run (duration_s = 0.5 s)"),
    ({"kind": "jump_error", "event_s": 0.7}, "metrics.late.event_s: 0.7 s is at or after the end of the run (duration_s = 0.5 s)"),
    ({"kind": "approx_response_time", "event_s": 0.6}, "metrics.late.event_s: 0.6 s is at or after the end of the run"),
    ({"kind": "convergence_time", "after_s": 0.5}, "metrics.late.after_s: 0.5 s is at or after the end of the run"),
])
def test_a_sweep_metric_after_the_end_is_refused_at_load(entry, message):
    d = grid_sweep(metrics={"late": entry})
    with pytest.raises(SweepError) as info:
        Sweep.from_dict(d)
    assert message in str(info.value)


def test_a_sweep_metric_is_checked_against_each_grid_points_duration():
    ok = grid_sweep(metrics={"mid": {"kind": "band", "window_s": [0.3, 0.45]}})
    ok["grid"] = {"duration_s": [0.5, 1.0]}
    Sweep.from_dict(ok)
    late = copy.deepcopy(ok)
    late["metrics"]["mid"]["window_s"] = [0.7, 0.9]  # inside the 1 s runs, after the 0.5 s base
    late["base"]["duration_s"] = 1.0
    late["base"]["metrics"] = {"steady_state_window_s": [0.3, 0.45], "band_window_s": [0.1, 0.45],
                               "jump_span_s": 0.1}
    late["grid"] = {"duration_s": [1.0, 0.5]}
    with pytest.raises(SweepError) as info:
        Sweep.from_dict(late)
    assert 'grid."duration_s"[1]: metrics.mid.window_s: starts at 0.7 s, at or after the end of the run (duration_s = 0.5 s)' \
        in str(info.value)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["grid"].update({"controller.gama_w": [1.0]}), "(did you mean 'controller.gamma_w'?)"),
    (lambda d: d["grid"].update({"gains.lamb": [1.0]}), "unknown shared gain 'lamb' (did you mean 'lam'?)"),
    (lambda d: d.update(controllers=["afnc"]), "controllers[0]: unknown controller 'afnc' (did you mean 'afnnc'?)"),
    (lambda d: d.update(metrics={"e": {"kind": "steady_stat"}}), "metrics.e.kind: unknown metric kind 'steady_stat' (did you mean 'steady_state'?)"),
    (lambda d: d.update(metrics={"e": {"kind": "band", "windw_s": [0, 1]}}), "metrics.e.windw_s: unknown key (did you mean 'window_s'?)"),
    (lambda d: d.update(monte_carlo={"samples": 2, "link_mas": {"low": 0, "high": 1}}), "monte_carlo.link_mas: unknown key (did you mean 'link_mass'?)"),
    (lambda d: d.update(monte_carlo={"samples": 2, "link_mass": {"dist": "unifrm", "low": 0, "high": 1}}),
     "monte_carlo.link_mass.dist: unknown distribution 'unifrm' (did you mean 'uniform'?)"),
])
def test_every_enumerated_name_in_a_sweep_gets_a_did_you_mean(mutate, message):
    d = grid_sweep()
    mutate(d)
    with pytest.raises(SweepError) as info:
        Sweep.from_dict(d)
    assert message in str(info.value)


