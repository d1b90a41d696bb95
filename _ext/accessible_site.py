"""Sphinx extension: four fixes to the theme's and docutils' markup that axe-core flags.

Each is a textual edit of the written pages (idempotent, so every build can apply it to every
page):

1. The theme's search buttons are named "Search" by ``aria-label`` while they show "Search
   Ctrl+K"; a name that leaves out the visible text breaks WCAG 2.5.3 (label in name). Without
   the ``aria-label`` the button is named by what it shows.
2. The colour-mode button's three icons carry titles that Font Awesome turns into text inside
   the button, which its name "Color mode" does not contain. Without the titles the icons are
   decorative (Font Awesome marks them ``aria-hidden``) and the button keeps its name.
3. MyST-NB names the summary of every folded cell "Toggle hidden content" while it shows "Show
   code cell source"; without the ``aria-label`` it is named by what it shows.
4. docutils marks each bibliography entry ``doc-biblioentry`` inside a ``role="list"``; that
   role is deprecated and no longer counts as a list item, so the list has no items. Each entry
   becomes a ``listitem``.
"""

from __future__ import annotations

import re
from pathlib import Path

from sphinx.application import Sphinx

_EDITS = [
    (
        re.compile(
            r'(<button class="btn search-button-field search-button__button[^"]*" title="Search")'
            r' aria-label="Search"'
        ),
        r"\1",
    ),
    (re.compile(r'(<i class="theme-switch [^"]*" data-mode="\w+") +title="[^"]*"'), r"\1"),
    (re.compile(r'<summary aria-label="Toggle hidden content">'), "<summary>"),
    (
        re.compile(r'(<div class="citation" id="[^"]+") role="doc-biblioentry"'),
        r'\1 role="listitem"',
    ),
]


def _fix_pages(app: Sphinx, exc: Exception | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    outdir = Path(app.outdir)
    for page in outdir.rglob("*.html"):
        if "_static" in page.relative_to(outdir).parts:
            continue
        text = page.read_text(encoding="utf-8")
        fixed = text
        for pattern, replacement in _EDITS:
            fixed = pattern.sub(replacement, fixed)
        if fixed != text:
            page.write_text(fixed, encoding="utf-8")


def setup(app: Sphinx):
    app.connect("build-finished", _fix_pages, priority=800)  # before the offline audit (900)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
