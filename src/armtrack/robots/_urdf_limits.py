"""A URDF chain's limits (private, for :mod:`armtrack.robots.urdf`): the model's position,
velocity and effort limits with ``limits=`` and a limits file over them, where each came
from, the acceleration and jerk limits a URDF cannot hold, and the check that every chain
joint ends with finite position, velocity and effort limits.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from armtrack.errors import InputError, InputTypeError

_LIMIT_KEYS = ("lower", "upper", "velocity", "effort", "acceleration", "jerk")
_RATE_KEYS = ("acceleration", "jerk")  # not in a Pinocchio model: Robot.acceleration_limit, jerk_limit


def _apply_limits(model: pin.Model, limits, chain_names: list[str]):
    """Limit arrays of the reduced ``model``, with the overrides in ``limits`` applied."""
    lo = np.array(model.lowerPositionLimit, dtype=float)
    hi = np.array(model.upperPositionLimit, dtype=float)
    vel = np.array(model.upperVelocityLimit, dtype=float)
    eff = np.array(model.upperEffortLimit, dtype=float)
    if limits is None:
        return lo, hi, vel, eff
    if not isinstance(limits, dict):
        raise InputTypeError(f"limits: must be a table joint name -> {{lower, upper, velocity, effort}}, got {limits!r}")
    for jname, spec in limits.items():
        if jname not in chain_names:
            raise InputError(f"limits: must name chain joints ({', '.join(chain_names)}), got {jname!r}")
        if not isinstance(spec, dict) or not spec:
            raise InputTypeError(f"limits[{jname!r}]: must be a table with keys {', '.join(_LIMIT_KEYS)}, got {spec!r}")
        k = chain_names.index(jname)
        for key, value in spec.items():
            if key not in _LIMIT_KEYS:
                raise InputError(f"limits[{jname!r}]: keys must be among {', '.join(_LIMIT_KEYS)}, got {key!r}")
            if isinstance(value, (bool, str)) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise InputTypeError(f"limits[{jname!r}].{key}: must be a number, got {value!r}")
            if key not in _RATE_KEYS:
                {"lower": lo, "upper": hi, "velocity": vel, "effort": eff}[key][k] = float(value)
    return lo, hi, vel, eff


def _merge_limits(model: pin.Model, chain_names: list[str], continuous, limits, limits_file, p: Path):
    """``limits=`` over the ``limits_file`` values of the chain joints, and each limit's
    origin: ``key -> [origin per chain joint]`` (``URDF``, ``limits file``, ``limits=``,
    ``none``; ``published`` is set later for the shipped Panda's rates)."""
    n = len(chain_names)
    origins = {key: ["URDF"] * n for key in ("lower", "upper", "velocity", "effort")}
    origins.update({key: ["none"] * n for key in _RATE_KEYS})
    for k, jname in enumerate(chain_names):
        if jname in continuous:
            origins["lower"][k] = origins["upper"][k] = "none (continuous)"
    merged: dict = {}
    if limits_file is not None:
        from .limits_file import read_joint_limits

        table = read_joint_limits(limits_file)
        for jname, spec in table.items():
            if not model.existJointName(jname) and not model.existFrame(jname, pin.FrameType.FIXED_JOINT):
                raise InputError(f"limits_file: {str(limits_file)!r}: joint_limits.{jname}: no such joint in URDF '{p}'; "
                                 f"joints: {', '.join(model.names[1:])}")
            if jname in chain_names:
                merged[jname] = dict(spec)
                for key in spec:
                    origins[key][chain_names.index(jname)] = "limits file"
    if limits is None:
        return (merged or None), origins
    if not isinstance(limits, dict):
        return limits, origins  # _apply_limits names the mistake
    for jname, spec in limits.items():
        if isinstance(spec, dict) and jname in chain_names:
            merged[jname] = {**merged.get(jname, {}), **spec}
            for key in spec:
                if key in origins:
                    origins[key][chain_names.index(jname)] = "limits="
        else:
            merged[jname] = spec  # _apply_limits names the mistake
    return merged, origins


def _rate_limits(p: Path, limits, chain_names: list[str], by: str = "limits="):
    """``(acceleration, jerk, source)``: each ``(n,)`` with inf where none, or None when no
    joint has one; the shipped Panda's published values, then ``limits=`` overrides."""
    n = len(chain_names)
    rates = {key: np.full(n, np.inf) for key in _RATE_KEYS}
    source = "URDF: velocity only (a URDF holds no acceleration or jerk limits)"
    from . import panda_urdf_path  # the package's own file, so resolved paths compare

    if p.resolve() == panda_urdf_path().resolve():
        from armtrack._files import read_toml

        data = read_toml(panda_urdf_path().parent / "limits.toml", "limits.toml")
        for key, table in (("acceleration", "acceleration_rad_s2"), ("jerk", "jerk_rad_s3")):
            for k, jname in enumerate(chain_names):
                if jname in data[table]:
                    rates[key][k] = float(data[table][jname])
        source = data["source"]
    given = []
    for jname, spec in (limits or {}).items():
        for key in _RATE_KEYS:
            if key in spec:
                value = float(spec[key])
                if not value > 0:
                    raise InputError(f"limits[{jname!r}].{key}: must be > 0 (inf for none), got {value!r}")
                rates[key][chain_names.index(jname)] = value
                given.append(key)
    if given:
        source += "; " + " and ".join(sorted(set(given))) + f" limits overridden by {by}"
    acc, jerk = (rates[key] if np.isfinite(rates[key]).any() else None for key in _RATE_KEYS)
    return acc, jerk, source


def _check_limits(p: Path, chain_names, kinds, lo, hi, vel, eff, continuous=()) -> None:
    for k, name in enumerate(chain_names):
        unit = "m" if kinds[k] == "prismatic" else "rad"
        fix = f"; give it with limits={{{name!r}: {{...}}}}"
        bounded = name in continuous or (np.isfinite(lo[k]) and np.isfinite(hi[k]))
        if not (bounded and lo[k] < hi[k]):
            raise InputError(
                f"limits[{name!r}] (joint {k + 1}): position range must be finite with lower < upper, "
                f"got [{lo[k]:.6g}, {hi[k]:.6g}] {unit} in URDF '{p}'{fix}"
            )
        for what, arr, u in (("velocity", vel, f"{unit}/s"), ("effort", eff, "N" if unit == "m" else "N·m")):
            if not (np.isfinite(arr[k]) and arr[k] > 0.0):
                raise InputError(
                    f"limits[{name!r}] (joint {k + 1}): {what} limit must be > 0 {u}, got {arr[k]:.6g} "
                    f"(missing or zero in URDF '{p}'){fix}"
                )
