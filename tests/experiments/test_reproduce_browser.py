"""The --quick report in a real browser: Debian's Chromium, headless, through Playwright.

Skips only where Chromium is absent outside CI (CI=1 installs it and must run this).
"""

import json
import os
import shutil
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("ARMTRACK_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]


def _need_chromium():
    if not Path(CHROMIUM).is_file():
        if os.environ.get("CI"):
            pytest.fail(f"CI: Chromium is required at {CHROMIUM} (.ci/run installs Debian's chromium)")
        pytest.skip(f"Chromium not installed at {CHROMIUM} (apt-get install chromium); runs in CI")


def test_report_in_chromium(quick_report, tmp_path):
    _need_chromium()
    from playwright.sync_api import sync_playwright

    d = json.loads((quick_report / "results.json").read_text(encoding="utf-8"))
    shot = os.environ.get("ARMTRACK_REPORT_SCREENSHOT") or str(tmp_path / "report.png")
    errors, failed, seen = [], [], {}
    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(str(tmp_path / "profile"), executable_path=CHROMIUM,
                                                    headless=True, args=ARGS, viewport={"width": 1400, "height": 900})
        try:
            page = ctx.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("requestfailed", lambda r: failed.append(r.url))
            page.goto((quick_report / "index.html").absolute().as_uri(), wait_until="load")
            images = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.complete, e.naturalWidth])")
            tables = page.eval_on_selector_all("table", "els => els.map(e => e.dataset.table)")
            verdicts = page.eval_on_selector_all(
                "div.claim", "els => els.map(e => [e.dataset.claim, e.querySelector('.verdict').dataset.verdict])")
            links = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
            # the first screen: the headline table, then the caveats and the count, before any claim
            order = page.evaluate("""() => ['headline', 'caveats', 'count', 'claims'].map(
                id => document.getElementById(id).getBoundingClientRect().top)""")
            first_claim = page.evaluate("() => document.querySelector('div.claim').getBoundingClientRect().top")
            seen["headline_top"] = order[0]
            for width in (1400, 800):
                page.set_viewport_size({"width": width, "height": 900})
                seen[width] = page.evaluate("() => document.documentElement.scrollWidth")
                page.screenshot(path=shot.replace(".png", f"-{width}.png"), full_page=False)
            page.screenshot(path=shot, full_page=True)
        finally:
            ctx.close()
    assert len(images) == 9
    for src, complete, width in images:
        assert complete and width > 0, src
    for t in ("headline", "claims", "rectangle", "table1_mean_position_error_rad", "table1_mean_velocity_error_rad_s",
              "spacing_study", "table1_consistency", "table2", "friction_bands", "table3", "approximation",
              "draw_status_friction_step", "draw_status_load_change", "objectives"):
        assert t in tables, t
    assert dict(verdicts) == {c["id"]: c["verdict"] for c in d["claims"]}
    assert order == sorted(order) and order[0] < 900 and first_claim > order[-1]
    # nothing wider than the window at 1400 or 800 px (wide tables scroll inside their box)
    assert seen[1400] <= 1400 and seen[800] <= 800, seen
    assert not errors, errors
    assert not failed, failed
    for href in links:
        assert not href.startswith(("http:", "https:", "/")), href
        if not href.startswith("#"):
            assert (quick_report / href).exists(), href
