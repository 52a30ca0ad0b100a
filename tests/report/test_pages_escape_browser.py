"""Every user string shows literally in every page armtrack writes, and nothing in it runs.

Two payloads go into the scenario's name, the URDF's robot, link and joint names, the
controller names a page shows and the sweep's name: one that closes the page's
``<script>`` and opens another, one that leaves an attribute for an ``<img onerror>``.
Each page is opened in headless Chromium (every request but the page's own blocked), its
hover labels shown, and then ``window.__pwned`` must be undefined, no ``<img>`` exist,
and the page's title, figure titles, legends and hover labels hold the payloads as text.
(plotly.js reads titles, legend names and hover templates as markup: ``<b>``, ``<br>``
changed the page before :func:`armtrack.report.plotly_page.plot_text`.)
"""

import dataclasses
from pathlib import Path
from xml.sax.saxutils import quoteattr

import pytest
import tomli_w

SCRIPT = "</script><script>window.__pwned=1</script>"
ATTR = '"><img src=x onerror="window.__pwned=2">'
BOLD = "<b>bold</b><br>%{y}"  # plotly's own markup and template, to show as typed

JOINTS = ("j1" + SCRIPT, "j2" + ATTR + BOLD)
SCENARIO = "s" + SCRIPT + ATTR


def _urdf() -> str:
    a = quoteattr
    base, l1, l2, tool = "base" + SCRIPT, "l1" + ATTR, "l2" + SCRIPT + BOLD, "tool" + ATTR
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
                '</inertial>')
    return f"""<?xml version="1.0"?>
<robot name={a("r" + SCRIPT + ATTR)}>
  <link name={a(base)}><visual><geometry><box size="0.2 0.2 0.1"/></geometry></visual></link>
  <link name={a(l1)}>{inertial}
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.5"/>
    </geometry></visual></link>
  <link name={a(l2)}>{inertial}<visual><origin xyz="0.2 0 0"/><geometry><sphere radius="0.04"/></geometry></visual>
  </link>
  <link name={a(tool)}/>
  <joint name={a(JOINTS[0])} type="revolute"><parent link={a(base)}/><child link={a(l1)}/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="20" effort="100"/></joint>
  <joint name={a(JOINTS[1])} type="revolute"><parent link={a(l1)}/><child link={a(l2)}/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="20" effort="100"/></joint>
  <joint name={a("tj" + SCRIPT)} type="fixed"><parent link={a(l2)}/><child link={a(tool)}/>
    <origin xyz="0.4 0 0"/></joint>
</robot>
"""


def _scenario(name=SCENARIO) -> dict:
    return {"name": name, "robot": {"urdf": "evil.urdf"}, "duration_s": 0.3, "control_dt_s": 0.001,
            "reference": {"method": "bspline5", "segment_s": 0.15, "waypoints": [[0.0, 0.0], [0.3, -0.2], [0.1, 0.1]]},
            "gains": {"lam": 5.0, "kd": 5.0, "ks": 1.0, "phi": 0.01, "tau_limit": "effort"},
            "controller": {"name": "pd"}}


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """Every kind of page, written by the commands (and, for controller names no
    registry allows, by the report functions the commands call)."""
    from armtrack.cli import main
    from armtrack.report.interactive import comparison_page, tracking_page
    from armtrack.scenario import load_scenario

    d = tmp_path_factory.mktemp("evil")
    (d / "evil.urdf").write_text(_urdf())
    (d / "evil.toml").write_text(tomli_w.dumps(_scenario()))
    assert main(["simulate", str(d / "evil.toml"), "--out", str(d / "sim"), "--html", "--animate"]) in (0, 1)
    assert main(["animate", str(d / "evil.toml"), "--out", str(d / "animate.html")]) in (0, 1)
    assert main(["compare", str(d / "evil.toml"), "--controllers", "pd,ctc", "--out", str(d / "cmp"), "--html"]) in (0, 1)
    # controller names: the registry takes identifiers only, a page escapes them anyway
    result = load_scenario(d / "evil.toml").run(raise_on_failure=False)
    named = dataclasses.replace(result, controller="c" + SCRIPT + ATTR)
    tracking_page(named, d / "controller_tracking.html", scenario=SCENARIO)
    comparison_page({"c" + SCRIPT: result, "c" + ATTR + BOLD: result}, d / "controller_comparison.html",
                    scenario=SCENARIO)
    return d


