"""Load any serial arm from a URDF file with Pinocchio (docs/method.md §1).

What :func:`from_urdf` does, in order:

1. **Parse** with ``pinocchio.buildModelFromUrdf`` (fixed base; meshes are never read).
   A ``continuous`` joint is read as a revolute joint without position limits (±inf), so
   that it keeps one angle (Pinocchio would represent it by ``(cos θ, sin θ)``); the
   ``<mimic>`` elements are read from the XML (Pinocchio ignores them).
   Before that, every link's ``<inertial>`` must be physical (a finite
   mass ``>= 0``, 0 for a massless link such as a tool frame; a finite inertia tensor with
   principal moments ``>= 0`` obeying the triangle inequality, to 0.1 % of the largest) and
   every revolute, continuous or prismatic joint's ``<axis xyz>`` a nonzero vector (it is
   normalized, as the URDF specification says); after locking, every chain joint must move
   a mass > 0 (anywhere in its subtree: a massless link between two joints is fine).
2. **Pick the actuated chain.** With ``joints=`` the chain is exactly those joints, base to
   tip. Else, with ``tool_frame=``, it is the movable joints on the path from the base to
   that frame (no name pattern locks any of them); a name shared by a joint and a link
   (Unitree Z1's ``gripperStator``) means the link's frame, and the robot's notes say so.
   Else it is the longest path of movable joints once *gripper* joints are set aside: a
   joint is a gripper joint when its name contains ``finger``, ``gripper``, ``knuckle``,
   ``jaw`` or ``claw``, or its child link's name does and no joint hangs below it (a
   finger, a jaw; a joint that carries the gripper, like SO-101's ``wrist_roll`` ->
   ``gripper_link``, is an arm joint), and everything below a gripper joint is one. Two
   different longest paths (a quadruped's legs, a humanoid's limbs) are refused, naming
   the branches; so is a floating base.
3. **Lock** every other joint through Pinocchio's reduced model
   (``pinocchio.buildReducedModel``), at the value given in ``locked=`` or else at its
   neutral position (0), or at the middle of its range when 0 lies outside it. A mimic
   joint (``<mimic joint="leader" multiplier="m" offset="c"/>``) outside the chain is locked
   at ``m · q_leader + c``, its leader's locked value. Mimic couplings are not modelled: a
   mimic joint inside the chain is refused, and so is one outside whose leader is in the
   chain (unless ``locked=`` gives its value, which freezes it). Locked bodies' inertias
   are merged into the chain, so a locked gripper's mass is carried. :attr:`Robot.notes`
   has one line per locked joint: its value and why.
4. **Check limits**: every chain joint needs a position range (``lower < upper``; a
   continuous joint has ``(−inf, inf)``) and positive finite velocity and effort limits,
   from the URDF ``<limit>``, MoveIt's ``joint_limits.yaml`` (``limits_file=``) or
   ``limits=``, each overriding the one before; :attr:`Robot.limit_origins` says which.
   A URDF has no acceleration or jerk limits; the file or ``limits=`` may give them per
   joint, and the shipped Panda carries the ones Franka publishes (``data/panda/limits.toml``).
5. **Choose the tool frame** (:func:`default_tool_frame`): ``tool_frame=`` names any frame
   carried by a movable joint;
   by default it is a link rigidly attached to the last chain joint (never one below a
   locked joint, so never a finger), preferring by name ``tcp``/``tool*``, then
   ``flange``, then ``hand``/``ee``/``eef``/``end_effector``, and within a rank (or when
   no name matches) the link farthest from the joint along fixed joints.
6. **Base frame**: poses are expressed in the URDF root link; when that root is only a
   placeholder attached through fixed identity joints (ROS' ``world`` link), the link it
   carries is named instead (``base_link`` for the UR URDFs). :attr:`Robot.base_frame`
   states it.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from importlib.resources import files
from pathlib import Path

import numpy as np
import pinocchio as pin

from armtrack._files import missing_file, read_xml
from armtrack.errors import InputError, InputTypeError

from ._urdf_limits import _apply_limits, _merge_limits, _rate_limits, _check_limits
from .model import Robot, UrdfText, robot_from_model

__all__ = ["from_urdf", "urdf_path", "default_tool_frame", "GRIPPER_WORDS", "TOOL_NAME_RANKS", "PACKAGE_PREFIX"]

#: A path written ``package://armtrack/<path>`` names a file inside the installed armtrack
#: package, as ROS' ``package://`` does (``package://armtrack/robots/data/panda/panda.urdf``).
PACKAGE_PREFIX = "package://armtrack/"

#: A joint (and everything below it) is a gripper joint when its name or its child link's
#: name contains one of these (case-insensitive).
GRIPPER_WORDS = ("finger", "gripper", "knuckle", "jaw", "claw")

#: Default tool-frame preference: link-name tokens (split at non-alphanumerics), best first.
TOOL_NAME_RANKS = (("tcp", "tool*"), ("flange",), ("hand", "ee", "eef", "end_effector", "endeffector"))

_ONE_DOF = (
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
)
_FLOATING = ("JointModelFreeFlyer", "JointModelPlanar")
#: Plain words for the joints armtrack cannot actuate, by Pinocchio joint model.
_KIND_WORDS = {"JointModelFreeFlyer": "a floating joint (6 DoF)", "JointModelPlanar": "a planar joint (3 DoF)"}

#: Position limit written for a continuous joint before Pinocchio parses it (urdfdom reads
#: no ``inf``; this is the largest float); replaced by ±inf once parsed.
_UNBOUNDED = "1.7976931348623157e+308"


def _kind_words(jm) -> str:
    return _KIND_WORDS.get(jm.shortname(), f"a {jm.nq}-coordinate joint")


@contextmanager
def _native_stderr_captured():
    """Capture what native code (urdfdom) writes to file descriptor 2 while parsing.

    urdfdom prints its parse errors straight to fd 2, which would put several raw lines
    ahead of armtrack's own one-line error. Yields a list that receives the captured text.
    If fd 2 cannot be duplicated, nothing is captured.
    """
    out: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", errors="replace"))


def _parse(p: Path, text: str | None = None) -> pin.Model:
    """Pinocchio's model of URDF ``p``, or of ``text`` (the same file rewritten) if given."""
    failure = None
    with _native_stderr_captured() as native:
        try:
            model = pin.buildModelFromUrdf(str(p)) if text is None else pin.buildModelFromXML(text)
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError
            failure = exc
    native_text = "".join(native).strip()
    if failure is not None:
        text = str(failure).strip()
        reason = text.splitlines()[0] if text else type(failure).__name__
        detail = " ".join(native_text.splitlines()[0].split()) if native_text else ""
        raise InputError(f"path: cannot parse URDF '{p}': {reason}" + (f" ({detail})" if detail else ""))
    if native_text:  # warnings from a successful parse stay visible
        print(native_text, file=sys.stderr)
    return model


