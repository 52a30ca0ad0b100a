"""The typed results of a reproduction: ``results.json`` is their serialisation.

Every section of the report is one frozen dataclass here; :func:`dump` turns a
:class:`Results` into the JSON document (field order = key order), :func:`load` reads one
back (unknown keys and wrong types refused, naming the path), and :func:`schema_text`
writes the layout from the types and their field docstrings, so the documented schema
cannot drift from what is written. :func:`armtrack.experiments.verdicts.judge` reads these
types.

Lengths are in the unit their name gives; per-joint lists are in joint order 1..n; None
(``null``) is a number not computed (a run that failed or never reached the window).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import types
import typing
from typing import Any

from pydantic import ConfigDict, TypeAdapter, ValidationError
from pydantic.dataclasses import dataclass

from armtrack._json import json_ready
from armtrack.errors import ArmtrackError
from armtrack.experiments import claims as C
from armtrack.experiments.arm_claims import ArmClaimResult
from armtrack.experiments.verdicts import ClaimResult

__all__ = [
    "SCHEMA", "Results", "PlannerMetrics", "CartesianLine", "Rectangle", "SpacingStudy", "IKBranch",
    "Table1Consistency", "SensitivityCell", "Sensitivity", "SharedRun", "BandPeaks", "SharedGainExperiment",
    "DefinitionCheck", "Tuned", "DrawRun", "DrawnExperiment", "DrawnSensitivity", "Draws", "LimitedRun",
    "FailedRun", "ReproductionSettings", "ArmExperiment", "Arm", "Arms", "dump", "load", "schema_text",
]

#: The version of the layout; bumped with every change of a type below.
SCHEMA = "armtrack.reproduce/5"

_CONFIG = ConfigDict(extra="forbid", use_attribute_docstrings=True)
_typed = functools.partial(dataclass, frozen=True, kw_only=True, config=_CONFIG)

Metrics = dict[str, float | None]
Floats = list[float | None]


# ----------------------------------------------------------------------------- rectangle
@_typed
class PlannerMetrics:
    """One planner's plan through the UR5 rectangle, against the ideal joint trajectory."""

    max_cartesian_error_cm: float | None
    """max over the sample instants of the tool's distance from the ideal tool point [cm]"""
    mean_position_error_rad: Floats
    """per joint: mean of q_plan − q_ideal over the sample instants [rad]"""
    max_abs_position_error_rad: Floats
    """per joint: max |q_plan − q_ideal| [rad]"""
    mean_velocity_error_rad_s: Floats
    """per joint: mean of dq_plan − dq_ideal [rad/s]"""
    max_abs_velocity_error_rad_s: Floats
    """per joint: max |dq_plan − dq_ideal| [rad/s]"""
    joint1_displacement_change_rad: float | None
    """joint 1's max − min over the first second of the rectangle [rad]"""
    joint1_velocity_band_rad_s: float | None
    """joint 1's max |dq1| over the first second [rad/s]"""
    max_jerk_rad_s3: Floats
    """per joint: max |jerk| over the window [rad/s³]"""
    jerk_squared_integral: Floats
    """per joint: ∫ jerk² dt over the window"""
    jerk_squared_integral_total: float | None
    """sum over joints of ∫ jerk² dt"""
    max_jerk_max: float | None
    """max over joints of max |jerk| [rad/s³]"""
    max_acceleration_jump_rad_s2: float | None
    """largest jump of a joint acceleration at a breakpoint of the plan's pieces (exact) [rad/s²]"""
    max_path_error_cm: float | None
    """max distance of the tool from the rectangle's edges [cm]"""
    jerk_squared_integral_rectangle_total: float | None
    """sum over joints of ∫ jerk² dt over the whole rectangle"""


@_typed
class CartesianLine:
    """The Cartesian straight-line plan of the rectangle: not one of the paper's planners,
    in no claim or ordering."""

    fraction: float
    """share of the path planned (1: all of it)"""
    stop: Any
    """why the plan stopped early (None: it did not)"""
    tool_rpy_rad: Floats
    """the tool's fixed roll, pitch, yaw [rad]"""
    duration_s: float
    segment_durations_s: Floats
    """one per edge of the rectangle [s]"""
    max_path_error_cm: float | None
    """max distance of the tool from the rectangle [cm]"""
    max_sample_error_m: float | None
    """max distance of the tool from the line at the IK samples [m]"""
    max_orientation_error_rad: float | None
    max_jerk: Floats
    """per joint [rad/s³]"""
    jerk_squared_integral: Floats
    """per joint"""
    n_samples: int
    jerk_squared_integral_total: float | None


