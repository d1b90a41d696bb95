"""Fixtures for the browser tests: the built site served on localhost, and Debian's Chromium.

The tests need ``_build/html`` (``make book``) and a Chromium binary (``/usr/bin/chromium``, or
the path in ``PDLIB_CHROMIUM``). Without the browser they are skipped with that reason, unless
``PDLIB_REQUIRE_BROWSER=1`` (set by CI), which makes a missing browser a failure.
"""

from __future__ import annotations

import functools
import os
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from built_site import AXE, ROOT, SCREENSHOTS, SITE, toc_pages
from survey import PageLog, Surveyor, Tab

CHROMIUM = os.environ.get("PDLIB_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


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


def _reads_surveys(item) -> bool:
    return "survey" in getattr(item, "fixturenames", ())


def pytest_collection_modifyitems(config, items):
    """The tests that read the surveys run last, so that the surveys (which start with the
    session, in a thread of their own) go on while the other tests run."""
    if not Path(CHROMIUM).exists():
        reason = (f"no Chromium at {CHROMIUM}: browser tests skipped (install Debian's chromium"
                  " package)")
        if os.environ.get("PDLIB_REQUIRE_BROWSER") == "1":
            raise pytest.UsageError(f"PDLIB_REQUIRE_BROWSER=1 but {reason}")
        for item in items:
            item.add_marker(pytest.mark.skip(reason=reason))
        return
    items.sort(key=_reads_surveys)  # stable: each group keeps its order


def _visit(site_url, axe_source, page, schemes, width):
    """The survey of ``page`` at ``width`` in ``schemes`` (see :class:`survey.Surveyor`)."""
    path = "index.html" if page == toc_pages()[0] else f"{page}.html"
    shots = ({s: SCREENSHOTS / f"{page.split('/')[-1]}-{s}.jpg" for s in schemes}
             if page.startswith("chapters/") and width == 1280 else None)
    return ((page, schemes, width), site_url + path, schemes, width,
            axe_source if width == 1280 else None, shots)


@pytest.fixture(scope="session")
def surveyor(site_url):
    """The surveys of every page of the book at every width of :data:`SCHEMES`, started in the
    background (see survey.py)."""
    if not AXE.is_file():
        pytest.fail(f"no axe-core at {AXE}: run `make install` (it runs `npm ci`)")
    axe_source = AXE.read_text()
    surveys = Surveyor(CHROMIUM, CHROMIUM_ARGS)
    surveys.visit = functools.partial(_visit, site_url, axe_source)
    surveys.submit([surveys.visit(page, schemes, width)
                    for width, schemes in SCHEMES.items() for page in toc_pages()])
    yield surveys
    surveys.close()


@pytest.fixture(scope="session", autouse=True)
def _surveys_start_with_the_session(request):
    """Starts the surveys at the session's start when some test will read them."""
    if any(_reads_surveys(item) for item in request.session.items):
        try:
            request.getfixturevalue("surveyor")
        except (Exception, pytest.fail.Exception):  # the tests that read the surveys report it
            pass


@pytest.fixture(scope="session")
def survey(surveyor):
    """``survey(page, scheme, width)``: the record of the visit of ``page`` at ``width`` in
    colour mode ``scheme`` (see survey.py).

    Each page of the book is visited once per width, and measured in that visit in every mode
    of :data:`SCHEMES`; another page or mode asked for costs one more visit. Chapter pages
    visited at 1280 px leave a full-page screenshot per colour mode in ``_build/screenshots/``.
    """

    def _survey(page: str, scheme: str = "light", width: int = 1280):
        schemes = SCHEMES.get(width, ())
        if scheme not in schemes or page not in toc_pages():
            schemes = (scheme,)
        visit = surveyor.visit(page, schemes, width)
        if not surveyor.submitted(visit[0]):
            surveyor.submit([visit])
        return surveyor.result(visit[0])[scheme]

    return _survey


class Tabs:
    """The tabs of the tests' browser (survey.Tab), each kept for visit after visit: a test
    takes one per page it opens and gives it back when it ends. ``take(**options)`` gives a tab
    whose context was made with those options (see :class:`survey.Tab`)."""

    def __init__(self, browser):
        self.browser, self.free = browser, {}

    def take(self, **options) -> Tab:
        key = tuple(sorted(options.items()))
        free = self.free.setdefault(key, [])
        tab = free.pop() if free else Tab(self.browser, **options)
        tab.key = key
        return tab

    def give_back(self, tab: Tab):
        try:
            tab.forget()
        except Exception:  # noqa: BLE001 - a tab the last test broke (closed, crashed) goes
            tab.close()
        else:
            self.free[tab.key].append(tab)

    def close(self):
        for free in self.free.values():
            for tab in free:
                tab.close()


@pytest.fixture(scope="session")
def tabs(browser):
    """The session's :class:`Tabs`."""
    pool = Tabs(browser)
    yield pool
    pool.close()


@pytest.fixture
def open_page(tabs, site_url):
    """Open a site page offline (only this machine let through), with its errors recorded, in
    a tab that starts as a first visit would (survey.Tab); returns the page and its PageLog."""
    taken = []

    def _open(path: str, color_scheme: str = "light", width: int = 1280):
        log, tab = PageLog(), tabs.take()
        taken.append(tab)
        return tab.open(site_url + path, color_scheme, width, log), log

    yield _open
    for tab in taken:
        tabs.give_back(tab)
