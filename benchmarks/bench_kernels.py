"""Per-call timings of armtrack.robots._kernels (prints, asserts nothing).

Run:  python benchmarks/bench_kernels.py

Times are measured inside an @njit loop (the way the simulator calls the
kernels), plus one Python-level call for comparison, plus an estimate of the
closed-loop budget: 22 000 steps x (4 forward dynamics + 2 x M, C, g).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
from numba import njit

from armtrack.robots import _kernels as K


def planar2():
    model = pin.Model()
    parent = 0
    for k, M in enumerate([pin.SE3.Identity(), pin.SE3(np.eye(3), np.array([0.6, 0.0, 0.0]))]):
        jid = model.addJoint(parent, pin.JointModelRY(), M, f"j{k + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(1.5, np.array([0.3, 0, 0]), np.eye(3) * 0.05), pin.SE3.Identity())
        parent = jid
    return model


@njit(cache=True)
def _bench_fd(chain, q, dq, tau, m, out, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.forward_dynamics(chain, q, dq, tau, m, out, work)
        acc += out[0]
    return acc


@njit(cache=True)
def _bench_terms(chain, q, dq, m, M, C, g, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.dynamics_terms(chain, q, dq, m, M, C, g, work)
        acc += M[0, 0] + C[0, 0] + g[0]
    return acc


@njit(cache=True)
def _bench_mass(chain, q, m, M, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.mass_matrix(chain, q, m, M, work)
        acc += M[0, 0]
    return acc


@njit(cache=True)
def _bench_cor(chain, q, dq, m, C, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.coriolis_matrix(chain, q, dq, m, C, work)
        acc += C[0, 0]
    return acc


@njit(cache=True)
def _bench_grav(chain, q, m, g, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.gravity(chain, q, m, g, work)
        acc += g[0]
    return acc


@njit(cache=True)
def _bench_rnea(chain, q, dq, ddq, m, tau, work, iters):
    acc = 0.0
    for k in range(iters):
        q[0] += 1e-9
        K.rnea(chain, q, dq, ddq, m, tau, work)
        acc += tau[0]
    return acc


def _time(fn, *args, iters=200_000, repeat=5):
    fn(*args, 10)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args, iters)
        best = min(best, time.perf_counter() - t0)
    return best / iters * 1e6


def main():
    models = {"2-DoF planar": planar2(), "6-DoF sample manipulator": pin.buildSampleModelManipulator()}
    for label, model in models.items():
        n = model.nq
        chain = K.chain_from_model(model, n, np.array([0.0, 0.0, 0.1]))
        rng = np.random.default_rng(0)
        q, dq, ddq, tau = (rng.normal(size=n) for _ in range(4))
        out = np.empty(n)
        M, C, g = np.empty((n, n)), np.empty((n, n)), np.empty(n)
        work = K.make_workspace(chain)
        m = 2.5
        t_fd = _time(_bench_fd, chain, q, dq, tau, m, out, work)
        t_terms = _time(_bench_terms, chain, q, dq, m, M, C, g, work)
        t_m = _time(_bench_mass, chain, q, m, M, work)
        t_c = _time(_bench_cor, chain, q, dq, m, C, work)
        t_g = _time(_bench_grav, chain, q, m, g, work)
        t_r = _time(_bench_rnea, chain, q, dq, ddq, m, out, work)
        K.forward_dynamics(chain, q, dq, tau, m, out, work)
        t0 = time.perf_counter()
        for _ in range(20_000):
            K.forward_dynamics(chain, q, dq, tau, m, out, work)
        t_py = (time.perf_counter() - t0) / 20_000 * 1e6
        data = model.createData()
        t0 = time.perf_counter()
        for _ in range(20_000):
            pin.aba(model, data, q, dq, tau)
        t_pin = (time.perf_counter() - t0) / 20_000 * 1e6
        est = 22_000 * (4 * t_fd + 2 * t_terms) * 1e-6
        print(f"{label} (n={n}), per call in an @njit loop:")
        print(f"  forward_dynamics {t_fd:7.3f} us   dynamics_terms (M,C,g) {t_terms:7.3f} us")
        print(f"  mass_matrix      {t_m:7.3f} us   coriolis_matrix        {t_c:7.3f} us")
        print(f"  gravity          {t_g:7.3f} us   rnea                   {t_r:7.3f} us")
        print(f"  from Python: forward_dynamics {t_py:.3f} us, pin.aba {t_pin:.3f} us")
        print(f"  22 000 steps x (4 FD + 2 x M,C,g) ~= {est:.3f} s of dynamics")


if __name__ == "__main__":
    main()
