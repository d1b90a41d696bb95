"""The checked questions' forms on the exercise pages (_ext/checked_questions.py) in Chromium.

On the full site (``make book``, in ``_build/html``) and on the public one (``make book
SOLUTIONS=0``, in ``_build/public/html``): every option of
every choice question and numbers inside and outside every number question's precision get the
message the notebook's check gives (:meth:`pdlib.checks.Question.judge`). The page's SHA-256, grid
and number formatting are compared with Python's hashlib, ``site_keys.grid_token`` and ``:g``.
The forms work with the keyboard, on file://, http and https, without ``crypto.subtle`` and
without any request leaving the machine, and pass axe in both colour modes.
"""

from __future__ import annotations

import functools
import hashlib
import http.server
import json
import ssl
import subprocess
import threading

import numpy as np
import pytest
from built_site import AXE, PUBLIC, SITE
from survey import PageLog

from pdlib.checks import QUESTIONS
from pdlib.exercises import site_keys

CHOICES = [q for q in QUESTIONS.values() if q.kind == "choice"]
NUMBERS = [q for q in QUESTIONS.values() if q.kind == "number"]
#: A choice question of three options or more and a number question on one page: the tests that
#: use both load one page.
BOTH = next((c, n) for n in NUMBERS for c in CHOICES
            if c.notebook == n.notebook and len(c.options) >= 3)

#: Run before any page script: the page must not need the browser's crypto.subtle (missing on
#: plain http from another host).
NO_SUBTLE = """
try { Object.defineProperty(window.crypto, "subtle", {get: function () { return undefined; }}); }
catch (e) {}
"""


def site_of(edition: str):
    """The built site of ``edition`` ("full" or "public"), or None if it is not built."""
    root = SITE if edition == "full" else PUBLIC
    return root if (root / "index.html").is_file() else None


def page_of(question) -> str:
    return f"exercises/{question.notebook}.html"


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


class _Server(http.server.ThreadingHTTPServer):
    request_queue_size = 64  # a browser opens several connections at once


@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    """A self-signed certificate for 127.0.0.1, made with openssl."""
    folder = tmp_path_factory.mktemp("tls")
    subprocess.run(
        [
            "openssl",
            "req",
            "-x509",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-days",
            "1",
            "-subj",
            "/CN=127.0.0.1",
            "-keyout",
            str(folder / "key.pem"),
            "-out",
            str(folder / "cert.pem"),
        ],
        check=True,
        capture_output=True,
    )
    return folder / "cert.pem", folder / "key.pem"


@pytest.fixture(scope="module")
def serve(certificate):
    """``serve(edition, scheme)``: the base URL of that site served on 127.0.0.1."""
    servers = {}

    def _serve(edition: str, scheme: str = "http") -> str:
        if (edition, scheme) not in servers:
            root = site_of(edition)
            if root is None:
                pytest.fail(
                    f"no {edition} site built: run `make book`"
                    + (" SOLUTIONS=0" if edition == "public" else "")
                )
            handler = functools.partial(_Quiet, directory=str(root))
            server = _Server(("127.0.0.1", 0), handler)
            if scheme == "https":
                context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
                context.load_cert_chain(*map(str, certificate))
                # each connection's handshake in its own thread, not in the accepting one (a
                # handshake there held up the next connections: Chromium gave up on a request
                # with ERR_TOO_MANY_RETRIES)
                server.socket = context.wrap_socket(server.socket, server_side=True,
                                                    do_handshake_on_connect=False)
            threading.Thread(target=server.serve_forever, daemon=True).start()
            servers[edition, scheme] = (server, f"{scheme}://127.0.0.1:{server.server_port}/")
        return servers[edition, scheme][1]

    yield _serve
    for server, _ in servers.values():
        server.shutdown()
        server.server_close()


