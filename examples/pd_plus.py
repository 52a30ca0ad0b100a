"""A controller of one's own, as a module the command line imports (README "Your own controller").

    armtrack simulate examples/planar2_load_change.toml --import pd_plus --controller pd_plus --out run

(run from this folder, or with it on PYTHONPATH). Importing the module registers
``pd_plus``; a study's workers import it too, so sweep and tune files may name it.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from armtrack import control


@dataclass(frozen=True, eq=False)
class PDPlus(control.ControllerBase):
    """τ = M̂ ddq_d + Ĝ − K_P e − K_D de (shared gains lam, kd, ks, phi, tau_limit come with the base)."""

    name: ClassVar[str] = "pd_plus"
    kp: float = 2000.0  # K_P [N·m/rad]

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        tau_out[:] = Mh @ ddqd + Gh - self.kp * (q - qd) - self.kd * (dq - dqd)
        self._clip(tau_out)          # at tau_limit
        fhat_out[:] = np.nan         # no estimate of the lumped torque F


# The parameter layout is declared once: params_vector() packs it, the kernel reads its slots.
LAYOUT = control.ParamLayout(control.Scalar("kp"))
KP = LAYOUT.index.kp


@njit(cache=True)  # in a module file the kernel's machine code is cached on disk too
def pd_plus_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    n = q.shape[0]                   # p = [lam, kd, ks, phi, tau_limit (n each), own slots]
    for i in range(n):
        tau = Gh[i] - p[5 * n + KP] * (q[i] - qd[i]) - p[n + i] * (dq[i] - dqd[i])
        for j in range(n):
            tau += Mh[i, j] * ddqd[j]
        tau_out[i] = min(max(tau, -p[4 * n + i]), p[4 * n + i])
        fhat_out[i] = np.nan


control.register(PDPlus, kernel=pd_plus_kernel, layout=LAYOUT)
