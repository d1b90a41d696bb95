"""The exercise notebooks and their generated student versions."""

import re
from pathlib import Path

import nbformat
import pytest
import yaml

from pdlib import checks
from pdlib.exercises.copying import find_copying, forbidden_names
from pdlib.exercises.grade import grade
from pdlib.exercises.publish import student_options
from pdlib.exercises.student import (
    BEGIN,
    END,
    STUB,
    MarkerError,
    strip_solutions,
    student_notebook,
    write_student_versions,
)

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "exercises").glob("*.ipynb"))


def solution_lines(nb):
    """Every line strictly between a BEGIN and an END marker."""
    lines, inside = [], False
    for cell in nb.cells:
        for line in cell.source.split("\n"):
            if line.strip() == BEGIN:
                inside = True
            elif line.strip() == END:
                inside = False
            elif inside:
                lines.append(line)
    return lines


def test_strip_keeps_indentation_and_everything_outside():
    src = (
        "x = 1\ndef f(a):\n    '''doc'''\n    ### BEGIN SOLUTION\n    y = a + 1\n    return y\n"
        "    ### END SOLUTION\nz = 2"
    )
    assert strip_solutions(src) == f"x = 1\ndef f(a):\n    '''doc'''\n    {STUB}\nz = 2"


@pytest.mark.parametrize(
    "src, match",
    [
        (f"{BEGIN}\na\n{BEGIN}\nb\n{END}\n{END}", "nested '### BEGIN SOLUTION' on line 3"),
        (f"a\n{END}", "'### END SOLUTION' on line 2 without a matching"),
        (f"a\n  {BEGIN}\nb", "'### BEGIN SOLUTION' on line 2 is never closed"),
    ],
)
def test_bad_markers_name_notebook_and_cell(src, match):
    nb = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell("ok"), nbformat.v4.new_code_cell(src)]
    )
    with pytest.raises(MarkerError, match="ex.ipynb, cell 1: " + match.replace("(", r"\(")):
        student_notebook(nb, "ex.ipynb")


def test_markers_in_markdown_are_an_error():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(f"{BEGIN}\nx\n{END}")])
    with pytest.raises(MarkerError, match="only allowed in code cells"):
        student_notebook(nb, "ex.ipynb")


