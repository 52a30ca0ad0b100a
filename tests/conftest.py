"""What every test package shares: the headless Chromium the browser tests drive."""

import os
from dataclasses import dataclass
from pathlib import Path

import pytest


@dataclass(frozen=True)
class Chromium:
    """Debian's Chromium, headless, with software WebGL (SwiftShader: no GPU here)."""

    path: str = os.environ.get("ARMTRACK_CHROMIUM", "/usr/bin/chromium")
    args: tuple = ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                   "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader",
                   "--use-angle=swiftshader")
    # Software GL's performance notes are console warnings, at most errors in some builds
    gpu_noise: tuple = ("GL Driver Message", "WebGL", "GPU stall", "swiftshader", "SwiftShader")

    def is_noise(self, text: str) -> bool:
        return any(s in text for s in self.gpu_noise)

    def launch(self, pw, profile, **kwargs):
        """A persistent headless context of this Chromium whose every wait (launch, navigation,
        selector, function) may take :data:`BROWSER_TIMEOUT_MS`: a 5 MB page with a software-GL
        scene on a loaded 2-core machine took 44 s to its load event, past playwright's 30 s."""
        ctx = pw.chromium.launch_persistent_context(str(profile), executable_path=self.path, headless=True,
                                                    args=list(self.args), timeout=BROWSER_TIMEOUT_MS, **kwargs)
        ctx.set_default_timeout(BROWSER_TIMEOUT_MS)
        ctx.set_default_navigation_timeout(BROWSER_TIMEOUT_MS)
        return ctx


#: How long any browser wait may take [ms]: far beyond what a loaded machine needs, so that
#: only a page that never gets there fails (a wait is for a named element or condition, never
#: a fixed time that load could exceed).
BROWSER_TIMEOUT_MS = 600_000


@pytest.fixture(scope="session")
def chromium() -> Chromium:
    """The browser to launch; skips only where Chromium is absent outside CI (CI=1 must run it)."""
    c = Chromium()
    if not Path(c.path).is_file():
        if os.environ.get("CI"):
            pytest.fail(f"CI: Chromium is required at {c.path} (.ci/run installs Debian's chromium)")
        pytest.skip(f"Chromium not installed at {c.path} (apt-get install chromium); runs in CI")
    return c
