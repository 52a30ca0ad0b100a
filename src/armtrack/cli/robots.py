"""``armtrack robots``: the built-in robots, or one robot in detail."""

from __future__ import annotations

from armtrack.cli._shared import add_urdf_options, robot_of


def add_parser(sub) -> None:
    s = sub.add_parser("robots", help="list the built-in robots, or describe one robot (--robot)")
    s.add_argument("--robot", help="built-in robot name ({robots}) or URDF path, to describe")
    add_urdf_options(s)
    s.set_defaults(func=run)


def run(args) -> int:
    from armtrack import robots

    if args.robot is not None:  # one robot in detail: chain, limits, tool and base frames
        robot = robot_of(args)
        print(f"{robot.name}: {robot.dof} joints, base frame {robot.base_frame}, tool frame {robot.tool_frame}")
        print(f"source: {robot.source}")
        print(f"velocity, acceleration and jerk limits: {robot.limits_source}")
        print("joint                      lower      upper   velocity     effort  acceleration       jerk")
        for k, jn in enumerate(robot.joint_names):
            acc = "-" if robot.acceleration_limit is None else f"{robot.acceleration_limit[k]:.4g}"
            jerk = "-" if robot.jerk_limit is None else f"{robot.jerk_limit[k]:.4g}"
            print(f"{jn:<22} {robot.position_lower[k]:10.4g} {robot.position_upper[k]:10.4g} "
                  f"{robot.velocity_limit[k]:10.4g} {robot.effort_limit[k]:10.4g} {acc:>13} {jerk:>10}")
        return 0
    rows = [(n, robots.load(n)) for n in robots.names()]
    w = max(len(n) for n, _ in rows)
    fw = max(len(r.base_frame) for _, r in rows)
    print(f"{'name':<{w}}  dof  {'base frame':<{fw}}  source")
    for name, r in rows:
        print(f"{name:<{w}}  {r.dof:>3}  {r.base_frame:<{fw}}  {r.source}")
    print("URDF arms: armtrack robots --robot path/to/arm.urdf [--tool-frame F] [--joints J1,J2,...]")
    return 0