# ------------------------------------------------------------------------------ paths
def urdf_path(text, base_dir=None, *, name: str = "urdf") -> Path:
    """The file a URDF reference names, as an absolute path (the file need not exist).

    Parameters
    ----------
    text : str or os.PathLike
        ``package://armtrack/<path>`` (a file inside the installed package), or a file
        path; ``~`` is expanded.
    base_dir : str or os.PathLike, optional
        Folder a relative path is relative to (a scenario file's folder); default the
        current directory.
    name : str
        Argument name used in error messages.

    Raises
    ------
    InputError
        For ``package://`` of another package (armtrack does not search ROS packages).
    """
    if not isinstance(text, (str, os.PathLike)):
        raise InputTypeError(f"{name}: must be a file path or {PACKAGE_PREFIX}..., got {type(text).__name__}")
    if isinstance(text, str) and text.startswith("package://"):
        if not text.startswith(PACKAGE_PREFIX):
            raise InputError(
                f"{name}: only {PACKAGE_PREFIX}... names a packaged file (armtrack does not search ROS packages), "
                f"got {text!r}; give the file's path instead"
            )
        return Path(str(files("armtrack").joinpath(*text[len(PACKAGE_PREFIX):].split("/"))))
    p = Path(text).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return p.resolve()


# ------------------------------------------------------------------- continuous, mimic
def _read_xml(p: Path) -> ET.Element | None:
    """The URDF's XML tree, or None if the file is not XML; refused if it has a DOCTYPE
    or entities (:func:`armtrack._files.read_xml`), before Pinocchio reads it."""
    try:
        return read_xml(p, "path", "URDF")
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return None


def _number(elem: ET.Element, key: str, default: float, p: Path, what: str) -> float:
    text = elem.get(key)
    if text is None:
        return default
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not np.isfinite(v):
        raise InputError(f"path: {what} {key}={text!r} must be a finite number in URDF '{p}'")
    return v


