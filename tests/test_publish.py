"""Publishing the course: publish.yml, the install cell, the published folder, the workflows."""

import importlib.metadata
import json
import os
import subprocess
import sys
import types
import zipfile
from pathlib import Path

import nbformat
import pytest
import yaml

from pdlib import checks
from pdlib.exercises.grade import grade
from pdlib.exercises.public import solution_text, stage_public
from pdlib.exercises.publish import (
    INSTALL_LINE,
    Settings,
    install_cell,
    is_install_cell,
    load_settings,
    package_version,
    publish,
    requirements,
    wheel_name,
    wheel_url,
    with_install_cell,
)
from pdlib.exercises.student import STUB, student_notebook

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SETTINGS = load_settings(ROOT)
SOURCES = sorted((ROOT / "exercises").glob("*.ipynb"))
WORKFLOWS = sorted((ROOT / ".github" / "workflows").glob("*.yml"))


# --- one setting -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, match",
    [
        ("branch: b\nsite_url: https://s\n", "repository must be a non-empty string"),
        (
            "repository: https://gitlab.com/o/r\nbranch: b\nsite_url: https://s\n",
            "https://github.com/OWNER/NAME",
        ),
        ("repository: https://github.com/o/r\nbranch: ''\nsite_url: https://s\n", "branch must be"),
        (
            "repository: https://github.com/o/r\nbranch: a b\nsite_url: https://s\n",
            "branch must be a branch name",
        ),
        (
            "repository: https://github.com/o/r\nbranch: b\nsite_url: o.github.io\n",
            "site_url must start with",
        ),
        ("- a list\n", "must be a mapping"),
    ],
)
def test_bad_settings_are_refused_naming_the_key(tmp_path, text, match):
    (tmp_path / "publish.yml").write_text(text)
    with pytest.raises(ValueError, match=match):
        load_settings(tmp_path)


def test_settings_are_read_and_trailing_slashes_dropped(tmp_path):
    (tmp_path / "publish.yml").write_text(
        "repository: https://github.com/o/r/\nbranch: pub\nsite_url: https://o.github.io/r/\n"
    )
    settings = load_settings(tmp_path)
    assert settings == Settings("https://github.com/o/r", "pub", "https://o.github.io/r")
    assert settings.owner_repo == "o/r"
    assert (
        wheel_url(settings, "2.0")
        == "https://raw.githubusercontent.com/o/r/pub/wheels/pdlib-2.0-py3-none-any.whl"
    )


def test_the_book_s_configuration_holds_no_copy_of_the_place():
    """_config.yml names no repository: the theme gets it from publish.yml
    (_ext/published_place)."""
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert "repository" not in config and not (config.get("html") or {}).get("baseurl")
    assert "published_place" in config["sphinx"]["local_extensions"]
    assert config["sphinx"]["config"]["html_theme_options"]["use_repository_button"] is True


def test_the_extension_hands_publish_yml_to_the_theme(tmp_path):
    import sys
    from types import SimpleNamespace

    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import published_place
    finally:
        sys.path.remove(str(ROOT / "_ext"))
    config = SimpleNamespace(html_theme_options={"launch_buttons": {}})
    published_place._place(SimpleNamespace(confdir=str(ROOT)), config)
    assert config.html_theme_options == {
        "launch_buttons": {},
        "repository_url": SETTINGS.repository,
        "repository_branch": SETTINGS.branch,
        "path_to_docs": "notebooks",
    }
    (tmp_path / "publish.yml").write_text(
        "repository: https://github.com/o/r\nbranch: pub\nsite_url: https://o.github.io/r\n"
    )
    published_place._place(SimpleNamespace(confdir=str(tmp_path)), config)
    assert config.html_theme_options["repository_url"] == "https://github.com/o/r"
    assert config.html_theme_options["repository_branch"] == "pub"


def test_the_staged_public_book_takes_its_place_from_publish_yml(tmp_path):
    stage = stage_public(ROOT, tmp_path / "stage")
    config = yaml.safe_load((stage / "_config.yml").read_text())
    assert config["repository"] == {
        "url": SETTINGS.repository,
        "branch": SETTINGS.branch,
        "path_to_book": "notebooks",
    }
    assert config["html"]["baseurl"] == SETTINGS.site_url + "/"
    assert config["html"]["use_multitoc_numbering"] is True  # the rest of the block is kept
    url = wheel_url(SETTINGS, package_version(ROOT))
    for path in SOURCES:
        download = nbformat.read(stage / "_build" / "student" / path.name, as_version=4)
        assert is_install_cell(download.cells[0]) and url in download.cells[0].source
        assert f"]({SETTINGS.site_url}/chapters/" in download.cells[1].source  # links the site
        page = nbformat.read(stage / "exercises" / path.name, as_version=4)
        assert not any(is_install_cell(c) for c in page.cells)  # the site's pages stay as they are


