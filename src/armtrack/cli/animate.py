"""``armtrack animate``: one offline HTML page of the arm moving, from a run folder, a
saved plan or a scenario (simulated first)."""

from __future__ import annotations

import sys
from pathlib import Path

from armtrack.cli._output import check_file_target, write_atomic
from armtrack.cli._shared import Progress, add_urdf_options, robot_of, status_lines
from armtrack.errors import InputError


def add_parser(sub) -> None:
    s = sub.add_parser("animate", help="write an HTML page of the arm moving (3-D, offline) from a run, plan or scenario")
    s.add_argument("source", help="a folder written by 'armtrack simulate', a plan JSON ('armtrack plan --save'), "
                   "or a scenario TOML (simulated first)")
    s.add_argument("--out", required=True, help="the HTML file to write")
    s.add_argument("--robot", help="for a plan JSON: built-in robot name ({robots}) or URDF path (a plan does not name it)")
    add_urdf_options(s)
    s.add_argument("--controller", metavar="NAME", help="for a scenario: run this controller instead of the scenario's")
    s.add_argument("--partial", action="store_true", help="for a run folder: draw a time series that is cut short "
                   "(shorter than its finished run), saying so; without it such a file is refused")
    s.set_defaults(func=run)


def run(args) -> int:
    from armtrack.report import animate_files

    out = check_file_target(Path(args.out), "--out")
    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out: must name an .html file, got {args.out!r}")
    src = Path(args.source)
    is_plan = src.is_file() and src.suffix.lower() == ".json"
    is_scenario = src.is_file() and src.suffix.lower() == ".toml"
    if args.robot is not None and not is_plan:
        raise InputError(f"--robot: only a plan JSON needs a robot (a run or a scenario names its own), got {args.robot!r}")
    if args.partial and not src.is_dir():
        raise InputError(f"--partial: applies to a run folder (its time series cut short), got {args.source!r}")
    if args.controller is not None and not is_scenario:
        raise InputError(f"--controller: only a scenario TOML is run, got {args.controller!r} with {args.source!r}")
    if is_plan:
        if args.robot is None:
            raise InputError(f"--robot: a plan does not name its robot; give one to show {args.source!r}")
        robot = robot_of(args)
        write_atomic(out, lambda p: animate_files.animate_plan_file(src, robot, p))
    elif is_scenario:
        progress, ran = Progress("simulate"), []
        try:
            write_atomic(out, lambda p: ran.append(animate_files.animate_scenario(
                src, p, controller=args.controller, progress=progress)[1]))
        finally:
            progress.end()
    else:
        notes: list[str] = []
        try:
            write_atomic(out, lambda p: animate_files.animate_source(src, p, partial=args.partial, notes=notes))
        except InputError as exc:  # the option, not the function's argument
            raise InputError(str(exc).replace("with partial=True", "with --partial")) from None
        for note in notes:
            print(f"armtrack: {note}", file=sys.stderr)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB; opens offline in a browser)")
    if not is_scenario:
        return 0
    lines, code = status_lines(ran[0].controller, ran[0], out)  # a diverged run is shown up to where it stopped
    for line in lines:
        print(line, file=sys.stderr)
    return code
