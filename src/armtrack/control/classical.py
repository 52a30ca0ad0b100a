"""Non-learning baselines: ``pd``, ``ctc``, ``smc`` (docs/method.md §5)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.control._kernels import _clip, _fill_nan, _model_tau, _sat
from armtrack._validate import check_vector
from armtrack.control.base import ControllerBase, lumped_reference, sat
from armtrack.control.registry import Array, ParamLayout

__all__ = ["PD", "CTC", "SMC", "PD_LAYOUT", "pd_kernel", "ctc_kernel", "smc_kernel"]


@dataclass(frozen=True, eq=False)
class PD(ControllerBase):
    """PD with nominal gravity compensation: ``τ = Ĝ − K_P e − K_D de``.

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        See :class:`~armtrack.control.base.ControllerBase` (``ks``, ``phi`` unused).
    kp : float or array_like, shape (n,), optional
        K_P ≥ 0 [N·m/rad].  Default ``None`` means ``Λ·K_D``, so that
        ``−K_P e − K_D de = −K_D s``: the same feedback as ``ctc`` without the model.
    """

    name: ClassVar[str] = "pd"
    gains_used: ClassVar[tuple[str, ...]] = ("lam", "kd")  # K_P = Λ·K_D by default; no K_s, φ
    kp: Any = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.kp is not None:
            self._set("kp", check_vector(self.kp, "kp", self.n_dof, ge=0.0))

    @property
    def kp_gain(self) -> np.ndarray:
        """Effective K_P, shape (n,): ``kp`` if given, else ``Λ·K_D``."""
        return self.lam * self.kd if self.kp is None else self.kp

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        tau_out[:] = Gh - self.kp_gain * (q - qd) - self.kd * (dq - dqd)
        self._clip(tau_out)
        fhat_out[:] = np.nan


@dataclass(frozen=True, eq=False)
class CTC(ControllerBase):
    """Computed torque (Slotine–Li form): ``τ = M̂ ddq_r + Ĉ dq_r + Ĝ − K_D s``.

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        See :class:`~armtrack.control.base.ControllerBase` (``ks``, ``phi`` unused).
    """

    name: ClassVar[str] = "ctc"
    gains_used: ClassVar[tuple[str, ...]] = ("lam", "kd")

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        dq_r, ddq_r, s = lumped_reference(self.lam, q, dq, qd, dqd, ddqd)
        tau_out[:] = Mh @ ddq_r + Ch @ dq_r + Gh - self.kd * s
        self._clip(tau_out)
        fhat_out[:] = np.nan


@dataclass(frozen=True, eq=False)
class SMC(ControllerBase):
    """Boundary-layer sliding mode with nominal model (the paper's MAC row).

    ``τ = M̂ ddq_r + Ĉ dq_r + Ĝ − K_D s − K_s sat(s/φ)``.

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        See :class:`~armtrack.control.base.ControllerBase`.
    """

    name: ClassVar[str] = "smc"

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        dq_r, ddq_r, s = lumped_reference(self.lam, q, dq, qd, dqd, ddqd)
        tau_out[:] = Mh @ ddq_r + Ch @ dq_r + Gh - self.kd * s - self.ks * sat(s / self.phi)
        self._clip(tau_out)
        fhat_out[:] = np.nan


#: PD's own parameters: K_P (n,).
PD_LAYOUT = ParamLayout(Array("kp", lambda c: c.kp_gain))
_PD = PD_LAYOUT.index


@njit(cache=True)
def pd_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """τ = Ĝ − K_P e − K_D de (own parameter: K_P, see ``PD_LAYOUT``)."""
    n = q.shape[0]
    okp = int(p[5 * n + _PD.kp])
    for i in range(n):
        tau_out[i] = Gh[i] - p[okp + i] * (q[i] - qd[i]) - p[n + i] * (dq[i] - dqd[i])
    _clip(n, p, tau_out)
    _fill_nan(fhat_out)


@njit(cache=True)
def ctc_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """τ = M̂ ddq_r + Ĉ dq_r + Ĝ − K_D s.   No own params."""
    n = q.shape[0]
    _model_tau(n, p, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, tau_out)
    for i in range(n):
        s = (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
        tau_out[i] -= p[n + i] * s
    _clip(n, p, tau_out)
    _fill_nan(fhat_out)


@njit(cache=True)
def smc_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """τ = M̂ ddq_r + Ĉ dq_r + Ĝ − K_D s − K_s sat(s/φ).   No own params."""
    n = q.shape[0]
    _model_tau(n, p, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, tau_out)
    for i in range(n):
        s = (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
        tau_out[i] -= p[n + i] * s + p[2 * n + i] * _sat(s / p[3 * n + i])
    _clip(n, p, tau_out)
    _fill_nan(fhat_out)
