"""armtrack.robots — robot models (docs/method.md §1).

All rigid-body dynamics and kinematics come from Pinocchio. Built-in robots
are built programmatically (:mod:`armtrack.robots.builtin`); any other robot
loads from a URDF (:func:`from_urdf`).

Public API
----------
load(name) -> Robot
names() -> list[str]
builtin_table() -> list[tuple[str, int, str]]
from_urdf(path, tool_frame=None, joints=None, locked=None, *, limits=None) -> Robot
panda_urdf_path() -> pathlib.Path   (the Franka Panda URDF shipped with armtrack)
ik(robot, target, q0=None, *, tol=1e-9, max_iter=300) -> ndarray
Robot
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from armtrack._validate import unknown_name
from armtrack.errors import InputError, InputTypeError

from .builtin import BUILTINS, dh_transform
from .ik import ik
from .model import Robot
from .urdf import from_urdf

__all__ = ["Robot", "load", "names", "builtin_table", "from_urdf", "ik", "dh_transform", "panda_urdf_path"]


def panda_urdf_path() -> Path:
    """Path of the Franka Emika Panda URDF shipped with armtrack (meshes removed; Apache-2.0).

    ``from_urdf(panda_urdf_path())`` is the 7-DoF arm with the fingers locked closed and
    tool ``panda_hand_tcp`` (``src/armtrack/robots/data/panda/README.md``).
    """
    return Path(str(files("armtrack.robots") / "data" / "panda" / "panda.urdf"))


def names() -> list[str]:
    """Names of the built-in robots, sorted."""
    return sorted(BUILTINS)


def load(name: str) -> Robot:
    """Build a built-in robot by name.

    Parameters
    ----------
    name : str
        One of :func:`names` (case-insensitive): ``planar2``, ``puma560``, ``ur5``.

    Returns
    -------
    Robot
        A new robot with its nominal payload.

    Raises
    ------
    InputError
        If the name is unknown (the message lists the valid names).
    """
    if not isinstance(name, str):
        raise InputTypeError(f"name: must be a robot name (str), got {type(name).__name__} {name!r}")
    key = name.strip().lower()
    if key not in BUILTINS:
        raise InputError(unknown_name("name", "robot", name, names()))
    return BUILTINS[key][0]()


def builtin_table() -> list[tuple[str, int, str]]:
    """``(name, dof, source)`` for each built-in robot, sorted by name (for CLI tables)."""
    return [(n, load(n).dof, BUILTINS[n][1]) for n in names()]
