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

from armtrack.control.afnnc import AFNNC, fnn_basis, fnn_basis_jacobians
from armtrack.control.base import Controller, ControllerBase, lumped_reference
from armtrack.control.classical import CTC, PD, SMC
from armtrack.control.conformance import check_controller
from armtrack.control.ntsm import NTSM
from armtrack.control.rbf import RBF
from armtrack.control.registry import Array, ControllerEntry, ParamLayout, Scalar, entries, entry, register
from armtrack.control.registry import register_builtins
from armtrack.errors import InputError, InputTypeError

__all__ = ["AFNNC", "CTC", "NTSM", "PD", "RBF", "SMC", "Array", "Controller", "ControllerBase", "DEFAULT_CONTROLLER",
           "ControllerEntry", "ParamLayout", "Scalar", "check_controller", "controller_class", "entries",
           "entry", "fnn_basis", "fnn_basis_jacobians", "lumped_reference", "make", "names",
           "param_fields", "register"]

#: The controller a scenario runs when it names none: the paper's AFNNC.
DEFAULT_CONTROLLER = "afnnc"

register_builtins()


def names(*, builtin: bool | None = None) -> tuple[str, ...]:
    """Registered controller names: the built-in ones in table order of docs/method.md §5,
    then the user's own (:func:`register`); ``builtin=True`` / ``False`` selects one group."""
    return tuple(e.name for e in entries() if builtin is None or e.builtin == builtin)


def controller_class(name: str) -> type:
    """The class registered under ``name``; InputError listing valid names otherwise."""
    if not isinstance(name, str):
        raise InputTypeError(f"controller: must be a name string, got {name!r}")
    return entry(name).cls


def param_fields(name: str) -> tuple[str, ...]:
    """Parameter names accepted by :func:`make` for ``name`` (besides ``n_dof``)."""
    return controller_class(name).param_names()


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
