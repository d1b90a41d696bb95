"""The checked questions as the static site carries them: hashes and sealed messages, no answers.

A page of the site checks a question's answer in the browser (``_static/questions.js``, placed
by ``_ext/checked_questions.py``). It may hold nothing that tells more than the notebook's check
does, so what it gets from :func:`payload` is

- for a choice question: :func:`pdlib.checks.questions.key` of the right option (the same salted
  SHA-256 hash the Python side stores), and for every option the message the notebook's check
  prints for it, :func:`seal`\\ ed: XORed with a SHA-256 keystream of (salt, question id, option)
  and padded to one common length, so that neither the text nor its length shows which option
  is right until that option is tried;
- for a number question: the hashes of the reference's place on a logarithmic grid
  (:func:`grid_token`) and of its two neighbours, so that a value within about ``rtol`` passes
  and one ``3 rtol`` away fails; and for each known wrong value (a :class:`~pdlib.checks.Hint`)
  the notebook's message for it, sealed under each of its three places.

The grid is the one routine the page repeats line by line in JavaScript: ``q = floor(ln|v| /
ln(1 + rtol) + 1/2)`` with the sign of ``v``, or the place ``"zero"`` for ``|v| <= atol``. It uses
neither decimal rounding nor significant digits, whose half-way rules differ between the two
languages. Hashing the place, not the number, is what lets a page compare numbers it cannot read.

This deters reading the page, as the salted keys deter reading pdlib's source; it does not stop
a reader who hashes every option (or every place near a guess) as the page itself does.

Examples
--------
>>> grid_token(1.0, 0.01, 0.0)
'+0'
>>> grid_token(-1.0101, 0.01, 0.0)
'-1'
>>> grid_token(0.0005, 0.01, 0.001)
'zero'
>>> opened("q", "a", seal("q", "a", "✔ right", 16))
'✔ right'
"""

from __future__ import annotations

import hashlib
import math

from ..checks import QUESTIONS
from ..checks.questions import SALT

#: Places on either side of the reference's that also pass (the page stores 2 * REACH + 1).
REACH = 1

#: The place of every value within ``atol`` of zero.
ZERO = "zero"

#: What the keystream of a choice option's message and of a number hint's message is made for.
CHOICE_STREAM = "message"
HINT_STREAM = "hint"


