"""Self-collision checks from the URDF's <collision> geometry (robots/collision.py): which
link pairs are checked, the first contact of a path that folds the arm onto its base, an
SRDF's disable_collisions, locked links riding on the chain, and robots without geometry."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from armtrack import robots
from armtrack.errors import InputError
from armtrack.planning import plan
from armtrack.robots.collision import NOT_CHECKED, CollisionModel, SelfCollisionError, check_self_collision

FIX = Path(__file__).resolve().parent / "fixtures"
FOLDING = FIX / "folding" / "folding_arm.urdf"
FOLD = np.array([[0.0, 0.0, 0.0], [0.0, 0.6, 0.3], [0.0, 1.5, 0.2]])  # link3 swings down into the base
SAFE = np.array([[0.0, 0.0, 0.0], [0.5, -0.5, 0.5], [1.0, 0.3, -0.4]])


def _samples(traj, dt=1e-3):
    s = traj.sample(dt)
    return s.q, s.t


def test_adjacent_and_rigid_pairs_are_left_out():
    cm = CollisionModel(robots.from_urdf(FOLDING))
    assert cm.checked
    # base-link1, link1-link2, link2-link3 are joined by a joint; link3-tool_link are one rigid body
    assert cm.excluded == {"rigid": 1, "adjacent": 3, "home": 0, "srdf": 0}
    assert cm.pairs == (("base_link", "link2"), ("base_link", "link3"), ("base_link", "tool_link"),
                        ("link1", "link3"), ("link1", "tool_link"), ("link2", "tool_link"))
    assert cm.summary() == "6 link pairs checked (1 rigid, 3 adjacent left out)"


def test_a_folding_plan_is_refused_at_its_first_contact():
    robot = robots.from_urdf(FOLDING)
    Q, t = _samples(plan(None, FOLD, "bspline5", max_velocity=np.ones(3)))
    with pytest.raises(SelfCollisionError, match=r"links base_link and link3 touch at t = [0-9.]+ s") as info:
        check_self_collision(robot, Q, t, hint="do something")
    c = info.value.contact
    assert str(info.value).endswith("; do something")
    assert t[c.sample] == c.time_s and 0 < c.sample < len(t) - 1
    # the contact is real and the first: coal sees the two shapes touch there, and apart one sample before
    cm = CollisionModel(robot)
    assert ("base_link", "link3") in cm.pairs
    assert cm.first_contact(Q[c.sample:c.sample + 1], t[c.sample:c.sample + 1]) is not None
    assert cm.first_contact(Q[:c.sample], t[:c.sample]) is None


def test_a_plan_clear_of_itself_passes():
    robot = robots.from_urdf(FOLDING)
    Q, t = _samples(plan(None, SAFE, "bspline5", max_velocity=np.ones(3)))
    assert check_self_collision(robot, Q, t).first_contact(Q, t) is None


def test_srdf_disable_collisions_leaves_the_pair_out(tmp_path):
    srdf = tmp_path / "arm.srdf"
    srdf.write_text('<robot name="folding_arm"><disable_collisions link1="link3" link2="base_link" reason="Never"/></robot>')
    robot = robots.from_urdf(FOLDING)
    Q, t = _samples(plan(None, FOLD, "bspline5", max_velocity=np.ones(3)))
    first = CollisionModel(robot).first_contact(Q, t)
    cm = CollisionModel(robot, srdf=srdf)
    assert cm.excluded["srdf"] == 1 and ("base_link", "link3") not in cm.pairs and len(cm.pairs) == 5
    later = cm.first_contact(Q, t)  # link2 reaches the base later on the same path
    assert (first.link_a, first.link_b) == ("base_link", "link3")
    assert (later.link_a, later.link_b) == ("base_link", "link2") and later.time_s > first.time_s
    bad = tmp_path / "bad.srdf"
    bad.write_text('<!DOCTYPE robot [<!ENTITY a "b">]><robot name="x">&a;</robot>')
    with pytest.raises(InputError, match="srdf: SRDF .* has <!DOCTYPE robot> declaring the entity a; armtrack reads no DTD"):
        CollisionModel(robot, srdf=bad)
    with pytest.raises(InputError, match="srdf: SRDF .*missing.srdf"):
        CollisionModel(robot, srdf=tmp_path / "missing.srdf")


def test_pairs_touching_at_home_are_left_out(tmp_path):
    text = FOLDING.read_text().replace('<sphere radius="0.03"/>', '<sphere radius="0.58"/>')
    p = tmp_path / "big_tool.urdf"
    p.write_text(text)
    cm = CollisionModel(robots.from_urdf(p))
    # the big sphere on the tool touches the base, link1 and link2 at q = 0
    assert cm.excluded["home"] == 3
    assert not [pair for pair in cm.pairs if "tool_link" in pair]


def test_a_locked_link_rides_on_its_chain_joint():
    """joint3 locked at 1.2 rad: link3 moves with link2, and its shape with it (checked against
    Pinocchio's own reduced geometry)."""
    robot = robots.from_urdf(FOLDING, joints=["joint1", "joint2"], locked={"joint3": 1.2})
    cm = CollisionModel(robot)
    assert ("base_link", "link3") in cm.pairs and ("link2", "link3") not in cm.pairs  # now one rigid body
    c = cm.first_contact([[0.0, 0.5], [0.0, 0.9]], [0.0, 1.0])  # the bent link3 dips into the base
    assert (c.link_a, c.link_b, c.time_s) == ("base_link", "link3", 1.0)
    assert robots.from_urdf(FOLDING).model.nq == 3 and CollisionModel(robots.from_urdf(FOLDING)).first_contact(
        [[0.0, 0.9, 0.0]], [0.0]) is None  # straight, the same pose of joint2 is clear
    full = pin.buildModelFromUrdf(str(FOLDING))
    geom = pin.buildGeomFromUrdf(full, str(FOLDING), pin.GeometryType.COLLISION)
    red, (rgeom,) = pin.buildReducedModel(full, [geom], [full.getJointId("joint3")], np.array([0.0, 0.0, 1.2]))
    q = np.array([0.7, -0.9])
    d, gd = red.createData(), pin.GeometryData(rgeom)
    pin.updateGeometryPlacements(red, d, rgeom, gd, q)
    ours_d, ours_gd = cm._model.createData(), pin.GeometryData(cm._geom)
    pin.updateGeometryPlacements(cm._model, ours_d, cm._geom, ours_gd, q)
    for k, go in enumerate(cm._geom.geometryObjects):
        ref = rgeom.getGeometryId(go.name)
        assert np.allclose(ours_gd.oMg[k].homogeneous, gd.oMg[ref].homogeneous, atol=1e-12)


@pytest.mark.parametrize("robot", [robots.load("ur5"), robots.load("planar2"),
                                   robots.from_urdf(FIX / "ur5" / "ur5_robot.urdf")], ids=["ur5", "planar2", "ur5.urdf"])
def test_robots_without_collision_geometry_are_not_checked(robot):
    cm = CollisionModel(robot)
    assert not cm.checked and cm.summary() == NOT_CHECKED == "no collision geometry: not checked"
    assert cm.first_contact(np.ones((3, robot.dof)), [0.0, 1.0, 2.0]) is None  # even a folded arm


def test_the_shipped_panda_carries_its_collision_meshes():
    cm = CollisionModel(robots.load("panda"))
    assert cm.checked and cm.summary() == "40 link pairs checked (6 rigid, 7 adjacent, 2 home left out)"
    # the hand and both fingers ride on joint 7 with link7 (fingers locked): one rigid body
    assert ("panda_hand", "panda_link7") not in cm.pairs and ("panda_hand", "panda_link1") in cm.pairs


def test_a_panda_plan_folding_into_itself_is_refused():
    """The elbow folded shut (joint 4 at -3.0 rad) brings the hand onto link1, within every
    joint limit: the plan is refused at its first contact."""
    panda = robots.load("panda")
    home = CollisionModel(panda).home
    folded = np.array([0.0, 0.0, 0.0, -3.0, 0.0, 0.3, 0.0])
    Q, t = _samples(plan(None, np.array([home, folded]), "bspline5", max_velocity=panda.velocity_limit * 0.5))
    with pytest.raises(SelfCollisionError, match=r"links panda_hand and panda_link1 touch at t = ") as info:
        check_self_collision(panda, Q, t)
    assert 0 < info.value.contact.time_s < t[-1]


def test_the_shipped_example_scenarios_stay_clear_of_themselves():
    from armtrack.scenario import load_scenario

    checked = []
    for path in sorted((Path(__file__).resolve().parents[2] / "examples").glob("*_tracking.toml")):
        scenario = load_scenario(path)
        cm = CollisionModel(scenario.robot)
        s = scenario.reference.sample(1e-3)
        assert cm.first_contact(s.q, s.t) is None, path.name
        checked.append((path.name, cm.checked))
    assert ("panda_tracking.toml", True) in checked


def test_sample_shapes_are_checked():
    cm = CollisionModel(robots.from_urdf(FOLDING))
    with pytest.raises(InputError, match=r"q_samples: must have shape \(m, 3\)"):
        cm.first_contact(np.zeros((2, 2)), [0.0, 1.0])
    with pytest.raises(InputError, match=r"times_s: must have shape \(2,\)"):
        cm.first_contact(np.zeros((2, 3)), [0.0])
