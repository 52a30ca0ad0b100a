"""Conformance check for controllers (in the spirit of Gymnasium's ``check_env``)."""

from __future__ import annotations

import numpy as np

from armtrack.control.base import ControllerBase

__all__ = ["check_controller", "check_protocol", "random_inputs"]


def random_inputs(n: int, rng: np.random.Generator):
    """Random but plausible controller inputs ``(q, dq, qd, dqd, ddqd, Mh, Ch, Gh)``.

    ``Mh`` is symmetric positive definite; the others are O(1) arrays.
    """
    q, dq, qd, dqd = (rng.uniform(-1.0, 1.0, n) for _ in range(4))
    ddqd = rng.uniform(-2.0, 2.0, n)
    A = rng.normal(size=(n, n))
    Mh = A @ A.T / n + np.eye(n)
    Ch = rng.normal(size=(n, n))
    Gh = rng.normal(scale=10.0, size=n)
    return q, dq, qd, dqd, ddqd, Mh, Ch, Gh


def _run(ctrl, use_kernel: bool, n_steps: int, dt: float, seed: int):
    n = ctrl.n_dof
    rng = np.random.default_rng(seed)
    state = ctrl.init_state()
    tau = np.empty(n)
    fhat = np.empty(n)
    taus = np.empty((n_steps, n))
    fhats = np.empty((n_steps, n))
    kern, p = ctrl.kernel(), ctrl.params_vector()
    for k in range(n_steps):
        q, dq, qd, dqd, ddqd, Mh, Ch, Gh = random_inputs(n, rng)
        # keep tracking errors small so the adaptive state stays moderate
        q = qd + 0.01 * (q - qd)
        dq = dqd + 0.01 * (dq - dqd)
        args = (k * dt, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh)
        if use_kernel:
            kern(*args, p, state, tau, fhat)
        else:
            ctrl.step(*args, state, tau, fhat)
        taus[k] = tau
        fhats[k] = fhat
    return taus, fhats, state


#: (member, what it is) of the Controller protocol, in the order they are checked.
_PROTOCOL = (
    ("name", "class attribute: the registry name (str)"),
    ("n_dof", "number of joints (int)"),
    ("lam", "Λ, shape (n,): the simulator logs F with the reference velocity of this Λ"),
    ("has_estimate", "property: True if fhat_out receives an estimate F̂"),
    ("n_state", "property: length of the state vector"),
    ("param_names", "classmethod: constructor parameters besides n_dof"),
    ("init_state", "method: a fresh float64 state vector"),
    ("step", "method: the numpy step(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out)"),
    ("params_vector", "method: the flat float64 parameter vector p of the kernel"),
    ("kernel", "method: the registered @njit kernel, or None"),
)


def check_protocol(ctrl) -> None:
    """Raise AssertionError naming the first member of the Controller protocol ``ctrl`` misses."""
    for member, what in _PROTOCOL:
        assert hasattr(ctrl, member), f"{type(ctrl).__name__} lacks `{member}` ({what})"
    for member in ("init_state", "step", "params_vector", "kernel", "param_names"):
        assert callable(getattr(ctrl, member)), f"{type(ctrl).__name__}.{member} must be callable"
    assert isinstance(ctrl.name, str) and ctrl.name, f"{type(ctrl).__name__}.name must be a non-empty str"
    n = ctrl.n_dof
    assert isinstance(n, int) and n >= 1, f"n_dof must be an int >= 1, got {n!r}"
    lam = np.asarray(ctrl.lam, dtype=float)
    assert lam.shape in ((), (n,)) and np.all(np.isfinite(lam)), f"lam must be a scalar or shape ({n},), got {ctrl.lam!r}"
    names = ctrl.param_names()
    assert isinstance(names, tuple) and all(isinstance(x, str) for x in names), \
        f"param_names() must return a tuple of str, got {names!r}"
    kern = ctrl.kernel()
    assert kern is None or hasattr(kern, "py_func"), \
        f"kernel() must return a numba @njit function or None, got {kern!r}"
    if kern is not None:
        from armtrack.control._kernels import compile_kernel
        from armtrack.errors import InputError

        try:
            compile_kernel(kern, ctrl.name)
        except InputError as exc:
            raise AssertionError(str(exc)) from None


