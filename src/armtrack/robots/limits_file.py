"""MoveIt's ``joint_limits.yaml`` read into :func:`~armtrack.robots.from_urdf`'s ``limits=``.

The file (``moveit_config/config/joint_limits.yaml``) holds, per joint under
``joint_limits:``, ``has_velocity_limits``/``max_velocity`` [rad/s],
``has_acceleration_limits``/``max_acceleration`` [rad/s²], ``has_jerk_limits``/``max_jerk``
[rad/s³] and ``has_position_limits``/``min_position``/``max_position`` [rad]; a value is
taken only where its ``has_…`` flag is true. Other keys (``has_effort_limits``,
``max_effort``, MoveIt's scaling factors) are read but not used. It is data: read with
``yaml.safe_load``, never evaluated.
"""

from __future__ import annotations

import math
from pathlib import Path

from armtrack._files import missing_file
from armtrack.errors import InputError

__all__ = ["read_joint_limits"]

#: ``has_… flag -> ((file key, limits= key), ...)``.
_GROUPS = {
    "has_velocity_limits": (("max_velocity", "velocity"),),
    "has_acceleration_limits": (("max_acceleration", "acceleration"),),
    "has_jerk_limits": (("max_jerk", "jerk"),),
    "has_position_limits": (("min_position", "lower"), ("max_position", "upper")),
}
_KNOWN = set(_GROUPS) | {k for pairs in _GROUPS.values() for k, _ in pairs} | {
    "has_effort_limits", "max_effort", "angle_wraparound"}


def read_joint_limits(path, name: str = "limits_file") -> dict[str, dict[str, float]]:
    """``joint name -> {lower, upper, velocity, acceleration, jerk}`` from a MoveIt
    ``joint_limits.yaml`` (only the limits its flags declare).

    Raises
    ------
    InputError
        Missing or unreadable file, not YAML, no ``joint_limits`` table, or a bad value:
        one line naming the joint and the key.
    """
    import yaml

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{name}: joint limits {missing_file(p)}")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{name}: cannot read {str(p)!r}: {exc}") from None
    except yaml.YAMLError as exc:
        first = " ".join(str(exc).split())
        raise InputError(f"{name}: {str(p)!r} is not valid YAML: {first}") from None
    table = data.get("joint_limits") if isinstance(data, dict) else None
    if not isinstance(table, dict) or not table:
        raise InputError(f"{name}: {str(p)!r} must hold a 'joint_limits:' table of joints (MoveIt's joint_limits.yaml)")
    out: dict[str, dict[str, float]] = {}
    for joint, spec in table.items():
        where = f"{name}: {str(p)!r}: joint_limits.{joint}"
        if not isinstance(spec, dict):
            raise InputError(f"{where}: must be a table of has_*/max_* keys, got {spec!r}")
        for key in spec:
            if key not in _KNOWN:
                raise InputError(f"{where}.{key}: unknown key; known: {', '.join(sorted(_KNOWN))}")
        limits: dict[str, float] = {}
        for flag, pairs in _GROUPS.items():
            on = spec.get(flag, False)
            if not isinstance(on, bool):
                raise InputError(f"{where}.{flag}: must be true or false, got {on!r}")
            if not on:
                continue
            for key, dest in pairs:
                v = spec.get(key)
                if v is None:
                    raise InputError(f"{where}.{key}: must be given, since {flag} is true")
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise InputError(f"{where}.{key}: must be a finite number, got {v!r}")
                if dest in ("velocity", "acceleration", "jerk") and not v > 0:
                    raise InputError(f"{where}.{key}: must be > 0, got {v!r}")
                limits[dest] = float(v)
        if "lower" in limits and not limits["lower"] < limits["upper"]:
            raise InputError(f"{where}.min_position: must be < max_position = {limits['upper']!r}, got {limits['lower']!r}")
        if limits:
            out[str(joint)] = limits
    return out
