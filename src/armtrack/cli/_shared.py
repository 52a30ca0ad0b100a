"""What the command modules share: the parser's conventions, robots and numbers from the
command line, progress lines, run status lines (private to :mod:`armtrack.cli`).

Nothing here imports Pinocchio, scipy, numba or matplotlib at module level: building the
parser and refusing a mistyped option stay fast; a command imports what it runs.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from armtrack.errors import InputError
from armtrack.progress import Progress  # the one progress printer, named here for the commands

__all__ = ["CONTROLLER_HINT", "EXIT_USAGE", "HelpFormatter", "Parser", "Progress", "add_force_option",
           "add_import_option", "add_urdf_options",
           "closest", "float_list", "fmt_vec", "load_robot", "robot_of", "status_lines"]

#: Exit status of a user mistake (bad arguments, bad files, unreachable targets).
EXIT_USAGE = 2

#: Placeholders a help text may use, filled in only when help is printed (they import
#: the package that is the authority for the names).
_NAME_TABLES = {
    "{robots}": lambda: __import__("armtrack.robots", fromlist=["names"]).names(),
    "{planners}": lambda: _planners(),
    "{documents}": lambda: __import__("armtrack.docs", fromlist=["NAMES"]).NAMES,
    "{controllers}": lambda: __import__("armtrack.control", fromlist=["names"]).names(),
    "{controllers_paper_first}": lambda: [",".join(
        __import__("armtrack.cli.compare", fromlist=["default_controllers"]).default_controllers())],
}


def _planners() -> tuple[str, ...]:
    """Every name ``plan --method`` takes: the interpolating planners, then the profiles."""
    from armtrack.planning.methods import METHODS, PROFILES

    return METHODS + PROFILES


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each option's default where it has one worth showing, and the
    names of robots, planners and controllers from their registries; the description and
    the epilog (the command's worked example) keep their line breaks."""

    def _get_help_string(self, action):
        text = action.help or ""
        for key, names in _NAME_TABLES.items():
            if key in text:
                text = text.replace(key, ", ".join(names()))
        action.help = text
        if action.required or action.default in (None, False) or action.default is argparse.SUPPRESS:
            return text
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, status 2 (argparse would print usage + message)
        prog = self.prog.removeprefix("armtrack").strip()
        raise InputError(f"{prog}: {message}" if prog else message)


def add_import_option(s) -> None:
    """``--import MODULE`` (repeatable): the user's modules, imported before any name is
    resolved (:mod:`armtrack._user_modules`; :func:`armtrack.cli.main` imports them)."""
    s.add_argument("--import", dest="imports", action="append", metavar="MODULE",
                   help="import this Python module first (a module name, not a file: found on PYTHONPATH, then in "
                        "the current folder), so that the controllers it registers can be named; a study's workers "
                        "import it too (repeatable)")


#: What an unknown controller's message adds: a controller of one's own is registered by a module
CONTROLLER_HINT = "(a controller of your own: --import the module that registers it)"


def add_force_option(s) -> None:
    s.add_argument("--force", action="store_true",
                   help="write into an existing --out folder that does not hold armtrack output")


#: The executor options and their ``args`` attributes, in the order a command line gives them.
_EXECUTOR_OPTIONS = (("--workers", "workers"), ("--dask-local", "dask_local"), ("--dashboard", "dashboard"),
                     ("--scheduler", "scheduler"), ("--tls-ca-file", "tls_ca_file"), ("--tls-cert", "tls_cert"),
                     ("--tls-key", "tls_key"))
_TLS_OPTIONS = _EXECUTOR_OPTIONS[4:]


def add_executor_options(s) -> None:
    """``--workers`` / ``--dask-local`` (``--dashboard``) / ``--scheduler`` (``--tls-*``):
    where a study's runs go."""
    s.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    s.add_argument("--dask-local", type=int, metavar="N",
                   help="start a Dask LocalCluster of N workers (listening on 127.0.0.1 only)")
    s.add_argument("--dashboard", action="store_true",
                   help="with --dask-local: start its Dask dashboard on 127.0.0.1 and print its URL")
    s.add_argument("--scheduler", metavar="URL", help="Dask scheduler of an existing cluster: tls://HOST:PORT with "
                   "--tls-ca-file, --tls-cert, --tls-key (or Dask's config distributed.comm.tls), or tcp://HOST:PORT "
                   "(unencrypted, unauthenticated)")
    s.add_argument("--tls-ca-file", metavar="FILE", help="with --scheduler tls://: the CA certificate the cluster's "
                   "certificates are signed by (PEM)")
    s.add_argument("--tls-cert", metavar="FILE", help="with --scheduler tls://: this client's certificate (PEM)")
    s.add_argument("--tls-key", metavar="FILE", help="with --scheduler tls://: this client's private key (PEM)")


