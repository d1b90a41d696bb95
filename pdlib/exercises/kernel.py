"""The run inside the sandbox: a submission's cells in a fresh kernel, then its answers.

:func:`execute` is what ``python -m pdlib.exercises _execute`` runs, inside the sandbox that
:func:`pdlib.exercises.grade.grade` makes for each submission. It runs the notebook's cells,
then asks the same kernel, one exercise at a time, to call the student's function on the cases
the grader drew (:func:`pdlib.checks.running.reply`), then for the answer variable of every
checked question (:data:`pdlib.checks.questions.QUESTIONS`) its value
(:func:`pdlib.checks.running.reply_value`), and writes what came back, plain data only, for the
grader to judge in its own process. Everything it keeps is bounded: the outputs
of the cells (:data:`OUTPUT_BUDGET`) and each answer (:data:`ANSWER_LIMIT`).
"""

from __future__ import annotations

import json
import math
import os
import re
import time
import uuid
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError

from ..checks import engine, questions, running

#: Characters of cell outputs the executed notebook keeps; later outputs are left out.
OUTPUT_BUDGET = 4 * 1024**2
#: Characters of one exercise's answer the kernel may send back.
ANSWER_LIMIT = 4 * 1024**2
#: Cell errors recorded at most.
MAX_ERRORS = 1000
#: Seconds the kernel has to send the values of the questions' answer variables.
VALUES_TIMEOUT = 30

_REPLY_TIMEOUT = "PdlibAnswerTimeout"
_CELL_LINE = re.compile(r"Cell In\[(\d+)\], line (\d+)")
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


class MarkedLine:
    """The last stdout line that starts with ``mark``, from stream chunks, in bounded memory."""

    def __init__(self, mark: str, limit: int = ANSWER_LIMIT):
        self.mark, self.limit = mark, limit
        self.line, self.too_long, self.answer = "", False, None

    def feed(self, text: str) -> None:
        """Take the next chunk of stdout."""
        for i, piece in enumerate(text.split("\n")):
            if i:
                self._end()
            n = min(len(self.line), len(self.mark))
            if self.too_long or self.line[:n] != self.mark[:n]:
                continue  # not a marked line, or one already too long: nothing more to keep
            room = self.limit + len(self.mark) - len(self.line)
            self.too_long = len(piece) > room
            self.line += piece[:room]

    def _end(self) -> None:
        if self.line.startswith(self.mark):
            self.answer = "" if self.too_long else self.line[len(self.mark):]
        self.line, self.too_long = "", False

    def result(self) -> str | None:
        """The text after the mark on the last marked line (``""`` if it was too long), or None."""
        self._end()
        return self.answer


class _Client(NotebookClient):
    """nbclient's client, keeping at most :data:`OUTPUT_BUDGET` characters of outputs.

    While ``listener`` is set (the answer cells), stdout goes to it and nothing is kept.
    """

    def __init__(self, nb, **kwargs):
        super().__init__(nb, **kwargs)
        self.budget, self.listener, self.left_out = OUTPUT_BUDGET, None, set()

    def output(self, outs, msg, display_id, cell_index):
        """Keep an output while the budget lasts (nbclient's hook for every output message)."""
        content = msg.get("content", {})
        if self.listener is not None:
            if msg.get("msg_type") == "stream" and content.get("name") == "stdout":
                self.listener(str(content.get("text", "")))
            return None
        size = len(str(content.get("text", ""))) + sum(len(str(v)) for v in content.get("data", {}).values()) \
            + sum(len(str(t)) for t in content.get("traceback", []))
        if size > self.budget:
            if cell_index not in self.left_out:
                self.left_out.add(cell_index)
                outs.append(nbformat.v4.new_output("stream", name="stderr", text=(
                    f"[output left out: the notebook's outputs passed {OUTPUT_BUDGET} characters]\n")))
            return None
        self.budget -= size
        return super().output(outs, msg, display_id, cell_index)


def _error_line(content: dict, count) -> int | None:
    """The line of the cell's own code where an error was raised, from its traceback."""
    text = _ANSI.sub("", "\n".join(str(t) for t in content.get("traceback", [])))
    frames = [(int(c), int(n)) for c, n in _CELL_LINE.findall(text)]
    own = [n for c, n in frames if c == count] or [n for _, n in frames]
    if own:
        return own[-1]
    match = re.search(r"line (\d+)\)?$", str(content.get("evalue", "")))
    return int(match[1]) if match else None


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}")
    with open(tmp, "x", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)