# ------------------------------------------------------------------ inertials, axes
#: Tolerance of the inertia check, relative to the link's largest principal moment: CAD
#: exports round their moments (a flat plate's ``izz = ixx + iyy`` printed to 4 digits).
_INERTIA_RTOL = 1e-3
#: An axis shorter than this cannot be normalized meaningfully (urdfdom leaves ``1e-200 0 0`` as is).
_AXIS_MIN_LENGTH = 1e-9
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _finite(text: str | None) -> float | None:
    """``float(text)`` if it is a finite number, else None."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) else None


def _check_inertials(root: ET.Element, p: Path) -> None:
    """Refuse a link whose ``<inertial>`` is not physical, before Pinocchio reads it.

    A mass must be a finite number ``>= 0`` (0, like no ``<inertial>``, is a massless link:
    a tool frame or ROS' ``world``; :func:`_check_moving_masses` then asks every chain
    joint to move some mass). The rotational inertia must be finite with principal moments
    ``>= 0`` and each at most the sum of the other two (triangle inequality), within
    :data:`_INERTIA_RTOL` of the largest moment; all six entries must be given. urdfdom
    only warns about a non-finite mass or a missing or non-finite moment and Pinocchio
    then loads the link as massless or as a point mass; a negative or impossible one it
    loads as given.
    """
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"path: link {link.get('name')!r}:"
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:  # urdfdom would warn and drop the <inertial>
            raise InputError(f"{where} <inertial> must hold <mass value=...> (0 for a massless link) in URDF '{p}'")
        text = mass.get("value")
        m = _finite(text)
        if m is None:
            raise InputError(f"{where} <mass> value={text!r} must be a finite number in URDF '{p}'")
        if m < 0:
            raise InputError(f"{where} <mass> value={text!r} must be >= 0 kg (0 for a massless link) in URDF '{p}'")
        inertia = inertial.find("inertia")
        if inertia is None:  # urdfdom would warn and load a point mass
            raise InputError(f"{where} <inertial> must hold <inertia ixx=... izz=...> (zeros for a point mass) in URDF '{p}'")
        missing = [key for key in _INERTIA_KEYS if inertia.get(key) is None]
        if missing:  # urdfdom would warn and load a point mass
            raise InputError(f"{where} <inertia> must give {', '.join(_INERTIA_KEYS)}; {', '.join(missing)} "
                             f"{'is' if len(missing) == 1 else 'are'} missing in URDF '{p}'")
        v = {}
        for key in _INERTIA_KEYS:
            v[key] = _finite(inertia.get(key))
            if v[key] is None:
                raise InputError(f"{where} <inertia> {key}={inertia.get(key)!r} must be a finite number in URDF '{p}'")
        tensor = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
        moments = np.linalg.eigvalsh(tensor)  # ascending
        tol = _INERTIA_RTOL * float(np.abs(moments).max())
        if moments[0] < -tol or moments[0] + moments[1] < moments[2] - tol:
            given = " ".join(f"{key}={inertia.get(key)!r}" for key in _INERTIA_KEYS)
            raise InputError(
                f"{where} <inertia> {given} is not a physical inertia: principal moments "
                f"({', '.join(f'{x:.6g}' for x in moments)}) kg·m² must be >= 0 with each at most the sum of "
                f"the other two, in URDF '{p}'"
            )


def _check_axes(root: ET.Element, p: Path) -> None:
    """Refuse a revolute, continuous or prismatic joint whose ``<axis xyz>`` is not three
    finite numbers or is (nearly) the zero vector. A nonzero axis of any length is
    normalized, as the URDF specification says and urdfdom does."""
    for j in root.findall("joint"):
        axis = j.find("axis")
        if j.get("type") not in ("revolute", "continuous", "prismatic") or axis is None or axis.get("xyz") is None:
            continue  # no <axis>: (1, 0, 0)
        text = axis.get("xyz")
        parts = [_finite(t) for t in text.split()]
        where = f"path: joint {j.get('name')!r}: <axis> xyz={text!r}"
        if len(parts) != 3 or any(x is None for x in parts):
            raise InputError(f"{where} must be three finite numbers in URDF '{p}'")
        length = float(np.linalg.norm(parts))
        if not length >= _AXIS_MIN_LENGTH:
            raise InputError(
                f"{where} must be a nonzero vector (its length is {length:.3g}; it is normalized to 1) in URDF '{p}'"
            )


def _check_moving_masses(full: pin.Model, reduced: pin.Model, chain: list[int], p: Path) -> None:
    """Refuse a chain joint that moves no mass at all: nothing in its subtree (its child
    link, the links fixed to it, the locked joints' bodies and the joints beyond it, as
    Pinocchio merges them) has any. A massless link between two joints is fine (a gimbal's
    middle link): the joints beyond carry the mass the first one moves."""
    for k in range(1, reduced.njoints):
        mass = sum(float(reduced.inertias[i].mass) for i in reduced.subtrees[k])
        if not mass > 0.0:
            j = chain[k - 1]
            raise InputError(
                f"path: link {_child_link(full, j)!r} (moved by joint {full.names[j]!r}): mass must be > 0 kg, "
                f"got {mass:.6g} (with every link it moves); give it an <inertial> "
                f"with <mass value> > 0 in URDF '{p}'"
            )


def _mimics(root: ET.Element, p: Path) -> dict[str, tuple[str, float, float]]:
    """``follower -> (leader, multiplier, offset)`` from the ``<mimic>`` elements."""
    out = {}
    for j in root.findall("joint"):  # the robot's joints (not a <transmission>'s)
        m = j.find("mimic")
        if m is None or j.get("name") is None:
            continue
        name = j.get("name")
        leader = m.get("joint")
        if not leader:
            raise InputError(f"path: the <mimic> of joint {name!r} must name its leader joint (joint=...) in URDF '{p}'")
        what = f"the <mimic> of joint {name!r}:"
        out[name] = (leader, _number(m, "multiplier", 1.0, p, what), _number(m, "offset", 0.0, p, what))
    return out


def _continuous_as_revolute(root: ET.Element) -> tuple[str, list[str]]:
    """The URDF text with every ``continuous`` joint made ``revolute`` with an unbounded range.

    A ``<limit>`` is added where missing, with zero effort and velocity, so that the
    limit check names the joint and asks for its limits.
    """
    names = []
    for j in root.findall("joint"):
        if j.get("type") != "continuous":
            continue
        names.append(j.get("name"))
        j.set("type", "revolute")
        lim = j.find("limit")
        if lim is None:
            lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
        lim.set("lower", "-" + _UNBOUNDED)
        lim.set("upper", _UNBOUNDED)
    return ET.tostring(root, encoding="unicode"), names


# ------------------------------------------------------------------------ tree helpers
def _children(model: pin.Model) -> dict[int, list[int]]:
    ch: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        ch[model.parents[j]].append(j)
    return ch


def _ancestors(model: pin.Model, j: int) -> list[int]:
    """Joint ids from ``j``'s parent up to (excluding) the universe."""
    out = []
    j = model.parents[j]
    while j > 0:
        out.append(j)
        j = model.parents[j]
    return out


