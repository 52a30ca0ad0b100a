"""``armtrack tune``: each controller of a tune file at its own best (Optuna on the study
engine), resumable, checked on held-out plants."""

from __future__ import annotations

import sys
import time

from armtrack.cli._output import check_folder_target
from armtrack.cli._shared import (add_executor_options, add_force_option, check_executor_options, dask_client_of,
                                  resume_command)
from armtrack.errors import InputError


def add_parser(sub) -> None:
    s = sub.add_parser("tune", help="tune each controller's gains (Optuna) on the study engine; resumable")
    s.add_argument("tune", help="tune TOML file (see examples/tune_friction_step.toml)")
    s.add_argument("--out", required=True, help="output folder (tune.sqlite, runs.sqlite; re-running resumes)")
    add_executor_options(s)
    s.add_argument("--trials", type=int, metavar="N", help="finished trials per controller (default: the file's budget)")
    s.add_argument("--no-figures", action="store_true", help="no convergence, importance and slice figures")
    add_force_option(s)
    s.set_defaults(func=run_tune)


class _Progress:
    """One line per 10 % of the trials on a pipe, a live line on a terminal."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self.last = None

    def __call__(self, done: int, total: int, stage: str = "trials") -> None:
        decile = (stage, int(10 * done / total) if total else 10)
        if not self.tty and decile == self.last and done < total:
            return
        self.last = decile
        text = f"tune: {done}/{total} {stage} finished ({time.perf_counter() - self.t0:.0f} s)"
        self.stream.write(("\r" + text + "   ") if self.tty else text + "\n")
        if self.tty and done >= total:
            self.stream.write("\n")
        self.stream.flush()


def run_tune(args) -> int:
    check_executor_options(args)
    if args.trials is not None and args.trials < 1:
        raise InputError(f"--trials: must be >= 1, got {args.trials}")
    try:
        import optuna
    except ImportError:
        raise InputError("tune needs Optuna: pip install 'armtrack[tune]'") from None
    from armtrack.studies import TuneSpec, tune

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    spec = TuneSpec.from_toml(args.tune)
    check_folder_target(args.out, "tune", force=args.force)
    with dask_client_of(args) as client:
        summary = tune(spec, args.out, client, workers=args.workers, trials=args.trials, progress=_Progress(),
                       resume=resume_command(args, "tune", args.tune,
                                             *(["--trials", args.trials] if args.trials else [])))
    if not args.no_figures:
        from armtrack.report.tuning import write_figures

        write_figures(args.out)
    g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    st = summary["stats"]
    print(f"{summary['objective']['aggregate']} of {summary['objective']['metric']} over {summary['draws']} plants "
          f"(lower is better), {summary['budget']} trials per controller; held out: {summary['validation_draws']} plants")
    print(f"  {'controller':<11}{'in-sample':>11}{'held-out':>11}{'nominal':>11}{'shipped':>11}{'pruned':>8}  best")
    for c, e in summary["controllers"].items():
        b = e.get("best") or {}
        shipped = (e.get("shipped") or {}).get("held_out") or (e.get("shipped") or {}).get("nominal") or {}
        edge = f"  ON THE EDGE of its box: {', '.join(b['on_edge'])}" if b.get("on_edge") else ""
        params = ", ".join(f"{k} = {v:.4g}" for k, v in (b.get("params") or {}).items()) or "no feasible trial"
        print(f"  {c:<11}{g(b.get('in_sample')):>11}{g(b.get('held_out')):>11}{g(b.get('nominal')):>11}"
              f"{g(shipped.get('value')):>11}{e['trials']['pruned'] + e['trials']['infeasible']:>8}  {params}{edge}")
    print(f"{st['runs']} runs this session ({st['reused']} reused, {st['runs_saved_by_pruning']} saved by pruning), "
          f"{g(st.get('trials_per_s'))} trials/s, workers busy {100 * (st.get('busy_share') or 0):.0f} %; "
          f"wrote {args.out}/tune_summary.json, best_<controller>.toml")
    return 0
