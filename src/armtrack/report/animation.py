"""The arm seen moving: one self-contained HTML page per run or plan (plotly, offline).

What a page shows
-----------------
- the arm in 3-D, drawn from the robot model's own frames by Pinocchio's forward
  kinematics: the base frame's axes, a segment from the base through the origin of every
  joint and of the fixed links between the last joint and the tool, the joints as balls,
  the tool point as a marker; where a URDF gives ``<visual>`` boxes, cylinders, spheres
  or meshes (STL, DAE, OBJ, with their ``scale``; decimated together to at most
  :data:`armtrack.report.meshes.MESH_TRIANGLES` triangles), they are drawn as solids on
  their links, with the tool frame's axes at the tool (the solids hide the skeleton);
- the tool's reference path and its actual path as curves (and an ideal path if given);
- play / pause at 0.5×, 1× and 2× the speed of the motion, and a time slider;
- beside it, |e_i|(t) of every joint on a log axis (a plan: q_i(t)), with a cursor at the
  current time and every event drawn and labelled ("payload 2→3 kg").

A planar arm (every drawn point in a plane normal to a base axis, as planar2's y–z plane)
is drawn in that plane, on a 2-D axis with equal scales.

Frames are taken at logged sample instants (every k-th sample: decimation, never
interpolation) at about :data:`FRAME_RATE_HZ` per second of motion, at most
:data:`MAX_FRAMES`; their coordinates are float64, so the tool point drawn at time ``t``
is the model's forward kinematics at ``q(t)`` bit for bit. Frames carry only what moves
(the arm, its solids, the tool marker and the time cursor), so the page's size grows with
the frame count, not with the length of the log; the frames of a page take at most about
:data:`FRAME_BYTES` (an arm with many points or solids, or a long motion, gets fewer frames
per second; :data:`MESH_FRAME_BYTES` when meshes are drawn), and the error curves are
min/max envelopes of at most :data:`MAX_ERROR_BINS` bins per joint. With plotly.js inlined
(4.8 MB) a page stays under 6 MB, under 10 MB with meshes.
"""

from __future__ import annotations

import dataclasses
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from armtrack._files import read_xml
from armtrack._validate import as_array, check_scalar, fmt_value
from armtrack.errors import InputError
from armtrack.report.palette import CYCLE, planner_color
from armtrack.report.plotly_page import event_lines, log_range, page_title, plot_text, typed, write_page
from armtrack.report.series import E_FLOOR_RAD, envelope_min_max, event_labels
from armtrack.robots.model import TOOL_FRAME_NAME
from armtrack.sim.result import RunStatus

__all__ = [
    "FRAME_RATE_HZ", "MAX_FRAMES", "MAX_ERROR_BINS", "FRAME_BYTES", "MESH_FRAME_BYTES", "MAX_PATH_POINTS", "Visual", "urdf_visuals",
    "frame_indices", "animation_figure", "animate", "animate_result", "animate_plan", "rectangle_figure",
]

#: Frames per second of motion (taken at logged samples, so about this rate).
FRAME_RATE_HZ = 30.0
#: Most frames a page holds; a longer motion is shown at a lower frame rate.
MAX_FRAMES = 3000
#: Most bins of the |e| envelope per joint (min and max of each: twice as many points): about
#: one per pixel column of its panel (38 % of the figure's width).
MAX_ERROR_BINS = 500
#: Bytes the frames of a page may take: an arm with many points or solids gets fewer frames.
FRAME_BYTES = 600_000
#: The same for an arm drawn with mesh visuals (every frame carries every vertex): with
#: plotly.js inlined such a page stays under 10 MB.
MESH_FRAME_BYTES = 3_500_000
#: Most samples of a drawn tool path.
MAX_PATH_POINTS = 2000
#: A drawn coordinate within this of a constant over the whole motion [m] makes the arm planar.
_PLANAR_TOL_M = 1e-9

_AXES = "xyz"
_JOINT_COLOR = "#444"
_ARM_COLOR = "#e07b00"
_EXTRA_COLORS = tuple(CYCLE[i] for i in (2, 4, 5, 9, 8))  # paths of no planner: the palette's cycle


# --------------------------------------------------------------------------- URDF solids
@dataclass(frozen=True)
class Visual:
    """A URDF ``<visual>`` primitive on a frame of the robot's model.

    Attributes
    ----------
    link : name of the URDF link (a frame of ``robot.model``)
    shape : ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``
    dims : box ``(x, y, z)`` edge lengths; cylinder ``(radius, length)`` (axis z);
        sphere ``(radius,)`` [m]; mesh ``(sx, sy, sz)``, its scale
    origin : ``(4, 4)`` placement of the primitive in the link frame (the ``<origin>``)
    frame_id : index of the link's frame in ``robot.model.frames``
    vertices, triangles : a mesh's ``(m, 3)`` vertices [m, scaled, in the mesh frame] and
        ``(f, 3)`` triangles (decimated); None for a primitive
    """

    link: str
    shape: str
    dims: tuple[float, ...]
    origin: np.ndarray
    frame_id: int
    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None


