"""The arms of "Beyond the paper: other arms": the paper's friction step and load change
(Sec. 3.3) on the PUMA 560, the UR5 and the Panda, as shipped scenario files
``<arm>_friction_step.toml`` and ``<arm>_load_change.toml``, each controller at its own
tuned best (``[arms.<arm>]`` of ``tuned_gains.toml``), the paper's control claims
re-decided on each arm over seeded draws (:mod:`armtrack.experiments.arm_claims`).

Each file scales the paper's events to its arm: the friction step multiplies every joint's
Coulomb and viscous friction by the paper's k_f 0.75 → 1.0 at 10 s; the load change steps
the payload within the arm's rated payload (:data:`RATED_PAYLOAD_KG`) at 5 s and back at
17 s. The reference is 5-B through 12 waypoints every 2 s (the paper's timing), inside
every joint's limits. Friction, disturbance and armature are our choices (the paper gives
no plant for these arms); each file says where its values come from.

Studies (``armtrack reproduce --arms``), on the reproduction's one pool:
``arms_<arm>_<experiment>_<controller>``, every controller once on the nominal plant at
its tuned gains (time series kept for the figures and the animation), and
``arms_draws_<arm>_<experiment>_<controller>``, the paper's four over the same seeded draws
as planar2's (:data:`armtrack.experiments.reproduce.DRAW_MODEL`, seed ``DRAW_SEED``).
"""

from __future__ import annotations

import copy

from armtrack._json import json_ready
from armtrack.sim.result import RunStatus

__all__ = ["ARMS", "RATED_PAYLOAD_KG", "EXPERIMENTS", "QUICK_DRAWS", "scenario_name", "study_definitions",
           "section", "untuned"]

#: The arms, in the report's order.
ARMS = ("puma560", "ur5", "panda")

#: The makers' rated payloads [kg]: Unimation PUMA 560 2.5 kg, Universal Robots UR5 5 kg,
#: Franka Emika Panda 3 kg.
RATED_PAYLOAD_KG = {"puma560": 2.5, "ur5": 5.0, "panda": 3.0}

#: The paper's two control experiments, as each arm's scenario files name them.
EXPERIMENTS = ("friction_step", "load_change")

#: Draws per controller of ``--quick --arms`` (too few for the confidence rule to confirm:
#: the page says so).
QUICK_DRAWS = 8


def scenario_name(arm: str, experiment: str) -> str:
    """The shipped scenario of ``experiment`` on ``arm`` (for ``builtin_scenario_path``)."""
    if arm not in ARMS:
        raise ValueError(f"arm: {arm!r} is not one of {', '.join(ARMS)}")
    if experiment not in EXPERIMENTS:
        raise ValueError(f"experiment: {experiment!r} is not one of {', '.join(EXPERIMENTS)}")
    return f"{arm}_{experiment}"


def _draws(settings) -> int:
    """Draws per controller of the section (fewer with ``--quick``)."""
    return QUICK_DRAWS if settings.quick else settings.draws


def _metrics(experiment: str, base: dict) -> dict:
    """The named metrics of one arm's experiment: planar2's, on every joint, with the arms'
    recovery thresholds and approximation bands as alternatives."""
    from armtrack.experiments import arm_claims as AC
    from armtrack.experiments import claims as C

    end = base["duration_s"]
    if experiment == "friction_step":
        t_step = base["events"][0]["time_s"]
        w = [C.FRICTION_BAND_FROM_S, end]
        out = {"primary": "band", "band": {"kind": "band", "window_s": w},
               "band_p95": {"kind": "band_p95", "window_s": w},
               "jump_10s": {"kind": "jump_error", "event_s": t_step}}
        for thr in AC.RECOVERY_THRESHOLDS_RAD:
            out[f"recovery_s@{C.tag(thr)}"] = {"kind": "recovery_time", "event_s": t_step, "threshold_rad": thr,
                                               "span_s": C.recovery_window_s(end)}
        return out
    t5, t17 = (e["time_s"] for e in base["events"][:2])
    steady = list(base["metrics"]["steady_state_window_s"])
    out = {"primary": "steady_state", "jump_5s": {"kind": "jump_error", "event_s": t5},
           "jump_17s": {"kind": "jump_error", "event_s": t17},
           "steady_state": {"kind": "steady_state", "window_s": steady},
           "approx_error_max": {"kind": "approx_error_max", "window_s": [1.0, end]},
           "approx_error_steady": {"kind": "approx_error_max", "window_s": steady}}
    for band in AC.APPROX_BANDS_NM:
        for name, t in (("approx_response_5s", t5), ("approx_response_17s", t17)):
            out[f"{name}@{C.tag(band)}"] = {"kind": "approx_response_time", "event_s": t, "band_nm": band}
    return out


