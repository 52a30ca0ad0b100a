"""Metrics of a logged run (docs/method.md §6), each a function of a :class:`SimResult` and a window.

A window is ``(t_start, t_end)`` in seconds, closed at the start and open at the end
(``t_end = None`` means to the end of the run). Every per-joint metric returns an array
of shape ``(n,)``.

A run logged every ``log_every > 1`` control steps carries per-block reductions over every
control step (``SimResult.control_stats``): the error, effort and chattering metrics use
them, so they stay computed at the control rate (a block belongs to a window when its first
step does; windows on multiples of the logging period are therefore exact). Convergence and
response times are read from the logged samples, at the logging rate.
"""

from __future__ import annotations

import numpy as np

from armtrack.errors import InputError
from armtrack.sim.result import SimResult

__all__ = [
    "window_mask",
    "max_abs_error",
    "rms_error",
    "band",
    "band_p95",
    "mean_abs_error",
    "jump_error",
    "steady_state_error",
    "convergence_time",
    "recovery_time",
    "approximation_error",
    "response_time",
    "control_effort",
    "chattering",
    "saturated_fraction",
    "approximation_error_max",
    "initial_abs_error",
]


def window_mask(result: SimResult, window=None) -> np.ndarray:
    """Boolean mask of the samples in ``window`` (whole run when None)."""
    t = result.t
    if window is None:
        return np.ones(t.shape, bool)
    t0, t1 = window
    if t1 is not None and t1 <= t0:
        raise InputError(f"window: end must be after start, got ({t0}, {t1})")
    mask = t >= t0 - 1e-12
    if t1 is not None:
        mask &= t < t1 - 1e-12
    if not mask.any():
        raise InputError(f"window: ({t0}, {t1}) s holds no sample of a run over [{t[0]:g}, {t[-1]:g}] s")
    return mask


def _stats(result: SimResult, mask):
    """The control-rate reductions of the blocks in ``mask``, or None for a fully logged run."""
    cs = result.control_stats
    if cs is None:
        return None
    return {k: v[mask] for k, v in cs.items()}


def max_abs_error(result: SimResult, window=None) -> np.ndarray:
    """max |e| per joint over the window [rad]."""
    mask = window_mask(result, window)
    st = _stats(result, mask)
    if st is not None:
        return np.max(st["max_abs_e"], axis=0)
    return np.max(np.abs(result.e[mask]), axis=0)


def rms_error(result: SimResult, window=None) -> np.ndarray:
    """Root-mean-square of e per joint over the window [rad]."""
    mask = window_mask(result, window)
    st = _stats(result, mask)
    if st is not None:
        return np.sqrt(np.sum(st["sum_e2"], axis=0) / np.sum(st["count"]))
    return np.sqrt(np.mean(result.e[mask] ** 2, axis=0))


def mean_abs_error(result: SimResult, window=None) -> np.ndarray:
    """Mean |e| per joint over the window [rad] (the paper's "average tracking error")."""
    mask = window_mask(result, window)
    st = _stats(result, mask)
    if st is not None:
        return np.sum(st["sum_abs_e"], axis=0) / np.sum(st["count"])
    return np.mean(np.abs(result.e[mask]), axis=0)


def band(result: SimResult, window=None) -> np.ndarray:
    """The paper's "fluctuates within ±x": max |e| over the window [rad]."""
    return max_abs_error(result, window)


def band_p95(result: SimResult, window=None) -> np.ndarray:
    """The paper's "mainly fluctuates within ±x" read as a share: the 95th percentile of
    |e| per joint over the logged samples in the window [rad] (one spike does not set it)."""
    mask = window_mask(result, window)
    return np.percentile(np.abs(result.e[mask]), 95.0, axis=0)


def jump_error(result: SimResult, t_event: float, span_s: float = 0.5) -> np.ndarray:
    """max |e| over ``[t_event, t_event + span_s]`` per joint [rad]."""
    return max_abs_error(result, (t_event, t_event + span_s + 1e-9))


def steady_state_error(result: SimResult, window) -> np.ndarray:
    """max |e| over a transient-free window (defined per experiment) [rad]."""
    return max_abs_error(result, window)


def convergence_time(result: SimResult, threshold: float, after_s: float = 0.0) -> np.ndarray:
    """First time after which |e| stays below ``threshold`` [s], per joint.

    ``nan`` where the error never settles below the threshold before the end.
    """
    mask = result.t >= after_s
    t, e = result.t[mask], np.abs(result.e[mask])
    out = np.full(result.n_dof, np.nan)
    if t.size == 0:  # nothing logged after ``after_s``
        return out
    for j in range(result.n_dof):
        above = np.flatnonzero(e[:, j] >= threshold)
        if above.size == 0:
            out[j] = t[0]
        elif above[-1] < len(t) - 1:
            out[j] = t[above[-1] + 1]
    return out


