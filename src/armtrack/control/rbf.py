r"""Gaussian RBF-network adaptive control, ``rbf`` (docs/method.md §5).

::

    h_j   = exp(−‖x − c_j‖² / (2 b_j²)),   j = 1…m   (fixed centres c_j ∈ R^{n1}, widths b_j)
    F̂     = Ŵ h,  Ŵ ∈ R^{n × m}
    τ     = M̂ ddq_r + Ĉ dq_r + Ĝ + Ŵ h − K_D s − K_s sat(s/φ)
    dŴ/dt = −Γ_w (σ_s s hᵀ + ϱ Ŵ)                      (explicit Euler, step dt)

The sign follows from ``V = ½ sᵀ M s + ½ tr(W̃ᵀ Γ_w⁻¹ W̃)`` exactly as for ``afnnc``
(see :mod:`armtrack.control.afnnc`).  ``σ_s = adaptation_sign`` (+1; −1 verification
only), ``ϱ = leakage`` (σ-modification, default 0).

Centres: node j gets the scalar ``c_j`` of the rule ``c_init`` (as the AFNNC rules,
default ``"b-4"``: −3, −2, …, 3 for m = 7) in every input component.  Default input
``x = [q; dq]``, m = 7 nodes, width b = 1, Γ_w = 1e5, Ŵ(0) = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

import math

from numba import njit

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.control._kernels import _clip, _input, _s_adapt, _sat, _model_tau
from armtrack.control._netutil import (INPUT_MODES, LearningControllerBase, centre_rule,
                                       initial_weights, network_input)
from armtrack._validate import check_int, check_vector
from armtrack.control.base import lumped_reference, sat
from armtrack.control.registry import Array, ParamLayout, Scalar

__all__ = ["RBF", "LAYOUT", "rbf_kernel"]


@dataclass(frozen=True, eq=False)
class RBF(LearningControllerBase):
    """Adaptive Gaussian RBF network controller with fixed centres and widths.

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        Shared gains, see :class:`~armtrack.control.base.ControllerBase`.
    n_nodes : int
        Number of hidden nodes m ≥ 1. Default 7.
    inputs : {"q_dq", "e_de", "s"}
        Network input (default ``[q; dq]``).
    c_init : {"2b-8", "b-4", "0.5b-2"}
        Centre rule in the node index (same value for every input component).
    width : float or array_like, shape (m,)
        Widths b_j > 0 (same units as x). Default 1.
    gamma_w : float
        Γ_w > 0. Default 1e5.
    w_init : {"zeros", "tens", "random"}
        Ŵ(0); ``"random"`` is uniform [0, 10] from ``seed``.
    seed : int
        Default 0.
    leakage : float
        σ-modification ϱ ≥ 0. Default 0.
    adaptation_sign : float
        Verification only: −1 flips the adaptive law. Default +1.
    """

    name: ClassVar[str] = "rbf"
    n_nodes: int = 7
    width: Any = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        m = check_int(self.n_nodes, "n_nodes", ge=1)
        self._set("n_nodes", m)
        self._set("width", check_vector(self.width, "width", m, gt=0.0, per_joint=False))

    @property
    def n_state(self) -> int:
        return self.n_dof * self.n_nodes

    def centres(self) -> np.ndarray:
        """Centres, shape (m, n1); row j is c_j."""
        return np.repeat(centre_rule(self.c_init, self.n_nodes)[:, None], self.n1, axis=1)

    def init_state(self) -> np.ndarray:
        """Fresh Ŵ (n·m, row-major), float64."""
        return initial_weights(self.w_init, self.n_dof, self.n_nodes,
                               self.seed).ravel().astype(np.float64)

    def basis(self, x) -> np.ndarray:
        """``h(x)``, shape (m,)."""
        d2 = np.sum((np.asarray(x, float)[None, :] - self.centres()) ** 2, axis=1)
        return np.exp(-d2 / (2.0 * self.width * self.width))

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        W = state.reshape(self.n_dof, self.n_nodes)
        dq_r, ddq_r, s = lumped_reference(self.lam, q, dq, qd, dqd, ddqd)
        h = self.basis(network_input(self.inputs, self.lam, q, dq, qd, dqd))
        fhat = W @ h
        tau_out[:] = (Mh @ ddq_r + Ch @ dq_r + Gh + fhat - self.kd * s
                      - self.ks * sat(s / self.phi))
        fhat_out[:] = fhat
        s = np.where(self._clip(tau_out), s, 0.0)  # no adaptation on clipped joints
        W[...] = W - dt * self.gamma_w * (self.adaptation_sign * np.outer(s, h)
                                          + self.leakage * W)


#: RBF's own parameters.
LAYOUT = ParamLayout(
    Scalar("n_nodes"), Scalar("n1"), Scalar("mode", lambda c: INPUT_MODES[c.inputs]), Scalar("gamma_w"),
    Scalar("leakage"), Scalar("adaptation_sign"), Array("centres", lambda c: c.centres()), Array("width"),
)
_I = LAYOUT.index


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)  # see control/_kernels.py _HELPER
def _rbf_h(j, n, n1, mode, p, oc, ow, q, dq, qd, dqd):
    d2 = 0.0
    base = oc + j * n1
    for a in range(n1):
        d = _input(mode, a, n, p, q, dq, qd, dqd) - p[base + a]
        d2 += d * d
    b = p[ow + j]
    return math.exp(-d2 / (2.0 * b * b))


@njit(cache=True)
def rbf_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """RBF-network compensation; see ``rbf.py``.

    Own params (``LAYOUT``): m, n1, input mode, Γ_w, σ, sign, centres (m·n1, row j =
    c_j), widths (m).  State: Ŵ (n × m, row-major).
    """
    n = q.shape[0]
    o = 5 * n
    m = int(p[o + _I.n_nodes])
    n1 = int(p[o + _I.n1])
    mode = int(p[o + _I.mode])
    gw = p[o + _I.gamma_w]
    leak = p[o + _I.leakage]
    sgn = p[o + _I.adaptation_sign]
    oc = int(p[o + _I.centres])
    ow = int(p[o + _I.width])
    # h computed once into a small scratch array (cheaper than recomputing it below)
    hv = np.empty(m)
    for i in range(n):
        fhat_out[i] = 0.0
    for j in range(m):
        h = _rbf_h(j, n, n1, mode, p, oc, ow, q, dq, qd, dqd)
        hv[j] = h
        for i in range(n):
            fhat_out[i] += state[i * m + j] * h
    _model_tau(n, p, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, tau_out)
    for i in range(n):
        s = (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
        tau_out[i] += fhat_out[i] - p[n + i] * s - p[2 * n + i] * _sat(s / p[3 * n + i])
    _clip(n, p, tau_out)
    # adaptation: dW/dt = -Γ_w (sign s hᵀ + σ W), frozen on clipped joints
    for j in range(m):
        h = hv[j]
        for i in range(n):
            s = _s_adapt(i, n, p, q, dq, qd, dqd, tau_out)
            k = i * m + j
            state[k] -= dt * gw * (sgn * s * h + leak * state[k])