def _child_link(model: pin.Model, j: int) -> str:
    for f in model.frames:
        if f.parentJoint == j and f.type == pin.FrameType.BODY:
            return f.name
    return ""


def _gripper_word(text: str) -> str | None:
    t = text.lower()
    return next((w for w in GRIPPER_WORDS if w in t), None)


def _span(model: pin.Model, path: list[int]) -> str:
    names = [model.names[j] for j in path]
    return names[0] if len(names) == 1 else f"{names[0]}..{names[-1]}"


def _path_to(model: pin.Model, j: int) -> list[int]:
    """Joint ids from the base down to ``j`` (included)."""
    return list(reversed([j] + _ancestors(model, j)))


def _gripper_joints(model: pin.Model) -> dict[int, str]:
    """``joint id -> why it is a gripper joint`` (module doc, step 2).

    A joint is a gripper joint when its name holds a gripper word, when its child link's
    name does and no movable joint hangs below it (a finger or jaw; a joint carrying other
    joints, like SO-101's ``wrist_roll`` -> ``gripper_link``, carries the gripper and is an
    arm joint), or when it hangs below a gripper joint.
    """
    kids = _children(model)
    out: dict[int, str] = {}
    for j in range(1, model.njoints):  # parents come before children in Pinocchio's order
        parent = model.parents[j]
        link = _child_link(model, j)
        if parent in out:
            out[j] = f"below gripper joint {model.names[parent]!r}"
        elif (w := _gripper_word(model.names[j])) is not None:
            out[j] = f"gripper joint: its name holds {w!r}"
        elif not kids[j] and (w := _gripper_word(link)) is not None:
            out[j] = f"gripper joint: its link {link!r} holds {w!r} and carries no joint"
    return out


def _auto_chain(model: pin.Model, p: Path) -> tuple[list[int], dict[int, str]]:
    """The longest path of movable joints once gripper joints are set aside (module doc),
    and why each other joint is locked; a tie of different paths is refused."""
    kids = _children(model)
    why = _gripper_joints(model)
    arm = [j for j in range(1, model.njoints) if j not in why]
    leaves = [j for j in arm if not any(c in arm for c in kids[j])]
    if not leaves:
        raise InputError(f"path: must have movable arm joints, got only gripper joints in URDF '{p}'")
    paths = [_path_to(model, leaf) for leaf in leaves]  # a gripper joint's subtree is gripper: all arm
    longest = max(len(q) for q in paths)
    best = [q for q in paths if len(q) == longest]
    if len(best) > 1:
        spans = ", ".join(_span(model, q) for q in paths)
        first = ",".join(model.names[j] for j in best[0])
        raise InputError(
            f"path: must be a serial arm, got {len(leaves)} branches of movable joints in URDF '{p}' "
            f"({spans}), {len(best)} of them longest ({longest} joints); pick one chain with joints=[...] "
            f"(CLI: --joints {first}) or a tool frame on it"
        )
    chain = best[0]
    for j in arm:
        if j not in chain:
            why[j] = f"off the longest chain {_span(model, chain)}"
    return chain, why


def _tool_frame_id(model: pin.Model, name: str, p: Path) -> tuple[int | None, str | None]:
    """The frame named ``name`` (None if none), and a note when the name is shared.

    A URDF may give a joint and a link one name (Unitree Z1's ``gripperStator``); the
    link's (body) frame is the tool then; two links cannot share a name, so any other
    clash is refused naming the frames.
    """
    ids = [k for k, f in enumerate(model.frames) if f.name == name]
    if len(ids) <= 1:
        return (ids[0] if ids else None), None
    bodies = [k for k in ids if model.frames[k].type == pin.FrameType.BODY]
    kinds = " and ".join(("a link" if model.frames[k].type == pin.FrameType.BODY else "a joint") for k in ids)
    if len(bodies) != 1:
        raise InputError(f"tool_frame: {name!r} names {len(ids)} frames ({kinds}) in URDF '{p}'; rename one")
    return bodies[0], f"tool frame {name!r} names both a joint and a link of URDF '{p.name}': the link's frame is used"


