"""The published course (``make publish``, which ``make test`` runs after ``make test-public``).

Its site is a copy of the public edition, ``_build/public/html``.

Every launch, download and repository link of every page of the public site is resolved to the
file it opens, in ``_build/publish/`` (what the published branch holds) or in the site itself;
none holds a solution and none is a source notebook of ``exercises/``. Read from the files (no
browser needed, but run with the browser tests, after the builds).
"""

from __future__ import annotations

import html
import json
import re
import urllib.parse
from pathlib import Path

import nbformat
import pytest
from built_site import ROOT, toc_pages

from pdlib.exercises.public import find_solutions_in_site, solution_text
from pdlib.exercises.publish import PUBLIC_SITE as PUBLIC_SITE_FOLDER
from pdlib.exercises.publish import (
    is_install_cell,
    load_settings,
    package_version,
    student_options,
    wheel_url,
)
from pdlib.exercises.student import BEGIN, STUB, student_notebook, write_student_versions

PUBLISHED = ROOT / "_build" / "publish"
SITE = PUBLISHED / "site"
PUBLIC_SITE = ROOT / PUBLIC_SITE_FOLDER
SETTINGS = load_settings(ROOT)
PAGES = toc_pages()
NOTEBOOK_PAGES = [p for p in PAGES if (ROOT / f"{p}.ipynb").is_file()]
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))
SECRET = solution_text(ROOT / "exercises")
COLAB = re.compile(r"^https://colab\.research\.google\.com/github/([^/]+/[^/]+)/blob/([^/]+)/(.+)$")
BINDER = re.compile(r"^https://mybinder\.org/v2/gh/([^/]+/[^/]+)/([^/?]+)\?(.+)$")
REPOSITORY = re.compile(rf"^{re.escape(SETTINGS.repository)}(?:/(?:blob|tree)/([^/]+)/(.*))?/?$")


@pytest.fixture(scope="module", autouse=True)
def published():
    if not (SITE / "index.html").is_file():
        pytest.fail("no published course in _build/publish: run `make publish`")


def hrefs(page: str) -> list[str]:
    text = (SITE / f"{page}.html").read_text(encoding="utf-8")
    return [html.unescape(h) for h in re.findall(r"<a\b[^>]*?\bhref=\"([^\"]*)\"", text)]


def readable(path: Path) -> str:
    if path.suffix == ".ipynb":
        return "\n".join(c.source for c in nbformat.read(path, as_version=4).cells)
    return path.read_text(encoding="utf-8", errors="replace")


def resolve(page: str, href: str) -> tuple[str, Path] | None:
    """(kind, the file or folder the link opens) for a launch, repository or download link."""
    if match := COLAB.match(href):
        repo, branch, path = match.groups()
        kind = "launch"
    elif match := BINDER.match(href):
        repo, branch = match.groups()[:2]
        path = urllib.parse.parse_qs(match.group(3))["urlpath"][0].removeprefix("lab/tree/")
        kind = "launch"
    elif match := REPOSITORY.match(href):
        repo, (branch, path) = SETTINGS.owner_repo, match.groups()
        branch, path, kind = branch or SETTINGS.branch, path or "", "repository"
    elif (
        "mybinder.org" in href
        or "colab.research.google.com" in href
        or f"/{SETTINGS.owner_repo}" in href
    ):
        raise AssertionError(f"{page}: a launch or repository link of another form: {href}")
    elif not href.startswith(("http:", "https:", "mailto:", "#")) and (
        "_downloads/" in href
        or "_sources/" in href
        or href.split("#")[0].endswith((".ipynb", ".pdf"))
    ):
        target = (SITE / page).parent / urllib.parse.unquote(href.split("#")[0].split("?")[0])
        return "download", target.resolve()
    else:
        return None
    assert (repo, branch) == (SETTINGS.owner_repo, SETTINGS.branch), (page, href)
    assert path == "" or path.startswith("notebooks/"), (
        f"{page}: {href} opens {path}, not notebooks/"
    )
    return kind, PUBLISHED / path


@pytest.mark.parametrize("page", PAGES)
def test_every_link_opens_a_published_file_without_solutions(page):
    opened = {}
    for href in hrefs(page):
        found = resolve(page, href)  # a launch or repository link outside notebooks/ fails here
        if found:
            kind, target = found
            assert target.exists(), f"{page}: {href} opens {target}, which is not there"
            assert target == PUBLISHED or target.is_relative_to(PUBLISHED), (page, href)
            opened.setdefault(kind, []).append(target)
            if target.is_file() and target.suffix in (".ipynb", ".html", ".md", ".py", ".txt"):
                text = readable(target)
                assert not [line for line in SECRET if line in text], (
                    f"{page}: {href} shows a solution"
                )
                assert BEGIN not in text, f"{page}: {href} shows a solution region"
    assert set(opened.get("repository", [])) == {PUBLISHED}, (page, opened.get("repository"))
    assert (PUBLISHED / "notebooks").is_dir() and (PUBLISHED / "requirements.txt").is_file()
    if page in NOTEBOOK_PAGES:  # a Binder and a Colab button, both opening the published notebook
        assert opened["launch"] == [PUBLISHED / "notebooks" / f"{page}.ipynb"] * 2, opened["launch"]
        assert is_install_cell(nbformat.read(opened["launch"][0], as_version=4).cells[0])
        assert any(t.name == f"{Path(page).name}.ipynb" for t in opened["download"])
    else:
        assert "launch" not in opened, (page, opened)


