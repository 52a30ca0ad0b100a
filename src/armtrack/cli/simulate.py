"""``armtrack simulate``: one closed-loop run of a scenario file."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from armtrack.cli._output import OutputDir, check_disk, check_memory, check_out_dir, marker_command
from armtrack.cli._shared import Progress, add_force_option, closest, fmt_vec, load_scenario_file, status_lines
from armtrack.cli._shared import CONTROLLER_HINT, add_import_option  # the user's modules (--import)


def add_parser(sub) -> None:
    s = sub.add_parser("simulate", help="run one scenario file (TOML)")
    s.add_argument("scenario", help="scenario TOML file (see examples/)")
    s.add_argument("--controller", metavar="NAME",
                   help="run this controller instead of the scenario's; one of: {controllers}")
    s.add_argument("--out", required=True, help="output folder: scenario.toml, timeseries.csv, metrics.json, tracking.png")
    s.add_argument("--html", action="store_true", help="also write tracking.html: the tracking figure, zoomable (offline)")
    s.add_argument("--animate", action="store_true",
                   help="also write animation.html (the arm moving in 3-D, offline) and tracking.html")
    add_import_option(s)
    add_force_option(s)
    s.set_defaults(func=run)


def run_memory_bytes(sc, n_runs: int) -> int:
    """Estimated peak memory of ``n_runs`` runs of scenario ``sc`` held at once [bytes]:
    their logs plus the metrics' temporaries over one run (the CSV is written in blocks
    and the figures draw a bounded number of points)."""
    from armtrack.sim.result import SimResult

    o, n = sc.options, sc.robot.dof
    rows = o.n_steps // o.log_every + 1  # the metrics and figures work on the logged rows
    return (n_runs * SimResult.nbytes_for(o.n_steps, n, o.log_every)
            + SimResult.WORK_BYTES_PER_SAMPLE_JOINT * rows * n + SimResult.WORK_BYTES_FIXED)


def check_run_outputs(sc, n_runs: int, n_csv: int, out_arg: str, what: str) -> None:
    """Refuse runs whose logs would not fit in memory, or whose CSVs would not fit on disk."""
    runs = f"{n_runs} runs of " if n_runs > 1 else ""
    check_memory(run_memory_bytes(sc, n_runs), f"{what}: {runs}{sc.options.duration_s:g} s at "
                 f"{sc.options.control_dt_s:g} s steps")
    rows, n = sc.options.n_steps // sc.options.log_every + 1, sc.robot.dof
    # ~22 characters per value at 17 significant digits
    check_disk(n_csv * rows * (1 + 8 * n) * 22, "the time series", out_arg)


def write_pages(args, sc, result, out, label) -> list[str]:
    """``--html``: tracking.html; ``--animate``: animation.html too (plotly is imported
    only here, so a plain ``simulate`` costs nothing more)."""
    pages = []
    if args.html or args.animate:
        from armtrack.report.interactive import tracking_page

        tracking_page(result, out / "tracking.html", scenario=label)
        pages.append("tracking.html")
    if args.animate:
        from armtrack.report.animation import animate_result

        animate_result(sc.robot, result, out / "animation.html", title=label)
        pages.append("animation.html")
    return pages


def run(args) -> int:
    from armtrack import control

    if args.controller is not None and args.controller not in control.names():
        closest(args.controller, control.names(), "controller", "--controller", CONTROLLER_HINT)
    check_out_dir(args.out, force=args.force)  # before the scenario's robot and kernels are imported
    sc = load_scenario_file(args.scenario)
    from armtrack.report.figures import plot_tracking
    from armtrack.scenario.metrics import run_metrics

    if args.controller is not None:
        sc = sc.with_controller(args.controller)
    label = sc.name or Path(args.scenario).stem
    check_run_outputs(sc, 1, 1, args.out, "simulate")
    with OutputDir(args.out, "simulate", force=args.force) as out:
        progress = Progress(sc.controller.name)
        try:
            result = sc.run(progress=progress, raise_on_failure=False)
        finally:
            progress.end()
        metrics = run_metrics(result, sc)
        (out / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
        (out / "metrics.json").write_text(json.dumps(metrics, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        result.to_csv(out / "timeseries.csv")
        plot_tracking(result, out / "tracking.png", scenario=label)
        pages = write_pages(args, sc, result, out, label)
        kept = None
        if not result.completed and _holds_complete_run(Path(args.out)):  # a failed re-run loses no good run
            kept = Path(args.out)
            out.redirect(kept.with_name(kept.name + ".diverged"))
        target = out.commit()
    w = metrics["windows_s"]
    if sc.unwrap_note is not None:
        print(sc.unwrap_note)
    print(f"{label}: {sc.controller.name} on {sc.robot.name}, {result.t[-1]:g} s of {sc.options.duration_s:g} s logged"
          + ("" if result.completed else " (stopped early)"))
    print(f"  status                 {result.status.value}")
    print(f"  |e(0)| [rad]           {fmt_vec(metrics['initial_abs_error_rad'])}")
    print(f"  max |e| [rad] t >= {w['settled'][0]:g} s {fmt_vec(metrics['max_abs_error_rad'])}")
    end = lambda win: f"[{win[0]:g}, {sc.options.duration_s if win[1] is None else win[1]:g}]"  # noqa: E731 (None: the run's end)
    print(f"  band [rad] {end(w['band']):<12}{fmt_vec(metrics['band_rad'])}")
    for t, v in metrics["jump_error_rad"].items():
        print(f"  jump error at {t:>5} s  {fmt_vec(v)}")
    print(f"  steady-state [rad]     {fmt_vec(metrics['steady_state_error_rad'])}  over {end(w['steady_state'])}")
    print(f"  wrote {target / 'scenario.toml'}, timeseries.csv, metrics.json, tracking.png" + "".join(f", {p}" for p in pages))
    lines, code = status_lines(sc.controller.name, result, target, kept)
    for line in lines:
        print(line, file=sys.stderr)
    return code


def _holds_complete_run(folder: Path) -> bool:
    """``folder`` holds a run of ``simulate`` that reached its end."""
    from armtrack.sim.result import RunStatus  # after a run: armtrack.sim is loaded

    try:
        status = RunStatus(json.loads((folder / "metrics.json").read_text(encoding="utf-8")).get("status"))
    except (OSError, ValueError, AttributeError):
        return False
    return marker_command(folder) == "simulate" and not status.is_failure
