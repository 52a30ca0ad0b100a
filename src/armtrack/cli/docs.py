"""``armtrack docs``: the documents docstrings cite (the method, the time-optimal planner,
the architecture), printed from the installed package."""

from __future__ import annotations


def add_parser(sub) -> None:
    s = sub.add_parser("docs", help="print a shipped document (method, time_optimal, architecture) or one section")
    s.add_argument("name", nargs="?", default="method", help="the document, one of: {documents}")
    s.add_argument("section", nargs="?", help="a section, e.g. §6 or 6 (default: the whole document)")
    s.set_defaults(func=run)


def run(args) -> int:
    from armtrack import docs

    print(docs.text(args.name, args.section), end="")
    return 0