def _floats(text: str | None, n: int, where: str) -> list[float]:
    parts = (text or "").split()
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{where}: must be {n} numbers, got {text!r}")
    return vals


def urdf_visuals(robot, urdf) -> tuple[Visual, ...]:
    """The box, cylinder, sphere and mesh ``<visual>`` elements of ``urdf``, on the frames
    of ``robot.model`` that carry their links (links the model lacks, and mesh files that
    cannot be found or read, are skipped). Mesh paths may be ``package://PKG/...``
    (through the robot's package paths, then ``ROS_PACKAGE_PATH``), ``file://`` or
    relative to the URDF's folder; all meshes together are decimated to
    :data:`armtrack.report.meshes.MESH_TRIANGLES` triangles.

    Parameters
    ----------
    robot : Robot
        Built from ``urdf`` (:func:`armtrack.robots.from_urdf`); locked links keep their
        frames in its reduced model, so their solids move with the joint that carries them.
    urdf : str or os.PathLike
        The URDF file.

    Raises
    ------
    InputError
        If the file cannot be read as XML or has a DOCTYPE or entities, or a primitive's
        numbers are malformed (naming the link and the attribute).
    """
    p = Path(urdf)
    try:
        root = read_xml(p, "urdf", "URDF")  # refused with a DOCTYPE or entities, as from_urdf refuses it
    except (OSError, ET.ParseError) as exc:
        raise InputError(f"urdf: cannot read URDF '{p}' for its visuals: {exc}") from None
    model = robot.model
    out = []
    for link in root.iter("link"):
        name = link.get("name", "")
        if not model.existFrame(name, pin.FrameType.BODY):
            continue
        fid = int(model.getFrameId(name, pin.FrameType.BODY))
        for k, vis in enumerate(link.findall("visual")):
            geom = vis.find("geometry")
            if geom is None:
                continue
            where = f"urdf link {name!r} visual {k}"
            if (el := geom.find("box")) is not None:
                shape, dims = "box", tuple(_floats(el.get("size"), 3, f"{where} box size"))
            elif (el := geom.find("cylinder")) is not None:
                shape = "cylinder"
                dims = (_floats(el.get("radius"), 1, f"{where} cylinder radius")[0],
                        _floats(el.get("length"), 1, f"{where} cylinder length")[0])
            elif (el := geom.find("sphere")) is not None:
                shape, dims = "sphere", tuple(_floats(el.get("radius"), 1, f"{where} sphere radius"))
            elif (el := geom.find("mesh")) is not None:
                shape, dims = "mesh", tuple(_floats(el.get("scale", "1 1 1"), 3, f"{where} mesh scale"))
                mesh = _read_mesh(robot, p, el.get("filename", ""), dims)
                if mesh is None:
                    continue
            else:
                continue
            o = vis.find("origin")
            xyz = _floats(o.get("xyz", "0 0 0"), 3, f"{where} origin xyz") if o is not None else [0.0] * 3
            rpy = _floats(o.get("rpy", "0 0 0"), 3, f"{where} origin rpy") if o is not None else [0.0] * 3
            origin = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz)).homogeneous
            out.append(Visual(name, shape, dims, origin, fid, *(mesh if shape == "mesh" else (None, None))))
    meshes = [k for k, v in enumerate(out) if v.shape == "mesh"]
    if meshes:
        from armtrack.report.meshes import decimate_to_budget

        small = decimate_to_budget([(out[k].vertices, out[k].triangles) for k in meshes])
        for k, (verts, tris) in zip(meshes, small):
            out[k] = dataclasses.replace(out[k], vertices=verts, triangles=tris)
    return tuple(out)


def _read_mesh(robot, urdf: Path, uri: str, scale):
    """A mesh visual's ``(vertices, triangles)``, or None when its file cannot be had."""
    from armtrack.errors import ArmtrackError
    from armtrack.report.meshes import load_mesh
    from armtrack.robots.packages import resolve_uri

    packages = robot.urdf.package_paths if getattr(robot, "urdf", None) is not None else ()
    try:
        path = resolve_uri(uri, urdf.resolve().parent, packages)
    except ArmtrackError:  # a package nobody named: the page is drawn without this mesh
        return None
    if not path.is_file():
        return None
    try:
        verts, tris = load_mesh(path, scale)
    except (RuntimeError, ValueError):  # a file coal's loader cannot read
        return None
    return (verts, tris) if len(tris) else None


def _robot_urdf(robot) -> Path | None:
    """The URDF a robot of :func:`armtrack.robots.from_urdf` was read from (its ``source``
    begins ``URDF <absolute path> (robot ...``), if the file is still there."""
    m = re.match(r"URDF (.+?) \(robot ", robot.source or "")
    return Path(m.group(1)) if m and Path(m.group(1)).is_file() else None