def test_the_command_writes_nothing_when_a_notebook_is_bad(tmp_path):
    from pdlib.exercises.__main__ import main

    src = tmp_path / "src"
    src.mkdir()
    nbformat.write(
        nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("a")]), src / "a.ipynb"
    )
    nbformat.write(
        nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(BEGIN)]), src / "b.ipynb"
    )
    assert main(["student", str(src), "-o", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_student_version_hides_every_solution_line(path):
    nb = nbformat.read(path, as_version=4)
    secret = [line for line in solution_lines(nb) if line.strip()]
    assert secret, f"{path.name} has no solution region"
    student = student_notebook(nb, path.name)
    text = "\n".join(c.source for c in student.cells)
    assert BEGIN not in text and END not in text
    for line in secret:
        assert line not in text.split("\n"), line
    assert len(student.cells) == len(nb.cells)
    for before, after in zip(nb.cells, student.cells):
        assert before.cell_type == after.cell_type and before.metadata == after.metadata
        if BEGIN not in before.source and before.cell_type == "code":
            assert before.source == after.source
        if after.cell_type == "code":
            assert after.outputs == [] and after.execution_count is None


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_each_exercise_notebook_links_its_chapter_and_student_version(path):
    nb = nbformat.read(path, as_version=4)
    first = nb.cells[0].source
    assert "{doc}" in first and "../chapters/" in first
    assert f"../_build/student/{path.name}" in first
    chapter = first.split("<../chapters/")[1].split(">")[0]
    assert (ROOT / "chapters" / f"{chapter}.ipynb").exists() or (
        ROOT / "chapters" / f"{chapter}.md"
    ).exists()


def test_every_exercise_has_one_check_cell_in_its_notebook():
    for name, ex in checks.CATALOGUE.items():
        path = ROOT / "exercises" / f"{ex.notebook}.ipynb"
        assert path.exists(), f"{name}: {path.name} missing"
        nb = nbformat.read(path, as_version=4)
        calls = [
            c
            for c in nb.cells
            if c.cell_type == "code" and f"pdlib.checks.{name}({name})" in c.source
        ]
        defs = [c for c in nb.cells if c.cell_type == "code" and f"def {name}(" in c.source]
        assert len(calls) == 1 and len(defs) == 1, name
        assert "hide-input" in defs[0].metadata.get("tags", []), (
            f"{name}: solution not collapsed on the site"
        )


@pytest.fixture(scope="module")
def graded_student_versions(tmp_path_factory):
    """Every exercise notebook's student version as students get it (written as `make publish`
    and `make student` write it: publish.yml's install cell first, its site's address in the
    links), graded in one run of the grader."""
    folder = tmp_path_factory.mktemp("student_versions")
    for path in write_student_versions(ROOT / "exercises", folder, **student_options(ROOT)):
        student = nbformat.read(path, as_version=4)
        assert not website_only(student), (path.name, website_only(student))
    return grade(folder, timeout=120, progress=False)


def test_student_versions_run_and_report_not_attempted(graded_student_versions):
    """Each student notebook runs top to bottom; every check and every question says 'not
    attempted'. (The published notebooks are these: tests/browser/test_publish_site.py.)"""
    results = graded_student_versions
    assert len(results) == len(SOURCES)
    exercises, questions = set(), set()
    for r in results:
        assert r.status == "completed", (r.path, r.note)
        for name, outcome in r.exercises.items():
            assert outcome["status"] == "not attempted", (r.path, name, outcome)
            exercises.add(name)
        for qid, outcome in r.questions.items():
            assert outcome.status == "not attempted", (r.path, qid, outcome)
            questions.add(qid)
    assert exercises == set(checks.CATALOGUE) and questions == set(checks.QUESTIONS)


def test_site_check_finds_solution_text_and_passes_a_clean_site(tmp_path):
    from pdlib.exercises.public import find_solutions_in_site, solution_text

    secret = solution_text(ROOT / "exercises")
    assert "return x_d + b * v_d / k" in secret
    site = tmp_path / "site"
    (site / "exercises").mkdir(parents=True)
    (site / "index.html").write_text("<p>nothing to see</p>")
    assert find_solutions_in_site(site, ROOT / "exercises") == []
    # highlighted code is split into spans and escaped; the check reads it as a reader would
    (site / "exercises" / "x.html").write_text(
        '<pre><span class="k">return</span> <span class="n">x_d</span> <span class="o">+</span> '
        "b * v_d / k</pre><p>a &gt; b</p>"
    )
    assert [line for _, line in find_solutions_in_site(site, ROOT / "exercises")] == [
        "return x_d + b * v_d / k"
    ]


def test_site_check_skips_the_course_s_own_scripts_only_where_unchanged(tmp_path):
    from pdlib.exercises.public import find_solutions_in_site

    lab = (ROOT / "_static" / "pdlab" / "core.js").read_text()
    assert 'return "critical"' in lab  # a line of a solution, and of the in-page lab
    site = tmp_path / "site"
    (site / "_static" / "pdlab").mkdir(parents=True)
    (site / "_static" / "pdlab" / "core.js").write_text(lab)
    assert find_solutions_in_site(site, ROOT / "exercises") == []
    # changed: read
    (site / "_static" / "pdlab" / "core.js").write_text(lab + "\nreturn x_d + b * v_d / k\n")
    (site / "_static" / "other.js").write_text('return "critical"')  # not the course's: read
    found = sorted(
        (p.split("/")[-1], line) for p, line in find_solutions_in_site(site, ROOT / "exercises")
    )
    assert ("other.js", 'return "critical"') in found
    assert ("core.js", "return x_d + b * v_d / k") in found


# --- student versions read away from the site -------------------------------------------------

ROLES = ("{doc}", "{download}", "{cite}", "{cite:")
#: Words of sentences that only make sense on the website (found in the sources' markdown).
SITE_WORDS = ("folded", "click", "on this page", "toggle")


def website_only(nb):
    """The MyST roles and website-only words left in a notebook's markdown."""
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    return [w for w in ROLES if w in text] + [w for w in SITE_WORDS if w in text.lower()]


def test_the_sources_have_what_the_student_versions_must_lose():
    for path in SOURCES:
        assert website_only(nbformat.read(path, as_version=4)), path.name


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_student_version_reads_without_the_site(path, tmp_path):
    from pdlib.exercises.student import write_student_versions

    nb = nbformat.read(path, as_version=4)
    first = nb.cells[0].source
    chapter = ROOT / "chapters" / (first.split("<../chapters/")[1].split(">")[0] + ".ipynb")
    title = (
        next(
            c.source
            for c in nbformat.read(chapter, as_version=4).cells
            if c.cell_type == "markdown"
        )
        .split("\n")[0]
        .lstrip("# ")
        .strip()
    )
    for student in (
        student_notebook(nb, str(path)),
        student_notebook(nb, path.name),
        nbformat.read(
            write_student_versions(ROOT / "exercises", tmp_path)[SOURCES.index(path)], as_version=4
        ),
    ):
        assert website_only(student) == [], website_only(student)
        assert f"*{title}*" in student.cells[0].source
        assert "This is the student version of the notebook" in student.cells[0].source
        assert student.metadata["pdlib"]["exercise_notebook"] == path.stem


def test_the_site_pages_keep_their_roles_and_lose_the_folded_solutions():
    path = SOURCES[0]
    page = student_notebook(nbformat.read(path, as_version=4), str(path), site=True)
    text = page.cells[0].source
    assert "{doc}`" in text and "{download}`" in text
    assert "folded" not in text and "click" not in text


def _book(tmp_path, config):
    (tmp_path / "_config.yml").write_text(config)
    (tmp_path / "references.bib").write_text(
        "@inproceedings{allen2012misconceptions,\n"
        "  author = {Allen, Brian F. and Faloutsos, Petros},\n"
        "  title = {Misconceptions of {PD} Control},\n  year = {2012},\n}\n"
        "@book{Three, author = {One, A. and Two, B. and Three, C.}, year = 1999}\n"
    )
    (tmp_path / "chapters").mkdir()
    chapter = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_markdown_cell("# The chapter title\n\ntext")]
    )
    nbformat.write(chapter, tmp_path / "chapters" / "01_x.ipynb")
    (tmp_path / "exercises").mkdir()
    text = (
        "With {doc}`the chapter <../chapters/01_x>` and {doc}`../chapters/01_x`, "
        "{download}`the data <../data/a.csv>`, {cite}`allen2012misconceptions`, "
        "{cite:t}`allen2012misconceptions`, {cite:p}`Three`, {cite}`missing`.\n\n"
        "On this page the reference solutions are folded away: click a cell's toggle to see one."
    )
    nb = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_markdown_cell(text), nbformat.v4.new_code_cell("1")]
    )
    nbformat.write(nb, tmp_path / "exercises" / "01_x_exercises.ipynb")
    return nb


