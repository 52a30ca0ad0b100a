"""``armtrack compare``: one scenario once per controller, shared gains."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from armtrack.cli._output import OutputDir, check_out_dir
from armtrack.cli._shared import Progress, add_force_option, closest, fmt_vec, load_scenario_file, status_lines
from armtrack.cli._shared import CONTROLLER_HINT, add_import_option  # the user's modules (--import)
from armtrack.cli.simulate import check_run_outputs
from armtrack.errors import InputError


def add_parser(sub) -> None:
    s = sub.add_parser("compare", help="run one scenario once per controller, shared gains")
    s.add_argument("scenario", help="scenario TOML file")
    s.add_argument("--controllers", help="comma-separated controller names, from: {controllers} "
                   "(default: {controllers_paper_first}: every controller, the paper's four first)")
    s.add_argument("--out", required=True, help="output folder: comparison.csv, comparison.json, comparison.png")
    s.add_argument("--timeseries", action="store_true", help="also write DIR/<controller>/timeseries.csv for every run")
    s.add_argument("--html", action="store_true", help="also write comparison.html: the comparison figure, zoomable (offline)")
    add_import_option(s)
    add_force_option(s)
    s.set_defaults(func=run)


def default_controllers() -> list[str]:
    """Every registered controller, the paper's four first."""
    from armtrack import control
    from armtrack.experiments.published import PAPER_CONTROLLERS

    first = [c for c in PAPER_CONTROLLERS if c in control.names()]
    return first + [c for c in control.names() if c not in first]


def parse_controllers(text: str) -> list[str]:
    from armtrack import control

    names = [c.strip() for c in text.split(",")]
    if not any(names):
        raise InputError("--controllers: give at least one controller name")
    if not all(names):
        raise InputError(f"--controllers: name {names.index('') + 1} is empty in {text!r}")
    for c in names:
        if c not in control.names():
            closest(c, control.names(), "controller", "--controllers", CONTROLLER_HINT)
    if len(set(names)) != len(names):
        raise InputError(f"--controllers: a controller is named twice in {text!r}")
    return names


def run(args) -> int:
    names = default_controllers() if args.controllers is None else parse_controllers(args.controllers)
    check_out_dir(args.out, force=args.force)  # before the scenario's robot and kernels are imported
    sc = load_scenario_file(args.scenario)
    from armtrack.experiments.compare import compare, comparison_rows, published_beside
    from armtrack.report.figures import plot_comparison

    label = sc.name or Path(args.scenario).stem
    check_run_outputs(sc, len(names), len(names) if args.timeseries else 0, args.out, "compare")
    with OutputDir(args.out, "compare", force=args.force) as out:
        bars = []

        def progress_factory(name):
            for bar in bars:  # a diverged run's bar
                bar.end()
            bars.append(Progress(name))
            return bars[-1]

        try:
            runs = compare(sc, names, progress_factory=progress_factory)
        finally:
            for bar in bars:
                bar.end()
        header, rows = comparison_rows(runs, sc.robot.dof)
        paper = published_beside(sc, runs)
        with (out / "comparison.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows([["" if x is None else (repr(x) if isinstance(x, float) else x) for x in r] for r in rows])
        payload = {"scenario": sc.resolved_dict(), "runs": [r.metrics for r in runs], "published": paper}
        (out / "comparison.json").write_text(json.dumps(payload, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        plot_comparison({r.name: r.result for r in runs}, out / "comparison.png", scenario=label)
        if args.html:
            from armtrack.report.interactive import comparison_page

            comparison_page({r.name: r.result for r in runs}, out / "comparison.html", scenario=label)
        if args.timeseries:
            for r in runs:
                (out / r.name).mkdir()
                r.result.to_csv(out / r.name / "timeseries.csv")
        target = out.commit()
    print_table(label, sc, runs, paper)
    extra = (", comparison.html" if args.html else "") + (", <controller>/timeseries.csv" if args.timeseries else "")
    print(f"wrote {target / 'comparison.csv'}, comparison.json, comparison.png{extra}")
    code = 0
    for r in runs:
        lines, c = status_lines(r.name, r.result, target)
        for line in lines:
            print(line, file=sys.stderr)
        code = max(code, c)
    return code


def print_table(label, sc, runs, paper) -> None:
    ev_times = [e.time_s for e in sc.events]
    titles = ["controller", "status"] + [f"jump@{t:g}s" for t in ev_times] + ["steady-state", "band"]
    table = []
    for r in runs:
        m = r.metrics
        table.append([r.name, m["status"]] + [fmt_vec(m["jump_error_rad"][format(t, "g")]) for t in ev_times]
                     + [fmt_vec(m["steady_state_error_rad"]), fmt_vec(m["band_rad"])])
    widths = [max(len(row[i]) for row in [titles] + table) for i in range(len(titles))]
    print(f"{label}: per-joint max |e| [rad] (joint 1/joint 2/...)")
    for row in [titles] + table:
        print("  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))).rstrip())
    if paper is not None:
        print(f"paper ({paper['source']}); {paper['note']}:")
        for name, metrics in paper["controllers"].items():
            cells = [f"{key} paper {_fmt_any(pair['paper'])} ours {_fmt_any(pair['ours'])}" for key, pair in metrics.items()]
            print(f"  {name:<6} " + "; ".join(cells))


def _fmt_any(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, list):
        return fmt_vec(v, "{:.2g}")
    return f"{v:.2g}"
