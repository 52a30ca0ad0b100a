"""armtrack.robots — robot models (docs/method.md §1).

All rigid-body dynamics and kinematics come from Pinocchio. Built-in robots
are built programmatically (:mod:`armtrack.robots.builtin`); any other robot
loads from a URDF (:func:`from_urdf`).

Public API
----------
load(name) -> Robot                  (built-in robots and the shipped Panda, by name)
names() -> list[str]
builtin_table() -> list[tuple[str, int, str]]
from_urdf(path, tool_frame=None, joints=None, locked=None, *, limits=None) -> Robot
urdf_path(text, base_dir=None) -> pathlib.Path   (``package://armtrack/...`` or a file path)
load_any(name_or_path, *, tool_frame=None, joints=None, ...) -> Robot   (a name, a URDF or a xacro file)
from_xacro(path, *, xacro_args=None, package_paths=None, ...) -> Robot
expand_xacro(path, *, xacro_args=None, package_paths=None) -> str
CollisionModel(robot, *, srdf=None), check_self_collision(robot, q, t, ...)   (self-collision)
panda_urdf_path() -> pathlib.Path   (the Franka Panda URDF shipped with armtrack)
ik(robot, target, q0=None, *, tol=1e-9, max_iter=300) -> ndarray
Robot
"""

from __future__ import annotations

import dataclasses
import os
from importlib.resources import files
from pathlib import Path

from armtrack._validate import unknown_name
from armtrack.errors import InputError, InputTypeError

from .builtin import BUILTINS, dh_transform
from .ik import ik
from .model import Robot
from .packages import package_table
from .urdf import PACKAGE_PREFIX, from_urdf, urdf_path
from .xacro import expand_xacro, from_xacro, is_xacro

__all__ = [
    "Robot", "load", "load_any", "names", "builtin_table", "from_urdf", "urdf_path", "ik", "dh_transform",
    "panda_urdf_path", "PACKAGE_PREFIX", "SHIPPED_URDF", "from_xacro", "expand_xacro",
]

#: Robots shipped as URDF files, loadable by name: name -> (file under ``robots/data``, source).
SHIPPED_URDF = {
    "panda": (
        "panda/panda.urdf",
        "Franka Emika Panda URDF shipped with armtrack (example-robot-data, franka_description; Apache-2.0), "
        "fingers locked closed",
    ),
}


def panda_urdf_path() -> Path:
    """Path of the Franka Emika Panda URDF shipped with armtrack (meshes removed; Apache-2.0).

    ``from_urdf(panda_urdf_path())`` is the 7-DoF arm with the fingers locked closed and
    tool ``panda_hand_tcp`` (``src/armtrack/robots/data/panda/README.md``).
    """
    return Path(str(files("armtrack.robots") / "data" / "panda" / "panda.urdf"))


def names() -> list[str]:
    """Names of the robots :func:`load` builds, sorted: the built-in models and the shipped URDFs."""
    return sorted([*BUILTINS, *SHIPPED_URDF])


def _shipped_path(key: str) -> Path:
    return Path(str(files("armtrack.robots").joinpath("data", *SHIPPED_URDF[key][0].split("/"))))


def load(name: str) -> Robot:
    """Build a robot by name.

    Parameters
    ----------
    name : str
        One of :func:`names` (case-insensitive): ``panda`` (the shipped URDF, fingers
        locked, tool ``panda_hand_tcp``), ``planar2``, ``puma560``, ``ur5``.

    Returns
    -------
    Robot
        A new robot with its nominal payload; ``name`` is the lower-case name.

    Raises
    ------
    InputError
        If the name is unknown (the message lists the valid names).
    """
    if not isinstance(name, str):
        raise InputTypeError(f"name: must be a robot name (str), got {type(name).__name__} {name!r}")
    key = name.strip().lower()
    if key in SHIPPED_URDF:
        return from_urdf(_shipped_path(key), name=key)
    if key not in BUILTINS:
        raise InputError(unknown_name("name", "robot", name, names()))
    return BUILTINS[key][0]()


def builtin_table() -> list[tuple[str, int, str]]:
    """``(name, dof, source)`` for each robot of :func:`names`, sorted by name (for CLI tables)."""
    return [(n, load(n).dof, BUILTINS[n][1] if n in BUILTINS else SHIPPED_URDF[n][1]) for n in names()]


def _is_urdf_reference(text: str) -> bool:
    return (text.startswith("package://") or text.lower().endswith(".urdf") or "/" in text or os.sep in text
            or Path(text).is_file())


def load_any(name_or_path, *, tool_frame=None, joints=None, locked=None, limits=None, limits_file=None, base_dir=None,
             name: str = "robot", xacro_args=None, package_paths=None) -> Robot:
    """A robot by name (:func:`load`) or from a URDF (:func:`from_urdf`), as ``--robot`` takes it.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A name of :func:`names` (case-insensitive), or a URDF: ``package://armtrack/...``,
        a path ending in ``.urdf``, containing a path separator, or naming an existing file;
        a path ending in ``.xacro`` is expanded first (:func:`from_xacro`).
    tool_frame, joints, locked, limits, limits_file
        :func:`from_urdf`'s options; they apply to URDF robots (``panda`` included) only.
    base_dir : str or os.PathLike, optional
        Folder a relative URDF path is relative to (default the current directory).
    name : str
        Argument name used in the message for an unknown robot (``--robot`` on the CLI).
    xacro_args : dict or sequence of "NAME=VALUE", optional
        A xacro file's arguments (``--xacro-arg``).
    package_paths : dict or sequence of "PKG=DIR", optional
        ROS package folders for ``$(find PKG)`` and ``package://PKG/`` (``--package-path``;
        then ``ROS_PACKAGE_PATH``), kept in :attr:`Robot.urdf` for the collision meshes.

    Raises
    ------
    InputError
        Unknown name (listing the valid ones); URDF options with a built-in DH robot; any
        error of :func:`from_urdf`.
    """
    if isinstance(name_or_path, os.PathLike):
        name_or_path = os.fspath(name_or_path)
    if not isinstance(name_or_path, str):
        raise InputTypeError(f"{name}: must be a robot name or a URDF path, got {type(name_or_path).__name__} {name_or_path!r}")
    key = name_or_path.strip().lower()
    options = {"tool_frame": tool_frame, "joints": joints, "locked": locked, "limits": limits, "limits_file": limits_file}
    if key in BUILTINS:
        for opt, value in options.items():
            if value is not None:
                raise InputError(
                    f"{opt}: applies to URDF robots only (panda or a .urdf file), got {value!r} with built-in robot {key!r}"
                )
        return load(key)
    if key in SHIPPED_URDF:
        return from_urdf(_shipped_path(key), name=key, **options)
    if not _is_urdf_reference(name_or_path) and not is_xacro(name_or_path):
        raise InputError(unknown_name(name, "robot", name_or_path, names()) + f", a .urdf or .xacro file or {PACKAGE_PREFIX}...")
    path = urdf_path(name_or_path, base_dir)
    if is_xacro(path):
        return from_xacro(path, xacro_args=xacro_args, package_paths=package_paths, **options)
    if xacro_args:
        raise InputError(f"xacro_args: apply to a .xacro robot only, got {xacro_args!r} with {name_or_path!r}")
    robot = from_urdf(path, **options)
    table = package_table(package_paths)
    return dataclasses.replace(robot, urdf=dataclasses.replace(robot.urdf, package_paths=table)) if table else robot
