"""One load of a built page, every measurement the page-wide tests need, cached per session.

Loading a page (and waiting for MathJax) is the slow part of the browser tests, so each page is
opened once per viewport width, and everything the tests ask of it is measured in that visit, in
each colour mode in turn (switched as a reader's toggle switches it): what it requested and
logged, its prose and formulas, its figures, its links, how wide it is, and axe-core's verdict.
The tests then assert on the record.

The surveys run in a :class:`Surveyor`: a thread with a browser of its own that visits the
pages, two at a time, while the other browser tests go on; a test waits for the record it reads.

Every visit, here and in the other browser tests, is made in a tab kept from one visit to the
next (:class:`Tab`, :class:`AsyncTab`), as a reader goes from page to page: a page loaded in a
fresh browser context costs about twice the CPU time of one loaded in a tab that has shown the
site before (the renderer process, its fonts and its compiled scripts are kept). Each visit
still starts as a first one would: the tab has forgotten the site's storage and cookies, has
left the last page for ``about:blank``, and has the visit's width and colour mode; what the
visit requested and logged goes to that visit's log alone.
"""

from __future__ import annotations

import asyncio
import threading
import time
from dataclasses import dataclass, field

#: Elements that may be wider than the page, provided they scroll inside their own box.
WIDE = 'mjx-container[display="true"], div.cell_output, div.output, div.highlight, pre, table'

SIDEWAYS = """() => {
    const page = document.documentElement.clientWidth;
    const scrolls = el => ['auto', 'scroll'].includes(getComputedStyle(el).overflowX);
    const inScroller = el => { for (let p = el; p && p !== document.body; p = p.parentElement)
                                   if (scrolls(p) && p.getBoundingClientRect().right <= page + 1)
                                       return true;
                               return false; };
    const describe = el => `${el.tagName.toLowerCase()}.${[...el.classList].join('.')} `
                           + `"${(el.textContent || '').trim().slice(0, 50)}"`;
    const sticking = [...document.querySelectorAll('article.bd-article *')]
        .filter(el => !el.closest('mjx-assistive-mml'))  // screen-reader copy, clipped on purpose
        .filter(el => el.getBoundingClientRect().right > page + 1 && !inScroller(el));
    const wide = [...document.querySelectorAll('article.bd-article :is(WIDE)')]
        .filter(el => el.scrollWidth > el.clientWidth + 1);
    return {scrollWidth: document.documentElement.scrollWidth, page,
            sticking: sticking.slice(0, 5).map(describe),
            wide: wide.length, unscrollable: wide.filter(el => !inScroller(el)).map(describe)};
}""".replace("WIDE", WIDE)

READING = """() => {
    const art = document.querySelector('article.bd-article');
    const prose = art.cloneNode(true);
    prose.querySelectorAll('pre, code, .cell_input, mjx-container').forEach(el => el.remove());
    const box = art.getBoundingClientRect();
    return {
        h1: art.querySelectorAll('h1').length,
        prose: prose.innerText,
        math: art.querySelectorAll('.math').length,
        typeset: art.querySelectorAll('mjx-container').length,
        merror: document.querySelectorAll('mjx-merror').length,
        tooWide: [...art.querySelectorAll('mjx-container[display="true"]')]
            .filter(el => el.getBoundingClientRect().width > box.width + 1)
            .map(el => el.textContent.slice(0, 60)),
        images: [...art.querySelectorAll('img')].map(img => ({
            src: (img.getAttribute('src') || '').slice(0, 80), alt: img.getAttribute('alt') || '',
            loaded: img.complete && img.naturalWidth > 0})),
        links: [...art.querySelectorAll('a[href]')].map(a => a.href),
    };
}"""

# Corner and edge pixels of every figure: a figure with its own opaque background has alpha 255.
SEE_THROUGH = """async () => {
    const out = [];
    for (const img of document.querySelectorAll('article.bd-article img')) {
        await img.decode().catch(() => null);
        const c = document.createElement('canvas');
        c.width = img.naturalWidth; c.height = img.naturalHeight;
        if (!c.width) continue;
        const g = c.getContext('2d');
        g.drawImage(img, 0, 0);
        const w = c.width - 1, h = c.height - 1;
        const points = [[0, 0], [w, 0], [0, h], [w, h], [w >> 1, 0], [0, h >> 1]];
        const alpha = points.map(([x, y]) => g.getImageData(x, y, 1, 1).data[3]);
        if (Math.min(...alpha) < 255) out.push((img.getAttribute('alt') || img.src).slice(0, 60));
    }
    return out;
}"""

