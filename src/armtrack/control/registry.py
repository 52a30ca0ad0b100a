"""The controller registry: one entry per controller, and the parameter layout it declares.

A controller is its module plus one registry entry. The entry names the controller,
its class, its compiled kernel (or None) and the layout of its own parameters; the
Python object's parameter vector (:meth:`ControllerBase.params_vector`) and the
kernel's offsets into that vector are both derived from the layout, so the layout is
written once::

    LAYOUT = ParamLayout(Scalar("gamma_w"), Array("c0", lambda c: c.initial_centres().ravel()))
    I = LAYOUT.index                  # a named tuple of slots, a compile-time constant in @njit

    @njit(cache=True)
    def my_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
        o = 5 * q.shape[0]            # own parameters start after the shared header
        gw = p[o + I.gamma_w]         # a scalar
        oc0 = int(p[o + I.c0])        # an array: its slot holds the array's offset in p

Parameter vector (``n = n_dof``)::

    p[0:5n]            shared header: Λ, K_D, K_s, φ, τ_limit (each (n,))
    p[5n:5n+k]         one slot per declared field: the scalar's value, or the array's offset in p
    p[5n+k:]           the arrays, in declaration order

The built-in controllers are registered from one line each of :data:`BUILTIN_CONTROLLERS`;
a user registers their own with :func:`register` (``armtrack.control.register``), from their own script or
package. The registry is process-wide, like Gymnasium's environment registry.
"""

from __future__ import annotations

import collections
import inspect
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from armtrack.errors import InputError, InputTypeError

__all__ = ["Array", "ControllerEntry", "HEADER", "ParamLayout", "Scalar", "entries", "entry", "register"]

#: The shared header of every parameter vector, each field of shape (n,), in this order.
HEADER = ("lam", "kd", "ks", "phi", "tau_limit")


@dataclass(frozen=True)
class Scalar:
    """A scalar parameter: one slot holding ``value(ctrl)`` (default ``getattr(ctrl, name)``)."""

    name: str
    value: Callable[[Any], float] | None = None

    def get(self, ctrl) -> float:
        return float(getattr(ctrl, self.name) if self.value is None else self.value(ctrl))


@dataclass(frozen=True)
class Array:
    """An array parameter: its slot holds the array's offset in ``p``, its data follow the slots."""

    name: str
    value: Callable[[Any], np.ndarray] | None = None

    def get(self, ctrl) -> np.ndarray:
        v = getattr(ctrl, self.name) if self.value is None else self.value(ctrl)
        return np.ascontiguousarray(v, dtype=np.float64).ravel()


class ParamLayout:
    """The declared layout of a controller's own parameters (see the module docstring).

    Parameters
    ----------
    *fields : Scalar or Array
        In slot order; names must be unique identifiers.
    """

    def __init__(self, *fields: Scalar | Array):
        names = [f.name for f in fields]
        for f in fields:
            if not isinstance(f, (Scalar, Array)):
                raise InputTypeError(f"ParamLayout: fields must be Scalar or Array, got {f!r}")
            if not f.name.isidentifier():
                raise InputError(f"ParamLayout: field name {f.name!r} is not an identifier")
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise InputError(f"ParamLayout: field {dup[0]!r} declared twice")
        self.fields = tuple(fields)
        #: slot of each field relative to the start of the own parameters (``5 n``)
        self.index = collections.namedtuple("ParamIndex", names)(*range(len(fields)))

    def __repr__(self) -> str:
        return f"ParamLayout({', '.join(repr(f) for f in self.fields)})"

    def pack(self, ctrl, n: int) -> np.ndarray:
        """The own part ``p[5n:]`` of ``ctrl``'s parameter vector."""
        slots = np.empty(len(self.fields))
        data = []
        offset = 5 * n + len(self.fields)
        for i, f in enumerate(self.fields):
            if isinstance(f, Scalar):
                slots[i] = f.get(ctrl)
            else:
                arr = f.get(ctrl)
                slots[i] = offset
                offset += arr.size
                data.append(arr)
        return np.concatenate([slots, *data]) if data else slots

    def read(self, p: np.ndarray, n: int) -> dict[str, Any]:
        """Inverse of :meth:`pack` on a whole vector ``p``: ``{name: float or array}``."""
        o = 5 * n
        ends = [int(p[o + i]) for i, f in enumerate(self.fields) if isinstance(f, Array)] + [len(p)]
        out, a = {}, 0
        for i, f in enumerate(self.fields):
            if isinstance(f, Scalar):
                out[f.name] = float(p[o + i])
            else:
                start = int(p[o + i])
                out[f.name] = p[start:ends[a + 1]]
                a += 1
        return out


