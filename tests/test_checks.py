"""pdlib.checks: every check passes the reference and rejects the known wrong answers, each with its hint."""

import json
import math
import time

import numpy as np
import pytest

from pdlib import checks

EXERCISES = list(checks.CATALOGUE.values())
MISTAKES = [(ex, mk) for ex in EXERCISES for mk in ex.mistakes]


def test_catalogue_is_complete():
    expected = {"damping_regime", "critical_damping", "critically_damped_position", "time_to_within",
                "steady_state", "pd_force", "arrival_stiffness", "semi_implicit_euler_step",
                "max_stable_dt", "computed_torque"}
    assert set(checks.CATALOGUE) == expected
    for ex in EXERCISES:
        assert getattr(checks, ex.name) is ex
        assert len(ex.mistakes) >= 3, ex.name


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.name)
def test_reference_passes(ex, capsys):
    ex(ex.reference)
    out = capsys.readouterr().out
    assert out.startswith(f"✔ {ex.name}: all ") and "cases passed" in out


@pytest.mark.parametrize("ex, mistake", MISTAKES, ids=lambda v: getattr(v, "name", None))
def test_known_mistake_is_rejected_with_its_hint(ex, mistake):
    with pytest.raises(checks.CheckFailed) as info:
        ex(mistake.func)
    message = str(info.value)
    assert "expected" in message and "but got" in message
    assert f"Hint: {mistake.hint}" in message


def _first_case_answer(ex):
    return ex.cases()[0].call(ex.reference)


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.name)
def test_constant_answer_is_rejected(ex):
    constant = _first_case_answer(ex)
    with pytest.raises(checks.CheckFailed, match="expected"):
        ex(lambda *args: constant)


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.name)
def test_echoing_an_input_is_rejected(ex):
    for position in range(len(ex.params)):
        with pytest.raises(checks.CheckFailed):
            ex(lambda *args, _p=position: args[_p])


@pytest.mark.parametrize("ex", [e for e in EXERCISES if e.kind != "str"], ids=lambda e: e.name)
def test_nan_is_rejected_as_not_finite(ex):
    def nan_answer(*args):
        answer = _first_case_answer(ex)
        if ex.kind == "pair":
            return (math.nan, math.nan)
        return np.full_like(answer, np.nan) if ex.kind == "array" else math.nan

    with pytest.raises(checks.CheckFailed, match="not finite"):
        ex(nan_answer)


def test_not_attempted_is_reported_without_raising(capsys, tmp_path, monkeypatch):
    results = tmp_path / "r.jsonl"
    monkeypatch.setenv(checks.RESULTS_ENV, str(results))

    def stub(m, k, b, x_d, v_d):
        raise NotImplementedError("write your solution here")

    checks.steady_state(stub)
    assert "not attempted yet" in capsys.readouterr().out
    record = json.loads(results.read_text().splitlines()[-1])
    assert record == {"exercise": "steady_state", "status": "not attempted",
                      "message": record["message"]}


def test_a_raising_function_is_reported_with_its_input(tmp_path, monkeypatch):
    results = tmp_path / "r.jsonl"
    monkeypatch.setenv(checks.RESULTS_ENV, str(results))

    def broken(m, k):
        raise ZeroDivisionError("oops")

    with pytest.raises(checks.CheckFailed, match=r"critical_damping\(m=1.0, k=1.0\) your function raised "
                                                 r"ZeroDivisionError: oops") as info:
        checks.critical_damping(broken)
    assert info.value.status == "error"
    assert json.loads(results.read_text())["status"] == "error"


@pytest.mark.parametrize("answer, match", [
    (lambda m, k: "2", "expected a single number"),
    (lambda m, k: [2.0], "expected a single number"),
    (lambda m, k: None, "expected a single number"),
])
def test_wrong_type(answer, match):
    with pytest.raises(checks.CheckFailed, match=match):
        checks.critical_damping(answer)