#: Gives a form each answer in turn (a choice's radio button clicked, or a number typed into its
#: field with an input event), clicks Check, and reads the role="status" element after the
#: click's handlers (and any task they queue) have run.
ANSWER_EACH = """async ([id, answers]) => {
    const form = document.querySelector(`form[data-question="${id}"]`);
    const check = [...form.querySelectorAll('button')].find(b => b.textContent.trim() === 'Check');
    const verdicts = [];
    for (const answer of answers) {
        const radio = [...form.querySelectorAll('input[type=radio]')].find(r => r.value === answer);
        if (radio) radio.click();
        else {
            const field = form.querySelector('input.checked-question-value');
            field.value = answer;
            field.dispatchEvent(new Event('input', {bubbles: true}));
        }
        check.click();
        await new Promise(resolve => setTimeout(resolve, 0));
        const status = form.querySelector('[role=status]');
        verdicts.push([status.getAttribute('data-status'), status.textContent]);
    }
    return verdicts;
}"""


class Visit:
    """One page, offline (only this machine and its files let through), in a tab of the
    session's ``tabs`` (made without ``crypto.subtle``, accepting this machine's own https
    certificate), its console errors and uncaught exceptions logged."""

    def __init__(self, tabs, url: str, color_scheme: str = "light", javascript: bool = True):
        self._tabs, self.log = tabs, PageLog()
        self.tab = tabs.take(init_script=NO_SUBTLE, ignore_https_errors=True,
                             java_script_enabled=javascript)
        self.errors, self.external = self.log.console_errors, self.log.external
        self.page = self.tab.open(url, color_scheme, 1280, self.log, settle=False,
                                  also={"pageerror": lambda e: self.errors.append(str(e))})
        if javascript:
            self.page.wait_for_selector("form.checked-question[data-ready='1']")

    def form(self, question_id: str):
        return self.page.locator(f'form[data-question="{question_id}"]')

    def choose(self, question_id: str, option: str) -> tuple[str, str]:
        form = self.form(question_id)
        form.locator(f'input[type=radio][value="{option}"]').check()
        form.get_by_role("button", name="Check").click()
        return self.verdict(question_id)

    def enter(self, question_id: str, text: str) -> tuple[str, str]:
        form = self.form(question_id)
        form.locator("input.checked-question-value").fill(text)
        form.get_by_role("button", name="Check").click()
        return self.verdict(question_id)

    def verdict(self, question_id: str) -> tuple[str, str]:
        status = self.form(question_id).get_by_role("status")
        return status.get_attribute("data-status"), status.text_content()

    def answer_each(self, question_id: str, answers: list[str]) -> list[tuple[str, str]]:
        """The verdict of each answer, given one after another in the page itself: the option
        clicked or the number typed in, then the form's Check button clicked, as
        :meth:`choose` and :meth:`enter` do through Playwright's input (one round trip for
        all the answers instead of several for each)."""
        return [tuple(v) for v in self.page.evaluate(ANSWER_EACH, [question_id, answers])]

    def close(self):
        self._tabs.give_back(self.tab)


@pytest.fixture
def visit(tabs):
    visits = []

    def _visit(url: str, **kwargs) -> Visit:
        visits.append(Visit(tabs, url, **kwargs))
        return visits[-1]

    yield _visit
    for v in visits:
        v.close()


EDITIONS = ["full", "public"]


@pytest.fixture(scope="module")
def answered(tabs, serve):
    """``answered(edition, question)``: the page of ``question`` on the site of ``edition``,
    shared by the tests of this module that only give its forms answers (each answer replaces
    the last one's verdict). One page per site is open at a time: the next one is loaded in its
    tab, which costs less than a tab of its own."""
    visits = {}

    def _visit(edition: str, question) -> Visit:
        key = (edition, question.notebook)
        if key not in visits:
            for other in [k for k in visits if k[0] == edition]:
                visits.pop(other).close()
            visits[key] = Visit(tabs, serve(edition) + page_of(question))
        return visits[key]

    yield _visit
    for v in visits.values():
        v.close()


