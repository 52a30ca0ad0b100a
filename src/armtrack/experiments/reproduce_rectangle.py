"""The rectangle part of ``armtrack reproduce``: the rectangle on both IK branches at
every spacing as tasks for the reproduction's pool (plain data back; no Trajectory
crosses processes), and the typed sections they become (the rectangle, the spacing study,
the IK branches, Table 1's consistency check; docs/method.md §7)."""

from __future__ import annotations

import math

import numpy as np

from armtrack._json import json_ready
from armtrack.experiments import claims as C
from armtrack.experiments import published
from armtrack.experiments import results as R
from armtrack.planning import Trajectory

__all__ = ["elbow_down_seed", "rectangle_task", "rectangle_section"]


def elbow_down_seed(robot) -> np.ndarray:
    """The seed of the elbow-down branch: the elbow-up first solution at p1 (seeded from
    the home q = 0) with the elbow flipped, (q2, q3) -> (q2 + q3, −q3)."""
    from armtrack.experiments import rectangle
    from armtrack.robots.ik import default_seed

    q = robot.ik(rectangle.CORNERS_CM[0] / 100.0, q0=default_seed(robot))
    q = np.array(q, dtype=float)
    q[1], q[2] = q[1] + q[2], -q[2]
    return q


def rectangle_task(spacing_cm: float, ik_grid_cm: float, full: bool, branch: str = "elbow-up") -> dict:
    """One rectangle run in a worker (plain data back; no Trajectory crosses processes)."""
    from armtrack import robots
    from armtrack.experiments import rectangle

    ur5 = robots.load("ur5")
    seed = None if branch == "elbow-up" else elbow_down_seed(ur5)
    res = rectangle.run(ur5, spacing_cm=spacing_cm, ik_grid_cm=ik_grid_cm, cartesian_line=full, ik_seed=seed)
    methods = {}
    for m, r in res.methods.items():
        d = {
            "max_cartesian_error_cm": r.max_cartesian_error_cm,
            "mean_position_error_rad": r.mean_position_error_rad.tolist(),
            "max_abs_position_error_rad": r.max_abs_position_error_rad.tolist(),
            "mean_velocity_error_rad_s": r.mean_velocity_error_rad_s.tolist(),
            "max_abs_velocity_error_rad_s": r.max_abs_velocity_error_rad_s.tolist(),
            "joint1_displacement_change_rad": r.joint1_displacement_change_rad,
            "joint1_velocity_band_rad_s": r.joint1_velocity_band_rad_s,
            "max_jerk_rad_s3": r.max_jerk.tolist(),
            "jerk_squared_integral": r.jerk_squared_integral.tolist(),
            "jerk_squared_integral_total": float(np.sum(r.jerk_squared_integral)),
            "max_jerk_max": float(np.max(r.max_jerk)),
            "max_acceleration_jump_rad_s2": _acceleration_jump(r.trajectory),
            "max_path_error_cm": r.max_path_error_cm,
            "jerk_squared_integral_rectangle_total": float(np.sum(r.jerk_squared_integral_rectangle)),
        }
        if full:
            d["curves"] = {
                "cartesian_error_cm": r.cartesian_error_cm.tolist(),
                "joint1_t": r.joint1_t.tolist(),
                "joint1_q": r.joint1_q.tolist(),
                "joint1_dq": r.joint1_dq.tolist(),
                "joint1_ddq": r.joint1_ddq.tolist(),
            }
        methods[m] = d
    out = {"spacing_cm": float(spacing_cm), "n_waypoints": int(len(res.waypoint_times)), "branch": branch,
           "first_solution_rad": res.joint_waypoints[1].tolist(),
           "max_waypoint_step_rad": res.max_waypoint_step_rad, "methods": methods}
    if full:
        import dataclasses

        # what report.figures draws Fig. 4 and Fig. 5 from (the CLI's figures): the result
        # without its trajectories (they stay in the worker), the paper's planners only
        out["figure_result"] = dataclasses.replace(res, methods={
            m: dataclasses.replace(r, trajectory=None) for m, r in res.methods.items() if m in published.PLANNERS})
        # the animation's plans, as plain data (Trajectory.from_dict rebuilds them exactly)
        out["plans"] = {m: res.methods[m].trajectory.to_dict() for m in published.PLANNERS}
        out["sample_times_s"] = res.sample_times.tolist()
        out["consistency"] = _table1_consistency(ur5, res)
        out["t_start_s"], out["edge_s"] = res.t_start_s, res.edge_s
        line = res.cartesian_line.as_dict()
        if line["jerk_squared_integral"] is not None:
            line["jerk_squared_integral_total"] = float(np.sum(line["jerk_squared_integral"]))
        out["cartesian_line"] = line
    return out