# --- the install cell --------------------------------------------------------------------------


def test_the_install_cell_says_what_it_does_and_hides_on_the_site():
    url = wheel_url(SETTINGS, "0.1.0")
    cell = install_cell(url)
    assert cell.source.split("\n")[0] == INSTALL_LINE and len(INSTALL_LINE) < 120
    assert (
        cell.metadata["tags"] == ["remove-cell"]
        and cell.outputs == []
        and cell.execution_count is None
    )
    assert repr(url) in cell.source and "restart the runtime" in cell.source
    compile(cell.source, "install cell", "exec")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")])
    twice = with_install_cell(with_install_cell(nb, "file:///a/pdlib-1-py3-none-any.whl"), url)
    assert [c.source.split("\n")[0] for c in twice.cells] == [
        INSTALL_LINE,
        "x = 1",
    ] and url in twice.cells[0].source
    nbformat.validate(twice)
    for bad in ("pdlib", "https://example.org/pdlib.tar.gz", "ftp://x/pdlib-1-py3-none-any.whl", 3):
        with pytest.raises(ValueError, match="url must be"):
            install_cell(bad)


def _run_cell(source):
    exec(compile(source, "install cell", "exec"), {"__name__": "__main__"})


def test_where_pdlib_is_installed_the_cell_does_nothing(monkeypatch, capsys):
    def no_pip(*args, **kwargs):
        raise AssertionError(f"pip called: {args}")

    for name in ("check_call", "run", "call", "Popen", "check_output"):
        monkeypatch.setattr(subprocess, name, no_pip)
    _run_cell(install_cell(wheel_url(SETTINGS, "0.1.0")).source)
    assert capsys.readouterr() == ("", "")


def _fake_install(monkeypatch, upgraded):
    """pdlib missing; pip "installs" and moves the versions in ``upgraded``.

    ``upgraded`` maps a name to its versions (before, after)."""
    calls = []
    state = {"after": False}

    def distributions():
        return [
            types.SimpleNamespace(metadata={"Name": name}, version=pair[state["after"]])
            for name, pair in upgraded.items()
        ]

    def check_call(argv, **kwargs):
        calls.append(argv)
        state["after"] = True
        return 0

    monkeypatch.setitem(sys.modules, "pdlib", None)  # import pdlib raises ImportError
    monkeypatch.setattr(importlib.metadata, "distributions", distributions)
    monkeypatch.setattr(subprocess, "check_call", check_call)
    return calls


def test_an_upgrade_of_a_loaded_package_asks_for_a_restart(monkeypatch):
    url = "https://example.org/wheels/pdlib-0.1.0-py3-none-any.whl"
    calls = _fake_install(
        monkeypatch,
        {
            "numpy": ("1.24.0", "2.4.6"),
            "scipy": ("1.11.0", "1.17.1"),
            "notloaded": ("1", "2"),
            "same": ("1", "1"),
        },
    )
    assert "notloaded" not in sys.modules
    with pytest.raises(
        SystemExit,
        match=r"pip upgraded numpy, scipy, which this runtime had already "
        r"loaded: restart the runtime",
    ):
        _run_cell(install_cell(url).source)
    assert calls == [[sys.executable, "-m", "pip", "install", "--quiet", url]]


def test_no_restart_is_asked_when_nothing_loaded_changed(monkeypatch):
    _fake_install(monkeypatch, {"numpy": ("2.4.6", "2.4.6"), "never_imported_pkg": ("1", "2")})
    with pytest.raises(
        ImportError
    ):  # it goes on to import pdlib, which the fake pip did not install
        _run_cell(install_cell("https://example.org/pdlib-0.1.0-py3-none-any.whl").source)


# --- the published folder, from a stand-in site -----------------------------------------------


@pytest.fixture(scope="session")
def published(tmp_path_factory):
    base = tmp_path_factory.mktemp("publish")
    site = base / "html"
    (site / "chapters").mkdir(parents=True)
    (site / "index.html").write_text("<p>the public site</p>")
    (site / "chapters" / "x.html").write_text("<p>a page</p>")
    return publish(ROOT, base / "publish", site)


