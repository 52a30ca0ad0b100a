"""``armtrack reproduce``: the paper's whole evaluation as one report folder."""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

from armtrack._validate import check_workers
from armtrack.cli._output import OutputDir, marker_command
from armtrack.cli._shared import Progress
from armtrack.errors import InfrastructureError, InputError

#: Default report folders: a --quick run never replaces a full report by default.
DEFAULT_OUT = "armtrack-report"
DEFAULT_OUT_QUICK = "armtrack-report-quick"


def counts_line(d: dict, index: Path) -> str:
    """The report's verdict and run counts in one line, saying what a run that exceeded a
    limit is (counted, marked) and where those runs and the failed ones are listed."""
    n = d["count"]
    return (f"of {n['n']} claims of the paper: {n['confirmed']} confirmed, {n['not confirmed']} not confirmed, "
            f"{n['inconclusive']} inconclusive, {n['cannot fail']} cannot fail, {n['not judged']} not judged; "
            f"{len(d['limits_exceeded'])} runs exceeded a limit (they finished, but a drive's torque saturated too "
            f"often or a joint left its velocity or position limits: counted in every number and marked), "
            f"{len(d['failures'])} diverged or failed (left out of every number); both are listed in {index} "
            f"section 6 \"Runs that exceeded a limit, diverged or failed\" and in results.json "
            f"(limits_exceeded, failures)")


def add_parser(sub) -> None:
    s = sub.add_parser("reproduce", help="the paper's whole evaluation: an HTML report with computed verdicts")
    s.add_argument("--out", help=f"report folder (default {DEFAULT_OUT}, with --quick {DEFAULT_OUT_QUICK})")
    s.add_argument("--quick", action="store_true", help="the same pipeline, shortened (a coarser rectangle, shorter runs)")
    s.add_argument("--workers", type=int, help="worker processes (default: cores, at most 4)")
    s.add_argument("--tuned-gains", metavar="FILE", help="each controller's gains for the counted verdicts "
                   "(default: the package's experiments/tuned_gains.toml)")
    s.add_argument("--arms", action="store_true", help="add \"Beyond the paper: other arms\": the control claims "
                   "re-decided on the PUMA 560, the UR5 and the Panda at their tuned gains (about 5 min more)")
    s.add_argument("--open", action="store_true", help="open the report in a browser when done")
    s.add_argument("--retune", action="store_true", help="re-derive each controller's tuned gains with the shipped tune "
                   "files into DIR/studies/ (tune_<experiment>/, tuned_gains.toml) and count the verdicts at them "
                   "(long, resumable; needs armtrack[tune])")
    s.add_argument("--force", action="store_true", help="write into an existing folder that is not an armtrack "
                   "report, or replace a full report by a --quick one")
    s.set_defaults(func=run)


def run(args) -> int:
    t0 = time.perf_counter()
    check_workers(args.workers, "--workers")
    if getattr(args, "retune", False) and getattr(args, "tuned_gains", None) is not None:
        raise InputError("--retune, --tuned-gains: --retune re-derives the gains the report uses; give one of them")
    out = Path(args.out or (DEFAULT_OUT_QUICK if args.quick else DEFAULT_OUT))
    command = "reproduce --quick" if args.quick else "reproduce"  # the folder's owner, --arms or not
    held = marker_command(out) if out.is_dir() else None
    if args.quick and held == "reproduce" and not args.force:
        raise InputError(f"--out: folder {str(out)!r} holds a full report, which --quick would replace; "
                         f"choose another folder (the default for --quick is {DEFAULT_OUT_QUICK}), or pass --force")
    from armtrack.experiments import reproduce as R

    try:
        return _run(R, out, command, args, t0)
    except InfrastructureError as exc:  # its resume hint names the staging folder: name the command
        raise InfrastructureError(f"{exc.cause}; to resume: {_resume_command(args, out)}", cause=exc.cause,
                                  remaining=exc.remaining) from None


def _resume_command(args, out: Path) -> str:
    import shlex

    words = ["armtrack", "reproduce", *(["--quick"] if args.quick else []), *(["--arms"] if getattr(args, "arms", False) else []),
             "--out", str(out)]
    for flag, v in (("--workers", args.workers), ("--tuned-gains", getattr(args, "tuned_gains", None))):
        words += [flag, str(v)] if v is not None else []
    words += [flag for flag, v in (("--retune", getattr(args, "retune", False)), ("--force", args.force)) if v]
    return shlex.join(words)