AXE_RUN = """async () => {
    const result = await axe.run(document, {resultTypes: ['violations']});
    return result.violations.filter(v => ['serious', 'critical'].includes(v.impact))
        .map(v => ({rule: v.id, impact: v.impact, help: v.help,
                    where: v.nodes.slice(0, 3).map(n => n.target.join(' '))}));
}"""


@dataclass
class Survey:
    """What one visit of a page found."""

    external: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    console_errors: list = field(default_factory=list)
    theme: str = ""
    reading: dict = field(default_factory=dict)
    sideways: dict = field(default_factory=dict)
    see_through: list = field(default_factory=list)
    axe: list = field(default_factory=list)


class PageLog:
    """What a page did while loading: console errors, failed and non-local requests."""

    def __init__(self):
        self.console_errors, self.failed, self.external = [], [], []


#: How long a page may take to load: the surveys load pages side by side with the other tests.
LOAD_TIMEOUT_MS = 120_000


def offline_allows(url: str) -> bool:
    """Whether an offline visit lets a request for ``url`` through: only this machine's own
    addresses and files, data: and blob:."""
    host = url.split("/")[2] if "://" in url else ""
    return (url.startswith(("data:", "blob:", "file:"))
            or host.split(":")[0] in ("127.0.0.1", "localhost"))


class Requests:
    """The requests of one page under way, watched through its events: :meth:`pauses` waits
    until none has been under way for :attr:`QUIET` seconds (what Playwright's ``networkidle``
    waits for; watched here so that a request that never ends is named in ``log.failed``
    instead of stalling the visit). Failed requests and console errors go to ``log``.
    ``clock`` gives the time (``time.monotonic``, the clock of asyncio's loops too)."""

    QUIET = 0.5  # seconds without a request under way

    def __init__(self, pg, log, clock=time.monotonic):
        self.log, self.clock, self.loading = log, clock, {}
        self.since = clock()  # the last time a request started or ended
        self._listening = {"console": self._console, "request": self._started,
                           "requestfinished": self._ended, "requestfailed": self._failed}
        for event, handler in self._listening.items():
            pg.on(event, handler)

    def stop(self, pg):
        """Stop listening to ``pg`` (the tab's next visit has a log of its own)."""
        for event, handler in self._listening.items():
            pg.remove_listener(event, handler)

    def _console(self, message):
        if message.type == "error":
            self.log.console_errors.append(message.text)

    def _started(self, req):
        self.loading[req], self.since = req.url, self.clock()

    def _ended(self, req):
        self.loading.pop(req, None)
        self.since = self.clock()

    def _failed(self, req):
        self._ended(req)
        self.log.failed.append(f"{req.url} ({req.failure})")

    def quiet(self) -> bool:
        return not self.loading and self.clock() - self.since >= self.QUIET

    def pauses(self, timeout=LOAD_TIMEOUT_MS / 1000, pause=0.05):
        """The pauses to wait, one after another, until the page is quiet; after ``timeout``
        seconds, the requests still under way are logged as failed and the pauses end."""
        deadline = self.clock() + timeout
        while not self.quiet():
            if self.clock() > deadline:
                self.log.failed.extend(f"{url} (still loading after {timeout:g} s)"
                                       for url in self.loading.values())
                return
            yield pause


#: Run in the page a visit leaves, before ``about:blank``: the next visit finds no storage.
FORGET = "() => { try { localStorage.clear(); sessionStorage.clear(); } catch (e) {} }"


def _external(tab, r):
    """Whether the request of route ``r`` leaves this machine (then listed in the visit's log)."""
    if offline_allows(r.request.url):
        return False
    if tab.log is not None:
        tab.log.external.append(r.request.url)
    return True


