"""``armtrack rectangle``: the paper's rectangle benchmark (Table 1, Fig. 4, Fig. 5)."""

from __future__ import annotations

import json

import numpy as np

from armtrack.cli._output import OutputDir
from armtrack.cli._shared import add_force_option, add_urdf_options, float_list, option_names, robot_of
from armtrack.errors import InputError


def add_parser(sub) -> None:
    s = sub.add_parser("rectangle", help="the paper's rectangle benchmark (Fig. 4, Fig. 5, Table 1)")
    s.add_argument("--robot", default="ur5", help="built-in robot name ({robots}) or URDF path")
    add_urdf_options(s)
    s.add_argument("--base-offset", help="x,y,z[,yaw_deg]: pose of the paper's base frame (the corners' frame) in the robot's base frame [m, deg]")
    s.add_argument("--spacing-cm", type=float, default=5.0, help="waypoint spacing along the edges [cm]")
    s.add_argument("--out", required=True, help="output folder: rectangle.json, fig4_joint1.png, fig5_cartesian_error.png")
    add_force_option(s)
    s.set_defaults(func=run)


def parse_base_offset(text: str | None):
    """``x,y,z[,yaw_deg]`` [m, deg] -> homogeneous (4, 4) pose of the paper's base frame."""
    if text is None:
        return None
    v = float_list(text, "--base-offset")
    if v.size not in (3, 4) or not np.all(np.isfinite(v)):
        raise InputError(f"--base-offset: must be x,y,z[,yaw_deg] (3 or 4 finite numbers), got {text!r}")
    yaw = np.radians(v[3]) if v.size == 4 else 0.0
    T = np.eye(4)
    T[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = v[:3]
    return T


def run(args) -> int:
    import math

    from armtrack import _robot_names

    offset = parse_base_offset(args.base_offset)
    if not (math.isfinite(args.spacing_cm) and args.spacing_cm > 0):
        raise InputError(f"--spacing-cm: must be > 0, got {args.spacing_cm!r}")
    _robot_names.check_name(args.robot, "--robot")
    from armtrack.experiments import rectangle
    from armtrack.report.figures import plot_rectangle_cartesian_error, plot_rectangle_joint1
    with OutputDir(args.out, "rectangle", force=args.force) as out:
        robot = robot_of(args)
        with option_names(spacing_cm="--spacing-cm", base_offset="--base-offset"):
            res = rectangle.run(robot, spacing_cm=args.spacing_cm, base_offset=offset)
        text = json.dumps(res.as_dict(), indent=1, sort_keys=True)
        (out / "rectangle.json").write_text(text + "\n", encoding="utf-8")
        plot_rectangle_joint1(res, out / "fig4_joint1.png")
        plot_rectangle_cartesian_error(res, out / "fig5_cartesian_error.png")
        target = out.commit()
    print(rectangle_table(res))
    print(f"wrote {target / 'rectangle.json'}, {target / 'fig4_joint1.png'}, {target / 'fig5_cartesian_error.png'}")
    return 0


def rectangle_table(res) -> str:
    from armtrack.experiments.rectangle import PAPER

    lines = [
        f"Rectangle benchmark on {res.robot}: {len(res.waypoint_times)} waypoints, "
        f"{res.spacing_cm:g} cm spacing, largest joint step between waypoints {res.max_waypoint_step_rad:.3g} rad",
        "",
        "max Cartesian error [cm]          ours      paper",
    ]
    for m, r in res.methods.items():
        lines.append(f"  {m:<10}                 {r.max_cartesian_error_cm:9.4g}  {PAPER['max_cartesian_error_cm'].get(m, float('nan')):9.3g}")
    lines += ["", "joint-1 over [2, 3] s            change [rad] (paper)   max|dq1| [rad/s] (paper)"]
    for m, r in res.methods.items():
        pc = PAPER["joint1_displacement_change_rad"].get(m)
        pv = PAPER["joint1_velocity_band_rad_s"].get(m)
        lines.append(
            f"  {m:<10}                     {r.joint1_displacement_change_rad:8.4g} ({pc if pc is not None else '-'})"
            f"          {r.joint1_velocity_band_rad_s:8.4g} ({pv if pv is not None else '-'})"
        )
    n = len(next(iter(res.methods.values())).mean_position_error_rad)
    head = "".join(f"{'j' + str(j + 1):>10}" for j in range(n))
    lines += ["", f"Table 1: mean signed error per joint{'':4}{head}"]
    for key, label in (("mean_position_error_rad", "pos [rad]"), ("mean_velocity_error_rad_s", "vel [rad/s]")):
        for m, r in res.methods.items():
            ours = getattr(r, key)
            lines.append(f"  {m:<9}{label:<12} ours      " + "".join(f"{x:10.3g}" for x in ours))
            paper = PAPER[key].get(m)
            if paper is not None and len(paper) == n:
                lines.append(f"  {m:<9}{label:<12} paper     " + "".join(f"{x:10.3g}" for x in paper))
    lines += ["", "max |jerk| per joint [rad/s³]"]
    for m, r in res.methods.items():
        lines.append(f"  {m:<10} " + "".join(f"{x:10.3g}" for x in r.max_jerk))
    lines += ["", "against a Cartesian straight-line plan (not one of the paper's planners; path error = distance",
              "of the tool from the rectangle, ∫jerk² over the rectangle part, summed over the joints)",
              "                       path error [cm]   ∫jerk² [rad²/s⁵]   duration [s]"]
    span = res.edge_s * 4
    for m, r in res.methods.items():
        lines.append(f"  {m:<20} {r.max_path_error_cm:15.4g}   {np.sum(r.jerk_squared_integral_rectangle):16.4g}   {span:12.4g}")
    line = res.cartesian_line
    if line is not None and line.fraction == 1.0:
        lines.append(f"  {'cartesian line':<20} {line.max_path_error_cm:15.4g}   {np.sum(line.jerk_squared_integral):16.4g}   "
                     f"{line.duration_s:12.4g}")
    elif line is not None:
        lines.append(f"  cartesian line: not achieved ({line.stop})")
    return "\n".join(lines)
