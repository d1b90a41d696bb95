"""Grade a folder of submitted exercise notebooks, in a sandbox, with the checks in this process.

For each submission :func:`grade` makes a fresh temporary folder holding that submission alone
and the inputs of its exercises' cases (``cases.json``: drawn here with the run's seed, which
never leaves this process), and runs :func:`execute` there through
:func:`pdlib.exercises.sandbox.run`. :func:`execute` runs the notebook's cells in a fresh kernel,
then asks that kernel to call each exercise's function on the cases
(:func:`pdlib.checks.running.reply`) and writes what came back, as plain data, to
``answers.json``, with the value of every checked question's answer variable
(:func:`pdlib.checks.running.reply_value`). Back here that file is read as untrusted data, the
outcomes are judged against the references by :meth:`pdlib.checks.engine.Exercise.judge` and
the answers by :meth:`pdlib.checks.questions.Question.judge`, the cells' sources are searched
for copying and for constructs that send the notebook to review (:mod:`pdlib.exercises.copying`,
read as IPython runs them: :mod:`pdlib.exercises.review`), and points are given: a notebook's
items are its
exercises (in the catalogue's order), then its questions (:func:`items_of`). Nothing the
notebook does in its kernel can change a verdict, only the values it returns.

A notebook that crashes its kernel, loops, runs into a limit or cannot be read is reported as
such, with every item it should hold, and never stops the run.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import stat
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import nbformat

from .. import checks
from ..checks import engine, questions, running, transfer
from . import copying, intake
from . import sandbox as sandboxing
from .gradebooks import write_csv
from .intake import exercise_notebooks, identify
from .kernel import execute
from .report import (
    SYMBOLS,
    ExerciseResult,
    NotebookResult,
    Report,
    check_output_paths,
    table,
    write_feedback,
    write_json,
    write_junit,
)

__all__ = ["SYMBOLS", "ExerciseResult", "NotebookResult", "Report", "check_output_paths", "execute",
           "exercises_of", "grade", "grade_submission", "identify", "item_points", "items_of",
           "parse_memory",
           "questions_of", "sandbox_limits", "table", "write_csv", "write_feedback", "write_json",
           "write_junit"]

#: Largest submission read, in bytes; a larger one is unreadable.
SUBMISSION_LIMIT = 20 * 1024**2
#: Largest ``answers.json`` and ``executed.ipynb`` read back from a run, in bytes.
ANSWERS_LIMIT = 20 * 1024**2
#: Seconds allowed, beyond the notebook's and its answers', for the run to start and end.
STARTUP_SECONDS = 60.0

#: What reads the answers of a run that left none readable.
UNREADABLE_ANSWERS = "the submission's answers could not be read"

#: The child's entry: ``python -m pdlib.exercises _execute`` with one import left out. nbformat
#: pulls in jsonschema, which builds the grammar of its optional ``rfc3987_syntax`` (IRI
#: formats, which no notebook check uses) at import: 1.4 s of every child's start here, against
#: 0.2 s without it (``python -c "import nbformat"``, measured on 2 cores).
CHILD_ENTRY = ("import sys; sys.modules.setdefault('rfc3987_syntax', None); "
          "from pdlib.exercises.__main__ import main; sys.exit(main(sys.argv[1:]))")

#: Run as root, in the run's folder: hands the folder to the user id ``argv[1]``, drops every
#: privilege to it and runs the rest of ``argv`` (the grader without bubblewrap, on a machine
#: where it is root, as on Gradescope: :mod:`pdlib.exercises.gradescope`).
DROP_TO_USER = ("import os, sys; uid = int(sys.argv[1]); "
                "[os.lchown(os.path.join(d, n), uid, uid) for d, ds, fs in os.walk('.') "
                "for n in ds + fs]; os.chown('.', uid, uid); os.setgroups([]); "
                "os.setresgid(uid, uid, uid); os.setresuid(uid, uid, uid); "
                "os.execv(sys.argv[2], sys.argv[2:])")


def exercises_of(notebook: str) -> list[str]:
    """The exercises of an exercise notebook (by its stem), in the catalogue's order."""
    return [name for name, ex in checks.CATALOGUE.items() if notebook and ex.notebook == notebook]


