"""Headless Chromium as the project drives it (browser tests, the README screenshot, the HTML
benchmark): one list of flags, one way to find the binary.

The flags are those that work on a machine with no GPU and a closed network: software WebGL
(SwiftShader, opt-in in recent Chromium), no background networking or component updates (they
would fail, many at a time), a fixed window and a virtual-time budget for the first frame.
"""

from __future__ import annotations

import shutil

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--hide-scrollbars",
    "--virtual-time-budget=10000",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # software WebGL (SwiftShader) is opt-in in recent Chromium; older ones ignore the flag
    "--enable-unsafe-swiftshader",
)


def find_chromium() -> str | None:
    """The Chromium binary, or None where none is installed."""
    for candidate in ("/usr/bin/chromium", *BROWSERS):
        found = shutil.which(candidate)
        if found:
            return found
    return None


def flags(width: int = 800, height: int = 600) -> tuple[str, ...]:
    return (*FLAGS, f"--window-size={width},{height}")