def hash_text(text: str) -> str:
    """SHA-256 of ``text`` (UTF-8) as 64 hexadecimal digits, the function the page repeats."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def salted(question_id: str, text: str) -> str:
    """The salted hash of ``text`` for the question: :func:`pdlib.checks.questions.key`.

    Written out here as the page computes it (``SALT``, the id and the text joined by NUL
    characters); a test holds it equal to ``key``, the one the checks use.
    """
    return hash_text(f"{SALT}\x00{question_id}\x00{text}")


def grid_token(value: float, rtol: float, atol: float) -> str:
    """The place of ``value`` on the logarithmic grid of step ``rtol``, as a string.

    Parameters
    ----------
    value : float
        A finite real number.
    rtol : float
        The grid's relative step, > 0.
    atol : float
        Values with ``|value| <= atol`` all have the place :data:`ZERO`; >= 0.

    Returns
    -------
    str
        ``"zero"``, or the sign of ``value`` followed by ``q = floor(ln|value| / ln(1 + rtol) +
        1/2)`` (``"+12"``, ``"--3"`` for ``-(1 + rtol)^-3``).

    Raises
    ------
    ValueError
        If ``value`` is not finite, ``rtol <= 0`` or ``atol < 0``.
    """
    value, rtol, atol = float(value), float(rtol), float(atol)
    if not math.isfinite(value):
        raise ValueError(f"value must be finite, got {value!r}")
    if not (math.isfinite(rtol) and rtol > 0):
        raise ValueError(f"rtol must be > 0, got {rtol!r}")
    if not (math.isfinite(atol) and atol >= 0):
        raise ValueError(f"atol must be >= 0, got {atol!r}")
    if abs(value) <= atol:
        return ZERO
    return ("-" if value < 0 else "+") + str(_place(abs(value), rtol))


def _place(magnitude: float, rtol: float) -> int:
    return int(math.floor(math.log(magnitude) / math.log1p(rtol) + 0.5))


def near_tokens(value: float, rtol: float, atol: float) -> list[str]:
    """The place of ``value`` and its :data:`REACH` neighbours on each side (one place for zero).

    Examples
    --------
    >>> near_tokens(1.0, 0.01, 0.0)
    ['+-1', '+0', '+1']
    >>> near_tokens(0.0, 0.01, 0.0)
    ['zero']
    """
    token = grid_token(value, rtol, atol)
    if token == ZERO:
        return [ZERO]
    sign, q = token[0], _place(abs(float(value)), float(rtol))
    return [f"{sign}{q + d}" for d in range(-REACH, REACH + 1)]


def keystream(question_id: str, stream: str, label: str, length: int) -> bytes:
    """``length`` bytes of SHA-256 blocks of (salt, question id, stream, label, block number)."""
    blocks, count = [], 0
    while 32 * count < length:
        text = f"{SALT}\x00{question_id}\x00{stream}\x00{label}\x00{count}"
        blocks.append(hashlib.sha256(text.encode("utf-8")).digest())
        count += 1
    return b"".join(blocks)[:length]


def seal(question_id: str, label: str, text: str, length: int, stream: str = CHOICE_STREAM) -> str:
    """``text`` (UTF-8, NUL-padded to ``length`` bytes) XOR its keystream, as hexadecimal digits.

    Raises
    ------
    ValueError
        If ``text`` is longer than ``length`` bytes or holds a NUL character.
    """
    data = text.encode("utf-8")
    if "\x00" in text:
        raise ValueError("text must not hold a NUL character (it pads the sealed message)")
    if len(data) > length:
        raise ValueError(f"length must be >= the text's {len(data)} bytes, got {length}")
    data += b"\x00" * (length - len(data))
    return bytes(a ^ b for a, b in zip(data, keystream(question_id, stream, label, length))).hex()


def opened(question_id: str, label: str, sealed: str, stream: str = CHOICE_STREAM) -> str:
    """The text :func:`seal` sealed (the page does the same to show a message)."""
    data = bytes.fromhex(sealed)
    plain = bytes(a ^ b for a, b in zip(data, keystream(question_id, stream, label, len(data))))
    return plain.rstrip(b"\x00").decode("utf-8", errors="replace")  # as TextDecoder does


def _prefix(question, values) -> str:
    """The part of the notebook's message before the answer it shows, for the same verdict.

    Judged on two values that print differently, the two messages agree up to the values; the
    prefix is the one place where each message shows its own value.
    """
    (m1, s1), (m2, s2) = [(question.judge(v).message, f"{v:g}") for v in values]
    common = 0
    while common < min(len(m1), len(m2)) and m1[common] == m2[common]:
        common += 1
    places = [
        i
        for i in range(max(0, common - len(s1)), common + 1)
        if m1.startswith(s1, i) and m2.startswith(s2, i) and m1[i + len(s1) :] == m2[i + len(s2) :]
    ]
    if len(places) != 1:
        raise ValueError(f"{question.id}: cannot tell where its message shows the answer")
    return m1[: places[0]]


def _template(question, prefix: str, value: float) -> str:
    """The notebook's message on ``value`` with the value it shows replaced by ``{value}``."""
    message, shown = question.judge(value).message, f"{value:g}"
    if not message.startswith(prefix + shown):
        raise ValueError(f"{question.id}: its message on {shown} does not start as expected")
    return prefix + "{value}" + message[len(prefix) + len(shown) :]


