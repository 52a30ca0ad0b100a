"""Shared pieces of every tracking controller.

Design (frozen parameters, explicit state, in the style of MuJoCo / Drake):

* A controller is a frozen dataclass of *parameters* only, validated once in
  ``__post_init__``.  It knows neither the robot nor the simulator: every call receives
  the nominal model terms ``Mh = M̂(q)``, ``Ch = Ĉ(q, dq)``, ``Gh = Ĝ(q)`` as arrays.
* Everything that changes during a run (adaptive parameters Ŵ, ĉ, κ̂) lives in a flat
  float64 *state* vector that the caller owns: ``init_state()`` returns a fresh one, and
  ``step`` / the compiled kernel advance it in place.  A run therefore repeats bit for
  bit after re-initialising the state.
* ``step`` is the readable numpy reference; ``kernel()`` returns a numba ``@njit``
  function doing exactly the same thing (to ~1e-12) without allocating, meant to be
  called inside the simulator's own ``@njit`` loop with ``params_vector()`` as ``p``.
  Kernel and parameter layout are declared once, in the controller's registry entry
  (:mod:`armtrack.control.registry`).

Common definitions (docs/method.md §5), all element-wise per joint, with ``e = q − q_d``:

    de    = dq − dq_d
    s     = de + Λ e                  sliding variable           [rad/s]
    dq_r  = dq_d − Λ e                reference velocity         [rad/s]
    ddq_r = ddq_d − Λ de              reference acceleration     [rad/s²]
    u_s   = K_s sat(s / φ)            robust term, boundary layer φ [N·m]

Shared gains (the same in every controller of one experiment, for a fair comparison):
``lam`` = Λ [1/s], ``kd`` = K_D [N·m·s/rad], ``ks`` = K_s [N·m], ``phi`` = φ [rad/s];
each is a scalar (broadcast to every joint) or an array of shape ``(n_dof,)``.
Defaults: Λ = 50, K_D = 200, K_s = 2, φ = 0.01.

Parameter-vector layout common to all kernels (``n = n_dof``)::

    p[0:n] = Λ,  p[n:2n] = K_D,  p[2n:3n] = K_s,  p[3n:4n] = φ,  p[4n:5n] = τ_limit,
    p[5n:] = controller's own, in its registered ParamLayout (armtrack.control.registry)

Actuator limit: every controller clips its torque at ``tau_limit`` (default: none), as a
real controller that knows its drives would; learning controllers then *freeze* the
adaptation of a joint while its torque is clipped (conditional adaptation, the classical
anti-windup for adaptive laws). Without that, a large Γ_w integrates the error during a
saturated start-up transient and the loop can diverge (seen on planar2 at Γ_w = 1e5).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable, ClassVar, Protocol, runtime_checkable

import numpy as np

from armtrack._validate import check_int, check_limit, check_vector

__all__ = [
    "Controller",
    "ControllerBase",
    "lumped_reference",
    "sat",
    "sig",
    "smooth_sig",
]


@runtime_checkable
class Controller(Protocol):
    """Everything the simulator reads from a tracking controller.

    Attributes
    ----------
    name : str
        Registry name (class attribute; see :func:`armtrack.control.register`).
    n_dof : int
        Number of joints ``n``.
    lam : ndarray, shape (n,)
        Λ [1/s]: the simulator logs the true lumped torque F with the reference velocity
        ``dq_r = dq_d − Λ e`` and acceleration ``ddq_r = ddq_d − Λ de`` of this Λ.
    has_estimate : bool
        True if the controller produces an estimate F̂ of the lumped unknown torque
        (``fhat_out`` must be NaN-filled otherwise).
    n_state : int
        Length of the flat state vector returned by ``init_state``.

    Methods
    -------
    param_names() (classmethod)
        Constructor parameters besides ``n_dof`` (``make`` and scenario files check keys
        against them; a scenario's shared gains are passed to every controller).
    init_state()
        A fresh float64 state vector, shape ``(n_state,)``.
    step(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out)
        The numpy reference: writes τ and F̂, advances ``state`` in place (the
        plain-Python engine calls it).
    params_vector()
        The flat float64 ``p`` for the kernel (shared header, then the registered
        :class:`~armtrack.control.registry.ParamLayout`).
    kernel()
        The registered ``@njit`` kernel ``kern(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh,
        p, state, tau_out, fhat_out)`` doing what ``step`` does, or None (the controller
        then runs on the plain-Python engine).

    :func:`armtrack.control.check_controller` says which of these a class misses.
    """

    name: ClassVar[str]
    n_dof: int
    lam: np.ndarray

    @property
    def has_estimate(self) -> bool: ...

    @property
    def n_state(self) -> int: ...

    @classmethod
    def param_names(cls) -> tuple[str, ...]: ...

    def init_state(self) -> np.ndarray: ...

    def step(self, t: float, dt: float, q: np.ndarray, dq: np.ndarray, qd: np.ndarray,
             dqd: np.ndarray, ddqd: np.ndarray, Mh: np.ndarray, Ch: np.ndarray,
             Gh: np.ndarray, state: np.ndarray, tau_out: np.ndarray,
             fhat_out: np.ndarray) -> None: ...

    def params_vector(self) -> np.ndarray: ...

    def kernel(self) -> Callable[..., None] | None: ...


# ----------------------------------------------------------------------------- helpers


def sat(x: np.ndarray) -> np.ndarray:
    """Saturation ``clip(x, −1, 1)``, element-wise."""
    return np.clip(x, -1.0, 1.0)


def sig(x: np.ndarray, a: float) -> np.ndarray:
    """``sig(x)^a = |x|^a sign(x)``; the power is only ever taken of ``|x| ≥ 0``."""
    x = np.asarray(x, dtype=np.float64)
    return np.copysign(np.abs(x) ** a, x)


def smooth_sig(x: np.ndarray, a: float, width: np.ndarray | float) -> np.ndarray:
    """``sig(x)^a`` outside ``|x| < width``, the linear ``width^(a−1) x`` inside.

    Continuous at ``|x| = width``, globally Lipschitz (slope ``width^(a−1)`` at 0), odd,
    so that ``sig(x)^a`` with ``a < 1`` does not chatter in a discrete-time loop.
    """
    x = np.asarray(x, dtype=np.float64)
    w = np.broadcast_to(np.asarray(width, dtype=np.float64), x.shape)
    ax = np.abs(x)
    inside = ax < w
    # np.where evaluates both branches; both are well defined for ax >= 0, w > 0
    mag = np.where(inside, w ** (a - 1.0) * ax, ax ** a)
    return np.copysign(mag, x)


def lumped_reference(lam, q, dq, qd, dqd, ddqd):
    """Reference velocity, reference acceleration and sliding variable.

    Parameters
    ----------
    lam : float or ndarray, shape (n,)
        Λ diagonal [1/s].
    q, dq : ndarray, shape (n,)
        Measured joint position [rad] and velocity [rad/s].
    qd, dqd, ddqd : ndarray, shape (n,)
        Desired position [rad], velocity [rad/s], acceleration [rad/s²].

    Returns
    -------
    dq_r : ndarray, shape (n,)
        ``dq_d − Λ e`` [rad/s].
    ddq_r : ndarray, shape (n,)
        ``ddq_d − Λ de`` [rad/s²].
    s : ndarray, shape (n,)
        ``de + Λ e`` [rad/s].
    """
    lam = np.asarray(lam, dtype=np.float64)
    e = np.asarray(q, dtype=np.float64) - qd
    de = np.asarray(dq, dtype=np.float64) - dqd
    return dqd - lam * e, ddqd - lam * de, de + lam * e


# -------------------------------------------------------------------------- base class


@dataclass(frozen=True, eq=False)
class ControllerBase:
    """Shared parameters and plumbing; subclasses add their own fields.

    Parameters
    ----------
    n_dof : int
        Number of joints ``n`` (≥ 1).
    lam : float or array_like, shape (n,)
        Λ > 0 [1/s]. Default 50.
    kd : float or array_like, shape (n,)
        K_D ≥ 0 [N·m·s/rad]. Default 200.
    ks : float or array_like, shape (n,)
        K_s ≥ 0 [N·m]. Default 2.
    phi : float or array_like, shape (n,)
        Boundary layer φ > 0 [rad/s]. Default 0.01.
    tau_limit : float or array_like, shape (n,), optional
        Actuator limit τ_max > 0 [N·m] (``inf`` allowed); the controller clips its torque
        there and learning controllers freeze a joint's adaptation while it is clipped.
        Default ``None``: no limit.
    """

    name: ClassVar[str] = ""
    #: The shared gains this controller's law reads (the others have no effect on it):
    #: what a tuner searches over (:func:`armtrack.control.gains_used`).
    gains_used: ClassVar[tuple[str, ...]] = ("lam", "kd", "ks", "phi")
    n_dof: int
    lam: Any = 50.0
    kd: Any = 200.0
    ks: Any = 2.0
    phi: Any = 0.01
    tau_limit: Any = None

    def __post_init__(self) -> None:
        n = check_int(self.n_dof, "n_dof", ge=1)
        self._set("n_dof", n)
        self._set("lam", check_vector(self.lam, "lam", n, gt=0.0))
        self._set("kd", check_vector(self.kd, "kd", n, ge=0.0))
        self._set("ks", check_vector(self.ks, "ks", n, ge=0.0))
        self._set("phi", check_vector(self.phi, "phi", n, gt=0.0))
        self._set("tau_limit", check_limit(self.tau_limit, "tau_limit", n))

    def _set(self, field: str, value: Any) -> None:
        object.__setattr__(self, field, value)

    # --- interface -------------------------------------------------------------------

    @property
    def has_estimate(self) -> bool:
        """Whether ``fhat_out`` receives an estimate (otherwise it is NaN-filled)."""
        return False

    @property
    def n_state(self) -> int:
        """Length of the state vector."""
        return 0

    def init_state(self) -> np.ndarray:
        """Fresh state vector (float64, shape ``(n_state,)``); never shared between calls."""
        return np.zeros(0, dtype=np.float64)

    def params_vector(self) -> np.ndarray:
        """Flat float64 parameter pack ``p`` for :meth:`kernel`: the shared header, then the
        own parameters in the layout registered for this class
        (:mod:`armtrack.control.registry`)."""
        from armtrack.control.registry import entry

        own = entry(self).layout.pack(self, self.n_dof)
        return np.concatenate([self._header(), own]).astype(np.float64)

    def _header(self) -> np.ndarray:
        return np.concatenate([self.lam, self.kd, self.ks, self.phi, self.tau_limit])

    def _clip(self, tau_out: np.ndarray) -> np.ndarray:
        """Clip ``tau_out`` in place at ``tau_limit``; return the mask of joints *not* clipped."""
        free = np.abs(tau_out) < self.tau_limit
        np.clip(tau_out, -self.tau_limit, self.tau_limit, out=tau_out)
        return free

    def kernel(self) -> Callable[..., None] | None:
        """The compiled kernel registered for this class, or None (plain-Python engine)."""
        from armtrack.control.registry import entry

        return entry(self).kernel

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out,
             fhat_out) -> None:  # pragma: no cover - overridden
        """Compute τ and F̂, then advance ``state`` in place by one Euler step ``dt``.

        Parameters
        ----------
        t : float
            Time [s].
        dt : float
            Control period [s] (the Euler step of the adaptive laws).
        q, dq : ndarray, shape (n,)
            Measured position [rad] and velocity [rad/s].
        qd, dqd, ddqd : ndarray, shape (n,)
            Desired position, velocity, acceleration.
        Mh, Ch : ndarray, shape (n, n)
            Nominal M̂(q) [kg·m²] and Ĉ(q, dq) [N·m·s/rad].
        Gh : ndarray, shape (n,)
            Nominal Ĝ(q) [N·m].
        state : ndarray, shape (n_state,)
            Controller state, advanced in place.
        tau_out : ndarray, shape (n,)
            Receives τ [N·m].
        fhat_out : ndarray, shape (n,)
            Receives F̂ [N·m] (NaN if the controller has no estimate).
        """
        raise NotImplementedError

    # --- misc ------------------------------------------------------------------------

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        """Names of the constructor parameters other than ``n_dof``."""
        return tuple(f.name for f in fields(cls) if f.name != "n_dof")

    def __repr__(self) -> str:
        parts = []
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.tolist()
            parts.append(f"{f.name}={v!r}")
        return f"{type(self).__name__}({', '.join(parts)})"