def _run(R, out: Path, command: str, args, t0: float) -> int:
    with OutputDir(out, command, force=args.force) as stage:
        bar = Progress("reproduce", delay_s=0.0)
        studies, moved = out / "studies", False
        try:
            if studies.is_dir() and not stage.merge:
                os.replace(studies, stage / "studies")  # resume: the stores travel with the report
                moved = True
            elif studies.is_dir():
                shutil.copytree(studies, stage / "studies")
            rep, report_s = _run_pipeline(R, stage.path, args, bar)
            timings = {
                "total_wall_s": time.perf_counter() - t0,
                "report_wall_s": report_s,
                "parts_wall_s": rep.wall_s,
                "budget_s": {**R.BUDGET_S["quick" if args.quick else "full"],
                             **(R.BUDGET_ARMS_S["quick" if args.quick else "full"] if getattr(args, "arms", False) else {})},
                "load_average_1_5_15": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
                "cpu_count": os.cpu_count(),
                "workers": args.workers,
                "quick": args.quick,
            }
            (stage / "timings.json").write_text(json.dumps(timings, indent=1) + "\n", encoding="utf-8")
            stage.commit()
        except BaseException:
            bar.end()
            _keep_studies(stage / "studies", out, command, moved)
            raise
    from armtrack.report.html import headline_markdown

    d = rep.data
    print(headline_markdown(d))
    print(f"wrote {out / 'index.html'} (results.json, figures/, scenarios/, studies/) in {time.perf_counter() - t0:.1f} s")
    print(counts_line(d, out / "index.html"))  # the last line of stdout: what the counts mean, and where they are
    for exp, chk in d["tuned"]["definition_check"].items():
        if chk["match"] is False and not args.quick:  # --quick shortens the windows on purpose
            print(f"warning: tuned gains: the {exp} objective ({chk['metric']}, {chk['aggregate']}) was tuned for "
                  "another definition than this report measures (definition_sha256 differs); re-tune",
                  file=sys.stderr)
    if d["tuned"]["placeholder"]:
        print("note: the gains are untuned placeholders (the shipped gains)", file=sys.stderr)
    if args.open:
        import webbrowser

        webbrowser.open((out / "index.html").absolute().as_uri())
    return 0


def _keep_studies(staged: Path, out: Path, command: str, moved: bool) -> None:
    """Put a stopped run's study stores back under ``out/studies`` for the resume: the
    ones it took from there, or, on a first run into a new folder, the ones it finished
    (the folder then holds only them and the marker that makes it this command's)."""
    from armtrack.cli._output import MARKER

    studies = out / "studies"
    if not staged.is_dir() or studies.exists():
        return
    if not moved and not any(staged.glob("*/runs.sqlite")):
        return
    if not out.exists():
        out.mkdir(parents=True)
        (out / MARKER).write_text(command + "\n", encoding="utf-8")
    if out.is_dir():
        os.replace(staged, studies)


def _run_pipeline(R, stage: Path, args, bar):
    from armtrack.report.reproduction import write_report

    settings = R.Settings(quick=args.quick, tuned_gains=getattr(args, "tuned_gains", None),
                          arms=getattr(args, "arms", False))
    pool = R.make_executor(args.workers)
    try:
        tuned = None
        if getattr(args, "retune", False):  # the report counts its verdicts at the gains it re-derived
            import dataclasses

            from armtrack.experiments import tuned as tuned_mod

            path = _retune(stage / "studies", pool, args, bar)
            label = f"studies/{path.name}"  # where it is in the report folder (``stage`` is renamed)
            settings = dataclasses.replace(settings, tuned_gains=label)
            tuned = dataclasses.replace(tuned_mod.load(path, R.COMPARED), source=label)
        rep = R.run(stage / "studies", settings, executor=pool, workers=args.workers, tuned=tuned,
                    progress=lambda done, total, where, fraction: bar(fraction, stage=where, done=done, total=total))
        bar(1.0, stage="report")
        bar.end()
        t_report = time.perf_counter()
        write_report(stage, rep, executor=pool)
        return rep, time.perf_counter() - t_report
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _retune(studies: Path, pool, args, bar) -> Path:
    """Tune every experiment's controllers with its shipped tune file into
    ``studies/tune_<experiment>/`` (with ``--arms`` also every arm's into
    ``studies/tune_<arm>_<experiment>/``) and write ``studies/tuned_gains.toml`` (the
    format of :mod:`armtrack.experiments.tuned`)."""
    try:
        import optuna
    except ImportError:
        raise InputError("--retune needs Optuna: pip install 'armtrack[tune]'") from None
    from armtrack.experiments import tuned
    from armtrack.studies import TuneSpec, tune
    from armtrack.studies.store import run_owned

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    studies.mkdir(parents=True, exist_ok=True)

    def one(path, out, label):
        spec = TuneSpec.from_toml(path)
        # the report owns its tune folders: an older armtrack's (tune.sqlite) is tuned afresh
        run_owned(lambda: tune(spec, out, pool, workers=args.workers,
                               progress=lambda done, total, where: bar(done / max(total, 1),
                                                                       stage=f"retune {label}: {where}",
                                                                       done=done, total=total)), out)

    dirs = {}
    for exp in tuned.TUNE_FILES:
        dirs[exp] = studies / f"tune_{exp}"
        one(tuned.tune_file(exp), dirs[exp], exp)
    data = tuned.build(dirs, command="armtrack reproduce --retune")
    if getattr(args, "arms", False):
        from armtrack.experiments import arms

        arm_dirs = {}
        for arm in arms.ARMS:
            for exp in arms.EXPERIMENTS:
                arm_dirs[(arm, exp)] = studies / f"tune_{arm}_{exp}"
                one(tuned.arm_tune_file(arm, exp), arm_dirs[(arm, exp)], f"{arm} {exp}")
        part = tuned.build_arms(arm_dirs, command="armtrack reproduce --retune --arms")
        data["arms"], data["meta"]["arms"] = part["arms"], part["meta"]
    return tuned.write(studies / tuned.DATA_FILE, data)