def _unit_solid(v: Visual):
    """Vertices ``(m, 3)`` in the link frame and triangles ``(f, 3)`` of a primitive or mesh."""
    if v.shape == "mesh":
        verts, tris = v.vertices, v.triangles
    elif v.shape == "box":
        sx, sy, sz = (d / 2 for d in v.dims)
        verts = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
        tris = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    elif v.shape == "cylinder":
        r, h, n = v.dims[0], v.dims[1], 12
        a = 2 * np.pi * np.arange(n) / n
        ring = np.column_stack([r * np.cos(a), r * np.sin(a)])
        verts = np.vstack([np.column_stack([ring, np.full(n, -h / 2)]), np.column_stack([ring, np.full(n, h / 2)])])
        i = np.arange(n)
        j = (i + 1) % n
        side = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
        caps = np.vstack([np.column_stack([np.zeros(n - 2, int), i[1:-1], i[2:]]),
                          np.column_stack([np.full(n - 2, n), n + i[2:], n + i[1:-1]])])
        tris = np.vstack([side, caps])
    else:  # sphere: 4 rings of 8, and the poles
        r, n_lat, n_lon = v.dims[0], 4, 8
        lat = np.pi * (np.arange(n_lat) + 1) / (n_lat + 1) - np.pi / 2
        lon = 2 * np.pi * np.arange(n_lon) / n_lon
        body = np.array([[r * math.cos(b) * math.cos(c), r * math.cos(b) * math.sin(c), r * math.sin(b)]
                         for b in lat for c in lon])
        verts = np.vstack([body, [[0, 0, -r], [0, 0, r]]])
        tris = []
        for a_ in range(n_lat - 1):
            for c in range(n_lon):
                p0, p1 = a_ * n_lon + c, a_ * n_lon + (c + 1) % n_lon
                tris += [[p0, p1, p1 + n_lon], [p0, p1 + n_lon, p0 + n_lon]]
        s, nn = n_lat * n_lon, n_lat * n_lon + 1
        for c in range(n_lon):
            tris += [[s, (c + 1) % n_lon, c], [nn, (n_lat - 1) * n_lon + c, (n_lat - 1) * n_lon + (c + 1) % n_lon]]
        tris = np.array(tris)
    return verts @ v.origin[:3, :3].T + v.origin[:3, 3], tris


# --------------------------------------------------------------------------- kinematics
def _skeleton_frames(robot) -> list[int]:
    """Frames drawn after the last joint on the way to the tool: the fixed links between
    them (a URDF's flange and hand), each where it adds a point of its own."""
    model = robot.model
    tip = model.njoints - 1
    if not model.existFrame(robot.tool_frame):
        return []
    chain, fid = [], int(model.getFrameId(robot.tool_frame))
    for _ in range(len(model.frames)):
        f = model.frames[fid]
        if f.parentJoint != tip or f.type == pin.FrameType.JOINT or fid == 0:
            break
        if f.type == pin.FrameType.BODY:
            chain.append(fid)
        fid = int(f.parentFrame)
    kept, last = [], np.zeros(3)
    tool = np.array(robot.tool_placement.translation)
    for fid in reversed(chain):
        p = np.array(model.frames[fid].placement.translation)
        if np.linalg.norm(p - last) > 1e-9 and np.linalg.norm(p - tool) > 1e-9:
            kept.append(fid)
            last = p
    return kept


def _arm_kinematics(robot, Q, visuals=()):
    """Points of the drawn arm ``(k, m, 3)`` (base, every joint origin, the links to the
    tool, the tool point last), the tool point ``(k, 3)`` and the solids' vertices
    ``(k, v, 3)`` [m] at ``Q``; and the number of points up to the last joint."""
    model = robot.model
    data = model.createData()
    tool_id = int(model.getFrameId(TOOL_FRAME_NAME))
    extra = _skeleton_frames(robot)
    solids = [_unit_solid(v) for v in visuals]
    k, nj = len(Q), model.njoints
    pts = np.empty((k, nj + len(extra) + 1, 3))
    tool = np.empty((k, 3))
    verts = np.empty((k, sum(len(s[0]) for s in solids), 3))
    for r in range(k):
        pin.forwardKinematics(model, data, Q[r])
        pin.updateFramePlacements(model, data)
        pts[r, 0] = 0.0
        for j in range(1, nj):
            pts[r, j] = data.oMi[j].translation
        for i, fid in enumerate(extra):
            pts[r, nj + i] = data.oMf[fid].translation
        tool[r] = pts[r, -1] = data.oMf[tool_id].translation
        o = 0
        for v, (vv, _) in zip(visuals, solids):
            M = data.oMf[v.frame_id]
            verts[r, o:o + len(vv)] = vv @ np.asarray(M.rotation).T + np.asarray(M.translation)
            o += len(vv)
    return pts, tool, verts, nj


def _tool_axes(robot, Q, length: float) -> np.ndarray:
    """Segments ``(k, 3, 2, 3)`` from the tool point along the tool frame's x, y, z axes
    (``length`` [m] each) at every row of ``Q``."""
    model = robot.model
    data = model.createData()
    tool_id = int(model.getFrameId(TOOL_FRAME_NAME))
    out = np.empty((len(Q), 3, 2, 3))
    for r in range(len(Q)):
        pin.forwardKinematics(model, data, Q[r])
        M = pin.updateFramePlacement(model, data, tool_id)
        out[r, :, 0] = M.translation
        out[r, :, 1] = M.translation + length * np.asarray(M.rotation).T
    return out