def _open(browser, path: Path):
    url = path.absolute().as_uri()
    blocked = []

    def route(r):
        if r.request.url == url:
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    page = browser.ctx.new_page()
    page.route("**/*", route)
    page.goto(url, wait_until="domcontentloaded")  # then the figure itself, not the load event
    page.wait_for_function("document.querySelector('.plotly-graph-div') && "
                           "document.querySelector('.plotly-graph-div')._fullLayout")
    page.wait_for_timeout(200)
    return page, blocked


def _hover_every_trace(page) -> list[str]:
    """The hover label of each 2-D line trace at its 3rd point (what a mouse over it shows)."""
    return page.evaluate("""() => {
        const gd = document.querySelector('.plotly-graph-div'), out = [];
        gd._fullData.forEach((d, i) => {
            if (d.type !== 'scatter' || d.hoverinfo === 'skip' || !d.visible) return;
            Plotly.Fx.hover(gd, [{curveNumber: i, pointNumber: 2}], (d.xaxis || 'x') + (d.yaxis || 'y'));
            const layer = gd.querySelector('.hoverlayer');
            out.push(layer ? layer.textContent : '');
            Plotly.Fx.unhover(gd);
        });
        return out;
    }""")


def _check(page, blocked, *, title_has, texts):
    """Nothing ran, nothing was fetched, no element came from a name; ``texts`` shown literally."""
    assert page.evaluate("() => window.__pwned") is None
    assert page.evaluate("() => document.images.length") == 0
    assert blocked == []
    for s in title_has:
        assert s in page.title()
    shown = page.evaluate("() => document.querySelector('.plotly-graph-div').textContent")
    for s in texts:
        assert s in shown, (s, shown[:500])


def test_the_animation_pages_show_the_urdf_names_literally(browser, pages):
    for path in (pages / "sim" / "animation.html", pages / "animate.html"):
        page, blocked = _open(browser, path)
        try:
            hovers = _hover_every_trace(page)
            # each joint's hover label names it as the URDF spells it
            for name in JOINTS:
                assert any(name in h for h in hovers), (name, hovers)
            _check(page, blocked, title_has=[SCENARIO], texts=[SCENARIO])
        finally:
            page.close()


def test_the_tracking_and_comparison_pages_show_every_name_literally(browser, pages):
    cases = [(pages / "sim" / "tracking.html", [SCENARIO], [SCENARIO]),
             (pages / "cmp" / "comparison.html", [SCENARIO], [SCENARIO, "pd", "ctc"]),
             (pages / "controller_tracking.html", [SCENARIO, "c" + SCRIPT + ATTR], [SCENARIO, "c" + SCRIPT + ATTR]),
             (pages / "controller_comparison.html", [SCENARIO], [SCENARIO, "c" + SCRIPT, "c" + ATTR + BOLD])]
    for path, title_has, texts in cases:
        page, blocked = _open(browser, path)
        try:
            hovers = _hover_every_trace(page)
            if path.name.endswith("tracking.html"):
                for name in JOINTS:
                    assert any(name in h for h in hovers), (path.name, name, hovers)
            _check(page, blocked, title_has=title_has, texts=texts)
        finally:
            page.close()


def test_a_sweep_and_a_tune_of_named_runs_write_no_page(pages, tmp_path):
    """The sweep report and the tune report are tables, TOML and PNG figures: a sweep's
    name (or a scenario's, a controller's) reaches no HTML there. If either ever writes
    a page, this test must open it as the ones above."""
    from armtrack.cli import main

    base = _scenario()
    base["robot"] = {"urdf": str(pages / "evil.urdf")}
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(tomli_w.dumps({"name": "w" + SCRIPT + ATTR, "base": base, "controllers": ["pd"],
                                    "grid": {"gains.kd": [4.0, 6.0]}}))
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "sw"), "--workers", "1"]) == 0
    assert main(["sweep-report", str(tmp_path / "sw")]) == 0
    written = {p.suffix for p in (tmp_path / "sw").rglob("*") if p.is_file()}
    assert ".html" not in written and ".htm" not in written and ".png" in written
    from armtrack.report import tuning

    assert "html" not in " ".join(tuning.__all__).lower()


@pytest.fixture(scope="module")
def browser(tmp_path_factory, chromium):
    from types import SimpleNamespace

    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        ctx = chromium.launch(pw, tmp_path_factory.mktemp("profile"), viewport={"width": 1300, "height": 760})
        try:
            yield SimpleNamespace(ctx=ctx, chromium=chromium)
        finally:
            ctx.close()
