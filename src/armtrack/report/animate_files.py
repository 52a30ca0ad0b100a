"""Animation pages from the files a user has: a run folder, a saved plan, a scenario.

``armtrack animate SOURCE --out FILE.html`` is :func:`animate_source`; ``simulate
--animate`` is :func:`armtrack.report.animation.animate_result` on the run it made.

- a **run folder** written by ``armtrack simulate`` (``scenario.toml`` and
  ``timeseries.csv``): the logged run, its events labelled with their old and new values;
- a **plan** saved as JSON (``armtrack plan --save``; :meth:`Trajectory.save`): the plan
  alone (its reference path and q_i(t)); a plan does not name its robot, so one is given;
- a **scenario** TOML: simulated first, then shown as a run.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from armtrack.errors import InputError
from armtrack.report.series import event_labels

# armtrack.report.animation (plotly, the robot's kinematics) is imported by each function
# once its files are read: a mistake in them is refused before.

__all__ = ["read_run_dir", "animate_run_dir", "animate_plan_file", "animate_scenario", "animate_source",
           "resolve_robot"]


def read_run_dir(run_dir, *, partial: bool = False, notes: list | None = None):
    """The scenario and the logs of a ``simulate`` folder.

    The files are checked before the scenario's robot is built (Pinocchio): both present,
    the time series' header, its numbers, and its length: a run that finished (``ok`` or
    ``limits_exceeded`` in ``metrics.json``, or no ``metrics.json``) must be logged to its
    end, else the file was cut short and is refused, unless ``partial`` (then a line saying
    how much of the run it holds is appended to ``notes``). A diverged run ends early.

    Returns
    -------
    scenario : Scenario
        Read from ``scenario.toml``.
    t : ndarray, shape (k,)
        Logged times [s] (``timeseries.csv``, exact: written with 17 digits).
    q, q_ref : ndarray, shape (k, n)
        Joint and reference positions [rad].
    events : list of dict
        The scenario's events up to the last logged time (a diverged run stops early).
    labels : list of str
        Their labels with old and new values (``"payload 2→3 kg"``).

    Raises
    ------
    InputError
        A missing file, a CSV whose header lacks the columns of the scenario's joints, one
        without samples, or one shorter than its finished run (without ``partial``).
    """
    import json
    import warnings

    d = Path(run_dir)
    toml, csv = d / "scenario.toml", d / "timeseries.csv"
    for f in (toml, csv):
        if not f.is_file():
            raise InputError(f"run_dir: '{d}' is not a folder written by armtrack simulate ({f.name} is missing)")
    from armtrack.scenario import read_scenario

    model = read_scenario(toml)  # validated, without the robot
    with csv.open(encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    n = sum(1 for c in header if c.startswith("q") and c.endswith("_ref"))
    want = ["t"] + [f"q{i}" for i in range(1, n + 1)] + [f"q{i}_ref" for i in range(1, n + 1)]
    missing = [c for c in want if c not in header]
    if missing or n == 0:
        col = missing[0] if missing else "q1_ref"
        raise InputError(f"run_dir: '{csv}' has no column {col!r} (a time series of armtrack simulate has t, "
                         "then q{i}, q{i}_ref, ... per joint)")
    try:
        with warnings.catch_warnings():  # a header alone: said below in one line, not as numpy's warning
            warnings.simplefilter("ignore", UserWarning)
            a = np.loadtxt(csv, delimiter=",", skiprows=1, usecols=[header.index(c) for c in want], ndmin=2)
    except ValueError as exc:
        raise InputError(f"run_dir: cannot read '{csv}': {exc}") from None
    if len(a) == 0:
        raise InputError(f"run_dir: '{csv}' holds no samples (its header alone)")
    t, q, q_ref = a[:, 0], a[:, 1:n + 1], a[:, n + 1:]
    status = None
    metrics = d / "metrics.json"
    if metrics.is_file():
        try:
            status = json.loads(metrics.read_text(encoding="utf-8")).get("status")
        except (ValueError, AttributeError):
            status = None
    duration = float(model.duration_s)
    step = float(model.control_dt_s) * int(getattr(model, "log_every", 1) or 1)
    if status != "diverged" and t[-1] < duration - 0.5 * step:
        held = f"{t[-1]:g} s of its {duration:g} s run"
        if not partial:
            raise InputError(f"run_dir: '{csv}' holds {held} ({len(t)} samples, the last at t = {t[-1]:g} s), and the "
                             f"run finished ({status or 'no metrics.json'}): the file is cut short; draw the part it "
                             "holds with partial=True")
        if notes is not None:
            notes.append(f"partial: drawing {held} (the time series is cut short)")
    from armtrack.scenario import load_scenario

    sc = load_scenario(toml)
    if sc.robot.dof != n:
        raise InputError(f"run_dir: '{csv}' logs {n} joints, the scenario's robot {sc.robot.name} has {sc.robot.dof}")
    events = [e.as_dict() for e in sorted(sc.events, key=lambda e: e.time_s) if e.time_s <= t[-1]]
    initial = {k: (list(v) if isinstance(v, tuple) else v)
               for k, v in dataclasses.asdict(sc.plant.initial_state(sc.robot.payload_mass_kg)).items()}
    return sc, t, q, q_ref, events, event_labels(events, initial)


def animate_run_dir(run_dir, path, *, partial: bool = False, notes: list | None = None) -> Path:
    """The page of a ``simulate`` folder's run (:func:`read_run_dir`)."""
    sc, t, q, q_ref, events, labels = read_run_dir(run_dir, partial=partial, notes=notes)
    name = sc.name or Path(run_dir).name
    cut = "" if t[-1] >= sc.options.duration_s - 0.5 * sc.options.control_dt_s * sc.options.log_every else (
        f" (partial: {t[-1]:g} s of {sc.options.duration_s:g} s)")
    from armtrack.report.animation import animate

    return animate(sc.robot, t, q, path, q_ref=q_ref, events=events, labels=labels,
                   title=f"{name}: {sc.controller.name} on {sc.robot.name}{cut}")


