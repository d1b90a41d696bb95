"""Fixtures for the browser tests: the built site served on localhost, and Debian's Chromium.

The tests need ``_build/html`` (``make book``) and a Chromium binary (``/usr/bin/chromium``, or
the path in ``PDLIB_CHROMIUM``). Without the browser they are skipped with that reason, unless
``PDLIB_REQUIRE_BROWSER=1`` (set by CI), which makes a missing browser a failure.
"""

from __future__ import annotations

import os
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from built_site import AXE, ROOT, SCREENSHOTS, SITE, toc_pages
from survey import open_offline, survey_page

CHROMIUM = os.environ.get("PDLIB_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


def pytest_collection_modifyitems(config, items):
    if Path(CHROMIUM).exists():
        return
    reason = f"no Chromium at {CHROMIUM}: browser tests skipped (install Debian's chromium package)"
    if os.environ.get("PDLIB_REQUIRE_BROWSER") == "1":
        raise pytest.UsageError(f"PDLIB_REQUIRE_BROWSER=1 but {reason}")
    for item in items:
        item.add_marker(pytest.mark.skip(reason=reason))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def site_url():
    """Serve the built site with ``make serve`` (the command the README shows)."""
    if not (SITE / "index.html").exists():
        pytest.fail("no built site in _build/html: run `make book` first")
    port = _free_port()
    proc = subprocess.Popen(["make", "--no-print-directory", "serve", f"PORT={port}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 60
    while True:
        try:
            urllib.request.urlopen(url, timeout=1).close()
            break
        except OSError:
            if time.monotonic() > deadline or proc.poll() is not None:
                os.killpg(proc.pid, 9)
                pytest.fail("`make serve` did not start serving the site")
            time.sleep(0.2)
    yield url
    os.killpg(proc.pid, 15)
    proc.wait(timeout=10)


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()




#: The colour modes each visit at a width measures (axe runs at the desktop width only).
SCHEMES = {1280: ("light", "dark"), 390: ("light",)}


@pytest.fixture(scope="session")
def survey(browser, site_url):
    """``survey(page, scheme, width)``: the cached record of one visit (see survey.py).

    Each page is visited once per width, and measured in that visit in every mode of
    :data:`SCHEMES` (another mode asked for costs one more visit). Chapter pages visited at
    1280 px leave a full-page screenshot per colour mode in ``_build/screenshots/``.
    """
    if not AXE.is_file():
        pytest.fail(f"no axe-core at {AXE}: run `make install` (it runs `npm ci`)")
    axe_source = AXE.read_text()
    cache = {}

    def _survey(page: str, scheme: str = "light", width: int = 1280):
        if (page, scheme, width) not in cache:
            schemes = SCHEMES.get(width, ())
            schemes = schemes if scheme in schemes else (scheme,)
            path = "index.html" if page == toc_pages()[0] else f"{page}.html"
            shots = ({s: SCREENSHOTS / f"{page.split('/')[-1]}-{s}.png" for s in schemes}
                     if page.startswith("chapters/") and width == 1280 else None)
            found = survey_page(browser, site_url + path, schemes, width,
                                axe_source if width == 1280 else None, shots)
            cache.update({(page, s, width): record for s, record in found.items()})
        return cache[(page, scheme, width)]

    return _survey


class PageLog:
    """What a page did while loading: console errors, failed and non-local requests."""

    def __init__(self):
        self.console_errors, self.failed, self.external = [], [], []


@pytest.fixture
def open_page(browser, site_url):
    """Open a site page in a fresh context that records errors and blocks the network."""
    contexts = []

    def _open(path: str, color_scheme: str = "light", width: int = 1280):
        log = PageLog()
        ctx, page = open_offline(browser, site_url + path, color_scheme, width, log)
        contexts.append(ctx)
        return page, log

    yield _open
    for ctx in contexts:
        ctx.close()
