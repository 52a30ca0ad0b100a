"""Shared compiled (numba) helpers of the controllers' kernels.

Each controller's kernel lives in its own module, beside the numpy ``step`` it
reproduces, and is registered with it (:mod:`armtrack.control.registry`). Every kernel
has the signature::

    kern(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out) -> None

with ``p = ctrl.params_vector()`` and does exactly what ``ctrl.step`` does (the numpy
reference in the controller modules), without heap-allocating more than a few
small scratch vectors.  Layout of ``p``: the shared
header ``[Λ (n), K_D (n), K_s (n), φ (n)]`` followed by the controller's own entries,
documented on each kernel.  Kernels are plain ``@njit(cache=True)`` functions, so they
can be passed as first-class arguments to another ``@njit`` function (the simulator's
loop) and called there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core.types import FunctionType

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)

__all__ = ["KERNEL_SIGNATURE", "KERNEL_TYPE", "compile_kernel"]

_v = types.float64[::1]   # a C-contiguous float64 vector
_m = types.float64[:, ::1]  # a C-contiguous float64 matrix
#: Every controller kernel's numba signature:
#: ``kern(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out) -> None``.
KERNEL_SIGNATURE = types.void(types.float64, types.float64, _v, _v, _v, _v, _v, _m, _m, _v, _v, _v, _v, _v)
#: The kernel as the simulator's compiled loop receives it: a first-class function of that
#: signature, so that one compiled (and cached) loop runs every controller.
KERNEL_TYPE = FunctionType(KERNEL_SIGNATURE)


def compile_kernel(kernel, controller: str) -> None:
    """Compile ``kernel`` (or load it from numba's cache) for :data:`KERNEL_SIGNATURE`.

    Raises
    ------
    InputError
        Naming the controller and the first line of numba's reason, if the kernel does not
        compile for that signature (it returns a value, takes other arguments, …).
    """
    from numba.core.errors import NumbaError

    from armtrack.errors import InputError

    try:
        kernel.compile(KERNEL_SIGNATURE)
    except (NumbaError, TypeError) as exc:  # TypeError: another number of arguments
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip() and not ln.startswith("Failed in ")]
        reason = lines[0] if lines else type(exc).__name__
        raise InputError(
            f"controller {controller!r}: its kernel must compile as kern(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, "
            f"p, state, tau_out, fhat_out) -> None (float64 t and dt, C-contiguous float64 vectors, Mh and Ch "
            f"C-contiguous float64 matrices, returning nothing); numba: {reason}") from None

# Helpers are called only from compiled kernels: no Python/C wrappers, and ordinary calls
# that LLVM inlines rather than numba's IR inlining (which re-types the helper at every
# call site; see armtrack/robots/_kernels.py).
_HELPER = dict(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")


# ----------------------------------------------------------------------------- helpers


@njit(**_HELPER)
def _sat(x):
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


@njit(**_HELPER)
def _smooth_sig(x, a, w):
    # sig(x)^a outside |x| < w, w^(a-1) x inside; power only of |x| >= 0
    ax = abs(x)
    if ax < w:
        mag = w ** (a - 1.0) * ax
    else:
        mag = ax ** a
    return math.copysign(mag, x)


@njit(**_HELPER)
def _input(mode, a, n, p, q, dq, qd, dqd):
    """Component ``a`` of the network input: 0 = [q; dq], 1 = [e; de], 2 = s."""
    if mode == 0:
        if a < n:
            return q[a]
        return dq[a - n]
    if mode == 1:
        if a < n:
            return q[a] - qd[a]
        return dq[a - n] - dqd[a - n]
    # mode 2: s = de + lam e
    return (dq[a] - dqd[a]) + p[a] * (q[a] - qd[a])


@njit(**_HELPER)
def _fill_nan(x):
    for i in range(x.shape[0]):
        x[i] = np.nan


@njit(**_HELPER)
def _clip(n, p, tau_out):
    """Clip τ at the actuator limit ``p[4n:5n]`` (see base.py)."""
    for i in range(n):
        lim = p[4 * n + i]
        if tau_out[i] > lim:
            tau_out[i] = lim
        elif tau_out[i] < -lim:
            tau_out[i] = -lim


@njit(**_HELPER)
def _s_adapt(i, n, p, q, dq, qd, dqd, tau_out):
    """s_i for the adaptive laws: 0 while joint i's torque is clipped (anti-windup)."""
    if abs(tau_out[i]) < p[4 * n + i]:
        return (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
    return 0.0


@njit(**_HELPER)
def _model_tau(n, p, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, tau_out):
    """tau_out = M̂ ddq_r + Ĉ dq_r + Ĝ."""
    for i in range(n):
        acc = Gh[i]
        for j in range(n):
            lj = p[j]
            ej = q[j] - qd[j]
            dej = dq[j] - dqd[j]
            acc += Mh[i, j] * (ddqd[j] - lj * dej) + Ch[i, j] * (dqd[j] - lj * ej)
        tau_out[i] = acc