def check_controller(ctrl: ControllerBase, *, n_steps: int = 200, dt: float = 1e-3,
                     seed: int = 0, rtol: float = 1e-12) -> None:
    """Raise AssertionError, saying what is wrong, if ``ctrl`` breaks the controller contract.

    Checks: every member of the :class:`~armtrack.control.Controller` protocol is there
    (the message names the one missing); state is a fresh float64 1-D array of length
    ``n_state`` on every ``init_state`` call (not aliased); output shapes; finite τ (and
    F̂ when ``has_estimate``, NaN-filled otherwise) for random inputs; if the controller
    has a kernel, its output and state update equal the numpy ``step`` to ``rtol`` from
    identical inputs; two runs of ``n_steps`` from ``init_state`` are bit-identical (each
    implementation).
    """
    check_protocol(ctrl)
    n = ctrl.n_dof
    s1, s2 = ctrl.init_state(), ctrl.init_state()
    assert isinstance(s1, np.ndarray) and s1.dtype == np.float64 and s1.ndim == 1, \
        f"init_state: must return a 1-D float64 array, got {type(s1)} {getattr(s1, 'dtype', None)}"
    assert s1.shape == (ctrl.n_state,), f"init_state: shape {s1.shape} != ({ctrl.n_state},)"
    assert not np.shares_memory(s1, s2), "init_state: returned arrays share memory"
    if s1.size:
        s1[:] += 1.0
        assert not np.array_equal(s1, ctrl.init_state()), "init_state: state is aliased"
    p = ctrl.params_vector()
    assert isinstance(p, np.ndarray) and p.dtype == np.float64 and p.ndim == 1, \
        "params_vector: must be a 1-D float64 array"

    rng = np.random.default_rng(seed)
    kern = ctrl.kernel()
    for trial in range(20):
        q, dq, qd, dqd, ddqd, Mh, Ch, Gh = random_inputs(n, rng)
        state = ctrl.init_state()
        if state.size and trial % 2:   # also from a perturbed adaptive state
            state += rng.normal(scale=0.1, size=state.size)
            if hasattr(ctrl, "kappa_min"):
                nk = ctrl.n_f
                state[-nk:] = np.abs(state[-nk:]) + ctrl.kappa_min
        st_a, st_b = state.copy(), state.copy()
        tau_a, fh_a = np.full(n, -7.0), np.full(n, -7.0)
        tau_b, fh_b = np.full(n, -7.0), np.full(n, -7.0)
        args = (0.1 * trial, 1e-3, q, dq, qd, dqd, ddqd, Mh, Ch, Gh)
        ctrl.step(*args, st_a, tau_a, fh_a)
        if kern is None:   # numpy-only controller: compare step with itself (fills b)
            ctrl.step(*args, st_b, tau_b, fh_b)
        else:
            kern(*args, p, st_b, tau_b, fh_b)
        assert tau_a.shape == (n,) and np.all(np.isfinite(tau_a)), f"step: tau {tau_a}"
        if ctrl.has_estimate:
            assert np.all(np.isfinite(fh_a)), f"step: fhat not finite {fh_a}"
            np.testing.assert_allclose(fh_b, fh_a, rtol=rtol, atol=rtol * (1 + np.abs(fh_a).max()),
                                       err_msg="kernel fhat != step fhat")
        else:
            assert np.all(np.isnan(fh_a)) and np.all(np.isnan(fh_b)), \
                "fhat must be NaN-filled for a controller without estimate"
        scale = 1.0 + np.abs(tau_a).max()
        np.testing.assert_allclose(tau_b, tau_a, rtol=rtol, atol=rtol * scale,
                                   err_msg="kernel tau != step tau")
        if state.size:
            assert np.all(np.isfinite(st_a)), "step: state not finite"
            np.testing.assert_allclose(st_b, st_a, rtol=rtol,
                                       atol=rtol * (1 + np.abs(st_a).max()),
                                       err_msg="kernel state update != step state update")

    for use_kernel in ((False, True) if kern is not None else (False,)):
        r1 = _run(ctrl, use_kernel, n_steps, dt, seed)
        r2 = _run(ctrl, use_kernel, n_steps, dt, seed)
        for a, b in zip(r1, r2):
            assert a.tobytes() == b.tobytes(), \
                f"{'kernel' if use_kernel else 'step'}: two runs from init_state differ"
        assert np.all(np.isfinite(r1[0])), "200-step run produced non-finite torque"
