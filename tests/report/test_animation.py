"""Animation pages without a browser: frames, kinematics, sizes, URDF solids, inputs."""

import base64
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from armtrack import robots
from armtrack.errors import InputError
from armtrack.report import animate_files, animation
from armtrack.report.plotly_page import plotly_js_count


def _decode(d):
    return np.frombuffer(base64.b64decode(d["bdata"]), "<" + d["dtype"])


def _motion(robot, duration_s=22.0, dt=0.001):
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    w = np.linspace(0.3, 0.9, robot.dof)
    lo, hi = robot.position_lower, robot.position_upper
    mid = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
    q = mid + 0.4 * np.sin(np.outer(t, w))
    return t, q, q + 1e-3 * np.cos(np.outer(t, 2 * w))


def _trace(fig, name):
    return next(i for i, d in enumerate(fig["data"]) if d.get("name") == name)


def test_frames_are_logged_samples_at_a_steady_rate():
    t = np.arange(22001) * 0.001
    idx = animation.frame_indices(t)
    assert np.all(np.diff(idx) == 33)  # 1/30 s is 33.3 samples: every 33rd, none interpolated
    assert idx[0] == 0 and len(idx) == 667
    few = animation.frame_indices(t, max_frames=100)
    assert len(few) <= 100 and len(set(np.diff(few))) == 1


def test_frames_draw_the_model_fk_and_the_error_plot_is_decimated():
    robot = robots.load("puma560")
    t, q, q_ref = _motion(robot)
    fig = animation.animation_figure(robot, t, q, q_ref=q_ref)
    i_tool = _trace(fig, "tool point")
    for fr in fig["frames"]:
        k = int(np.searchsorted(t, float(fr["name"])))
        assert t[k] == float(fr["name"])
        d = fr["data"][fr["traces"].index(i_tool)]
        p = np.array([_decode(d[a])[0] for a in "xyz"])
        assert np.abs(p - robot.tool_position(q[k])).max() <= 1e-9
    err = [d for d in fig["data"] if d.get("name", "").startswith("|e")]
    assert len(err) == robot.dof
    for j, d in enumerate(err):
        y = _decode(d["y"])
        assert len(y) <= 5000
        assert y.max() == np.float32(np.abs(q - q_ref)[:, j].max())  # the envelope keeps the peak


def test_a_22_s_7_dof_page_is_small_and_holds_plotly_js_once(tmp_path):
    """The Panda is drawn with its meshes: its page may take 10 MB (without meshes, 6 MB)."""
    robot = robots.from_urdf(robots.panda_urdf_path())
    t, q, q_ref = _motion(robot)
    out = animation.animate(robot, t, q, tmp_path / "panda.html", q_ref=q_ref,
                            events=[{"time_s": 4.0, "kind": "payload_mass_kg", "value": 0.5}])
    assert out.stat().st_size <= 10e6
    six = animation.animate(robots.load("ur5"), *_motion(robots.load("ur5"))[:2], tmp_path / "ur5.html")
    assert six.stat().st_size <= 6e6
    assert plotly_js_count(out.read_text(encoding="utf-8")) == 1


def test_planar2_is_drawn_in_its_plane_and_ur5_in_3d():
    p2, ur5 = robots.load("planar2"), robots.load("ur5")
    fig2 = animation.animation_figure(p2, *_motion(p2, 2.0)[:2])
    assert {d["type"] for d in fig2["data"]} == {"scatter"}
    assert fig2["layout"]["xaxis"]["title"]["text"] == "y [m]"
    fig6 = animation.animation_figure(ur5, *_motion(ur5, 2.0)[:2])
    assert "scatter3d" in {d["type"] for d in fig6["data"]}


URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base_link"><visual><geometry><box size="0.2 0.2 0.1"/></geometry></visual></link>
  <link name="link1">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
    <visual><geometry><mesh filename="package://none/link1.stl"/></geometry></visual>
  </link>
  <link name="link2">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.2 0 0"/><geometry><sphere radius="0.04"/></geometry></visual>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link2"/><child link="tool"/><origin xyz="0.4 0 0"/></joint>
