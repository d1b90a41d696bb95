"""Sphinx extension: a form under each checked question's check cell, answered in the page.

An exercise notebook takes a question's answer in a code cell and checks it in the next one,
``pdlib.checks.choice("id", id)`` or ``pdlib.checks.number("id", id)``, which needs a kernel.
Under each such cell this extension puts a small form: radio buttons for a choice question's
options (``value`` the option's letter), a text field for a number, and a "Check" button. The
page checks the answer itself (``_static/questions.js``, with ``_static/sha256.js``) from the
payload of :mod:`pdlib.exercises.site_keys`, which holds hashes and sealed messages, never an
answer, and shows the notebook's own message in the form's ``role="status"`` element.

The forms stay hidden until the script mounts them, so a page without JavaScript shows no
button that does nothing. The single-page builder (the PDF edition) gets no forms: paper cannot
press a button. A check cell that names a question pdlib does not know, or checks it as the
wrong kind, is a warning (an error under ``-W``).
"""

from __future__ import annotations

import html
import json
import re

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util import logging

from pdlib.checks import QUESTIONS
from pdlib.exercises.site_keys import payload

logger = logging.getLogger(__name__)

CHECK_CALL = re.compile(r"""pdlib\.checks\.(choice|number)\(\s*["'](\w+)["']""")


def _cell_of(node: nodes.Node) -> nodes.Element | None:
    """The notebook cell (MyST-NB's ``div.cell`` container) that holds ``node``."""
    parent = node.parent
    while parent is not None:
        if isinstance(parent, nodes.container) and "cell" in parent.get("classes", []):
            return parent
        parent = parent.parent
    return None


def form_html(question_id: str) -> str:
    """The form of the question ``question_id`` (see the module docstring)."""
    question = QUESTIONS[question_id]
    data = payload(question_id)
    qid = html.escape(question_id)
    check = html.escape(json.dumps(data, ensure_ascii=False, separators=(",", ":")), quote=True)
    head = (
        f'<form class="checked-question" data-question="{qid}" data-check="{check}" '
        f"novalidate hidden>"
    )
    button = '<button type="submit" class="checked-question-check">Check</button>'
    status = '<p class="checked-question-result" role="status"></p>'
    if question.kind == "choice":
        options = "".join(
            f'<label class="checked-question-option"><input type="radio" name="cq-{qid}" '
            f'value="{html.escape(o)}"> ({html.escape(o)})</label>'
            for o in question.options
        )
        body = (
            f"<fieldset><legend>Check your answer in the page: choose one option.</legend>"
            f'<div class="checked-question-options">{options}</div></fieldset>'
        )
    else:
        unit = f" (in {html.escape(question.unit)})" if question.unit else ""
        body = (
            f'<label for="cq-{qid}-value">Check your answer in the page, a number{unit}:'
            f'</label> <input id="cq-{qid}-value" class="checked-question-value" type="text" '
            f'inputmode="decimal" autocomplete="off" spellcheck="false">'
        )
    return f'{head}{body}<div class="checked-question-actions">{button}</div>{status}</form>'


def _add_forms(app: Sphinx, doctree: nodes.document, docname: str) -> None:
    if app.builder.format != "html" or app.builder.name == "singlehtml":
        return
    seen = set()
    for block in list(doctree.findall(nodes.literal_block)):
        for kind, question_id in CHECK_CALL.findall(block.astext()):
            question = QUESTIONS.get(question_id)
            if question is None:
                logger.warning(
                    f"check cell names {question_id!r}, which is not a question of "
                    f"pdlib.checks.QUESTIONS",
                    location=block,
                )
                continue
            if question.kind != kind:
                logger.warning(
                    f"{question_id} is a {question.kind} question, checked with "
                    f"pdlib.checks.{kind}",
                    location=block,
                )
                continue
            cell = _cell_of(block)
            if cell is None or question_id in seen:
                continue  # a call quoted in prose, or a second check of the same question
            seen.add(question_id)
            cell.parent.insert(
                cell.parent.index(cell) + 1, nodes.raw("", form_html(question_id), format="html")
            )


def setup(app: Sphinx):
    app.connect("doctree-resolved", _add_forms)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
