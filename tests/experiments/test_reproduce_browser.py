"""The --quick report in a real browser: Debian's Chromium, headless, through Playwright.

Every request outside the report's folder is blocked and recorded; WebGL runs on
SwiftShader (software GL), so the rectangle's 3-D scene draws without a GPU. Skips only
where Chromium is absent outside CI (CI=1 installs it and must run this).
"""

import io
import json
import os

import numpy as np

from armtrack.report.plotly_page import plotly_js_count

#: The report's interactive figures: (stem, drawn on a 3-D scene)
PLOTS = (("rectangle_animation", True), ("fig6_w_init", False), ("fig7_c_init", False), ("fig8_gamma", False),
         ("fig9_friction", False), ("fig10_load", False), ("load_change_animation", False))


def test_report_in_chromium(quick_report, tmp_path, chromium):
    from playwright.sync_api import sync_playwright

    d = json.loads((quick_report / "results.json").read_text(encoding="utf-8"))
    text = (quick_report / "index.html").read_text(encoding="utf-8")
    assert plotly_js_count(text) == 1
    shot = os.environ.get("ARMTRACK_REPORT_SCREENSHOT") or str(tmp_path / "report.png")
    errors, failed, blocked, seen = [], [], [], {}
    folder = quick_report.absolute().as_uri() + "/"

    def route(r):
        if r.request.url.startswith(folder):
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    with sync_playwright() as pw:
        ctx = chromium.launch(pw, tmp_path / "profile", viewport={"width": 1400, "height": 900})
        try:
            page = ctx.new_page()
            page.route("**/*", route)
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" and not chromium.is_noise(m.text) else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("requestfailed", lambda r: failed.append(r.url) if r.url not in blocked else None)
            # the page's parts, not its load event (which waits for every image and script)
            page.goto((quick_report / "index.html").absolute().as_uri(), wait_until="domcontentloaded")
            page.wait_for_selector("#headline", state="attached")
            page.wait_for_function("typeof Plotly !== 'undefined'")
            # a figure is drawn as it nears the window (the page loads without drawing them
            # all): scroll to each, as a reader does
            for stem, _ in PLOTS:
                page.locator(f'figure[data-plot="{stem}"]').scroll_into_view_if_needed()
                page.wait_for_selector(f"#plot-{stem}[data-drawn]", state="attached")
            drawn = page.evaluate("""() => Array.from(document.querySelectorAll('figure[data-plot]')).map(f => {
                const g = f.querySelector('.plotly-graph-div');
                return [f.dataset.plot, !!(g && g._fullLayout), g ? g.data.length : 0,
                        g ? g.querySelectorAll('.scatterlayer .trace').length : 0,
                        g && g._transitionData ? g._transitionData._frames.length : 0,
                        g ? g.getBoundingClientRect().height : 0, g ? g.data.map(d => d.name) : []]; })""")
            # on screen the interactive figures stand in for their static images, which stay for print
            shown = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.offsetHeight > 0])")
            page.emulate_media(media="print")
            printed = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.offsetHeight > 0])")
            plots_printed = page.eval_on_selector_all("figure[data-plot]", "els => els.map(e => e.offsetHeight > 0)")
            page.emulate_media(media="screen")
            seen["moved"] = {stem: _plays(page, stem) for stem, _ in PLOTS if "animation" in stem}
            page.evaluate("window.scrollTo(0, 0)")
            images = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.complete, e.naturalWidth])")
            tables = page.eval_on_selector_all("table", "els => els.map(e => e.dataset.table)")
            verdicts = page.eval_on_selector_all(
                "div.claim", "els => els.map(e => [e.dataset.claim, e.querySelector('.verdict').dataset.verdict, "
                             "e.dataset.arm || ''])")
            links = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
            # the first screen: the headline table, then the caveats and the count, before any claim
            order = page.evaluate("""() => ['headline', 'caveats', 'count', 'claims'].map(
                id => document.getElementById(id).getBoundingClientRect().top)""")
            first_claim = page.evaluate("() => document.querySelector('div.claim').getBoundingClientRect().top")
            seen["headline_top"] = order[0]
            for width in (1400, 800):
                page.set_viewport_size({"width": width, "height": 900})
                # plotly resizes its figures to the window once the resize is handled
                page.wait_for_function("w => Array.from(document.querySelectorAll('.plotly-graph-div .main-svg'))"
                                       ".every(s => s.getBoundingClientRect().right <= w)", arg=width)
                seen[width] = page.evaluate("() => document.documentElement.scrollWidth")
                page.screenshot(path=shot.replace(".png", f"-{width}.png"), full_page=False)
            page.screenshot(path=shot, full_page=True)
        finally:
            ctx.close()
        # without scripts, the static images stand in for the interactive figures
        ctx = chromium.launch(pw, tmp_path / "profile-nojs", java_script_enabled=False,
                              viewport={"width": 1400, "height": 900})
        try:
            page = ctx.new_page()
            page.goto((quick_report / "index.html").absolute().as_uri(), wait_until="domcontentloaded")
            page.wait_for_function("Array.from(document.images).every(i => i.complete)")
            no_js = page.eval_on_selector_all("img", "els => els.map(e => e.offsetHeight > 0)")
            no_js_plots = page.eval_on_selector_all("figure[data-plot]", "els => els.map(e => e.offsetHeight > 0)")
        finally:
            ctx.close()
    n_images = 9 + 2 * len((d.get("arms") or {}).get("arms", {}))  # the paper's, and Fig. 9 and 10(b) per arm
    assert d.get("arms") is not None  # the shared quick report runs --arms
    assert len(no_js) == n_images and all(no_js) and not any(no_js_plots)
    assert len(images) == n_images
    for src, complete, width in images:
        assert complete and width > 0, src
    # every interactive figure drew its curves (a 3-D scene draws on WebGL, not into SVG traces)
    assert [p[0] for p in drawn] == [stem for stem, _ in PLOTS]
    for (stem, ok, n_data, n_svg, n_frames, height, _), (_, scene3d) in zip(drawn, PLOTS):
        assert ok and n_data > 0 and height > 300, stem
        assert scene3d or n_svg == n_data, (stem, n_svg, n_data)
        assert (n_frames > 100) == ("animation" in stem), (stem, n_frames)
    names = {p[0]: p[-1] for p in drawn}
    assert {"ideal path", "bspline5 tool path (the arm's)", "cubic tool path", "quintic tool path", "arm",
            "tool point"} <= set(names["rectangle_animation"])
    assert not any("cartesian" in str(n).lower() for n in names["rectangle_animation"])
    assert {"reference path", "tool path", "arm", "tool point", "|e1|", "|e2|"} <= set(names["load_change_animation"])
    static_of = {"figures/fig6_w_init.png", "figures/fig7_c_init.png", "figures/fig8_gamma.png",
                 "figures/fig9_friction.png", "figures/fig10_load.png"}
    assert {src for src, vis in shown if not vis} == static_of
    assert dict(shown)["figures/fig10_zoom.png"]  # the static zoom on F − F̂ stays on screen beside the interactive
    assert all(vis for _, vis in printed) and not any(plots_printed)
    for stem, (before, after, pixels) in seen["moved"].items():
        assert after != before, f"{stem}: pressing play did not move the tool point"
        assert pixels > 500, f"{stem}: pressing play did not move the arm on screen ({pixels} pixels changed)"
    for t in ("headline", "claims", "rectangle", "table1_mean_position_error_rad", "table1_mean_velocity_error_rad_s",
              "spacing_study", "table1_consistency", "table2", "friction_bands", "table3", "approximation",
              "draw_status_friction_step", "draw_status_load_change", "objectives", "arms_claims"):
        assert t in tables, t
    assert {cid: v for cid, v, arm in verdicts if not arm} == {c["id"]: c["verdict"] for c in d["claims"]}
    for arm, a in d["arms"]["arms"].items():
        assert {cid: v for cid, v, at in verdicts if at == arm} == {c["id"]: c["verdict"] for c in a["claims"]}
    assert order == sorted(order) and order[0] < 900 and first_claim > order[-1]
    # nothing wider than the window at 1400 or 800 px (wide tables scroll inside their box)
    assert seen[1400] <= 1400 and seen[800] <= 800, seen
    assert not errors, errors
    assert not failed, failed
    assert not blocked, blocked
    for href in links:
        assert not href.startswith(("http:", "https:", "/")), href
        if not href.startswith("#"):
            assert (quick_report / href).exists(), href


def _png(locator):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("RGB")).astype(int)


def _plays(page, stem: str):
    """Press ▶ 2× on the animation ``stem``, then pause: (the tool point drawn before, after,
    the number of pixels of the arm's panel (the left 55 %) that changed)."""
    fig = page.locator(f'figure[data-plot="{stem}"]')
    graph = page.locator(f"#plot-{stem}")
    fig.scroll_into_view_if_needed()
    page.wait_for_timeout(300)
    tool = ("id => { const g = document.getElementById(id); const i = g.data.findIndex(d => d.name === 'tool point');"
            " const d = g._fullData[i]; return ['x', 'y', 'z'].filter(k => d[k] !== undefined)"
            ".map(k => Array.from(d[k])) }")
    start, before = page.evaluate(tool, f"plot-{stem}"), _png(graph)
    fig.get_by_text("▶ 2×").click()
    page.wait_for_timeout(1500)
    fig.get_by_text("❚❚ pause").click()
    page.wait_for_timeout(300)
    after = _png(graph)
    w = int(0.55 * before.shape[1])
    changed = np.abs(after[:, :w] - before[:, :w]).sum(axis=2).astype(bool).sum()
    return start, page.evaluate(tool, f"plot-{stem}"), int(changed)