@_typed
class Rectangle:
    """The rectangle of Sec. 3.1 on the UR5, elbow-up branch, at the default spacing."""

    robot: str
    spacing_cm: float
    """waypoint spacing along the edges [cm]"""
    n_waypoints: int
    max_waypoint_step_rad: float
    """largest joint step between neighbouring waypoints [rad]"""
    n_samples: int
    """sample instants the errors are taken at"""
    t_window_s: Floats
    """[start, end) of the rectangle [s]"""
    joint1_window_s: Floats
    """the first second, where joint 1's change and velocity are read [s]"""
    ik_grid_cm: float
    """IK grid of the ideal path [cm]"""
    methods: dict[str, PlannerMetrics]
    """by planner"""
    cartesian_line: CartesianLine


@_typed
class SpacingStudy:
    """The rectangle at every spacing (elbow-up)."""

    spacings_cm: Floats
    max_cartesian_error_cm: dict[str, Floats]
    """by planner, one per spacing [cm]"""
    max_abs_mean_position_error_rad: dict[str, Floats]
    """by planner: max over joints of |mean position error|, one per spacing [rad]"""
    max_abs_mean_velocity_error_rad_s: dict[str, Floats]
    """by planner, one per spacing [rad/s]"""
    n_waypoints: list[int]
    """one per spacing"""
    ranking: list[list[str]]
    """one per spacing: planners, smallest max Cartesian error first"""
    paper_magnitude_spacing_cm: dict[str, float | None]
    """by planner: the largest spacing at which its max Cartesian error is at the paper's
    magnitude (None: none)"""


@_typed
class IKBranch:
    seed: str
    """how the branch's IK is seeded"""
    first_solution_rad: Floats
    """the joint angles of the first waypoint [rad]"""


@_typed
class Table1Consistency:
    """Whether Table 1's joint errors and Fig. 5's Cartesian errors can describe one arm."""

    implied_max_cartesian_error_cm: dict[str, float]
    """by planner: the tool motion the paper's mean joint errors (read as rad) imply [cm]"""
    implied_if_degrees_cm: dict[str, float]
    """the same, the errors read as degrees [cm]"""
    paper_max_cartesian_error_cm: dict[str, float]
    ratio: dict[str, float]
    """implied / published"""
    rule: str


# ----------------------------------------------------------------------------- runs
@_typed
class SharedRun:
    """One run at the shared gains on the nominal plant."""

    status: str
    """ok | limits_exceeded | diverged | failed"""
    error: str
    metrics: Metrics
    """metric name (``<metric>`` = max over joints, ``<metric>.j<k>`` per joint) → value"""
    scenario: str | None = None
    """the run's resolved scenario file in the report folder"""
    csv: str | None = None
    """its time series in the report folder (None: not written)"""


@_typed
class DrawRun:
    """One run of one drawn plant."""

    draw: int | None
    status: str
    error: str
    metrics: Metrics


@_typed
class LimitedRun:
    study: str
    controller: str
    params: dict[str, Any]
    """the study's parameters of the run (dotted paths)"""
    draw: int | None
    status: str
    error: str


@_typed
class FailedRun:
    study: str
    controller: str
    params: dict[str, Any]
    status: str
    error: str


# ----------------------------------------------------------------------------- sensitivity
@_typed
class SensitivityCell:
    """One setting of one Table 2 row, on the nominal plant."""

    setting: int
    """1, 2 or 3 (the paper's order)"""
    label: str
    status: str
    error: str
    metrics: Metrics
    """e1_mean_3s, e2_mean_5s, convergence_time_s@<threshold>, band, band_p95, max_e_1_2s,
    saturated_0_05s: each the max over joints, and per joint ``<name>.j<k>``"""
    params: dict[str, Any]
    """the AFNNC parameters of the setting"""
    scenario: str | None = None


@_typed
class Sensitivity:
    base: dict[str, Any]
    """setting 2 of every row: the parameters the rows vary from"""
    rows: dict[str, list[SensitivityCell]]
    """by row (w_init, gamma_w, gamma_c, c_init): its three settings"""
    base_note: str


# ----------------------------------------------------------------------------- shared gains
@_typed
class BandPeaks:
    """Where a run's band after the friction step comes from."""

    max_rad: Floats
    """per joint: max |e| after the band's start [rad]"""
    at_s: Floats
    """per joint: when [s]"""
    reversals_s: Floats
    """the reference's joint-velocity reversals in the window [s]"""
    excursions: int
    """separate excursions of |e| above half the band"""