#: No own parameters.
EMPTY = ParamLayout()


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller.

    Attributes
    ----------
    name : str
        The name ``make``, scenario files and the CLI use.
    cls : type
        The controller class (frozen dataclass; see :class:`armtrack.control.Controller`).
    kernel : numba dispatcher or None
        ``@njit`` function doing what ``cls.step`` does; None runs the controller on the
        plain-Python engine.
    layout : ParamLayout
        The controller's own parameters, after the shared header.
    builtin : bool
    """

    name: str
    cls: type
    kernel: Callable | None
    layout: ParamLayout
    builtin: bool = False


_ENTRIES: dict[str, ControllerEntry] = {}
_BY_CLASS: dict[type, ControllerEntry] = {}

#: Protocol members :func:`register` requires of a class (see ``Controller``).
_REQUIRED = ("name", "init_state", "step", "param_names", "params_vector", "kernel")


def _is_dispatcher(kernel) -> bool:
    return hasattr(kernel, "py_func") and hasattr(kernel, "compile")


def register(cls: type, *, kernel: Callable | None = None, layout: ParamLayout | None = None,
             replace: bool = False, _builtin: bool = False) -> ControllerEntry:
    """Register a controller class under ``cls.name``.

    Parameters
    ----------
    cls : type
        A class implementing :class:`armtrack.control.Controller`, usually a frozen
        dataclass derived from :class:`armtrack.control.ControllerBase` whose fields are
        its parameters (``n_dof`` first).
    kernel : numba ``@njit`` function, optional
        ``kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out)``
        doing what ``cls.step`` does, with ``p = ctrl.params_vector()``. With a kernel the
        controller runs in the compiled loop (compiled once, then cached on disk like the
        built-in ones; use ``@njit(cache=True)`` in a module file). Without one, it runs on
        the plain-Python engine (``engine="reference"``), far slower (``armtrack bench``).
    layout : ParamLayout, optional
        The controller's own parameters in ``p`` after the shared header; default none.
    replace : bool
        Allow replacing an entry of the same name that is not built in (re-running a
        script in one interpreter).

    Returns
    -------
    ControllerEntry
    """
    if not isinstance(cls, type):
        raise InputTypeError(f"register: expects a controller class, got {cls!r}")
    missing = [m for m in _REQUIRED if not hasattr(cls, m)]
    if missing:
        raise InputError(f"register: {cls.__name__} lacks {', '.join(missing)} of the Controller protocol "
                         f"(derive it from armtrack.control.ControllerBase)")
    name = cls.name
    if not isinstance(name, str) or not name.isidentifier():
        raise InputError(f"register: {cls.__name__}.name must be an identifier string, got {name!r}")
    if kernel is not None and not _is_dispatcher(kernel):
        raise InputTypeError(f"register: kernel of {name!r} must be a numba @njit function or None, got {kernel!r}")
    layout = EMPTY if layout is None else layout
    if not isinstance(layout, ParamLayout):
        raise InputTypeError(f"register: layout of {name!r} must be a ParamLayout, got {layout!r}")
    if not _builtin:
        _load_builtins()  # a user's controller comes after the built-in ones, never in their place
    old = _ENTRIES.get(name)
    if old is not None and (old.builtin or not replace):
        raise InputError(f"register: a controller named {name!r} is already registered ({old.cls.__module__}."
                         f"{old.cls.__qualname__})" + ("" if old.builtin else "; pass replace=True"))
    entry_ = ControllerEntry(name, cls, kernel, layout, builtin=_builtin)
    if old is not None:
        _BY_CLASS.pop(old.cls, None)
    _ENTRIES[name] = entry_
    _BY_CLASS[cls] = entry_
    return entry_


def entries() -> tuple[ControllerEntry, ...]:
    """Every registered controller, built-in ones first (in the table order of docs/method.md §5)."""
    _load_builtins()
    return tuple(_ENTRIES.values())


def names() -> tuple[str, ...]:
    """Registered names, built-in ones first; answered from :data:`BUILTIN_CONTROLLERS`
    without importing the controllers (and numba) while no user controller is registered."""
    if not _ENTRIES:
        return tuple(row[0] for row in BUILTIN_CONTROLLERS)
    return tuple(_ENTRIES)


def entry(name_or_cls) -> ControllerEntry:
    """The entry of a controller name, class or instance; InputError listing the names otherwise."""
    _load_builtins()
    if isinstance(name_or_cls, str):
        try:
            return _ENTRIES[name_or_cls]
        except KeyError:
            raise InputError(f"controller: unknown name {name_or_cls!r}; valid names: {', '.join(_ENTRIES)}") from None
    cls = name_or_cls if isinstance(name_or_cls, type) else type(name_or_cls)
    for c in cls.__mro__:
        if c in _BY_CLASS:
            return _BY_CLASS[c]
    raise InputError(f"controller: class {cls.__qualname__} is not registered; call armtrack.control.register({cls.__name__}, ...)")


def kernel_key(kernel) -> str:
    """A short stable key of a kernel's code, for naming the compiled loop that calls it
    (so that editing a kernel does not reuse a loop compiled, and cached, with the old one)."""
    import hashlib

    f = kernel.py_func
    code = f.__code__
    h = hashlib.sha256()
    for part in (f.__module__, f.__qualname__, code.co_code, repr(code.co_consts), repr(code.co_names)):
        h.update(part if isinstance(part, bytes) else str(part).encode())
    try:
        h.update(inspect.getsource(f).encode())
    except (OSError, TypeError):
        pass
    return h.hexdigest()[:12]


#: The built-in controllers, one line each: name, module of ``armtrack.control``, and in
#: it the class, the kernel and the parameter layout (``None``: no own parameters). A new
#: built-in controller is its module plus one line here.
BUILTIN_CONTROLLERS = (
    ("pd", "classical", "PD", "pd_kernel", "PD_LAYOUT"),
    ("ctc", "classical", "CTC", "ctc_kernel", None),
    ("smc", "classical", "SMC", "smc_kernel", None),
    ("ntsm", "ntsm", "NTSM", "ntsm_kernel", "LAYOUT"),
    ("rbf", "rbf", "RBF", "rbf_kernel", "LAYOUT"),
    ("afnnc", "afnnc", "AFNNC", "afnnc_kernel", "LAYOUT"),
)


def _load_builtins() -> None:
    """Register the built-in controllers on first use (their modules import numba)."""
    if not _ENTRIES:
        register_builtins()


def register_builtins() -> None:
    """Register the built-in controllers of :data:`BUILTIN_CONTROLLERS`."""
    import importlib

    for name, module, cls_name, kernel_name, layout_name in BUILTIN_CONTROLLERS:
        mod = importlib.import_module(f"armtrack.control.{module}")
        cls = getattr(mod, cls_name)
        if cls.name != name:
            raise RuntimeError(f"BUILTIN_CONTROLLERS: {module}.{cls_name}.name is {cls.name!r}, listed as {name!r}")
        register(cls, kernel=getattr(mod, kernel_name),
                 layout=EMPTY if layout_name is None else getattr(mod, layout_name), _builtin=True)
