"""``armtrack plan``'s self-collision check of every plan before it is written
(:mod:`armtrack.robots.collision`): ``--srdf``, ``--allow-collisions``."""

from __future__ import annotations

import sys
from pathlib import Path

from armtrack.errors import InputError


def add_arguments(s) -> None:
    s.add_argument("--srdf", help="URDF robots: SRDF file whose <disable_collisions> link pairs are not checked for self-collision")
    s.add_argument("--allow-collisions", action="store_true", help="write a plan that drives the robot through itself "
                   "(with a warning) instead of refusing it")


def check_collisions(args, traj, robot) -> str:
    """Check the plan at its output samples (every ``--dt``) before anything is written.

    Returns what the command's summary line says of it; raises the one-line refusal of a
    colliding plan unless ``--allow-collisions``, which prints a warning instead."""
    from armtrack.robots.collision import CollisionModel, SelfCollisionError, check_self_collision

    if args.srdf is not None and not Path(args.srdf).is_file():
        from armtrack._files import missing_file

        raise InputError(f"--srdf: SRDF {missing_file(Path(args.srdf))}")
    try:
        model = CollisionModel(robot, srdf=args.srdf)
    except InputError as exc:
        text = str(exc)
        raise InputError("--srdf" + text[len("srdf"):] if text.startswith("srdf:") else text) from None
    if not model.checked:
        return model.summary()
    sample = traj.sample(args.dt)
    hint = ("change the waypoints, give the pairs that may touch in an SRDF (--srdf), "
            "or pass --allow-collisions to write it anyway")
    try:
        check_self_collision(robot, sample.q, sample.t, hint=hint, model=model)
    except SelfCollisionError as exc:
        if not args.allow_collisions:
            raise
        print(f"armtrack: warning: {exc.fact} (allowed by --allow-collisions)", file=sys.stderr)
        return f"links {exc.contact.link_a} and {exc.contact.link_b} collide (written by --allow-collisions)"
    return f"no self-collision in {len(sample.t)} samples ({model.summary()})"
