"""A metric kind is one row of scenario.metrics.KINDS: function, keys, default window."""

import numpy as np

from armtrack.scenario import metrics as SM


def test_the_table_gives_the_kinds_keys_and_scalars():
    assert SM.METRIC_KINDS == (
        "initial_abs_error", "max_abs_error", "mean_abs_error", "rms_error", "band", "band_p95", "steady_state",
        "jump_error", "convergence_time", "recovery_time", "approx_response_time", "approx_error_max",
        "control_effort", "chattering", "saturated_fraction")
    assert SM.KIND_KEYS == {
        "jump_error": ("event_s", "span_s"),
        "convergence_time": ("threshold_rad", "after_s"),
        "recovery_time": ("event_s", "span_s", "threshold_rad"),
        "approx_response_time": ("event_s", "band_nm", "hold_s"),
    }
    assert SM.SCALAR_KINDS == ("control_effort", "saturated_fraction")
    assert {k for k, r in SM.KINDS.items() if r.window == "band"} == {"band", "band_p95", "rms_error",
                                                                       "approx_error_max"}


def test_a_kind_added_to_the_table_is_measured(monkeypatch):
    class Run:  # what measure reads of a result
        n_dof = 2

        def __len__(self):
            return 1

    monkeypatch.setitem(SM.KINDS, "mine", SM.MetricKind(lambda r, s: np.array([s.window_s[0], 2.0])))
    out = SM.measure(Run(), [SM.MetricSpec("mine_rad", "mine", window_s=(1.5, None))])
    assert out == {"mine_rad": 2.0, "mine_rad.j1": 1.5, "mine_rad.j2": 2.0}
