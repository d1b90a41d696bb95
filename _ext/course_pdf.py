"""Sphinx extension: offer the course's PDF edition in every page's download menu, if it exists.

``make pdf`` writes the PDF edition to ``_build/pdf/`` (beside the full site's ``_build/html``;
a site built deeper in ``_build/``, as the public one is, finds it by looking upwards from its
output folder). When that file is there at build time, it is copied into the site
(``_downloads/``) and each page's download menu gains a link to it; when it is not, the site is
built exactly as before, so the strict site build never depends on the PDF. A change in whether
the PDF exists marks every page outdated, so an incremental build never leaves some pages with
the link and some without.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from sphinx.application import Sphinx

#: The PDF edition's file name, in ``_build/pdf/`` and in the site's ``_downloads/``.
PDF_NAME = "pd-control-course.pdf"


def _edition(app: Sphinx) -> Path | None:
    if app.builder.format != "html" or app.builder.name == "singlehtml":
        return None
    # the nearest pdf/ folder above the output: _build/pdf/ for every edition built in _build/
    for folder in Path(app.outdir).resolve().parents:
        path = folder / "pdf" / PDF_NAME
        if path.is_file():
            return path
    return None


def _outdated(app, env, added, changed, removed):
    has_pdf = _edition(app) is not None
    if getattr(env, "course_pdf_linked", None) == has_pdf:
        return []
    env.course_pdf_linked = has_pdf
    return sorted(env.found_docs)


def _add_button(app, pagename, templatename, context, doctree):
    if _edition(app) is None:
        return
    for group in context.get("header_buttons", []):
        if group.get("label") == "download-buttons":
            group["buttons"].append({
                "type": "link",
                "url": context["pathto"](f"_downloads/{PDF_NAME}", 1),
                "text": "course .pdf",
                "tooltip": "Download the whole course as one PDF (without solutions)",
                "icon": "fas fa-book",
                "label": "download-course-pdf-button",
            })


def _copy(app, exc):
    source = None if exc is not None else _edition(app)
    if source is not None:
        target = Path(app.outdir) / "_downloads" / PDF_NAME
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)


def setup(app: Sphinx):
    app.connect("env-get-outdated", _outdated)
    app.connect("html-page-context", _add_button, priority=600)  # after the theme's buttons (501)
    app.connect("build-finished", _copy)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
