"""One load of a built page, every measurement the page-wide tests need, cached per session.

Loading a page (and waiting for MathJax) is the slow part of the browser tests, so each page is
opened once per viewport width, and everything the tests ask of it is measured in that visit, in
each colour mode in turn (switched as a reader's toggle switches it): what it requested and
logged, its prose and formulas, its figures, its links, how wide it is, and axe-core's verdict.
The tests then assert on the record.
"""

from __future__ import annotations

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


def open_offline(browser, url, scheme, width, log):
    """Open ``url`` in a fresh context that lets only localhost through, once MathJax is done.

    Requests elsewhere are refused and listed in ``log.external``; failed requests and console
    errors go to ``log.failed`` and ``log.console_errors``. Returns the context and the page.
    """
    ctx = browser.new_context(viewport={"width": width, "height": 900}, color_scheme=scheme)

    def route(r):
        host = r.request.url.split("/")[2] if "://" in r.request.url else ""
        local = host.split(":")[0] in ("127.0.0.1", "localhost")
        if r.request.url.startswith(("data:", "blob:")) or local:
            r.continue_()
        else:
            log.external.append(r.request.url)
            r.abort()

    ctx.route("**/*", route)
    pg = ctx.new_page()
    pg.on("console", lambda m: log.console_errors.append(m.text) if m.type == "error" else None)
    pg.on("requestfailed", lambda req: log.failed.append(f"{req.url} ({req.failure})"))
    pg.goto(url, wait_until="load")
    pg.wait_for_load_state("networkidle")
    if pg.evaluate("typeof window.MathJax !== 'undefined' && !!MathJax.startup"):
        pg.evaluate("MathJax.startup.promise")
    return ctx, pg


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


def survey_page(browser, url, schemes, width, axe_source, screenshots=None) -> dict:
    """Open ``url`` offline once, measure it in each colour mode of ``schemes`` in turn (and
    optionally screenshot it: ``screenshots`` maps a mode to its file), close it.

    The page is loaded in the first mode; each further mode is switched to in the same visit, as
    a reader's toggle does (the theme's ``data-theme`` and the ``prefers-color-scheme`` media
    feature both change). Returns ``{scheme: Survey}``; what the visit requested and logged is
    in each record.
    """
    schemes, screenshots = tuple(schemes), screenshots or {}
    log = Survey()
    ctx, pg = open_offline(browser, url, schemes[0], width, log)
    records = {}
    try:
        for scheme in schemes:
            record = Survey(external=log.external, failed=log.failed,
                            console_errors=log.console_errors)
            pg.emulate_media(color_scheme=scheme)
            pg.evaluate(f"document.documentElement.dataset.theme = '{scheme}';"
                        f"localStorage.setItem('theme', '{scheme}');")
            pg.evaluate(SETTLED)  # styles and the lab's canvases follow the mode
            record.theme = pg.evaluate("document.documentElement.dataset.theme")
            record.reading = pg.evaluate(READING)
            record.sideways = pg.evaluate(SIDEWAYS)
            record.see_through = pg.evaluate(SEE_THROUGH)
            if scheme in screenshots:
                screenshots[scheme].parent.mkdir(parents=True, exist_ok=True)
                pg.screenshot(path=str(screenshots[scheme]), full_page=True)
            if axe_source is not None:
                if not pg.evaluate("typeof window.axe !== 'undefined'"):
                    pg.add_script_tag(content=axe_source)
                record.axe = pg.evaluate(AXE_RUN)
            records[scheme] = record
    finally:
        ctx.close()
    return records