class Tab:
    """A page of Playwright's synchronous API kept from one visit to the next, in a context of
    its own that lets only this machine through (see the module's docstring).

    :meth:`open` loads a page as a first visit would and returns it; requests elsewhere are
    refused and listed in ``log.external``, failed requests and console errors go to
    ``log.failed`` and ``log.console_errors``. ``context_options`` go to ``new_context``.
    """

    def __init__(self, browser, init_script=None, **context_options):
        self.log, self._requests, self._also = None, None, {}
        self.context = browser.new_context(**context_options)
        if init_script is not None:
            self.context.add_init_script(init_script)
        self.context.route("**/*", lambda r: r.abort() if _external(self, r) else r.continue_())
        self.page = self.context.new_page()

    def forget(self):
        """End the last visit: its listeners off, the site's storage and cookies cleared, the
        page left for ``about:blank`` (once: a tab already there stays)."""
        if self.page.url == "about:blank" and self._requests is None:
            return
        if self._requests is not None:
            self._requests.stop(self.page)
            for event, handler in self._also.items():
                self.page.remove_listener(event, handler)
            self.log, self._requests, self._also = None, None, {}
        if not self.page.url.startswith("about:"):
            self.page.evaluate(FORGET)
        self.context.clear_cookies()
        self.page.goto("about:blank")

    def open(self, url, scheme, width, log, settle=True, also=None):
        """Load ``url`` at ``width`` in colour mode ``scheme``; with ``settle``, wait until no
        request has been under way for a while and MathJax is done. ``also`` maps more of the
        page's events to handlers, for this visit only."""
        self.forget()
        pg = self.page
        pg.set_viewport_size({"width": width, "height": 900})
        pg.emulate_media(color_scheme=scheme)
        self.log, self._requests, self._also = log, Requests(pg, log), dict(also or {})
        for event, handler in self._also.items():
            pg.on(event, handler)
        pg.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
        if settle:
            for pause in self._requests.pauses():
                pg.wait_for_timeout(pause * 1000)
            if pg.evaluate("typeof window.MathJax !== 'undefined' && !!MathJax.startup"):
                pg.evaluate("MathJax.startup.promise")
        return pg

    def close(self):
        try:
            self.context.close()
        except Exception:  # noqa: BLE001 - already closed with its browser
            pass


class AsyncTab:
    """:class:`Tab` for Playwright's asynchronous API (the surveys' thread); made by
    :meth:`new`."""

    @classmethod
    async def new(cls, browser, **context_options):
        tab = cls()
        tab.log, tab._requests = None, None
        tab.context = await browser.new_context(**context_options)

        async def route(r):
            await (r.abort() if _external(tab, r) else r.continue_())

        await tab.context.route("**/*", route)
        tab.page = await tab.context.new_page()
        return tab

    async def forget(self):
        if self._requests is not None:
            self._requests.stop(self.page)
            self.log = self._requests = None
        if not self.page.url.startswith("about:"):
            await self.page.evaluate(FORGET)
        await self.context.clear_cookies()
        await self.page.goto("about:blank")

    async def open(self, url, scheme, width, log):
        await self.forget()
        pg = self.page
        await pg.set_viewport_size({"width": width, "height": 900})
        await pg.emulate_media(color_scheme=scheme)
        self.log, self._requests = log, Requests(pg, log)
        await pg.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
        for pause in self._requests.pauses():
            await asyncio.sleep(pause)
        if await pg.evaluate("typeof window.MathJax !== 'undefined' && !!MathJax.startup"):
            await pg.evaluate("MathJax.startup.promise")
        return pg

    async def close(self):
        await self.context.close()


# After a switch of colour mode: wait until every finite transition the switch started has
# finished (a control's colours would otherwise be measured half way), then until the page's
# colours hold still over two frames.
SETTLED = """async () => {
    const frame = () => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
    await frame();
    await Promise.all(document.getAnimations()
        .filter(a => isFinite(a.effect?.getComputedTiming().endTime ?? Infinity))
        .map(a => a.finished.catch(() => null)));
    const colours = () => [document.body, document.querySelector('article.bd-article')]
        .filter(Boolean)
        .map(el => getComputedStyle(el).backgroundColor + getComputedStyle(el).color).join();
    let before = colours();
    for (let i = 0; i < 50; i++) {
        await frame();
        const now = colours();
        if (now === before) return;
        before = now;
    }
}"""


#: JPEG quality of the full-page screenshots (a PNG of a long chapter takes a second longer).
SHOT_QUALITY = 85


