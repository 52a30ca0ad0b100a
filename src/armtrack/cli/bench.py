"""``armtrack bench``: the compiled loop against the plain per-step Python loop."""

from __future__ import annotations


def add_parser(sub) -> None:
    s = sub.add_parser("bench", help="speed of the closed loop against the plain-Python baseline")
    s.add_argument("--quick", action="store_true", help="one timed run each and a 1 s baseline")
    s.add_argument("--repeat", type=int, default=3, help="timed runs per scenario (best is reported)")
    s.set_defaults(func=run)


def run(args) -> int:
    from armtrack.experiments.bench import format_bench, run_bench

    rows = run_bench(quick=args.quick, repeat=args.repeat)
    print(format_bench(rows))
    return 0
