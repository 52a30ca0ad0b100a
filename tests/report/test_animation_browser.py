"""Animation pages in a real browser: Debian's Chromium, headless, through Playwright.

WebGL runs on SwiftShader (software GL), so the 3-D scene draws without a GPU. Every
network request other than the page's own file is blocked and recorded. Skips only where
Chromium is absent outside CI (CI=1 installs it and must run this).
"""

import io
from pathlib import Path

import numpy as np
import pytest

from armtrack import robots
from armtrack.report import animation
from armtrack.report.plotly_page import plotly_js_count

ARM_RGB = np.array([0xE0, 0x7B, 0x00])
FK_TOL_M = 1e-9



def _motion(robot, duration_s=22.0, dt=0.001, seed=0):
    """A smooth motion around the middle of the joint ranges, a reference 1e-3 rad off."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    lo, hi = robot.position_lower, robot.position_upper
    mid = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
    amp = np.minimum(0.6, 0.3 * np.where(np.isfinite(hi - lo), hi - lo, 2.0))
    w = rng.uniform(0.3, 0.9, robot.dof)
    q = mid + amp * np.sin(np.outer(t, w) + rng.uniform(0, 6, robot.dof))
    q_ref = q + 1e-3 * np.cos(np.outer(t, 3 * w))
    return t, q, q_ref


@pytest.fixture(scope="module")
def browser(tmp_path_factory, chromium):
    """The launched browser (``.ctx``) and how it was launched (``.chromium``)."""
    from types import SimpleNamespace

    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        ctx = chromium.launch(pw, tmp_path_factory.mktemp("profile"), viewport={"width": 1300, "height": 760})
        try:
            yield SimpleNamespace(ctx=ctx, chromium=chromium)
        finally:
            ctx.close()


def _open(browser, path: Path):
    """The page at ``path``, with every other request blocked; (page, errors, blocked)."""
    url = path.absolute().as_uri()
    errors, blocked = [], []

    def route(r):
        if r.request.url == url:
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    page = browser.ctx.new_page()
    page.route("**/*", route)
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" and not browser.chromium.is_noise(m.text)
            else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url, wait_until="domcontentloaded")  # then the figure itself, not the load event
    page.wait_for_function("document.querySelector('.plotly-graph-div') && "
                           "document.querySelector('.plotly-graph-div')._fullLayout")
    page.wait_for_timeout(300)
    return page, errors, blocked


def _trace(page, name):
    return page.evaluate("n => document.querySelector('.plotly-graph-div').data.findIndex(d => d.name === n)", name)


def _drawn_tool(page, i):
    """The tool point plotly is showing now (its full data, typed arrays decoded)."""
    return page.evaluate("i => { const d = document.querySelector('.plotly-graph-div')._fullData[i];"
                         " return ['x', 'y', 'z'].filter(k => d[k] !== undefined).map(k => Array.from(d[k])) }", i)


def _frames(page, i_tool):
    """Every frame's name and its tool point, as the page holds them (base64 float64)."""
    import base64

    raw = page.evaluate("i => document.querySelector('.plotly-graph-div')._transitionData._frames.map(f =>"
                        " [f.name, f.data[f.traces.indexOf(i)]])", i_tool)
    out = []
    for name, d in raw:
        xyz = [np.frombuffer(base64.b64decode(d[k]["bdata"]), "<f8") for k in ("x", "y", "z") if k in d]
        out.append((name, np.array(xyz).T[0]))
    return out


def _fk_at(robot, t, q, name, axes):
    k = int(np.searchsorted(t, float(name)))
    assert t[k] == float(name)  # a frame is a logged sample, not an interpolation
    return robot.tool_position(q[k])[axes]


def _png(page, clip=None):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.screenshot(clip=clip))).convert("RGB")).astype(int)


def _arm_pixels(img):
    return int((np.abs(img - ARM_RGB).sum(axis=2) < 60).sum())