def execute(path: str, timeout: float, cases_path: str | None = None,
            case_timeout: float = engine.CASE_TIMEOUT) -> int:
    """The run inside the sandbox: run a notebook, then ask its kernel for the answers.

    Runs every cell in a fresh kernel (errors allowed; the cells together get ``timeout``
    seconds), writes the executed notebook to ``executed.ipynb``, then for each exercise of
    ``cases_path`` (read before any cell runs) calls :func:`pdlib.checks.running.reply` in the
    same kernel, allowing ``case_timeout`` seconds per case and 10 more, then asks it for the
    value of every question's answer variable (:func:`pdlib.checks.running.reply_value`), and
    writes ``answers.json``: ``{"cells": [{"index", "ename", "evalue", "line"}...], "answers":
    {name: text or null}, "values": {question: text or null}, "status": "completed" | "timed
    out" | "kernel died" | "unreadable"}``, next to the notebook. Prints one status line.

    Returns
    -------
    int
        0 when the notebook ran to its end, 3 unreadable, 4 timed out, 5 kernel died.
    """
    deadline = time.monotonic() + timeout
    folder = Path(path).resolve().parent
    cases: dict = {}
    if cases_path:
        cases = json.loads(Path(cases_path).read_text(encoding="utf-8"))
        cases = {n: c for n, c in cases.items() if str(n).isidentifier() and isinstance(c, list)}
    state = {"cells": [], "answers": {}, "values": {}, "status": "completed"}

    def save() -> None:
        _write_atomic(folder / "answers.json", json.dumps(state))

    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:
        state["status"] = "unreadable"
        save()
        print(f"unreadable: {type(exc).__name__}: {str(exc)[:300]}")
        return 3
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    phase = {"answers": False, "timed_out": False}

    def on_error(cell, cell_index, execute_reply):
        content = execute_reply.get("content", {})
        if phase["answers"]:
            phase["timed_out"] |= content.get("ename") == _REPLY_TIMEOUT
        elif len(state["cells"]) < MAX_ERRORS:
            state["cells"].append({"index": cell_index, "ename": str(content.get("ename", ""))[:200],
                                   "evalue": re.sub(r" \([^()]*\.py, line \d+\)$", "",
                                                    str(content.get("evalue", "")))[:1000],
                                   "line": _error_line(content, cell.get("execution_count"))})

    client = _Client(nb, timeout=max(1, math.ceil(timeout)), kernel_name="python3", allow_errors=True,
                     record_timing=False, shutdown_kernel="immediate", on_cell_error=on_error,
                     resources={"metadata": {"path": str(folder)}})
    message, code = "completed", 0
    try:
        with client.setup_kernel():
            for index, cell in enumerate(list(nb.cells)):
                if cell.cell_type != "code":
                    continue
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CellTimeoutError(f"timed out before cell {index}")
                client.timeout = max(1, math.ceil(left))
                client.execute_cell(cell, index)
            nbformat.write(nb, folder / "executed.ipynb")
            _answer(client, nb, cases, case_timeout, state, phase, save)
            _values(client, nb, list(questions.QUESTIONS), state, phase, save)
    except CellTimeoutError:
        state["status"], message, code = "timed out", f"timed out: the cells ran longer than {timeout:g} s", 4
    except DeadKernelError as exc:
        state["status"], message, code = "kernel died", f"kernel died: {str(exc)[:300]}", 5
    except Exception as exc:  # the kernel would not start, or the client lost it
        state["status"], message, code = "kernel died", f"kernel died: {type(exc).__name__}: {str(exc)[:300]}", 5
    if not (folder / "executed.ipynb").exists():
        nbformat.write(nb, folder / "executed.ipynb")
    save()
    print(message)
    return code


def _answer(client: _Client, nb, cases: dict, case_timeout: float, state: dict, phase: dict, save) -> None:
    """Ask the kernel, exercise by exercise, for the outcomes of the cases; save after each."""
    phase["answers"] = True
    client.interrupt_on_timeout = True
    client.error_on_timeout = {"ename": _REPLY_TIMEOUT, "evalue": "", "traceback": []}
    for name, args in cases.items():
        mark = f"pdlib-answer-{uuid.uuid4().hex}:"
        line = MarkedLine(mark)
        source = (f"import pdlib.checks.running as _r; _r.reply({name!r}, globals(), "
                  f"{json.dumps(args)!r}, {float(case_timeout)!r}, {mark!r})")
        cell = nbformat.v4.new_code_cell(source)
        client.timeout = max(1, math.ceil(len(args) * case_timeout + 10))
        phase["timed_out"] = False
        _execute_extra(client, nb, cell, line.feed)
        if phase["timed_out"]:
            state["answers"][name] = running.outcomes_to_json([running.Outcome("too slow")] * len(args))
        else:
            state["answers"][name] = line.result()
        save()


def _execute_extra(client: _Client, nb, cell, listener) -> None:
    """Run a cell of the grader's own after the submission's, its output going to ``listener``."""
    client.listener = listener
    nb.cells.append(cell)
    try:
        client.execute_cell(cell, len(nb.cells) - 1, store_history=False)
    finally:
        nb.cells.pop()
        client.listener = None


def _values(client: _Client, nb, names: list[str], state: dict, phase: dict, save) -> None:
    """Ask the kernel, in one cell, for the value of each answer variable in ``names``; save."""
    if not names:
        return
    lines = {name: MarkedLine(f"pdlib-value-{uuid.uuid4().hex}:") for name in names}
    source = "import pdlib.checks.running as _r\n" + "\n".join(
        f"_r.reply_value({name!r}, globals(), {line.mark!r})" for name, line in lines.items())
    cell = nbformat.v4.new_code_cell(source)
    phase["answers"], phase["timed_out"] = True, False
    client.interrupt_on_timeout = True
    client.error_on_timeout = {"ename": _REPLY_TIMEOUT, "evalue": "", "traceback": []}
    client.timeout = VALUES_TIMEOUT

    def listen(text: str) -> None:
        for line in lines.values():
            line.feed(text)

    _execute_extra(client, nb, cell, listen)
    state["values"] = {name: None if phase["timed_out"] else line.result()
                       for name, line in lines.items()}
    save()
