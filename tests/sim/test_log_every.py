"""log_every: logs at the logging rate, metrics still at the control rate."""

import numpy as np
import pytest

from armtrack.scenario.metrics import run_metrics
from armtrack.scenario import builtin_scenario_path, load_scenario, resolve
from armtrack.sim import metrics as M


def _scenario(log_every, duration_s=6.0, controller="afnnc"):
    sc = load_scenario(builtin_scenario_path("planar2_load_change")).with_controller(controller)
    m = sc.model
    events = [e for e in m.events if e.time_s <= duration_s]
    upd = {"duration_s": duration_s, "events": events, "log_every": log_every,
           "metrics": m.metrics.model_copy(update={"steady_state_window_s": [4.0, 5.0] if duration_s > 5.0 else [0.1, duration_s], "band_window_s": [min(1.0, duration_s / 3), duration_s]})}
    return resolve(m.model_copy(update=upd), base_dir=sc.base_dir)


@pytest.fixture(scope="module")
def runs():
    full = _scenario(1).run()
    return full, _scenario(10).run()


def test_logs_are_every_nth_control_step(runs):
    full, dec = runs
    assert len(dec) == (len(full) - 1) // 10 + 1 and dec.control_stats is not None and full.control_stats is None
    for name in ("t", "q", "dq", "q_ref", "tau", "tau_command", "f_true", "f_hat", "saturated"):
        np.testing.assert_array_equal(getattr(dec, name), getattr(full, name)[::10], err_msg=name)
    assert dec.q.dtype == np.float64 and dec.info["log_every"] == 10


def test_window_metrics_stay_at_the_control_rate(runs):
    full, dec = runs
    for w in (None, (1.0, 6.0), (4.0, 5.0), (5.0, 5.5)):
        for fn in (M.max_abs_error, M.rms_error, M.mean_abs_error, M.chattering):
            np.testing.assert_allclose(fn(dec, w), fn(full, w), rtol=1e-12, err_msg=f"{fn.__name__} {w}")
        np.testing.assert_allclose(M.control_effort(dec, w), M.control_effort(full, w), rtol=1e-12)
    # each block's reduction covers its ten control steps
    starts = np.arange(len(dec)) * 10
    np.testing.assert_array_equal(dec.control_stats["max_abs_e"], np.maximum.reduceat(np.abs(full.e), starts))
    np.testing.assert_array_equal(dec.control_stats["count"], np.diff(np.r_[starts, len(full)]))
    a, b = run_metrics(dec, _scenario(10)), run_metrics(full, _scenario(1))
    for key in ("max_abs_error_rad", "rms_error_rad", "band_rad", "steady_state_error_rad",
                "saturated_fraction", "approximation_error_max_nm", "chattering_nm_per_s"):
        np.testing.assert_allclose(np.array(a[key], float), np.array(b[key], float), rtol=1e-12, err_msg=key)
    assert a["jump_error_rad"].keys() == b["jump_error_rad"].keys()
    for t in a["jump_error_rad"]:
        np.testing.assert_allclose(a["jump_error_rad"][t], b["jump_error_rad"][t], rtol=1e-12)


def test_compiled_reductions_match_the_reference_engine():
    sc = _scenario(7, duration_s=0.3)
    a, b = sc.run(), sc.run(engine="reference")
    assert set(a.control_stats) == set(b.control_stats)
    for k in a.control_stats:
        np.testing.assert_allclose(a.control_stats[k], b.control_stats[k], rtol=1e-9, atol=1e-9, err_msg=k,
                                   equal_nan=True)


def test_log_every_validated():
    from armtrack.errors import InputError
    from armtrack.sim import SimOptions

    for bad in (0, -1, 2.5, True):
        with pytest.raises(InputError, match="log_every: must be an integer >= 1"):
            SimOptions(duration_s=1.0, log_every=bad)
