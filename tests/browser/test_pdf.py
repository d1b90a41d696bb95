"""The PDF edition (``make pdf``): every page of the course in it, formulas typeset, no solution.

The PDF is read back with poppler's ``pdftotext`` and ``pdfimages`` (Debian's poppler-utils);
without them the test is skipped, unless ``PDLIB_REQUIRE_BROWSER=1`` (set by CI) makes that a
failure.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import pytest
from built_site import ROOT, toc_pages

from pdlib.exercises.public import solution_text

PDF = ROOT / "_build" / "pdf" / "pd-control-course.pdf"
SINGLE_PAGE_IMAGES = ROOT / "_build" / "pdf-build" / "_build" / "singlehtml" / "_images"


def _poppler(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        reason = f"no {tool}: install Debian's poppler-utils to read the PDF edition"
        if os.environ.get("PDLIB_REQUIRE_BROWSER") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    return path


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _title(page: str) -> str:
    path = next(ROOT.glob(f"{page}.*"))
    if path.suffix == ".ipynb":
        source = "".join(json.loads(path.read_text())["cells"][0]["source"])
    else:
        source = path.read_text()
    return next(line[2:].strip() for line in source.splitlines() if line.startswith("# "))


@pytest.fixture(scope="module")
def pdf_text():
    if not PDF.is_file():
        pytest.fail(f"no PDF edition at {PDF}: run `make pdf` first")
    out = subprocess.run([_poppler("pdftotext"), "-enc", "UTF-8", str(PDF), "-"],
                         capture_output=True, text=True, check=True).stdout
    return _flat(out)


def test_every_page_of_the_course_is_in_the_pdf(pdf_text):
    missing = [page for page in toc_pages() if _flat(_title(page)) not in pdf_text]
    assert missing == [], f"pages missing from the PDF edition: {missing}"


def test_the_pdf_has_typeset_formulas_and_its_figures(pdf_text):
    # (code cells may hold TeX-like strings, sympy symbol names such as r"\dot{e}"; these may not)
    for raw in ("$$", "\\frac", "\\begin{"):
        assert raw not in pdf_text, f"untypeset TeX {raw!r} in the PDF edition"
    assert "ζ" in pdf_text and "ω" in pdf_text  # typeset symbols, read back as text
    listing = subprocess.run([_poppler("pdfimages"), "-list", str(PDF)],
                             capture_output=True, text=True, check=True).stdout.splitlines()[2:]
    figures = len(list(SINGLE_PAGE_IMAGES.glob("*.png")))  # the figures of the page it printed
    assert figures > 0 and len(listing) >= 0.8 * figures, (len(listing), figures)


def test_the_pdf_has_no_solution(pdf_text):
    leaked = [line for line in solution_text(ROOT / "exercises") if _flat(line) in pdf_text]
    assert leaked == [], f"solution lines in the PDF edition: {leaked[:5]}"
    assert "BEGIN SOLUTION" not in pdf_text


def test_the_site_links_the_pdf_edition(open_page):
    pg, _ = open_page("intro.html")
    link = pg.locator("a[href$='pd-control-course.pdf']")
    assert link.count() >= 1, "no link to the PDF edition in the download menu"
    response = pg.request.get(link.first.evaluate("a => a.href"))
    assert response.ok and response.body()[:5] == b"%PDF-"
