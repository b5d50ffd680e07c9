"""What the viewer tests share: a free loopback port, a wait on a condition, and a headless
Chromium page on a running viewer.

The browser is Debian's /usr/bin/chromium through Playwright (``apt-get install -y chromium``);
the one bundled by ``playwright install`` is never used.  Not a test module: the viewer tests
import it (as they import ``tolerance``).
"""

from __future__ import annotations

import contextlib
import os
import socket
import time

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# viser's "Software WebGL rendering detected" notice (SwiftShader) must not be in screenshots
HIDE_NOTICES = ".mantine-Notifications-root { display: none !important; }"
VIEWPORT = {"width": 1100, "height": 700}
PAGE_TIMEOUT_MS = 20000  # Playwright's wait for an element, on a loaded 2-core machine
WAIT_SECONDS = 30.0  # wait_for's default: the simulated clock moves slowly on a loaded machine


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, what: str = "condition", timeout: float = WAIT_SECONDS) -> None:
    """Poll ``predicate()`` until it is true; AssertionError naming ``what`` after ``timeout``
    seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@contextlib.contextmanager
def browser_page(viewer, profile, timeout_ms: int = PAGE_TIMEOUT_MS):
    """A headless Chromium page (fresh profile directory ``profile``) on ``viewer.url``, the URL
    the CLI prints with its per-launch token; yielded once the page shows the Pause button, with
    the notifications hidden."""
    if not os.path.exists(CHROMIUM):
        pytest.fail(
            f"{CHROMIUM} not found: install Debian's chromium (apt-get install -y chromium);"
            " the viewer tests need a real browser",
            pytrace=False,
        )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport=VIEWPORT,
        )
        pg = ctx.new_page()
        pg.set_default_timeout(timeout_ms)
        pg.goto(viewer.url)
        pg.get_by_role("button", name="Pause").wait_for()
        pg.add_style_tag(content=HIDE_NOTICES)
        yield pg
        ctx.close()