def resolve_robot(robot):
    """A :class:`~armtrack.robots.Robot` from a robot, a built-in name or a URDF path."""
    from armtrack import robots

    if isinstance(robot, robots.Robot):
        return robot
    if not isinstance(robot, (str, Path)):
        raise InputError(f"robot: must be a built-in robot name or a URDF file, got {robot!r}")
    text = str(robot)
    if text.lower().endswith(".urdf"):
        return robots.from_urdf(text)
    return robots.load(text)


def animate_plan_file(plan_json, robot, path, *, dt_s: float = 0.001) -> Path:
    """The page of a plan saved as JSON (:meth:`Trajectory.save`) on ``robot`` (a Robot, a
    built-in name or a URDF path): the plan alone, sampled every ``dt_s`` seconds."""
    from armtrack.planning.trajectory import Trajectory

    if robot is None:
        raise InputError(f"robot: a plan does not name its robot; give one to show '{plan_json}' "
                         "(a built-in name or a URDF file)")
    r = resolve_robot(robot)
    traj = Trajectory.load(plan_json)
    if traj.n_dof != r.dof:
        raise InputError(f"robot: the plan '{plan_json}' moves {traj.n_dof} joints, {r.name} has {r.dof}")
    from armtrack.report.animation import animate_plan

    return animate_plan(r, traj, path, title=f"{Path(plan_json).name}: {traj.method} plan on {r.name}", dt_s=dt_s)


def animate_scenario(scenario, path, *, controller: str | None = None, progress=None):
    """Simulate a scenario (a TOML path or a :class:`Scenario`) and write its page.

    Returns ``(path, result)``; a diverged run is shown up to where it stopped."""
    from armtrack.scenario import Scenario, load_scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if controller is not None:
        sc = sc.with_controller(controller)
    result = sc.run(progress=progress, raise_on_failure=False)
    from armtrack.report.animation import animate_result

    return animate_result(sc.robot, result, path, title=sc.name), result


def animate_source(source, path, *, robot=None, partial: bool = False, notes: list | None = None) -> Path:
    """``armtrack animate SOURCE``: a run folder, a plan ``.json`` (with ``robot``) or a
    scenario ``.toml``, by what ``source`` is.

    Raises
    ------
    InputError
        If ``source`` is none of these, naming it.
    """
    p = Path(source)
    if p.is_dir():
        return animate_run_dir(p, path, partial=partial, notes=notes)
    if not p.is_file():
        raise InputError(f"source: '{p}' does not exist (give a run folder, a plan .json or a scenario .toml)")
    suffix = p.suffix.lower()
    if suffix == ".json":
        return animate_plan_file(p, robot, path)
    if suffix == ".toml":
        return animate_scenario(p, path)[0]
    raise InputError(f"source: must be a run folder, a plan .json or a scenario .toml, got '{p}'")
