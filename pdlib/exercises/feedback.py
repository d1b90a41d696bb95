"""Feedback to hand back: per submission, the notebook as it ran and an HTML page of it.

The page (:func:`write_feedback`) shows each item's status, points and message above the
executed notebook, with long outputs cut (:func:`shown_notebook`) and nothing loaded from
another address (:func:`offline_page`).
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import nbformat

from .report import SYMBOLS, NotebookResult, Report


def _safe_name(text: str) -> str:
    name = re.sub(r"[^\w.-]+", "_", text).lstrip(".") or "_"
    return name[:120]


def feedback_header(nb: NotebookResult) -> str:
    """The HTML header of a feedback page: each item's status, points and message.

    Every piece of text that comes from the submission is escaped.
    """
    esc = html.escape
    rows = "".join(
        f"<tr><td><code>{esc(name)}</code></td>"
        f"<td>{esc(SYMBOLS.get(e.status, '?'))} {esc(e.status)}</td>"
        f"<td>{e.points}/{e.max_points}</td>"
        f"<td><pre>{esc(_cut(e.message, MESSAGE_CHARS))}</pre></td></tr>"
        for name, e in nb.items().items())
    note = f"<p>{esc(nb.status)}: {esc(nb.note)}</p>" if nb.note or nb.status != "completed" else ""
    return (f'<div class="pdlib-feedback" style="margin:1em;padding:1em;border:2px solid #888">'
            f"<h2>Feedback: {esc(nb.notebook or Path(nb.path).stem)} ({esc(nb.student)})</h2>"
            f"<p>Points: {nb.points}/{nb.max_points}</p>{note}"
            f'<table border="1" cellpadding="4"><tr><th>exercise</th><th>status</th>'
            f"<th>points</th><th>message</th></tr>{rows}</table></div>")


#: Characters of one output (a stream, a text or HTML result) shown on a feedback page.
OUTPUT_CHARS = 20_000
#: Outputs of one cell shown on a feedback page; the rest are counted.
OUTPUTS_PER_CELL = 30
#: Bytes of one image shown on a feedback page (base64 text).
IMAGE_CHARS = 2 * 1024**2
#: Characters of one item's message in a feedback page's header.
MESSAGE_CHARS = 5_000
_REMOTE = re.compile(r"^\s*(?:[a-z][a-z0-9+.-]*:)?//", re.I)


def _cut(text: str, limit: int) -> str:
    if len(text) <= limit:
        return text
    return text[:limit] + f"\n… ({len(text) - limit} more characters not shown)"


def shown_notebook(node: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """A copy of an executed notebook with its long outputs cut, for a feedback page.

    A stream or text output keeps its first :data:`OUTPUT_CHARS` characters, a cell its first
    :data:`OUTPUTS_PER_CELL` outputs, an image up to :data:`IMAGE_CHARS`; what is cut is said.
    """
    node = nbformat.from_dict(json.loads(json.dumps(node)))
    for cell in node.cells:
        outputs = cell.get("outputs") if cell.get("cell_type") == "code" else None
        if not outputs:
            continue
        if len(outputs) > OUTPUTS_PER_CELL:
            more = len(outputs) - OUTPUTS_PER_CELL
            del outputs[OUTPUTS_PER_CELL:]
            outputs.append(nbformat.v4.new_output(
                "stream", name="stdout", text=f"… ({more} more outputs not shown)\n"))
        for out in outputs:
            if out.get("output_type") == "stream":
                out["text"] = _cut("".join(out.get("text", "")), OUTPUT_CHARS)
            elif out.get("output_type") == "error":
                out["traceback"] = [_cut(line, OUTPUT_CHARS)
                                    for line in out.get("traceback", [])[-50:]]
            data = out.get("data")
            if not isinstance(data, dict):
                continue
            for mime in list(data):
                value = data[mime] if isinstance(data[mime], str) else "".join(data[mime]) \
                    if isinstance(data[mime], list) else json.dumps(data[mime])
                if mime.startswith("image/") and len(value) > IMAGE_CHARS:
                    del data[mime]
                    data.setdefault("text/plain", f"(an image of {len(value)} bytes, not shown)")
                elif mime == "text/html" and len(value) > OUTPUT_CHARS:
                    del data[mime]  # cut HTML would be broken markup: its text stands for it
                elif not mime.startswith("image/") and len(value) > OUTPUT_CHARS:
                    data[mime] = _cut(value, OUTPUT_CHARS)
    return node


def offline_page(page: str) -> str:
    """``page`` with nothing left that a browser would fetch from elsewhere.

    nbconvert's page loads require.js, MathJax and mermaid from a CDN; every ``<script>`` goes
    (a feedback page needs none, and math stays as TeX), as does every stylesheet or frame from
    another address. A link to another address keeps its text, and shows the address in its
    ``title``; any other ``src`` or ``href`` to one is dropped.
    """
    from bs4 import BeautifulSoup, Comment  # nbconvert's own dependency

    soup = BeautifulSoup(page, "html.parser")
    for tag in soup.find_all(["script", "iframe", "object", "embed", "base"]):
        tag.decompose()
    for comment in soup.find_all(string=lambda text: isinstance(text, Comment)):
        comment.extract()
    for tag in soup.find_all(True):
        for attr in [a for a in tag.attrs if a.lower() in ("src", "href", "srcset", "action",
                                                             "poster", "data", "formaction")]:
            value = tag.attrs[attr]
            value = " ".join(value) if isinstance(value, list) else str(value)
            if _REMOTE.match(value) or attr.lower() == "srcset":
                if tag.name == "link":
                    tag.decompose()
                    break
                if tag.name == "a" and attr.lower() == "href":
                    tag["title"] = value
                del tag.attrs[attr]
    for style in soup.find_all("style"):
        text = style.string or ""
        if re.search(r"url\(\s*['\"]?\s*(?:[a-z]+:)?//|@import", text, re.I):
            style.string = re.sub(r"@import[^;]*;", "",
                                  re.sub(r"url\(\s*['\"]?\s*(?:[a-z]+:)?//[^)]*\)", "none",
                                         text, flags=re.I), flags=re.I)
    return str(soup)


def write_feedback(report: Report, folder) -> list[Path]:
    """Write, per submission, ``folder/<student>/<notebook>.ipynb`` and ``.html``.

    The notebook is the submission as it ran, with its outputs; the HTML page (nbconvert) shows
    it, its long outputs cut (:func:`shown_notebook`), under a header with each exercise's
    status, points and message. The page works offline: nothing in it loads from another
    address (:func:`offline_page`), and math shows as TeX. A student's second copy of a
    notebook gets ``-2`` after its name. Returns the paths written.
    """
    from nbconvert import HTMLExporter  # slow to import; only needed here

    exporter = HTMLExporter()
    exporter.sanitize_html = True  # outputs may hold the student's own HTML and scripts
    folder = Path(folder)
    written, used = [], set()
    for nb in report.notebooks:
        student = _safe_name(nb.student)
        stem = _safe_name(nb.notebook or Path(nb.path).stem)
        name, n = stem, 1
        while (student, name) in used:
            n += 1
            name = f"{stem}-{n}"
        used.add((student, name))
        target = folder / student
        target.mkdir(parents=True, exist_ok=True)
        try:
            node = (nbformat.reads(nb.executed, as_version=4) if nb.executed
                    else nbformat.v4.new_notebook())
        except Exception:  # the executed notebook is the submission's own work: not trusted
            node = nbformat.v4.new_notebook()
        if nb.executed:
            (target / f"{name}.ipynb").write_text(nb.executed, encoding="utf-8")
            written.append(target / f"{name}.ipynb")
        try:
            body, _ = exporter.from_notebook_node(shown_notebook(node))
        except Exception as exc:
            body = (f"<html><body><p>The notebook could not be shown: "
                    f"{html.escape(type(exc).__name__)}</p></body></html>")
        match = re.search(r"<body[^>]*>", body)
        at = match.end() if match else 0
        page = offline_page(body[:at] + feedback_header(nb) + body[at:])
        (target / f"{name}.html").write_text(page, encoding="utf-8")
        written.append(target / f"{name}.html")
    return written
