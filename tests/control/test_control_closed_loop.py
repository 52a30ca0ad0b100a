"""Closed-loop sanity on a 2-DoF plant integrated here (no simulator).

Plant ``M ddq = τ − F_true(q, dq, t)`` with constant diagonal M and a friction-like
unknown; nominal ``M̂ = M, Ĉ = 0, Ĝ = 0``; RK4 at dt = 1 ms, ZOH torque, 3 s, tracking
``q_d = (0.5 sin 2t, 0.3 sin 3t)`` from an initial offset of ±0.05 rad.
"""

from __future__ import annotations

import numpy as np
import pytest

from armtrack import control
from ctl_plant import closed_loop

# last second of a 3 s run; generous bounds (observed ≈ 1.1e-3 pd … 4.6e-5 afnnc)
BOUND = {"pd": 3e-3, "ctc": 2e-3, "smc": 1.5e-3, "ntsm": 1e-3, "rbf": 3e-4, "afnnc": 2e-4}


@pytest.mark.parametrize("name", control.names(builtin=True))
def test_every_controller_tracks(name):
    E, ok = closed_loop(control.make(name, 2))
    assert ok, f"{name} diverged"
    final = np.abs(E[-1000:]).max()
    # a new built-in controller needs its own bound: said, with its value, not a KeyError
    assert name in BOUND, (f"BOUND in {__name__}.py has no entry for controller {name!r}: add one (its max |e| over "
                           f"the last second here is {final:.3g}; the others allow about 3x what they do)")
    assert final < BOUND[name], f"{name}: max |e| over the last second = {final:.3g}"
    assert final < 0.2 * np.abs(E[0]).max()


def test_learning_beats_model_only():
    err = {nm: np.abs(closed_loop(control.make(nm, 2))[0][-1000:]).max()
           for nm in ("smc", "rbf", "afnnc")}
    assert err["afnnc"] < err["smc"] / 3
    assert err["rbf"] < err["smc"] / 3


@pytest.mark.parametrize("name", ["afnnc", "rbf"])
def test_flipped_adaptation_destabilises(name):
    """The Lyapunov signs matter: adaptation_sign = −1 diverges or tracks far worse."""
    E_good, ok_good = closed_loop(control.make(name, 2, adaptation_sign=1.0))
    E_bad, ok_bad = closed_loop(control.make(name, 2, adaptation_sign=-1.0))
    assert ok_good
    good = np.abs(E_good[-1000:]).max()
    if ok_bad:
        bad = np.abs(E_bad[-1000:]).max()
        assert bad > 100 * good, (good, bad)
    # otherwise: diverged (non-finite or |q| > 100 rad), which is what we expect


def test_afnnc_estimate_tracks_lumped_unknown():
    """With M̂ = M, Ĉ = Ĝ = 0 the lumped unknown is F_true; F̂ approaches it."""
    from ctl_plant import M_PLANT, f_true, reference
    ctrl = control.make("afnnc", 2)
    # re-run the loop recording F̂ and F
    q, dq = np.array([0.05, -0.05]), np.zeros(2)
    st, tau, fh = ctrl.init_state(), np.zeros(2), np.zeros(2)
    dt, errs = 1e-3, []
    Minv = np.linalg.inv(M_PLANT)
    for k in range(3000):
        t = k * dt
        qd, dqd, ddqd = reference(t)
        ctrl.step(t, dt, q, dq, qd, dqd, ddqd, M_PLANT, np.zeros((2, 2)), np.zeros(2), st,
                  tau, fh)
        if k >= 2000:
            errs.append(np.abs(fh - f_true(q, dq, t)))
        # semi-implicit Euler is enough here
        dq = dq + dt * Minv @ (tau - f_true(q, dq, t))
        q = q + dt * dq
    # the friction has a 6.5 N·m Coulomb jump; away from the reversals F̂ is close
    assert np.median(np.array(errs), axis=0).max() < 1.0