def resume_command(args, command: str, file: str, *extra) -> str:
    """The command line that resumes a study of ``command`` on ``file`` with the same
    executor options (quoted when the machines were lost)."""
    import shlex

    words = ["armtrack", command, file, "--out", args.out, *extra]
    for module in getattr(args, "imports", None) or ():  # the user's modules, given again on every run
        words += ["--import", module]
    for flag, key in _EXECUTOR_OPTIONS:
        v = getattr(args, key, None)
        words += [flag] if v is True else [flag, str(v)] if v not in (None, False) else []
    return shlex.join(map(str, words))


def check_executor_options(args) -> None:
    """At most one of the executor options, counts >= 1, a scheduler URL of
    :func:`armtrack.studies.execute.scheduler_url`, ``--dashboard`` only with
    ``--dask-local``, the ``--tls-*`` options all three and only with ``tls://``."""
    chosen = [name for name, v in (("--workers", args.workers), ("--dask-local", args.dask_local),
                                   ("--scheduler", args.scheduler)) if v is not None]
    if len(chosen) > 1:
        raise InputError(f"{' and '.join(chosen)}: give one of --workers, --dask-local, --scheduler")
    from armtrack._validate import check_workers

    check_workers(args.workers, "--workers")
    check_workers(args.dask_local, "--dask-local")
    if args.dashboard and args.dask_local is None:
        raise InputError("--dashboard: only with --dask-local (a cluster's own dashboard is its scheduler's)")
    tls = [flag for flag, key in _TLS_OPTIONS if getattr(args, key) is not None]
    scheme = None
    if args.scheduler is not None:
        from armtrack.studies.execute import scheduler_url

        scheme = scheduler_url(args.scheduler, "--scheduler")[0]
    if tls and scheme != "tls":
        raise InputError(f"{', '.join(tls)}: only with --scheduler tls://HOST:PORT"
                         + (f", got --scheduler {args.scheduler}" if args.scheduler else ""))
    if tls and len(tls) < len(_TLS_OPTIONS):
        missing = [flag for flag, _ in _TLS_OPTIONS if flag not in tls]
        raise InputError(f"{', '.join(tls)}: give {' and '.join(missing)} too")
    for flag, key in _TLS_OPTIONS:
        path = getattr(args, key)
        if path is not None and not Path(path).is_file():
            raise InputError(f"{flag}: no such file: {path}")
    if tls:  # a file that is not what it should be is the user's mistake, not a lost machine
        import ssl

        try:
            ssl.create_default_context(cafile=args.tls_ca_file)
        except ssl.SSLError as exc:
            raise InputError(f"--tls-ca-file: {args.tls_ca_file}: not a PEM CA certificate ({exc.reason})") from None
        try:
            ssl.create_default_context().load_cert_chain(args.tls_cert, args.tls_key)
        except ssl.SSLError as exc:
            raise InputError(f"--tls-cert, --tls-key: {args.tls_cert}, {args.tls_key}: not a PEM certificate and "
                             f"its private key ({exc.reason})") from None


