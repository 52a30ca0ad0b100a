"""The speed reference of ``armtrack bench``: the planar2 closed loop fused by hand.

One numba function runs what the generic engine runs (:mod:`armtrack.sim._kernels`) for
the one robot planar2, with the closed-form M, C, G of docs/method.md §1 written out in
place of the chain dynamics: the same controller kernel, friction and disturbance closed
forms, saturation, logged signals (q, dq, τ, τ_cmd, saturation, F, F̂) and RK4. It is
the floor a generic engine can approach, not a code path of the engine: nothing in
armtrack runs it except the benchmark, which checks that it reproduces the engine's
error trajectory (to 1e-9 rad) before comparing their speeds.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, typeof

from armtrack import _jit  # a writable numba cache folder, before any @njit; compile settings
from armtrack.sim.plant import disturbance_closed_form, friction_closed_form

__all__ = ["run_fused_planar2"]

_friction = njit(cache=True, inline="always")(friction_closed_form)
_disturbance = njit(cache=True, inline="always")(disturbance_closed_form)

# planar2 of docs/method.md §1
_L1, _L2, _M1, _M2, _LC1, _LC2 = 1.0, 0.8, 4.0, 3.0, 0.5, 0.4
_I1, _I2 = _M1 * _L1**2 / 12.0, _M2 * _L2**2 / 12.0
_GRAV = 9.81


@njit(cache=True, inline="always")
def _terms(q1, q2, dq1, dq2, mp):
    """Closed-form M, C, G of planar2 with payload mp (docs/method.md §1)."""
    c2 = math.cos(q2)
    s2 = math.sin(q2)
    c1 = math.cos(q1)
    c12 = math.cos(q1 + q2)
    m11 = _I1 + _M1 * _LC1**2 + _I2 + _M2 * (_L1**2 + _LC2**2 + 2 * _L1 * _LC2 * c2) + mp * (_L1**2 + _L2**2 + 2 * _L1 * _L2 * c2)
    m12 = _I2 + _M2 * (_LC2**2 + _L1 * _LC2 * c2) + mp * (_L2**2 + _L1 * _L2 * c2)
    m22 = _I2 + _M2 * _LC2**2 + mp * _L2**2
    hh = (_M2 * _L1 * _LC2 + mp * _L1 * _L2) * s2
    c11, c12_, c21, c22 = -hh * dq2, -hh * (dq1 + dq2), hh * dq1, 0.0
    g2 = (_M2 * _LC2 + mp * _L2) * _GRAV * c12
    g1 = (_M1 * _LC1 + (_M2 + mp) * _L1) * _GRAV * c1 + g2
    return m11, m12, m22, c11, c12_, c21, c22, g1, g2


@njit(cache=True, inline="always")
def _fd(q1, q2, v1, v2, t, tau1, tau2, mp, kf, cs, vsc, ds, st1, st2, fc, fv, vs, da, dw, dp):
    m11, m12, m22, c11, c12, c21, c22, g1, g2 = _terms(q1, q2, v1, v2, mp)
    b1 = tau1 - _friction(kf, cs, vsc, fc[0], fv[0], vs, v1) - _disturbance(ds, da[0], dw[0], dp[0], st1, t)
    b2 = tau2 - _friction(kf, cs, vsc, fc[1], fv[1], vs, v2) - _disturbance(ds, da[1], dw[1], dp[1], st2, t)
    b1 -= c11 * v1 + c12 * v2 + g1
    b2 -= c21 * v1 + c22 * v2 + g2
    det = m11 * m22 - m12 * m12
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det


def _fused_py(q, dq, qd, dqd, ddqd, dt, p, cstate, lam, mp_nom, mp_at, kf, cs, vsc, ds, st, fc, fv, vs,
              da, dw, dp, effort, Mh, Ch, Gh, cmd, fhat, out_q, out_dq, out_tau, out_cmd, out_sat, out_f, out_fhat):
    K = qd.shape[0]
    h = dt
    for k in range(K):
        t = k * dt
        mp = mp_at[k]
        q1, q2, v1, v2 = q[0], q[1], dq[0], dq[1]
        out_q[k, 0] = q1
        out_q[k, 1] = q2
        out_dq[k, 0] = v1
        out_dq[k, 1] = v2
        m11, m12, m22, c11, c12, c21, c22, g1, g2 = _terms(q1, q2, v1, v2, mp_nom)
        Mh[0, 0] = m11
        Mh[0, 1] = m12
        Mh[1, 0] = m12
        Mh[1, 1] = m22
        Ch[0, 0] = c11
        Ch[0, 1] = c12
        Ch[1, 0] = c21
        Ch[1, 1] = c22
        Gh[0] = g1
        Gh[1] = g2
        fhat[0] = np.nan
        fhat[1] = np.nan
        _control(t, dt, q, dq, qd[k], dqd[k], ddqd[k], Mh, Ch, Gh, p, cstate, cmd, fhat)
        tau1 = min(max(cmd[0], -effort[0]), effort[0])
        tau2 = min(max(cmd[1], -effort[1]), effort[1])
        out_cmd[k, 0] = cmd[0]
        out_cmd[k, 1] = cmd[1]
        out_tau[k, 0] = tau1
        out_tau[k, 1] = tau2
        out_sat[k, 0] = abs(cmd[0]) >= effort[0]
        out_sat[k, 1] = abs(cmd[1]) >= effort[1]
        out_fhat[k, 0] = fhat[0]
        out_fhat[k, 1] = fhat[1]
        # true F = f + d + (M − M̂) ddq_r + (C − Ĉ) dq_r + (G − Ĝ)
        n11, n12, n22, d11, d12, d21, d22, e1, e2 = _terms(q1, q2, v1, v2, mp)
        r1 = ddqd[k, 0] - lam[0] * (v1 - dqd[k, 0])
        r2 = ddqd[k, 1] - lam[1] * (v2 - dqd[k, 1])
        w1 = dqd[k, 0] - lam[0] * (q1 - qd[k, 0])
        w2 = dqd[k, 1] - lam[1] * (q2 - qd[k, 1])
        out_f[k, 0] = (_friction(kf, cs, vsc, fc[0], fv[0], vs, v1) + _disturbance(ds, da[0], dw[0], dp[0], st[0], t)
                       + e1 - g1 + (n11 - m11) * r1 + (n12 - m12) * r2 + (d11 - c11) * w1 + (d12 - c12) * w2)
        out_f[k, 1] = (_friction(kf, cs, vsc, fc[1], fv[1], vs, v2) + _disturbance(ds, da[1], dw[1], dp[1], st[1], t)
                       + e2 - g2 + (n12 - m12) * r1 + (n22 - m22) * r2 + (d21 - c21) * w1 + (d22 - c22) * w2)
        if k == K - 1:
            break
        a1, a2 = _fd(q1, q2, v1, v2, t, tau1, tau2, mp, kf, cs, vsc, ds, st[0], st[1], fc, fv, vs, da, dw, dp)
        k2q1, k2q2 = v1 + 0.5 * h * a1, v2 + 0.5 * h * a2
        b1, b2 = _fd(q1 + 0.5 * h * v1, q2 + 0.5 * h * v2, k2q1, k2q2, t + 0.5 * h, tau1, tau2, mp,
                     kf, cs, vsc, ds, st[0], st[1], fc, fv, vs, da, dw, dp)
        k3q1, k3q2 = v1 + 0.5 * h * b1, v2 + 0.5 * h * b2
        c1_, c2_ = _fd(q1 + 0.5 * h * k2q1, q2 + 0.5 * h * k2q2, k3q1, k3q2, t + 0.5 * h, tau1, tau2, mp,
                       kf, cs, vsc, ds, st[0], st[1], fc, fv, vs, da, dw, dp)
        k4q1, k4q2 = v1 + h * c1_, v2 + h * c2_
        d1, d2 = _fd(q1 + h * k3q1, q2 + h * k3q2, k4q1, k4q2, t + h, tau1, tau2, mp,
                     kf, cs, vsc, ds, st[0], st[1], fc, fv, vs, da, dw, dp)
        q[0] = q1 + (h / 6.0) * (v1 + 2.0 * k2q1 + 2.0 * k3q1 + k4q1)
        q[1] = q2 + (h / 6.0) * (v2 + 2.0 * k2q2 + 2.0 * k3q2 + k4q2)
        dq[0] = v1 + (h / 6.0) * (a1 + 2.0 * b1 + 2.0 * c1_ + d1)
        dq[1] = v2 + (h / 6.0) * (a2 + 2.0 * b2 + 2.0 * c2_ + d2)
    return K


def _control(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):  # pragma: no cover
    raise NotImplementedError


_fused: dict = {}


def _fused_for(kernel):
    from armtrack.control.registry import kernel_key

    key = kernel_key(kernel)
    if key not in _fused:
        name = f"_fused_{key}"
        fn = types.FunctionType(_fused_py.__code__, dict(_fused_py.__globals__, _control=kernel), name)
        fn.__qualname__ = name
        _fused[key] = njit(cache=True, fastmath=False)(fn)  # like the engine's loop
    return _fused[key]


def run_fused_planar2(scenario):
    """Run ``scenario`` (planar2, payload events only, one RK4 substep, saturating plant)
    through the fused loop; returns the logs as a dict of (K, 2) arrays."""
    from armtrack.sim.simulator import event_steps, initial_state, sample_reference

    robot, plant, opts, ctrl = scenario.robot, scenario.plant, scenario.options, scenario.controller
    if robot.name != "planar2" or opts.substeps != 1 or not plant.saturate or plant.has_model_error:
        raise ValueError("the fused reference covers planar2, one substep, a saturating plant, no model error")
    dt, N = opts.control_dt_s, opts.n_steps
    t, qd, dqd, ddqd = sample_reference(scenario.reference, N, dt, 2)
    q, dq = initial_state(scenario.q0, scenario.dq0, qd[0], 2)
    ps = plant.initial_state(robot.payload_mass_kg)
    mp_at = np.full(len(t), ps.payload_mass_kg)
    for k, ev in event_steps(scenario.events, dt, N, 2):
        if ev.kind != "payload_mass_kg":
            raise ValueError("the fused reference handles payload events only")
        mp_at[k:] = ev.value
    K = len(t)
    out = {k: np.zeros((K, 2)) for k in ("q", "dq", "tau", "tau_command", "f_true")}
    out["saturated"] = np.zeros((K, 2), np.bool_)
    out["f_hat"] = np.full((K, 2), np.nan)
    f = np.ascontiguousarray
    args = (
        np.array(q, dtype=float), np.array(dq, dtype=float), f(qd), f(dqd), f(ddqd), dt, f(ctrl.params_vector()),
        f(ctrl.init_state()), f(np.broadcast_to(ctrl.lam, (2,)), dtype=float), float(robot.payload_mass_kg), mp_at,
        ps.friction_coefficient, ps.coulomb_scale, ps.viscous_scale, ps.disturbance_scale,
        f(ps.disturbance_step_nm, dtype=float), f(plant.coulomb_nm), f(plant.viscous_nms), float(plant.stribeck_velocity),
        f(plant.disturbance_amplitude_nm), f(plant.disturbance_frequency_rad_s), f(plant.disturbance_phase_rad),
        f(robot.effort_limit, dtype=float), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros(2), np.zeros(2),
        out["q"], out["dq"], out["tau"], out["tau_command"], out["saturated"], out["f_true"], out["f_hat"],
    )
    with _jit.kernel_compile_settings():  # compiled as the engine's loop is
        fused = _fused_for(ctrl.kernel())
        fused.compile(tuple(typeof(a) for a in args))
    fused(*args)
    out["t"] = t
    out["q_ref"] = qd
    return out
