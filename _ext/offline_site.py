"""Sphinx extension: keep the built book self-contained (readable offline).

1. Jupyter Book always loads ``sphinx_thebe``, which writes the CDN address of
   the Thebe bundle into every page (and ships JS that would fetch it). This
   book has no live-code launcher (``launch_buttons.thebe: false``), so the
   extension's hooks and assets are removed here.  If Thebe is ever wanted,
   delete this step -- but Thebe needs a network connection anyway.
2. After the build, every HTML page is scanned for scripts, stylesheets,
   preloads or fonts that would be fetched from ``http(s)://``; each one is
   reported as a Sphinx warning, so the strict build (``-W``) fails on them.
   Plain hyperlinks (``<a href="https://...">``) are fine and are not flagged.
3. ``sphinx-mathjax-offline`` copies all of MathJax, including ``latest.js``,
   a loader whose only job is to fetch MathJax from public CDNs. No page uses
   it (pages load ``_static/mathjax/tex-chtml.js``), so it is deleted.
"""

from __future__ import annotations

import re
from pathlib import Path

from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)

# Remote resources a browser would *load* (not merely link to).
_REMOTE_LOADS = [
    re.compile(r"<script\b[^>]*\bsrc\s*=\s*[\"']?(?:https?:)?//", re.I),
    re.compile(
        r"<link\b(?=[^>]*\brel\s*=\s*[\"']?(?:stylesheet|preload|modulepreload|icon))"
        r"[^>]*\bhref\s*=\s*[\"']?(?:https?:)?//",
        re.I,
    ),
    re.compile(
        r"<(?:img|iframe|audio|video|source|embed)\b[^>]*\bsrc\s*=\s*[\"']?(?:https?:)?//", re.I
    ),
    re.compile(r"@import\s+(?:url\()?\s*[\"']?(?:https?:)?//", re.I),
    re.compile(r"url\(\s*[\"']?(?:https?:)?//", re.I),
    # Well-known CDNs mentioned anywhere (e.g. in inline loader scripts).
    re.compile(
        r"\b(?:cdn\.jsdelivr\.net|unpkg\.com|cdnjs\.cloudflare\.com|"
        r"fonts\.googleapis\.com|fonts\.gstatic\.com|ajax\.googleapis\.com)\b",
        re.I,
    ),
]


def _remove_thebe(app: Sphinx, config) -> None:
    for listeners in app.events.listeners.values():
        for listener in list(listeners):
            if getattr(listener.handler, "__module__", "").startswith("sphinx_thebe"):
                app.disconnect(listener.id)
    app.registry.css_files[:] = [
        (name, attrs) for name, attrs in app.registry.css_files if name != "sphinx-thebe.css"
    ]


def _audit_html(app: Sphinx, exc: Exception | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    outdir = Path(app.outdir)
    (outdir / "_static" / "mathjax" / "latest.js").unlink(missing_ok=True)
    for page in sorted(outdir.rglob("*.html")):
        if "_static" in page.relative_to(outdir).parts:
            continue  # vendored theme/MathJax templates, not pages
        text = page.read_text(encoding="utf-8", errors="replace")
        reported = set()
        for pattern in _REMOTE_LOADS:
            for match in pattern.finditer(text):
                line = text.count("\n", 0, match.start()) + 1
                if line in reported:
                    continue
                reported.add(line)
                snippet = text[match.start() : match.start() + 120].splitlines()[0]
                logger.warning(
                    "page loads a remote resource (the book must work offline): %s",
                    snippet,
                    location=f"{page}:{line}",
                    type="offline_site",
                )


def setup(app: Sphinx):
    # config-inited fires after every extension's setup(), so sphinx_thebe's
    # listeners exist by then whatever the extension order.
    app.connect("config-inited", _remove_thebe)
    app.connect("build-finished", _audit_html, priority=900)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
