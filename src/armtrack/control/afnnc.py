r"""Adaptive fuzzy-neural-network control, ``afnnc`` (docs/method.md §5, paper Eq. 10–20).

Network (four layers).  Input ``x ∈ R^{n1}`` (default ``[q; dq]``, n1 = 2n), rules
b = 1…n2::

    μ_ab = exp(−((x_a − c_ab)/κ_ab)²)                    membership (Eq. 10)
    φ_b  = Π_a μ_ab = exp(ℓ_b),  ℓ_b = −Σ_a z_ab²,  z_ab = (x_a − c_ab)/κ_ab
    L_b  = φ_b / Σ_b' φ_b' = exp(ℓ_b − max ℓ) / Σ_b' exp(ℓ_b' − max ℓ)   (Eq. 11)
    F̂    = Ŵ L,  Ŵ ∈ R^{n × n2}                           (Eq. 12–14)

The max-shift (log-sum-exp) keeps ``L`` well defined even when every φ_b underflows.
Parameters are vectorised a-major as in the paper, ``c = [c_11 … c_1n2, c_21 …]``, i.e.
flat index ``a·n2 + b`` of the ``(n1, n2)`` array.  Analytic derivatives (n2 × N_f)::

    ∂ℓ_b/∂c_ab = 2 z_ab / κ_ab,    ∂ℓ_b/∂κ_ab = 2 z_ab² / κ_ab
    ∂L_j/∂θ_ab = L_j (δ_jb − L_b) ∂ℓ_b/∂θ_ab         (θ = c or κ)

so that ``[(∂L/∂θ)ᵀ v]_ab = L_b (v_b − vᵀL) ∂ℓ_b/∂θ_ab`` with ``v = Ŵᵀ s``.

Control and adaptation (explicit Euler at the control rate, step dt)::

    τ     = M̂ ddq_r + Ĉ dq_r + Ĝ + Ŵ L − K_D s − K_s sat(s/φ)
    dŴ/dt = −Γ_w (σ_s s Lᵀ + ϱ Ŵ)
    dĉ/dt = −Γ_c (σ_s (∂L/∂c)ᵀ Ŵᵀ s + ϱ (ĉ − ĉ(0)))
    dκ/dt = −Γ_κ (σ_s (∂L/∂κ)ᵀ Ŵᵀ s + ϱ (κ̂ − κ̂(0))),   then κ̂ ← max(κ̂, κ_min)

with ``σ_s = adaptation_sign`` (+1; −1 is for verification only) and the optional
σ-modification leakage ``ϱ = leakage`` (default 0; the weights leak towards 0, centres
and widths towards their initial values).

Sign derivation.  Plant ``M ddq + C dq + G + f + d = τ`` and ``s = dq − dq_r`` give
``M ds + C s = τ − M̂ ddq_r − Ĉ dq_r − Ĝ − F`` with the lumped ``F`` of docs/method.md §5, so with
τ above ``M ds + C s = −(F − Ŵ L) − K_D s − u_s``.  Write ``F = W* L* + ε`` and linearise
``W* L* − Ŵ L̂ ≈ W̃ L̂ + Ŵ L_c c̃ + Ŵ L_κ κ̃`` (tildes = ideal − estimate).  For
``V = ½ sᵀ M s + ½ tr(W̃ᵀ Γ_w⁻¹ W̃) + ½ c̃ᵀ Γ_c⁻¹ c̃ + ½ κ̃ᵀ Γ_κ⁻¹ κ̃`` and skew-symmetric
``Ṁ − 2C``: ``dV = −sᵀ K_D s − sᵀu_s − sᵀε − tr(W̃ᵀ(s Lᵀ + Γ_w⁻¹ dŴ)) −
c̃ᵀ(L_cᵀŴᵀs + Γ_c⁻¹ dĉ) − κ̃ᵀ(L_κᵀŴᵀs + Γ_κ⁻¹ dκ̂)``; the bracketed terms vanish exactly
for the laws above (with e = q − q_d and +Ŵ L in τ), leaving ``dV ≤ −sᵀ K_D s +
|s|(|ε| − K_s)``.  Flipping them turns the cancellation into positive feedback.

Defaults (documented; the shared gains are those of every controller):
Λ = 50, K_D = 200, K_s = 2, φ = 0.01, Γ_w = 1e5, Γ_c = Γ_κ = 50, c(0) = ``"b-4"``,
κ(0) = 1, Ŵ(0) = zeros, n2 = 7, κ_min = 0.05, leakage 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import math

from numba import njit

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.control._kernels import _clip, _input, _model_tau, _s_adapt, _sat
from armtrack.control._netutil import (INPUT_MODES, LearningControllerBase, centre_rule,
                                       initial_weights, network_input)
from armtrack._validate import check_int, check_scalar
from armtrack.control.base import lumped_reference, sat
from armtrack.control.registry import Array, ParamLayout, Scalar
from armtrack.errors import InputError

__all__ = ["AFNNC", "LAYOUT", "afnnc_kernel", "fnn_basis", "fnn_basis_jacobians"]


def _logphi(x, c, kappa):
    z = (x[:, None] - c) / kappa
    return z, -np.sum(z * z, axis=0)


def fnn_basis(x, c, kappa) -> np.ndarray:
    """Normalised firing strengths ``L`` (Eq. 11), computed with a max shift.

    Parameters
    ----------
    x : ndarray, shape (n1,)
        Network input.
    c, kappa : ndarray, shape (n1, n2)
        Centres and widths (κ > 0).

    Returns
    -------
    L : ndarray, shape (n2,)
        Non-negative, sums to 1.
    """
    _, lp = _logphi(np.asarray(x, float), np.asarray(c, float), np.asarray(kappa, float))
    w = np.exp(lp - np.max(lp))
    return w / np.sum(w)


def fnn_basis_jacobians(x, c, kappa):
    """``L`` and its analytic Jacobians with respect to centres and widths.

    Parameters
    ----------
    x : ndarray, shape (n1,)
    c, kappa : ndarray, shape (n1, n2)

    Returns
    -------
    L : ndarray, shape (n2,)
    dL_dc : ndarray, shape (n2, n1·n2)
        ``dL_dc[j, a·n2 + b] = ∂L_j / ∂c_ab``.
    dL_dkappa : ndarray, shape (n2, n1·n2)
        ``∂L_j / ∂κ_ab``, same layout.
    """
    x = np.asarray(x, float)
    c = np.asarray(c, float)
    kappa = np.asarray(kappa, float)
    n1, n2 = c.shape
    z, lp = _logphi(x, c, kappa)
    w = np.exp(lp - np.max(lp))
    L = w / np.sum(w)
    gc = 2.0 * z / kappa            # ∂ℓ_b/∂c_ab, (n1, n2)
    gk = 2.0 * z * z / kappa        # ∂ℓ_b/∂κ_ab
    P = L[:, None] * (np.eye(n2) - L[None, :])   # P[j, b] = L_j (δ_jb − L_b)
    dL_dc = (P[:, None, :] * gc[None, :, :]).reshape(n2, n1 * n2)
    dL_dk = (P[:, None, :] * gk[None, :, :]).reshape(n2, n1 * n2)
    return L, dL_dc, dL_dk


@dataclass(frozen=True, eq=False)
class AFNNC(LearningControllerBase):
    """Adaptive fuzzy neural network controller (see module docstring for the laws).

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        Shared gains, see :class:`~armtrack.control.base.ControllerBase`.
    n2 : int
        Number of rules / membership functions per input. Default 7.
    inputs : {"q_dq", "e_de", "s"}
        Network input: ``[q; dq]`` (default, n1 = 2n), ``[e; de]`` (n1 = 2n) or ``s`` (n1 = n).
    gamma_w : float
        Γ_w > 0, weight adaptation gain. Default 1e5.
    gamma_c, gamma_kappa : float
        Γ_c, Γ_κ ≥ 0, centre and width adaptation gains. Default 50.
    c_init : {"2b-8", "b-4", "0.5b-2"}
        Rule for ``c_ab(0)``, b = 1…n2, the same for every input a (paper Table 2).
    kappa_init : float
        κ_ab(0) > 0 (≥ ``kappa_min``). Default 1.
    w_init : {"zeros", "tens", "random"}
        Ŵ(0): all 0, all 10, or uniform [0, 10] drawn from ``seed``.
    seed : int
        Seed for ``w_init="random"``. Default 0.
    kappa_min : float
        Projection bound κ̂ ≥ κ_min > 0. Default 0.05.
    leakage : float
        σ-modification ϱ ≥ 0. Default 0 (off).
    adaptation_sign : float
        Verification only: −1 flips every adaptive law (destabilising). Default +1.
    """

    name: ClassVar[str] = "afnnc"
    n2: int = 7
    gamma_c: float = 50.0
    gamma_kappa: float = 50.0
    kappa_init: float = 1.0
    kappa_min: float = 0.05

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("n2", check_int(self.n2, "n2", ge=1))
        self._set("gamma_c", check_scalar(self.gamma_c, "gamma_c", ge=0.0))
        self._set("gamma_kappa", check_scalar(self.gamma_kappa, "gamma_kappa", ge=0.0))
        self._set("kappa_min", check_scalar(self.kappa_min, "kappa_min", gt=0.0))
        k0 = check_scalar(self.kappa_init, "kappa_init", gt=0.0)
        if k0 < self.kappa_min:
            raise InputError(f"kappa_init: must be >= kappa_min = {self.kappa_min:g}, "
                             f"got {self.kappa_init!r}")
        self._set("kappa_init", k0)

    # --- sizes and packing ------------------------------------------------------------

    @property
    def n_f(self) -> int:
        """Number of centres (= widths), ``N_f = n1·n2``."""
        return self.n1 * self.n2

    @property
    def n_state(self) -> int:
        return self.n_dof * self.n2 + 2 * self.n_f

    def initial_centres(self) -> np.ndarray:
        """ĉ(0), shape (n1, n2)."""
        return np.tile(centre_rule(self.c_init, self.n2), (self.n1, 1))

    def initial_widths(self) -> np.ndarray:
        """κ̂(0), shape (n1, n2)."""
        return np.full((self.n1, self.n2), self.kappa_init)

    def init_state(self) -> np.ndarray:
        """Fresh ``[Ŵ (n·n2, row-major), ĉ (N_f), κ̂ (N_f)]``, float64."""
        w0 = initial_weights(self.w_init, self.n_dof, self.n2, self.seed)
        return np.concatenate([w0.ravel(), self.initial_centres().ravel(),
                               self.initial_widths().ravel()]).astype(np.float64)

    def unpack(self, state: np.ndarray):
        """Views ``(Ŵ (n, n2), ĉ (n1, n2), κ̂ (n1, n2))`` into ``state``."""
        n, n1, n2 = self.n_dof, self.n1, self.n2
        nw = n * n2
        return (state[:nw].reshape(n, n2), state[nw:nw + n1 * n2].reshape(n1, n2),
                state[nw + n1 * n2:].reshape(n1, n2))

    # --- reference implementation -----------------------------------------------------

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        W, c, k = self.unpack(state)
        dq_r, ddq_r, s = lumped_reference(self.lam, q, dq, qd, dqd, ddqd)
        x = network_input(self.inputs, self.lam, q, dq, qd, dqd)
        z, lp = _logphi(x, c, k)
        w = np.exp(lp - np.max(lp))
        L = w / np.sum(w)
        fhat = W @ L
        tau_out[:] = (Mh @ ddq_r + Ch @ dq_r + Gh + fhat - self.kd * s
                      - self.ks * sat(s / self.phi))
        fhat_out[:] = fhat
        s = np.where(self._clip(tau_out), s, 0.0)  # no adaptation on clipped joints
        # adaptation (all right-hand sides from the old parameters)
        sg, rho = self.adaptation_sign, self.leakage
        v = W.T @ s
        r = L * (v - v @ L)                    # (n2,)
        dc = 2.0 * z / k * r[None, :]          # (∂L/∂c)ᵀ Ŵᵀ s as (n1, n2)
        dk = 2.0 * z * z / k * r[None, :]      # (∂L/∂κ)ᵀ Ŵᵀ s
        c0, k0 = self.initial_centres(), self.initial_widths()
        c_new = c - dt * self.gamma_c * (sg * dc + rho * (c - c0))
        k_new = k - dt * self.gamma_kappa * (sg * dk + rho * (k - k0))
        W_new = W - dt * self.gamma_w * (sg * np.outer(s, L) + rho * W)
        W[...] = W_new
        c[...] = c_new
        k[...] = np.where(k_new > self.kappa_min, k_new, self.kappa_min)


#: AFNNC's own parameters.
LAYOUT = ParamLayout(
    Scalar("n2"), Scalar("n1"), Scalar("mode", lambda c: INPUT_MODES[c.inputs]), Scalar("gamma_w"),
    Scalar("gamma_c"), Scalar("gamma_kappa"), Scalar("kappa_min"), Scalar("leakage"), Scalar("adaptation_sign"),
    Array("c0", lambda c: c.initial_centres()), Array("kappa0", lambda c: c.initial_widths()),
)
_I = LAYOUT.index


# afnnc_kernel's steps: compiled helpers called from the kernel only (no Python wrapper)
_STEP = dict(cache=True, error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True)


@njit(**_STEP)
def _firing_strengths(x, state, oc, ok, n1, n2, L, Z):
    """Normalised firing strengths ``L`` (n2) of the rules, max-shifted (log-sum-exp), and
    the ``z_ab`` of the current centres and widths in ``Z`` (n1·n2)."""
    mx = -np.inf
    for b in range(n2):
        acc = 0.0
        for a in range(n1):
            k = a * n2 + b
            z = (x[a] - state[oc + k]) / state[ok + k]
            Z[k] = z
            acc -= z * z
        L[b] = acc
        if acc > mx:
            mx = acc
    tot = 0.0
    for b in range(n2):
        L[b] = math.exp(L[b] - mx)
        tot += L[b]
    for b in range(n2):
        L[b] /= tot


@njit(**_STEP)
def _adapt(dt, n, n1, n2, p, o, state, L, Z, sa, vl):
    """The adaptation of Ŵ, ĉ and κ̂ (paper Eq. 18–20), one rule (column b) at a time;
    column b's update only uses column b's old parameters and the scalars computed before."""
    gw = p[o + _I.gamma_w]
    gc = p[o + _I.gamma_c]
    gk = p[o + _I.gamma_kappa]
    kmin = p[o + _I.kappa_min]
    leak = p[o + _I.leakage]
    sgn = p[o + _I.adaptation_sign]
    oc0 = int(p[o + _I.c0])
    ok0 = int(p[o + _I.kappa0])
    oc = n * n2           # state offset of c
    ok = oc + n1 * n2     # state offset of kappa
    for b in range(n2):
        lb = L[b]
        vb = 0.0
        for i in range(n):
            vb += state[i * n2 + b] * sa[i]
        r = lb * (vb - vl)
        for a in range(n1):
            k = a * n2 + b
            ck = state[oc + k]
            kk = state[ok + k]
            z = Z[k]  # = (x[a] - ck) / kk: column b is not yet updated
            gcv = 2.0 * z / kk * r          # [(∂L/∂c)ᵀ Ŵᵀ s]_k
            gkv = 2.0 * z * z / kk * r      # [(∂L/∂κ)ᵀ Ŵᵀ s]_k
            state[oc + k] = ck - dt * gc * (sgn * gcv + leak * (ck - p[oc0 + k]))
            kn = kk - dt * gk * (sgn * gkv + leak * (kk - p[ok0 + k]))
            state[ok + k] = kn if kn > kmin else kmin
        for i in range(n):
            k = i * n2 + b
            state[k] -= dt * gw * (sgn * sa[i] * lb + leak * state[k])


@njit(cache=True, error_model="numpy")
def afnnc_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """Adaptive fuzzy-neural-network control (docs/method.md §5, paper Eq. 10–20); see ``afnnc.py``.

    Own params (``LAYOUT``): n2, n1, input mode, Γ_w, Γ_c, Γ_κ, κ_min, σ, sign, c0 (N_f),
    κ0 (N_f).  State: ``[Ŵ (n × n2 row-major), ĉ (N_f), κ̂ (N_f)]`` with the fuzzy
    index ``a·n2 + b`` (input a, rule b), ``N_f = n1·n2``.
    """
    n = q.shape[0]
    o = 5 * n
    n2 = int(p[o + _I.n2])
    n1 = int(p[o + _I.n1])
    mode = int(p[o + _I.mode])
    nf = n1 * n2
    oc = n * n2           # state offset of c
    ok = oc + nf          # state offset of kappa
    # Scratch (small arrays per call): computing x, z and L once instead of once per use
    # beats the allocation-free form, which recomputed them (benchmarks/bench_kernels.py).
    x = np.empty(n1)
    for a in range(n1):
        x[a] = _input(mode, a, n, p, q, dq, qd, dqd)
    L = np.empty(n2)
    Z = np.empty(nf)  # z_ab of the old centres and widths, again in the adaptation
    _firing_strengths(x, state, oc, ok, n1, n2, L, Z)
    # --- F̂ = Ŵ L ----------------------------------------------------------------------
    for i in range(n):
        acc = 0.0
        for b in range(n2):
            acc += state[i * n2 + b] * L[b]
        fhat_out[i] = acc
    # --- torque ---------------------------------------------------------------------
    _model_tau(n, p, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, tau_out)
    for i in range(n):
        s = (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
        tau_out[i] += fhat_out[i] - p[n + i] * s - p[2 * n + i] * _sat(s / p[3 * n + i])
    _clip(n, p, tau_out)
    # s of the adaptive laws is 0 on clipped joints (anti-windup, see base.py)
    sa = np.empty(n)
    vl = 0.0
    for i in range(n):
        sa[i] = _s_adapt(i, n, p, q, dq, qd, dqd, tau_out)
        vl += sa[i] * fhat_out[i]
    _adapt(dt, n, n1, n2, p, o, state, L, Z, sa, vl)
