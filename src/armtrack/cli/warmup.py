"""``armtrack warmup``: compile every kernel once, so that the first real run starts warm."""

from __future__ import annotations

import time


def add_parser(sub) -> None:
    s = sub.add_parser("warmup", help="compile the simulation kernels of every built-in controller now "
                       "(numba caches them on disk; later runs start warm)")
    s.set_defaults(func=run)


def run(args) -> int:
    from armtrack.sim import warm_up

    t0 = time.perf_counter()
    compiled = warm_up()
    print(f"compiled or loaded {', '.join(compiled)} in {time.perf_counter() - t0:.1f} s")
    return 0