def questions_of(notebook: str) -> list[str]:
    """The checked questions of an exercise notebook (by its stem), in their order."""
    return questions.questions_of(notebook)


def items_of(notebook: str) -> list[str]:
    """Everything graded in an exercise notebook: its exercises, then its questions."""
    return exercises_of(notebook) + questions_of(notebook)


def parse_memory(text) -> int:
    """Bytes from ``"2G"``, ``"512M"``, ``"1.5GiB"`` or ``"2147483648"`` (units of 1024).

    Raises
    ------
    ValueError
        If ``text`` is not such an amount, or is below 128 MiB.
    """
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(?:i?b)?\s*", str(text), re.I)
    if not match:
        raise ValueError(f"--memory takes an amount like 2G or 512M, not {text!r}")
    value = float(match[1]) * 1024 ** " kmgt".index(match[2].lower() or " ")
    if value < 128 * 1024**2:
        raise ValueError(f"--memory must be at least 128M (a kernel needs that much), not {text!r}")
    return int(value)


def _read_untrusted(path: Path, limit: int) -> bytes:
    """A file a run left behind: a regular file, not a link, at most ``limit`` bytes."""
    if path.is_symlink():
        raise ValueError(f"{path.name} is a symbolic link")
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{path.name} is not a regular file")
        if info.st_size > limit:
            raise ValueError(f"{path.name} is larger than {limit} bytes")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(limit + 1)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise ValueError(f"{path.name} is larger than {limit} bytes")
    return data


def _read_answers(workdir: Path) -> dict:
    """``answers.json`` of a run, checked for its shape; a ValueError if it has none."""
    data = json.loads(_read_untrusted(workdir / "answers.json", ANSWERS_LIMIT))
    if type(data) is not dict or type(data.get("answers")) is not dict or type(data.get("cells")) is not list:
        raise ValueError("answers.json does not hold cells and answers")
    if data.get("status") not in ("completed", "timed out", "kernel died", "unreadable"):
        raise ValueError("answers.json has no known status")
    if type(data.get("values", {})) is not dict:
        raise ValueError("answers.json holds values that are not a mapping")
    cells = {}
    for rec in data["cells"]:
        if type(rec) is dict and type(rec.get("index")) is int:
            cells.setdefault(rec["index"], {"ename": str(rec.get("ename", ""))[:200],
                                            "evalue": str(rec.get("evalue", ""))[:1000],
                                            "line": rec.get("line") if type(rec.get("line")) is int else None})
    return {"status": data["status"], "cells": cells, "answers": data["answers"],
            "values": data.get("values", {})}


def _cell_error(cells: dict, source: dict[int, str], name: str) -> str | None:
    """``"cell 4 raised NameError: ... (line 3)"`` for the first cell defining ``name`` that raised."""
    define = re.compile(rf"^[ \t]*(?:async[ \t]+)?def[ \t]+{re.escape(name)}[ \t]*\(", re.M)
    defining = [i for i, text in sorted(source.items()) if define.search(text)]
    for index in defining:
        err = cells.get(index)
        if err:
            line = f" (line {err['line']})" if err["line"] else ""
            return f"cell {index} raised {err['ename']}: {err['evalue']}{line}"
    return None if defining else ""


def _no_result(status: str, stopped: str, note: str, name: str) -> str:
    if stopped:
        return f"no result for {name}: the sandbox stopped the notebook ({stopped})"
    detail = note.partition(": ")[2] if note.startswith(status + ": ") else note
    if status == "timed out":
        return f"no result for {name}: the notebook timed out before it was called ({detail})"
    if status == "kernel died":
        return f"no result for {name}: the kernel died before it answered" + (
            f" ({detail})" if detail and detail.lower() != "kernel died" else "")
    if status == "completed":
        return (f"no result for {name}: the kernel sent no answer (did a cell replace sys.stdout, "
                f"or end the kernel?)")
    return f"no result for {name}: {note or status}"


