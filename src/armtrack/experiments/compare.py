"""Run one scenario per controller and measure each run (:func:`armtrack.scenario.metrics.run_metrics`).

Every controller of a comparison shares the scenario's ``[gains]`` (Λ, K_D, K_s, φ,
τ_limit) and control rate; only what makes it that controller differs. When the scenario
is one of the paper's control experiments (docs/method.md §7), :func:`published_beside`
puts the paper's published values (:mod:`armtrack.experiments.published`) beside ours.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armtrack.errors import ArmtrackError, SimulationError
from armtrack.experiments import published
from armtrack.scenario.metrics import DEFAULT_METRICS, SCALAR_METRICS, run_metrics
from armtrack.sim.result import SimResult

__all__ = ["ControllerRun", "compare", "comparison_rows", "paper_experiment", "published_beside"]


# ------------------------------------------------------------------ the paper's values
def _initial_payload(scenario) -> float:
    p = scenario.plant.payload_mass_kg
    return scenario.robot.payload_mass_kg if p is None else p


def paper_experiment(scenario) -> str | None:
    """``"load_change"`` or ``"friction_step"`` if ``scenario`` is that control experiment of
    the paper (docs/method.md §7), else None.

    Judged against the published values' own description of the experiment: a two-joint
    arm whose payload steps from the nominal to the changed mass and back at the
    published times, or whose friction coefficient steps from the published "before" to
    the "after" value, with no other event.
    """
    if scenario.robot.dof != 2 or not scenario.events:
        return None
    kinds = {e.kind for e in scenario.events}
    ev = sorted(scenario.events, key=lambda e: e.time_s)
    lc = published.get("load_change.payload_kg")
    if kinds == {"payload_mass_kg"} and _initial_payload(scenario) == lc["nominal"]:
        times, values = [e.time_s for e in ev], [e.value for e in ev]
        if times == lc["times_s"] and values == [lc["changed"], lc["nominal"]]:
            return "load_change"
    fs = published.get("friction_step.coefficient")
    if (kinds == {"friction_coefficient"} and len(ev) == 1 and scenario.plant.friction_coefficient == fs["before"]
            and ev[0].value == fs["after"]):
        return "friction_step"
    return None


def _max(v):
    vals = [x for x in (v or []) if x is not None]
    return max(vals) if vals else None


def published_beside(scenario, runs) -> dict | None:
    """The paper's published values beside ours, per controller, or None when the
    scenario is none of the paper's experiments (:func:`paper_experiment`).

    ``{"experiment", "source", "controllers": {name: {metric: {"paper", "ours"}}}}``:
    Table 3 gives one number per column (we compare it with our max over the joints); the
    friction-step bands are per joint (``None`` where the paper gives none).
    """
    exp = paper_experiment(scenario)
    if exp is None:
        return None
    ours = {r.name: r.metrics for r in runs}
    rows = {}
    if exp == "load_change":
        key = "load_change.table3"
        t5, t17 = (format(t, "g") for t in published.get("load_change.payload_kg")["times_s"])
        for name, (j5, j17, ss) in published.table3().items():
            m = ours.get(name)
            jump = (m or {}).get("jump_error_rad", {})
            rows[name] = {
                f"jump_error_rad@{t5}s": {"paper": j5, "ours": _max(jump.get(t5)) if m else None},
                f"jump_error_rad@{t17}s": {"paper": j17, "ours": _max(jump.get(t17)) if m else None},
                "steady_state_error_rad": {"paper": ss, "ours": _max(m["steady_state_error_rad"]) if m else None},
            }
        note = "Table 3 gives one value per column: ours is the max over the joints"
    else:
        key = "friction_step.band_rad"
        for name, bands in published.friction_bands().items():
            m = ours.get(name)
            rows[name] = {"band_rad": {"paper": list(bands), "ours": m["band_rad"] if m else None}}
        note = "per joint [joint 1, joint 2]; None where the paper gives no value"
    return {"experiment": exp, "source": published.source(key), "note": note, "controllers": rows}


@dataclass(frozen=True)
class ControllerRun:
    name: str
    result: SimResult = field(repr=False)
    metrics: dict


def compare(scenario, controllers, *, progress_factory=None) -> list[ControllerRun]:
    """Run ``scenario`` once per controller name; a run that diverges keeps its partial log.

    ``progress_factory(name)`` may return a progress callback per run.
    """
    runs = []
    variants = [scenario.with_controller(name) for name in controllers]  # validate all first
    for name, sc in zip(controllers, variants):
        progress = progress_factory(name) if progress_factory else None
        try:
            result = sc.run(progress=progress)
        except SimulationError as exc:
            result = exc.partial
        runs.append(ControllerRun(name, result, run_metrics(result, sc)))
    return runs


def comparison_rows(runs: list[ControllerRun], n_dof: int) -> tuple[list[str], list[list]]:
    """Flatten the comparison into CSV columns, one row per controller, named as the
    metric vocabulary names them (``band_rad.j1``, ``jump_error_rad@5s.j2``,
    ``control_effort_n2m2s``; :data:`armtrack.scenario.metrics.DEFAULT_METRICS`)."""
    columns: list[tuple[str, str, str | None]] = []  # (column, metric, event time)
    for key in DEFAULT_METRICS:  # every metric some run has, in the vocabulary's order
        name = key.partition("@")[0]
        having = [r.metrics[name] for r in runs if name in r.metrics]
        if having:
            v = having[0]
            columns += [(f"{name}@{t}s", name, t) for t in v] if isinstance(v, dict) else [(name, name, None)]
    header = ["controller", "status"]
    for col, name, _ in columns:
        header += [col] if name in SCALAR_METRICS else [f"{col}.j{j + 1}" for j in range(n_dof)]
    rows = []
    for run in runs:
        row = [run.name, run.metrics["status"]]
        for _, name, t in columns:
            v = run.metrics.get(name)
            v = v.get(t) if isinstance(v, dict) else v
            if name in SCALAR_METRICS:
                row.append(v)
            else:
                row += list(v) if v is not None else [None] * n_dof
        rows.append(row)
    return header, rows
