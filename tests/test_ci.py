"""The test workflow: `.ci/run` on every push and pull request, and before anything is published."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOWS = ROOT / ".github" / "workflows"
#: Each publishing workflow and the job of it that builds and publishes.
PUBLISHING = {"publish-public.yml": "build", "publish-to-public-repo.yml": "publish"}


def _workflow(name: str) -> dict:
    data = yaml.safe_load((WORKFLOWS / name).read_text())
    data["on"] = data.pop(True)  # YAML 1.1 reads the key `on` as true
    return data


def test_the_test_workflow_runs_ci_in_a_privileged_debian_container():
    flow = _workflow("test.yml")
    assert {"push", "pull_request", "workflow_call"} <= set(flow["on"])
    (job,) = flow["jobs"].values()
    assert job["container"] == {"image": "python:3.11-bookworm", "options": "--privileged"}
    assert job["steps"][0]["uses"].startswith("actions/checkout@")
    assert [s["run"] for s in job["steps"] if "run" in s] == ["bash .ci/run"]
    assert (ROOT / ".ci" / "run").is_file()


def test_every_publishing_workflow_tests_first():
    for name, publishing_job in PUBLISHING.items():
        jobs = _workflow(name)["jobs"]
        assert next(iter(jobs)) == "test", name
        assert jobs["test"]["uses"] == "./.github/workflows/test.yml", name
        assert jobs["test"]["if"] == jobs[publishing_job]["if"], name  # skipped together
        assert jobs[publishing_job]["needs"] == "test", name
        # every other job waits for the publishing one (deploy needs build), so for the tests too
        for other, job in jobs.items():
            if other not in ("test", publishing_job):
                assert job["needs"] in ("test", publishing_job), (name, other)


def test_ci_installs_what_make_test_needs():
    text = (ROOT / ".ci" / "run").read_text()
    for package in ("chromium", "bubblewrap", "poppler-utils", "npm"):
        assert f"missing+=({package}" in text or f" {package})" in text, package
    assert text.rstrip().endswith("make test")
    assert "PDLIB_REQUIRE_BROWSER=1" in text and "PDLIB_REQUIRE_SANDBOX=1" in text


def test_importing_jsonschema_compiles_no_grammar():
    """constraints.txt keeps jsonschema below 4.24, whose format extra imports rfc3987-syntax
    (a grammar compiled at import, 1.2 s in each of the many processes that read notebooks)."""
    out = subprocess.run([sys.executable, "-c", "import nbformat, sys;"
                          "print('rfc3987_syntax' in sys.modules, 'lark' in sys.modules)"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
