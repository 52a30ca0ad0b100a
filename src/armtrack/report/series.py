"""What the figures draw, computed with numpy alone (no matplotlib).

:mod:`armtrack.report.figures` (matplotlib) and the interactive pages draw from these: a
run reduced to the little a figure needs, once, whatever draws it.
"""

from __future__ import annotations

import math

import numpy as np

from armtrack.sim.result import RunStatus

__all__ = ["MAX_POINTS", "E_FLOOR_RAD", "envelope_max", "envelope_min_max", "event_labels", "event_marks",
           "tracking_series"]

#: Most points drawn per curve; longer logs are drawn as their envelope over bins.
MAX_POINTS = 4000
#: |e| below this is drawn at it (a log axis cannot show 0) [rad]
E_FLOOR_RAD = 1e-12


def _bins(n_samples: int, max_bins: int = MAX_POINTS) -> int:
    """Samples per bin so that at most ``max_bins`` bins remain."""
    return max(1, math.ceil(n_samples / max_bins))


def _binned(y: np.ndarray, b: int) -> np.ndarray:
    """``y`` cut into bins of ``b`` samples, ``(bins, b, ...)``; the last bin is padded with
    the last sample, which changes neither its min nor its max."""
    pad = (-len(y)) % b
    yy = np.concatenate([y, np.repeat(y[-1:], pad, axis=0)]) if pad else y
    return yy.reshape((-1, b) + y.shape[1:])


def envelope_max(t: np.ndarray, y: np.ndarray, *, max_bins: int = MAX_POINTS):
    """``(t_bin, max y per bin)`` for a long log (at most ``max_bins`` bins of equal count,
    first time of each bin), or ``(t, y)`` unchanged when short. ``y`` is ``(k,)`` or ``(k, n)``."""
    b = _bins(len(t), max_bins)
    if b == 1:
        return t, y
    return t[::b], _binned(y, b).max(axis=1)


def envelope_min_max(t: np.ndarray, y: np.ndarray, *, max_bins: int = MAX_POINTS):
    """The min and the max of each bin, interleaved, as one curve (a drawn band); at most
    ``max_bins`` bins (``2 max_bins`` points)."""
    b = _bins(len(t), max_bins)
    if b == 1:
        return t, y
    yy, tb = _binned(y, b), t[::b]
    out = np.empty((2 * len(tb),) + y.shape[1:])
    out[0::2], out[1::2] = yy.min(axis=1), yy.max(axis=1)
    return np.repeat(tb, 2), out


def _fmt(v) -> str:
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return f"{v:.3g}"


_EVENT_TEXT = {
    "payload_mass_kg": ("payload", " kg"),
    "friction_coefficient": ("friction k_f", ""),
    "coulomb_scale": ("Coulomb ×", ""),
    "viscous_scale": ("viscous ×", ""),
    "disturbance_scale": ("disturbance ×", ""),
    "disturbance_step_nm": ("step d", " N·m"),
}


def event_labels(events, initial: dict | None = None) -> list[str]:
    """One label per event saying what changed: ``"payload 2→3 kg"``.

    ``events`` are ``{"time_s", "kind", "value"}`` dicts in firing order; ``initial`` the
    plant's values before the first event (``SimResult.info["plant_initial"]``); without
    it a label gives the new value only (``"payload → 3 kg"``).
    """
    state = dict(initial or {})
    out = []
    for ev in sorted(events, key=lambda e: e["time_s"]):
        kind, new = ev["kind"], ev["value"]
        name, unit = _EVENT_TEXT.get(kind, (kind, ""))
        old = state.get(kind)
        if isinstance(new, (int, float)) and isinstance(old, (list, tuple)):
            new = [new] * len(old)
        sep = "" if name.endswith("×") else " "
        out.append(f"{name}{sep}{'' if old is None else _fmt(old)}→{_fmt(new)}{unit}")
        state[kind] = new
    return out


def _abs_e(result):
    return np.maximum(np.abs(result.e), E_FLOOR_RAD)


def _status_note(result) -> str:
    return "" if result.status == RunStatus.OK else f" [{result.status}]"


def event_marks(result) -> tuple[list[dict], list[str]]:
    """``result``'s events in time order and their labels (:func:`event_labels`)."""
    return (sorted(result.events, key=lambda e: e["time_s"]),
            event_labels(result.events, result.info.get("plant_initial")))


def tracking_series(result, *, scenario: str = "") -> dict:
    """Everything :func:`armtrack.report.figures.plot_tracking` draws of ``result``: the
    envelopes of |e| and τ (at most :data:`MAX_POINTS` bins each), the joints' names, the
    events with their labels and the title. Small (a few hundred kB) whatever the run's length."""
    n = result.n_dof
    te, ae = envelope_max(result.t, _abs_e(result))
    tt, tau = envelope_min_max(result.t, result.tau)
    names = [result.joint_names[j] if len(result.joint_names) == n else f"joint {j + 1}" for j in range(n)]
    head = f"{scenario}: " if scenario else ""
    stopped = "" if result.completed else ", stopped early"
    events, labels = event_marks(result)
    return {
        "n": n, "te": te, "ae": ae, "tt": tt, "tau": tau, "joint_names": names,
        "events": events, "event_labels": labels,
        "title": f"{head}{result.controller} on {n} joints{_status_note(result)}{stopped}",
    }
