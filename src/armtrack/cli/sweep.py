"""``armtrack sweep`` and ``armtrack sweep-report``: gain grids and Monte Carlo studies
into a resumable run store, and their summary."""

from __future__ import annotations

from pathlib import Path

from armtrack.cli._output import check_folder_target
from armtrack.cli._shared import (add_executor_options, add_force_option, check_executor_options, dask_client_of,
                                  resume_command)
from armtrack.cli._shared import add_import_option  # the user's modules (--import)
from armtrack.errors import InputError
from armtrack.progress import Progress, clock


def add_parsers(sub) -> None:
    s = sub.add_parser("sweep", help="run a sweep file (grid / Monte Carlo) into DIR/runs.sqlite; resumable")
    s.add_argument("sweep", help="sweep TOML file (see examples/sweep_gains.toml)")
    s.add_argument("--out", required=True, help="output folder (runs.sqlite; re-running resumes)")
    add_executor_options(s)
    s.add_argument("--wait", action="store_true",
                   help="if another sweep writes into --out, wait for it to end, then resume (default: exit 2)")
    add_import_option(s)
    add_force_option(s)
    s.set_defaults(func=run_sweep)

    s = sub.add_parser("sweep-report", help="summary tables, figures and worst-case scenarios of a sweep")
    s.add_argument("dir", help="a sweep's output folder")
    s.add_argument("--out", help="report folder (default DIR/report); another folder must be new or a report's")
    s.add_argument("--no-figures", action="store_true", help="tables and scenarios only")
    add_force_option(s)
    s.set_defaults(func=run_report)


def sweep_text(v) -> str:
    """A sweep's progress line: runs done / failed / remaining and the ETA."""
    eta = "--:--" if v.eta_s is None else clock(v.eta_s)
    return (f"{v.done}/{v.total} done, {v.info.get('failed', 0)} failed, {v.total - v.done} remaining, "
            f"ETA {eta}")


def run_sweep(args) -> int:
    check_executor_options(args)
    from armtrack.studies.filecheck import check_sweep_file

    check_sweep_file(args.sweep)  # its top level, before numba, scipy or Pinocchio loads
    from armtrack.studies import Sweep, run

    sweep = Sweep.from_toml(args.sweep)
    check_folder_target(args.out, "sweep", force=args.force)
    bar = Progress("sweep", delay_s=0.0, text=sweep_text)
    with dask_client_of(args) as client:
        try:
            summary = run(sweep, args.out, client, workers=args.workers, wait=args.wait,
                          progress=lambda done, failed, total: bar.update(done, total, failed=failed),
                          resume=resume_command(args, "sweep", args.sweep))
        finally:
            bar.end()
    print(f"{summary['done']} of {summary['total']} runs in {args.out}/runs.sqlite "
          f"({summary['skipped']} from before; this session: {summary['ok']} ok, {summary['limits_exceeded']} "
          f"limits_exceeded, {summary['diverged']} diverged, {summary['failed']} failed, {summary['retried']} sent "
          f"again after a lost worker; {summary['wall_s']:.1f} s)")
    return 0


def run_report(args) -> int:
    from armtrack.studies import load_results
    from armtrack.studies.summary import controller_stats, failure_table, win_rates, write_report

    res = load_results(args.dir)
    if not len(res):
        raise InputError(f"{args.dir}: the run store holds no finished run yet")
    if args.out is not None:  # DIR/report is the sweep's own; any other folder must be a report's or new
        check_folder_target(args.out, "sweep-report", force=args.force)
    out = Path(args.out) if args.out else Path(args.dir) / "report"
    written = write_report(res, out)
    if not args.no_figures:
        from armtrack.report.studies import write_figures

        written += write_figures(res, out)
    prim = res.primary
    stats = {(r["controller"], r["metric"]): r for r in controller_stats(res)}
    fails = {r["controller"]: r for r in failure_table(res)}
    if res.partial:
        print(f"partial: {len(res)} of {res.total} runs (the sweep is still running, or stopped: re-run it to "
              "complete the store)")
    print(f"{len(res)} runs, primary metric {prim} (lower is better); fail % = diverged or failed, "
          "limits % = finished outside the limits")
    print(f"  {'controller':<11}{'runs':>6}{'fail %':>8}{'limits %':>10}{'median':>11}{'p95':>11}{'worst':>11}")
    g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    for c in res.controllers:
        st, f = stats.get((c, prim), {}), fails[c]
        print(f"  {c:<11}{f['runs']:>6}{100 * (f['failure_rate'] or 0):>8.1f}"
              f"{100 * (f['limits_exceeded_rate'] or 0):>10.1f}{g(st.get('median')):>11}"
              f"{g(st.get('p95')):>11}{g(st.get('worst')):>11}")
    wr = [r for r in win_rates(res) if r["controller"] == res.controllers[0]]
    if wr:
        print(f"  paired win rate of {res.controllers[0]} on {prim}: "
              + ", ".join(f"vs {r['versus']} {g(r['win_rate'])} ({r['pairs']} pairs)" for r in wr))
    print(f"wrote {len(written)} files to {out}")
    return 0
