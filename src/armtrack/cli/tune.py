"""``armtrack tune``: each controller of a tune file at its own best (Optuna on the study
engine), resumable, checked on held-out plants."""

from __future__ import annotations

import time  # noqa: F401 - the clock of the progress lines (tests set cli.tune.time.perf_counter)

from armtrack.cli._output import check_folder_target
from armtrack.cli._shared import (add_executor_options, add_force_option, check_executor_options, dask_client_of,
                                  resume_command)
from armtrack.cli._shared import add_import_option  # the user's modules (--import)
from armtrack.errors import InputError
from armtrack.progress import Progress, clock


def add_parser(sub) -> None:
    s = sub.add_parser("tune", help="tune each controller's gains (Optuna) on the study engine; resumable")
    s.add_argument("tune", help="tune TOML file (see examples/tune_friction_step.toml)")
    s.add_argument("--out", required=True, help="output folder (tune.journal, runs.sqlite; re-running resumes)")
    add_executor_options(s)
    s.add_argument("--trials", type=int, metavar="N", help="finished trials per controller (default: the file's budget)")
    s.add_argument("--wait", action="store_true",
                   help="if another tune writes into --out, wait for it to end, then resume (default: exit 2)")
    s.add_argument("--no-figures", action="store_true", help="no convergence, importance and slice figures")
    add_import_option(s)
    add_force_option(s)
    s.set_defaults(func=run_tune)


class _Progress:
    """A tune's progress through the one printer (:class:`armtrack.progress.Progress`):
    ``tune: 46/60 trials finished (10 s, ETA 0:23), best ctc 0.01234``, one line per 10 %
    of a stage on a pipe. ``notice`` prints what a resume found (one line) and keeps each
    study's best so far for the lines."""

    def __init__(self, stream=None):
        self.best: dict = {}
        self.bar = Progress("tune", delay_s=0.0, stream=stream, text=self._text)

    def _text(self, v) -> str:
        eta = f", ETA {clock(v.eta_s)}" if v.eta_s is not None else ""
        best = (", best " + ", ".join(f"{c} {x:.4g}" for c, x in self.best.items())) if self.best else ""
        return f"{v.done}/{v.total} {v.stage} finished ({v.elapsed_s:.0f} s{eta}){best}"

    def notice(self, kind: str, info: dict) -> None:
        if kind == "best":
            self.best[info["controller"]] = info["value"]
            return
        if kind == "resume":
            cut = (f"; {info['cut_short']} trials cut short by the stop run again" if info["cut_short"] else "")
            todo = f"{info['to_do']} to do" if info["to_do"] else "nothing to do but the evaluation"
            self.bar.line(f"tune: resuming: {info['stored']} of {info['total']} trials stored, {todo}{cut} "
                          f"({info['runs']} stored runs reused where a trial needs them)")

    def __call__(self, done: int, total: int, stage: str = "trials") -> None:
        self.bar.update(done, total, stage)

    def end(self) -> None:
        self.bar.end()


def table_lines(summary: dict, out) -> list[str]:
    """The command's closing table of ``summary`` (a tune's ``tune_summary.json``): each
    controller's values, its trials by outcome (pruned, infeasible, failed apart) and a
    line saying what ``shipped`` and the counts are."""
    lines = []
    g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    st = summary["stats"]
    lines.append(f"{summary['objective']['aggregate']} of {summary['objective']['metric']} over {summary['draws']} "
                 f"plants (lower is better), {summary['budget']} trials per controller; held out: "
                 f"{summary['validation_draws']} plants")
    lines.append(f"  {'controller':<11}{'in-sample':>11}{'held-out':>11}{'nominal':>11}{'shipped':>11}{'pruned':>8}"
                 f"{'infeas.':>8}{'failed':>8}  best")
    for c, e in summary["controllers"].items():
        b = e.get("best") or {}
        shipped = (e.get("shipped") or {}).get("held_out") or (e.get("shipped") or {}).get("nominal") or {}
        edge = f"  ON THE EDGE of its box: {', '.join(b['on_edge'])}" if b.get("on_edge") else ""
        params = ", ".join(f"{k} = {v:.4g}" for k, v in (b.get("params") or {}).items()) or "no feasible trial"
        lines.append(f"  {c:<11}{g(b.get('in_sample')):>11}{g(b.get('held_out')):>11}{g(b.get('nominal')):>11}"
                     f"{g(shipped.get('value')):>11}{e['trials']['pruned']:>8}{e['trials']['infeasible']:>8}"
                     f"{e['trials']['failed']:>8}  {params}{edge}")
    lines.append("  shipped: the base scenario's own gains on the held-out plants (the nominal plant if the tune draws "
                 "none); pruned: cut by the exact bound; infeas.: broke a constraint; failed: cut short by a stopped "
                 "coordinator and run again (not in the budget); see the legend of tune_summary.json")
    lines.append(f"{st['runs']} runs this session ({st['reused']} reused, {st['runs_saved_by_pruning']} saved by "
                 f"pruning), {g(st.get('trials_per_s'))} trials/s, workers busy {100 * (st.get('busy_share') or 0):.0f} %; "
                 f"wrote {out}/tune_summary.json, best_<controller>.toml")
    return lines


def run_tune(args) -> int:
    check_executor_options(args)
    if args.trials is not None and args.trials < 1:
        raise InputError(f"--trials: must be >= 1, got {args.trials}")
    from armtrack.studies.filecheck import check_tune_file

    check_tune_file(args.tune)  # its top level, before numba, scipy, Pinocchio or Optuna loads
    try:
        import optuna
    except ImportError:
        raise InputError("tune needs Optuna: pip install 'armtrack[tune]'") from None
    from armtrack.studies import TuneSpec, tune

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    spec = TuneSpec.from_toml(args.tune)
    check_folder_target(args.out, "tune", force=args.force)
    bar = _Progress()
    with dask_client_of(args) as client:
        try:
            summary = tune(spec, args.out, client, workers=args.workers, trials=args.trials, progress=bar,
                           notice=bar.notice, wait=args.wait,
                           resume=resume_command(args, "tune", args.tune,
                                                 *(["--trials", args.trials] if args.trials else [])))
        finally:
            bar.end()
    if not args.no_figures:
        from armtrack.report.tuning import write_figures

        write_figures(args.out)
    print("\n".join(table_lines(summary, args.out)))
    return 0
