"""How long a report page takes to its load event in headless Chromium (target for
``armtrack reproduce``'s index.html: ≤ 5 s on a quiet 2-core machine), beside the floor
measured in the same run: a page holding only the same inlined plotly.js.

    python benchmarks/bench_page.py REPORT_DIR [--repeat 5] [--chromium /usr/bin/chromium]

Needs playwright (the test extra) and a Chromium; prints the median and the best of
``--repeat`` fresh pages of each, the page's size, and the load average.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import tempfile
import time
from pathlib import Path


def load_times(path: Path, repeat: int, chromium: str | None) -> list[float]:
    from playwright.sync_api import sync_playwright

    out = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            for _ in range(repeat):
                page = browser.new_page()
                t0 = time.perf_counter()
                page.goto(path.resolve().as_uri(), wait_until="load", timeout=600_000)
                out.append(time.perf_counter() - t0)
                page.close()
        finally:
            browser.close()
    return out


def plotly_only(page_text: str) -> str:
    """The page's first inlined plotly.js, alone in an empty page."""
    m = re.search(r"<script[^>]*>\s*/\*\*\s*\n?\s*\*\s*plotly\.js.*?</script>", page_text, flags=re.S)
    if m is None:
        raise SystemExit("the page inlines no plotly.js")
    return f"<!doctype html><html><head><meta charset='utf-8'>{m.group(0)}</head><body></body></html>"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path, help="a folder holding index.html (armtrack reproduce --out)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--chromium", default=os.environ.get("ARMTRACK_CHROMIUM") or None,
                    help="Chromium executable (default: playwright's own)")
    a = ap.parse_args()
    page = a.report / "index.html"
    text = page.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory() as tmp:
        floor = Path(tmp) / "plotly_only.html"
        floor.write_text(plotly_only(text), encoding="utf-8")
        base = load_times(floor, a.repeat, a.chromium)
        ours = load_times(page, a.repeat, a.chromium)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average {load}; {page}: {page.stat().st_size / 1e6:.2f} MB")
    print(f"  plotly.js alone: median {statistics.median(base):.2f} s, best {min(base):.2f} s")
    print(f"  the report:      median {statistics.median(ours):.2f} s, best {min(ours):.2f} s "
          f"({statistics.median(ours) / statistics.median(base):.2f}x the floor)")


if __name__ == "__main__":
    main()