def _probes(question, reference: float, status: str) -> list[float]:
    """Two values the notebook's check gives ``status`` without a hint, printed differently."""
    if status == "passed":
        factors = (1.0, 1 + question.rtol / 10, 1 - question.rtol / 10)
    else:
        factors = (1.37, -0.61, 2.9, -0.23, 7.3)
    found: dict[str, float] = {}
    for factor in factors:
        value = reference * factor if reference else factor
        verdict = question.judge(value)
        if verdict.status == status and "\nHint:" not in verdict.message:
            found.setdefault(f"{value:g}", value)
    if len(found) < 2:
        raise ValueError(f"{question.id}: no two values found that the check calls {status}")
    return list(found.values())[:2]


def choice_payload(question) -> dict:
    """What the page needs to check a choice question (see the module docstring)."""
    messages = {option: question.judge(option).message for option in question.options}
    length = max(len(m.encode("utf-8")) for m in messages.values())
    return {
        "kind": "choice",
        "id": question.id,
        "key": question.key,
        "options": list(question.options),
        "sealed": {o: seal(question.id, o, m, length) for o, m in messages.items()},
    }


def number_payload(question) -> dict:
    """What the page needs to check a number question (see the module docstring)."""
    reference = question.expected()
    rtol, atol = question.rtol, question.atol
    good, bad = _probes(question, reference, "passed"), _probes(question, reference, "failed")
    good_prefix, bad_prefix = _prefix(question, good), _prefix(question, bad)
    passing = {salted(question.id, t) for t in near_tokens(reference, rtol, atol)}
    texts = []
    for hint in question.hints:
        value = hint.resolve()
        texts.append((near_tokens(value, rtol, atol), _template(question, bad_prefix, value)))
    length = max((len(t.encode("utf-8")) for _, t in texts), default=0)
    hints: dict[str, str] = {}
    for tokens, text in texts:
        for token in tokens:
            digest = salted(question.id, token)
            # the first hint that fits wins, as in Question.judge; passing comes first
            if digest not in passing and digest not in hints:
                hints[digest] = seal(question.id, token, text, length, HINT_STREAM)
    return {
        "kind": "number",
        "id": question.id,
        "rtol": rtol,
        "atol": atol,
        "unit": question.unit,
        "keys": sorted(passing),
        "hints": dict(sorted(hints.items())),
        "passed": _template(question, good_prefix, good[0]),
        "failed": _template(question, bad_prefix, bad[0]),
    }


def payload(question_id: str) -> dict:
    """The payload of the question ``question_id`` of :data:`pdlib.checks.QUESTIONS`.

    That of :func:`choice_payload` or :func:`number_payload`, with the salt the page hashes with.

    Raises
    ------
    KeyError
        If there is no such question.
    """
    if question_id not in QUESTIONS:
        raise KeyError(
            f"question_id must name a question of pdlib.checks.QUESTIONS, got {question_id!r}"
        )
    question = QUESTIONS[question_id]
    data = choice_payload(question) if question.kind == "choice" else number_payload(question)
    return dict(data, salt=SALT)  # the page hashes as the checks do


def site_verdict(data: dict, answer) -> tuple[str, str]:
    """What the page shows for ``answer``, worked out from the payload alone, as the page does.

    Parameters
    ----------
    data : dict
        A :func:`payload`.
    answer : str or float
        Choice: an option's label. Number: a finite real number.

    Returns
    -------
    (status, message) : tuple of str
        ``"passed"`` or ``"failed"``, and the message (numbers shown as Python's ``:g``).
    """
    qid = data["id"]
    if data["kind"] == "choice":
        if answer not in data["options"]:
            raise ValueError(f"answer must be one of {data['options']}, got {answer!r}")
        status = "passed" if salted(qid, answer) == data["key"] else "failed"
        return status, opened(qid, answer, data["sealed"][answer])
    value = float(answer)
    token = grid_token(value, data["rtol"], data["atol"])
    digest = salted(qid, token)
    if digest in data["keys"]:
        return "passed", data["passed"].replace("{value}", f"{value:g}")
    if digest in data["hints"]:
        return "failed", opened(qid, token, data["hints"][digest], HINT_STREAM).replace(
            "{value}", f"{value:g}"
        )
    return "failed", data["failed"].replace("{value}", f"{value:g}")
