"""``armtrack robots``: the built-in robots, or one robot in detail."""

from __future__ import annotations

from armtrack.cli._shared import add_urdf_options, robot_of


def add_parser(sub) -> None:
    s = sub.add_parser("robots", help="list the built-in robots, or describe one robot (--robot)")
    s.add_argument("--robot", help="built-in robot name ({robots}) or URDF path, to describe")
    add_urdf_options(s)
    s.set_defaults(func=run)


def run(args) -> int:
    if args.robot is not None:  # one robot in detail: chain, joint types, limits and their origins, frames
        robot = robot_of(args)
        print(f"{robot.name}: {robot.dof} joints, base frame {robot.base_frame}, tool frame {robot.tool_frame}")
        print(f"source: {robot.source}")
        print(f"velocity, acceleration and jerk limits: {robot.limits_source}")
        for note in robot.notes:
            print(f"note: {note}")
        print(joint_table(robot))
        return 0
    from armtrack import robots

    rows = [(n, robots.load(n)) for n in robots.names()]
    w = max(len(n) for n, _ in rows)
    fw = max(len(r.base_frame) for _, r in rows)
    print(f"{'name':<{w}}  dof  {'base frame':<{fw}}  source")
    for name, r in rows:
        print(f"{name:<{w}}  {r.dof:>3}  {r.base_frame:<{fw}}  {r.source}")
    print("URDF arms: armtrack robots --robot path/to/arm.urdf [--tool-frame F] [--joints J1,J2,...] [--limits joint_limits.yaml]")
    return 0


#: One letter per limit origin in the joint table (Robot.limit_origins).
ORIGIN_CODES = {"URDF": "U", "published": "P", "limits file": "F", "limits=": "L", "none": "-", "none (continuous)": "-",
                "built-in": "B"}


def joint_table(robot) -> str:
    """The joints of ``robot``: type, then each limit with where it came from (one letter)."""
    import numpy as np

    keys = ("lower", "upper", "velocity", "effort", "acceleration", "jerk")
    values = {"lower": robot.position_lower, "upper": robot.position_upper, "velocity": robot.velocity_limit,
              "effort": robot.effort_limit, "acceleration": robot.acceleration_limit, "jerk": robot.jerk_limit}
    origins = robot.limit_origins or {}
    w = max(22, *(len(j) for j in robot.joint_names))
    lines = [f"{'joint':<{w}} {'type':<10} " + " ".join(f"{k:>15}" for k in keys)]
    for j, jn in enumerate(robot.joint_names):
        cells = []
        for key in keys:
            v = values[key]
            origin = origins[key][j] if key in origins else ("built-in" if v is not None else "none")
            if v is None or (key in ("acceleration", "jerk") and not np.isfinite(v[j])):
                cells.append(f"{'-':>15}")  # no limit
            else:
                cells.append(f"{f'{v[j]:.4g}' + ' ' + ORIGIN_CODES.get(origin, '?'):>15}")
        lines.append(f"{jn:<{w}} {robot.joint_types[j]:<10} " + " ".join(cells))
    lines.append("limit from: U URDF, P table published with armtrack, F --limits file, L limits=, "
                 "B built-in model (see its source), - none (inf: a continuous joint)")
    return "\n".join(lines)
