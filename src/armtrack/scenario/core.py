"""Scenario files: one TOML file describes one closed-loop run, completely.

A scenario names the robot, the reference (planner + waypoints), the controller and its
parameters, the plant (friction, payload, disturbance), timed events, the initial state
and the timing. :func:`load_scenario` validates it (pydantic) and :func:`resolve` turns
it into live objects; :meth:`Scenario.resolved_dict` gives the same scenario with every
default filled in, so that writing it back and running it again reproduces the run bit
for bit. Every run is independent and deterministic: the scenario is all it needs.

Example (``examples/planar2_load_change.toml``)::

    robot = "planar2"
    duration_s = 22.0
    [reference]
    method = "bspline5"
    segment_s = 2.0
    waypoints = [[0, 0], [0.6, -0.4], ...]
    [initial]
    q_offset = [0.05, -0.05]
    [gains]                  # shared by every controller of a comparison
    lam = 50.0
    [controller]
    name = "afnnc"
    gamma_w = 1e5
    [[events]]
    time_s = 5.0
    kind = "payload_mass_kg"
    value = 3.0

A drawn plant of a study (:mod:`armtrack.studies`) may differ from the controller's
nominal model: ``[plant.model_error]`` holds ``link_mass_scale`` (per link, inertia
scaled with the mass) and ``com_offset_m`` (per link ``[x, y, z]`` in its joint frame).

The reference must stay inside the robot's position limits on its whole curve, not only at
the waypoints (checked exactly); a scenario that means to run one that does not says
``allow_limit_violation = true``, and its results then say ``reference_outside_limits``.
Two events of one kind at one control instant, metric windows that start at or after the
end of the run or end after it, and a ``log_every`` that would leave a metric window without
a logged sample are refused; so is an initial velocity ``initial.dq`` beyond a joint's
velocity limit (as ``initial.q`` outside its position limits, whatever
``allow_limit_violation`` says: that key is about the reference).

Errors name the key path and the value (``controller.gamma_w: must be > 0, got -1``);
unknown keys and names are rejected with the closest valid one suggested.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armtrack import control, robots
from armtrack._validate import did_you_mean, joint_vector, unknown_name
from armtrack.errors import ArmtrackError, InputError, PositionLimitError, SimulationError
from armtrack.planning import Trajectory, plan
from armtrack.robots.continuous import unwrap_note, unwrap_waypoints
from armtrack.scenario.plants import default_plant
from armtrack.scenario.schema import (SHARED_GAINS, ControllerModel, RobotModel, ScenarioError, ScenarioModel,
                                      parse_scenario, read_scenario)
from armtrack.sim.plant import VECTOR_EVENT_KINDS, Event, PlantSpec
from armtrack.sim.simulator import SimOptions, event_steps, simulate

__all__ = ["Scenario", "ScenarioError", "load_scenario", "parse_scenario", "resolve", "SHARED_GAINS", "toml_safe"]


def load_scenario(path) -> "Scenario":
    """Read, validate and resolve a scenario TOML file."""
    return resolve(read_scenario(path), base_dir=Path(path).parent)


# ------------------------------------------------------------------------------ resolving
def _vec(value, where: str, n: int) -> np.ndarray | None:
    if value is None:
        return None
    try:
        return joint_vector(value, where, n)
    except InputError as exc:
        raise ScenarioError(str(exc)) from None


_PACKAGE_PREFIX = robots.PACKAGE_PREFIX


def _load_robot(name, base_dir: Path | None):
    if isinstance(name, RobotModel):
        return robots.from_urdf(
            robots.urdf_path(name.urdf, base_dir), tool_frame=name.tool_frame, joints=name.joints,
            locked=dict(name.locked), limits={k: dict(v) for k, v in name.limits.items()} or None,
        )
    if name.endswith(".urdf"):
        return robots.from_urdf(robots.urdf_path(name, base_dir))
    if name.lower() not in robots.names():
        raise ScenarioError(
            unknown_name("robot", "robot", name, robots.names()) + ", a .urdf path or a table {urdf = \"...\"}"
        )
    return robots.load(name)


def _reraise(where: str, exc: ArmtrackError):
    """Prefix a controller's own message (``gamma_w: must be > 0, got -1``) with its table
    (``[gains]`` for the shared gains)."""
    key = str(exc).split(":", 1)[0].split("[", 1)[0]
    raise ScenarioError(f"{'gains' if key in SHARED_GAINS else where}.{exc}") from None


def _controller(name: str, n: int, gains: dict, own: dict, robot, where: str = "controller") -> control.ControllerBase:
    if name not in control.names():
        raise ScenarioError(unknown_name("controller.name", "controller", name, control.names()))
    allowed = set(control.param_fields(name)) - set(SHARED_GAINS)
    for key in own:
        if key not in allowed:
            tip = did_you_mean(key, sorted(allowed | set(SHARED_GAINS))) or f"; valid keys: {', '.join(sorted(allowed))}"
            if key in SHARED_GAINS:
                raise ScenarioError(f"{where}.{key}: shared gains belong in [gains] so every controller uses them")
            raise ScenarioError(f"{where}.{key}: unknown key for controller {name!r}{tip}")
    params = dict(gains)
    if params.get("tau_limit") == "effort":
        params["tau_limit"] = robot.effort_limit
    params.update(own)
    try:
        return control.make(name, n, **params)
    except ArmtrackError as exc:
        _reraise(where, exc)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated, resolved scenario: everything one run needs, and nothing else."""

    model: ScenarioModel
    robot: Any
    reference: Trajectory
    controller: Any
    plant: PlantSpec
    events: tuple[Event, ...]
    q0: np.ndarray
    dq0: np.ndarray
    options: SimOptions
    base_dir: Path | None = field(default=None, repr=False)
    #: The reference leaves the robot's position limits somewhere (only possible with
    #: ``allow_limit_violation = true``; without it such a scenario is refused).
    reference_outside_limits: bool = False
    #: The line saying which waypoints of continuous joints were unwrapped the short way
    #: (``continuous = "shortest"``, the default), or None when none moved.
    unwrap_note: str | None = None

    @property
    def name(self) -> str:
        return self.model.name

    @property
    def files_read(self) -> tuple[Path, ...]:
        """Absolute paths of the files a run of this scenario reads (its URDF, if any;
        meshes are never read): a study records their contents' hashes."""
        r = self.model.robot
        urdf = r.urdf if isinstance(r, RobotModel) else (r if r.endswith(".urdf") else None)
        return () if urdf is None else (robots.urdf_path(urdf, self.base_dir),)

    def run(self, *, progress=None, engine: str | None = None, raise_on_failure: bool = True):
        """Simulate the scenario (see :func:`armtrack.sim.simulate`; with
        ``raise_on_failure=False`` a diverged run returns its partial result).

        The result's ``info["reference_outside_limits"]`` says whether the reference
        itself left the robot's position limits (:attr:`reference_outside_limits`).
        """
        try:
            result = simulate(
                self.robot, self.reference, self.controller, plant=self.plant, events=self.events,
                q0=self.q0, dq0=self.dq0, options=self.options, engine=engine or self.model.engine,
                progress=progress, raise_on_failure=raise_on_failure,
            )
        except SimulationError as exc:
            if exc.partial is not None:
                exc.partial.info["reference_outside_limits"] = self.reference_outside_limits
            raise
        result.info["reference_outside_limits"] = self.reference_outside_limits
        return result

    def with_controller(self, name: str) -> "Scenario":
        """The same scenario with another controller: shared [gains], that controller's
        own parameters from ``[controller]`` (if it is the one named there) and from
        ``[controller_params.<name>]``, else its defaults."""
        m = self.model
        own = dict(m.controller_params.get(name, {}))
        if m.controller.name == name:
            own = {**(m.controller.model_extra or {}), **own}
        new_model = m.model_copy(update={"controller": ControllerModel(name=name, **own)})
        return resolve(new_model, base_dir=self.base_dir)

    def resolved_dict(self) -> dict:
        """The scenario with every default filled in (write it as TOML to re-run it)."""
        m = self.model
        ctrl = self.controller
        params = {}
        for key in control.param_fields(ctrl.name):
            v = getattr(ctrl, key)
            if v is None:
                continue
            params[key] = v.tolist() if isinstance(v, np.ndarray) else v
        gains = {k: params.pop(k) for k in SHARED_GAINS if k in params}
        gains = {k: (v if not isinstance(v, list) or len(set(v)) > 1 else v[0]) for k, v in gains.items()}
        for k, v in list(gains.items()):
            if isinstance(v, float) and math.isinf(v):
                gains[k] = "inf"
        p = self.plant
        plant = {
            "coulomb_nm": p.coulomb_nm.tolist(),
            "viscous_nms": p.viscous_nms.tolist(),
            "stribeck_velocity": p.stribeck_velocity,
            "friction_coefficient": p.friction_coefficient,
            "coulomb_scale": p.coulomb_scale,
            "viscous_scale": p.viscous_scale,
            "disturbance_amplitude_nm": p.disturbance_amplitude_nm.tolist(),
            "disturbance_frequency_rad_s": p.disturbance_frequency_rad_s.tolist(),
            "disturbance_phase_rad": p.disturbance_phase_rad.tolist(),
            "disturbance_scale": p.disturbance_scale,
            "disturbance_step_nm": p.disturbance_step_nm.tolist(),
            "payload_mass_kg": self.robot.payload_mass_kg if p.payload_mass_kg is None else p.payload_mass_kg,
            "saturate": p.saturate,
        }
        if p.has_model_error:
            plant["model_error"] = {"link_mass_scale": p.link_mass_scale.tolist(), "com_offset_m": p.com_offset_m.tolist()}
        ref = {
            "method": self.reference.method,
            "times_s": self.reference.times.tolist(),
            "waypoints": self.reference.waypoints.tolist(),
        }
        for key in ("v0", "vf", "a0", "af"):
            v = getattr(m.reference, key)
            ref[key] = [0.0] * self.robot.dof if v is None else list(v)
        metrics = m.metrics.model_dump()
        metrics = {k: v for k, v in metrics.items() if v is not None}
        # other controllers' own parameters, resolved, so that a comparison re-runs too
        others = {}
        for cname in m.controller_params:
            if cname == ctrl.name:
                continue  # merged into [controller] above
            other = self.with_controller(cname).controller
            others[cname] = {
                k: (v.tolist() if isinstance(v, np.ndarray) else v)
                for k in control.param_fields(cname)
                if k not in SHARED_GAINS and (v := getattr(other, k)) is not None
            }
        out = {
            "name": m.name,
            "robot": self._robot_entry(),
            "armature_kgm2": self.robot.armature.tolist(),
            "duration_s": m.duration_s,
            "control_dt_s": m.control_dt_s,
            "substeps": m.substeps,
            "log_every": m.log_every,
            "position_margin_rad": m.position_margin_rad,
            "engine": m.engine,
            "reference": ref,
            "initial": {"q": self.q0.tolist(), "dq": self.dq0.tolist()},
            "gains": gains,
            "controller": {"name": ctrl.name, **params},
            "plant": plant,
            "events": [e.as_dict() for e in self.events],
            "metrics": metrics,
        }
        if others:
            out["controller_params"] = others
        if m.allow_limit_violation:  # written only when set: every other scenario keeps its hash
            out["allow_limit_violation"] = True
        if m.continuous != "shortest":  # the waypoints written are the unwrapped ones otherwise
            out["continuous"] = m.continuous
        return out

    def _robot_entry(self):
        """``robot`` as written back: URDF paths made absolute, so it re-runs from any folder."""
        r = self.model.robot
        if isinstance(r, RobotModel):
            out = {k: v for k, v in r.model_dump().items() if v not in (None, {}, [])}
            if not r.urdf.startswith(_PACKAGE_PREFIX):  # package:// already re-runs anywhere
                out["urdf"] = str(robots.urdf_path(r.urdf, self.base_dir))
            return out
        if r.endswith(".urdf") and not r.startswith(_PACKAGE_PREFIX):
            return str(robots.urdf_path(r, self.base_dir))
        return r

    def to_toml(self) -> str:
        import tomli_w

        return tomli_w.dumps(toml_safe(self.resolved_dict()))