def _judge(name: str, cases, text, run: dict, source: dict[int, str]) -> tuple[str, str]:
    """The status and message of one exercise from the text its kernel sent back."""
    ex = checks.CATALOGUE[name]
    if text is None:
        return "error", _no_result(run["status"], run["stopped"], run["note"], name)
    try:
        if type(text) is not str:
            raise ValueError("not a string")
        outcomes = running.outcomes_from_json(text, len(cases))
    except (ValueError, TypeError, KeyError, OverflowError, RecursionError):
        return "error", f"{UNREADABLE_ANSWERS} (the answer for {name} is malformed)"
    if all(o.kind == "missing" for o in outcomes):
        raised = _cell_error(run["cells"], source, name)
        if raised:
            return "error", f"✘ {name}: {raised}"
        if raised == "":
            return "error", f"✘ {name}: no function named {name} is defined in the notebook"
    try:
        verdict = ex.judge(cases, outcomes)
    except Exception as exc:  # values no reference can be compared with
        return "error", f"✘ {name}: the answers could not be compared ({type(exc).__name__}: {exc})"
    return verdict.status, verdict.message


def _judge_question(qid: str, text, run: dict) -> tuple[str, str]:
    """The status and message of one question from the value its kernel sent back."""
    if text is None:
        return "error", _no_result(run["status"], run["stopped"], run["note"], qid)
    try:
        if type(text) is not str:
            raise ValueError("not a string")
        defined, value = running.value_from_json(text)
    except (ValueError, TypeError, KeyError, OverflowError, RecursionError):
        return "error", f"{UNREADABLE_ANSWERS} (the answer for {qid} is malformed)"
    if not defined:
        return "error", f"✘ {qid}: the notebook defines no answer {qid}"
    try:
        verdict = questions.QUESTIONS[qid].judge(value)
    except Exception as exc:  # a value no reference can be compared with
        return "error", f"✘ {qid}: the answer could not be compared ({type(exc).__name__}: {exc})"
    return verdict.status, verdict.message


#: Reasons for review written out in one item's message; the rest are counted.
REVIEW_SHOWN = 20


def _scored(name: str, status: str, message: str, points: int, reasons: list[str],
            concerns: list[str] = ()) -> ExerciseResult:
    """The result of one exercise or question.

    A flag makes it ``flagged`` and worth 0 points; otherwise a reason for review (``concerns``)
    makes it ``review``, scored as the check judged it. Either way the check's own verdict ends
    the message.
    """
    earned = points if status == "passed" else 0
    concerns = list(concerns)
    shown = concerns[:REVIEW_SHOWN] + ([f"... and {len(concerns) - REVIEW_SHOWN} more"]
                                       if len(concerns) > REVIEW_SHOWN else [])
    if reasons:
        message = (f"⚑ {name}: flagged as copied; 0 points until an instructor overrides it.\n"
                   + "\n".join(reasons + shown)
                   + f"\nThe check's own verdict was: {status}\n{message}")
        status, earned = "flagged", 0
    elif concerns:
        message = (f"⚠ {name}: listed for review; scored as the check judged it "
                   f"({earned}/{points}) until an instructor has read it.\n" + "\n".join(shown)
                   + f"\nThe check's own verdict was: {status}\n{message}")
        status = "review"
    return ExerciseResult(status, message, earned, points, reasons, shown)


def item_points(name: str) -> int:
    """The points of an item: an exercise of the catalogue or a question."""
    item = checks.CATALOGUE.get(name) or questions.QUESTIONS[name]
    return item.points


def _not_graded(path, root, status: str, reason: str, start: float) -> NotebookResult:
    """A submission none of whose items could be graded: each an error, with ``reason``."""
    notebook, matched_by, student = identify(path, root)
    why = {"unreadable": "the notebook could not be read"}.get(status, "the grader failed on it")
    graded = {n: ExerciseResult("error", f"{why}: {reason}", 0, item_points(n))
              for n in items_of(notebook)}
    names = exercises_of(notebook)
    return NotebookResult(str(path), student, notebook, matched_by, status,
                          time.perf_counter() - start, reason,
                          {n: graded[n] for n in names},
                          questions={n: e for n, e in graded.items() if n not in names})


