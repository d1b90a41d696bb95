"""The built site as readers meet it, in a real browser (Debian's Chromium driven by Playwright)."""

from __future__ import annotations

import json
import re

import pytest
from built_site import ROOT, SCREENSHOTS, SITE, toc_pages

PAGES = toc_pages()
CHAPTERS = [p for p in PAGES if p.startswith("chapters/")]
EXERCISES = [p for p in PAGES if p.startswith("exercises/")]


def html_path(page: str) -> str:
    return "index.html" if page == PAGES[0] else f"{page}.html"


@pytest.mark.parametrize("page", PAGES)
def test_page_reads_cleanly_offline_with_typeset_math_and_described_figures(survey, page):
    """No errors, nothing from the network, all TeX typeset, figures described."""
    seen = survey(page)
    assert seen.external == [], f"requests outside localhost: {seen.external}"
    assert seen.failed == [], f"failed requests: {seen.failed}"
    assert seen.console_errors == [], f"console errors: {seen.console_errors}"
    reading = seen.reading
    assert reading["h1"] >= 1
    # prose only: code cells may legitimately contain TeX strings (sympy symbol names)
    for raw in ("$$", "\\frac", "\\begin{", "\\dot", "\\sqrt", "\\varepsilon"):
        assert raw not in reading["prose"], f"untypeset TeX {raw!r} on {page}"
    assert reading["typeset"] >= reading["math"] and reading["merror"] == 0
    too_wide = reading["tooWide"]
    assert too_wide == [], f"display equations wider than the page on {page}: {too_wide}"
    for img in reading["images"]:
        assert img["loaded"], f"{img['src']} did not load"
        alt = img["alt"].strip()
        meaningful = (len(alt) >= 12 and not re.search(r"\.(png|svg|jpe?g)$", alt)
                      and not alt.startswith("_"))
        assert meaningful, f"{img['src']} on {page} has no meaningful alt text: {alt!r}"


@pytest.mark.parametrize("width", [390, 1280])
@pytest.mark.parametrize("page", PAGES)
def test_no_page_scrolls_sideways(survey, page, width):
    """The page fits the viewport; what is wider (long formulas, outputs) scrolls in its own box."""
    found = survey(page, width=width).sideways
    assert found["scrollWidth"] <= found["page"], f"{page} scrolls sideways at {width} px: {found}"
    sticking = found["sticking"]
    assert sticking == [], f"{page} at {width} px: cut off at the right edge: {sticking}"
    assert found["unscrollable"] == [], (
        f"{page} at {width} px: wide boxes that do not scroll: {found}"
    )


def test_the_sideways_check_sees_wide_boxes(survey):
    """On a phone some formula or output is wider than the page: the check above can see one."""
    assert sum(survey(page, width=390).sideways["wide"] for page in PAGES) > 0


@pytest.mark.parametrize("scheme", ["light", "dark"])
@pytest.mark.parametrize("page", CHAPTERS)
def test_screenshots_light_and_dark(survey, page, scheme):
    seen = survey(page, scheme)
    assert seen.theme == scheme
    shot = SCREENSHOTS / f"{page.split('/')[-1]}-{scheme}.jpg"
    assert shot.stat().st_size > 10_000


@pytest.mark.parametrize("page", EXERCISES)
def test_solution_toggle_opens_and_closes(open_page, page):
    pg, _ = open_page(html_path(page))
    toggles = pg.locator("main details.hide")
    assert toggles.count() >= 1, "no collapsed solution on the page"
    first = toggles.first
    assert first.evaluate("el => !el.open")
    code = first.locator("pre").first
    assert not code.is_visible()
    first.locator("summary").click()
    assert first.evaluate("el => el.open") and code.is_visible()
    assert "### BEGIN SOLUTION" in code.inner_text()  # a function or a checked answer
    assert any("def " in t for t in toggles.locator("pre").all_text_contents())
    first.locator("summary").click()
    assert first.evaluate("el => !el.open") and not code.is_visible()


@pytest.mark.parametrize("page", EXERCISES)
def test_student_notebook_download_has_no_solutions(open_page, page):
    pg, _ = open_page(html_path(page))
    link = pg.locator("main a[href$='.ipynb']").filter(has_text="student version")
    assert link.count() == 1
    href = link.first.evaluate("a => a.href")
    response = pg.request.get(href)
    assert response.ok
    nb = json.loads(response.body())
    source = "\n".join("".join(c["source"]) for c in nb["cells"])
    assert "### BEGIN SOLUTION" not in source
    assert 'raise NotImplementedError("write your solution here")' in source
    assert all(not c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code")


def test_search_finds_a_chapter_by_a_word_in_its_body(open_page):
    word = "discriminant"  # in the body of chapter 1, not in its title
    assert word in (ROOT / "chapters" / "01_spring_mass.ipynb").read_text()
    pg, _ = open_page(f"search.html?q={word}")
    pg.wait_for_selector("#search-results ul.search li", timeout=20_000)
    links = pg.locator("#search-results ul.search li a").evaluate_all("els => els.map(e => e.href)")
    assert any("chapters/01_spring_mass.html" in href for href in links), links


def test_chapters_and_exercises_link_each_other(survey):
    for page in EXERCISES:
        assert any("chapters/" in href for href in survey(page).reading["links"]), page
    linked = set()
    for page in CHAPTERS:
        hrefs = [h for h in survey(page).reading["links"] if "exercises/" in h]
        linked |= {h.split("exercises/")[1].split(".html")[0] for h in hrefs}
    assert {p.split("/")[1] for p in EXERCISES} <= linked


def test_embedded_animation_plays(open_page):
    site = SITE
    pages = [p for p in CHAPTERS if 'class="animation"' in (site / html_path(p)).read_text()]
    assert pages, "no chapter embeds an animation"
    pg, log = open_page(html_path(pages[0]))
    anim = pg.locator("article .animation").first
    frame = anim.locator("img").first
    first_src = frame.get_attribute("src")
    anim.locator("button[title='Play']").first.click()
    pg.wait_for_timeout(1500)
    assert frame.get_attribute("src") != first_src, "the animation did not advance"
    assert log.external == [] and log.console_errors == []


def test_launch_and_download_buttons(open_page):
    import yaml

    place = yaml.safe_load((ROOT / "publish.yml").read_text())  # the one setting
    owner_repo = place["repository"].split("github.com/")[1]
    page = CHAPTERS[0]
    pg, _ = open_page(html_path(page))
    hrefs = pg.locator("a").evaluate_all("els => els.map(e => e.href)")
    binder = [h for h in hrefs if "mybinder.org" in h]
    colab = [h for h in hrefs if "colab.research.google.com" in h]
    assert binder and owner_repo in binder[0] and f"{page}.ipynb" in binder[0], binder
    assert colab and owner_repo in colab[0] and f"{page}.ipynb" in colab[0], colab
    for link in (binder[0], colab[0]):  # the published student notebook on the published branch
        assert f"notebooks/{page}.ipynb" in link and place["branch"] in link, link
    ipynb = [h for h in hrefs if h.endswith(f"{page.split('/')[-1]}.ipynb") and "_sources" in h]
    assert ipynb, "no download .ipynb button"
    nb = json.loads(pg.request.get(ipynb[0]).body())
    assert nb["nbformat"] == 4 and nb["cells"]
