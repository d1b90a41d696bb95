"""pdlib.exercises.site_keys: the static site's checked questions, judged from hashes alone.

Every verdict the payload gives is held against the notebook's own check,
:meth:`pdlib.checks.Question.judge`, and the grid against a brute-force search for the nearest
place; the payload is searched for anything that would give an answer away.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from pdlib.checks import QUESTIONS
from pdlib.checks.questions import key
from pdlib.exercises import site_keys as sk

ROOT = Path(__file__).resolve().parents[1]
CHOICES = [q for q in QUESTIONS.values() if q.kind == "choice"]
NUMBERS = [q for q in QUESTIONS.values() if q.kind == "number"]


def _ids(questions):
    return [q.id for q in questions]


def test_the_page_s_hash_is_the_checks_key():
    for question in QUESTIONS.values():
        for text in (*question.options, "a", "+12", "zero", "é ✔"):
            assert sk.salted(question.id, text) == key(question.id, text)


def _nearest_place(value: float, rtol: float) -> int:
    """Brute force: the integer q whose (1 + rtol)^q is nearest to |value| in log terms."""
    step = math.log1p(rtol)
    guess = int(math.log(abs(value)) / step)
    return min(range(guess - 3, guess + 4), key=lambda q: abs(math.log(abs(value)) - q * step))


def test_grid_token_is_the_nearest_place_of_the_log_grid():
    rng = np.random.default_rng(23)
    for rtol in (1e-3, 5e-3, 0.05):
        for value in rng.lognormal(0.0, 8.0, 400) * rng.choice([-1.0, 1.0], 400):
            token = sk.grid_token(value, rtol, 0.0)
            assert token[0] == ("-" if value < 0 else "+")
            assert int(token[1:]) == _nearest_place(value, rtol)


def test_grid_token_puts_everything_within_atol_at_zero():
    assert sk.grid_token(0.0, 1e-3, 0.0) == sk.grid_token(-0.0, 1e-3, 0.0) == "zero"
    assert sk.grid_token(1e-3, 1e-3, 1e-3) == sk.grid_token(-1e-4, 1e-3, 1e-3) == "zero"
    assert sk.grid_token(1.001e-3, 1e-3, 1e-3) != "zero"
    assert sk.near_tokens(5e-4, 1e-3, 1e-3) == ["zero"]


@pytest.mark.parametrize(
    "args, message",
    [
        ((math.inf, 1e-3, 0.0), "value must be finite"),
        ((math.nan, 1e-3, 0.0), "value must be finite"),
        ((1.0, 0.0, 0.0), "rtol must be > 0"),
        ((1.0, -1e-3, 0.0), "rtol must be > 0"),
        ((1.0, 1e-3, -1.0), "atol must be >= 0"),
    ],
)
def test_grid_token_refuses_bad_input_naming_the_rule(args, message):
    with pytest.raises(ValueError, match=message):
        sk.grid_token(*args)


@pytest.mark.parametrize("question", NUMBERS, ids=_ids(NUMBERS))
def test_a_number_within_rtol_over_3_passes_and_3_rtol_away_fails(question):
    data = sk.payload(question.id)
    reference, rtol = question.expected(), question.rtol
    for factor in (1.0, 1 + rtol / 3, 1 - rtol / 3):
        value = reference * factor
        assert question.judge(value).status == "passed"  # the notebook agrees
        status, message = sk.site_verdict(data, value)
        assert status == "passed", (value, message)
        assert message == question.judge(value).message
    for factor in (1 + 3 * rtol, 1 - 3 * rtol):
        value = reference * factor
        assert question.judge(value).status == "failed"
        status, message = sk.site_verdict(data, value)
        assert status == "failed", (value, message)
        assert message == question.judge(value).message


@pytest.mark.parametrize("question", NUMBERS, ids=_ids(NUMBERS))
def test_a_number_fails_3_rtol_away_whatever_its_leading_digit(question):
    """The grid is relative everywhere: the same test at many scales and both signs."""
    rtol = question.rtol
    data = dict(sk.payload(question.id))
    for scale in (1.0, 1.9, 9.99, 1e-7, 3.3e12):
        for sign in (1.0, -1.0):
            reference = sign * scale
            data["keys"] = [sk.salted(question.id, t) for t in sk.near_tokens(reference, rtol, 0.0)]
            data["atol"] = 0.0
            for factor in (1.0, 1 + rtol / 3, 1 - rtol / 3):
                assert sk.site_verdict(data, reference * factor)[0] == "passed"
            for factor in (1 + 3 * rtol, 1 - 3 * rtol, -1.0):
                assert sk.site_verdict(data, reference * factor)[0] == "failed"


@pytest.mark.parametrize("question", NUMBERS, ids=_ids(NUMBERS))
def test_a_known_wrong_number_gets_the_notebook_s_hint(question):
    data = sk.payload(question.id)
    for hint in question.hints:
        value = hint.resolve()
        verdict = question.judge(value)
        assert verdict.status == "failed" and hint.hint in verdict.message
        assert sk.site_verdict(data, value) == ("failed", verdict.message)


@pytest.mark.parametrize("question", NUMBERS, ids=_ids(NUMBERS))
def test_a_plain_wrong_number_gets_the_notebook_s_message(question):
    data = sk.payload(question.id)
    rng = np.random.default_rng(5)
    for value in question.expected() * rng.uniform(-4.0, 4.0, 50):
        verdict = question.judge(float(value))
        if "Hint:" in verdict.message or abs(value / question.expected() - 1) < 0.1:
            continue
        assert sk.site_verdict(data, float(value)) == ("failed", verdict.message)


@pytest.mark.parametrize("question", CHOICES, ids=_ids(CHOICES))
def test_every_option_gets_the_notebook_s_message(question):
    data = sk.payload(question.id)
    statuses = []
    for option in question.options:
        verdict = question.judge(option)
        assert sk.site_verdict(data, option) == (verdict.status, verdict.message)
        statuses.append(verdict.status)
    assert statuses.count("passed") == 1


@pytest.mark.parametrize("question", QUESTIONS.values(), ids=list(QUESTIONS))
def test_the_payload_gives_no_answer_away(question):
    data = sk.payload(question.id)
    text = json.dumps(data, ensure_ascii=False)
    if question.kind == "choice":
        right = next(o for o in question.options if question.judge(o).status == "passed")
        lengths = {len(s) for s in data["sealed"].values()}
        assert len(lengths) == 1, "sealed messages of different lengths tell the right one"
        assert "is right" not in text and "You chose" not in text
        for message in question.feedback.values():
            assert message[:40] not in text
        assert f'"{right}"' in text  # as every option's label is, and nothing more
        assert set(data) == {"kind", "id", "key", "options", "sealed", "salt"}
    else:
        reference = question.expected()
        readable = json.dumps({k: data[k] for k in ("passed", "failed", "unit")})
        for shown in {f"{reference:g}", repr(reference), f"{reference:.4g}", f"{reference:.3g}"}:
            assert not re.search(rf"(?<![\d.]){re.escape(shown)}(?!\d)", readable), shown
        assert all(re.fullmatch("[0-9a-f]+", h) for h in [*data["keys"], *data["hints"].values()])
        for hint in question.hints:
            assert hint.hint[:40] not in text
        assert set(data) == {
            "kind",
            "id",
            "rtol",
            "atol",
            "unit",
            "keys",
            "hints",
            "passed",
            "failed",
            "salt",
        }


def test_seal_opens_and_refuses_what_it_cannot_seal():
    sealed = sk.seal("q", "b", "✘ not right: é", 40)
    assert len(sealed) == 80 and sk.opened("q", "b", sealed) == "✘ not right: é"
    assert sk.opened("q", "c", sealed) != "✘ not right: é"
    assert sk.seal("q", "b", "x", 4) != sk.seal("r", "b", "x", 4) != sk.seal("q", "c", "x", 4)
    assert sk.seal("q", "b", "x", 4) != sk.seal("q", "b", "x", 4, sk.HINT_STREAM)
    with pytest.raises(ValueError, match="length must be >="):
        sk.seal("q", "b", "too long", 3)
    with pytest.raises(ValueError, match="NUL"):
        sk.seal("q", "b", "a\x00b", 10)


def test_the_keystream_is_sha256_of_salt_id_stream_label_and_block():
    stream = sk.keystream("q", "message", "a", 70)
    blocks = [
        hashlib.sha256(f"{sk.SALT}\x00q\x00message\x00a\x00{i}".encode()).digest() for i in range(3)
    ]
    assert stream == b"".join(blocks)[:70]


def test_payload_and_verdict_refuse_unknown_input():
    with pytest.raises(KeyError, match="question_id must name a question"):
        sk.payload("no_such_question")
    data = sk.payload(CHOICES[0].id)
    with pytest.raises(ValueError, match="answer must be one of"):
        sk.site_verdict(data, "z")


class _Forms(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def _extension():
    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import checked_questions
    finally:
        sys.path.remove(str(ROOT / "_ext"))
    return checked_questions


@pytest.mark.parametrize("question", QUESTIONS.values(), ids=list(QUESTIONS))
def test_the_form_s_markup(question):
    parser = _Forms()
    parser.feed(_extension().form_html(question.id))
    form = parser.tags[0]
    assert form[0] == "form" and form[1]["data-question"] == question.id and "hidden" in form[1]
    assert json.loads(form[1]["data-check"]) == sk.payload(question.id)
    assert any(a.get("role") == "status" for _, a in parser.tags)
    assert any(t == "button" and a.get("type") == "submit" for t, a in parser.tags)
    radios = [a["value"] for t, a in parser.tags if t == "input" and a.get("type") == "radio"]
    if question.kind == "choice":
        assert radios == list(question.options)
    else:
        assert radios == []
        field = next(a for t, a in parser.tags if t == "input")
        label = next(a for t, a in parser.tags if t == "label")
        assert label["for"] == field["id"]


def test_the_book_loads_the_extension():
    import yaml

    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert config["sphinx"]["local_extensions"]["checked_questions"] == "_ext"


def _doctree(*sources):
    from docutils import nodes
    from docutils.utils import new_document

    document = new_document("page")
    for source in sources:
        cell = nodes.container(classes=["cell"])
        cell += nodes.literal_block(source, source)
        document += cell
    return document


def _fake_app(name="html"):
    from types import SimpleNamespace

    return SimpleNamespace(builder=SimpleNamespace(format="html", name=name))


def test_the_extension_puts_one_form_after_each_check_cell():
    from docutils import nodes

    ext = _extension()
    choice, number = CHOICES[0], NUMBERS[0]
    doctree = _doctree(
        f'pdlib.checks.choice("{choice.id}", {choice.id})',
        "x = 1",
        f'pdlib.checks.number("{number.id}", {number.id})',
    )
    ext._add_forms(_fake_app(), doctree, "page")
    kinds = [
        ("raw:" + n.astext().split('"')[3]) if isinstance(n, nodes.raw) else "cell"
        for n in doctree.children
    ]
    assert kinds == ["cell", f"raw:{choice.id}", "cell", "cell", f"raw:{number.id}"]
    single = _doctree(f'pdlib.checks.choice("{choice.id}", {choice.id})')
    ext._add_forms(_fake_app("singlehtml"), single, "page")
    assert not list(single.findall(nodes.raw))  # the PDF edition gets none


def test_the_extension_warns_of_an_unknown_or_miskinded_question(caplog):
    from docutils import nodes

    ext = _extension()
    doctree = _doctree(
        'pdlib.checks.choice("no_such_question", x)', f'pdlib.checks.number("{CHOICES[0].id}", x)'
    )
    with caplog.at_level("WARNING"):
        ext._add_forms(_fake_app(), doctree, "page")
    assert not list(doctree.findall(nodes.raw))
    text = caplog.text
    assert "'no_such_question', which is not a question" in text
    assert f"{CHOICES[0].id} is a choice question, checked with pdlib.checks.number" in text