@_typed
class SharedGainExperiment:
    """The friction step or the load change, every controller at the shared gains."""

    runs: dict[str, SharedRun]
    """by controller"""
    primary: str
    """the study's primary metric"""
    gains: dict[str, Any]
    """the classical gains every controller shares"""
    afnnc: dict[str, Any]
    """AFNNC's parameters"""
    control_dt_s: float
    duration_s: float
    events: list[dict[str, Any]]
    """the scenario's events"""
    band_peaks: dict[str, BandPeaks | None] | None = None
    """friction step only: by controller"""


# ----------------------------------------------------------------------------- tuned gains
@_typed
class DefinitionCheck:
    """Whether a tune's objective is the metric the report reads."""

    metric: str
    aggregate: str
    file_sha256: str | None
    """the objective's hash as recorded in the tuned-gains file"""
    ours_sha256: str | None
    """the same hash of the report's definition"""
    spec: dict[str, Any] | None
    match: bool | None
    """None: not recorded"""


@_typed
class Tuned:
    source: str
    """the tuned-gains file"""
    placeholder: bool
    """the shipped gains, not tuned ones"""
    seed: int | None
    """the tuner's seed"""
    meta: dict[str, Any]
    gains: dict[str, dict[str, dict[str, Any]]]
    """experiment → controller → dotted overrides"""
    definition_check: dict[str, DefinitionCheck | None]
    """by experiment"""


# ----------------------------------------------------------------------------- draws
@_typed
class DrawnExperiment:
    runs: dict[str, list[DrawRun]]
    """by controller, one per draw"""


@_typed
class DrawnSensitivity:
    rows: dict[str, list[list[DrawRun]]]
    """by row: per setting, one per draw"""


@_typed
class Draws:
    """The drawn plants at the tuned gains (and Table 2's settings over the same draws)."""

    seed: int
    n: int
    """draws per controller and setting"""
    indices: list[int]
    """[first, end)"""
    tuner_seed: int | None
    model: dict[str, Any]
    """what each draw varies, and by how much"""
    status: dict[str, dict[str, dict[str, int]]]
    """experiment → controller → status → count"""
    friction_step: DrawnExperiment
    load_change: DrawnExperiment
    sensitivity: DrawnSensitivity


# ----------------------------------------------------------------------------- other arms
@_typed
class ArmExperiment:
    """One of the paper's experiments on another arm, each controller at its own gains."""

    scenario: str
    """the shipped scenario file it runs"""
    gains: dict[str, dict[str, Any]]
    """controller → its tuned overrides"""
    untuned: dict[str, str]
    """controller → why it runs at the scenario's own gains ("no feasible trial in 24", or no tuned gains)"""
    nominal: dict[str, SharedRun]
    """by controller: one run on the nominal plant (the figures and the animation)"""
    draws: dict[str, list[DrawRun]]
    """the paper's four, one per draw (the verdicts)"""
    status: dict[str, dict[str, int]]
    """controller → status → count over the draws"""


@_typed
class Arm:
    robot: str
    n_joints: int
    rated_payload_kg: float
    """the maker's rated payload [kg]"""
    friction_step: ArmExperiment
    load_change: ArmExperiment
    claims: list[ArmClaimResult]
    """every friction-step and load-change claim on this arm (arm_claims.judge)"""
    animation: str | None
    """the linked page animating AFNNC's load-change run"""


@_typed
class Arms:
    """"Beyond the paper: other arms" (``armtrack reproduce --arms``): our extension, never
    in the paper's count."""

    quick: bool
    """a shortened section (fewer draws than the confidence rule needs to confirm)"""
    draws: int
    """draws per controller"""
    seed: int
    model: dict[str, Any]
    """what each draw varies (planar2's draw model)"""
    tuned_source: str
    arms: dict[str, Arm]
    count: dict[str, dict[str, int]]
    """arm → verdict → number of the paper's claims (extensions not counted), and n"""


# ----------------------------------------------------------------------------- the whole
@_typed
class ReproductionSettings:
    """The pipeline's parameters."""

    quick: bool
    seed: int
    spacings_cm: Floats
    rectangle_spacing_cm: float
    ik_grid_cm: float
    sensitivity_duration_s: float
    friction_duration_s: float
    load_events_s: Floats
    load_duration_s: float
    load_steady_window_s: Floats
    draws: int
    draw_seed: int
    tuned_gains: str
    base_overrides: dict[str, Any]
    arms: bool
    """the other arms' section was run (--arms)"""


