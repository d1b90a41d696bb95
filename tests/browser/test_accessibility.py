"""Every page under axe-core's rules, in light and dark mode; every figure legible in both.

axe-core (npm, pinned in package-lock.json, installed by ``make install``) runs in each built
page during its survey (survey.py); a serious or critical violation fails. axe cannot see
inside images, so a second test reads every figure's pixels in dark mode: each is drawn on an
opaque background of its own, which keeps its dark text legible whatever the page's colours.
"""

from __future__ import annotations

import pytest
from test_site import PAGES


@pytest.mark.parametrize("scheme", ["light", "dark"])
@pytest.mark.parametrize("page", PAGES)
def test_no_serious_accessibility_violation(survey, page, scheme):
    seen = survey(page, scheme)
    assert seen.theme == scheme
    assert seen.axe == [], f"{page} ({scheme}): {seen.axe}"


@pytest.mark.parametrize("page", PAGES)
def test_every_figure_has_an_opaque_background_of_its_own(survey, page):
    assert survey(page, "dark").see_through == [], (
        f"figures without a background of their own on {page}: {survey(page, 'dark').see_through}"
    )


def test_the_figure_check_reads_figures(survey):
    """The check above is not vacuous: the chapters' figures are there to be read."""
    assert (
        sum(len(survey(p, "dark").reading["images"]) for p in PAGES if p.startswith("chapters/"))
        >= 20
    )