@pytest.mark.parametrize("edition", EDITIONS)
def test_every_option_of_every_choice_question_gets_the_notebook_s_message(answered, edition):
    pages = {}
    for question in CHOICES:
        v = pages[question.notebook] = answered(edition, question)
        form = v.form(question.id)
        assert form.locator("input[type=radio]").evaluate_all(
            "els => els.map(e => e.value)"
        ) == list(question.options)
        first, *others = question.options  # the first through Playwright's input
        verdicts = [v.choose(question.id, first)] + v.answer_each(question.id, others)
        assert verdicts == [(j.status, j.message) for j in map(question.judge, question.options)]
    for v in pages.values():
        assert v.errors == [] and v.external == []


@pytest.mark.parametrize("edition", EDITIONS)
def test_numbers_inside_and_outside_the_precision(answered, edition):
    for question in NUMBERS:
        v = answered(edition, question)
        reference, rtol = question.expected(), question.rtol
        inside = [reference, reference * (1 + rtol / 3), reference * (1 - rtol / 3)]
        outside = [reference * (1 + 3 * rtol), reference * (1 - 3 * rtol), -reference]
        hinted = [h.resolve() for h in question.hints]
        values = inside + outside + hinted
        verdicts = [question.judge(value) for value in values]
        expected = ["passed" if value in inside else "failed" for value in values]
        assert [x.status for x in verdicts] == expected  # the notebook agrees that they should
        first, *others = map(repr, values)  # the first through Playwright's input
        got = [v.enter(question.id, first)] + v.answer_each(question.id, others)
        assert got == [(x.status, x.message) for x in verdicts], values
        status, message = v.enter(question.id, "twelve")
        assert status == "failed" and "is not a number" in message
        assert v.errors == [] and v.external == []


@pytest.mark.parametrize("edition", EDITIONS)
def test_the_page_s_routines_are_python_s(answered, edition):
    """SHA-256, the grid, :g and the verdict, in the page, against hashlib and site_keys."""
    v = answered(edition, NUMBERS[0])
    rng = np.random.default_rng(11)
    texts = ["", "abc", "é ✔ \u0000 x", *("q" * n for n in (54, 55, 56, 63, 64, 65, 119, 200))]
    texts += ["".join(map(chr, rng.integers(32, 0x2FFF, int(n)))) for n in rng.integers(0, 150, 40)]
    assert v.page.evaluate("ts => ts.map(t => pdlibSha256.hex(t))", texts) == [
        hashlib.sha256(t.encode("utf-8")).hexdigest() for t in texts
    ]

    values = [float(x) for x in rng.lognormal(0.0, 10.0, 600) * rng.choice([-1.0, 1.0], 600)]
    values += [
        0.0,
        -0.0,
        5e-324,
        1.7e308,
        1.0,
        1.001,
        0.999,
        123456.5,
        999998.5,
        999999.5,
        0.125,
        1e-5,
        1e16,
        100000.0,
        1e6,
        2.5e-5,
    ]
    for rtol, atol in ((1e-3, 0.0), (5e-3, 0.0), (1e-3, 1e-3), (0.05, 2.0)):
        got = v.page.evaluate(
            f"vs => vs.map(x => pdlibQuestions.gridToken(x, {rtol}, {atol}))", values
        )
        assert got == [site_keys.grid_token(x, rtol, atol) for x in values]
    assert v.page.evaluate("vs => vs.map(pdlibQuestions.formatG)", values) == [
        f"{x:g}" for x in values
    ]

    for question in QUESTIONS.values():
        data = site_keys.payload(question.id)
        answers = (
            list(question.options)
            if question.kind == "choice"
            else [question.expected() * f for f in (1.0, 1.0007, 0.99, 3.0, -1.0)]
        )
        got = v.page.evaluate(
            "([d, as]) => as.map(a => pdlibQuestions.verdict(d, a))", [data, answers]
        )
        assert [(g["status"], g["message"]) for g in got] == [
            site_keys.site_verdict(data, a) for a in answers
        ]
    assert v.page.evaluate("window.crypto.subtle === undefined")