def _run_in_sandbox(name: str, nb_bytes: bytes, cases: dict, *, timeout, limits, use_sandbox,
                    mpl_cache, run_as: int | None = None
                    ) -> tuple[dict, str, "sandboxing.Outcome | None", str]:
    """Run one submission; its answers (or None), executed notebook text, outcome and problem."""
    case_timeout = engine.CASE_TIMEOUT
    budget = timeout + sum(len(c) * case_timeout + 10 for c in cases.values()) + STARTUP_SECONDS
    with tempfile.TemporaryDirectory(prefix="pdlib-grade-") as tmp:
        workdir = Path(tmp)
        (workdir / name).write_bytes(nb_bytes)
        (workdir / "cases.json").write_text(json.dumps(cases, allow_nan=False))
        argv = [sys.executable, "-c", CHILD_ENTRY, "_execute", name, "--cases", "cases.json",
                "--timeout", repr(float(timeout)), "--case-timeout", repr(float(case_timeout))]
        if run_as is not None:
            argv = [sys.executable, "-c", DROP_TO_USER, str(int(run_as)), *argv]
        try:
            # PYTHONPATH: the run imports the grader's own pdlib, also where the environment's
            # editable install points at another checkout
            outcome = sandboxing.run(argv, workdir, timeout=budget, limits=limits, sandbox=use_sandbox,
                                    mpl_cache=mpl_cache,
                                    env={"PYTHONPATH": str(sandboxing.PACKAGE.parent)})
        except (sandboxing.SandboxUnavailable, OSError) as exc:
            return None, "", None, f"the submission could not be run: {exc}"
        problem = ""
        try:
            answers = _read_answers(workdir)
        except (OSError, ValueError, RecursionError) as exc:
            answers, problem = None, f"{UNREADABLE_ANSWERS} ({exc})"
        try:
            executed = _read_untrusted(workdir / "executed.ipynb", ANSWERS_LIMIT).decode("utf-8")
            nbformat.reads(executed, as_version=4)
        except Exception:  # the kernel could have written anything there
            executed = ""
    return answers, executed, outcome, problem


def _last_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else ""


def grade_submission(path, root, *, seed: int, timeout: float = 120.0, limits=None,
                     use_sandbox: bool = True, mpl_cache=None,
                     run_as: int | None = None) -> NotebookResult:
    """Grade one submission (see the module docstring).

    Parameters
    ----------
    path, root : path
        The submission and the submissions folder it was found in.
    seed : int
        Seed of the random cases.
    timeout : float
        Seconds for the notebook's own cells; the calls of its functions get their own time.
    limits : pdlib.exercises.sandbox.Limits, optional
    use_sandbox : bool
    mpl_cache : path, optional
        From :func:`pdlib.exercises.sandbox.prepare_matplotlib_cache`.
    run_as : int, optional
        A user id to run the notebook as (the grader must be root); for a grader without
        bubblewrap on a machine of its own (Gradescope's container).

    Returns
    -------
    NotebookResult
    """
    start = time.perf_counter()
    path, root = Path(path), Path(root)
    try:
        if path.stat().st_size > SUBMISSION_LIMIT:
            raise ValueError(f"larger than {SUBMISSION_LIMIT // 1024**2} MiB")
        raw = path.read_bytes()
        nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
        source = dict(copying.code_cells(nb))
    except Exception as exc:
        return _not_graded(path, root, "unreadable", f"{type(exc).__name__}: {str(exc)[:300]}", start)
    notebook, matched_by, student = identify(path, root, nb)
    result = NotebookResult(str(path), student, notebook, matched_by, "completed")
    names = exercises_of(notebook)
    if not names:
        result.status = "unknown notebook"
        result.note = ("neither its metadata (pdlib.exercise_notebook) nor its file name names an "
                       "exercise notebook of the course")
        result.seconds = time.perf_counter() - start
        return result
    cases = {n: checks.CATALOGUE[n].cases(seed) for n in names}
    try:
        flags, concerns = copying.examine(sorted(source.items()), copying.forbidden_names(names),
                                          sorted(exercise_notebooks()))
    except Exception as exc:  # never lose a grade to the copying check; have it read instead
        flags, concerns = [], []
        result.note = f"the copying check failed: {type(exc).__name__}: {exc}"
        result.review.append(f"the source could not be read for copying ({type(exc).__name__})")
    result.review += [c.reason for c in concerns]
    name = re.sub(r"[^\w.-]", "_", path.name).lstrip("-.") or "submission.ipynb"
    answers, executed, outcome, problem = _run_in_sandbox(
        name, raw, {n: [transfer.encode(c.args()) for c in cs] for n, cs in cases.items()},
        timeout=timeout, limits=limits or sandboxing.Limits(), use_sandbox=use_sandbox,
        mpl_cache=mpl_cache, run_as=run_as)
    stopped = outcome.stopped if outcome else ""
    if outcome is None:
        result.status, note = "error", problem
    elif stopped:
        result.status, note = "stopped", f"stopped by the sandbox: {stopped}"
    elif answers is None:
        result.status = "error"
        note = f"{problem}; exit code {outcome.returncode}: {_last_line(outcome.stderr) or _last_line(outcome.stdout)}"
    else:
        result.status = answers["status"]
        note = "" if result.status == "completed" else _last_line(outcome.stdout)
    result.note = "; ".join(p for p in (note, result.note) if p)
    run = {"status": result.status, "stopped": stopped, "note": note,
           "cells": answers["cells"] if answers else {}}
    for n in names:
        ex = checks.CATALOGUE[n]
        if answers is None and outcome is not None and not stopped:
            status, message = "error", problem or UNREADABLE_ANSWERS
        else:
            status, message = _judge(n, cases[n], (answers or {}).get("answers", {}).get(n), run, source)
        reasons = [f.reason for f in flags if f.exercise in (n, None)]
        result.exercises[n] = _scored(n, status, message, ex.points, reasons, result.review)
    for qid in questions_of(notebook):
        question = questions.QUESTIONS[qid]
        if answers is None and outcome is not None and not stopped:
            status, message = "error", problem or UNREADABLE_ANSWERS
        else:
            status, message = _judge_question(qid, (answers or {}).get("values", {}).get(qid), run)
        reasons = [f.reason for f in flags if f.exercise is None]
        result.questions[qid] = _scored(qid, status, message, question.points, reasons,
                                        result.review)
    result.executed = executed or nbformat.writes(nb)
    result.seconds = time.perf_counter() - start
    return result