def test_publish_writes_site_notebooks_wheel_and_binder_files(published):
    assert (published / "site" / "chapters" / "x.html").read_text() == "<p>a page</p>"
    assert (published / "site" / ".nojekyll").is_file()
    url = wheel_url(SETTINGS, package_version(ROOT))
    for folder in ("chapters", "appendix", "exercises"):
        sources = sorted((ROOT / folder).glob("*.ipynb"))
        written = sorted((published / "notebooks" / folder).glob("*.ipynb"))
        assert [p.name for p in written] == [p.name for p in sources] and sources
        for source, path in zip(sources, written):
            nb = nbformat.read(path, as_version=4)
            nbformat.validate(nb)
            assert is_install_cell(nb.cells[0]) and repr(url) in nb.cells[0].source
            assert sum(is_install_cell(c) for c in nb.cells) == 1
            if folder != "exercises":  # chapters as they are
                assert nb.cells[1:] == nbformat.read(source, as_version=4).cells
    assert (published / "wheels" / wheel_name(package_version(ROOT))).is_file()
    reqs = (published / "requirements.txt").read_text().split("\n")
    assert set(requirements(ROOT)) <= set(reqs) and any(r.startswith("scipy>=1.15") for r in reqs)
    assert (published / "runtime.txt").read_text() == "python-3.11\n"
    assert os.access(published / "postBuild", os.X_OK)
    assert f"wheels/{wheel_name(package_version(ROOT))}" in (published / "postBuild").read_text()


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_published_exercises_are_the_student_versions_after_the_install_cell(published, path):
    nb = nbformat.read(published / "notebooks" / "exercises" / path.name, as_version=4)
    source = nbformat.read(path, as_version=4)
    expected = student_notebook(source, str(path), site_url=SETTINGS.site_url)
    assert nb.cells[1:] == expected.cells and nb.metadata["pdlib"]["exercise_notebook"] == path.stem
    text = "\n".join(c.source for c in nb.cells)
    assert STUB in text or " = None" in text
    assert not [line for line in solution_text(ROOT / "exercises") if line in text]
    assert "{doc}" not in text and f"]({SETTINGS.site_url}/chapters/" in text


def test_the_wheel_carries_its_package_data_and_minimum_versions(published):
    wheel = zipfile.ZipFile(published / "wheels" / wheel_name(package_version(ROOT)))
    names = wheel.namelist()
    assert "pdlib/figures/pdlib.mplstyle" in names and "pdlib/exercises/publish.py" in names
    assert not [n for n in names if "__pycache__" in n or n.startswith(("tests/", "chapters/"))]
    metadata = wheel.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    requires = [
        line.split(": ", 1)[1]
        for line in metadata.splitlines()
        if line.startswith("Requires-Dist: ")
    ]
    assert "scipy>=1.15" in requires and all(">=" in r for r in requires if "extra ==" not in r)
    assert not (ROOT / "build").exists()  # the build left nothing in the sources


def test_publish_refuses_the_full_site_and_a_destination_in_the_sources(tmp_path):
    full = tmp_path / "html"
    full.mkdir()
    (full / "index.html").write_text("<pre>### BEGIN SOLUTION\nreturn 1</pre>")
    with pytest.raises(ValueError, match="shows solutions"):
        publish(ROOT, tmp_path / "out", full)
    with pytest.raises(ValueError, match="no built site"):
        publish(ROOT, tmp_path / "out", tmp_path / "nothing")
    with pytest.raises(ValueError, match="outside the book's sources"):
        publish(ROOT, ROOT / "chapters" / "out", full)
    assert not (tmp_path / "out").exists()


def test_the_student_command_adds_the_install_cell_when_publish_yml_is_there(tmp_path, monkeypatch):
    from pdlib.exercises.__main__ import main

    assert main(["student", str(ROOT / "exercises"), "-o", str(tmp_path / "out")]) == 0
    url = wheel_url(SETTINGS, package_version(ROOT))
    for path in SOURCES:
        nb = nbformat.read(tmp_path / "out" / path.name, as_version=4)
        assert is_install_cell(nb.cells[0]) and repr(url) in nb.cells[0].source
    book = tmp_path / "book"  # a book without publish.yml: no install cell
    (book / "exercises").mkdir(parents=True)
    (book / "_config.yml").write_text("title: t\n")
    nbformat.write(
        nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")]),
        book / "exercises" / "a.ipynb",
    )
    assert main(["student", str(book / "exercises"), "-o", str(tmp_path / "plain")]) == 0
    assert [
        c.source for c in nbformat.read(tmp_path / "plain" / "a.ipynb", as_version=4).cells
    ] == ["x = 1"]
    monkeypatch.chdir(ROOT)
    for key, value in (
        ("branch", SETTINGS.branch),
        ("owner_repo", SETTINGS.owner_repo),
        ("wheel_url", url),
    ):
        out = subprocess.run(
            [sys.executable, "-m", "pdlib.exercises", "publish-setting", key],
            capture_output=True,
            text=True,
            check=True,
        )
        assert out.stdout.strip() == value