async def survey_page(tab, url, schemes, width, axe_source, screenshots=None) -> dict:
    """Open ``url`` offline once in ``tab`` (an :class:`AsyncTab`), measure it in each colour
    mode of ``schemes`` in turn (and optionally screenshot it: ``screenshots`` maps a mode to its
    file).

    The page is loaded in the first mode; each further mode is switched to in the same visit, as
    a reader's toggle does (the theme's ``data-theme`` and the ``prefers-color-scheme`` media
    feature both change). Returns ``{scheme: Survey}``; what the visit requested and logged is in
    each record.
    """
    schemes, screenshots = tuple(schemes), screenshots or {}
    log = Survey()
    records = {}
    pg = await tab.open(url, schemes[0], width, log)
    for scheme in schemes:
        record = Survey(external=log.external, failed=log.failed,
                        console_errors=log.console_errors)
        await pg.emulate_media(color_scheme=scheme)
        await pg.evaluate(f"document.documentElement.dataset.theme = '{scheme}';"
                          f"localStorage.setItem('theme', '{scheme}');")
        await pg.evaluate(SETTLED)  # styles and the lab's canvases follow the mode
        record.theme = await pg.evaluate("document.documentElement.dataset.theme")
        record.reading = await pg.evaluate(READING)
        record.sideways = await pg.evaluate(SIDEWAYS)
        record.see_through = await pg.evaluate(SEE_THROUGH)
        if scheme in screenshots:
            screenshots[scheme].parent.mkdir(parents=True, exist_ok=True)
            await pg.screenshot(path=str(screenshots[scheme]), full_page=True,
                                type="jpeg", quality=SHOT_QUALITY)
        if axe_source is not None:
            if not await pg.evaluate("typeof window.axe !== 'undefined'"):
                await pg.add_script_tag(content=axe_source)
            record.axe = await pg.evaluate(AXE_RUN)
        records[scheme] = record
    return records


class Surveyor:
    """Surveys pages in a thread of its own, with a Chromium of its own, ``at_once`` pages at a
    time, while the caller goes on; :meth:`result` waits for one visit's records.

    A visit is ``(key, url, schemes, width, axe_source, screenshots)`` (see :func:`survey_page`);
    its result is ``{scheme: Survey}``, or the exception the visit raised, raised again by
    :meth:`result`.
    """

    def __init__(self, executable, args, at_once=2):
        self.executable, self.args, self.at_once = executable, list(args), at_once
        self._results, self._waiting = {}, []
        self._done = threading.Condition()
        self._loop = None
        self._ready = threading.Event()
        self._failure = None
        self._thread = threading.Thread(target=self._run, name="surveyor", daemon=True)
        self._thread.start()
        self._ready.wait(120)
        if self._failure is not None:
            raise self._failure

    def _run(self):
        try:
            asyncio.run(self._main())
        except BaseException as error:  # noqa: BLE001 - handed to whoever waits
            self._failure = error
            self._ready.set()
            with self._done:
                self._done.notify_all()

    async def _main(self):
        from playwright.async_api import async_playwright

        async with async_playwright() as pw:
            browser = await pw.chromium.launch(executable_path=self.executable, args=self.args)
            self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
            self._tabs = asyncio.Queue()
            for _ in range(self.at_once):
                self._tabs.put_nowait(None)  # a tab is opened when first needed
            self._ready.set()
            self._browser = browser
            await self._stop.wait()
            for visit in self._waiting:  # what nobody read any more is not visited
                visit.cancel()
            await asyncio.gather(*self._waiting, return_exceptions=True)
            await browser.close()

    async def _visit(self, key, url, schemes, width, axe_source, screenshots):
        tab = await self._tabs.get()
        try:
            tab = tab or await AsyncTab.new(self._browser)
            found = await survey_page(tab, url, schemes, width, axe_source, screenshots)
        except Exception as error:  # noqa: BLE001 - raised again in the test that reads it
            found = error
            if tab is not None:  # a tab whose visit failed is not used again
                await asyncio.gather(tab.close(), return_exceptions=True)
                tab = None
        finally:
            self._tabs.put_nowait(tab)
        with self._done:
            self._results[key] = found
            self._done.notify_all()

    def submit(self, visits):
        """Queue ``visits``, surveyed in their order, ``at_once`` at a time."""
        def queue():
            for visit in visits:
                self._waiting.append(asyncio.ensure_future(self._visit(*visit)))
        with self._done:
            for visit in visits:
                self._results.setdefault(visit[0], None)
        self._loop.call_soon_threadsafe(queue)

    def submitted(self, key) -> bool:
        with self._done:
            return key in self._results

    def result(self, key, timeout=1800):
        """The records of the visit ``key`` (submitted before), once it is done."""
        with self._done:
            ready = self._done.wait_for(
                lambda: self._results.get(key) is not None or self._failure is not None, timeout)
            if self._failure is not None:
                raise RuntimeError("the surveyor's browser stopped") from self._failure
            if not ready:
                raise TimeoutError(f"no survey of {key} after {timeout} s")
            found = self._results[key]
        if isinstance(found, Exception):
            raise found
        return found

    def close(self):
        if self._loop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(120)
