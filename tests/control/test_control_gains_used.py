"""control.gains_used: a shared gain a controller's law does not read has no effect on its
torque; one it reads has."""

import numpy as np
import pytest

from armtrack import control

NEW = {"lam": 17.0, "kd": 333.0, "ks": 7.5, "phi": 0.3}


def _tau(name, **gains):
    n = 2
    ctrl = control.make(name, n_dof=n, **gains)
    rng = np.random.default_rng(1)
    qd, dqd, ddqd = (rng.normal(size=n) for _ in range(3))
    # small errors: s stays inside the boundary layer φ, where K_s and φ both act
    q, dq = qd + 1e-5 * rng.normal(size=n), dqd + 1e-5 * rng.normal(size=n)
    Mh = np.array([[2.0, 0.3], [0.3, 1.0]])
    Ch, Gh = rng.normal(size=(n, n)), rng.normal(size=n)
    state = ctrl.init_state()
    tau, fhat = np.zeros(n), np.zeros(n)
    for k in range(5):  # a few steps: adaptive laws act through their state
        ctrl.step(0.001 * k, 0.001, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau, fhat)
    return tau.copy()


@pytest.mark.parametrize("name", control.names(builtin=True))
def test_only_the_gains_a_controller_uses_change_its_torque(name):
    used = control.gains_used(name)
    assert set(used) <= set(NEW)
    ref = _tau(name)
    for g, v in NEW.items():
        changed = not np.array_equal(_tau(name, **{g: v}), ref)
        assert changed == (g in used), (name, g)


def test_pd_and_ctc_read_lambda_and_kd_only():
    assert control.gains_used("pd") == control.gains_used("ctc") == ("lam", "kd")
    assert control.gains_used("afnnc") == ("lam", "kd", "ks", "phi")
