"""armtrack.control: joint-space tracking controllers.

Controllers are frozen dataclasses of parameters with explicit, caller-owned state
(see :mod:`armtrack.control.base`).  Use the registry::

    from armtrack import control
    ctrl = control.make("afnnc", n_dof=2, gamma_w=2e4)
    state = ctrl.init_state()
    ctrl.step(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau, fhat)   # numpy
    kern, p = ctrl.kernel(), ctrl.params_vector()                         # numba

Built-in names: ``pd``, ``ctc``, ``smc``, ``ntsm``, ``rbf``, ``afnnc``. A controller is its
module plus one registry line (:data:`armtrack.control.registry.BUILTIN_CONTROLLERS`); your own controller
joins with :func:`register` and is checked by :func:`check_controller`.
"""

from __future__ import annotations

from typing import Any

from armtrack._lazy import attach
from armtrack.control import registry
from armtrack.control.registry import Array, ControllerEntry, ParamLayout, Scalar, entries, entry, register
from armtrack.errors import InputError, InputTypeError

__all__ = ["AFNNC", "CTC", "NTSM", "PD", "RBF", "SMC", "Array", "Controller", "ControllerBase", "DEFAULT_CONTROLLER",
           "ControllerEntry", "ParamLayout", "Scalar", "check_controller", "controller_class", "entries",
           "entry", "fnn_basis", "fnn_basis_jacobians", "gains_used", "lumped_reference", "make", "names",
           "param_fields", "register"]

# The controllers' modules import numba: each is imported when one of its names is first
# used (or a controller is made), not with this package.
__getattr__, __dir__ = attach(__name__, {
    "AFNNC": "afnnc", "fnn_basis": "afnnc", "fnn_basis_jacobians": "afnnc",
    "Controller": "base", "ControllerBase": "base", "lumped_reference": "base",
    "CTC": "classical", "PD": "classical", "SMC": "classical",
    "check_controller": "conformance", "NTSM": "ntsm", "RBF": "rbf",
})

#: The controller a scenario runs when it names none: the paper's AFNNC.
DEFAULT_CONTROLLER = "afnnc"


def names(*, builtin: bool | None = None) -> tuple[str, ...]:
    """Registered controller names: the built-in ones in table order of docs/method.md §5,
    then the user's own (:func:`register`); ``builtin=True`` / ``False`` selects one group."""
    if builtin is None:
        return registry.names()  # without importing the controllers while only built-ins exist
    return tuple(e.name for e in entries() if e.builtin == builtin)


def controller_class(name: str) -> type:
    """The class registered under ``name``; InputError listing valid names otherwise."""
    if not isinstance(name, str):
        raise InputTypeError(f"controller: must be a name string, got {name!r}")
    return entry(name).cls


def param_fields(name: str) -> tuple[str, ...]:
    """Parameter names accepted by :func:`make` for ``name`` (besides ``n_dof``)."""
    return controller_class(name).param_names()


def gains_used(name: str) -> tuple[str, ...]:
    """The shared gains (of ``lam``, ``kd``, ``ks``, ``phi``) that controller ``name``'s law
    reads; the others have no effect on it (``pd`` and ``ctc``: Λ and K_D only). A tuner
    searches only over these."""
    used = tuple(getattr(controller_class(name), "gains_used", ("lam", "kd", "ks", "phi")))
    return used


def make(name: str, n_dof: int, **params: Any):
    """Build a controller by name.

    Parameters
    ----------
    name : str
        One of :func:`names`.
    n_dof : int
        Number of joints.
    **params
        Controller parameters (see each class); unknown keys raise InputError.
    """
    cls = controller_class(name)
    allowed = cls.param_names()
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise InputError(f"{name}: unknown parameter(s) {', '.join(map(repr, unknown))}; "
                         f"valid: {', '.join(allowed)}")
    return cls(n_dof=n_dof, **params)