def _acceleration_jump(traj) -> float:
    """Largest jump of any joint's acceleration across a breakpoint of the plan [rad/s²],
    exact from its pieces (0 for a C² plan; a jump is a jerk impulse that no max |jerk|
    of the pieces shows)."""
    return float(np.max(traj.max_derivative_jump(2)))


def _table1_consistency(robot, res) -> dict:
    """Cartesian error the paper's own Table 1 mean joint errors imply on this rectangle:
    max over the sample instants of |FK(q_ideal + δq) − FK(q_ideal)| [cm], δq = the
    paper's mean position error per joint (docs/method.md §7)."""
    paper = published.table1()["mean_position_error_rad"]
    out = {"rad": {}, "deg": {}}
    for m, dq in paper.items():
        for unit, scale in (("rad", 1.0), ("deg", math.pi / 180.0)):
            delta = scale * np.asarray(dq, dtype=float)
            disp = [np.linalg.norm(robot.tool_position(q + delta) - robot.tool_position(q)) for q in res.ideal_q]
            out[unit][m] = float(np.max(disp) * 100.0)
    return out


def _planner_metrics(methods: dict) -> dict:
    return {m: R.PlannerMetrics(**json_ready(v)) for m, v in methods.items()}


def rectangle_section(settings, rect) -> tuple[dict, dict]:
    """The rectangle, the spacing study, both IK branches and Table 1's consistency (the
    fields of :class:`~armtrack.experiments.results.Results` they fill), and the default
    spacing's curves for the figures."""
    main = rect[("elbow-up", settings.rectangle_spacing_cm)]
    curves = {m: d.pop("curves") for m, d in main["methods"].items()}
    curves["sample_times_s"] = main["sample_times_s"]
    curves["figure_result"] = main.pop("figure_result")
    curves["plans"] = {m: Trajectory.from_dict(p, source=f"rectangle plan {m}") for m, p in main.pop("plans").items()}
    rectangle = R.Rectangle(
        robot="ur5", spacing_cm=main["spacing_cm"], n_waypoints=main["n_waypoints"],
        max_waypoint_step_rad=main["max_waypoint_step_rad"], n_samples=len(main["sample_times_s"]),
        t_window_s=[main["t_start_s"], main["t_start_s"] + 4 * main["edge_s"]],
        joint1_window_s=[main["t_start_s"], main["t_start_s"] + 1.0], ik_grid_cm=settings.ik_grid_cm,
        methods=_planner_metrics(main["methods"]), cartesian_line=R.CartesianLine(**json_ready(main["cartesian_line"])))
    paper_cart = published.rectangle()["max_cartesian_error_cm"]
    sp_list = list(settings.spacings_cm)
    up = {sp: rect[("elbow-up", sp)]["methods"] for sp in sp_list}
    cart = {m: [up[s][m]["max_cartesian_error_cm"] for s in sp_list] for m in published.PLANNERS}

    def max_abs_mean(key):
        return {m: [float(np.max(np.abs(up[s][m][key]))) for s in sp_list] for m in published.PLANNERS}

    reach = {}
    for m in published.PLANNERS:
        ok = [s for s, v in zip(sp_list, cart[m]) if C.at_magnitude(v, paper_cart[m])]
        reach[m] = max(ok) if ok else None
    study = R.SpacingStudy(
        spacings_cm=sp_list, max_cartesian_error_cm=cart,
        max_abs_mean_position_error_rad=max_abs_mean("mean_position_error_rad"),
        max_abs_mean_velocity_error_rad_s=max_abs_mean("mean_velocity_error_rad_s"),
        n_waypoints=[rect[("elbow-up", s)]["n_waypoints"] for s in sp_list],
        ranking=[sorted(published.PLANNERS, key=lambda m: cart[m][i]) for i in range(len(sp_list))],
        paper_magnitude_spacing_cm=reach)
    cons = main["consistency"]
    table1 = R.Table1Consistency(
        implied_max_cartesian_error_cm=cons["rad"], implied_if_degrees_cm=cons["deg"],
        paper_max_cartesian_error_cm=paper_cart, ratio={m: cons["rad"][m] / paper_cart[m] for m in cons["rad"]},
        rule="max over the 200 sample instants of |FK(q_ideal + dq_paper) - FK(q_ideal)|, "
             "dq_paper = the paper's Table 1 mean position error of each joint")
    return {
        "rectangle": rectangle,
        "spacing_study": study,
        "rectangle_branches": {b: {f"{sp:g}": _planner_metrics(rect[(b, sp)]["methods"]) for sp in sp_list}
                               for b in C.IK_BRANCHES},
        "ik_branches": {b: R.IKBranch(seed=C.IK_BRANCHES[b], first_solution_rad=rect[(b, sp_list[0])]["first_solution_rad"])
                        for b in C.IK_BRANCHES},
        "table1_consistency": table1,
    }, curves