</robot>
"""


def test_urdf_primitives_ride_on_their_links(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    robot = robots.from_urdf(path)
    vis = animation.urdf_visuals(robot, path)
    assert [(v.link, v.shape) for v in vis] == [("base_link", "box"), ("link1", "cylinder"), ("link2", "sphere")]
    # q1 = 90°, q2 = -90°: link 1 points along +y, link 2 along +x from (0, 0.5, 0.1)
    q = np.array([[math.pi / 2, -math.pi / 2]])
    pts, tool, verts, _ = animation._arm_kinematics(robot, q, vis)
    sizes = [len(animation._unit_solid(v)[0]) for v in vis]
    box, cyl, sph = np.split(verts[0], np.cumsum(sizes)[:-1])
    assert np.allclose(box.mean(axis=0), [0, 0, 0], atol=1e-12)
    assert np.allclose(cyl.mean(axis=0), [0, 0.25, 0.1], atol=1e-12)  # the cylinder's centre, half-way up link 1
    assert np.ptp(cyl[:, 1]) == pytest.approx(0.5)  # its axis along the link (+y)
    assert np.allclose(sph.mean(axis=0), [0.2, 0.5, 0.1], atol=1e-12)
    assert np.allclose(tool[0], [0.4, 0.5, 0.1], atol=1e-12)
    fig = animation.animation_figure(robot, np.array([0.0, 0.1]), np.vstack([q, q]))
    assert any(d["type"] == "mesh3d" for d in fig["data"])  # default: the URDF the robot came from


def test_a_malformed_primitive_is_named(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(URDF.replace('size="0.2 0.2 0.1"', 'size="0.2 0.2"'))
    robot = robots.from_urdf(path)
    with pytest.raises(InputError, match=r"link 'base_link' visual 0 box size: must be 3 numbers, got '0.2 0.2'"):
        animation.urdf_visuals(robot, path)


def test_bad_inputs_are_named():
    robot = robots.load("ur5")
    with pytest.raises(InputError, match=r"q: must have shape \(3, 6\)"):
        animation.animation_figure(robot, [0.0, 0.1, 0.2], np.zeros((3, 5)))
    with pytest.raises(InputError, match=r"t\[2\]: must be increasing, got 0.1 after 0.2"):
        animation.animation_figure(robot, [0.0, 0.2, 0.1], np.zeros((3, 6)))
    with pytest.raises(InputError, match=r"labels: must hold one label per event \(1\), got 0"):
        animation.animation_figure(robot, [0.0, 0.1], np.zeros((2, 6)), labels=[],
                                   events=[{"time_s": 0.05, "kind": "payload_mass_kg", "value": 1.0}])


def test_a_run_folder_reads_back_exactly(tmp_path):
    from armtrack.scenario import builtin_scenario_path, load_scenario
    from armtrack.sim.result import SimResult

    sc = load_scenario(builtin_scenario_path("planar2_load_change"))
    t = np.arange(10001) * 0.001  # 10 s: the 17 s event has not fired
    q = np.column_stack([np.sin(t), np.cos(t)]) / 3
    z = np.zeros_like(q)
    res = SimResult(t=t, q=q, dq=z, q_ref=q + 1e-4, dq_ref=z, ddq_ref=z, tau=z, tau_command=z,
                    saturated=z.astype(bool), f_true=z, f_hat=np.full_like(q, np.nan))
    (tmp_path / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
    res.to_csv(tmp_path / "timeseries.csv")
    with pytest.raises(InputError, match=r"holds 10 s of its 22 s run .* the file is cut short"):
        animate_files.read_run_dir(tmp_path)
    _, t2, q2, qr2, events, labels = animate_files.read_run_dir(tmp_path, partial=True)
    assert np.array_equal(t2, t) and np.array_equal(q2, q) and np.array_equal(qr2, q + 1e-4)
    assert labels == ["payload 2→3 kg"] and events[0]["time_s"] == 5.0
    out = animate_files.animate_source(tmp_path, tmp_path / "run.html", partial=True)
    assert json.dumps("payload 2→3 kg")[1:-1] in out.read_text(encoding="utf-8")  # as the page's JSON writes it


def test_a_plan_needs_a_robot_and_shows_the_reference(tmp_path):
    from armtrack.planning import plan

    traj = plan([0.0, 1.0, 2.0], [[0, 0], [0.5, -0.3], [0.2, 0.4]], "quintic")
    traj.save(tmp_path / "plan.json")
    with pytest.raises(InputError, match="a plan does not name its robot"):
        animate_files.animate_source(tmp_path / "plan.json", tmp_path / "p.html")
    with pytest.raises(InputError, match="moves 2 joints, ur5 has 6"):
        animate_files.animate_source(tmp_path / "plan.json", tmp_path / "p.html", robot="ur5")
    out = animate_files.animate_source(tmp_path / "plan.json", tmp_path / "p.html", robot="planar2")
    assert '"name":"q1"' in out.read_text(encoding="utf-8")
    with pytest.raises(InputError, match="must be a run folder, a plan .json or a scenario .toml"):
        animate_files.animate_source(tmp_path / "p.html", tmp_path / "q.html")


def test_nothing_imports_plotly_until_a_page_is_written():
    code = ("import sys, armtrack.report.animation, armtrack.report.animate_files, armtrack.report.interactive, "
            "armtrack.report.series; assert 'plotly' not in sys.modules, 'plotly imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_report_animate_is_the_page_writer(tmp_path):
    import armtrack.report

    robot = robots.load("planar2")
    t, q, q_ref = _motion(robot, 1.0)
    out = armtrack.report.animate(robot, t, q, tmp_path / "a.html", q_ref=q_ref)
    assert out.is_file() and plotly_js_count(out.read_text(encoding="utf-8")) == 1


def test_the_rectangle_shows_every_plan_and_the_ideal_path():
    from armtrack.planning import plan

    robot = robots.load("ur5")
    corners = np.array([[0.4, -0.1, 0.3], [0.4, 0.1, 0.3], [0.4, 0.1, 0.5], [0.4, -0.1, 0.5]])
    q0 = robot.ik(corners[0])
    waypoints = [q0] + [robot.ik(c, q0=q0) for c in corners[1:]] + [q0]
    plans = {m: plan([0.0, 1.0, 2.0, 3.0, 4.0], waypoints, m) for m in ("cubic", "quintic", "bspline5")}
    fig = animation.rectangle_figure(robot, plans, corners, arm="quintic", dt_s=0.01)
    names = [d.get("name") for d in fig["data"]]
    assert {"quintic tool path (the arm's)", "ideal path", "cubic tool path", "bspline5 tool path"} <= set(names)
    ideal = fig["data"][names.index("ideal path")]
    assert np.array_equal(_decode(ideal["x"]), np.r_[corners[:, 0], corners[0, 0]])
    d = fig["data"][names.index("cubic tool path")]
    assert np.allclose(_decode(d["y"])[0], corners[0, 1], atol=1e-6)  # every plan starts at p1
    with pytest.raises(InputError, match="arm: must name one of the plans"):
        animation.rectangle_figure(robot, plans, corners, arm="nope")


def test_a_diverged_run_is_shown_up_to_its_last_finite_sample(tmp_path):
    from armtrack.sim.result import SimResult

    robot = robots.load("planar2")
    t, q, q_ref = _motion(robot, 1.0)
    q[700:] = np.nan
    z = np.zeros_like(q)
    res = SimResult(t=t, q=q, dq=z, q_ref=q_ref, dq_ref=z, ddq_ref=z, tau=z, tau_command=z,
                    saturated=z.astype(bool), f_true=z, f_hat=z, controller="pd", status="diverged", message="boom")
    out = animation.animate_result(robot, res, tmp_path / "d.html")
    text = out.read_text(encoding="utf-8")
    frame_times = [float(x) for x in re.findall(r'"name":"(\d\.\d+)"', text)]
    assert "[diverged]" in text and 0.66 <= max(frame_times) < 0.7  # frames every 33 ms, up to sample 699
    for single in (t[:1], t[:2]):  # the shortest logs still make a page
        fig = animation.animation_figure(robot, single, q_ref[:len(single)], q_ref=q_ref[:len(single)])
        assert len(fig["frames"]) == 1  # 1 ms apart: one frame at 30 per second


def test_the_tool_frame_axes_ride_on_the_tool():
    robot = robots.load("panda")
    t, q, _ = _motion(robot, duration_s=1.0)
    fig = animation.animation_figure(robot, t, q)
    names = [d.get("name") for d in fig["data"]]
    axes = [names.index(f"tool {a}") for a in "xyz"]
    frame = fig["frames"][3]
    k = int(np.searchsorted(t, float(frame["name"])))
    data = robot.model.createData()
    import pinocchio as pin

    pin.framesForwardKinematics(robot.model, data, q[k])
    M = data.oMf[robot.model.getFrameId("armtrack_tool")]
    for a, trace in enumerate(axes):
        seg = frame["data"][frame["traces"].index(trace)]
        p = np.column_stack([_decode(seg[c]) for c in "xyz"])
        assert np.allclose(p[0], M.translation, atol=1e-12)
        d = p[1] - p[0]
        assert np.allclose(d / np.linalg.norm(d), M.rotation[:, a], atol=1e-12)