@pytest.mark.parametrize("path", EXERCISES, ids=lambda p: p.name)
def test_the_exercise_page_offers_the_published_student_version(path):
    page = f"exercises/{path.stem}"
    downloads = [
        t
        for href in hrefs(page)
        if (found := resolve(page, href)) and found[0] == "download"
        for t in [found[1]]
        if "_downloads" in t.parts and t.suffix == ".ipynb"
    ]
    assert len({d.read_bytes() for d in downloads}) == 1, downloads
    offered = nbformat.read(downloads[0], as_version=4)
    assert offered == nbformat.read(PUBLISHED / "notebooks" / "exercises" / path.name, as_version=4)


def test_the_published_notebooks_are_the_student_versions(tmp_path):
    """Each published exercise notebook is, cell for cell, its student version with the install
    cell first: what tests/test_exercise_notebooks.py grades (every check and question 'not
    attempted'), written by the same write_student_versions with publish.yml's options."""
    url = wheel_url(SETTINGS, package_version(ROOT))
    graded = write_student_versions(ROOT / "exercises", tmp_path, **student_options(ROOT))
    assert [p.name for p in graded] == [p.name for p in EXERCISES]
    for path in EXERCISES:
        nb = nbformat.read(PUBLISHED / "notebooks" / "exercises" / path.name, as_version=4)
        assert is_install_cell(nb.cells[0]) and repr(url) in nb.cells[0].source
        expected = student_notebook(
            nbformat.read(path, as_version=4), str(path), site_url=SETTINGS.site_url
        )
        assert nb.cells[1:] == expected.cells, path.name
        assert nb.cells == nbformat.read(tmp_path / path.name, as_version=4).cells, path.name
        assert STUB in readable(PUBLISHED / "notebooks" / "exercises" / path.name)


def test_nothing_published_holds_a_solution():
    assert find_solutions_in_site(SITE, ROOT / "exercises") == []
    assert find_solutions_in_site(PUBLISHED / "notebooks", ROOT / "exercises") == []
    notebooks = sorted((PUBLISHED / "notebooks").rglob("*.ipynb"))
    assert len(notebooks) == len(NOTEBOOK_PAGES) and all(
        is_install_cell(nbformat.read(p, as_version=4).cells[0]) for p in notebooks
    )


def test_the_published_site_is_the_public_edition():
    """A copy of the public edition in _build/public/html, file for file (and .nojekyll)."""
    assert (PUBLIC_SITE / "index.html").is_file(), "no public edition: run `make book SOLUTIONS=0`"
    public = {p.relative_to(PUBLIC_SITE) for p in PUBLIC_SITE.rglob("*") if p.is_file()}
    published = {p.relative_to(SITE) for p in SITE.rglob("*") if p.is_file()} - {Path(".nojekyll")}
    assert published == public, sorted(published ^ public)[:10]
    differ = [
        str(rel)
        for rel in sorted(public)
        if (SITE / rel).read_bytes() != (PUBLIC_SITE / rel).read_bytes()
    ]
    assert not differ, differ[:10]


def test_the_published_site_is_the_public_build_of_this_run():
    """Built from the latest staging of the public sources (make test-public).

    The site carries publish.yml's address."""
    stage = ROOT / "_build" / "public" / "src"
    assert (stage / "_config.yml").is_file(), "no staged public sources: run `make test-public`"
    assert (SITE / "intro.html").stat().st_mtime >= (stage / "_config.yml").stat().st_mtime
    compared = 0
    for source in sorted((SITE / "_sources").rglob("*")):
        rel = source.relative_to(SITE / "_sources")
        staged = stage / rel
        if source.is_file() and staged.is_file():
            assert source.read_bytes() == staged.read_bytes(), (
                f"{rel} differs from the staged source"
            )
            compared += 1
    assert compared >= len(PAGES) - 1
    page = (SITE / "chapters" / f"{Path(NOTEBOOK_PAGES[0]).name}.html").read_text()
    assert f'<link rel="canonical" href="{SETTINGS.site_url}/chapters/' in page
    exercise = json.loads((SITE / "_sources" / "exercises" / EXERCISES[0].name).read_text())
    assert not any(BEGIN in "".join(c["source"]) for c in exercise["cells"])


def test_the_link_check_rejects_what_would_open_a_source_or_another_place():
    repo, branch = SETTINGS.owner_repo, SETTINGS.branch
    for href in (
        f"https://colab.research.google.com/github/{repo}/blob/{branch}/exercises/a.ipynb",
        f"https://colab.research.google.com/github/{repo}/blob/main/notebooks/exercises/a.ipynb",
        f"https://mybinder.org/v2/gh/{repo}/{branch}?urlpath=lab/tree/exercises/a.ipynb",
        f"https://mybinder.org/v2/gh/someone/else/{branch}?urlpath=lab/tree/notebooks/a.ipynb",
        f"{SETTINGS.repository}/blob/{branch}/exercises/a.ipynb",
        f"{SETTINGS.repository}/edit/main/exercises/a.ipynb",
    ):
        with pytest.raises(AssertionError):
            resolve("chapters/x", href)
    assert resolve("chapters/x", f"{SETTINGS.repository}/tree/{branch}/notebooks/chapters") == (
        "repository",
        PUBLISHED / "notebooks" / "chapters",
    )
    assert resolve("chapters/x", "https://doi.org/10.1000/x") is None