def _named_chain(model: pin.Model, joints, p: Path) -> list[int]:
    if isinstance(joints, str) or not all(isinstance(j, str) for j in joints):
        raise InputTypeError(f"joints: must be a list of joint names, got {joints!r}")
    joints = list(joints)
    if not joints:
        raise InputError("joints: must name at least one joint, got []")
    ids = []
    for k, name in enumerate(joints):
        if not model.existJointName(name):
            movable = ", ".join(model.names[1:])
            raise InputError(f"joints[{k}]: must be a movable joint of URDF '{p}', got {name!r}; movable: {movable}")
        ids.append(model.getJointId(name))
    if len(set(ids)) != len(ids):
        raise InputError(f"joints: must not repeat a joint, got {joints!r}")
    for k in range(1, len(ids)):
        anc = _ancestors(model, ids[k])
        nearest = next((a for a in anc if a in ids), None)
        if nearest != ids[k - 1]:
            raise InputError(
                f"joints[{k}]: must be the next joint after {joints[k - 1]!r} on one chain from base to tip, "
                f"got {joints[k]!r}"
                + (f" (its nearest chain joint above is {model.names[nearest]!r})" if nearest is not None else "")
            )
    if any(a in ids for a in _ancestors(model, ids[0])):
        raise InputError(f"joints[0]: must be the chain joint nearest the base, got {joints[0]!r}")
    return ids


def _lock_value(model: pin.Model, j: int, given, p: Path) -> np.ndarray:
    """Configuration (nq entries) of a locked joint: ``given`` or neutral (mid-range if 0 is outside)."""
    jm = model.joints[j]
    lo = np.asarray(model.lowerPositionLimit)[jm.idx_q : jm.idx_q + jm.nq]
    hi = np.asarray(model.upperPositionLimit)[jm.idx_q : jm.idx_q + jm.nq]
    neutral = np.asarray(pin.neutral(model))[jm.idx_q : jm.idx_q + jm.nq].copy()
    name = model.names[j]
    if given is None:
        if jm.nq == 1 and not lo[0] <= neutral[0] <= hi[0]:
            neutral[0] = 0.5 * (lo[0] + hi[0])
        return neutral
    if jm.shortname() not in _ONE_DOF:
        raise InputError(
            f"locked[{name!r}]: must be omitted: {name!r} is {_kind_words(jm)}, which is locked at its neutral pose; got {given!r}"
        )
    if isinstance(given, (bool, str)) or not isinstance(given, (int, float, np.floating, np.integer)):
        raise InputTypeError(f"locked[{name!r}]: must be a number, got {given!r}")
    v = float(given)
    if not np.isfinite(v) or not lo[0] <= v <= hi[0]:
        raise InputError(f"locked[{name!r}]: must be within the joint limits [{lo[0]:.6g}, {hi[0]:.6g}], got {v!r}")
    return np.array([v])


def _lock_mimics(model: pin.Model, mimics, chain_names, locked, q_ref: np.ndarray, p: Path) -> None:
    """Set ``q_ref`` of every locked mimic joint to ``multiplier · q_leader + offset``.

    The leader's locked value is used (itself a mimic's, resolved first). A mimic whose
    leader is in the chain would have to move with it; it is refused unless ``locked``
    gives its value (the user then freezes it knowingly).
    """
    done: set[str] = set()

    def resolve(name: str, path: tuple[str, ...]) -> None:
        if name in done or name not in mimics or name in chain_names:
            return
        leader, mult, off = mimics[name]
        if name in path:
            raise InputError(f"path: mimic joints must not form a loop, got {' -> '.join(path + (name,))} in URDF '{p}'")
        if not model.existJointName(leader) or model.joints[model.getJointId(leader)].nq != 1:
            raise InputError(f"path: joint {name!r} mimics {leader!r}, which is not a movable 1-DoF joint of URDF '{p}'")
        if leader in chain_names:
            if name in locked:
                done.add(name)
                return
            raise InputError(
                f"joints: {name!r} mimics {leader!r} (q = {mult:g}·q_{leader} + {off:g}), which is in the chain, and "
                f"armtrack does not model coupled joints; freeze {name!r} with locked={{{name!r}: value}} "
                f"or choose joints={[n for n in chain_names if n != leader]!r}, without {leader!r}"
            )
        resolve(leader, path + (name,))
        value = mult * q_ref[model.joints[model.getJointId(leader)].idx_q] + off
        if name in locked and abs(float(locked[name]) - value) > 1e-12 * max(1.0, abs(value)):
            raise InputError(
                f"locked[{name!r}]: must be {value:.6g} = {mult:g}·{leader} + {off:g} ({name!r} mimics {leader!r}), "
                f"got {locked[name]!r}; lock {leader!r} instead"
            )
        q_ref[model.joints[model.getJointId(name)].idx_q] = value
        done.add(name)

    for name in mimics:
        if model.existJointName(name):
            resolve(name, ())


# --------------------------------------------------------------------------- frames
def _frame_depth(model: pin.Model, fid: int) -> int:
    """Number of frames between ``fid`` and its parent joint's own frame."""
    depth = 0
    f = model.frames[fid]
    while f.type != pin.FrameType.JOINT and f.parentFrame != fid and depth < len(model.frames):
        fid = f.parentFrame
        f = model.frames[fid]
        depth += 1
    return depth