def test_a_published_exercise_grades_not_attempted_with_its_install_cell(published, tmp_path):
    stem = "05_desired_velocity_exercises"
    nb = nbformat.read(published / "notebooks" / "exercises" / f"{stem}.ipynb", as_version=4)
    nbformat.write(nb, tmp_path / f"{stem}.ipynb")
    (result,) = grade(tmp_path, timeout=120, progress=False, sandbox=False)
    assert result.status == "completed", result.note
    names = {n for n, ex in checks.CATALOGUE.items() if ex.notebook == stem}
    assert set(result.exercises) == names and names
    assert all(o["status"] == "not attempted" for o in result.exercises.values()), result.exercises
    assert all(o.status == "not attempted" for o in result.questions.values())


# --- where pdlib is not installed: a fresh virtual environment --------------------------------


def _dependencies_without_pdlib(tmp_path) -> Path:
    """A folder of links to this environment's packages, pdlib's editable install left out."""
    site = Path(next(p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir()))
    farm = tmp_path / "deps"
    farm.mkdir()
    for entry in site.iterdir():
        name = entry.name.lower()
        if name.startswith(("pdlib", "__editable__", "__pycache__")) or name.endswith(".pth"):
            continue
        (farm / entry.name).symlink_to(entry)
    return farm


CHECK = r"""
import importlib.metadata, importlib.util, json, sys
state = {"found_before": importlib.util.find_spec("pdlib") is not None}
try:
    importlib.metadata.distribution("pdlib")
    state["dist_before"] = True
except importlib.metadata.PackageNotFoundError:
    state["dist_before"] = False
if state["found_before"] or state["dist_before"]:
    print(json.dumps(state)); sys.exit(0)
exec(compile(open(sys.argv[1]).read(), "install cell", "exec"), {"__name__": "__main__"})
exec(compile(open(sys.argv[2]).read(), "the notebook's imports", "exec"), {"__name__": "__main__"})
import matplotlib
matplotlib.use("Agg")
import pdlib, pdlib.figures
fig = pdlib.figures.regimes_figure()
state.update(file=pdlib.__file__, style=str(pdlib.figures.STYLE_SHEET), axes=len(fig.axes),
             version=importlib.metadata.version("pdlib"))
print("STATE " + json.dumps(state))
"""

AGAIN = r"""
import subprocess, sys
def no_pip(*args, **kwargs):
    raise SystemExit("pip called")
subprocess.check_call = subprocess.run = subprocess.Popen = no_pip
exec(compile(open(sys.argv[1]).read(), "install cell", "exec"), {"__name__": "__main__"})
import pdlib
print("AGAIN " + pdlib.__file__)
"""


