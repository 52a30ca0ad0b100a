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


@pytest.fixture(scope="session")
def chromium() -> Chromium:
    """The browser to launch; skips only where Chromium is absent outside CI (CI=1 must run it)."""
    c = Chromium()
    if not Path(c.path).is_file():
        if os.environ.get("CI"):
            pytest.fail(f"CI: Chromium is required at {c.path} (.ci/run installs Debian's chromium)")
        pytest.skip(f"Chromium not installed at {c.path} (apt-get install chromium); runs in CI")
    return c