@contextlib.contextmanager
def dask_client_of(args):
    """The Dask client ``--dask-local``/``--scheduler`` ask for (None for the local pool),
    closed, with its local cluster, when the block ends.

    distributed logs what it sees of a lost machine (tracebacks included) on stderr; the
    command says it in one line, so its loggers are raised to CRITICAL here (Python's
    logging configuration, after distributed set its own up on import).
    """
    if args.scheduler is None and args.dask_local is None:
        yield None
        return
    import logging

    from armtrack.studies import dask_executor
    from armtrack.studies.execute import is_loopback, require_distributed, scheduler_url

    distributed = require_distributed()  # its import configures its loggers: they are set after it
    for name in ("distributed", "distributed.client", "distributed.gc", "tornado", "tornado.application", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    security = None
    if args.scheduler is not None:
        scheme, host, port = scheduler_url(args.scheduler, "--scheduler")
        if scheme == "tcp" and not is_loopback(host):
            print(f"armtrack: warning: --scheduler {args.scheduler}: tcp:// is unencrypted and unauthenticated "
                  "(anyone who reaches that port can run code on the cluster); use tls:// with --tls-ca-file, "
                  "--tls-cert, --tls-key", file=sys.stderr)
        if args.tls_ca_file is not None:
            security = distributed.Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert,
                                            tls_client_key=args.tls_key, require_encryption=True)
        elif scheme == "tls":
            security = distributed.Security()  # Dask's config: distributed.comm.tls, DASK_DISTRIBUTED__COMM__TLS__*
            if not (security.tls_ca_file and security.tls_client_cert):
                raise InputError(f"--scheduler {args.scheduler}: tls:// needs --tls-ca-file, --tls-cert and "
                                 "--tls-key (or Dask's config distributed.comm.tls)")
    client = dask_executor(scheduler=args.scheduler, local_workers=args.dask_local, security=security,
                           dashboard=args.dashboard)
    if args.dashboard:
        print(f"armtrack: Dask dashboard at {client.dashboard_link}", file=sys.stderr)
    try:
        yield client
    finally:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()


def add_urdf_options(s) -> None:
    s.add_argument("--tool-frame", help="URDF robots: name of the tool frame (a link, or a fixed joint); the arm is then the "
                   "joints from the base to it (default: the longest chain, tool by the flange/hand/TCP link rule)")
    s.add_argument("--joints", help="URDF robots: comma-separated chain joints, base to tip (others are locked)")
    s.add_argument("--limits", metavar="FILE", help="URDF robots: MoveIt's joint_limits.yaml; its velocity, acceleration, "
                   "jerk and position limits replace the URDF's")
    s.add_argument("--package-path", action="append", metavar="PKG=DIR", help="URDF/xacro robots: folder of ROS package "
                   "PKG for $(find PKG) and package://PKG/ (repeatable; then ROS_PACKAGE_PATH)")
    s.add_argument("--xacro-arg", action="append", metavar="NAME=VALUE", help="xacro robots: value of a xacro argument "
                   "(repeatable)")


def load_robot(name_or_path: str, tool_frame: str | None = None, joints: str | None = None, limits: str | None = None,
               package_paths=None, xacro_args=None):
    """A robot by name (``panda`` included) or a URDF or xacro arm (a path, ``package://armtrack/...``);
    ``--tool-frame``, ``--joints``, ``--limits``, ``--package-path`` and ``--xacro-arg`` apply to
    URDF robots (:func:`armtrack.robots.load_any`)."""
    from armtrack import _robot_names

    _robot_names.check_name(name_or_path, "--robot")  # a misspelt name, before Pinocchio is imported
    key = name_or_path.strip().lower()
    if key in _robot_names.BUILTIN:
        for opt, v in (("--tool-frame", tool_frame), ("--joints", joints), ("--limits", limits),
                       ("--package-path", package_paths), ("--xacro-arg", xacro_args)):
            if v is not None:
                raise InputError(f"{opt}: must be used with a URDF --robot, got {v!r} with built-in robot {name_or_path!r}")
    names = None if joints is None else [j.strip() for j in joints.split(",") if j.strip()]
    from armtrack import robots
    from armtrack.robots.packages import package_table
    from armtrack.robots.xacro import xacro_arguments

    packages = package_table(package_paths, "--package-path")
    arguments = xacro_arguments(xacro_args, "--xacro-arg")
    if arguments and not robots.is_xacro(name_or_path):
        raise InputError(f"--xacro-arg: applies to a .xacro --robot only, got {xacro_args[0]!r} with {name_or_path!r}")
    try:
        with option_names(limits_file="--limits", joints="--joints", tool_frame="--tool-frame"):
            return robots.load_any(name_or_path, tool_frame=tool_frame, joints=names, limits_file=limits,
                                   name="--robot", package_paths=dict(packages) or None, xacro_args=arguments or None)
    except InputError as exc:  # the option's name, not the function's argument
        words = cli_words(str(exc))
        if words != str(exc):
            raise InputError(words) from None
        raise


