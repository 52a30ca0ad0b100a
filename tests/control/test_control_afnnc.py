"""AFNNC internals: analytic Jacobians, numerically safe firing strengths, projection."""

from __future__ import annotations

import numpy as np
import pytest

from armtrack import control
from armtrack.control import fnn_basis, fnn_basis_jacobians
from armtrack.control.conformance import random_inputs


def _fd(fun, theta, h=1e-6):
    n1, n2 = theta.shape
    cols = []
    for a in range(n1):
        for b in range(n2):
            tp, tm = theta.copy(), theta.copy()
            tp[a, b] += h
            tm[a, b] -= h
            cols.append((fun(tp) - fun(tm)) / (2 * h))
    return np.array(cols).T          # (n2, n1*n2), column a*n2+b


@pytest.mark.parametrize("seed", range(6))
def test_jacobians_match_central_differences(seed):
    rng = np.random.default_rng(seed)
    n1, n2 = rng.integers(1, 5), rng.integers(2, 8)
    x = rng.uniform(-2, 2, n1)
    c = rng.uniform(-3, 3, (n1, n2))
    k = rng.uniform(0.5, 2.5, (n1, n2))
    L, dLc, dLk = fnn_basis_jacobians(x, c, k)
    assert dLc.shape == dLk.shape == (n2, n1 * n2)
    np.testing.assert_allclose(L, fnn_basis(x, c, k))
    np.testing.assert_allclose(dLc, _fd(lambda cc: fnn_basis(x, cc, k), c), atol=1e-7)
    np.testing.assert_allclose(dLk, _fd(lambda kk: fnn_basis(x, c, kk), k), atol=1e-7)
    # sanity: the FD test is able to fail (wrong sign is detected)
    assert not np.allclose(-dLc, _fd(lambda cc: fnn_basis(x, cc, k), c), atol=1e-7) \
        or np.allclose(dLc, 0, atol=1e-7)


def test_step_adaptation_uses_jacobians():
    """One step of the numpy reference equals the Eq. 20 laws written with the Jacobians."""
    rng = np.random.default_rng(7)
    ctrl = control.make("afnnc", 2, gamma_w=123.0, gamma_c=45.0, gamma_kappa=67.0)
    q, dq, qd, dqd, ddqd, Mh, Ch, Gh = random_inputs(2, rng)
    state = ctrl.init_state() + rng.normal(scale=0.1, size=ctrl.n_state)
    W0, c0, k0 = (a.copy() for a in ctrl.unpack(state))
    dt = 1e-3
    ctrl.step(0.0, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, np.empty(2), np.empty(2))
    W1, c1, k1 = ctrl.unpack(state)
    s = (dq - dqd) + ctrl.lam * (q - qd)
    L, dLc, dLk = fnn_basis_jacobians(np.concatenate([q, dq]), c0, k0)
    np.testing.assert_allclose(W1, W0 - dt * 123.0 * np.outer(s, L), atol=1e-13)
    np.testing.assert_allclose(c1.ravel(), c0.ravel() - dt * 45.0 * dLc.T @ W0.T @ s,
                               atol=1e-13)
    np.testing.assert_allclose(k1.ravel(), k0.ravel() - dt * 67.0 * dLk.T @ W0.T @ s,
                               atol=1e-13)