def toml_safe(obj):
    """``obj`` with what TOML cannot hold made TOML-safe (recursively)."""
    if isinstance(obj, dict):
        return {k: toml_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [toml_safe(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and math.isinf(obj):
        return "inf"
    return obj


def _gain_value(v):
    """TOML has no inf literal in every writer: the string "inf" stands for it."""
    if isinstance(v, str) and v.lower() == "inf":
        return math.inf
    if isinstance(v, list):
        return [_gain_value(x) for x in v]
    return v


# What helps when a scenario's reference leaves the position limits. Slower times do not:
# stretching them keeps the curve's shape.
_REFERENCE_HINT = (
    "move the waypoints away from the limit or add waypoints where the curve overshoots, "
    "or set allow_limit_violation = true to run it anyway (the result then says reference_outside_limits)"
)


def resolve(model: ScenarioModel, base_dir: Path | None = None) -> Scenario:
    """Turn a validated :class:`ScenarioModel` into a runnable :class:`Scenario`."""
    options = _options(model)  # timing first: the checks below (events, windows) speak of the run's end
    robot = _robot(model, base_dir)
    traj, outside, note = _reference(model, robot)
    q0, dq0 = _initial(model, robot, traj)
    plant = _plant(model, robot.dof)
    events = _events(model, options, robot.dof)
    _check_metric_windows(model)
    _check_log_every(model, options)
    ctrl = _scenario_controller(model, robot)
    return Scenario(model, robot, traj, ctrl, plant, tuple(events), q0, dq0, options, base_dir, outside, note)


# --------------------------------------------------------------------- resolve's steps
def _options(model: ScenarioModel) -> SimOptions:
    """The run's timing (SimOptions)."""
    try:
        options = SimOptions(
            duration_s=float(model.duration_s), control_dt_s=float(model.control_dt_s),
            substeps=int(model.substeps), position_margin_rad=float(model.position_margin_rad),
            log_every=int(model.log_every),
        )
    except ArmtrackError as exc:
        raise ScenarioError(str(exc)) from None
    return options


def _robot(model: ScenarioModel, base_dir: Path | None):
    """The robot, with the scenario's armature."""
    try:
        robot = _load_robot(model.robot, base_dir)
    except ScenarioError:
        raise
    except ArmtrackError as exc:
        raise ScenarioError(f"robot: {exc}") from None
    if model.armature_kgm2 is not None:
        try:
            robot = robot.with_armature(model.armature_kgm2)
        except ArmtrackError as exc:
            raise ScenarioError(str(exc)) from None
    return robot


def _reference(model: ScenarioModel, robot):
    """The planned reference: ``(trajectory, it leaves the position limits (allowed),
    the note on unwrapped waypoints)``."""
    n = robot.dof
    r = model.reference
    try:
        Q = np.asarray(r.waypoints, dtype=float) if r.waypoints else np.zeros((0, n))
    except ValueError:  # rows of different lengths
        Q = np.zeros(0)
    if Q.ndim != 2 or Q.shape[1] != n:
        width = Q.shape[1] if Q.ndim == 2 else "rows of different lengths"
        raise ScenarioError(f"reference.waypoints: each row needs {n} joint values for robot {robot.name}, got {width}")
    if len(Q) < 2:
        raise ScenarioError(f"reference.waypoints: need at least two waypoints, got {len(Q)}")
    try:
        robot.check_joint_positions(Q, name="reference.waypoints")
    except ArmtrackError as exc:
        raise ScenarioError(str(exc)) from None
    literal, Q = Q, unwrap_waypoints(Q, robot.continuous, model.continuous)
    note = unwrap_note(literal, Q, robot.joint_names)
    if r.times_s is not None and r.segment_s is not None:
        raise ScenarioError("reference: give times_s or segment_s, not both")
    if r.times_s is not None:
        times = r.times_s
    elif r.segment_s is not None:
        times = (np.arange(len(Q)) * r.segment_s).tolist()
    else:
        raise ScenarioError("reference: times_s or segment_s is required")
    try:
        traj = plan(times, Q, r.method, v0=r.v0, vf=r.vf, a0=r.a0, af=r.af)
    except ArmtrackError as exc:
        # the planner calls the times "times"; the scenario key is "times_s"
        raise ScenarioError("reference." + re.sub(r"\btimes\[", "times_s[", str(exc))) from None
    if traj.t0 != 0.0:
        raise ScenarioError(f"reference.times_s[0]: the reference must start at 0 s, got {traj.t0!r}")
    try:
        traj.check_position_limits(robot.position_lower, robot.position_upper, joint_names=robot.joint_names,
                                   hint=_REFERENCE_HINT)
        outside = False
    except PositionLimitError as exc:
        if not model.allow_limit_violation:
            raise ScenarioError(f"reference: {exc}") from None
        outside = True
    if model.duration_s > traj.tf + 1e-9:
        raise ScenarioError(
            f"duration_s: {model.duration_s!r} s is not covered by the reference trajectory, which ends at {traj.tf:g} s"
        )
    return traj, outside, note


def _initial(model: ScenarioModel, robot, traj):
    """The initial state ``(q0, dq0)``: given, offset from the reference, or on it."""
    n = robot.dof
    ini = model.initial
    if ini.q is not None and ini.q_offset is not None:
        raise ScenarioError("initial: give q or q_offset, not both")
    qd0 = traj(0.0)
    if ini.q is not None:
        q0 = _vec(ini.q, "initial.q", n)
    elif ini.q_offset is not None:
        q0 = qd0 + _vec(ini.q_offset, "initial.q_offset", n)
    else:
        q0 = qd0.copy()
    dq0 = np.zeros(n) if ini.dq is None else _vec(ini.dq, "initial.dq", n)
    try:
        robot.check_joint_positions(q0[None, :], name="initial.q")
    except ArmtrackError as exc:
        raise ScenarioError(str(exc)) from None
    vlim = robot.velocity_limit  # the run would start beyond it (and is limits_exceeded, or diverges)
    bad = np.flatnonzero(np.abs(dq0) > vlim)
    if bad.size:
        j = int(bad[0])
        raise ScenarioError(f"initial.dq[{j}]: joint {j + 1} velocity {dq0[j]:.6g} rad/s exceeds its limit "
                            f"{vlim[j]:.6g} rad/s of robot {robot.name!r}")
    return q0, dq0


def _plant(model: ScenarioModel, n: int):
    """The robot's default plant (plant_defaults.toml), then the file's [plant] keys."""
    pm = model.plant
    changes = {}
    for key in ("coulomb_nm", "viscous_nms", "disturbance_amplitude_nm", "disturbance_frequency_rad_s",
                "disturbance_phase_rad", "disturbance_step_nm"):
        v = getattr(pm, key)
        if v is not None:
            changes[key] = _vec(v, f"plant.{key}", n)
    for key in ("stribeck_velocity", "friction_coefficient", "coulomb_scale", "viscous_scale", "disturbance_scale",
                "payload_mass_kg", "saturate"):
        if key in pm.model_fields_set:
            changes[key] = getattr(pm, key)
    me = pm.model_error
    if me.link_mass_scale is not None:
        changes["link_mass_scale"] = _vec(me.link_mass_scale, "plant.model_error.link_mass_scale", n)
    if me.com_offset_m is not None:
        if len(me.com_offset_m) != n or any(len(row) != 3 for row in me.com_offset_m):
            raise ScenarioError(f"plant.model_error.com_offset_m: must hold {n} rows of [x, y, z], got {me.com_offset_m!r}")
        changes["com_offset_m"] = me.com_offset_m
    try:
        # a URDF robot (path or table) has no built-in default plant
        plant = default_plant(model.robot if isinstance(model.robot, str) else "robot.urdf", n, **changes)
    except ArmtrackError as exc:
        where = "plant.model_error." if str(exc).startswith(("link_mass_scale", "com_offset_m")) else "plant."
        raise ScenarioError(f"{where}{exc}") from None
    for key in ("coulomb_nm", "viscous_nms"):
        v = getattr(plant, key)
        if np.any(v < 0):
            i = int(np.flatnonzero(v < 0)[0])
            raise ScenarioError(f"plant.{key}[{i}]: must be >= 0, got {v[i]}")
    return plant


def _events(model: ScenarioModel, options: SimOptions, n: int) -> list:
    """The events, each checked (in the run, its value's shape, one per kind and instant)."""
    events = []
    for i, ev in enumerate(model.events):
        if ev.time_s > model.duration_s:
            raise ScenarioError(f"events[{i}].time_s: {ev.time_s!r} is after the end of the run ({model.duration_s!r} s)")
        if ev.kind in VECTOR_EVENT_KINDS:
            _vec(ev.value, f"events[{i}].value", n)
        elif isinstance(ev.value, list):
            raise ScenarioError(f"events[{i}].value: {ev.kind} takes one number, got {ev.value!r}")
        try:
            events.append(Event(ev.time_s, ev.kind, ev.value))
        except ArmtrackError as exc:
            raise ScenarioError(f"events[{i}]: {exc}") from None
    try:  # two events of one kind at one control instant: only one could apply
        event_steps(events, options.control_dt_s, options.n_steps, n)
    except ArmtrackError as exc:
        raise ScenarioError(str(exc)) from None
    return events


#: Slack on "ends after the run": 0.1 + 0.2 s ends with a 0.3 s run.
_END_SLACK_S = 1e-9


def _check_metric_windows(model: ScenarioModel) -> None:
    """A metric window that starts at or after the end would measure nothing; one that ends
    after it would be recorded as measured where the run never was."""
    mm = model.metrics
    T = model.duration_s
    for key in ("steady_state_window_s", "band_window_s"):
        w = getattr(mm, key)
        if w is not None and w[0] >= T:
            raise ScenarioError(f"metrics.{key}: starts at {w[0]:g} s, at or after the end of the run "
                                f"(duration_s = {T:g} s); must start before it, got {w!r}")
        if w is not None and w[1] > T + _END_SLACK_S:
            raise ScenarioError(f"metrics.{key}: ends at {w[1]:g} s, after the end of the run "
                                f"(duration_s = {T:g} s); must end by it, got {w!r}")
    if mm.settling_time_s is not None and mm.settling_time_s >= model.duration_s:
        raise ScenarioError(f"metrics.settling_time_s: {mm.settling_time_s:g} s is at or after the end of the run "
                            f"(duration_s = {model.duration_s:g} s); must be before it")


def _metric_windows(model: ScenarioModel, options: SimOptions) -> list[tuple[str, float, float]]:
    """``(what, start, end)`` of every window the default metrics measure (scenario.metrics)."""
    from types import SimpleNamespace

    from armtrack.scenario.metrics import default_windows, settling_time

    T = options.duration_s
    view = SimpleNamespace(model=model, options=options, events=model.events)  # what the two read
    band_w, ss_w = default_windows(view)
    t_settled = settling_time(view)
    mm = model.metrics
    out = [(f"the settled window [{t_settled:g}, {T:g}] s", t_settled, T)]
    for what, key, w in (("band", "band_window_s", band_w), ("steady-state", "steady_state_window_s", ss_w)):
        end = T if w[1] is None else w[1]
        given = getattr(mm, key) is not None
        out.append((f"{'metrics.' + key if given else 'the ' + what + ' window'} [{w[0]:g}, {end:g}] s", w[0], end))
    for t in sorted({ev.time_s for ev in model.events if ev.time_s < T}):
        end = min(T, t + mm.jump_span_s)
        out.append((f"the jump window [{t:g}, {end:g}] s after the event at {t:g} s", t, end))
    return out


def _check_log_every(model: ScenarioModel, options: SimOptions) -> None:
    """The window metrics are computed at the control rate from per-block reductions, a
    block counted in a window when its logged sample is in it (armtrack.sim.metrics): a
    window that holds no logged sample measures None. A logging period no longer than a
    window always leaves a sample in it."""
    L, dt = options.log_every, options.control_dt_s
    if L == 1:
        return
    limits = []
    for what, t0, t1 in _metric_windows(model, options):
        steps = int(math.floor((t1 - t0) / dt + 1e-6))
        if steps >= 1:  # a window shorter than one control period is not log_every's doing
            limits.append((steps, t1 - t0, what))
    if not limits:
        return
    steps, length, what = min(limits, key=lambda x: x[0])  # the first of the shortest
    if L > steps:
        raise ScenarioError(f"log_every: must be at most {steps} so that {what} ({length:g} s long) holds a logged "
                            f"sample (one every log_every × control_dt_s = {L * dt:g} s), got {L}")


def _scenario_controller(model: ScenarioModel, robot):
    """The scenario's controller with the shared gains and its own parameters, every
    ``[controller_params.<name>]`` table validated on its own first."""
    n = robot.dof
    gains = {k: _gain_value(getattr(model.gains, k)) for k in SHARED_GAINS}
    for k in ("lam", "kd", "ks", "phi"):
        g = gains[k]
        if isinstance(g, list) and len(g) != n:
            raise ScenarioError(f"gains.{k}: must hold 1 or {n} values, got {len(g)}")
    # [controller_params.<name>] applies to the scenario's own controller too, as in
    # with_controller (else simulate and compare would run that controller differently).
    # Each table is validated on its own first, so that an error names the table it is in.
    for cname, params in model.controller_params.items():
        if cname not in control.names():
            raise ScenarioError(unknown_name(f"controller_params.{cname}", "controller", cname, control.names()))
        _controller(cname, n, gains, params, robot, f"controller_params.{cname}")  # validate now, not mid-comparison
    _controller(model.controller.name, n, gains, dict(model.controller.model_extra or {}), robot)
    own = {**(model.controller.model_extra or {}), **model.controller_params.get(model.controller.name, {})}
    ctrl = _controller(model.controller.name, n, gains, own, robot)
    return ctrl