def test_wrong_shape_and_type_for_arrays():
    with pytest.raises(checks.CheckFailed, match="expected an array of shape"):
        checks.critically_damped_position(lambda t, x0, v0, m, k: np.zeros(len(t) + 1))
    with pytest.raises(checks.CheckFailed, match="expected a numpy array"):
        checks.critically_damped_position(lambda t, x0, v0, m, k: list(t))
    with pytest.raises(checks.CheckFailed, match="expected a tuple of two numbers"):
        checks.semi_implicit_euler_step(lambda x, v, dt, m, k, b, x_d: x)
    with pytest.raises(checks.CheckFailed, match="expected one of"):
        checks.damping_regime(lambda m, k, b: "critically damped")


def test_non_vectorized_position_reports_the_error():
    with pytest.raises(checks.CheckFailed, match="raised TypeError"):
        checks.critically_damped_position(
            lambda t, x0, v0, m, k: math.exp(-math.sqrt(k / m) * t) * (x0 + (v0 + x0 * math.sqrt(k / m)) * t))


def test_too_slow_is_stopped(monkeypatch):
    monkeypatch.setattr(checks, "CASE_TIMEOUT", 0.3)

    def forever(m, k):
        while True:
            time.sleep(0.01)

    start = time.perf_counter()
    with pytest.raises(checks.CheckFailed, match="still running after 0.3 s"):
        checks.max_stable_dt(forever)
    assert time.perf_counter() - start < 5


def test_passing_the_call_instead_of_the_function():
    with pytest.raises(checks.CheckFailed, match="without parentheses"):
        checks.pd_force(3.0)


def test_check_failed_displays_only_its_message():
    err = checks.CheckFailed("✘ something\nFor f(x=1)")
    assert isinstance(err, AssertionError)
    assert err._render_traceback_() == ["✘ something\nFor f(x=1)"]


def test_messages_do_not_reveal_the_reference():
    import inspect

    for ex in EXERCISES:
        with pytest.raises(checks.CheckFailed) as info:
            ex(ex.mistakes[0].func)
        assert inspect.getsource(ex.reference).strip() not in str(info.value)
        assert "def " not in str(info.value)


def test_paper_typo_hint_mentions_units():
    with pytest.raises(checks.CheckFailed, match="the paper's typo; check the units"):
        checks.steady_state(lambda m, k, b, x_d, v_d: x_d + b * v_d / m)


def test_in_a_notebook_a_failure_shows_only_the_message():
    """IPython renders CheckFailed through _render_traceback_: no stack trace for the student."""
    import nbformat
    from nbclient import NotebookClient

    code = ("import pdlib.checks\n"
            "def steady_state(m, k, b, x_d, v_d):\n"
            "    return x_d + b * v_d / m\n"
            "pdlib.checks.steady_state(steady_state)")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    NotebookClient(nb, allow_errors=True, timeout=120).execute()
    (out,) = nb.cells[0].outputs
    assert out.output_type == "error" and out.ename == "CheckFailed"
    shown = "\n".join(out.traceback)
    assert shown.startswith("✘ steady_state is not right yet.")
    assert "the paper's typo" in shown
    assert "Traceback" not in shown and "File \"" not in shown and "site-packages" not in shown


def test_the_package_shows_the_engine_and_the_catalogue(monkeypatch):
    from pdlib.checks import catalogue, engine

    assert checks.CATALOGUE is catalogue.CATALOGUE
    assert checks.Exercise is engine.Exercise and checks.CheckFailed is engine.CheckFailed
    assert checks.RESULTS_ENV == "PDLIB_CHECK_RESULTS" and checks.STATUSES == engine.STATUSES
    assert checks.__all__ == ["CheckFailed", "CATALOGUE", "STATUSES", *checks.CATALOGUE]
    assert "CASE_TIMEOUT" in dir(checks)
    monkeypatch.setattr(checks, "CASE_TIMEOUT", 1.5)
    assert engine.CASE_TIMEOUT == 1.5 == checks.CASE_TIMEOUT
