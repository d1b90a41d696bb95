"""Print the single-page HTML build of the course to one PDF with Debian's Chromium.

Usage: ``python _ext/print_pdf.py SINGLE_PAGE.html OUT.pdf`` (``make pdf`` runs it). The page is
opened from disk with the network blocked, MathJax is given time to typeset every formula (its
startup promise resolves when the whole page is done), and Chromium's own print engine writes
the PDF, with the site's print style sheet (no navigation, no buttons).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

CHROMIUM = os.environ.get("PDLIB_CHROMIUM", "/usr/bin/chromium")


def print_pdf(page: Path, out: Path) -> None:
    from playwright.sync_api import sync_playwright

    if not page.is_file():
        raise SystemExit(f"print_pdf: no page {page}: build it first (make pdf)")
    out.parent.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM,
                                     args=["--no-sandbox", "--disable-gpu"])
        context = browser.new_context()
        local = ("file:", "data:", "blob:")
        context.route("**/*", lambda r: r.continue_() if r.request.url.startswith(local)
                      else r.abort())
        tab = context.new_page()
        # the page holds every figure and animation of the course: on a busy machine it takes
        # longer than playwright's default 30 s to load
        tab.goto(page.resolve().as_uri(), wait_until="load", timeout=600_000)
        if not tab.evaluate("typeof window.MathJax !== 'undefined' && !!MathJax.startup"):
            raise SystemExit("print_pdf: MathJax did not load, the formulas would print as TeX")
        tab.evaluate("MathJax.startup.promise")
        tab.evaluate("document.documentElement.dataset.theme = 'light'")
        tab.emulate_media(media="print")
        tab.pdf(path=str(out), format="A4", print_background=True, outline=True, tagged=True,
                margin={"top": "16mm", "bottom": "16mm", "left": "14mm", "right": "14mm"})
        browser.close()


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print_pdf(Path(sys.argv[1]), Path(sys.argv[2]))
    print(f"wrote {sys.argv[2]}")
