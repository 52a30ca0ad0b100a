r"""Nonsingular terminal sliding mode with a fixed-time reaching law (``ntsm``).

Surface (Feng, Yu & Man, Automatica 38, 2002), per joint, ``γ = p/q`` with ``p, q`` odd
positive integers and ``1 < γ < 2``, and ``β = Λ`` (the shared gain, so that for γ → 1
the surface becomes the linear ``s`` of the other controllers)::

    σ   = e + (1/Λ) sig(de)^γ                      [rad]
    s_n = Λ σ = Λ e + sig(de)^γ                    (used below; ≈ s for γ → 1)

Derivation.  With the nominal plant ``M̂ ddq + Ĉ dq + Ĝ = τ`` and ``D = diag(γ|de_i|^(γ−1))
≥ 0``, ``ds_n = Λ de + D dde``.  Choosing the commanded acceleration

    a = ddq_d − (Λ/γ) sig(de)^(2−γ) − k1 sig(s_n)^a1 − k2 sig(s_n)^a2

gives ``D (a − ddq_d) = −Λ de − D R(s_n)`` (because ``|de|^(γ−1) |de|^(2−γ) = |de|``), so
``ds_n = −D R(s_n)`` with the Polyakov (2012) fixed-time reaching term
``R(s) = k1 sig(s)^a1 + k2 sig(s)^a2``, ``0 < a1 < 1 < a2``; with ``V = ½ s_nᵀ s_n``,
``dV = −Σ_i D_ii s_i R_i(s_i) ≤ 0``.  Both exponents ``2 − γ`` and ``γ − 1`` are in (0, 1),
so no negative power of ``|de|`` appears: the law is nonsingular, also at ``de = 0``
(where ``D = 0`` only instantaneously, as in Feng et al.).  Off the surface, the
reaching is fixed-time with bound ``1/(k1(1−a1)) + 1/(k2(a2−1))`` in the time scale
``dϑ = D dt``.  The torque is the nominal inverse dynamics of ``a`` plus the shared
torque-level terms (same K_D, K_s, φ as every other controller, acting on ``s_n``)::

    τ = M̂ a + Ĉ dq + Ĝ − K_D s_n − K_s sat(s_n / φ)

Discrete-time smoothing.  ``sig(x)^a`` with ``a < 1`` has infinite slope at 0 and makes
a 1 ms loop chatter; every fractional power with exponent ≤ 1 of a signal that crosses
zero is therefore replaced by :func:`~armtrack.control.base.smooth_sig` with the
boundary layer φ: ``sig(x)^a`` for ``|x| ≥ φ`` and the linear ``φ^(a−1) x`` inside
(continuous, odd, Lipschitz).  This is applied to ``sig(de)^(2−γ)`` and to both reaching
powers (for ``a2 > 1`` the linear part is a harmless stiffening near 0).  The surface
itself uses the exact ``sig(de)^γ`` (γ > 1, already C¹).  Powers are only ever taken of
``|x|``; the sign is restored with ``copysign``.

Defaults: ``p = 5, q = 3`` (γ = 5/3), ``k1 = k2 = 10`` [rad/s² per unit], ``a1 = 0.5``,
``a2 = 1.5`` (fixed-time bound 0.4 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import math

from numba import njit

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.control._kernels import _clip, _fill_nan, _sat, _smooth_sig
from armtrack._validate import check_int, check_scalar
from armtrack.control.base import ControllerBase, sat, sig, smooth_sig
from armtrack.control.registry import ParamLayout, Scalar
from armtrack.errors import InputError

__all__ = ["NTSM", "LAYOUT", "ntsm_kernel"]


@dataclass(frozen=True, eq=False)
class NTSM(ControllerBase):
    """Nonsingular terminal sliding mode controller (see module docstring for the law).

    Parameters
    ----------
    n_dof, lam, kd, ks, phi
        Shared gains, see :class:`~armtrack.control.base.ControllerBase`; Λ also plays
        the role of β in the surface.
    p, q : int
        Odd positive integers with ``1 < p/q < 2``. Default 5, 3.
    k1, k2 : float
        Reaching gains ≥ 0 [rad/s²]. Default 10, 10.
    a1, a2 : float
        Reaching exponents, ``0 < a1 < 1 < a2``. Default 0.5, 1.5.
    """

    name: ClassVar[str] = "ntsm"
    p: int = 5
    q: int = 3
    k1: float = 10.0
    k2: float = 10.0
    a1: float = 0.5
    a2: float = 1.5

    def __post_init__(self) -> None:
        super().__post_init__()
        pp = check_int(self.p, "p", ge=1)
        qq = check_int(self.q, "q", ge=1)
        if pp % 2 == 0:
            raise InputError(f"p: must be an odd positive integer, got {self.p!r}")
        if qq % 2 == 0:
            raise InputError(f"q: must be an odd positive integer, got {self.q!r}")
        if not 1.0 < pp / qq < 2.0:
            raise InputError(f"p/q: must satisfy 1 < p/q < 2, got p={pp}, q={qq} "
                             f"(p/q = {pp / qq:g})")
        self._set("p", pp)
        self._set("q", qq)
        self._set("k1", check_scalar(self.k1, "k1", ge=0.0))
        self._set("k2", check_scalar(self.k2, "k2", ge=0.0))
        a1 = check_scalar(self.a1, "a1", gt=0.0)
        if not a1 < 1.0:
            raise InputError(f"a1: must satisfy 0 < a1 < 1, got {self.a1!r}")
        a2 = check_scalar(self.a2, "a2", gt=1.0)
        self._set("a1", a1)
        self._set("a2", a2)

    @property
    def gamma(self) -> float:
        """Surface exponent γ = p/q."""
        return self.p / self.q

    def surface(self, q, dq, qd, dqd) -> np.ndarray:
        """``s_n = Λ e + sig(de)^γ`` [rad/s-like], shape (n,)."""
        return self.lam * (q - qd) + sig(dq - dqd, self.gamma)

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        g = self.gamma
        de = dq - dqd
        sn = self.surface(q, dq, qd, dqd)
        acc = (ddqd - (self.lam / g) * smooth_sig(de, 2.0 - g, self.phi)
               - self.k1 * smooth_sig(sn, self.a1, self.phi)
               - self.k2 * smooth_sig(sn, self.a2, self.phi))
        tau_out[:] = (Mh @ acc + Ch @ dq + Gh - self.kd * sn
                      - self.ks * sat(sn / self.phi))
        self._clip(tau_out)
        fhat_out[:] = np.nan


#: NTSM's own parameters.
LAYOUT = ParamLayout(Scalar("gamma"), Scalar("k1"), Scalar("k2"), Scalar("a1"), Scalar("a2"))
_I = LAYOUT.index


@njit(cache=True)
def ntsm_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    """Nonsingular terminal sliding mode with fixed-time reaching (see ``ntsm.py``).

    Own params: γ = p/q, k1, k2, a1, a2 (``LAYOUT``).
    """
    n = q.shape[0]
    o = 5 * n
    g = p[o + _I.gamma]
    k1 = p[o + _I.k1]
    k2 = p[o + _I.k2]
    a1 = p[o + _I.a1]
    a2 = p[o + _I.a2]
    for i in range(n):
        acc = Gh[i]
        for j in range(n):
            lj = p[j]
            wj = p[3 * n + j]
            ej = q[j] - qd[j]
            dej = dq[j] - dqd[j]
            sj = lj * ej + math.copysign(abs(dej) ** g, dej)
            aj = (ddqd[j] - (lj / g) * _smooth_sig(dej, 2.0 - g, wj)
                  - k1 * _smooth_sig(sj, a1, wj) - k2 * _smooth_sig(sj, a2, wj))
            acc += Mh[i, j] * aj + Ch[i, j] * dq[j]
        ei = q[i] - qd[i]
        dei = dq[i] - dqd[i]
        si = p[i] * ei + math.copysign(abs(dei) ** g, dei)
        tau_out[i] = acc - p[n + i] * si - p[2 * n + i] * _sat(si / p[3 * n + i])
    _clip(n, p, tau_out)
    _fill_nan(fhat_out)
