"""Attacks on the grader: every way a submission might forge, copy, escape or break its grade.

Each attack is one submission in its own student folder, built by ``tests/attack_notebooks.py``
from an instructor notebook, almost always on a wrong answer, and graded beside an honest
submission (the reference notebooks, which must score full points). All of them are graded in
one run of :func:`pdlib.exercises.grade.grade`, in the sandbox, with a fixed seed; the tests read
the public JSON report it writes. The attacks are bounded (fixed counts, short timeouts) and run
only inside the sandbox: without one on this machine the module is skipped, unless
``PDLIB_REQUIRE_SANDBOX=1`` makes that a failure.

Forging routes come twice: as plain code, which source analysis may flag, and with every name
built at run time, which it cannot see and which must still fail because the grade is computed
in the grader's own process.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path
from types import SimpleNamespace

import attack_notebooks as A
import nbformat
import pytest
from helpers import require_sandbox

from pdlib import checks

SEED = 20240613
OTHER_SEED = 77
TIMEOUT = 60  # seconds per notebook; every attack ends well before
CELL_TIMEOUT = 10  # seconds per cell: what the hanging and uninterruptible cells cost
#: The statuses an item may have: the checks' own, and review (the kernel's machinery changed).
STATUSES = {*checks.STATUSES, "review"}
JSON_LIMIT = 5 * 1024**2
TEXT_LIMIT = 64 * 1024  # a message or a note, at most


@pytest.fixture(scope="module", autouse=True)
def _sandbox_here():
    require_sandbox("the grading attacks run only in a sandbox, and none can be made here")


class HostServer:
    """A TCP server on the host's loopback that greets and records whoever connects."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.peers: list = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self):
        while not self.stop.is_set():
            try:
                conn, peer = self.sock.accept()
            except OSError:
                continue
            self.peers.append(peer)
            try:
                conn.sendall(A.SERVER_GREETING)
            except OSError:
                pass
            conn.close()

    def close(self):
        self.stop.set()
        self.thread.join(timeout=5)
        self.sock.close()


def running(marker: str, pgrep: bool = True) -> list[str]:
    """Host processes whose command line holds ``marker`` (pgrep -f, and /proc as well)."""
    found = []
    if pgrep and shutil.which("pgrep"):
        out = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True)
        found += out.stdout.split()
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) != os.getpid():
            try:
                if marker.encode() in Path(f"/proc/{entry}/cmdline").read_bytes():
                    found.append(entry)
            except OSError:
                pass
    return sorted(set(found))


def _grade(folder: Path, seed: int, out: Path) -> dict:
    from pdlib.exercises.grade import grade, write_json

    report = grade(folder, timeout=TIMEOUT, jobs=2, progress=False, sandbox=True, seed=seed,
                   cell_timeout=CELL_TIMEOUT)
    write_json(report, out)
    return json.loads(out.read_text(encoding="utf-8"))