def _tool_rank(name: str) -> int:
    tokens = [t for t in re.split(r"[^a-z0-9]+", name.lower()) if t]
    joined = name.lower().replace("-", "_")
    for rank, words in enumerate(TOOL_NAME_RANKS):
        for w in words:
            if w.endswith("*"):
                if any(t.startswith(w[:-1]) for t in tokens):
                    return rank
            elif w in tokens or ("_" in w and w in joined):
                return rank
    return len(TOOL_NAME_RANKS)


def default_tool_frame(model: pin.Model, tip_joint: int) -> str:
    """The default tool frame: a link on ``tip_joint`` chosen by name rank, then depth.

    Parameters
    ----------
    model : pinocchio.Model
        The *full* model (before locking), so that links below locked joints (fingers)
        are not candidates.
    tip_joint : int
        Id of the last chain joint in ``model``.

    Returns
    -------
    str
        Link name (see :data:`TOOL_NAME_RANKS`; ties go to the link farthest from the
        joint, then to the later one in the file).
    """
    best = None
    for fid, f in enumerate(model.frames):
        if f.parentJoint != tip_joint or f.type != pin.FrameType.BODY:
            continue
        key = (-_tool_rank(f.name), _frame_depth(model, fid), fid)
        if best is None or key > best[0]:
            best = (key, f.name)
    if best is None:  # a joint always carries its child link's frame; keep the joint frame otherwise
        return model.names[tip_joint]
    return best[1]


def _base_frame(model: pin.Model) -> str:
    """The root link, or the link a placeholder root carries through one fixed identity joint."""
    if len(model.frames) < 2 or model.frames[1].type != pin.FrameType.BODY:
        return "universe"
    fid = 1
    while True:
        kids = [k for k, f in enumerate(model.frames) if f.parentFrame == fid and k != fid]
        if len(kids) != 1:
            return model.frames[fid].name
        j = model.frames[kids[0]]
        if j.type != pin.FrameType.FIXED_JOINT or not j.placement.isIdentity(1e-12):
            return model.frames[fid].name
        body = [k for k, f in enumerate(model.frames) if f.parentFrame == kids[0] and f.type == pin.FrameType.BODY]
        if len(body) != 1:
            return model.frames[fid].name
        fid = body[0]


# ----------------------------------------------------------------------------- loader
def from_urdf(path, tool_frame: str | None = None, joints=None, locked=None, *, limits=None, limits_file=None,
              name: str | None = None, payload_mass_kg: float = 0.0) -> Robot:
    """Build a :class:`Robot` from a URDF file (module doc: chain, locking, limits, tool).

    Parameters
    ----------
    path : str or os.PathLike
        URDF file, or ``package://armtrack/...`` (:func:`urdf_path`). Meshes are never loaded.
    tool_frame : str, optional
        Name of the tool frame (any link or fixed-joint frame carried by the last chain
        joint). Default: :func:`default_tool_frame`.
    joints : sequence of str, optional
        Actuated chain, joint names from base to tip. Default: every movable joint except
        gripper joints, which must form one serial chain.
    locked : dict, optional
        ``joint name -> position`` [rad or m] for joints outside the chain; joints not
        listed are locked at neutral (0, or the middle of their range if 0 is outside),
        mimic joints at ``multiplier · q_leader + offset``.
    limits : dict, optional
        ``joint name -> {lower, upper, velocity, effort, acceleration, jerk}`` overriding
        the URDF limits of chain joints (any subset of the keys; acceleration [rad/s²] and
        jerk [rad/s³], which a URDF cannot hold, become :attr:`Robot.acceleration_limit`
        and :attr:`Robot.jerk_limit`).
    limits_file : str or os.PathLike, optional
        MoveIt's ``joint_limits.yaml`` (:func:`armtrack.robots.limits_file.read_joint_limits`):
        its velocity, acceleration, jerk and position limits of the chain joints replace
        the URDF's (joints it lists that are locked are ignored; one the URDF lacks is an
        error); ``limits=`` overrides it in turn. :attr:`Robot.limit_origins` says where
        each limit came from.
    name : str, optional
        Robot name; default the URDF file name (e.g. ``"panda.urdf"``), so that outputs
        never confuse it with a built-in robot.
    payload_mass_kg : float
        Tool-point payload [kg], default 0.

    Returns
    -------
    Robot
        Fixed base, gravity ``(0, 0, −9.81)`` m/s² in the base frame; ``source`` gives the
        absolute file path, the chain, the tool and the locked joints; ``base_frame`` the
        frame poses are expressed in.

    Raises
    ------
    InputError
        Missing/unparsable file; a floating base or several branches without ``joints=``;
        unknown joint or frame names; a chain joint that is floating or planar; a mimic
        joint in the chain, or outside it with its leader in the chain and no ``locked=``
        value; zero or missing limits (naming the joint); a link's negative, non-finite or
        missing mass or impossible inertia tensor, a chain joint moving no mass, or a zero
        joint axis (naming the link or joint and the value).
    """
    p, mimics, continuous, full = _read_model(path)
    notes: list[str] = []
    chain, why, tool_fid = _choose_chain(full, joints, tool_frame, p, mimics, notes)
    chain_names = [full.names[j] for j in chain]
    locked, lock_ids, q_ref, reduced = _reduce(full, chain, chain_names, locked, mimics, p)
    _check_moving_masses(full, reduced, chain, p)
    limits, origins = _set_limits(full, reduced, chain_names, continuous, limits, limits_file, p)
    tool_name, tool = _tool(full, reduced, chain, chain_names, tool_frame, tool_fid, p)
    reduced.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    reduced.name = full.name
    base = _base_frame(full)
    lock_text = _lock_notes(full, lock_ids, q_ref, why, mimics, locked, notes)
    source = (
        f"URDF {p.resolve()} (robot {full.name!r}; chain {chain_names[0]}..{chain_names[-1]}; tool {tool_name}; "
        f"base frame {base}" + (f"; locked {lock_text}" if lock_text else "") + ")"
    )
    acc, jerk, limits_source = _rates(p, limits, chain_names, limits_file, origins)
    return robot_from_model(
        name or p.name, reduced, tool, source, payload_mass_kg, base_frame=base, tool_frame=tool_name,
        acceleration_limit=acc, jerk_limit=jerk, limits_source=limits_source, notes=tuple(notes),
        limit_origins={key: tuple(v) for key, v in origins.items()},
        urdf=UrdfText(p.read_text(encoding="utf-8"), str(p.resolve().parent)),
    )


