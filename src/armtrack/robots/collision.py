"""Self-collision of joint paths from the URDF's ``<collision>`` geometry (docs/method.md §1).

The geometry is read by Pinocchio (``buildGeomFromUrdfString``; meshes through coal) on the
full URDF model, then carried onto the robot's chain: a shape on a locked link (a closed
gripper's finger) rides on the chain joint that carries that link. Every pair of links is
checked except

* the links of one rigid body (same chain joint: they never move relative to each other),
* *adjacent* links (parent and child of one URDF joint), which touch by design,
* pairs already in contact at the home pose (``q = 0``, or mid-range where 0 is outside
  the limits; :func:`armtrack.robots.ik.default_seed`), as MoveIt's setup assistant does,
* the ``<disable_collisions link1= link2=/>`` pairs of an SRDF, when one is given
  (``pinocchio.removeCollisionPairsFromXML``).

A mesh is checked as its convex hull (coal's ``buildConvexRepresentation``), which is
faster and conservative: a concave mesh can report a contact inside its hollow (collision
meshes are commonly convex, as the shipped Panda's are). Paths are checked at their
samples (a plan at its output rate): a contact shorter than one sample step can pass unseen. Static obstacles (a scene) are not modelled yet; they
would be shapes on the base (joint 0) paired with every link.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from armtrack.errors import InputError, LimitError

from .model import Robot
from .packages import resolve_uri

__all__ = ["CollisionModel", "Contact", "SelfCollisionError", "check_self_collision", "NOT_CHECKED"]

#: What a plan's report says when the robot has no collision geometry.
NOT_CHECKED = "no collision geometry: not checked"


class SelfCollisionError(LimitError):
    """A path drives the robot through itself.

    Attributes
    ----------
    fact : str
        The message without its hint (the two links and the time).
    contact : Contact
    """

    def __init__(self, fact: str, hint: str, contact: "Contact"):
        super().__init__(f"{fact}; {hint}" if hint else fact)
        self.fact, self.hint, self.contact = fact, hint, contact

    def __reduce__(self):  # picklable (process pools send errors back)
        return SelfCollisionError, (self.fact, self.hint, self.contact)


@dataclass(frozen=True)
class Contact:
    """The first sample of a path where two links touch."""

    link_a: str
    link_b: str
    time_s: float
    sample: int


def _urdf_links(root: ET.Element) -> tuple[set[frozenset], list[ET.Element]]:
    """The adjacent link pairs (parent, child of a joint) and the ``<link>`` elements."""
    adjacent = set()
    for j in root.findall("joint"):
        parent, child = j.find("parent"), j.find("child")
        if parent is not None and child is not None and parent.get("link") and child.get("link"):
            adjacent.add(frozenset((parent.get("link"), child.get("link"))))
    return adjacent, root.findall("link")


def _resolved_collision_xml(robot: Robot, root: ET.Element, links: list[ET.Element]) -> str:
    """The URDF with its collision mesh file names made absolute (``package://`` resolved)."""
    urdf = robot.urdf
    for link in links:
        for mesh in link.findall("collision/geometry/mesh"):
            uri = mesh.get("filename", "")
            path = resolve_uri(uri, urdf.base_dir, urdf.package_paths)
            if not path.is_file():
                raise InputError(f"urdf: the collision mesh of link {link.get('name')!r}, {uri!r}, is missing "
                                 f"(looked for {str(path)!r}); give its package with --package-path PKG=DIR")
            mesh.set("filename", str(path))
    return ET.tostring(root, encoding="unicode")


class CollisionModel:
    """A robot's self-collision checker (module doc: what is checked, what is left out).

    Parameters
    ----------
    robot : Robot
        A robot built from a URDF (:attr:`Robot.urdf`); a built-in robot has no geometry.
    srdf : str or os.PathLike, optional
        SRDF file whose ``<disable_collisions>`` pairs are not checked.

    Attributes
    ----------
    checked : bool
        False when the URDF has no ``<collision>`` geometry (nothing to check).
    pairs : tuple of (str, str)
        The link pairs checked.
    excluded : dict
        ``reason -> number of link pairs`` left out (``"rigid"``, ``"adjacent"``,
        ``"home"``, ``"srdf"``).
    home : numpy.ndarray
        The home pose whose contacts are left out.
    """

    def __init__(self, robot: Robot, *, srdf=None):
        from .ik import default_seed

        if not isinstance(robot, Robot):
            raise InputError(f"robot: must be a Robot, got {type(robot).__name__}")
        self.robot = robot
        self.home = default_seed(robot)
        self.excluded = {"rigid": 0, "adjacent": 0, "home": 0, "srdf": 0}
        self.pairs: tuple[tuple[str, str], ...] = ()
        self._model = robot.model
        self._geom = pin.GeometryModel()
        self.checked = False
        if robot.urdf is None:
            if srdf is not None:
                raise InputError(f"srdf: applies to URDF robots only, got {str(srdf)!r} with robot {robot.name!r}")
            return
        root = ET.fromstring(robot.urdf.xml)  # parsed (and checked) when the robot was loaded
        adjacent, links = _urdf_links(root)
        if not any(link.find("collision") is not None for link in links):
            if srdf is not None:
                raise InputError(f"srdf: robot {robot.name!r} has no collision geometry to filter, got {str(srdf)!r}")
            return
        xml = _resolved_collision_xml(robot, root, links)
        full = pin.buildModelFromXML(xml)
        try:
            geom_full = pin.buildGeomFromUrdfString(full, xml, pin.GeometryType.COLLISION)
        except (ValueError, RuntimeError) as exc:
            raise InputError(f"urdf: cannot read the collision geometry of robot {robot.name!r}: "
                             f"{str(exc).strip().splitlines()[0]}") from None
        self._geom = self._on_chain(full, geom_full)
        self._select_pairs(adjacent, srdf)
        self.checked = True

    # ------------------------------------------------------------------ building
    def _on_chain(self, full: pin.Model, geom_full: pin.GeometryModel) -> pin.GeometryModel:
        """``geom_full``'s shapes re-attached to the robot's (reduced) model, by link name."""
        model = self._model
        geom = pin.GeometryModel()
        for go in geom_full.geometryObjects:
            link = full.frames[go.parentFrame].name
            fid = model.getFrameId(link, pin.FrameType.BODY)
            if fid >= len(model.frames):  # the reduced model keeps every link; guard anyway
                raise InputError(f"urdf: link {link!r} of collision shape {go.name!r} is not in robot {self.robot.name!r}")
            frame = model.frames[fid]
            # shape placement in its link, then the link's placement on the chain joint
            in_link = full.frames[go.parentFrame].placement.inverse() * go.placement
            obj = pin.GeometryObject(go)
            obj.parentJoint, obj.parentFrame, obj.placement = frame.parentJoint, fid, frame.placement * in_link
            if isinstance(obj.geometry, coal.BVHModelBase):  # a mesh: checked as its convex hull (module doc)
                obj.geometry.buildConvexRepresentation(False)
                obj.geometry = obj.geometry.convex
            geom.addGeometryObject(obj)
        return geom

    def _link(self, gid: int) -> str:
        return self._model.frames[self._geom.geometryObjects[gid].parentFrame].name

    def _select_pairs(self, adjacent: set[frozenset], srdf) -> None:
        geom, objs = self._geom, self._geom.geometryObjects
        left_out = {"rigid": set(), "adjacent": set(), "home": set(), "srdf": set()}
        geom.removeAllCollisionPairs()  # addAllCollisionPairs would pair shapes of one body too
        for a in range(len(objs)):
            for b in range(a + 1, len(objs)):
                pair = frozenset((self._link(a), self._link(b)))
                if objs[a].parentJoint == objs[b].parentJoint:
                    left_out["rigid"].add(pair)
                elif pair in adjacent:
                    left_out["adjacent"].add(pair)
                else:
                    geom.addCollisionPair(pin.CollisionPair(a, b))
        if srdf is not None:
            before = self._link_pairs()
            pin.removeCollisionPairsFromXML(self._model, geom, _read_srdf(srdf), False)
            left_out["srdf"] = before - self._link_pairs()
        touching = {frozenset((self._link(a), self._link(b))) for a, b in self._contacts(self.home)}
        pairs = [(cp.first, cp.second) for cp in geom.collisionPairs]
        for a, b in pairs:  # a link pair touching at home is left out whole
            if frozenset((self._link(a), self._link(b))) in touching:
                geom.removeCollisionPair(pin.CollisionPair(a, b))
        left_out["home"] = touching
        left_out["rigid"] = {p for p in left_out["rigid"] if len(p) == 2}  # not a link with itself
        self.excluded = {why: len(pairs) for why, pairs in left_out.items()}
        self.pairs = tuple(sorted(tuple(sorted(p)) for p in self._link_pairs()))

    def _link_pairs(self) -> set[frozenset]:
        return {frozenset((self._link(cp.first), self._link(cp.second))) for cp in self._geom.collisionPairs}

    # ------------------------------------------------------------------ checking
    def _contacts(self, q) -> list[tuple[int, int]]:
        data, gdata = self._model.createData(), pin.GeometryData(self._geom)
        pin.computeCollisions(self._model, data, self._geom, gdata, np.asarray(q, dtype=float), False)
        return [(cp.first, cp.second) for k, cp in enumerate(self._geom.collisionPairs)
                if gdata.collisionResults[k].isCollision()]

    def first_contact(self, q_samples, times_s) -> Contact | None:
        """The first sample where two checked links touch, or None.

        Parameters
        ----------
        q_samples : array_like, shape (m, dof)
            Joint positions [rad or m] along the path.
        times_s : array_like, shape (m,)
            Their times [s].
        """
        Q = np.asarray(q_samples, dtype=float)
        t = np.asarray(times_s, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.robot.dof:
            raise InputError(f"q_samples: must have shape (m, {self.robot.dof}), got shape {Q.shape}")
        if t.shape != (Q.shape[0],):
            raise InputError(f"times_s: must have shape ({Q.shape[0]},), got shape {t.shape}")
        if not self.checked or not len(self._geom.collisionPairs):
            return None
        # the whole path in one call (pinocchio's batch API, one thread): a broad phase (AABB
        # tree) skips the pairs whose boxes are apart, and the batch stops at the first hit;
        # there every checked pair is tested again to name the two links
        pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(self._model, self._geom, 1)
        hit = np.flatnonzero(pin.computeCollisionsInParallel(1, pool, np.asfortranarray(Q.T), True, True))
        if not hit.size:
            return None
        k = int(hit[0])
        (a, b), *_ = self._contacts(Q[k])
        a, b = sorted((self._link(a), self._link(b)))
        return Contact(a, b, float(t[k]), k)

    def summary(self) -> str:
        """One line: what is checked and what is left out, or :data:`NOT_CHECKED`."""
        if not self.checked:
            return NOT_CHECKED
        ex = ", ".join(f"{n} {why}" for why, n in self.excluded.items() if n)
        return f"{len(self.pairs)} link pairs checked" + (f" ({ex} left out)" if ex else "")


def _read_srdf(srdf) -> str:
    """The SRDF's text, read as any XML armtrack reads (no DOCTYPE, no entities)."""
    from armtrack._files import missing_file, read_xml

    p = Path(srdf)
    if not p.is_file():
        raise InputError(f"srdf: SRDF {missing_file(p)}")
    try:
        root = read_xml(p, "srdf", "SRDF")
    except ET.ParseError as exc:
        raise InputError(f"srdf: cannot parse SRDF '{p}': {exc}") from None
    if root.tag != "robot":
        raise InputError(f"srdf: SRDF '{p}' must have a <robot> root element, got <{root.tag}>")
    return p.read_text(encoding="utf-8")


def check_self_collision(robot: Robot, q_samples, times_s, *, srdf=None, hint: str = "",
                         model: CollisionModel | None = None) -> CollisionModel:
    """Raise :class:`SelfCollisionError` at the first sample where the robot touches itself.

    Parameters
    ----------
    robot : Robot
    q_samples : array_like, shape (m, dof)
        Joint positions along the path [rad or m].
    times_s : array_like, shape (m,)
        Sample times [s].
    srdf : str or os.PathLike, optional
        SRDF whose ``<disable_collisions>`` pairs are left out.
    hint : str
        What helps, appended to the message.
    model : CollisionModel, optional
        A checker already built for ``robot`` (reused; ``srdf`` is then ignored).

    Returns
    -------
    CollisionModel
        The checker (its :meth:`~CollisionModel.summary` says what was checked, or
        :data:`NOT_CHECKED` when the robot has no collision geometry).
    """
    cm = CollisionModel(robot, srdf=srdf) if model is None else model
    contact = cm.first_contact(q_samples, times_s)
    if contact is not None:
        fact = (f"the plan collides with itself: links {contact.link_a} and {contact.link_b} touch at "
                f"t = {contact.time_s:.6g} s")
        raise SelfCollisionError(fact, hint, contact)
    return cm