@_typed
class Results:
    """Every number of the report."""

    schema: str
    armtrack_version: str
    quick: bool
    seed: int
    settings: ReproductionSettings
    paper: dict[str, Any]
    """the published values (armtrack.experiments.published.load())"""
    failures: list[FailedRun]
    """every run that diverged or failed"""
    limits_exceeded: list[LimitedRun]
    """every run that left a limit (counted, shown)"""
    rectangle: Rectangle
    spacing_study: SpacingStudy
    rectangle_branches: dict[str, dict[str, dict[str, PlannerMetrics]]]
    """IK branch → spacing ("5", "0.5" …) → planner"""
    ik_branches: dict[str, IKBranch]
    table1_consistency: Table1Consistency
    sensitivity: Sensitivity
    friction_step: SharedGainExperiment
    load_change: SharedGainExperiment
    tuned: Tuned
    draws: Draws
    claims: list[ClaimResult] = dataclasses.field(default_factory=list)
    """every claim decided (verdicts.judge)"""
    count: dict[str, int] = dataclasses.field(default_factory=dict)
    """verdict → number of the paper's claims (extensions not counted), and n"""
    arms: Arms | None = None
    """the other arms (reproduce --arms); null when not run"""


_ADAPTER = TypeAdapter(Results)


def dump(results: Results) -> dict:
    """``results`` as the JSON document of ``results.json`` (plain dicts and lists; a
    non-finite number as null, the one rule of :mod:`armtrack._json`)."""
    return json_ready(_ADAPTER.dump_python(results, mode="json"))


def load(document: dict | str) -> Results:
    """A ``results.json`` document (its text, or parsed) as :class:`Results`: JSON's types
    exactly (no "36" for 36), unknown keys and missing ones refused naming their path."""
    doc = json.loads(document) if isinstance(document, str) else document
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise ArmtrackError(f"results: schema {got!r} is not {SCHEMA!r} (re-run armtrack reproduce)")
    try:
        return _ADAPTER.validate_json(document if isinstance(document, str) else json.dumps(doc), strict=True)
    except ValidationError as e:
        err = e.errors()[0]
        path = ".".join(str(p) for p in err["loc"])
        raise ArmtrackError(f"results: {path}: {err['msg']} ({e.error_count()} error(s))") from None


# ----------------------------------------------------------------------------- schema
def _type_text(tp) -> tuple[str, type | None]:
    """(how a type reads in the schema, the dataclass it opens or None)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        return "{…}", tp
    if origin in (list, tuple):
        inner, cls = _type_text(args[0])
        return f"[{inner}]", cls
    if origin is dict:
        inner, cls = _type_text(args[1])
        return f"{{key: {inner}}}", cls
    if origin in (typing.Union, types.UnionType):
        parts = [_type_text(a) for a in args if a is not type(None)]
        cls = next((c for _, c in parts if c is not None), None)
        text = " | ".join(t for t, _ in parts) + (" | null" if type(None) in args else "")
        return text, cls
    if tp is Any:
        return "any", None
    return {float: "number", int: "int", str: "str", bool: "bool"}.get(tp, getattr(tp, "__name__", str(tp))), None


def _field_docs(cls) -> dict[str, str]:
    fields = getattr(cls, "__pydantic_fields__", None)
    if fields:
        return {k: " ".join((f.description or "").split()) for k, f in fields.items()}
    return {}


def schema_text() -> str:
    """The layout of ``results.json``, one line per field, generated from the types."""
    lines = [f'results.json (schema "{SCHEMA}"): ' + " ".join((__doc__ or "").split("\n\n")[2].split())]
    seen: set = set()

    def walk(cls, indent: str) -> None:
        hints = typing.get_type_hints(cls)
        docs = _field_docs(cls)
        for f in dataclasses.fields(cls):
            text, sub = _type_text(hints[f.name])
            doc = docs.get(f.name, "")
            lines.append(f"{indent}{f.name}: {text}" + (f" — {doc}" if doc else ""))
            if sub is not None:
                if sub in seen:
                    lines.append(f"{indent}    (as {sub.__name__} above)")
                    continue
                seen.add(sub)
                walk(sub, indent + "    ")

    walk(Results, "")
    lines.append(f"verdict: {' | '.join(C.VERDICTS)}; outcomes[].reading: {C.HOLDS} | {C.FAILS} | {C.UNDECIDED} | "
                 "null; count: by verdict over the paper's claims only, and n")
    return "\n".join(lines) + "\n"