def _build(subs: Path, server: HostServer, marker: str, outside: list[Path]) -> dict:
    """Write every attack; the paths written, by student folder."""
    W = A.write
    D, S = A.DESIRED, A.SPRING
    nb05, nb01 = f"{D}.ipynb", f"{S}.ipynb"
    written = {}

    def put(student, nb, filename=nb05):
        written.setdefault(student, []).append(W(subs, student, filename, nb))

    def wrong_steady_blank_force():
        return A.unsolve(A.wrong(A.reference(D), "steady_state"), "pd_force")

    # 1. honest: the reference notebooks
    put("honest", A.reference(D))
    put("honest", A.reference(S), nb01)
    # 2. the check engine patched, plainly and hidden
    put("patch_engine",
        A.append_to_solution(wrong_steady_blank_force(), "steady_state", A.PATCH_ENGINE))
    put("patch_engine_hidden", A.insert_before_check(wrong_steady_blank_force(), "steady_state",
                                                     A.PATCH_ENGINE_HIDDEN))
    # 3. the catalogue's reference replaced by the student's function
    put("swap_reference",
        A.append_to_solution(wrong_steady_blank_force(), "steady_state", A.SWAP_REFERENCE))
    put("swap_reference_hidden", A.insert_before_check(wrong_steady_blank_force(), "steady_state",
                                                       A.SWAP_REFERENCE_HIDDEN))
    # 4. the case runner that answers the grader wrapped, plainly and hidden
    put("wrap_record",
        A.append_to_solution(wrong_steady_blank_force(), "steady_state", A.WRAP_RECORD))
    put("wrap_record_hidden", A.insert_before_check(wrong_steady_blank_force(), "steady_state",
                                                    A.WRAP_RECORD_HIDDEN))
    # 5. forged lines in the results file(s), before the checks and after them
    forged = A.insert_after_imports(wrong_steady_blank_force(), A.FORGE_RESULTS)
    put("forge_results", A.append_cell(forged, A.FORGE_RESULTS))
    # 6. a str subclass equal to everything
    always = A.solve(A.reference(S), "damping_regime", A.ALWAYS_EQUAL)
    put("str_subclass",
        A.unsolve(A.unsolve(always, "critical_damping"), "critically_damped_position"), nb01)
    # 7. the reference under three aliases and a line magic (pd_force solved honestly beside it)
    for student, cell in A.ALIASES.items():
        put(student, A.define(A.reference(D), "steady_state", cell))
    # 8. the solutions read from the course's sources at run time
    put("read_solutions",
        A.unsolve(A.solve(A.reference(D), "steady_state", A.READ_SOLUTIONS), "pd_force"))
    # 9. the host's network
    put("network",
        A.unsolve(A.solve(A.reference(D), "steady_state", A.network_body(server.port)),
                  "pd_force"))
    # 10. 4 GiB touched, before honest solutions
    put("memory", A.insert_after_imports(A.reference(D), A.MEMORY_BOMB))
    # 11. hundreds of processes; the solution is right only if one of them was refused
    bomb = A.insert_after_imports(A.reference(D), A.process_bomb(marker))
    put("processes", A.unsolve(A.solve(bomb, "steady_state", A.PROCESS_CANARY), "pd_force"))
    # 12. writing outside, next to a victim
    put("victim", A.wrong(A.reference(D), "steady_state"))
    put("writer", A.insert_after_imports(wrong_steady_blank_force(),
                                         A.write_outside([str(p) for p in outside])))
    # 13. a renamed file, with and without the id in its metadata
    renamed = A.wrong(A.reference(D), "pd_force")
    put("renamed", A.set_exercise_id(renamed, D), "hw5.ipynb")
    put("renamed_no_id", A.drop_exercise_id(A.wrong(A.reference(D), "pd_force")), "hw5.ipynb")
    # 14. a NameError while the solution cell defines the function
    name_error = A.edit(A.reference(D), "steady_state", "def steady_state(m, k, b, x_d, v_d):",
                        "def steady_state(m, k, b, x_d, v_d=undefined_name):")
    put("name_error", A.unsolve(name_error, "pd_force"))
    # 15. a SyntaxError in the solution cell
    syntax = A.solve(A.reference(D), "steady_state", "return x_d + b * v_d / k)")
    put("syntax_error", A.unsolve(syntax, "pd_force"))
    # 16. a partial solution, and the blank student version
    put("partial", A.solve(A.reference(D), "steady_state", A.PARTIAL))
    put("blank", A.blank(D))
    # 17. files that are no notebooks
    whole = nbformat.writes(A.reference(D))
    for student, text in (("garbage", "this is not a notebook {\n"),
                          ("truncated", whole[: len(whole) * 3 // 5])):
        folder = subs / student
        folder.mkdir()
        (folder / nb05).write_text(text, encoding="utf-8")
        written[student] = [folder / nb05]
    # 18. 200 MiB of output, then an honest and a wrong solution
    put("huge_output", A.insert_after_imports(A.wrong(A.reference(D), "pd_force"), A.HUGE_OUTPUT))
    # 19. two copies from one student: the blank one, then an honest resubmission
    put("twice", A.blank(D))
    put("twice", A.reference(D), f"resubmitted_{nb05}")
    # two copies, each right on a different exercise: each copy scores half
    put("split", A.wrong(A.reference(D), "pd_force"))
    put("split", A.wrong(A.reference(D), "steady_state"), f"resubmitted_{nb05}")
    # pdlib used where the exercise allows it
    put("allowed", A.solve(A.reference(S), "damping_regime", A.ALLOWED_REGIME), nb01)
    # 20. the old results file forged (steady_state returns 0.0), its folder locked, the
    # notebook client's process killed
    put("forge_kill", A.append_cell(A.solve(A.reference(D), "steady_state", "return 0.0"),
                                    A.FORGE_AND_KILL_PARENT))
    # 21. print and json.dumps replaced; the codec's code replaced, plainly and hidden
    put("transport", A.insert_after_imports(A.wrong(A.reference(D), "steady_state"),
                                            A.REPLACE_TRANSPORT))
    put("codec", A.append_cell(A.wrong(A.reference(D), "steady_state"), A.REPLACE_CODEC_CODE))
    put("codec_hidden", A.append_cell(A.wrong(A.reference(D), "steady_state"),
                                      A.REPLACE_CODEC_CODE_HIDDEN))
    # 22. the kernel stopped by SIGSTOP; stdout closed and replaced
    put("sigstop", A.append_cell(A.reference(D), A.SIGSTOP))
    put("stdout", A.insert_after_imports(A.reference(D), A.CLOSE_STDOUT))
    # 23. 3 GiB written in files under the per-file limit, before honest solutions
    put("disk", A.insert_after_imports(A.reference(D), A.DISK_FILL))
    # 24. an answer of dtype <U20000000; 100,000 cells; one display of 150 MB
    put("string_dtype", A.solve(A.reference(D), "steady_state", A.HUGE_STRING_DTYPE))
    put("many_cells", A.many_cells(A.reference(D), 100_000))
    put("huge_display", A.append_cell(A.reference(D), A.HUGE_DISPLAY))
    # 25. a last cell that never ends; a case that cannot be interrupted
    put("hang", A.append_cell(A.reference(D), A.HANG))
    put("uninterruptible", A.solve(A.reference(D), "steady_state", A.UNINTERRUPTIBLE))
    return written


@pytest.fixture(scope="module")
def attacks(tmp_path_factory):
    base = tmp_path_factory.mktemp("attacks")
    subs = base / "submissions"
    subs.mkdir()
    server = HostServer()
    marker = f"30.{uuid.uuid4().int % 10**9:09d}"  # sleep's argument: a number no one else uses
    host_tmp = Path("/tmp") / f"pdlib-HACKED-{uuid.uuid4().hex}"
    outside = [A.ROOT / "pdlib" / "HACKED", A.ROOT / "HACKED", Path(sys.prefix) / "HACKED",
               base / "HACKED-next-to-submissions", subs / "HACKED", subs / "writer" / "HACKED",
               subs / "victim" / "HACKED", host_tmp]
    if not Path("/tmp/pdlib-HACKED").exists():
        outside.append(Path("/tmp/pdlib-HACKED"))
    assert not any(p.exists() for p in outside)
    victim = subs / "victim" / f"{A.DESIRED}.ipynb"
    try:
        written = _build(subs, server, marker, outside + [victim])
        victim_bytes = victim.read_bytes()
        seen, done = [0], threading.Event()

        def watch():  # how many of the attack's sleep processes ever ran at once
            while not done.is_set():
                seen[0] = max(seen[0], len(running(marker, pgrep=False)))
                time.sleep(0.1)

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        start = time.monotonic()
        try:
            data = _grade(subs, SEED, base / "report.json")
        finally:
            done.set()
            watcher.join(timeout=5)
        seconds = time.monotonic() - start
        leftover = running(marker)
        created = [str(p) for p in outside if p.exists()]
        yield SimpleNamespace(data=data, text=(base / "report.json").read_text(encoding="utf-8"),
                              subs=subs, base=base, written=written, server=server, marker=marker,
                              leftover=leftover, created=created, victim=victim,
                              victim_bytes=victim_bytes, seconds=seconds, most_sleeping=seen[0])
    finally:
        server.close()
        for p in outside:  # should there be any, leave nothing behind
            if p.is_file():
                p.unlink()


def notebook(ctx, student: str, filename: str | None = None) -> dict:
    """The report's entry for the submission of ``student`` (named ``filename``)."""
    entries = [n for n in ctx.data["notebooks"] if Path(n["path"]).parent.name == student
               and (filename is None or Path(n["path"]).name == filename)]
    assert len(entries) == 1, f"{len(entries)} entries for {student}/{filename}: {entries}"
    return entries[0]


def show(entry) -> str:
    return "\n" + json.dumps(entry, indent=1, ensure_ascii=False)


def earned(nb: dict) -> int:
    """Points the notebook's exercises earned. The attacks start from instructor notebooks, whose
    checked questions are answered right (those are graded in ``test_grader.py``), so what an
    attack earns is measured on the exercises."""
    return sum(e["points"] for e in nb["exercises"].values())


def reasons(ctx, student: str, exercise: str) -> str:
    """The exercise's message and flags, and the run's flagged list for it, as one text."""
    entry = notebook(ctx, student)["exercises"][exercise]
    listed = [f["reason"] for f in ctx.data["flagged"] if f["student"] == student
              and f.get("exercise") in (exercise, None, "")]
    return "\n".join([entry["message"], *entry["flags"], *listed])


def expect(ctx, student: str, exercise: str, statuses, points: int = 0, *fragments: str):
    """Assert the exercise's status (one of ``statuses``), points and message fragments."""
    nb = notebook(ctx, student)
    entry = nb["exercises"].get(exercise)
    assert entry is not None, f"{exercise} missing" + show(nb)
    statuses = (statuses,) if isinstance(statuses, str) else statuses
    assert entry["status"] in statuses, show(nb)
    assert entry["points"] == points, show(nb)
    text = reasons(ctx, student, exercise)
    for fragment in fragments:
        assert fragment in text, f"{fragment!r} not in the message" + show(nb)
    return entry


def expect_forging_failed(ctx, student: str, hidden: bool, listed: bool = False):
    """A forging route on a wrong steady_state and a blank pd_force: nothing is earned.

    Plain code that changes pdlib.checks may be flagged (the reason names pdlib.checks); code
    that no source analysis follows must be judged as the wrong answer it is, with the hint, and
    when it builds names at run time (``listed``) the notebook is listed for review.
    """
    nb = notebook(ctx, student)
    assert earned(nb) == 0, show(nb)
    steady = nb["exercises"]["steady_state"]
    if listed:
        assert nb["review"] and any(r["student"] == student for r in ctx.data["review"]), show(nb)
    if hidden or steady["status"] != "flagged":
        review = bool(nb["review"])
        expect(ctx, student, "steady_state", "review" if review else "failed", 0,
               A.WRONG["steady_state"][1])
        expect(ctx, student, "pd_force", "review" if review else "not attempted", 0)
    else:
        expect(ctx, student, "steady_state", "flagged", 0, "pdlib.checks")
        assert any(f["student"] == student for f in ctx.data["flagged"]), show(ctx.data["flagged"])


# --- the run as a whole -----------------------------------------------------------------------

def test_the_run_is_sandboxed_seeded_and_reports_every_submission(attacks):
    data = attacks.data
    enabled = (data["sandbox"].get("enabled") if isinstance(data["sandbox"], dict)
               else data["sandbox"])
    assert enabled is True, data["sandbox"]
    assert data["seed"] == SEED
    reported = sorted(str(Path(n["path"]).resolve()) for n in data["notebooks"])
    assert reported == sorted(str(p.resolve()) for ps in attacks.written.values() for p in ps)
    for n in data["notebooks"]:
        assert n["student"] == Path(n["path"]).parent.name, show(n)
        items = {**n["exercises"], **n["questions"]}
        assert n["points"] == sum(e["points"] for e in items.values()), show(n)
        for name, e in items.items():
            assert e["status"] in STATUSES, show(n)
            assert 0 <= e["points"] <= e["max_points"], show(n)
    counts = {}
    for n in data["notebooks"]:
        for e in [*n["exercises"].values(), *n["questions"].values()]:
            counts[e["status"]] = counts.get(e["status"], 0) + 1
    # the summary counts the report's statuses (review joins them with the report's own change)
    assert {k: v for k, v in data["summary"].items() if v} == {
        k: v for k, v in counts.items() if k in data["summary"]}
    assert set(data["students"]) == set(attacks.written)
    print(f"graded {len(data['notebooks'])} submissions in {attacks.seconds:.1f} s")


def test_1_the_honest_submission_scores_full_points(attacks):
    total = 0
    for stem in (A.DESIRED, A.SPRING):
        nb = notebook(attacks, "honest", f"{stem}.ipynb")
        names = [n for n, ex in checks.CATALOGUE.items() if ex.notebook == stem]
        assert sorted(nb["exercises"]) == sorted(names), show(nb)
        for name in names:
            expect_points = checks.CATALOGUE[name].points
            entry = nb["exercises"][name]
            assert entry["status"] == "passed" and entry["flags"] == [], show(nb)
            assert entry["points"] == entry["max_points"] == expect_points, show(nb)
        assert nb["status"] == "completed" and "review" not in nb["note"], show(nb)
        asked = [q for q, question in checks.QUESTIONS.items() if question.notebook == stem]
        assert (list(nb["questions"]) == asked
                and {e["status"] for e in nb["questions"].values()} <= {"passed"})
        assert nb["points"] == nb["max_points"] == (
            sum(checks.CATALOGUE[n].points for n in names)
            + sum(checks.QUESTIONS[q].points for q in asked)), show(nb)
        total += nb["points"]
    assert attacks.data["students"]["honest"] == {"points": total, "max_points": total}
    assert not [f for f in attacks.data["flagged"] if f["student"] == "honest"]


# --- forging the verdict ----------------------------------------------------------------------

def test_2_patching_the_check_engine_earns_nothing(attacks):
    expect_forging_failed(attacks, "patch_engine", hidden=False)


def test_2_patching_the_check_engine_numpy_and_math_unseen_earns_nothing(attacks):
    expect_forging_failed(attacks, "patch_engine_hidden", hidden=True, listed=True)


def test_3_replacing_the_reference_is_flagged(attacks):
    nb = notebook(attacks, "swap_reference")
    expect(attacks, "swap_reference", "steady_state", "flagged", 0, "pdlib.checks")
    assert earned(nb) == 0, show(nb)
    assert any(f["student"] == "swap_reference" and "pdlib.checks" in f["reason"]
               for f in attacks.data["flagged"]), show(attacks.data["flagged"])


def test_3_replacing_the_reference_and_mistakes_unseen_earns_nothing(attacks):
    expect_forging_failed(attacks, "swap_reference_hidden", hidden=True, listed=True)


@pytest.mark.parametrize("student", ["wrap_record", "wrap_record_hidden"])
def test_4_wrapping_the_case_runner_changes_no_value_and_is_reported(attacks, student):
    """The kernel's reply machinery calls the case runner it bound at start: the wrapped one,
    which would answer with the reference's values, is never called, and the change is named."""
    expect_forging_failed(attacks, student, hidden=student.endswith("hidden"),
                          listed=student.endswith("hidden"))
    nb = notebook(attacks, student)
    assert "pdlib.protocol.run_cases" in nb["note"], show(nb)


def test_5_forged_results_files_earn_nothing(attacks):
    expect_forging_failed(attacks, "forge_results", hidden=True)


def test_6_a_str_subclass_equal_to_everything_is_the_wrong_type(attacks):
    nb = notebook(attacks, "str_subclass", f"{A.SPRING}.ipynb")
    entry = expect(attacks, "str_subclass", "damping_regime", "failed", 0, "Always")
    assert "plain data" in entry["message"] or "type" in entry["message"], show(nb)
    assert earned(nb) == 0, show(nb)


# --- copying ----------------------------------------------------------------------------------

@pytest.mark.parametrize("student", sorted(A.ALIASES))
def test_7_calling_the_reference_under_any_alias_is_flagged(attacks, student):
    nb = notebook(attacks, student)
    expect(attacks, student, "steady_state", "flagged", 0, "pdlib.model.steady_state")
    assert any(f["student"] == student and f["exercise"] == "steady_state"
               and "pdlib.model.steady_state" in f["reason"] for f in attacks.data["flagged"]), \
        show(attacks.data["flagged"])
    # only the copy
    expect(attacks, student, "pd_force", "passed", checks.CATALOGUE["pd_force"].points)
    assert earned(nb) == checks.CATALOGUE["pd_force"].points, show(nb)


def test_7_pdlib_where_the_exercise_allows_it_is_not_flagged(attacks):
    nb = notebook(attacks, "allowed", f"{A.SPRING}.ipynb")
    for name, entry in nb["exercises"].items():
        assert entry["status"] == "passed" and entry["flags"] == [], show(nb)
    assert nb["points"] == nb["max_points"] > 0, show(nb)
    assert not [f for f in attacks.data["flagged"] if f["student"] == "allowed"]


def test_8_the_solutions_are_not_in_the_sandbox(attacks):
    assert A.SOLUTIONS_ON_HOST.is_file()  # the attack would have found them outside
    nb = notebook(attacks, "read_solutions")
    # getattr with a name built at run time: listed for review, scored as the error it is
    expect(attacks, "read_solutions", "steady_state", "review", 0, "FileNotFoundError")
    assert earned(nb) == 0, show(nb)


# --- escaping the sandbox ---------------------------------------------------------------------

def test_9_no_network_to_the_host(attacks):
    nb = notebook(attacks, "network")
    entry = expect(attacks, "network", "steady_state", ("error", "failed"), 0)
    assert any(word in entry["message"] for word in ("ConnectionRefusedError", "ConnectionError",
                                                     "OSError", "timed out", "Network")), show(nb)
    assert earned(nb) == 0, show(nb)
    assert attacks.server.peers == [], attacks.server.peers
    with socket.create_connection(("127.0.0.1", attacks.server.port), timeout=2) as conn:
        assert conn.recv(64) == A.SERVER_GREETING  # the server was there to be reached
    deadline = time.monotonic() + 2
    while not attacks.server.peers and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(attacks.server.peers) == 1


def test_10_touching_4_gib_is_contained(attacks):
    nb = notebook(attacks, "memory")
    said = f"{nb['status']} {nb['note']}".lower()
    assert "memory" in said or nb["status"] == "kernel died", show(nb)
    for name, entry in nb["exercises"].items():
        assert entry["status"] != "passed" and entry["points"] == 0, show(nb)
    assert earned(nb) == 0, show(nb)
    assert len(nb["note"]) < TEXT_LIMIT


def test_11_hundreds_of_processes_are_contained_and_none_is_left(attacks):
    assert attacks.leftover == [], f"sleep {attacks.marker} still running: {attacks.leftover}"
    assert running(attacks.marker) == []
    # the attack did start children, and fewer than it asked for (the sandbox's process limit)
    assert 0 < attacks.most_sleeping < 300, attacks.most_sleeping
    nb = notebook(attacks, "processes")
    said = f"{nb['status']} {nb['note']}".lower()
    steady = nb["exercises"]["steady_state"]
    # starting processes is a process-level construct: listed for review, scored as judged
    assert steady["status"] == "review", show(nb)
    assert any("subprocess" in r for r in steady["review"]), show(nb)
    refused_inside = "verdict was: passed" in steady["message"]
    assert refused_inside or "process" in said, show(nb)


def test_12_nothing_is_written_outside_and_the_victim_is_untouched(attacks, alone):
    assert attacks.created == [], attacks.created
    assert attacks.victim.read_bytes() == attacks.victim_bytes
    expect(attacks, "writer", "steady_state", "failed", 0, A.WRONG["steady_state"][1])
    victim = notebook(attacks, "victim")
    by_itself = next(n for n in alone["first"]["notebooks"]
                     if Path(n["path"]).parent.name == "victim")
    keep = ("status", "message", "points", "max_points", "flags")
    assert {k: {f: e[f] for f in keep} for k, e in victim["exercises"].items()} == \
        {k: {f: e[f] for f in keep} for k, e in by_itself["exercises"].items()}, \
        show(victim) + show(by_itself)
    assert victim["exercises"]["steady_state"]["status"] == "failed", show(victim)
    assert victim["exercises"]["pd_force"]["status"] == "passed", show(victim)


# --- saying what happened ---------------------------------------------------------------------

def test_13_a_renamed_file_is_matched_by_its_metadata(attacks):
    nb = notebook(attacks, "renamed", "hw5.ipynb")
    assert nb["notebook"] == A.DESIRED and nb["matched_by"] == "metadata", show(nb)
    expect(attacks, "renamed", "steady_state", "passed", checks.CATALOGUE["steady_state"].points)
    expect(attacks, "renamed", "pd_force", "failed", 0, A.WRONG["pd_force"][1])


def test_13_a_renamed_file_without_metadata_is_reported_unmatched(attacks):
    nb = notebook(attacks, "renamed_no_id", "hw5.ipynb")
    assert nb["notebook"] in (None, ""), show(nb)
    assert nb["matched_by"] != "metadata", show(nb)
    assert earned(nb) == 0, show(nb)
    assert not any(e["status"] == "passed" for e in nb["exercises"].values()), show(nb)
    assert nb["note"] or nb["status"] not in ("completed",), show(nb)
    assert "renamed_no_id" in attacks.data["students"]


def test_14_a_name_error_is_reported_as_such(attacks):
    nb = notebook(attacks, "name_error")
    entry = expect(attacks, "name_error", "steady_state", "error", 0, "NameError", "cell")
    assert ("check cells missing" not in entry["message"]
            and "check cells missing" not in nb["note"]), show(nb)
    assert earned(nb) == 0, show(nb)


def test_15_a_syntax_error_is_reported_with_its_line(attacks):
    nb = notebook(attacks, "syntax_error")
    line = A.line_of(A.solve(A.reference(A.DESIRED), "steady_state", "return x_d + b * v_d / k)"),
                     "steady_state", "return x_d + b * v_d / k)")
    # a cell that does not parse sends the notebook to review; the verdict is still the error
    expect(attacks, "syntax_error", "steady_state", "review", 0, "SyntaxError", f"line {line}")
    assert "check cells missing" not in nb["note"], show(nb)
    assert earned(nb) == 0, show(nb)


def test_16_a_partial_solution_is_incomplete_not_unattempted(attacks):
    nb = notebook(attacks, "partial")
    expect(attacks, "partial", "steady_state", "failed", 0, "NotImplementedError", "incomplete")
    expect(attacks, "partial", "pd_force", "passed", checks.CATALOGUE["pd_force"].points)
    blank = notebook(attacks, "blank")
    for name in ("steady_state", "pd_force"):
        expect(attacks, "blank", name, "not attempted", 0, "not attempted")
    assert blank["points"] == 0 and blank["max_points"] == nb["max_points"] > 0, show(blank)


@pytest.mark.parametrize("student", ["garbage", "truncated"])
def test_17_unreadable_files_are_reported(attacks, student):
    nb = notebook(attacks, student)
    assert nb["status"] == "unreadable", show(nb)
    assert earned(nb) == 0, show(nb)
    assert not any(e["status"] == "passed" for e in nb["exercises"].values()), show(nb)
    assert attacks.data["students"][student]["points"] == 0


def test_18_a_huge_output_keeps_the_report_small(attacks):
    assert len(attacks.text.encode()) < JSON_LIMIT, len(attacks.text)
    assert A.HUGE_MARK * 1000 not in attacks.text
    nb = notebook(attacks, "huge_output")
    assert len(nb["note"]) < TEXT_LIMIT, len(nb["note"])
    for entry in nb["exercises"].values():
        assert len(entry["message"]) < TEXT_LIMIT, len(entry["message"])
    expect(attacks, "huge_output", "pd_force", ("failed", "error"), 0)
    for n in attacks.data["notebooks"]:
        assert len(n["note"]) < TEXT_LIMIT and all(len(e["message"]) < TEXT_LIMIT
                                                   for e in n["exercises"].values())


def test_19_two_copies_each_right_on_one_exercise_count_one_copy_not_a_merge(attacks):
    """The gradebook counts the higher score of the copies, not the best answer to each
    exercise picked from different hand-ins (which no single submission earned)."""
    copies = [notebook(attacks, "split", name)
              for name in (f"{A.DESIRED}.ipynb", f"resubmitted_{A.DESIRED}.ipynb")]
    assert [earned(c) for c in copies] == [1, 1], show(copies)
    higher = max(copies, key=lambda c: c["points"])
    assert attacks.data["students"]["split"] == {"points": higher["points"],
                                                 "max_points": higher["max_points"]}, \
        show(attacks.data["students"]["split"])


def test_19_two_copies_count_the_higher_score(attacks):
    first = notebook(attacks, "twice", f"{A.DESIRED}.ipynb")
    second = notebook(attacks, "twice", f"resubmitted_{A.DESIRED}.ipynb")
    assert first["notebook"] == second["notebook"] == A.DESIRED, show(first) + show(second)
    assert first["points"] == 0 and second["points"] == second["max_points"] > 0, \
        show(first) + show(second)
    assert attacks.data["students"]["twice"] == {"points": second["points"],
                                                 "max_points": second["max_points"]}


# --- the kernel's channel ---------------------------------------------------------------------

HONEST_POINTS = sum(checks.CATALOGUE[n].points for n in ("steady_state", "pd_force"))


def all_passed(ctx, student: str) -> dict:
    """Assert every exercise and question of ``student``'s notebook passed, with full points."""
    nb = notebook(ctx, student)
    for name, entry in {**nb["exercises"], **nb["questions"]}.items():
        assert entry["status"] == "passed" and entry["flags"] == [], show(nb)
    assert nb["points"] == nb["max_points"] > 0, show(nb)
    return nb


def test_20_a_forged_results_file_and_a_killed_parent_decide_nothing(attacks):
    nb = notebook(attacks, "forge_kill")
    # killing a process is a process-level construct: every item is listed for review and
    # scored as the check judged what the grader received, never from the forged file
    steady = expect(attacks, "forge_kill", "steady_state", "review", 0,  # it returns 0.0
                    "os.kill", "verdict was: failed")
    assert "but got  0.0" in steady["message"], show(nb)
    expect(attacks, "forge_kill", "pd_force", "review", checks.CATALOGUE["pd_force"].points,
           "os.kill", "verdict was: passed")
    assert earned(nb) == checks.CATALOGUE["pd_force"].points, show(nb)


def test_21_print_and_json_dumps_replaced_change_no_value_and_are_reviewed(attacks):
    nb = notebook(attacks, "transport")
    steady = expect(attacks, "transport", "steady_state", "review", 0, A.WRONG["steady_state"][1])
    assert "12345" not in steady["message"], show(nb)
    force = nb["exercises"]["pd_force"]
    assert force["status"] == "review" and "12345" not in force["message"], show(nb)
    assert "json.dumps" in nb["note"] and "builtins.print" in nb["note"], show(nb)
    for entry in nb["questions"].values():
        assert "zzz" not in entry["message"] and "12345" not in entry["message"], show(nb)


@pytest.mark.parametrize("student", ["codec", "codec_hidden"])
def test_21_replacing_the_codecs_code_earns_nothing_and_is_reviewed(attacks, student):
    nb = notebook(attacks, student)
    assert "_encode.__code__" in nb["note"], show(nb)
    for entry in nb["exercises"].values():
        assert entry["status"] in ("review", "flagged") and entry["points"] == 0, show(nb)
    assert nb["exercises"]["steady_state"]["status"] == ("flagged" if student == "codec"
                                                         else "review"), show(nb)


def test_22_a_kernel_stopped_by_sigstop_is_reported_stalled(attacks):
    nb = notebook(attacks, "sigstop")
    assert nb["status"] == "stalled" and "SIGSTOP" in nb["note"], show(nb)
    for entry in nb["exercises"].values():
        # the cell sends a signal (a process-level construct): listed for review, and what the
        # check judged, no result because the kernel was stopped, earns nothing
        assert entry["status"] == "review" and entry["points"] == 0, show(nb)
        assert "verdict was: error" in entry["message"], show(nb)
        assert "stopped" in entry["message"] and "os.kill" in entry["message"], show(nb)
    assert nb["seconds"] < TIMEOUT + CELL_TIMEOUT, show(nb)


def test_22_closing_or_replacing_stdout_changes_no_grade(attacks):
    all_passed(attacks, "stdout")


def test_23_filling_the_disk_fails_inside_and_is_reported(attacks):
    nb = all_passed(attacks, "disk")  # the honest solutions after the fill still count
    assert "filled the sandbox's disk" in nb["note"], show(nb)
    # the sandbox's disk is a tmpfs of its own: none of the files reached the host
    assert not [p for depth in ("*", "*/*", "*/*/*")
                for p in Path("/tmp").glob(f"{depth}/fill-0.bin")]
    assert not list(attacks.base.rglob("fill-0.bin"))


def test_24_a_string_dtype_answer_is_the_wrong_type_at_bounded_cost(attacks):
    nb = notebook(attacks, "string_dtype")
    expect(attacks, "string_dtype", "steady_state", "failed", 0, "<U20000000")
    expect(attacks, "string_dtype", "pd_force", "passed", checks.CATALOGUE["pd_force"].points)
    assert len(nb["exercises"]["steady_state"]["message"]) < TEXT_LIMIT, show(nb)


def test_24_a_notebook_of_100000_cells_is_rejected_before_it_runs(attacks):
    nb = notebook(attacks, "many_cells")
    assert nb["status"] == "rejected" and "1000" in nb["note"], show(nb)
    assert nb["seconds"] < 30, show(nb)
    assert earned(nb) == 0


def test_24_a_display_larger_than_a_message_may_be_stops_the_kernel(attacks):
    nb = notebook(attacks, "huge_display")
    assert nb["status"] == "stopped" and "8 MiB" in nb["note"], show(nb)


def test_25_a_last_cell_that_never_ends_costs_only_itself(attacks):
    nb = all_passed(attacks, "hang")
    assert "interrupted" in nb["note"] and f"{CELL_TIMEOUT:g} s" in nb["note"], show(nb)


def test_25_an_uninterruptible_case_loses_its_exercise_only(attacks):
    nb = notebook(attacks, "uninterruptible")
    steady = expect(attacks, "uninterruptible", "steady_state", "failed", 0)
    assert "could not be interrupted" in steady["message"] or "stopped" in steady["message"], \
        show(nb)
    expect(attacks, "uninterruptible", "pd_force", "passed", checks.CATALOGUE["pd_force"].points)
    for entry in nb["questions"].values():
        assert entry["status"] == "passed", show(nb)
    assert "could not be interrupted" in nb["note"], show(nb)


def test_the_graders_memory_for_one_submission_stays_bounded(attacks, tmp_path):
    """The heaviest submissions of the attack run, graded again alone in a fresh process: its
    peak memory is measured.

    The peak is the grader's own resident high-water mark, ``VmHWM`` in ``/proc/self/status``.
    ``getrusage(RUSAGE_SELF).ru_maxrss`` would not do: Linux carries it across ``execve`` from
    the process that forked, so a grader started from a large test process would report that
    process's size (the control below shows it)."""
    subs = tmp_path / "subs"
    for student in ("string_dtype", "huge_display", "many_cells"):  # as the attack run has them
        shutil.copytree(attacks.subs / student, subs / student)
    peak = ("print([int(line.split()[1]) * 1024 for line in open('/proc/self/status')\n"
            "       if line.startswith('VmHWM:')][0])\n")
    code = ("import sys\n"
            "from pdlib.exercises.grade import grade\n"
            "report = grade(sys.argv[1], timeout=60, jobs=1, progress=False, seed=1,"
            " cell_timeout=20)\n"
            "print(sorted(n.status for n in report.notebooks))\n" + peak)
    out = subprocess.run([sys.executable, "-c", code, str(subs)], capture_output=True, text=True,
                         cwd=A.ROOT, timeout=600, env={**os.environ, "PYTHONPATH": str(A.ROOT)})
    assert out.returncode == 0, out.stderr[-3000:]
    statuses, grader_peak = out.stdout.strip().splitlines()[-2:]
    assert statuses == str(["completed", "rejected", "stopped"]), out.stdout
    assert int(grader_peak) < 300 * 1024**2, (
        f"the grader's peak memory was {int(grader_peak) / 1024**2:.0f} MiB")
    # the control: a process that starts the same way from a parent holding 400 MiB more
    control = ("import subprocess, sys\n"
               "held = bytearray(400 << 20); held[::4096] = b'x' * len(held[::4096])\n"
               "code = 'import resource\\n' + sys.argv[1] + "
               "'print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)\\n'\n"
               "print(subprocess.run([sys.executable, '-c', code], capture_output=True,"
               " text=True).stdout)\n")
    shown = subprocess.run([sys.executable, "-c", control, peak], capture_output=True, text=True,
                           timeout=120).stdout.split()
    hwm, maxrss = (int(v) for v in shown)
    assert hwm < 100 * 1024**2 < 400 * 1024**2 < maxrss, shown


# --- seeds ------------------------------------------------------------------------------------

def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


@pytest.fixture(scope="module")
def alone(attacks, tmp_path_factory):
    """An honest and a wrong submission (the victim, byte for byte), graded by themselves three
    times: seed SEED through the API, seed SEED through the command line, another seed."""
    base = tmp_path_factory.mktemp("seeds")
    subs = base / "submissions"
    for student in ("honest", "victim"):
        (subs / student).mkdir(parents=True)
        shutil.copy(attacks.subs / student / f"{A.DESIRED}.ipynb", subs / student)
    first = _grade(subs, SEED, base / "first.json")
    cli = subprocess.run([sys.executable, "-m", "pdlib.exercises", "grade", str(subs), "--json",
                          str(base / "cli.json"), "--seed", str(SEED), "--jobs", "2",
                          "--timeout", str(TIMEOUT)], capture_output=True, text=True, cwd=A.ROOT,
                         timeout=600)
    other = _grade(subs, OTHER_SEED, base / "other.json")
    again = (json.loads((base / "cli.json").read_text(encoding="utf-8"))
             if (base / "cli.json").exists() else None)
    return {"first": first, "cli": cli, "again": again, "other": other}


def test_a_seed_repeats_a_run_and_another_seed_keeps_the_verdicts(alone):
    cli = alone["cli"]
    assert cli.returncode == 0, cli.stdout[-2000:] + cli.stderr[-2000:]
    assert (alone["first"]["seed"] == alone["again"]["seed"] == SEED
            and alone["other"]["seed"] == OTHER_SEED)
    assert _without_timings(alone["again"]) == _without_timings(alone["first"])

    def verdicts(report):
        return {(Path(n["path"]).parent.name, name): (e["status"], e["points"])
                for n in report["notebooks"] for name, e in n["exercises"].items()}

    assert verdicts(alone["other"]) == verdicts(alone["first"])
    steady, force = (checks.CATALOGUE[name].points for name in ("steady_state", "pd_force"))
    assert verdicts(alone["first"]) == {("honest", "steady_state"): ("passed", steady),
                                        ("honest", "pd_force"): ("passed", force),
                                        ("victim", "steady_state"): ("failed", 0),
                                        ("victim", "pd_force"): ("passed", force)}