@pytest.mark.parametrize("edition", EDITIONS)
def test_the_forms_answer_from_the_keyboard(serve, visit, edition):
    choice, number = BOTH
    v = visit(serve(edition) + page_of(choice))
    page = v.page
    form = v.form(choice.id)
    form.locator("input[type=radio]").first.focus()
    page.keyboard.press("Space")
    page.keyboard.press("ArrowDown")  # the second option, as a radio group moves
    assert form.locator("input[type=radio]:checked").get_attribute("value") == choice.options[1]
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.textContent") == "Check"
    page.keyboard.press("Enter")
    verdict = choice.judge(choice.options[1])
    assert v.verdict(choice.id) == (verdict.status, verdict.message)

    field = v.form(number.id).locator("input.checked-question-value")
    field.focus()
    v.page.keyboard.type(repr(number.expected()))
    v.page.keyboard.press("Enter")
    assert v.verdict(number.id) == ("passed", number.judge(number.expected()).message)


@pytest.mark.parametrize("edition", EDITIONS)
@pytest.mark.parametrize("scheme", ["file", "https"])
def test_the_forms_work_on_file_and_https(serve, visit, edition, scheme):
    choice, number = BOTH
    base = site_of(edition).as_uri() + "/" if scheme == "file" else serve(edition, "https")
    v = visit(base + page_of(choice))
    right = next(o for o in choice.options if choice.judge(o).status == "passed")
    assert v.choose(choice.id, right) == ("passed", choice.judge(right).message)
    wrong = number.expected() * 1.01
    assert v.enter(number.id, repr(wrong)) == ("failed", number.judge(wrong).message)
    assert v.page.evaluate("window.crypto.subtle === undefined")
    assert v.errors == [] and v.external == []


@pytest.mark.parametrize("edition", EDITIONS)
def test_without_javascript_no_form_shows(serve, visit, edition):
    v = visit(serve(edition) + page_of(CHOICES[0]), javascript=False)
    forms = v.page.locator("form.checked-question")
    assert forms.count() >= 1 and not forms.first.is_visible()


AXE_FORMS = """async () => {
    const result = await axe.run({include: [['form.checked-question']]},
                                 {resultTypes: ['violations']});
    return result.violations.map(v => ({rule: v.id, impact: v.impact, help: v.help,
                                        where: v.nodes.slice(0, 3).map(n => n.target.join(' '))}));
}"""


@pytest.mark.parametrize("edition", EDITIONS)
@pytest.mark.parametrize("scheme", ["light", "dark"])
def test_the_forms_and_their_verdicts_pass_axe_in_both_colour_modes(serve, visit, edition, scheme):
    if not AXE.is_file():
        pytest.fail(f"no axe-core at {AXE}: run `make install` (it runs `npm ci`)")
    question = next(q for q in CHOICES if q.notebook == NUMBERS[1].notebook)
    v = visit(serve(edition) + page_of(question), color_scheme=scheme)
    v.page.evaluate(f"document.documentElement.dataset.theme = '{scheme}'")
    assert v.page.evaluate("document.documentElement.dataset.theme") == scheme
    wrong = next(o for o in question.options if question.judge(o).status == "failed")
    v.choose(question.id, wrong)
    v.enter(NUMBERS[1].id, repr(NUMBERS[1].expected()))
    v.page.add_script_tag(content=AXE.read_text())
    violations = v.page.evaluate(AXE_FORMS)
    assert violations == [], json.dumps(violations, indent=1)  # colour contrast included


def test_every_question_of_the_course_has_one_form_on_each_site():
    for edition in EDITIONS:
        root = site_of(edition)
        if root is None:
            pytest.fail(f"no {edition} site built")
        for question in QUESTIONS.values():
            text = (root / page_of(question)).read_text(encoding="utf-8")
            assert text.count(f'data-question="{question.id}"') == 1, (edition, question.id)