def test_roles_become_titles_and_citations_without_a_site_address(tmp_path):
    nb = _book(tmp_path, "title: t\n")
    student = student_notebook(nb, str(tmp_path / "exercises" / "01_x_exercises.ipynb"))
    assert student.cells[0].source == (
        "With *The chapter title* and *The chapter title*, the data, (Allen and Faloutsos, 2012), "
        "Allen and Faloutsos (2012), (One et al., 1999), [missing]."
    )


def test_roles_become_links_with_a_site_address(tmp_path):
    nb = _book(tmp_path, "title: t\nhtml:\n  baseurl: https://example.org/course/\n")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "a.csv").write_text("1\n")
    student = student_notebook(nb, "01_x_exercises", source_dir=tmp_path / "exercises")
    text = student.cells[0].source
    assert text.startswith(
        "With [the chapter](https://example.org/course/chapters/01_x.html) and "
        "[The chapter title](https://example.org/course/chapters/01_x.html), "
        "[the data](https://example.org/course/data/a.csv), "
    )
    assert "{" not in text and "folded" not in text


def test_an_empty_site_address_counts_as_none(tmp_path):
    from pdlib.exercises.student import site_address

    _book(tmp_path, "title: t\nhtml:\n  baseurl: ''\n")
    assert site_address(tmp_path) == ""
    assert site_address(ROOT) == ""  # the course configures no address yet


# --- checked questions ---------------------------------------------------------------------------


def test_a_region_of_answers_becomes_none_at_the_marker_s_indentation():
    src = (
        f'x = 1\n  {BEGIN}\n  answer = "b"\n  # the reason, which is part of the answer\n\n'
        f"  ratio = -0.707\n  {END}\ny = 2"
    )
    assert strip_solutions(src) == "x = 1\n  answer = None\n  ratio = None\ny = 2"
    assert strip_solutions(f"{BEGIN}\nanswer = (1, 'a')\n{END}") == "answer = None"


@pytest.mark.parametrize(
    "region",
    [
        "answer = compute()",
        "answer = 'b'\nprint(answer)",
        "a = b = 'c'",
        "answer.x = 1",
        "",
        "# only a comment",
        "answer += 1",
    ],
)
def test_any_other_region_becomes_the_stub(region):
    assert strip_solutions(f"{BEGIN}\n{region}\n{END}") == STUB


def _question_cells(nb, qid):
    answers = [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code" and BEGIN in c.source and re.search(rf"^{qid} = ", c.source, re.M)
    ]
    kind = checks.QUESTIONS[qid].kind
    calls = [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code" and f'pdlib.checks.{kind}("{qid}", {qid})' in c.source
    ]
    return answers, calls


