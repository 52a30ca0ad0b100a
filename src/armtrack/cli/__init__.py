"""The ``armtrack`` command line: one module per command over a shared layer
(:mod:`armtrack.cli._output` for output folders, :mod:`armtrack.cli._shared` for the
parser, robots, progress).

Exit status: 0 done (a run that exceeded its robot's limits prints a warning line and
still exits 0); 2 a user mistake (an :class:`~armtrack.errors.ArmtrackError`, or an
``OSError`` about a path the user gave: one line ``armtrack: error: …`` on stderr, never a
traceback); 1 a simulation diverged (its partial run is kept), or the infrastructure of a
study was lost (:class:`~armtrack.errors.InfrastructureError`, one line); 130 interrupted
(Ctrl-C). Any other exception is a bug in armtrack: its traceback, then one line saying
so, exit 1. A closed pipe (``armtrack robots | head -1``) ends the command quietly.

Outputs are whole: every output path is checked before any computation, an existing
folder that does not hold armtrack output is refused unless ``--force``, and a folder is
built in a temporary sibling and renamed into place, so an interrupted command leaves
the previous output whole, or nothing.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import threading
import traceback
from pathlib import Path

from armtrack.cli import animate, bench, compare, docs, plan, rectangle, reproduce, robots, simulate, sweep, tune, warmup
from armtrack.cli._shared import EXIT_USAGE, Parser, user_paths
from armtrack.errors import ArmtrackError, InfrastructureError

__all__ = ["build_parser", "main"]

def build_parser() -> Parser:
    """The parser of every command; building it imports no heavy dependency."""
    from armtrack import __version__

    p = Parser(prog="armtrack", description="Plan, simulate and track manipulator trajectories.")
    p.add_argument("--version", action="version", version=f"armtrack {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in (robots, plan, rectangle, simulate, compare, animate, reproduce, bench, warmup, docs, tune):
        module.add_parser(sub)
    sweep.add_parsers(sub)
    from armtrack.cli._examples import epilog

    for name, command in sub.choices.items():
        command.epilog = epilog(name)
    return p


def _tolerant_streams() -> None:
    """Under an ASCII locale, print "rad/s?" instead of failing on "rad/s²" (files are
    always written as UTF-8; only the terminal's encoding is the locale's)."""
    for stream in (sys.stdout, sys.stderr):
        encoding = getattr(stream, "encoding", None) or "utf-8"  # io.StringIO has None: text, no bytes
        if encoding.lower().replace("-", "") != "utf8" and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")


def _about_user_path(exc: OSError, args) -> bool:
    """Whether ``exc`` concerns a path the user gave, or one inside an output folder they
    gave, or the disk they write to (full, over quota, read-only)."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EROFS):
        return True
    if args is None:
        return False
    names = [Path(f).absolute() for f in (exc.filename, exc.filename2) if isinstance(f, (str, os.PathLike))]
    given = user_paths(args)
    # the path itself, a file inside it, or its staging sibling (.NAME.partial-…)
    return any(n == g or g in n.parents or (n.parent == g.parent and n.name.startswith(f".{g.name}."))
               for n in names for g in given)


def main(argv=None) -> int:
    """Run one command (``argv``, default ``sys.argv[1:]``); returns the exit status."""
    _tolerant_streams()
    with _interrupts() as interrupted:
        return _main(argv, interrupted)


@contextlib.contextmanager
def _interrupts():
    """Ctrl-C raises KeyboardInterrupt as always, and is remembered: a library that
    swallows it where it lands (a ctypes callback of LLVM while numba compiles) fails a
    moment later with an error of its own, which is then the interrupt's, not a bug."""
    seen: list = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return

    def on_sigint(signum, frame):
        seen.append(signum)
        signal.default_int_handler(signum, frame)

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)


def _main(argv, interrupted: list) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        from armtrack._user_modules import session

        # --import: the user's modules, before any name is resolved; its workers' too
        with session(getattr(args, "imports", None) or (), folder=os.getcwd()):
            code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
        return code
    except BrokenPipeError:
        # The reader went away (``armtrack robots | head -1``): stop quietly. Point stdout
        # at /dev/null so that the interpreter's last flush does not complain either.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a command killed by it
    except InfrastructureError as exc:
        print(f"armtrack: error: {exc}", file=sys.stderr)
        return 1
    except ArmtrackError as exc:
        print(f"armtrack: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("armtrack: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        if _about_user_path(exc, args):
            where = f": {exc.filename}" if exc.filename else ""
            print(f"armtrack: error: {exc.strerror or exc}{where}", file=sys.stderr)
            return EXIT_USAGE
        return _bug()
    except Exception:  # noqa: BLE001 - anything else is armtrack's fault, said so
        if interrupted:  # the error of a library the interrupt landed in
            print("armtrack: interrupted", file=sys.stderr)
            return 130
        return _bug()


def _bug() -> int:
    traceback.print_exc()
    print("armtrack: this is a bug in armtrack, not a mistake of yours; please report it to armtrack's "
          "maintainers with the command line and the traceback above", file=sys.stderr)
    return 1
