"""The scenario file's schema: pydantic models of every table and key, and the messages
of their mistakes. Light on purpose: it imports the planners' and controllers' *names*
and the simulator's defaults, not scipy or numba, so a mistyped key, name or number is
refused before the heavy imports (the command line validates a file with this first).
"""

from __future__ import annotations

import dataclasses
import inspect
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Discriminator, Field, FiniteFloat, Tag, ValidationError, field_validator

from armtrack import control
from armtrack._files import read_toml
from armtrack._schema import StrictModel
from armtrack._validate import did_you_mean, unknown_name
from armtrack.errors import InputError
from armtrack.planning.methods import DEFAULT_METHOD, METHODS
from armtrack.sim import metrics as _metrics
from armtrack.sim.plant import EVENT_KINDS, PlantSpec
from armtrack.sim.simulator import ENGINES, SimOptions, simulate

__all__ = ["SHARED_GAINS", "ScenarioError", "ScenarioModel", "parse_scenario", "read_scenario"]

#: Gains every controller of one comparison shares (docs/method.md §5 "fair comparison").
SHARED_GAINS = ("lam", "kd", "ks", "phi", "tau_limit")

Number = float
Vector = float | list[float]
#: A number that must be finite: a NaN compares false with every bound (``> 0`` let it
#: pass, or called it "must be > 0"), so it is refused as "must be finite" first.
Finite = FiniteFloat


# The schema repeats no literal or default: each comes from the layer that owns it.
def _default(cls, name: str):
    """The default of dataclass field ``name`` of ``cls``."""
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _arg_default(func, name: str):
    """The default of parameter ``name`` of ``func``."""
    return inspect.signature(func).parameters[name].default


class ScenarioError(InputError):
    """A scenario file is invalid; the message names the key path and the value."""




class ReferenceModel(StrictModel):
    method: Literal[METHODS] = DEFAULT_METHOD
    waypoints: list[list[float]]
    times_s: list[float] | None = None
    segment_s: Finite | None = Field(default=None, gt=0)
    v0: list[float] | None = None
    vf: list[float] | None = None
    a0: list[float] | None = None
    af: list[float] | None = None


class InitialModel(StrictModel):
    q: list[float] | None = None
    q_offset: list[float] | None = None
    dq: list[float] | None = None


class GainsModel(StrictModel):
    lam: Vector = _default(control.ControllerBase, "lam")
    kd: Vector = _default(control.ControllerBase, "kd")
    ks: Vector = _default(control.ControllerBase, "ks")
    phi: Vector = _default(control.ControllerBase, "phi")
    tau_limit: Vector | Literal["effort"] | None = "effort"


class ControllerModel(BaseModel):
    # Controller-specific keys are checked against the controller class itself.
    model_config = ConfigDict(extra="allow", frozen=True)
    name: str = control.DEFAULT_CONTROLLER


# -- [plant.model_error] (studies: a Monte Carlo draw is a scenario that re-runs) -------
class ModelErrorModel(StrictModel):
    """The true links differ from the controller's nominal model (docs/method.md §3)."""

    link_mass_scale: Vector | None = None      # per link (or one for all), > 0; inertia scaled too
    com_offset_m: list[list[float]] | None = None  # per link [x, y, z] in its joint frame [m]


class PlantModel(StrictModel):
    coulomb_nm: Vector | None = None
    viscous_nms: Vector | None = None
    stribeck_velocity: Finite = Field(default=_default(PlantSpec, "stribeck_velocity"), gt=0)
    friction_coefficient: Finite = Field(default=_default(PlantSpec, "friction_coefficient"), ge=0)
    coulomb_scale: Finite = Field(default=_default(PlantSpec, "coulomb_scale"), ge=0)
    viscous_scale: Finite = Field(default=_default(PlantSpec, "viscous_scale"), ge=0)
    disturbance_amplitude_nm: Vector | None = None
    disturbance_frequency_rad_s: Vector | None = None
    disturbance_phase_rad: Vector | None = None
    disturbance_scale: Finite = _default(PlantSpec, "disturbance_scale")
    disturbance_step_nm: Vector | None = None
    payload_mass_kg: Finite | None = Field(default=None, ge=0)
    saturate: bool = _default(PlantSpec, "saturate")
    model_error: ModelErrorModel = ModelErrorModel()


class EventModel(StrictModel):
    time_s: Finite = Field(ge=0)
    kind: Literal[EVENT_KINDS]  # from armtrack.sim.plant, the one place they are defined
    value: Vector  # one number; per joint for disturbance_step_nm


class MetricsModel(StrictModel):
    jump_span_s: Finite = Field(default=_arg_default(_metrics.jump_error, "span_s"), gt=0)
    steady_state_window_s: list[Finite] | None = None
    band_window_s: list[Finite] | None = None
    settling_time_s: Finite | None = Field(default=None, ge=0)  # max |e| is taken after it
    convergence_threshold_rad: Finite = Field(default=1e-3, gt=0)
    approximation_band_nm: Finite = Field(default=_arg_default(_metrics.response_time, "band_nm"), gt=0)

    @field_validator("steady_state_window_s", "band_window_s")
    @classmethod
    def _window(cls, v):
        if v is not None and (len(v) != 2 or not v[1] > v[0]):
            raise ValueError("must be [start, end] with end > start")
        return v


