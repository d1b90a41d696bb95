"""Where the browser tests find the built site and its pages (imported by the tests and by
``conftest.py``; fixtures stay in ``conftest.py``)."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
#: The full site (``make book``), which the browser tests visit.
SITE = ROOT / "_build" / "html"
SCREENSHOTS = ROOT / "_build" / "screenshots"
#: The public site (``make book SOLUTIONS=0``), the one `make publish` publishes.
PUBLIC = ROOT / "_build" / "public" / "html"
#: axe-core, installed by npm (``make install``).
AXE = ROOT / "node_modules" / "axe-core" / "axe.min.js"


def toc_pages() -> list[str]:
    """Every document of ``_toc.yml``, as a path relative to the site without suffix."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    pages = [toc["root"]]

    def walk(entries):
        for entry in entries or []:
            if "file" in entry:
                pages.append(entry["file"])
            walk(entry.get("sections"))

    for part in toc.get("parts", []):
        walk(part.get("chapters"))
    walk(toc.get("chapters"))
    return pages