def test_ur5_page_plays_offline_and_draws_the_model_fk(browser, tmp_path):
    robot = robots.load("ur5")
    t, q, q_ref = _motion(robot)
    events = [{"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0}]
    out = animation.animate(robot, t, q, tmp_path / "ur5.html", q_ref=q_ref, events=events,
                            labels=["payload 2→3 kg"], title="ur5 test")
    text = out.read_text(encoding="utf-8")
    assert plotly_js_count(text) == 1
    assert out.stat().st_size <= 6e6
    page, errors, blocked = _open(browser, out)
    try:
        assert page.evaluate("!!document.createElement('canvas').getContext('webgl')")  # software GL works
        scene = page.evaluate("(() => { const r = document.querySelector('.gl-container canvas')"
                              ".getBoundingClientRect(); return [r.x, r.y, r.width, r.height] })()")
        clip = {"x": scene[0], "y": scene[1], "width": min(scene[2], 700), "height": scene[3]}
        before = _png(page, clip)
        assert _arm_pixels(before) > 200, "the 3-D canvas shows no arm"
        i_tool = _trace(page, "tool point")
        start = _drawn_tool(page, i_tool)
        page.get_by_text("▶ 2×").click()
        page.wait_for_timeout(1500)
        page.get_by_text("❚❚ pause").click()
        page.wait_for_timeout(300)
        after = _png(page, clip)
        assert np.abs(after - before).sum(axis=2).astype(bool).sum() > 500, "pressing play did not move the arm"
        assert _drawn_tool(page, i_tool) != start
        # the slider: a click at 3/4 of its rail sets the frame there, and the tool drawn is FK(q(t))
        rail = page.evaluate("(() => { const r = document.querySelector('.slider-rail-rect').getBoundingClientRect();"
                             " return [r.x, r.y, r.width, r.height] })()")
        page.mouse.click(rail[0] + 0.75 * rail[2], rail[1] + rail[3] / 2)
        page.wait_for_timeout(800)
        active = page.evaluate("document.querySelector('.plotly-graph-div')._fullLayout.sliders[0].active")
        n_frames = page.evaluate("document.querySelector('.plotly-graph-div')._transitionData._frames.length")
        assert abs(active - 0.75 * (n_frames - 1)) <= 0.02 * n_frames
        name = page.evaluate("a => document.querySelector('.plotly-graph-div').layout.sliders[0].steps[a].args[0][0]",
                             active)
        drawn = np.array(_drawn_tool(page, i_tool))[:, 0]
        assert np.abs(drawn - _fk_at(robot, t, q, name, [0, 1, 2])).max() <= FK_TOL_M
        cursor = page.evaluate("i => Array.from(document.querySelector('.plotly-graph-div')._fullData[i].x)",
                               _trace(page, "now"))
        assert cursor == [float(name)] * 2  # the error plot's cursor is at that time
        frames = _frames(page, i_tool)
        assert 600 <= len(frames) <= 700  # ~30 per second of the 22 s motion
        worst = max(np.abs(p - _fk_at(robot, t, q, n, [0, 1, 2])).max() for n, p in frames)
        assert worst <= FK_TOL_M
        assert not errors, errors
        assert not blocked, blocked
    finally:
        page.close()


def test_panda_urdf_page_in_3d(browser, tmp_path):
    robot = robots.from_urdf(robots.panda_urdf_path())
    t, q, q_ref = _motion(robot, duration_s=6.0)
    out = animation.animate(robot, t, q, tmp_path / "panda.html", q_ref=q_ref)
    page, errors, blocked = _open(browser, out)
    try:
        assert page.evaluate("document.querySelector('.plotly-graph-div')._fullData"
                             ".filter(d => d.type === 'scatter3d').length") > 0
        frames = _frames(page, _trace(page, "tool point"))
        worst = max(np.abs(p - _fk_at(robot, t, q, n, [0, 1, 2])).max() for n, p in frames)
        assert worst <= FK_TOL_M
        assert _arm_pixels(_png(page)) > 200
        assert not errors, errors
        assert not blocked, blocked
    finally:
        page.close()


def test_planar2_page_is_drawn_in_its_plane(browser, tmp_path):
    robot = robots.load("planar2")
    t, q, q_ref = _motion(robot, duration_s=4.0)
    out = animation.animate(robot, t, q, tmp_path / "planar2.html", q_ref=q_ref)
    page, errors, blocked = _open(browser, out)
    try:
        types = page.evaluate("document.querySelector('.plotly-graph-div')._fullData.map(d => d.type)")
        assert "scatter3d" not in types
        frames = _frames(page, _trace(page, "tool point"))
        # the y–z plane: drawn (x, y) are the model's (y, z)
        worst = max(np.abs(p - _fk_at(robot, t, q, n, [1, 2])).max() for n, p in frames)
        assert worst <= FK_TOL_M
        before = _png(page)
        assert _arm_pixels(before) > 200
        page.get_by_text("▶ 1×").click()  # 2-D frames are drawn without a full redraw
        page.wait_for_timeout(1000)
        page.get_by_text("❚❚ pause").click()
        page.wait_for_timeout(300)
        assert np.abs(_png(page) - before).sum(axis=2).astype(bool).sum() > 500, "pressing play did not move the arm"
        assert not errors, errors
        assert not blocked, blocked
        assert page.evaluate("document.querySelector('.plotly-graph-div').layout.xaxis.title.text") == "y [m]"
    finally:
        page.close()


def test_a_page_of_interactive_figures_draws_each_offline(browser, tmp_path):
    from armtrack.report import interactive
    from armtrack.report.plotly_page import write_page
    from armtrack.sim.result import SimResult

    t = np.arange(22001) * 0.001
    q_ref = np.column_stack([np.sin(t), np.cos(t)])
    e = 1e-4 * np.exp(-t)[:, None] * np.ones((1, 2)) + 1e-7
    f = np.column_stack([np.where(t >= 5.0, 20.0, 10.0)] * 2)
    z = np.zeros_like(q_ref)
    r = SimResult(t=t, q=q_ref + e, dq=z, q_ref=q_ref, dq_ref=z, ddq_ref=z, tau=z, tau_command=z,
                  saturated=z.astype(bool), f_true=f, f_hat=f - 0.1, controller="afnnc", joint_names=("j1", "j2"),
                  events=({"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0},))
    figs = [interactive.fig9_friction({"afnnc": r}, 10.0), interactive.fig10_load({"afnnc": r}, [5.0]),
            interactive.tracking_figure(r), interactive.comparison_figure({"afnnc": r})]
    out = write_page(tmp_path / "figures.html", figs, title="figures")
    assert plotly_js_count(out.read_text(encoding="utf-8")) == 1
    page, errors, blocked = _open(browser, out)
    try:
        drawn = page.evaluate("Array.from(document.querySelectorAll('.plotly-graph-div'))"
                              ".map(g => !!g._fullLayout && g.querySelectorAll('.scatterlayer .trace').length)")
        assert drawn == [len(f["data"]) for f in figs] == [2, 10, 4, 2]  # every figure drew its curves
        assert not errors, errors
        assert not blocked, blocked
    finally:
        page.close()


def _mesh_pixels(img):
    """Pixels of the grey-blue URDF solids (#9aa7b8 at 0.55 opacity, shaded) on white."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((b > r + 8) & (np.abs(r - g) < 30) & (r > 60) & (r < 225)).sum())


def test_panda_page_shows_its_meshes(browser, tmp_path):
    """The shipped Panda's visual meshes (links, hand and fingers) are drawn: the scene
    holds thousands of solid pixels that the same page without visuals does not."""
    robot = robots.load("panda")
    t, q, _ = _motion(robot, duration_s=4.0)
    counts = {}
    for urdf in (None, False):
        out = animation.animate(robot, t, q, tmp_path / f"panda-{urdf}.html", urdf=urdf)
        page, errors, blocked = _open(browser, out)
        try:
            types = page.evaluate("document.querySelector('.plotly-graph-div')._fullData.map(d => d.type)")
            assert ("mesh3d" in types) == (urdf is None)
            counts[urdf] = _mesh_pixels(_png(page))
            assert not errors, errors
            assert not blocked, blocked
        finally:
            page.close()
    assert counts[None] > counts[False] + 3000, counts
