"""docs/method.md §6 metrics on synthetic runs whose answers are known in closed form."""

import numpy as np
import pytest

from armtrack.errors import InputError
from armtrack.sim import metrics as M
from armtrack.sim.result import SimResult


def synthetic(e, t=None, tau=None, f_true=None, f_hat=None):
    e = np.asarray(e, float)
    k, n = e.shape
    t = np.arange(k) * 1e-3 if t is None else t
    z = np.zeros((k, n))
    return SimResult(
        t=t, q=e, dq=z, q_ref=z, dq_ref=z, ddq_ref=z,
        tau=z if tau is None else tau, tau_command=z if tau is None else tau, saturated=z.astype(bool),
        f_true=z if f_true is None else f_true, f_hat=np.full((k, n), np.nan) if f_hat is None else f_hat,
    )


def test_windowed_errors():
    t = np.arange(2001) * 1e-3
    e = np.column_stack([np.sin(2 * np.pi * t), 0.5 * np.ones_like(t)])
    r = synthetic(e, t)
    np.testing.assert_allclose(M.max_abs_error(r), [1.0, 0.5], atol=1e-6)
    np.testing.assert_allclose(M.rms_error(r, (0.0, 1.0)), [np.sqrt(0.5), 0.5], rtol=1e-9)
    np.testing.assert_allclose(M.mean_abs_error(r, (0.0, 1.0)), [2 / np.pi, 0.5], rtol=1e-5)
    # the window is closed at its start and open at its end
    np.testing.assert_allclose(M.band(r, (0.0, 0.25)), [np.sin(2 * np.pi * 0.249), 0.5], rtol=1e-12)
    with pytest.raises(InputError, match="holds no sample"):
        M.band(r, (5.0, 6.0))
    with pytest.raises(InputError, match="end must be after start"):
        M.band(r, (1.0, 0.5))


def test_band_p95_ignores_a_single_spike_that_sets_the_max():
    # 1000 samples of |e| = 1e-6 with one spike of 1e-3: the max is the spike, the 95th
    # percentile (numpy's linear interpolation, an independent reference) the floor
    e = np.full((1000, 2), 1e-6)
    e[:, 1] = np.linspace(0.0, 1.0, 1000)
    e[417, 0] = -1e-3
    r = synthetic(e)
    assert M.band(r)[0] == 1e-3
    assert M.band_p95(r)[0] == pytest.approx(1e-6, rel=1e-12)
    # a ramp 0..1: the 95th percentile of |e| is 0.95 by definition
    assert M.band_p95(r)[1] == pytest.approx(0.95, rel=1e-12)
    assert M.band_p95(r, (0.0, 0.5))[1] == pytest.approx(np.percentile(e[:500, 1], 95), rel=1e-12)


def test_jump_error_and_convergence_time():
    t = np.arange(3001) * 1e-3
    e = np.where(t >= 1.0, 1e-3 * np.exp(-(t - 1.0) / 0.1), 0.0)[:, None] + 1e-3 * np.exp(-t / 0.05)[:, None]
    r = synthetic(e, t)
    assert M.jump_error(r, 1.0)[0] == pytest.approx(1e-3 + 1e-3 * np.exp(-20), rel=1e-9)
    # |e| < 1e-4 for good once 1e-3 e^{-(t-1)/0.1} < 1e-4, i.e. t > 1 + 0.1 ln 10
    assert M.convergence_time(r, 1e-4)[0] == pytest.approx(1 + 0.1 * np.log(10), abs=1.5e-3)
    assert M.steady_state_error(r, (2.5, None))[0] == pytest.approx(1e-3 * np.exp(-15), rel=1e-2)
    never = synthetic(np.ones((100, 1)))
    assert np.isnan(M.convergence_time(never, 0.5)[0])


def test_response_time_effort_and_chattering():
    t = np.arange(1001) * 1e-3
    f = np.ones((1001, 1)) * 5.0
    fhat = np.where(t < 0.5, 5.0, np.where(t < 0.53, 0.0, 4.5))[:, None]
    tau = np.column_stack([np.where(np.arange(1001) % 2 == 0, 1.0, -1.0)])
    r = synthetic(np.zeros((1001, 1)), t, tau=tau, f_true=f, f_hat=fhat)
    assert M.response_time(r, 0.5, band_nm=2.0, hold_s=0.1)[0] == pytest.approx(0.03, abs=1e-9)
    np.testing.assert_allclose(M.approximation_error(r)[600], [0.5])
    assert M.control_effort(r) == pytest.approx(1001 * 1e-3)
    assert M.chattering(r)[0] == pytest.approx(2.0 * 1000 / 1.0)
    no_estimate = synthetic(np.zeros((10, 1)))
    assert np.isnan(M.response_time(no_estimate, 0.0)[0])