class RobotModel(StrictModel):
    """``robot = {urdf = "...", tool_frame = "...", joints = [...], locked = {...}, limits = {...}}``."""

    urdf: str
    tool_frame: str | None = None
    joints: list[str] | None = None
    locked: dict[str, float] = {}
    limits: dict[str, dict[str, float]] = {}


# A table is checked as a table (its own key errors), anything else as a name or path.
RobotSpec = Annotated[
    Union[Annotated[RobotModel, Tag("robot_table")], Annotated[str, Tag("str")]],
    Discriminator(lambda v: "robot_table" if isinstance(v, (dict, RobotModel)) else "str"),
]


class ScenarioModel(StrictModel):
    name: str = ""
    robot: RobotSpec
    armature_kgm2: Vector | None = None
    duration_s: Finite = Field(gt=0)
    control_dt_s: Finite = Field(default=_default(SimOptions, "control_dt_s"), gt=0)
    substeps: int = Field(default=_default(SimOptions, "substeps"), ge=1)
    log_every: int = Field(default=_default(SimOptions, "log_every"), ge=1)
    position_margin_rad: Finite = Field(default=_default(SimOptions, "position_margin_rad"), ge=0)
    engine: Literal[ENGINES] = _arg_default(simulate, "engine")
    allow_limit_violation: bool = False  # run a reference that leaves the position limits
    continuous: Literal["shortest", "as_given"] = "shortest"  # continuous joints' waypoints (robots.continuous)
    reference: ReferenceModel
    initial: InitialModel = InitialModel()
    gains: GainsModel = GainsModel()
    controller: ControllerModel = ControllerModel()
    controller_params: dict[str, dict[str, Any]] = {}
    plant: PlantModel = PlantModel()
    events: list[EventModel] = []
    metrics: MetricsModel = MetricsModel()


# ------------------------------------------------------------------------------ errors
def _path(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _models_in(ann) -> list:
    """BaseModel classes inside a (possibly Annotated / Union) annotation."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    return [m for a in getattr(ann, "__args__", ()) for m in _models_in(a)]


def _model_at(loc):
    """The pydantic model class that holds the key at ``loc`` (for suggestions)."""
    model = ScenarioModel
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        f = model.model_fields.get(part)
        if f is None:
            return None
        cand = _models_in(f.annotation)
        if not cand:
            return None
        model = cand[0]
    return model


# What each enumerated key names, for "unknown planner 'x'".
_CHOICE_NAMES = {"method": "planner", "kind": "event kind", "engine": "engine"}


def _format(err: ValidationError) -> str:
    errors = err.errors()
    # an unknown key first: a mistyped key also makes its right spelling "missing"
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc, kind = first["loc"], first["type"]
    # For union types pydantic appends the branch name to loc ("float", "list[float]"...).
    loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p in ("float", "int", "str", "bool", "literal['effort']", "function-after", "robot_table"))))
    where = _path(loc) or "scenario"
    value = first.get("input")
    if kind == "extra_forbidden":
        model = _model_at(loc)
        valid = sorted(model.model_fields) if model else []
        tip = did_you_mean(loc[-1], valid) or (f"; valid keys: {', '.join(valid)}" if valid else "")
        return f"{where}: unknown key{tip}"
    if kind == "literal_error" and isinstance(value, str):
        model = _model_at(loc)
        field_ = model.model_fields.get(str(loc[-1])) if model else None
        choices = typing.get_args(field_.annotation) if field_ else ()
        if choices:
            return unknown_name(where, _CHOICE_NAMES.get(str(loc[-1]), "value"), value, choices)
    if kind == "missing":
        return f"{where}: required key is missing"
    msg = first["msg"]
    msg = msg.replace("Input should be", "must be").replace("Value error, ", "")
    msg = msg.replace("must be a finite number", "must be finite")  # the project's wording (armtrack._validate)
    msg = msg.replace("greater than or equal to", ">=").replace("greater than", ">")
    return f"{where}: {msg}, got {value!r}"


# ------------------------------------------------------------------------------ parsing
def parse_scenario(data: dict) -> ScenarioModel:
    """Validate a scenario given as a dict (the contents of a TOML file)."""
    try:
        model = ScenarioModel.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format(exc)) from None
    # names and exclusive keys that need no robot, checked before any heavy import
    if model.controller.name not in control.names():
        raise ScenarioError(unknown_name("controller.name", "controller", model.controller.name, control.names()))
    r = model.reference
    if r.times_s is not None and r.segment_s is not None:
        raise ScenarioError("reference: give times_s or segment_s, not both")
    if r.times_s is None and r.segment_s is None:
        raise ScenarioError("reference: times_s or segment_s is required")
    # the timing (as resolve builds it), then the events against it: after the end of the
    # run, or two of one kind at one instant
    from armtrack.errors import ArmtrackError
    from armtrack.sim.simulator import check_event_times

    try:
        options = SimOptions(duration_s=float(model.duration_s), control_dt_s=float(model.control_dt_s),
                             substeps=int(model.substeps), position_margin_rad=float(model.position_margin_rad),
                             log_every=int(model.log_every))
        check_event_times(model.events, options.control_dt_s, options.n_steps)
    except ArmtrackError as exc:
        raise ScenarioError(str(exc)) from None
    return model


def read_scenario(path) -> ScenarioModel:
    """Read and validate a scenario TOML file (not resolved: no robot is built)."""
    data = read_toml(Path(path), "scenario", ScenarioError)  # bytes, UTF-8 in any locale, BOM allowed
    return parse_scenario(data)