def test_the_install_cell_installs_the_wheel_where_pdlib_is_missing(published, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(purelib) / "course_dependencies.pth").write_text(
        str(_dependencies_without_pdlib(tmp_path)) + "\n"
    )
    wheel = published / "wheels" / wheel_name(package_version(ROOT))
    cell = tmp_path / "cell.py"
    cell.write_text(install_cell(wheel.resolve().as_uri()).source)
    chapter = nbformat.read(ROOT / "chapters" / "01_spring_mass.ipynb", as_version=4)
    imports = [
        line
        for c in chapter.cells
        if c.cell_type == "code"
        for line in c.source.split("\n")
        if line.startswith(("import ", "from "))
    ]
    assert any("pdlib" in line for line in imports)
    (tmp_path / "imports.py").write_text("\n".join(imports) + "\n")
    (tmp_path / "check.py").write_text(CHECK)
    (tmp_path / "again.py").write_text(AGAIN)
    work = tmp_path / "elsewhere"  # not the checkout, so ./pdlib is not on the path
    work.mkdir()
    env = {
        k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PIP_", "VIRTUAL_ENV"))
    }
    env.update(
        PIP_NO_INDEX="1",
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        PIP_NO_CACHE_DIR="1",
        PYTHONNOUSERSITE="1",
        MPLBACKEND="Agg",
        MPLCONFIGDIR=str(tmp_path / "mpl"),
    )
    run = subprocess.run(
        [str(python), str(tmp_path / "check.py"), str(cell), str(tmp_path / "imports.py")],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    state = json.loads(run.stdout.split("STATE ", 1)[1])
    assert (
        state["found_before"] is False and state["dist_before"] is False
    )  # no editable pdlib there
    assert Path(state["file"]).is_relative_to(venv) and not Path(state["file"]).is_relative_to(ROOT)
    assert Path(state["style"]).is_relative_to(venv) and Path(state["style"]).is_file()
    assert state["axes"] >= 3 and state["version"] == package_version(ROOT)
    assert f"Installed pdlib {package_version(ROOT)}; no restart needed." in run.stdout
    again = subprocess.run(
        [str(python), str(tmp_path / "again.py"), str(cell)],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert (
        again.returncode == 0
        and again.stdout.startswith("AGAIN ")
        and "Installed" not in again.stdout
    ), again.stdout + again.stderr
    assert Path(again.stdout.split("AGAIN ", 1)[1].strip()).is_relative_to(venv)


# --- the workflows -----------------------------------------------------------------------------


def _schema_check(*paths):
    return subprocess.run(
        [
            str(BIN / "check-jsonschema"),
            "--builtin-schema",
            "vendor.github-workflows",
            *map(str, paths),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_workflows_are_valid_github_workflows():
    assert len(WORKFLOWS) == 3  # the two publishing workflows and test.yml
    run = _schema_check(*WORKFLOWS)
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_schema_check_rejects_a_broken_workflow(tmp_path):
    text = WORKFLOWS[0].read_text()
    assert "runs-on: ubuntu-latest" in text
    for broken in (
        text.replace("runs-on: ubuntu-latest", "runs_on: ubuntu-latest"),
        text.replace("\njobs:\n", "\njob:\n"),
    ):
        (tmp_path / "w.yml").write_text(broken)
        assert _schema_check(tmp_path / "w.yml").returncode != 0


def _workflow(name):
    data = yaml.safe_load((ROOT / ".github" / "workflows" / name).read_text())
    data["on"] = data.pop(True)  # YAML 1.1 reads the key `on` as true
    return data


def test_each_layout_has_its_workflow_and_only_one_runs():
    public, private = _workflow("publish-public.yml"), _workflow("publish-to-public-repo.yml")
    for flow, layout in ((public, "public"), (private, "private-sources")):
        assert flow["on"]["push"]["branches"] == ["main"] and "workflow_dispatch" in flow["on"]
        first = next(job for job in flow["jobs"].values() if "steps" in job)  # after `test`
        assert first["if"] == f"vars.PUBLISH_LAYOUT == '{layout}'"
        assert any(step.get("run") == "make PYTHON=python publish" for step in first["steps"])
    build, deploy = public["jobs"]["build"], public["jobs"]["deploy"]
    assert {
        "uses": "actions/upload-pages-artifact@v3",
        "with": {"path": "_build/publish/site"},
    } in build["steps"]
    assert deploy["needs"] == "build" and deploy["permissions"] == {
        "pages": "write",
        "id-token": "write",
    }
    assert deploy["steps"][0]["uses"] == "actions/deploy-pages@v4"
    push = "\n".join(s.get("run", "") for s in private["jobs"]["publish"]["steps"])
    env = next(s["env"] for s in private["jobs"]["publish"]["steps"] if "env" in s)
    assert env == {"DEPLOY_KEY": "${{ secrets.PUBLISH_DEPLOY_KEY }}"}
    assert "publish-setting owner_repo" in push and "HEAD:refs/heads/gh-pages" in push
    assert ":!site" in push and private["permissions"] == {"contents": "read"}


def test_publish_writes_the_classroom_template(published):
    template = published / "classroom"
    assert sorted(p.name for p in (template / "exercises").glob("*.ipynb")) == sorted(
        p.name for p in (published / "notebooks" / "exercises").glob("*.ipynb")
    )
    flow = (template / ".github" / "workflows" / "classroom.yml").read_text()
    assert f"pdlib[grader] @ {wheel_url(SETTINGS, package_version(ROOT))}" in flow
    assert _schema_check(template / ".github" / "workflows" / "classroom.yml").returncode == 0
