"""A tiny 2-DoF plant integrated in the test (no simulator needed)."""

from __future__ import annotations

import numpy as np

M_PLANT = np.diag([2.0, 1.0])
M_INV = np.linalg.inv(M_PLANT)


def f_true(q, dq, t):
    """Friction-like lumped unknown torque [N·m] (Coulomb + viscous + gravity-like + d(t))."""
    return np.array([
        4.0 * np.tanh(dq[0] / 0.02) + 2.0 * dq[0] + 3.0 * np.cos(q[0]) + 0.5 * np.sin(2 * t),
        2.5 * np.tanh(dq[1] / 0.02) + 1.2 * dq[1] + 1.5 * np.sin(q[0] + q[1])
        + 0.3 * np.cos(2 * t),
    ])


def reference(t):
    qd = np.array([0.5 * np.sin(2 * t), 0.3 * np.sin(3 * t)])
    dqd = np.array([1.0 * np.cos(2 * t), 0.9 * np.cos(3 * t)])
    ddqd = np.array([-2.0 * np.sin(2 * t), -2.7 * np.sin(3 * t)])
    return qd, dqd, ddqd


def closed_loop(ctrl, T=3.0, dt=1e-3):
    """Plant ``M ddq = τ − F_true`` (RK4, ZOH torque), nominal M̂ = M, Ĉ = 0, Ĝ = 0.

    Returns ``(E, ok)``: the error history (n_steps, 2) and False if the run diverged.
    """
    q = np.array([0.05, -0.05])
    dq = np.zeros(2)
    state = ctrl.init_state()
    tau = np.zeros(2)
    fhat = np.zeros(2)
    Z = np.zeros((2, 2))
    z = np.zeros(2)
    N = int(round(T / dt))
    E = np.full((N, 2), np.nan)

    def acc(t, q, dq):
        return M_INV @ (tau - f_true(q, dq, t))

    with np.errstate(all="ignore"):
        for k in range(N):
            t = k * dt
            qd, dqd, ddqd = reference(t)
            ctrl.step(t, dt, q, dq, qd, dqd, ddqd, M_PLANT, Z, z, state, tau, fhat)
            E[k] = q - qd
            a1 = acc(t, q, dq)
            v2 = dq + dt / 2 * a1
            a2 = acc(t + dt / 2, q + dt / 2 * dq, v2)
            v3 = dq + dt / 2 * a2
            a3 = acc(t + dt / 2, q + dt / 2 * v2, v3)
            v4 = dq + dt * a3
            a4 = acc(t + dt, q + dt * v3, v4)
            q = q + dt / 6 * (dq + 2 * v2 + 2 * v3 + v4)
            dq = dq + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            if not (np.all(np.isfinite(q)) and np.all(np.abs(q) < 100.0)):
                return E, False
    return E, True
