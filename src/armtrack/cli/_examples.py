"""One worked example per command, shown at the end of its ``--help`` (argparse's epilog).

Each runs as written from the repository's root folder (the files are in ``examples/``);
``tests/cli/test_cli_help.py`` parses every one and checks the files it names exist."""

from __future__ import annotations

#: command -> (what the example does, the command line)
EXAMPLES: dict[str, tuple[str, str]] = {
    "robots": ("describe the UR5: its chain, joint types, limits and where each came from",
               "armtrack robots --robot ur5"),
    "plan": ("a quintic B-spline through joint waypoints, its samples every 1 ms and a figure",
             "armtrack plan --robot planar2 --waypoints examples/planar2_waypoints.csv --method bspline5 "
             "--out p2.csv --plot p2.png"),
    "rectangle": ("the paper's rectangle benchmark at 5 cm waypoint spacing",
                  "armtrack rectangle --spacing-cm 5 --out rect"),
    "simulate": ("the paper's load change (Fig. 10), run with RBF instead of the scenario's AFNNC",
                 "armtrack simulate examples/planar2_load_change.toml --controller rbf --out run"),
    "compare": ("the load change once per controller, shared gains",
                "armtrack compare examples/planar2_load_change.toml --controllers afnnc,rbf,pd --out cmp"),
    "animate": ("an HTML page of the arm moving, from a folder written by simulate",
                "armtrack animate run --out run.html"),
    "reproduce": ("the paper's whole evaluation, shortened (minutes), into armtrack-report-quick/",
                  "armtrack reproduce --quick"),
    "bench": ("the compiled loop's speed against the plain-Python loop, shortened",
              "armtrack bench --quick"),
    "warmup": ("compile every built-in controller's kernels once, after an install",
               "armtrack warmup"),
    "docs": ("the method's section 5 (the controllers)",
             "armtrack docs method §5"),
    "tune": ("tune the paper's four controllers on the friction step, 20 trials each",
             "armtrack tune examples/tune_friction_step.toml --trials 20 --out tune-friction"),
    "sweep": ("a gain grid on the load change into sweep/runs.sqlite (re-running resumes)",
              "armtrack sweep examples/sweep_gains.toml --out sweep"),
    "sweep-report": ("the sweep's tables, figures and worst-case scenarios, into sweep/report",
                     "armtrack sweep-report sweep"),
}


def epilog(command: str) -> str:
    """The ``--help`` epilog of ``command``: its example, indented as a shell line."""
    what, line = EXAMPLES[command]
    return f"example ({what}):\n  $ {line}"