def _tool_path(robot, Q) -> np.ndarray:
    model = robot.model
    data = model.createData()
    tool_id = int(model.getFrameId(TOOL_FRAME_NAME))
    out = np.empty((len(Q), 3))
    for r in range(len(Q)):
        pin.forwardKinematics(model, data, Q[r])
        out[r] = pin.updateFramePlacement(model, data, tool_id).translation
    return out


def frame_indices(t, *, frame_rate_hz: float = FRAME_RATE_HZ, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices of the samples of ``t`` (uniformly logged times [s], ``(k,)``) the frames
    show: every ``s``-th sample from the first, ``s`` the whole number of samples nearest
    one frame interval, raised until at most ``max_frames`` remain."""
    t = np.asarray(t, dtype=float)
    k = len(t)
    if k < 2:
        return np.arange(k)
    dt = (t[-1] - t[0]) / (k - 1)
    stride = max(1, round(1.0 / (frame_rate_hz * dt)) if dt > 0 else 1, math.ceil(k / max_frames))
    return np.arange(0, k, stride)


def _planar_axis(points: np.ndarray) -> int | None:
    """The base axis every point keeps constant (within :data:`_PLANAR_TOL_M`), if any."""
    flat = [a for a in range(3) if np.ptp(points[..., a]) <= _PLANAR_TOL_M]
    return flat[0] if len(flat) == 1 else None


# --------------------------------------------------------------------------- the figure
def animation_figure(robot, t, q, *, q_ref=None, events=(), labels=None, ideal_path_m=None,
                     extra_paths=None, path_name: str | None = None, path_colors=None, title: str = "", urdf=None,
                     joint_names=None, frame_rate_hz: float = FRAME_RATE_HZ, max_frames: int = MAX_FRAMES) -> dict:
    """The plotly figure (a dict) of :func:`animate`; same parameters, no file, and
    ``path_colors``: ``{path name: colour}`` of the tool path and the extra paths (a plan's
    from :func:`armtrack.report.palette.planner_color`), the others' default where absent."""
    t, q, q_ref, ideal_path_m, extra, frame_rate_hz, events, labels = _checked(
        robot, t, q, q_ref, ideal_path_m, extra_paths, frame_rate_hz, events, labels)
    names = list(joint_names) if joint_names is not None else list(robot.joint_names)
    if urdf is None:
        urdf = _robot_urdf(robot)
    visuals = urdf_visuals(robot, urdf) if urdf else ()
    c = _Canvas.fit(robot, t, q, q_ref, ideal_path_m, extra, visuals, frame_rate_hz, max_frames)
    data = c.path_traces(ideal_path_m, extra, path_name, dict(path_colors or {}))
    moving, tool_axes = c.moving_traces(robot, q, data)
    sx, sy = ("x2", "y2") if not c.scene3d else ("x", "y")
    yaxis = _joint_panel(data, moving, t, q, q_ref, names, c.tf, sx, sy)
    frames = c.frames(tool_axes, moving)
    layout = _layout(robot, c, t, frame_rate_hz, frames, events, labels, title, yaxis, sx, sy)
    return {"data": data, "layout": layout, "frames": frames}


# -------------------------------------------------------------- animation_figure's steps
def _checked(robot, t, q, q_ref, ideal_path_m, extra_paths, frame_rate_hz, events, labels):
    """animation_figure's inputs checked: the arrays shaped, the times increasing, the
    events sorted with one label each."""
    n = robot.dof
    t = as_array(t, "t", ndim=1)
    q = as_array(q, "q", (len(t), n), joint_axis=1)
    if len(t) < 1:
        raise InputError("t: must hold at least one sample, got none")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(f"t[{i}]: must be increasing, got {fmt_value(t[i])} after {fmt_value(t[i - 1])}")
    if q_ref is not None:
        q_ref = as_array(q_ref, "q_ref", (len(t), n), joint_axis=1)
    if ideal_path_m is not None:
        ideal_path_m = as_array(ideal_path_m, "ideal_path_m", (-1, 3))
    extra = {plot_text(k): as_array(v, f"extra_paths[{k!r}]", (-1, 3)) for k, v in (extra_paths or {}).items()}
    frame_rate_hz = check_scalar(frame_rate_hz, "frame_rate_hz", gt=0.0)
    events = sorted(events, key=lambda e: e["time_s"])
    labels = list(labels) if labels is not None else event_labels(events)
    if len(labels) != len(events):
        raise InputError(f"labels: must hold one label per event ({len(events)}), got {len(labels)}")
    return t, q, q_ref, ideal_path_m, extra, frame_rate_hz, events, labels


_AXIS_COLORS = ("#d62728", "#2ca02c", "#1f77b4")  # x, y, z of the base and tool frames


@dataclass
class _Canvas:
    """What the arm's panel draws and where: the frames' samples, the arm's points, the
    tool paths, the drawn coordinates (all three, or the two of the arm's plane)."""

    visuals: tuple
    solids: list
    idx: np.ndarray  # the samples drawn as frames
    tf: np.ndarray
    pts: np.ndarray
    tool: np.ndarray
    verts: np.ndarray
    nj: int
    actual: np.ndarray
    ref: np.ndarray | None
    flat: int | None  # the coordinate constant over the motion (a planar arm), else None
    centre: np.ndarray
    half: float

    @property
    def scene3d(self) -> bool:
        return self.flat is None

    @property
    def ax(self) -> list[int]:
        return [a for a in range(3) if a != self.flat]  # drawn coordinates

    @property
    def tr(self) -> str:
        return "scatter3d" if self.scene3d else "scatter"

    @property
    def axis_len(self) -> float:
        return 0.15 * self.half

    @classmethod
    def fit(cls, robot, t, q, q_ref, ideal_path_m, extra, visuals, frame_rate_hz, max_frames) -> "_Canvas":
        # per frame: float64 points (10.7 characters each in base64), float32 solids, the JSON around
        n_pts = robot.model.njoints + len(_skeleton_frames(robot)) + 1
        solids = [_unit_solid(v) for v in visuals]
        # the tool axes (drawn with a URDF's solids, which hide the skeleton) add 18 numbers
        axes_numbers = 18 if visuals else 0
        per_frame = (10.7 * (3 * n_pts + 5 + axes_numbers) + 5.4 * 3 * sum(len(vv) for vv, _ in solids) + 450
                     + 150 * (axes_numbers > 0))
        frame_bytes = MESH_FRAME_BYTES if any(v.shape == "mesh" for v in visuals) else FRAME_BYTES
        idx = frame_indices(t, frame_rate_hz=frame_rate_hz, max_frames=min(max_frames, int(frame_bytes // per_frame)))
        pts, tool, verts, nj = _arm_kinematics(robot, q[idx], visuals)
        step = max(1, math.ceil(len(t) / MAX_PATH_POINTS))
        path_idx = np.unique(np.append(np.arange(0, len(t), step), len(t) - 1))
        actual = _tool_path(robot, q[path_idx])
        ref = _tool_path(robot, q_ref[path_idx]) if q_ref is not None else None
        clouds = [pts.reshape(-1, 3), actual, tool] + ([ref] if ref is not None else []) + \
                 ([ideal_path_m] if ideal_path_m is not None else []) + list(extra.values()) + \
                 ([verts.reshape(-1, 3)] if len(visuals) else [])
        every = np.vstack(clouds + [np.zeros((1, 3))])
        flat = None if visuals else _planar_axis(every)
        lo, hi = every.min(axis=0), every.max(axis=0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3) * 1.1
        return cls(visuals, solids, idx, t[idx], pts, tool, verts, nj, actual, ref, flat, centre, half)

    def xyz(self, P, dtype="f8", **kw):
        d = {_AXES[i]: typed(P[..., a], dtype) for i, a in enumerate(self.ax if not self.scene3d else range(3))}
        return {**d, **kw}

    def on_scene(self, d):
        if not self.scene3d:
            d.update(xaxis="x", yaxis="y")
        return d

    def path_traces(self, ideal_path_m, extra, path_name, path_colors) -> list:
        """The fixed traces: the base frame's axes, the reference, tool, ideal and extra paths."""
        tr, xyz, on_scene, ref = self.tr, self.xyz, self.on_scene, self.ref
        data = []
        for a in self.ax if not self.scene3d else range(3):  # the base frame
            P = np.zeros((2, 3))
            P[1, a] = self.axis_len
            data.append(on_scene({"type": tr, "mode": "lines", **xyz(P), "name": f"base {_AXES[a]}",
                                  "line": {"color": _AXIS_COLORS[a], "width": 5},
                                  "showlegend": False, "hoverinfo": "name"}))
        if ref is not None:
            data.append(on_scene({"type": tr, "mode": "lines", **xyz(ref), "name": "reference path",
                                  "line": {"color": "#1f77b4", "width": 3, "dash": "dash"}}))
        data.append(on_scene({"type": tr, "mode": "lines", **xyz(self.actual),
                              "name": plot_text(path_name) if path_name else ("tool path" if ref is not None
                                                                               else "reference path"),
                              "line": {"color": path_colors.get(path_name) or ("#d62728" if ref is not None
                                                                               else "#1f77b4"), "width": 3}}))
        if ideal_path_m is not None:
            data.append(on_scene({"type": tr, "mode": "lines", **xyz(ideal_path_m), "name": "ideal path",
                                  "line": {"color": "#000", "width": 2, "dash": "dot"}}))
        for i, (name, P) in enumerate(extra.items()):
            data.append(on_scene({"type": tr, "mode": "lines", **xyz(P), "name": name,
                                  "line": {"color": path_colors.get(name) or _EXTRA_COLORS[i % len(_EXTRA_COLORS)],
                                           "width": 2}}))
        return data

    def moving_traces(self, robot, q, data: list):
        """Append the traces each frame moves (the URDF's solids, the arm, the tool point and
        axes): ``(their indices in data, the tool axes per frame or None)``."""
        tr, xyz, on_scene, pts, scene3d = self.tr, self.xyz, self.on_scene, self.pts, self.scene3d
        moving = []
        if self.visuals:
            offs = np.cumsum([0] + [len(vv) for vv, _ in self.solids])[:-1]
            tris = np.vstack([tt + o for (_, tt), o in zip(self.solids, offs)]).astype(np.int32)
            moving.append(len(data))
            data.append({"type": "mesh3d", **xyz(self.verts[0], "f4"), "i": typed(tris[:, 0], "i4"),
                         "j": typed(tris[:, 1], "i4"), "k": typed(tris[:, 2], "i4"), "color": "#9aa7b8",
                         "opacity": 0.55, "flatshading": True, "name": "URDF visuals", "hoverinfo": "skip",
                         "showlegend": True})
        sizes = [7] + [9] * (self.nj - 1) + [4] * (pts.shape[1] - self.nj - 1) + [3]
        moving.append(len(data))
        data.append(on_scene({"type": tr, "mode": "lines+markers", **xyz(pts[0]), "name": "arm",
                              "line": {"color": _ARM_COLOR, "width": 9},
                              "marker": {"size": sizes, "color": _JOINT_COLOR,
                                         **({"symbol": "circle"} if scene3d else {})},
                              "hoverinfo": "name"}))
        moving.append(len(data))
        data.append(on_scene({"type": tr, "mode": "markers", **xyz(self.tool[:1]), "name": "tool point",
                              "marker": {"size": 7 if scene3d else 11, "color": "#d62728", "symbol": "diamond"}}))
        tool_axes = _tool_axes(robot, q[self.idx], self.axis_len) if scene3d and self.visuals else None
        for a in range(3) if tool_axes is not None else ():  # the tool frame's axes, in the base frame's colours
            moving.append(len(data))
            data.append({"type": tr, "mode": "lines", **xyz(tool_axes[0, a]), "name": f"tool {_AXES[a]}",
                         "line": {"color": _AXIS_COLORS[a], "width": 4},
                         "showlegend": False, "hoverinfo": "name"})
        return moving, tool_axes

    def frames(self, tool_axes, moving) -> list:
        """One frame per drawn sample: the new positions of the moving traces and the cursor."""
        xyz, frames = self.xyz, []
        for r, tk in enumerate(self.tf):
            fd = []
            if self.visuals:
                fd.append(xyz(self.verts[r], "f4"))
            fd.append(xyz(self.pts[r]))
            fd.append(xyz(self.tool[r:r + 1]))
            if tool_axes is not None:
                fd.extend(xyz(tool_axes[r, a]) for a in range(3))
            fd.append({"x": typed([tk, tk])})
            frames.append({"name": repr(float(tk)), "data": fd, "traces": moving})
        return frames


def _joint_panel(data: list, moving: list, t, q, q_ref, names, tf, sx, sy) -> dict:
    """Append the joint-space panel's traces: |e_i| (log axis), or a plan's q_i, and the
    moving time cursor; return the panel's y axis."""
    if q_ref is not None:
        te, ae = envelope_min_max(t, np.maximum(np.abs(q - q_ref), E_FLOOR_RAD), max_bins=MAX_ERROR_BINS)
        y_lo, y_hi = log_range(ae)
        yaxis = {"type": "log", "range": [y_lo, y_hi], "title": {"text": "|e_i| = |q_i − q_d,i| [rad]"},
                 "exponentformat": "power"}
        panel_y = ae
        label, unit = "|e{}|", "rad"
    else:
        te, panel_y = envelope_min_max(t, q, max_bins=MAX_ERROR_BINS)
        span = float(np.ptp(panel_y)) or 1.0
        y_lo, y_hi = float(panel_y.min()) - 0.05 * span, float(panel_y.max()) + 0.05 * span
        yaxis = {"range": [y_lo, y_hi], "title": {"text": "q_i [rad]"}}
        label, unit = "q{}", "rad"
    for j in range(q.shape[1]):
        data.append({"type": "scatter", "mode": "lines", "x": typed(te, "f4"), "y": typed(panel_y[:, j], "f4"),
                     "xaxis": sx, "yaxis": sy, "name": label.format(j + 1),
                     "hovertemplate": f"%{{x:.4g}} s: %{{y:.4g}} {unit}<extra>{label.format(j + 1)} "
                                      f"{plot_text(names[j]) if j < len(names) else ''}</extra>",
                     "line": {"width": 1.2}, "legend": "legend2"})
    cursor_lo, cursor_hi = (10 ** y_lo, 10 ** y_hi) if q_ref is not None else (y_lo, y_hi)
    moving.append(len(data))
    data.append({"type": "scatter", "mode": "lines", "x": typed([tf[0], tf[0]]), "y": typed([cursor_lo, cursor_hi]),
                 "xaxis": sx, "yaxis": sy, "name": "now", "line": {"color": "#000", "width": 1.5},
                 "showlegend": False, "hoverinfo": "skip"})
    return yaxis


def _controls(tf, frames, frame_rate_hz: float, scene3d: bool):
    """The play/pause buttons and the time slider."""
    frame_dt = float(tf[1] - tf[0]) if len(tf) > 1 else 1.0 / frame_rate_hz
    still = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
    buttons = [{"label": f"▶ {s:g}×", "method": "animate",
                "args": [None, {"mode": "immediate", "fromcurrent": True, "transition": {"duration": 0},
                                # a 3-D scene shows each frame exactly only with a full redraw;
                                # a 2-D one does without, at several times the frame rate
                                "frame": {"duration": 1000.0 * frame_dt / s, "redraw": scene3d}}]}
               for s in (0.5, 1.0, 2.0)]
    buttons.append({"label": "❚❚ pause", "method": "animate",
                    "args": [[None], {"mode": "immediate", "frame": {"duration": 0, "redraw": False},
                                      "transition": {"duration": 0}}]})
    slider = {"active": 0, "x": 0.0, "len": 1.0, "y": -0.1, "yanchor": "top", "pad": {"t": 50, "b": 5},
              "currentvalue": {"prefix": "t = ", "suffix": " s", "font": {"size": 13}}, "ticklen": 2,
              "tickcolor": "#bbb", "font": {"size": 9}, "transition": {"duration": 0},
              "steps": [{"method": "animate", "label": f"{tk:.2f}", "args": [[fr["name"]], still]}
                        for tk, fr in zip(tf, frames)]}
    return buttons, slider


def _layout(robot, c: _Canvas, t, frame_rate_hz, frames, events, labels, title, yaxis, sx, sy) -> dict:
    """The figure's layout: controls, events, the joint panel's axes and the arm's scene."""
    scene3d, ax, flat, centre, half = c.scene3d, c.ax, c.flat, c.centre, c.half
    buttons, slider = _controls(c.tf, frames, frame_rate_hz, scene3d)
    shapes, notes = event_lines(events, labels, sx, sy)
    rng = {a: [float(centre[a] - half), float(centre[a] + half)] for a in range(3)}
    layout = {
        "title": {"text": plot_text(title or robot.name), "x": 0.01, "font": {"size": 15}},
        "height": 660, "margin": {"l": 10 if scene3d else 60, "r": 20, "t": 60, "b": 150},
        "legend": {"orientation": "h", "x": 0.0, "y": 1.04, "font": {"size": 10}},
        "legend2": {"orientation": "h", "x": 0.62, "y": 1.04, "font": {"size": 10}},
        "uirevision": "keep",
        "updatemenus": [{"type": "buttons", "direction": "left", "showactive": False, "x": 0.0, "y": -0.1,
                         "xanchor": "left", "yanchor": "top", "pad": {"t": 5, "r": 5}, "buttons": buttons}],
        "sliders": [slider],
        "xaxis" if scene3d else "xaxis2": {"domain": [0.62, 1.0], "title": {"text": "time [s]"},
                                           "range": [float(t[0]), float(t[-1])], "anchor": sy},
        "yaxis" if scene3d else "yaxis2": {**yaxis, "anchor": sx},
        "shapes": shapes, "annotations": notes,
    }
    if scene3d:
        layout["scene"] = {"domain": {"x": [0.0, 0.55], "y": [0.0, 1.0]}, "aspectmode": "cube",
                           "camera": {"eye": {"x": 1.5, "y": 1.3, "z": 0.9}},
                           **{f"{_AXES[a]}axis": {"range": rng[a], "title": {"text": f"{_AXES[a]} [m]"}}
                              for a in range(3)}}
    else:
        layout["xaxis"] = {"domain": [0.0, 0.52], "range": rng[ax[0]], "title": {"text": f"{_AXES[ax[0]]} [m]"},
                           "anchor": "y"}
        layout["yaxis"] = {"range": rng[ax[1]], "title": {"text": f"{_AXES[ax[1]]} [m]"}, "scaleanchor": "x",
                           "anchor": "x", "domain": [0.0, 1.0]}
        layout["title"]["text"] += f" (drawn in its plane {_AXES[flat]} = {float(centre[flat]):.3g} m)"
    return layout


def animate(robot, t, q, path, *, q_ref=None, events=(), labels=None, ideal_path_m=None,
            extra_paths=None, path_name: str | None = None, title: str = "", urdf=None,
            joint_names=None, frame_rate_hz: float = FRAME_RATE_HZ, max_frames: int = MAX_FRAMES) -> Path:
    """Write one self-contained HTML page showing ``robot`` moving through ``q(t)``.

    Parameters
    ----------
    robot : Robot
    t : array_like, shape (k,)
        Times of the samples [s], increasing, uniformly spaced (a log).
    q : array_like, shape (k, n)
        Joint positions [rad or m] at ``t``: the arm drawn.
    path : str or os.PathLike
        The HTML file to write.
    q_ref : array_like, shape (k, n), optional
        Reference positions at ``t``: then the page shows the reference path beside the
        tool's, and |q − q_ref| per joint; without it, ``q`` is a plan shown alone (its
        path, and q_i(t)).
    events : sequence of dict
        ``{"time_s", "kind", "value"}`` (a result's events), each drawn and labelled.
    labels : sequence of str, optional
        One label per event (:func:`armtrack.report.series.event_marks` gives them with the
        old values, ``"payload 2→3 kg"``); default the new values only.
    ideal_path_m : array_like, shape (m, 3), optional
        An ideal tool path in the base frame [m] (the rectangle's), drawn dotted.
    extra_paths : dict of str to array_like (m, 3), optional
        More tool paths in the base frame [m] to draw, by name (other planners' paths).
    path_name : str, optional
        Legend name of the path of ``q`` (default "tool path", or "reference path" for a plan).
    title : str
        The page's and the figure's title (default the robot's name).
    urdf : str, os.PathLike or False, optional
        The URDF whose box/cylinder/sphere visuals are drawn on the arm; default the file
        a URDF robot was read from (``robot.source``); ``False`` for none.
    joint_names : sequence of str, optional
        Names in the legend (default ``robot.joint_names``).
    frame_rate_hz, max_frames
        The frames' rate per second of motion and their most number
        (:func:`frame_indices`).

    Returns
    -------
    pathlib.Path
        ``path``. The page needs no network: plotly.js is inlined once.
    """
    fig = animation_figure(robot, t, q, q_ref=q_ref, events=events, labels=labels,
                           ideal_path_m=ideal_path_m, extra_paths=extra_paths, path_name=path_name, title=title,
                           urdf=urdf, joint_names=joint_names, frame_rate_hz=frame_rate_hz, max_frames=max_frames)
    return write_page(path, [fig], title=page_title(fig), heights=["680px"], heading=False)


def animate_result(robot, result, path, *, title: str = "", ideal_path_m=None, urdf=None) -> Path:
    """:func:`animate` of a :class:`~armtrack.sim.SimResult`: the arm at ``result.q``, the
    reference ``result.q_ref``, the events labelled with their old and new values."""
    from armtrack.report.series import event_marks

    events, labels = event_marks(result)
    head = title or robot.name
    status = "" if result.status == RunStatus.OK else f" [{result.status}]"
    # a diverged run's last logged state may be non-finite: it is shown up to there
    bad = np.flatnonzero(~(np.isfinite(result.q).all(axis=1) & np.isfinite(result.q_ref).all(axis=1)))
    k = int(bad[0]) if bad.size else len(result.t)
    if k == 0:
        raise InputError(f"result: no finite sample to show ({result.status}: {result.message})")
    return animate(robot, result.t[:k], result.q[:k], path, q_ref=result.q_ref[:k], events=events, labels=labels,
                   ideal_path_m=ideal_path_m, title=f"{head}: {result.controller} on {robot.name}{status}",
                   urdf=urdf, joint_names=result.joint_names or None)


def _plan_samples(traj, dt_s: float):
    dt_s = check_scalar(dt_s, "dt_s", gt=0.0)
    n = max(2, int(round(traj.duration / dt_s)) + 1)
    t = np.linspace(traj.t0, traj.tf, n)
    return t, traj(t)


def animate_plan(robot, traj, path, *, title: str = "", dt_s: float = 0.001) -> Path:
    """:func:`animate` of a planned :class:`~armtrack.planning.Trajectory` alone: the arm
    at ``traj(t)`` on a grid of step ``dt_s`` [s], its tool path, and q_i(t)."""
    t, q = _plan_samples(traj, dt_s)
    return animate(robot, t, q, path, title=title or f"{traj.method} plan on {robot.name}")


def rectangle_figure(robot, plans: dict, corners_m, *, arm: str | None = None, dt_s: float = 0.001,
                     title: str = "") -> dict:
    """The rectangle benchmark animated: the arm tracing one plan, every plan's tool path
    and the ideal rectangle.

    Parameters
    ----------
    robot : Robot
    plans : dict of str to Trajectory
        The planners' joint trajectories by name (``RectangleResult.methods[m].trajectory``).
    corners_m : array_like, shape (4, 3)
        The rectangle's corners in the robot's base frame [m] (``corners_cm / 100``).
    arm : str, optional
        Which plan the arm follows (default the last of ``plans``).
    dt_s : float
        Step of the grid the plans are sampled on [s].
    """
    if not plans:
        raise InputError("plans: must hold at least one trajectory, got none")
    arm = list(plans)[-1] if arm is None else arm
    if arm not in plans:
        raise InputError(f"arm: must name one of the plans ({', '.join(plans)}), got {arm!r}")
    corners = as_array(corners_m, "corners_m", (4, 3))
    t, q = _plan_samples(plans[arm], dt_s)
    step = max(1, math.ceil(len(t) / MAX_PATH_POINTS))
    others = {f"{name} tool path": _tool_path(robot, _plan_samples(tr, dt_s)[1][::step])
              for name, tr in plans.items() if name != arm}
    colors = {f"{name} tool path": planner_color(name) for name in plans if name != arm}
    colors[f"{arm} tool path (the arm's)"] = planner_color(arm)
    return animation_figure(robot, t, q, ideal_path_m=np.vstack([corners, corners[:1]]), extra_paths=others,
                            path_name=f"{arm} tool path (the arm's)", path_colors=colors,
                            title=title or f"rectangle on the {robot.name}: the arm follows the {arm} plan")