def untuned(tuned, arm: str, experiment: str) -> dict:
    """``{controller: why}`` of the controllers that run at the scenario's own gains on
    ``arm``'s ``experiment``: no feasible trial in their tune, or no tuned gains at all."""
    from armtrack.experiments.reproduce import CONTROLLERS

    have = (tuned.arms.get(arm) or {}).get(experiment) or {}
    why = ((((tuned.meta.get("arms") or {}).get(arm) or {}).get("objectives") or {}).get(experiment) or {}).get(
        "infeasible") or {}
    return {c: why.get(c, f"no tuned gains in {tuned.source}") for c in CONTROLLERS if c not in have}


def study_definitions(settings, tuned) -> dict[str, dict]:
    """The arms' sweeps (the sweep-file schema of :mod:`armtrack.studies`), by name."""
    from armtrack.experiments.reproduce import COMPARED, CONTROLLERS, DRAW_MODEL, DRAW_SEED, _shipped, own_overrides

    n = _draws(settings)
    out = {}
    for arm in ARMS:
        for exp in EXPERIMENTS:
            base = _shipped(scenario_name(arm, exp))
            metrics = _metrics(exp, base)
            gains = (tuned.arms.get(arm) or {}).get(exp) or {}
            for c in CONTROLLERS:
                over = own_overrides(gains.get(c, {}), c, base)
                name = f"arms_{arm}_{exp}_{c}"
                out[name] = {"name": name, "base": copy.deepcopy(base), "controllers": [c], "overrides": over,
                             "metrics": copy.deepcopy(metrics), "series": True}
                if c in COMPARED:
                    name = f"arms_draws_{arm}_{exp}_{c}"
                    out[name] = {"name": name, "base": copy.deepcopy(base), "controllers": [c], "overrides": over,
                                 "metrics": copy.deepcopy(metrics),
                                 "monte_carlo": {"samples": n, "seed": DRAW_SEED, **copy.deepcopy(DRAW_MODEL)}}
    return out


def section(settings, tuned, sweeps, results, studies_dir, series, scenarios, planar2_claims):
    """The typed "other arms" section (:class:`armtrack.experiments.results.Arms`): every
    arm's runs, its claims judged; the nominal runs' series go to ``series`` under
    ``("arms", arm, experiment, controller)`` and the scenarios of the runs shown to
    ``scenarios``."""
    from armtrack import robots
    from armtrack.experiments import arm_claims as AC
    from armtrack.experiments import results as R
    from armtrack.experiments.reproduce import (COMPARED, CONTROLLERS, DRAW_MODEL, DRAW_SEED, draw_runs,
                                                load_series, resolved_toml, specs_by_run_id)

    n = _draws(settings)
    verdicts = {c.id: c.verdict for c in planar2_claims}
    arms = {}
    for arm in ARMS:
        exps = {}
        for exp in EXPERIMENTS:
            nominal, draws, status = {}, {}, {}
            for c in CONTROLLERS:
                name = f"arms_{arm}_{exp}_{c}"
                specs = specs_by_run_id(sweeps[name])
                r = next(iter(results[name]), None)
                stem = f"arms_{arm}_{exp}_{c}"
                if r is None:
                    nominal[c] = R.SharedRun(status=RunStatus.FAILED.value, error="run missing from the store",
                                             metrics={})
                else:
                    scenarios[stem] = resolved_toml(specs[r.run_id])
                    s = load_series(studies_dir / name, r.run_id)
                    if s is not None:
                        series[("arms", arm, exp, c)] = s
                    nominal[c] = R.SharedRun(status=r.status, error=r.error or "", metrics=json_ready(r.metrics),
                                             scenario=f"scenarios/{stem}.toml")
                if c in COMPARED:
                    name = f"arms_draws_{arm}_{exp}_{c}"
                    draws[c] = draw_runs(results[name])
                    status[c] = {k.value: sum(x.status == k for x in draws[c]) for k in RunStatus}
                    specs = specs_by_run_id(sweeps[name])
                    first = sorted(results[name], key=lambda x: x.params.get("draw", 0))[:1]
                    if first and first[0].run_id in specs:
                        scenarios[f"{stem}_draw0"] = resolved_toml(specs[first[0].run_id])
            exps[exp] = R.ArmExperiment(
                scenario=f"examples/{scenario_name(arm, exp)}.toml",
                gains=json_ready((tuned.arms.get(arm) or {}).get(exp) or {}), untuned=untuned(tuned, arm, exp),
                nominal=nominal, draws=draws, status=status)
        robot = robots.load(arm)
        judged = AC.judge(exps, robot.dof, n, verdicts)
        arms[arm] = R.Arm(robot=arm, n_joints=robot.dof, rated_payload_kg=RATED_PAYLOAD_KG[arm],
                          friction_step=exps["friction_step"], load_change=exps["load_change"], claims=judged,
                          animation=f"arms/{arm}_load_change.html")
    return R.Arms(quick=settings.quick, draws=n, seed=DRAW_SEED, model=DRAW_MODEL,
                  tuned_source=tuned.source, arms=arms, count=AC.count(arms))