def test_response_time_needs_the_full_hold_span():
    # After the event at 0.5 s, |F − F̂| is inside the band for 100 samples (0.099 s),
    # leaves, then comes back for good at 0.7 s: "stays there for 0.1 s" is only met by
    # the second stretch.
    t = np.arange(1001) * 1e-3
    k = np.arange(1001)
    f = np.full((1001, 1), 5.0)
    fhat = np.where(((k >= 500) & (k < 600)) | (k >= 700), 5.0, 0.0)[:, None]
    r = synthetic(np.zeros((1001, 1)), t, f_true=f, f_hat=fhat)
    assert M.response_time(r, 0.5, band_nm=2.0, hold_s=0.1)[0] == pytest.approx(0.2, abs=1e-9)
    # one more in-band sample and the first stretch spans the full 0.1 s
    fhat[600] = 5.0
    r = synthetic(np.zeros((1001, 1)), t, f_true=f, f_hat=fhat)
    assert M.response_time(r, 0.5, band_nm=2.0, hold_s=0.1)[0] == pytest.approx(0.0, abs=1e-9)


def test_convergence_time_after_the_end_is_nan():
    r = synthetic(np.zeros((100, 2)))
    assert np.isnan(M.convergence_time(r, 1e-3, after_s=5.0)).all()
    np.testing.assert_array_equal(M.convergence_time(r, 1e-3), [0.0, 0.0])


def _late_peak(t_event=1.0, span_s=0.2, peak=5e-3):
    """A run whose error after the event ramps slowly over the span, then peaks halfway
    between ``span_s`` and ``2·span_s`` after it (a window of the wrong length sees the peak)."""
    t = np.arange(3001) * 1e-3
    after = np.clip(t - t_event, 0.0, None)
    e = 1e-3 * np.minimum(after, 0.5) + peak * np.exp(-0.5 * ((t - t_event - 1.5 * span_s) / 0.01) ** 2)
    return t, e


def test_jump_error_window_is_exactly_span_s_after_the_event():
    t, e = _late_peak()
    r = synthetic(e[:, None], t)
    inside = (t >= 1.0 - 1e-12) & (t <= 1.2 + 1e-9)
    assert M.jump_error(r, 1.0, span_s=0.2)[0] == pytest.approx(e[inside].max(), rel=1e-12)
    # e at the end of the span: the ramp (2e-4) plus the peak's tail, far below the peak
    assert M.jump_error(r, 1.0, span_s=0.2)[0] == pytest.approx(2e-4 + 5e-3 * np.exp(-50), rel=1e-9)
    assert M.jump_error(r, 1.0, span_s=0.4)[0] == pytest.approx(5e-3 + 1e-3 * 0.3, rel=1e-9)  # the peak, once inside


def test_recovery_time_is_measured_from_the_event_within_its_window():
    # |e| spikes at the event (10 s), decays below the threshold 0.2 s later, then a second
    # spike far after the window (17.4 s, a velocity reversal's) must not count
    t = np.arange(20001) * 1e-3
    e = np.where((t >= 10.0) & (t < 10.2), 1e-4, 1e-7)
    e = np.where((t >= 17.3) & (t < 17.45), 1e-4, e)
    r = synthetic(np.column_stack([e, np.full_like(t, 1e-7)]), t)
    rec = M.recovery_time(r, 10.0, 5e-6, 5.0)
    np.testing.assert_allclose(rec, [0.2, 0.0], atol=1e-9)
    # the old reading (convergence after the event, over the rest of the run) timed the
    # late spike: 17.45 s, not the 0.2 s recovery
    assert M.convergence_time(r, 5e-6, after_s=10.0)[0] == pytest.approx(17.45)


def test_recovery_time_not_recovered_in_the_window_is_nan():
    t = np.arange(20001) * 1e-3
    e = np.where(t >= 10.0, 1e-4, 1e-7)
    e[(t >= 16.0)] = 1e-7  # recovers, but only after the 5 s window
    r = synthetic(e[:, None], t)
    assert np.isnan(M.recovery_time(r, 10.0, 5e-6, 5.0)[0])
    assert M.recovery_time(r, 10.0, 5e-6, 7.0)[0] == pytest.approx(6.0)


def test_recovery_time_of_a_run_that_stopped_inside_the_window_is_nan():
    t = np.arange(12001) * 1e-3  # ends at 12 s, the window runs to 15 s
    r = synthetic(np.full((t.size, 1), 1e-7), t)
    assert np.isnan(M.recovery_time(r, 10.0, 5e-6, 5.0)[0])