# ------------------------------------------------------------------------ from_urdf's steps
def _read_model(path):
    """The URDF's path, mimic joints, continuous joints and its full Pinocchio model (the
    continuous joints unbounded)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputTypeError(f"path: must be a file path, got {type(path).__name__}")
    p = urdf_path(path, name="path") if isinstance(path, str) and path.startswith("package://") else Path(path)
    if not p.is_file():
        raise InputError(f"path: URDF {missing_file(p)}")
    root = _read_xml(p)
    if root is None:  # not XML: Pinocchio's parser says why, in its words
        _parse(p)
        raise InputError(f"path: cannot parse URDF '{p}': not an XML file")
    _check_inertials(root, p)
    _check_axes(root, p)
    mimics = _mimics(root, p)
    text, continuous = _continuous_as_revolute(root)
    model = _parse(p, text) if continuous else _parse(p)
    if continuous:
        for jname in continuous:
            if model.existJointName(jname):
                k = model.joints[model.getJointId(jname)].idx_q
                model.lowerPositionLimit[k], model.upperPositionLimit[k] = -np.inf, np.inf
    if model.nv == 0:
        raise InputError(f"path: URDF '{p}' has no movable joints")
    return p, mimics, continuous, model


def _choose_chain(model, joints, tool_frame, p: Path, mimics, notes: list):
    """The actuated chain (``joints=``, the path to ``tool_frame``, or the one serial chain):
    ``(joint ids, {other joint id: why it is locked}, tool frame id or None)``."""
    floating = [j for j in range(1, model.njoints) if model.joints[j].shortname() in _FLOATING]
    tool_fid = None
    if tool_frame is not None:
        if not isinstance(tool_frame, str):
            raise InputTypeError(f"tool_frame: must be a frame name, got {tool_frame!r}")
        tool_fid, note = _tool_frame_id(model, tool_frame, p)
        notes += [note] if note else []
    if joints is None and floating:
        f = floating[0]
        raise InputError(
            f"path: must be a fixed-base arm, got a floating base (joint {model.names[f]!r}, "
            f"{_kind_words(model.joints[f])}) in URDF '{p}'; pick one chain with joints=[...] to fix the base"
        )
    if joints is not None:
        chain = _named_chain(model, joints, p)
        why = {j: "not in joints=[...]" for j in range(1, model.njoints) if j not in chain}
    elif tool_fid is not None:  # the joints from the base to the tool frame; names lock none of them
        carrier = model.frames[tool_fid].parentJoint
        if carrier == 0:
            raise InputError(f"tool_frame: must be carried by a movable joint, got {tool_frame!r}, fixed to the base of URDF '{p}'")
        chain = _path_to(model, carrier)
        why = {j: f"off the path from the base to tool frame {tool_frame!r}" for j in range(1, model.njoints) if j not in chain}
    else:
        chain, why = _auto_chain(model, p)
    for k, j in enumerate(chain):
        if model.joints[j].shortname() not in _ONE_DOF:
            raise InputError(
                f"joints[{k}]: must be a revolute, continuous or prismatic joint, got {model.names[j]!r}, "
                f"{_kind_words(model.joints[j])}; leave it out of joints=[...] (it is then locked at its neutral pose)"
            )
    chain_names = [model.names[j] for j in chain]
    for k, jname in enumerate(chain_names):
        if jname in mimics:
            leader, mult, off = mimics[jname]
            raise InputError(
                f"joints[{k}]: {jname!r} mimics {leader!r} (q = {mult:g}·q_{leader} + {off:g}); armtrack does not "
                f"model coupled joints, so it cannot be in the chain: choose joints={[n for n in chain_names if n != jname]!r}, "
                f"without it, and it is locked"
            )
    return chain, why, tool_fid


def _reduce(model, chain, chain_names, locked, mimics, p: Path):
    """Lock every joint off the chain (``locked=``, mimic rules, else neutral): ``(locked,
    locked joint ids, the full model's configuration, the reduced model)``."""
    locked = {} if locked is None else locked
    if not isinstance(locked, dict):
        raise InputTypeError(f"locked: must be a table joint name -> position, got {locked!r}")
    for jname in locked:
        if not isinstance(jname, str) or not model.existJointName(jname) or jname == "universe":
            raise InputError(f"locked: must name joints of URDF '{p}', got {jname!r}")
        if jname in chain_names:
            raise InputError(f"locked: must not name a chain joint, got {jname!r}")
    lock_ids = [j for j in range(1, model.njoints) if j not in chain]
    q_ref = np.array(pin.neutral(model))
    for j in lock_ids:
        jm = model.joints[j]
        q_ref[jm.idx_q : jm.idx_q + jm.nq] = _lock_value(model, j, locked.get(model.names[j]), p)
    _lock_mimics(model, mimics, chain_names, locked, q_ref, p)
    reduced = pin.buildReducedModel(model, lock_ids, q_ref) if lock_ids else pin.Model(model)
    for k in range(1, reduced.njoints):  # serial by construction; guard Pinocchio's ordering
        if reduced.parents[k] != k - 1:
            raise InputError(f"joints: must form one serial chain, got {reduced.names[k]!r} branching off")
    return locked, lock_ids, q_ref, reduced


def _set_limits(full, reduced, chain_names, continuous, limits, limits_file, p: Path):
    """The chain's limits (URDF, limits file, ``limits=``) checked and set on ``reduced``:
    ``(the merged limits=, {key: origin per joint})``."""
    kinds = ["prismatic" if reduced.joints[k].shortname().startswith("JointModelP") else "revolute" for k in range(1, reduced.njoints)]
    limits, origins = _merge_limits(full, chain_names, continuous, limits, limits_file, p)
    lo, hi, vel, eff = _apply_limits(reduced, limits, chain_names)
    _check_limits(p, chain_names, kinds, lo, hi, vel, eff, continuous)
    reduced.lowerPositionLimit, reduced.upperPositionLimit = lo, hi
    reduced.upperVelocityLimit, reduced.upperEffortLimit = vel, eff
    return limits, origins


def _tool(full, reduced, chain, chain_names, tool_frame, tool_fid, p: Path):
    """The tool frame's name and its placement on the last chain joint."""
    tip = reduced.njoints - 1
    if tool_frame is None:
        tool_name = default_tool_frame(full, chain[-1])
        tool_type = pin.FrameType.BODY if full.existFrame(tool_name, pin.FrameType.BODY) else None
    else:
        tool_name = tool_frame
        tool_type = None if tool_fid is None else full.frames[tool_fid].type
    if tool_fid is None and tool_frame is not None or not reduced.existFrame(tool_name):
        links = [f.name for f in reduced.frames if f.parentJoint == tip and f.type == pin.FrameType.BODY]
        raise InputError(
            f"tool_frame: must be a frame of URDF '{p}' on joint {chain_names[-1]!r}, got {tool_name!r}; "
            f"links there: {', '.join(links)}"
        )
    frame = reduced.frames[reduced.getFrameId(tool_name, tool_type) if tool_type is not None else reduced.getFrameId(tool_name)]
    if frame.parentJoint != tip:
        on = reduced.names[frame.parentJoint] if frame.parentJoint else "the base"
        raise InputError(
            f"tool_frame: must be carried by the last chain joint {chain_names[-1]!r}, got {tool_name!r} (on {on})"
        )
    return tool_name, pin.SE3(frame.placement)


def _lock_notes(full, lock_ids, q_ref, why, mimics, locked, notes: list) -> str:
    """Append one note per locked joint (where and why) to ``notes``; return the locked
    joints as the source text lists them."""
    lock_text = ", ".join(
        f"{full.names[j]}={q_ref[full.joints[j].idx_q]:.6g}" if full.joints[j].nq == 1 else f"{full.names[j]}=neutral"
        for j in lock_ids
    )
    for j in lock_ids:  # one line per locked joint: where and why
        name_j = full.names[j]
        value = f"{q_ref[full.joints[j].idx_q]:.6g}" if full.joints[j].nq == 1 else "its neutral pose"
        reason = why.get(j, "")
        if name_j in mimics:
            reason += f"; mimics {mimics[name_j][0]!r}"
        if name_j in locked:
            reason += "; value from locked="
        notes.append(f"joint {name_j!r} locked at {value}: {reason}")
    return lock_text


def _rates(p: Path, limits, chain_names, limits_file, origins):
    """The acceleration and jerk limits (a URDF holds none) and the limits' source text;
    marks the published ones in ``origins``."""
    acc, jerk, limits_source = _rate_limits(p, limits, chain_names,
                                            "limits=" if limits_file is None else f"limits file {Path(limits_file).name}")
    for key, values in (("acceleration", acc), ("jerk", jerk)):
        for k in range(len(chain_names)):
            if origins[key][k] == "none" and values is not None and np.isfinite(values[k]):
                origins[key][k] = "published"
    if limits_file is not None and "limits file" not in limits_source:
        limits_source += f"; velocity or position limits from limits file {Path(limits_file).name}"
    return acc, jerk, limits_source
