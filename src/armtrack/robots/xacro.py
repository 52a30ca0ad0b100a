"""Robots described in xacro, expanded by the ``xacro`` package, no ROS needed (docs/method.md §1).

:func:`expand_xacro` runs ``xacro.process_file`` with the xacro arguments as its
``mappings`` (``<xacro:arg>`` and ``$(arg NAME)``). ``$(find PKG)`` resolves through
:func:`armtrack.robots.packages.find_package` (``package_paths``, then
``ROS_PACKAGE_PATH``): the ``xacro`` of PyPI evaluates ``$(find)`` by calling ROS 2's
``ament_index_python.packages.get_package_share_directory``, a module that exists only in
a ROS 2 installation; for the time of one expansion, armtrack answers that import with its
own package look-up (falling back to ROS 2's index where it is installed), so no private
part of ``xacro`` is touched. :func:`from_xacro` then loads the expanded text through the
same loader as any URDF (:func:`armtrack.robots.from_urdf`), which refuses a DOCTYPE or
entity declarations; the xacro file itself is checked the same way before xacro parses it
(the files it includes are read by xacro alone).

A xacro file is a program (xacro evaluates its ``${...}`` expressions with a restricted
Python ``eval``): load descriptions you trust, as with ROS.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
import threading
import types
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from pathlib import Path

from armtrack._files import missing_file, read_xml
from armtrack.errors import InputError, InputTypeError

from .model import Robot, UrdfText
from .packages import find_package, package_table

__all__ = ["expand_xacro", "from_xacro", "is_xacro", "xacro_arguments"]

_LOCK = threading.Lock()  # xacro keeps its state in module globals: one expansion at a time
_AMENT = ("ament_index_python", "ament_index_python.packages")


def is_xacro(path) -> bool:
    """Whether ``path`` names a xacro file (``.xacro``, e.g. ``robot.urdf.xacro``)."""
    return str(path).lower().endswith(".xacro")


def xacro_arguments(xacro_args, name: str = "xacro_args") -> dict[str, str]:
    """``xacro_args`` (a table, or ``"NAME=VALUE"`` strings) as a ``name -> text`` dict."""
    if xacro_args is None:
        return {}
    if isinstance(xacro_args, dict):
        items = list(xacro_args.items())
    elif isinstance(xacro_args, (list, tuple)):
        items = []
        for k, entry in enumerate(xacro_args):
            if not isinstance(entry, str) or "=" not in entry or not entry.split("=", 1)[0].strip():
                raise InputError(f"{name}[{k}]: must be NAME=VALUE, got {entry!r}")
            items.append(tuple(entry.split("=", 1)))
    else:
        raise InputTypeError(f"{name}: must be a table name -> value, got {type(xacro_args).__name__}")
    out = {}
    for key, value in items:
        if not isinstance(key, str) or not key.strip():
            raise InputError(f"{name}: argument names must be non-empty text, got {key!r}")
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise InputTypeError(f"{name}[{key!r}]: must be text or a number, got {value!r}")
        out[key.strip()] = str(value)
    return out


@contextmanager
def _find_packages_through(package_paths):
    """``$(find PKG)`` answered by :func:`find_package` during one expansion (module doc)."""
    saved = {k: sys.modules.get(k) for k in _AMENT}
    try:
        from ament_index_python.packages import get_package_share_directory as ros2_find
    except ImportError:
        ros2_find = None

    def get_package_share_directory(pkg: str) -> str:
        try:
            return find_package(pkg, package_paths)
        except InputError:
            if ros2_find is None:
                raise
            return ros2_find(pkg)

    top, sub = types.ModuleType(_AMENT[0]), types.ModuleType(_AMENT[1])
    sub.get_package_share_directory = get_package_share_directory
    top.packages = sub
    sys.modules.update(dict(zip(_AMENT, (top, sub))))
    try:
        yield
    finally:
        for k, mod in saved.items():
            if mod is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = mod


def expand_xacro(path, *, xacro_args=None, package_paths=None) -> str:
    """The URDF text a xacro file expands to.

    Parameters
    ----------
    path : str or os.PathLike
        The xacro file.
    xacro_args : dict or sequence of "NAME=VALUE", optional
        Values of its ``<xacro:arg>`` arguments.
    package_paths : dict or sequence of "PKG=DIR", optional
        Folders of the ROS packages ``$(find PKG)`` names (then ``ROS_PACKAGE_PATH``).

    Raises
    ------
    InputError
        A missing file, an unknown package, or any error xacro reports (in one line).
    """
    import xacro

    if not isinstance(path, (str, os.PathLike)):
        raise InputTypeError(f"path: must be a xacro file path, got {type(path).__name__}")
    p = Path(path).expanduser().resolve()
    if not p.is_file():
        raise InputError(f"path: xacro {missing_file(p)}")
    mappings = xacro_arguments(xacro_args)
    table = package_table(package_paths)
    try:  # refused before xacro's parser sees it, as any XML armtrack reads
        read_xml(p, "path", "xacro file")
    except ET.ParseError as exc:
        raise InputError(f"path: cannot expand xacro '{p}': not well-formed XML ({exc})") from None
    with _LOCK, _find_packages_through(table):
        try:
            doc = xacro.process_file(str(p), mappings=dict(mappings))
        except Exception as exc:  # xacro raises XacroException, NameError, ExpatError, OSError...
            cause = exc
            while isinstance(cause, xacro.XacroException) and cause.exc is not None:
                cause = cause.exc  # XacroException.exc: the error it wraps (a package $(find) missed)
            text = " ".join(str(cause if isinstance(cause, InputError) else exc).split()) or type(exc).__name__
            raise InputError(f"path: cannot expand xacro '{p}': {text}") from None
    return doc.toprettyxml(indent="  ")


def from_xacro(path, *, xacro_args=None, package_paths=None, name: str | None = None, **options) -> Robot:
    """A :class:`Robot` from a xacro file: :func:`expand_xacro`, then
    :func:`armtrack.robots.from_urdf` on the expanded text (the same checks as any URDF).

    Parameters
    ----------
    path, xacro_args, package_paths
        As :func:`expand_xacro`.
    name : str, optional
        Robot name; default the file name.
    **options
        :func:`armtrack.robots.from_urdf`'s ``tool_frame``, ``joints``, ``locked``,
        ``limits``, ``payload_mass_kg``.
    """
    from .urdf import from_urdf

    text = expand_xacro(path, xacro_args=xacro_args, package_paths=package_paths)
    p = Path(path).expanduser().resolve()
    args = xacro_arguments(xacro_args)
    with tempfile.TemporaryDirectory(prefix="armtrack-xacro-") as tmp:
        expanded = Path(tmp) / (p.name.removesuffix(".xacro") or "robot.urdf")
        expanded.write_text(text, encoding="utf-8")
        try:
            robot = from_urdf(expanded, name=name or p.name, **options)
        except InputError as exc:  # name the xacro file, not the temporary expansion
            raise InputError(str(exc).replace(str(expanded), f"{p} (expanded)")) from None
    said = "xacro " + str(p) + (" with " + ", ".join(f"{k}={v}" for k, v in sorted(args.items())) if args else "")
    return dataclasses.replace(
        robot, source=robot.source.replace(f"URDF {expanded.resolve()}", said),
        urdf=UrdfText(text, str(p.parent), package_table(package_paths)),
    )