@pytest.mark.parametrize("qid", list(checks.QUESTIONS))
def test_every_question_has_an_answer_cell_then_a_check_cell(qid):
    question = checks.QUESTIONS[qid]
    nb = nbformat.read(ROOT / "exercises" / f"{question.notebook}.ipynb", as_version=4)
    answers, calls = _question_cells(nb, qid)
    assert len(answers) == 1 and len(calls) == 1 and answers[0] < calls[0], qid
    cell = nb.cells[answers[0]]
    assert cell.source == f"{BEGIN}\n{cell.source.splitlines()[1]}\n{END}"
    assert "hide-input" in cell.metadata.get("tags", [])
    namespace = {}
    exec(cell.source, namespace)  # the instructor's answer: a literal
    assert question.judge(namespace[qid]).status == "passed", qid
    question_text = nb.cells[answers[0] - 1].source
    assert nb.cells[answers[0] - 1].cell_type == "markdown"
    if question.kind == "choice":
        for option in question.options:
            assert f"- ({option}) " in question_text, (qid, option)
    student = student_notebook(nb, question.notebook)
    assert student.cells[answers[0]].source == f"{qid} = None"


def test_the_question_order_follows_the_notebooks():
    for stem in {q.notebook for q in checks.QUESTIONS.values()}:
        nb = nbformat.read(ROOT / "exercises" / f"{stem}.ipynb", as_version=4)
        ids = [q for q in checks.QUESTIONS if checks.QUESTIONS[q].notebook == stem]
        assert ids == sorted(ids, key=lambda q: _question_cells(nb, q)[0][0]), stem


def test_every_reflect_prompt_is_checked_or_marked_not_graded():
    for path in SOURCES:
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type == "markdown":
                for prompt in re.findall(r"^\*Reflect[^\n]*", cell.source, re.M):
                    assert prompt.startswith(("*Reflect* (checked):", "*Reflect* (not graded):")), (
                        path.name,
                        prompt,
                    )


@pytest.mark.parametrize(
    "stem",
    ["03_end_condition_exercises", "04_arrival_time_exercises", "05_desired_velocity_exercises"],
)
def test_each_misconception_chapter_predicts_then_runs(stem):
    nb = nbformat.read(ROOT / "exercises" / f"{stem}.ipynb", as_version=4)
    heads = [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "markdown" and c.source.startswith("## Predict, then run")
    ]
    assert len(heads) == 1
    i = heads[0]
    kinds = [c.cell_type for c in nb.cells[i : i + 5]]
    assert kinds == ["markdown", "code", "code", "code", "markdown"]
    assert (
        "pdlib.checks.choice(" in nb.cells[i + 2].source
        or "pdlib.checks.number(" in nb.cells[i + 2].source
    )
    reveal = nb.cells[i + 3]
    assert "pdlib.figures" in reveal.source and len(reveal.metadata["mystnb"]["image"]["alt"]) >= 40


def test_question_checks_are_not_copying():
    cells = [
        'import pdlib.checks\nanswer = "b"\npdlib.checks.choice("answer", answer)',
        'from pdlib import checks\nchecks.number("ratio", 0.7)\n'
        'from pdlib.checks import choice\nchoice("a", "b")',
    ]
    assert find_copying(cells, forbidden_names(), [p.stem for p in SOURCES]) == []


def test_student_versions_leave_every_question_not_attempted(graded_student_versions):
    stems = {q.notebook for q in checks.QUESTIONS.values()}
    seen = set()
    for r in graded_student_versions:
        assert r.status == "completed", (r.path, r.note)
        assert bool(r.questions) == (Path(r.path).stem in stems), (r.path, r.questions)
        for qid, outcome in r.questions.items():
            assert outcome.status == "not attempted", (r.path, qid, outcome)
            seen.add(qid)
    assert seen == set(checks.QUESTIONS)


def _toc_files(caption):
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    part = next(p for p in toc["parts"] if p["caption"] == caption)
    return [c["file"] for c in part["chapters"]]


def test_every_chapter_has_an_exercise_notebook_that_links_it():
    exercises = {}
    for entry in _toc_files("Exercises"):
        nb = nbformat.read(ROOT / f"{entry}.ipynb", as_version=4)
        exercises[entry] = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    for chapter in _toc_files("Chapters"):
        linking = [
            e
            for e, text in exercises.items()
            if f"../{chapter}>" in text or f"../{chapter}`" in text
        ]
        assert linking, f"no exercise notebook links {chapter}"
    for entry in exercises:
        stem = entry.split("/")[-1]
        assert any(ex.notebook == stem for ex in checks.CATALOGUE.values()), stem


def test_every_misconception_chapter_has_two_diagnostic_exercises():
    for stem in (
        "03_end_condition_exercises",
        "04_arrival_time_exercises",
        "05_desired_velocity_exercises",
    ):
        diagnostic = [
            ex for ex in checks.CATALOGUE.values() if ex.notebook == stem and len(ex.mistakes) >= 3
        ]
        assert len(diagnostic) >= 2, stem
    assert len(checks.CATALOGUE) >= 22