def _placed(result: NotebookResult, sub: "intake.Submission") -> NotebookResult:
    """``result`` with the student, name, place and attempt the download gives it."""
    result.path, result.student, result.name = sub.shown, sub.student, sub.name
    result.late, result.attempt, result.mtime = sub.late, sub.attempt, sub.mtime
    return result


def grade(submissions, timeout: float = 120.0, jobs: int | None = None, progress: bool = True,
          sandbox: bool = True, seed: int | None = None, memory: int | str = 2 * 1024**3,
          exclude=(), layout: str = "auto", names: str | None = None, copies: str = "latest",
          only=None, zip_limits: "intake.ZipLimits" = intake.ZipLimits(),
          students_found=None, run_as: int | None = None) -> Report:
    """Grade every ``.ipynb`` of ``submissions`` (a folder, recursively, or a zip), in parallel.

    Parameters
    ----------
    submissions : path or list of path
        Downloads, each a folder or a ``.zip`` (:func:`pdlib.exercises.intake.collect`):
        one folder per student, files named after the student, or an LMS's layout.
    timeout : float
        Seconds each notebook's cells may run (> 0).
    jobs : int, optional
        Submissions graded at once (>= 1); all cores by default.
    progress : bool
        Show a progress bar on stderr.
    sandbox : bool
        Run each submission in a sandbox (:mod:`pdlib.exercises.sandbox`); False runs them with
        the grader's own rights.
    seed : int, optional
        Seed of the random cases (>= 0); a fresh one for every run by default. The report
        records it, and passing it again repeats the run.
    memory : int or str
        Memory of each sandbox, in bytes or as ``"2G"``.
    exclude : iterable of path
        Files or folders under ``submissions`` not to grade (e.g. the feedback folder).
    layout : str
        One of :data:`pdlib.exercises.intake.LAYOUTS`.
    names : str, optional
        ``--names``: a regular expression that replaces the layout.
    copies : str
        Which copy of a student's exercise notebook counts: ``"latest"`` or ``"best"``.
    only : iterable of str, optional
        Grade only these students (every one must have a submission).
    zip_limits : pdlib.exercises.intake.ZipLimits
    students_found : callable, optional
        Called with the set of every student found, before anything is graded (and before
        ``only`` selects); an exception it raises stops the run.
    run_as : int, optional
        Run the notebooks as this user id (see :func:`grade_submission`).

    Returns
    -------
    Report

    Raises
    ------
    ValueError
        For a missing folder or an argument out of range.
    pdlib.exercises.sandbox.SandboxUnavailable
        If ``sandbox`` is true and no sandbox can be made here.
    """
    sources = [Path(s) for s in (submissions if isinstance(submissions, (list, tuple))
                                 else [submissions])]
    for source in sources:
        if not (source.is_dir() or source.is_file()):
            raise ValueError(f"submissions must be a folder or a .zip, got {source}")
    if copies not in ("latest", "best"):
        raise ValueError(f"--copies must be latest or best, not {copies!r}")
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"--timeout must be a positive number of seconds, not {timeout}")
    if jobs is not None and jobs < 1:
        raise ValueError(f"--jobs must be at least 1, not {jobs}")
    if seed is not None and not 0 <= seed < 2**63:
        raise ValueError(f"--seed must be a whole number >= 0, not {seed}")
    limits = sandbox_limits(memory)
    if sandbox:
        ok, why = sandboxing.available()
        if not ok:
            raise sandboxing.SandboxUnavailable(why)
        detail = why
    else:
        detail = "--no-sandbox: the submissions ran with the grader's own rights"
    seed = secrets.randbits(32) if seed is None else int(seed)
    report = Report(seed, {"enabled": bool(sandbox), "detail": detail},
                    str(sources[0]) if len(sources) == 1 else ", ".join(map(str, sources)),
                    copies=copies)
    jobs = jobs or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="pdlib-grade-run-") as tmp:
        subs = []
        for i, source in enumerate(sources):
            found = intake.collect(source, Path(tmp) / f"source-{i}", layout=layout, names=names,
                                   exclude=exclude, zip_limits=zip_limits)
            subs += found.submissions
            report.notes += found.notes
        if students_found is not None:
            students_found({s.student for s in subs})
        if only is not None:
            wanted = set(only)
            unknown = wanted - {s.student for s in subs}
            if unknown:
                raise ValueError(f"--only: no submission of {', '.join(sorted(unknown))}")
            subs = [s for s in subs if s.student in wanted]
        paths = subs
        try:
            mpl_cache = sandboxing.prepare_matplotlib_cache(Path(tmp) / "matplotlib")
        except Exception:  # without the cache each run builds its own: slower, not wrong
            mpl_cache = None
        bar = _progress_bar(len(paths), progress)
        lock = threading.Lock()

        def one(sub: "intake.Submission") -> NotebookResult:
            path, root = sub.path, sub.path.parent
            if bar is not None:
                with lock:
                    name = sub.shown
                    bar.set_postfix_str(name if len(name) <= 60 else "…" + name[-59:])
            start = time.perf_counter()
            try:
                return _placed(grade_submission(path, root, seed=seed, timeout=timeout,
                                                limits=limits, use_sandbox=sandbox,
                                                mpl_cache=mpl_cache, run_as=run_as), sub)
            except Exception as exc:  # one submission must never stop the run
                return _placed(_not_graded(path, root, "error",
                                           f"{type(exc).__name__}: {str(exc)[:300]}", start), sub)

        try:
            with ThreadPoolExecutor(max_workers=jobs) as pool:
                for fut in as_completed([pool.submit(one, p) for p in paths]):
                    report.notebooks.append(fut.result())
                    if bar is not None:
                        bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    report.notebooks.sort(key=lambda r: r.path)
    report.count()
    return report


def sandbox_limits(memory) -> sandboxing.Limits:
    """The sandbox's limits with ``memory`` (bytes, or an amount such as ``"2G"``)."""
    memory_bytes = memory if isinstance(memory, int) else parse_memory(memory)
    if memory_bytes < 128 * 1024**2:
        raise ValueError(f"--memory must be at least 128M, not {memory_bytes} bytes")
    return sandboxing.Limits(memory_bytes=memory_bytes)


def _progress_bar(total: int, show: bool):
    if not show:
        return None
    from tqdm import tqdm  # only for the command line

    return tqdm(total=total, file=sys.stderr, unit="notebook", desc="grading", dynamic_ncols=True,
                bar_format="{desc}: {n}/{total} |{bar}| {elapsed} elapsed, {remaining} left{postfix}")