@pytest.mark.parametrize("xval", [50.0, 1e3, -1e6])
def test_firing_strengths_never_nan(xval):
    """Far from every centre all φ_b underflow; the max shift keeps L a distribution."""
    ctrl = control.make("afnnc", 6, kappa_init=0.05, kappa_min=0.05)
    n = 6
    q = np.full(n, xval)
    dq = np.full(n, -xval)
    z = np.zeros(n)
    tau, fhat = np.empty(n), np.empty(n)
    for use_kernel in (False, True):
        state = ctrl.init_state() + 1.0
        if use_kernel:
            ctrl.kernel()(0.0, 1e-3, q, dq, z, z, z, np.eye(n), np.zeros((n, n)), z,
                          ctrl.params_vector(), state, tau, fhat)
        else:
            ctrl.step(0.0, 1e-3, q, dq, z, z, z, np.eye(n), np.zeros((n, n)), z, state,
                      tau, fhat)
        assert np.all(np.isfinite(fhat)) and np.all(np.isfinite(tau))
        assert np.all(np.isfinite(state))
    W, c, k = ctrl.unpack(ctrl.init_state())
    L = fnn_basis(np.concatenate([q, dq]), c, k)
    assert np.all(np.isfinite(L)) and abs(L.sum() - 1.0) < 1e-12


@pytest.mark.parametrize("use_kernel", [False, True])
def test_width_projection_under_adversarial_s(use_kernel):
    """Large sliding variables chosen to shrink the widths never push κ below κ_min."""
    rng = np.random.default_rng(0)
    kmin = 0.2
    ctrl = control.make("afnnc", 2, gamma_kappa=1e5, gamma_c=1e4, kappa_init=0.5,
                        kappa_min=kmin, w_init="random", seed=1)
    state = ctrl.init_state()
    n = 2
    tau, fhat = np.empty(n), np.empty(n)
    kern, p = ctrl.kernel(), ctrl.params_vector()
    lam = ctrl.lam
    Mh, Ch, Gh = np.eye(n), np.zeros((n, n)), np.zeros(n)
    hit = False
    for k in range(300):
        qd, z = np.zeros(n), np.zeros(n)
        q = rng.uniform(-1, 1, n)
        dq = rng.uniform(-1, 1, n)
        # the network sees x = [q; dq]; choose dq_d so that s = dq − dq_d + Λ q is the
        # candidate that makes some dκ/dt most negative (adversarial)
        W, c, kap = ctrl.unpack(state)
        _, _, dLk = fnn_basis_jacobians(np.concatenate([q, dq]), c, kap)
        best = None
        for sv in ([100, 100], [100, -100], [-100, 100], [-100, -100]):
            sv = np.array(sv, float)
            rate = -(dLk.T @ W.T @ sv).min()
            if best is None or rate < best[0]:
                best = (rate, sv)
        dqd = dq - best[1] - lam * q
        if use_kernel:
            kern(0.0, 1e-3, q, dq, qd, dqd, z, Mh, Ch, Gh, p, state, tau, fhat)
        else:
            ctrl.step(0.0, 1e-3, q, dq, qd, dqd, z, Mh, Ch, Gh, state, tau, fhat)
        kap = ctrl.unpack(state)[2]
        assert kap.min() >= kmin
        hit |= bool(np.any(kap == kmin))
    assert hit, "the adversarial input never reached the projection bound"


def test_initial_values_table2():
    ctrl = control.make("afnnc", 2, c_init="2b-8", kappa_init=2.0, w_init="tens")
    W, c, k = ctrl.unpack(ctrl.init_state())
    assert W.shape == (2, 7) and np.all(W == 10.0)
    np.testing.assert_array_equal(c, np.tile([-6, -4, -2, 0, 2, 4, 6], (4, 1)))
    assert np.all(k == 2.0)
    c2 = control.make("afnnc", 2, c_init="0.5b-2").unpack(control.make(
        "afnnc", 2, c_init="0.5b-2").init_state())[1]
    np.testing.assert_array_equal(c2[0], [-1.5, -1, -0.5, 0, 0.5, 1, 1.5])
    r1 = control.make("afnnc", 2, w_init="random", seed=5).init_state()
    r2 = control.make("afnnc", 2, w_init="random", seed=5).init_state()
    r3 = control.make("afnnc", 2, w_init="random", seed=6).init_state()
    assert r1.tobytes() == r2.tobytes() and r1.tobytes() != r3.tobytes()
    W = r1[:14]
    assert W.min() >= 0 and W.max() <= 10 and W.std() > 1