def recovery_time(result: SimResult, t_event: float, threshold: float, span_s: float) -> np.ndarray:
    """Time after ``t_event`` from which |e| stays below ``threshold`` for the rest of the
    window ``[t_event, t_event + span_s)`` [s, relative to the event], per joint.

    ``0`` when |e| is below the threshold throughout; ``nan`` when it is not below it at
    the window's last sample ("not recovered in the window") or the run ends before the
    window does. What happens after the window never counts.
    """
    t_end = t_event + span_s
    step = float(result.t[1] - result.t[0]) if len(result.t) > 1 else 0.0
    if result.t[-1] < t_end - step - 1e-9:
        return np.full(result.n_dof, np.nan)  # the run stopped inside the window
    mask = window_mask(result, (t_event, t_end))
    t, e = result.t[mask], np.abs(result.e[mask])
    out = np.full(result.n_dof, np.nan)
    for j in range(result.n_dof):
        above = np.flatnonzero(e[:, j] >= threshold)
        if above.size == 0:
            out[j] = 0.0
        elif above[-1] < len(t) - 1:
            out[j] = t[above[-1] + 1] - t_event
    return out


def approximation_error(result: SimResult) -> np.ndarray:
    """F − F̂ [N·m], shape ``(k, n)`` (NaN where the controller has no estimate)."""
    return result.f_true - result.f_hat


def response_time(result: SimResult, t_event: float, band_nm: float = 2.0, hold_s: float = 0.1) -> np.ndarray:
    """Time after ``t_event`` until |F − F̂| is back within ``band_nm`` and stays there
    for ``hold_s`` [s], per joint; ``nan`` if it never does (or no estimate)."""
    err = np.abs(approximation_error(result))
    out = np.full(result.n_dof, np.nan)
    idx = np.flatnonzero(result.t >= t_event - 1e-12)
    if idx.size == 0:
        return out
    t = result.t[idx]
    dt = np.median(np.diff(result.t)) if len(result.t) > 1 else 0.0
    # samples k … k + need − 1 span (need − 1)·dt: staying for hold_s takes hold_s/dt + 1
    need = max(1, int(round(hold_s / dt)) + 1) if dt > 0 else 1
    for j in range(result.n_dof):
        inside = err[idx, j] <= band_nm
        run = 0
        for k in range(len(t)):
            run = run + 1 if inside[k] else 0
            if run >= need:
                out[j] = t[k - need + 1] - t_event
                break
    return out


def control_effort(result: SimResult, window=None) -> float:
    """∫ ‖τ‖² dt over the window [N²·m²·s] (rectangle rule at the control rate)."""
    m = window_mask(result, window)
    st = _stats(result, m)
    if st is not None:
        return float(np.sum(st["sum_tau2"]) * result.info["control_dt_s"])
    dt = np.diff(result.t).mean() if len(result.t) > 1 else 0.0
    return float(np.sum(result.tau[m] ** 2) * dt)


def chattering(result: SimResult, window=None) -> np.ndarray:
    """Total variation of τ per second, per joint [N·m/s]."""
    m = window_mask(result, window)
    st = _stats(result, m)
    if st is not None:  # variation within the blocks, and into every block but the first
        steps = np.sum(st["count"])
        if steps < 2:
            return np.zeros(result.n_dof)
        tv = np.sum(st["tv_tau_within"], axis=0) + np.sum(st["tv_tau_in"][1:], axis=0)
        return tv / ((steps - 1) * result.info["control_dt_s"])
    tau, t = result.tau[m], result.t[m]
    if len(t) < 2:
        return np.zeros(result.n_dof)
    return np.sum(np.abs(np.diff(tau, axis=0)), axis=0) / (t[-1] - t[0])


def saturated_fraction(result: SimResult, window=None) -> float:
    """Fraction of the control steps in the window with any joint's torque at its limit
    (at the control rate, also when only every N-th step is logged)."""
    m = window_mask(result, window)
    st = _stats(result, m)
    if st is not None:
        return float(np.sum(st["any_saturated"]) / np.sum(st["count"]))
    return float(result.saturated[m].any(axis=1).mean())


def approximation_error_max(result: SimResult, window=None) -> np.ndarray:
    """max |F − F̂| over the window, per joint [N·m] (at the control rate); NaN for a
    controller without an estimate."""
    if not result.has_estimate:
        return np.full(result.n_dof, np.nan)
    m = window_mask(result, window)
    st = _stats(result, m)
    if st is not None:
        return np.nanmax(st["max_abs_f_err"], axis=0)
    return np.nanmax(np.abs(approximation_error(result))[m], axis=0)


def initial_abs_error(result: SimResult) -> np.ndarray:
    """|e(0)| per joint [rad]: the start offset the other errors are measured after."""
    if not len(result):
        raise InputError("initial_abs_error: the run logged no sample")
    return np.abs(result.e[0])
