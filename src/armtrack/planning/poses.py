"""Tool waypoints from a CSV file: positions, or full poses with orientation.

Three layouts, told apart by the header row (names compared without case, columns in any
order):

* ``x,y,z`` — tool positions [m]; the header is optional (three numbers per row).
* ``x,y,z,qx,qy,qz,qw`` — positions [m] and unit quaternions (scalar last, as ROS's
  ``geometry_msgs/Quaternion``); a quaternion is normalised if its norm is within
  :data:`QUATERNION_NORM_TOL` of 1, refused otherwise.
* ``x,y,z,roll,pitch,yaw`` — positions [m] and URDF/ROS fixed-axis angles [rad]:
  ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``. Angles that can only be degrees (a magnitude
  above 2π, or columns named ``roll_deg``, ``pitch_deg``, ``yaw_deg``) are refused naming
  the unit, unless ``degrees=True`` reads the three angles as degrees. (Joint angles are
  never judged so: a continuous joint may turn many times.)

Orientation conversions are scipy's ``Rotation`` (``from_quat``; ``from_euler("xyz")``,
whose lower-case axes are the fixed, extrinsic ones).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtrack._files import read_number_table, read_utf8
from armtrack.errors import InputError

__all__ = ["ToolWaypoints", "read_tool_waypoints", "pose_matrices", "rpy_matrix", "QUATERNION_NORM_TOL"]

#: How far from 1 a quaternion's norm may be (rounded values in a file) before it is refused.
QUATERNION_NORM_TOL = 1e-3

_POSITION = (("x",), ("y",), ("z",))
_QUATERNION = _POSITION + (("qx",), ("qy",), ("qz",), ("qw",))
_RPY = _POSITION + (("roll", "roll_deg"), ("pitch", "pitch_deg"), ("yaw", "yaw_deg"))
_DEG_KEYS = {"roll_deg", "pitch_deg", "yaw_deg"}


def _rotation():
    from scipy.spatial.transform import Rotation  # after the file is read: its mistakes come first

    return Rotation


class ToolWaypoints(NamedTuple):
    """Tool waypoints read from a file.

    Attributes
    ----------
    positions : ndarray, shape (m+1, 3)
        Tool positions [m].
    rotations : ndarray, shape (m+1, 3, 3) or None
        Tool orientations; ``None`` for a position-only file.
    lines : list of int
        The 1-based line of each row in the file (for messages).
    """

    positions: np.ndarray
    rotations: np.ndarray | None
    lines: list

    @property
    def poses(self) -> np.ndarray:
        """Homogeneous poses ``(m+1, 4, 4)`` [m], or the positions ``(m+1, 3)`` if no orientation."""
        return self.positions if self.rotations is None else pose_matrices(self.positions, self.rotations)


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) · Ry(pitch) · Rx(roll)`` [angles in rad], shape (3, 3) (URDF ``rpy``)."""
    return _rotation().from_euler("xyz", [roll, pitch, yaw]).as_matrix()


def pose_matrices(positions, rotations) -> np.ndarray:
    """Stack positions ``(k, 3)`` [m] and rotations ``(k, 3, 3)`` into poses ``(k, 4, 4)``."""
    P = np.asarray(positions, dtype=float)
    R = np.asarray(rotations, dtype=float)
    T = np.zeros((len(P), 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, P, 1.0
    return T


def _header_keys(path, name: str) -> set[str]:
    """The lower-case names of the first non-comment row, if it is not all numbers."""
    for line in read_utf8(path, name).splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip().lower() for c in line.split(",")]
        numbers = 0
        for c in cells:
            try:
                float(c)
                numbers += 1
            except ValueError:
                pass
        return set() if numbers == len(cells) else set(cells)
    return set()


def read_tool_waypoints(path, name: str = "waypoints", *, degrees: bool = False) -> ToolWaypoints:
    """Read tool waypoints (positions, or poses by quaternion or roll–pitch–yaw) from a CSV file.

    Parameters
    ----------
    path : path-like
        The CSV file (UTF-8; ``#`` comments; a header row names the columns).
    name : str
        The argument that named the file (``--waypoints``), first in every message.
    degrees : bool
        Read roll, pitch and yaw as degrees (default radians).

    Returns
    -------
    ToolWaypoints

    Raises
    ------
    InputError
        Naming the file, the row and the column: a cell that is not a finite number, a
        wrong column count, a quaternion whose norm is not 1, or (without ``degrees``)
        roll–pitch–yaw that can only be degrees.
    """
    keys = _header_keys(path, name)
    if {"qx", "qy", "qz", "qw"} & keys:
        data, lines = read_number_table(path, name, _QUATERNION, "a tool pose x,y,z [m], qx,qy,qz,qw", with_lines=True)
        quat = data[:, 3:]
        norm = np.linalg.norm(quat, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_NORM_TOL)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{name}: {str(path)!r} row {lines[i]}: the quaternion qx,qy,qz,qw must have norm 1 "
                             f"(within {QUATERNION_NORM_TOL:g}), got norm {norm[i]:.6g}")
        R = _rotation().from_quat(quat / norm[:, None]).as_matrix()
    elif {"roll", "pitch", "yaw"} & keys or _DEG_KEYS & keys:
        unit = "deg" if degrees else "rad"
        data, lines = read_number_table(path, name, _RPY, f"a tool pose x,y,z [m], roll,pitch,yaw [{unit}]",
                                        with_lines=True)
        angles = data[:, 3:]
        if not degrees:
            named = sorted(_DEG_KEYS & keys)
            if named:
                raise InputError(f"{name}: {str(path)!r}: column {named[0]!r} holds degrees, read as radians unless "
                                 "degrees=True; pass degrees=True (or name the columns roll, pitch, yaw and give radians)")
            big = np.argwhere(np.abs(angles) > 2 * np.pi)
            if big.size:
                i, c = (int(v) for v in big[0])
                raise InputError(f"{name}: {str(path)!r} row {lines[i]}, {('roll', 'pitch', 'yaw')[c]} = {angles[i, c]:g}: "
                                 "can only be degrees (|angle| > 2π; roll, pitch and yaw are read in radians); give "
                                 "radians, or pass degrees=True to read the three angles as degrees")
        R = _rotation().from_euler("xyz", angles, degrees=degrees).as_matrix()
    else:
        data, lines = read_number_table(path, name, _POSITION, "a tool position x,y,z [m]", with_lines=True)
        R = None
    return ToolWaypoints(np.array(data[:, :3]), R, lines)