@contextlib.contextmanager
def option_names(**options: str):
    """The library's errors in the command line's words: an :class:`InputError` whose
    message starts with keyword ``k`` (``k:`` or ``k[``) names the option ``options[k]``
    instead (``option_names(spacing_cm="--spacing-cm")``)."""
    try:
        yield
    except InputError as exc:
        msg = str(exc)
        for key, flag in options.items():
            if msg.startswith((f"{key}:", f"{key}[")):
                raise InputError(flag + msg[len(key):]) from None
        raise


def cli_words(message: str) -> str:
    """A robot loader's hint in the command line's words: ``joints=['a', 'b']`` becomes
    ``--joints a,b``; ``locked={'j': value}``, which no option sets, points at a scenario
    file's robot table."""
    import re

    message = re.sub(r"joints=\[\.\.\.\] \(CLI: (--joints [^)]*)\)", r"\1", message)

    def joints(m):
        names = [x.strip().strip("'\"") for x in m.group(1).split(",") if x.strip()]
        return "--joints " + (",".join(names) if names != ["..."] else "J1,J2,...")

    message = re.sub(r"\bjoints=\[([^\]]*)\]", joints, message)
    return re.sub(r"\blocked=\{'([^']+)': value\}",
                  r"locked = { \1 = VALUE } in a scenario file's robot table (no option of the command line locks a joint)",
                  message)


def load_scenario_file(path):
    """A scenario file validated first by its light schema (a mistake is refused before
    the planners, controllers and robots are imported), then resolved."""
    from armtrack.scenario import read_scenario

    model = read_scenario(path)
    from armtrack.scenario import resolve

    return resolve(model, base_dir=Path(path).parent)


def robot_of(args):
    return load_robot(args.robot, getattr(args, "tool_frame", None), getattr(args, "joints", None),
                      getattr(args, "limits", None), getattr(args, "package_path", None), getattr(args, "xacro_arg", None))


def float_list(text: str, name: str):
    """``"1, 2.5,3"`` -> float array; an InputError naming ``name`` otherwise."""
    import numpy as np

    try:
        return np.array([float(x) for x in text.split(",") if x.strip()])
    except ValueError:
        raise InputError(f"{name}: must be comma-separated numbers, got {text!r}") from None


def closest(name: str, valid, what: str, arg: str, tail: str = "") -> None:
    """Raise InputError for an unknown ``name``, with a "did you mean" when one is close
    (the one rule of scenario and sweep files too: :func:`armtrack._validate.unknown_name`)."""
    from armtrack._validate import unknown_name

    raise InputError(unknown_name(arg, what, name, valid) + (" " + tail if tail else ""))


def fmt_vec(v, fmt="{:.3g}") -> str:
    if v is None:
        return "-"
    return "/".join("nan" if x is None else fmt.format(x) for x in v)


def status_lines(name: str, result, out_dir, kept=None) -> tuple[list[str], int]:
    """stderr lines and exit status for one run's status (and a warning when its
    reference itself left the robot's position limits, as the scenario allowed); ``kept``:
    the folder of an earlier complete run a diverged one did not replace."""
    from armtrack.sim.result import RunStatus  # after a run: armtrack.sim is loaded

    lines = []
    if result.info.get("reference_outside_limits"):
        lines.append(f"armtrack: warning: {name}: the reference leaves the robot's position limits "
                     "(allowed by allow_limit_violation = true in the scenario)")
    if result.status == RunStatus.DIVERGED:
        also = f"; the complete run in {kept} is kept" if kept is not None else ""
        return lines + [f"armtrack: error: {name}: {result.message} (partial run kept in {out_dir}{also})"], 1
    if result.status == RunStatus.LIMITS_EXCEEDED:
        return lines + [f"armtrack: warning: {name}: {result.message}"], 0
    return lines, 0


def user_paths(args) -> list[Path]:
    """Every path the user gave on the command line (for telling their OSErrors from ours)."""
    paths = []
    for key, value in vars(args).items():
        if isinstance(value, str) and key not in ("func", "command") and value:
            paths.append(Path(value).absolute())
    return paths
