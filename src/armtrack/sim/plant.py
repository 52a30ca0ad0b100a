"""The plant of docs/method.md §3: M(q) ddq + C(q, dq) dq + G(q) + f(dq) + d(t) = τ.

Rigid-body terms come from the robot (Pinocchio) with its *current* payload; friction
and disturbance are described by the frozen :class:`PlantSpec`. What may change during a
run lives in a :class:`PlantState`, and timed :class:`Event`\\ s replace one of its fields
without telling the controller::

    f_i(dq) = k_f (c_s Fc_i tanh(dq_i / v_s) + v_s' Fv_i dq_i)
    d_i(t)  = s_d A_i sin(ω_i t + φ_i) + d_step,i

with ``k_f`` the friction coefficient, ``c_s``/``v_s'`` the Coulomb and viscous scales,
``s_d`` the disturbance scale and ``d_step`` a step disturbance held until changed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from armtrack._validate import joint_vector, unknown_name
from armtrack.errors import InputError

__all__ = [
    "PlantSpec",
    "PlantState",
    "Event",
    "EVENT_KINDS",
    "VECTOR_EVENT_KINDS",
    "friction_torque",
    "disturbance_torque",
    "friction_closed_form",
    "disturbance_closed_form",
    "true_robot",
]

#: What an event may change: each kind is a field of :class:`PlantState` (the one place
#: event kinds are defined; the scenario schema and both engines read them from here).
#: ``disturbance_step_nm`` takes one value per joint, the others one scalar.
EVENT_KINDS = (
    "friction_coefficient",
    "payload_mass_kg",
    "disturbance_scale",
    "coulomb_scale",
    "viscous_scale",
    "disturbance_step_nm",
)
#: Event kinds whose value is a per-joint vector.
VECTOR_EVENT_KINDS = ("disturbance_step_nm",)
#: Event kinds whose value must be >= 0.
_NONNEGATIVE = ("friction_coefficient", "payload_mass_kg", "coulomb_scale", "viscous_scale")


def _vec(value, name: str, n: int) -> np.ndarray:
    v = joint_vector(value, name, n)
    v.flags.writeable = False
    return v


@dataclass(frozen=True)
class Event:
    """At ``time_s``, set ``kind`` (one of :data:`EVENT_KINDS`) to ``value``.

    ``value`` is a scalar, or for ``disturbance_step_nm`` one value per joint [N·m] (a
    scalar is applied to every joint). The change takes effect at the first control
    instant ``t_k >= time_s`` (the plant's parameters are constant within a control
    period) and holds until another event of the same kind.
    """

    time_s: float
    kind: str
    value: float | tuple[float, ...]

    def __post_init__(self):
        if self.kind not in EVENT_KINDS:
            raise InputError(unknown_name("kind", "event kind", self.kind, EVENT_KINDS))
        if not np.isfinite(self.time_s) or self.time_s < 0:
            raise InputError(f"event time_s: must be finite and >= 0, got {self.time_s!r}")
        v = np.asarray(self.value, dtype=float)
        if self.kind in VECTOR_EVENT_KINDS:
            if v.ndim > 1:
                raise InputError(f"event {self.kind}: must be one value per joint, got shape {v.shape}")
            object.__setattr__(self, "value", float(v) if v.ndim == 0 else tuple(float(x) for x in v))
        elif v.ndim != 0:
            raise InputError(f"event {self.kind}: must be one number, got {self.value!r}")
        else:
            object.__setattr__(self, "value", float(v))
        if not np.all(np.isfinite(v)):
            raise InputError(f"event value: must be finite, got {self.value!r}")
        if self.kind in _NONNEGATIVE and v < 0:
            raise InputError(f"event {self.kind}: must be >= 0, got {self.value!r}")

    def as_dict(self) -> dict:
        value = list(self.value) if isinstance(self.value, tuple) else float(self.value)
        return {"time_s": float(self.time_s), "kind": self.kind, "value": value}


@dataclass(frozen=True)
class PlantSpec:
    """Friction, disturbance, payload and saturation of the simulated plant.

    Parameters
    ----------
    n_dof : int
    coulomb_nm : (n,) Coulomb friction Fc [N·m]
    viscous_nms : (n,) viscous friction Fv [N·m·s/rad]
    stribeck_velocity : smoothing velocity v_s of ``tanh(dq / v_s)`` [rad/s], > 0
    friction_coefficient : k_f, scales the whole friction torque
    coulomb_scale, viscous_scale : scale the Coulomb and the viscous term alone (>= 0)
    disturbance_amplitude_nm, disturbance_frequency_rad_s, disturbance_phase_rad : (n,)
        ``d_i(t) = A_i sin(ω_i t + φ_i)`` [N·m]
    disturbance_scale : multiplies the sinusoidal d(t) (events may change it)
    disturbance_step_nm : (n,) constant disturbance torque added to d(t) [N·m]
    payload_mass_kg : true payload at the start; None = the robot's nominal payload
    saturate : clip τ at the robot's effort limits
    link_mass_scale : (n,) model error: the true mass of link i is ``link_mass_scale[i]``
        times the nominal one, its rotational inertia about its centre of mass scaled
        with it (a uniformly denser link), > 0; default ones (the controller's model is exact)
    com_offset_m : (n, 3) model error: added to each link's centre of mass, in that
        link's joint frame [m]; default zeros
    """

    n_dof: int
    coulomb_nm: np.ndarray = None
    viscous_nms: np.ndarray = None
    stribeck_velocity: float = 0.02
    friction_coefficient: float = 1.0
    coulomb_scale: float = 1.0
    viscous_scale: float = 1.0
    disturbance_amplitude_nm: np.ndarray = None
    disturbance_frequency_rad_s: np.ndarray = None
    disturbance_phase_rad: np.ndarray = None
    disturbance_scale: float = 1.0
    disturbance_step_nm: np.ndarray = None
    payload_mass_kg: float | None = None
    saturate: bool = True
    link_mass_scale: np.ndarray = None
    com_offset_m: np.ndarray = None

    def __post_init__(self):
        n = self.n_dof
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"n_dof: must be a positive integer, got {n!r}")
        for name in (
            "coulomb_nm",
            "viscous_nms",
            "disturbance_amplitude_nm",
            "disturbance_frequency_rad_s",
            "disturbance_phase_rad",
            "disturbance_step_nm",
        ):
            value = getattr(self, name)
            object.__setattr__(self, name, _vec(0.0 if value is None else value, name, n))
        for name in ("coulomb_nm", "viscous_nms"):
            v = getattr(self, name)
            bad = np.flatnonzero(v < 0)
            if bad.size:
                raise InputError(f"{name}[{bad[0]}]: must be >= 0, got {v[bad[0]]}")
        if not (np.isfinite(self.stribeck_velocity) and self.stribeck_velocity > 0):
            raise InputError(f"stribeck_velocity: must be > 0, got {self.stribeck_velocity!r}")
        for name in ("friction_coefficient", "coulomb_scale", "viscous_scale"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"{name}: must be >= 0, got {v!r}")
        if not np.isfinite(self.disturbance_scale):
            raise InputError(f"disturbance_scale: must be finite, got {self.disturbance_scale!r}")
        if self.payload_mass_kg is not None and not (np.isfinite(self.payload_mass_kg) and self.payload_mass_kg >= 0):
            raise InputError(f"payload_mass_kg: must be >= 0, got {self.payload_mass_kg!r}")
        scale = _vec(1.0 if self.link_mass_scale is None else self.link_mass_scale, "link_mass_scale", n)
        bad = np.flatnonzero(~(scale > 0))
        if bad.size:
            raise InputError(f"link_mass_scale[{bad[0]}]: must be > 0, got {scale[bad[0]]}")
        object.__setattr__(self, "link_mass_scale", scale)
        off = np.zeros((n, 3)) if self.com_offset_m is None else np.array(self.com_offset_m, dtype=float)
        if off.shape != (n, 3):
            raise InputError(f"com_offset_m: must have shape ({n}, 3) (one [x, y, z] per link), got shape {off.shape}")
        if not np.isfinite(off).all():
            i, j = (int(v) for v in np.argwhere(~np.isfinite(off))[0])
            raise InputError(f"com_offset_m[{i}][{j}]: must be finite, got {off[i, j]}")
        off.flags.writeable = False
        object.__setattr__(self, "com_offset_m", off)

    @property
    def has_model_error(self) -> bool:
        """True if the true links differ from the controller's nominal model."""
        return bool(np.any(self.link_mass_scale != 1.0) or np.any(self.com_offset_m != 0.0))

    def replace(self, **changes) -> "PlantSpec":
        return replace(self, **changes)

    def initial_state(self, nominal_payload_kg: float) -> "PlantState":
        """The plant's changeable parameters at t = 0 (payload: ours, else the robot's)."""
        return PlantState(
            friction_coefficient=float(self.friction_coefficient),
            payload_mass_kg=float(nominal_payload_kg if self.payload_mass_kg is None else self.payload_mass_kg),
            disturbance_scale=float(self.disturbance_scale),
            coulomb_scale=float(self.coulomb_scale),
            viscous_scale=float(self.viscous_scale),
            disturbance_step_nm=tuple(float(x) for x in self.disturbance_step_nm),
        )


@dataclass(frozen=True)
class PlantState:
    """The plant parameters events may change (one field per kind of :data:`EVENT_KINDS`)."""

    friction_coefficient: float
    payload_mass_kg: float
    disturbance_scale: float
    coulomb_scale: float
    viscous_scale: float
    disturbance_step_nm: tuple[float, ...]

    def apply(self, event: Event) -> "PlantState":
        """The state after ``event`` (a scalar step disturbance applies to every joint)."""
        value = event.value
        if event.kind in VECTOR_EVENT_KINDS:
            n = len(self.disturbance_step_nm)
            value = tuple(float(x) for x in joint_vector(value, f"event {event.kind}", n))
        return replace(self, **{event.kind: value})


def true_robot(robot, spec: PlantSpec):
    """The robot the plant really is: ``robot`` with ``spec``'s link model error applied
    (its payload bookkeeping unchanged); ``robot`` itself when there is none.

    Each link's spatial inertia is rebuilt by Pinocchio from (s·m, c + δc, s·I_c): mass
    and rotational inertia about the centre of mass scaled by s, the centre of mass moved
    by δc. The controller keeps seeing ``robot`` (docs/method.md §3).
    """
    if not spec.has_model_error:
        return robot
    import dataclasses

    import pinocchio as pin

    base = pin.Model(robot.base_model)
    for i in range(robot.dof):
        Y = base.inertias[i + 1]
        s = float(spec.link_mass_scale[i])
        base.inertias[i + 1] = pin.Inertia(
            s * Y.mass, np.asarray(Y.lever, dtype=float) + spec.com_offset_m[i], s * np.asarray(Y.inertia, dtype=float)
        )
    return dataclasses.replace(robot, base_model=base)


def friction_closed_form(kf, coulomb_scale, viscous_scale, fc, fv, v_s, dq):
    """Friction ``k_f (c_s Fc tanh(dq / v_s) + c_v Fv dq)`` [N·m] (docs/method.md §3).

    Written once for both engines: numpy arrays (the reference engine) or per-joint
    scalars (compiled with numba inside the compiled loop).
    """
    return kf * (coulomb_scale * fc * np.tanh(dq / v_s) + viscous_scale * fv * dq)


def disturbance_closed_form(scale, amplitude, frequency, phase, step, t):
    """Disturbance ``s_d A sin(ω t + φ) + d_step`` [N·m] (docs/method.md §3); arrays or scalars."""
    return scale * amplitude * np.sin(frequency * t + phase) + step


def friction_torque(spec: PlantSpec, state: PlantState, dq: np.ndarray) -> np.ndarray:
    """``k_f (c_s Fc tanh(dq / v_s) + c_v Fv dq)`` [N·m] of the plant ``spec`` in ``state``."""
    return friction_closed_form(state.friction_coefficient, state.coulomb_scale, state.viscous_scale,
                                spec.coulomb_nm, spec.viscous_nms, spec.stribeck_velocity, dq)


def disturbance_torque(spec: PlantSpec, state: PlantState, t: float) -> np.ndarray:
    """``s_d A sin(ω t + φ) + d_step`` [N·m] of the plant ``spec`` in ``state``."""
    return disturbance_closed_form(state.disturbance_scale, spec.disturbance_amplitude_nm,
                                   spec.disturbance_frequency_rad_s, spec.disturbance_phase_rad,
                                   np.asarray(state.disturbance_step_nm), t)
