"""The cost of refusing DOCTYPEs and entities (issue "No code from data", item 7).

Every URDF armtrack reads goes through :func:`armtrack._files.read_xml`: defusedxml's
ElementTree with ``forbid_dtd=True``. Held against the plain reading it replaced,
``xml.etree.ElementTree.parse(path).getroot()`` (C accelerated), on the shipped Panda
URDF, in the same sitting: the two are timed in alternation, ``--rounds`` rounds of
``--number`` parses each, and the ratio is of the medians. ``robots.from_urdf`` (which
reads the file once with it, then builds Pinocchio's model) is timed beside, to show
what share of loading an arm the check is::

    python benchmarks/bench_xml.py [--rounds 15] [--number 50] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import xml.etree.ElementTree as ET

from armtrack import robots
from armtrack._files import read_xml


def _per_call_s(fn, number: int) -> float:
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t0) / number


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--number", type=int, default=50, help="parses per round")
    ap.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args(argv)

    path = robots.panda_urdf_path()
    plain = lambda: ET.parse(path).getroot()  # noqa: E731
    checked = lambda: read_xml(path, "path", "URDF")  # noqa: E731
    load = lambda: robots.from_urdf(path)  # noqa: E731
    assert ET.tostring(plain()) == ET.tostring(checked())  # the same tree
    for fn in (plain, checked, load):  # warm up (imports, page cache, Pinocchio)
        fn()
    times = {"plain": [], "checked": [], "from_urdf": []}
    for _ in range(args.rounds):
        times["plain"].append(_per_call_s(plain, args.number))
        times["checked"].append(_per_call_s(checked, args.number))
        times["from_urdf"].append(_per_call_s(load, max(1, args.number // 10)))
    med = {k: statistics.median(v) for k, v in times.items()}
    out = {"file": str(path), "bytes": path.stat().st_size, "rounds": args.rounds, "number": args.number,
           "median_s": med, "min_s": {k: min(v) for k, v in times.items()},
           "ratio_checked_to_plain": med["checked"] / med["plain"],
           "check_share_of_from_urdf": (med["checked"] - med["plain"]) / med["from_urdf"],
           "load_average": os.getloadavg()[0]}
    print(f"Panda URDF ({out['bytes']} bytes), median of {args.rounds} rounds, load {out['load_average']:.1f}")
    print(f"  plain ElementTree.parse      {1e3 * med['plain']:8.3f} ms")
    print(f"  read_xml (defusedxml, no DTD) {1e3 * med['checked']:7.3f} ms   ratio {out['ratio_checked_to_plain']:.2f}")
    print(f"  robots.from_urdf (whole load) {1e3 * med['from_urdf']:7.3f} ms   the check's extra: "
          f"{100 * out['check_share_of_from_urdf']:.1f} % of it")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, sort_keys=True)
    return out


if __name__ == "__main__":
    main()
