"""pdlib.checks: every check passes the reference and rejects the known wrong answers.

Each known wrong answer gets its own hint.
"""

import ast
import math
import time
from pathlib import Path

import numpy as np
import pytest

from pdlib import checks
from pdlib.checks import content, questions, transfer

EXERCISES = list(checks.CATALOGUE.values())
MISTAKES = [(ex, mk) for ex in EXERCISES for mk in ex.mistakes]


def test_catalogue_is_complete():
    expected = {
        "damping_regime",
        "critical_damping",
        "critically_damped_position",
        "time_to_within",
        "steady_state",
        "pd_force",
        "arrival_stiffness",
        "semi_implicit_euler_step",
        "max_stable_dt",
        "computed_torque",
        "crossing_time",
        "ramp_lag",
        "feedforward_target",
        "semi_implicit_max_dt",
        "inertia_scaled_gains",
        "setpoint_for_end_velocity",
        "position_with_target",
        "slowest_segment",
        "stiffness_for_deadline",
        "stable_pd_max_stiffness",
        "held_swing_lag",
        "pendulum_rest_angle",
        "smooth_time_for_deadline",
        "smooth_damp_lag",
        "lerp_max_stable_rate",
    }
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
    assert "expected" in message and ("but got" in message or "not finite" in message)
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


def test_not_attempted_is_reported_without_raising(capsys):
    def stub(m, k, b, x_d, v_d):
        raise NotImplementedError("write your solution here")

    checks.steady_state(stub)
    assert "not attempted yet" in capsys.readouterr().out


def test_a_raising_function_is_reported_with_its_input():
    def broken(m, k):
        raise ZeroDivisionError("oops")

    with pytest.raises(
        checks.CheckFailed,
        match=r"critical_damping\(m=2.0, k=8.0\) your function raised "
        r"ZeroDivisionError: oops",
    ) as info:
        checks.critical_damping(broken)
    assert info.value.status == "error"


@pytest.mark.parametrize(
    "answer, match",
    [
        (
            lambda m, k: "2",
            "expected the critical damping b_c \\(in kg/s\\), that is a single number",
        ),
        (
            lambda m, k: [2.0],
            "expected the critical damping b_c \\(in kg/s\\), that is a single number",
        ),
        (
            lambda m, k: None,
            "expected the critical damping b_c \\(in kg/s\\), that is a single number",
        ),
    ],
)
def test_wrong_type(answer, match):
    with pytest.raises(checks.CheckFailed, match=match):
        checks.critical_damping(answer)


def test_wrong_shape_and_type_for_arrays():
    with pytest.raises(
        checks.CheckFailed,
        match="expected the positions x\\(t\\), one per time in t, that is an array of shape",
    ):
        checks.critically_damped_position(lambda t, x0, v0, m, k: np.zeros(len(t) + 1))
    with pytest.raises(checks.CheckFailed, match="that is an array of numbers"):
        checks.critically_damped_position(lambda t, x0, v0, m, k: [str(v) for v in t])
    with pytest.raises(checks.CheckFailed, match="that is a tuple of two numbers"):
        checks.semi_implicit_euler_step(lambda x, v, dt, m, k, b, x_d: x)
    with pytest.raises(checks.CheckFailed, match="expected one of"):
        checks.damping_regime(lambda m, k, b: "critically damped")


def test_non_vectorized_position_reports_the_error():
    with pytest.raises(checks.CheckFailed, match="raised TypeError"):
        checks.critically_damped_position(
            lambda t, x0, v0, m, k: (
                math.exp(-math.sqrt(k / m) * t) * (x0 + (v0 + x0 * math.sqrt(k / m)) * t)
            )
        )


def test_too_slow_is_stopped():
    def forever(m, k):
        while True:
            time.sleep(0.01)

    start = time.perf_counter()
    with pytest.raises(checks.CheckFailed, match="still running after 0.3 s"):
        checks.max_stable_dt(forever, timeout=0.3)
    assert time.perf_counter() - start < 5
    with pytest.raises(ValueError, match="timeout must be a finite number of seconds > 0"):
        checks.max_stable_dt(forever, timeout=0)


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

    code = (
        "import pdlib.checks\n"
        "def steady_state(m, k, b, x_d, v_d):\n"
        "    return x_d + b * v_d / m\n"
        "pdlib.checks.steady_state(steady_state)"
    )
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    NotebookClient(nb, allow_errors=True, timeout=120).execute()
    (out,) = nb.cells[0].outputs
    assert out.output_type == "error" and out.ename == "CheckFailed"
    shown = "\n".join(out.traceback)
    assert shown.startswith("✘ steady_state is not right yet.")
    assert "the paper's typo" in shown
    assert "Traceback" not in shown and 'File "' not in shown and "site-packages" not in shown


def test_the_package_shows_the_engine_and_the_catalogue():
    from pdlib.checks import engine, registry

    assert checks.CATALOGUE is registry.CATALOGUE and checks.QUESTIONS is registry.QUESTIONS
    assert checks.Exercise is engine.Exercise and checks.CheckFailed is engine.CheckFailed
    assert checks.STATUSES == engine.STATUSES and "review" in checks.STATUSES
    assert checks.__all__ == ["CheckFailed", "CATALOGUE", "STATUSES", *checks.CATALOGUE]
    assert checks.CASE_TIMEOUT == engine.CASE_TIMEOUT == 3.0
    assert not hasattr(checks, "RESULTS_ENV") and not hasattr(engine, "_record")
    assert list(registry.ITEMS) == [*checks.CATALOGUE, *checks.QUESTIONS] or set(
        registry.ITEMS
    ) == set(checks.CATALOGUE) | set(checks.QUESTIONS)
    for item in registry.ITEMS.values():
        assert isinstance(item, registry.Item) and item.notebook


# --- sharper feedback -------------------------------------------------------------------------


def _regime_rule(rtol, relative_to_b=False):
    def damping_regime(m, k, b):
        bc = 2.0 * math.sqrt(k * m)
        if abs(b - bc) <= rtol * (b if relative_to_b else bc):
            return "critical"
        return "overdamped" if b > bc else "underdamped"

    return damping_regime


@pytest.mark.parametrize("relative_to_b", [False, True])
def test_the_stated_critical_rule_passes_however_it_is_written(relative_to_b, capsys):
    checks.damping_regime(_regime_rule(1e-9, relative_to_b))
    assert "cases passed" in capsys.readouterr().out


@pytest.mark.parametrize("rtol", [1e-7, 1e-6, 1e-5])
def test_a_looser_critical_rule_is_rejected_with_the_rule(rtol):
    with pytest.raises(checks.CheckFailed) as info:
        checks.damping_regime(_regime_rule(rtol))
    message = str(info.value)
    assert "expected 'overdamped'" in message or "expected 'underdamped'" in message
    assert "relative 1e-9" in message and "CRITICAL_RTOL" in message


def test_a_tighter_critical_rule_is_rejected():
    with pytest.raises(checks.CheckFailed, match="expected 'critical'"):
        checks.damping_regime(_regime_rule(1e-11))


def test_near_critical_cases_stay_clear_of_every_rule():
    """No fixed case lies within a factor 2.5 of the rule (1e-9) or of the looser mistakes'
    rules."""
    from pdlib.checks.content import n01_spring_mass
    from pdlib.model import CRITICAL_RTOL

    distances = [abs(d) for d in n01_spring_mass._NEAR_CRITICAL]
    assert min(distances) < CRITICAL_RTOL / 3 and any(
        CRITICAL_RTOL * 3 < d < 1e-7 / 3 for d in distances
    )
    for rule in (CRITICAL_RTOL, 1e-7, 1e-6):
        assert all(d < rule / 2.5 or d > rule * 2.5 for d in distances), rule
    for case in checks.damping_regime.cases():
        m, k, b = case.args()
        bc = 2.0 * math.sqrt(k * m)
        if b:
            gap = abs(b - bc) / bc
            assert all(gap < rule / 2 or gap > rule * 2 for rule in (CRITICAL_RTOL, 1e-7, 1e-6)), (
                case
            )


def _crossing_with_rule(rtol):
    from pdlib import settling

    def crossing_time(x0, v0, m, k, b, x_d=0.0):
        bc = 2.0 * math.sqrt(k * m)
        if k > 0 and abs(b - bc) <= rtol * bc:
            b = bc
        return float(settling.crossing_time(x0, v0, m, k, b, x_d))

    return crossing_time


def test_crossing_time_separates_the_critical_rule(capsys):
    checks.crossing_time(_crossing_with_rule(1e-9))
    assert "cases passed" in capsys.readouterr().out
    for rtol in (1e-7, 1e-6):
        with pytest.raises(checks.CheckFailed, match=r"relative 1e-9"):
            checks.crossing_time(_crossing_with_rule(rtol))
    near = [
        c
        for c in checks.crossing_time.cases()
        if c.kwargs["k"] > 0
        and c.kwargs["b"] > 0
        and 0 < abs(c.kwargs["b"] / (2 * math.sqrt(c.kwargs["k"] * c.kwargs["m"])) - 1) < 1e-6
    ]
    gaps = sorted(
        abs(c.kwargs["b"] / (2 * math.sqrt(c.kwargs["k"] * c.kwargs["m"])) - 1) for c in near
    )
    assert gaps and gaps[0] < 3e-10 and gaps[-1] > 3e-9


def _time_to_within_lambertw(real):
    from scipy.special import lambertw

    def time_to_within(eps, x0, m, k):
        w = lambertw(-eps / (math.e * x0), -1)
        return (-1 - (w.real if real else w)) / math.sqrt(k / m)

    return time_to_within


def test_a_complex_lambertw_answer_says_take_the_real_part(capsys):
    checks.time_to_within(_time_to_within_lambertw(real=True))
    assert "cases passed" in capsys.readouterr().out
    with pytest.raises(checks.CheckFailed) as info:
        checks.time_to_within(_time_to_within_lambertw(real=False))
    message = str(info.value)
    assert "complex" in message and "scipy.special.lambertw" in message and ".real" in message
    for name in ("time_to_within", "arrival_stiffness"):
        assert checks.CATALOGUE[name].lambert_w, name


def test_a_complex_answer_elsewhere_still_names_the_real_part():
    with pytest.raises(checks.CheckFailed) as info:
        checks.critical_damping(lambda m, k: np.complex128(2 * math.sqrt(k * m)))
    assert "complex" in str(info.value) and ".real" in str(info.value)
    assert "lambertw" not in str(info.value)
    with pytest.raises(checks.CheckFailed, match="complex"):
        checks.critically_damped_position(lambda t, x0, v0, m, k: np.zeros(len(t), dtype=complex))
    with pytest.raises(checks.CheckFailed, match="in the returned pair, .*complex"):
        checks.semi_implicit_euler_step(lambda x, v, dt, m, k, b, x_d: (1j, 0.0))


@pytest.mark.parametrize(
    "name, hint_words",
    [
        ("computed_torque", "small-angle approximation sin q = q"),
        ("semi_implicit_euler_step", "treated the damper implicitly"),
    ],
)
def test_the_new_mistakes_are_catalogued(name, hint_words):
    assert any(hint_words in mk.hint for mk in checks.CATALOGUE[name].mistakes)


def _off_by(ex, relative):
    def student(*args):
        answer = ex.reference(*args)
        if isinstance(answer, tuple):
            return tuple(a * (1 + relative) for a in answer)
        return answer * (1 + relative)

    return student


@pytest.mark.parametrize(
    "name",
    [
        "time_to_within",
        "critically_damped_position",
        "semi_implicit_euler_step",
        "arrival_stiffness",
        "setpoint_for_end_velocity",
        "critical_damping",
    ],
)
def test_an_answer_close_but_outside_the_tolerance_is_told_so(name):
    ex = checks.CATALOGUE[name]
    with pytest.raises(checks.CheckFailed) as info:
        ex(_off_by(ex, 3e-6))
    message = str(info.value)
    assert "Hint: your answer is close to the expected one (within relative 1e-4)" in message
    assert "root finder stopped too early" in message and "time step too coarse" in message
    assert f"relative {ex.rtol:.0e}".replace("e-0", "e-") in message


def test_a_root_finder_stopped_early_is_told_so():
    from scipy.optimize import brentq

    def time_to_within(eps, x0, m, k):
        g = math.sqrt(k / m)
        return brentq(
            lambda t: x0 * math.exp(-g * t) * (1 + g * t) - eps, 1e-9, 200 / g, xtol=1e-3, rtol=1e-5
        )

    with pytest.raises(checks.CheckFailed, match="root finder stopped too early"):
        checks.time_to_within(time_to_within)


def test_a_far_answer_gets_no_closeness_note():
    with pytest.raises(checks.CheckFailed) as info:
        checks.critical_damping(_off_by(checks.critical_damping, 0.01))
    assert "close" not in str(info.value)


def _named_function(tmp_path, source, name):
    """A function compiled from a real file, as a student's code in a module or a cell would be."""
    path = tmp_path / "student_cell.py"
    path.write_text(source)
    namespace = {}
    exec(compile(source, str(path), "exec"), namespace)
    return namespace[name]


def test_a_raising_function_shows_its_own_line(tmp_path):
    from pdlib.checks import running

    broken = _named_function(
        tmp_path,
        "import math\ndef critical_damping(m, k):\n    ratio = k / m\n"
        "    return 2 * math.sqrt(-ratio) * m\n",
        "critical_damping",
    )
    with pytest.raises(checks.CheckFailed) as info:
        checks.critical_damping(broken)
    message = str(info.value)
    assert "raised ValueError: math domain error" in message
    assert "\n  at line 4: return 2 * math.sqrt(-ratio) * m" in message
    # the grader judges outcomes sent back as JSON: the line survives the trip
    ex = checks.critical_damping
    cases = ex.cases()
    outcomes = running.outcomes_from_json(
        running.outcomes_to_json(running.run_cases(broken, [c.args() for c in cases], 3.0)),
        len(cases),
    )
    verdict = ex.judge(cases, outcomes)
    assert (
        verdict.status == "error"
        and "at line 4: return 2 * math.sqrt(-ratio) * m" in verdict.message
    )


def test_in_a_notebook_a_raising_function_shows_its_cell_and_line():
    import nbformat
    from nbclient import NotebookClient

    cells = [
        "import pdlib.checks",
        "def critical_damping(m, k):\n    scale = 2.0\n    return scale * (k * m) ** 0.5 / (m - m)",
        "pdlib.checks.critical_damping(critical_damping)",
    ]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    NotebookClient(nb, allow_errors=True, timeout=120).execute()
    shown = "\n".join(nb.cells[-1].outputs[0].traceback)
    assert "raised ZeroDivisionError" in shown
    assert (
        "at In [2] (def critical_damping(m, k):), line 3: return scale * (k * m) ** 0.5 / (m - m)"
        in shown
    )


def test_return_rules_are_stated_once():
    from pdlib.checks import engine

    rules = engine.RETURN_RULES
    for words in (
        "array_like of the right shape",
        "numpy.asarray",
        "a list of floats",
        "tuple or any sequence of two",
        "Python or numpy scalar",
        "0-d array",
    ):
        assert words in rules, words


def test_an_array_answer_may_be_any_array_like(capsys):
    reference = checks.critically_damped_position.reference
    checks.critically_damped_position(lambda *a: [float(v) for v in reference(*a)])
    checks.critically_damped_position(lambda *a: tuple(reference(*a).tolist()))
    checks.feedforward_target(lambda *a: list(checks.feedforward_target.reference(*a)))
    assert capsys.readouterr().out.count("cases passed") == 3
    with pytest.raises(checks.CheckFailed, match="cannot turn into an array"):
        checks.critically_damped_position(lambda t, *a: [[0.0, 1.0], [2.0]] + [0.0] * (len(t) - 2))
    with pytest.raises(checks.CheckFailed, match="that is an array of numbers .* dtype object"):
        checks.critically_damped_position(lambda t, *a: [None] * len(t))
    with pytest.raises(
        checks.CheckFailed, match=r"that is an array of shape \(11,\) .*got shape \(10,\)"
    ):
        checks.critically_damped_position(lambda *a: list(reference(*a))[1:])


def test_a_pair_may_be_any_sequence_of_two_and_a_number_any_scalar(capsys):
    step = checks.semi_implicit_euler_step.reference
    checks.semi_implicit_euler_step(lambda *a: list(step(*a)))
    checks.semi_implicit_euler_step(lambda *a: np.array(step(*a)))
    checks.inertia_scaled_gains(lambda *a: np.array(checks.inertia_scaled_gains.reference(*a)))
    checks.critical_damping(lambda m, k: np.float64(2 * math.sqrt(k * m)))
    checks.critical_damping(lambda m, k: np.array(2 * math.sqrt(k * m)))
    assert capsys.readouterr().out.count("cases passed") == 5
    with pytest.raises(
        checks.CheckFailed,
        match="expected the new state \\(x_new, v_new\\), that is a tuple of two numbers "
        ".*any sequence of two",
    ):
        checks.semi_implicit_euler_step(lambda *a: np.array([step(*a)]))
    with pytest.raises(checks.CheckFailed, match="in the returned pair, expected a single number"):
        checks.semi_implicit_euler_step(lambda *a: ("x", 1.0))


def test_long_values_are_abbreviated():
    from pdlib.checks.engine import _fmt

    eleven = [float(v) for v in np.linspace(0.0, 5.0, 11)]
    assert _fmt(np.array(eleven)) == "array(shape=(11,)) [0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0]"
    assert _fmt(eleven) == "list(len=11) [0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0]"
    assert _fmt(tuple(eleven)) == "tuple(len=11) (0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0)"
    assert _fmt([1.0, 2.0]) == "[1.0, 2.0]" and _fmt((1.0, 2.0)) == "(1.0, 2.0)"
    assert len(_fmt(np.arange(10_000.0))) < 120 and len(_fmt("x" * 10_000)) < 300
    case = checks.Case({"t": np.linspace(0.0, 5.0, 11), "x0": 1.0})
    assert str(case) == "t=array(shape=(11,)) [0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0], x0=1.0"


def test_a_wrong_long_answer_is_shown_abbreviated_with_its_worst_entry():
    reference = checks.critically_damped_position.reference

    def position(t, x0, v0, m, k):
        x = [float(v) for v in reference(t, x0, v0, m, k)]
        x[5] += 1.0
        return x

    with pytest.raises(checks.CheckFailed) as info:
        checks.critically_damped_position(position)
    message = str(info.value)
    assert "but got  list(len=11) [" in message and "..." in message
    assert "worst at index 5:" in message
    assert max(len(line) for line in message.splitlines()) < 400


# --- checked questions ---------------------------------------------------------------------------

QUESTIONS = list(checks.QUESTIONS.values())
CHOICES = [q for q in QUESTIONS if q.kind == "choice"]
NUMBERS = [q for q in QUESTIONS if q.kind == "number"]
WRONG_OPTIONS = [(q, o) for q in CHOICES for o in q.options if questions.key(q.id, o) != q.key]


def _right_option(q):
    return next(o for o in q.options if questions.key(q.id, o) == q.key)


def test_the_questions_are_exposed_beside_the_checks():
    assert checks.choice is questions.choice and checks.number is questions.number
    assert checks.QUESTIONS is questions.QUESTIONS and len(QUESTIONS) >= 10
    assert CHOICES and NUMBERS
    assert not set(checks.QUESTIONS) & set(checks.CATALOGUE)


@pytest.mark.parametrize("q", CHOICES, ids=lambda q: q.id)
def test_every_key_matches_exactly_one_option_and_every_wrong_option_has_feedback(q):
    keys = {o: questions.key(q.id, o) for o in q.options}
    assert sum(k == q.key for k in keys.values()) == 1
    assert set(q.feedback) == {k for k in keys.values() if k != q.key}
    assert all(len(text) >= 40 for text in q.feedback.values())


@pytest.mark.parametrize("q", CHOICES, ids=lambda q: q.id)
def test_the_right_option_passes(q, capsys):
    right = _right_option(q)
    for answer in (right, f" {right.upper()} ", f"({right})"):
        checks.choice(q.id, answer)
        assert capsys.readouterr().out.startswith(f"✔ {q.id}: ({right}) is right.")


@pytest.mark.parametrize("q, option", WRONG_OPTIONS, ids=lambda v: getattr(v, "id", v))
def test_each_wrong_option_gets_its_own_feedback(q, option):
    with pytest.raises(checks.CheckFailed) as info:
        checks.choice(q.id, option)
    message = str(info.value)
    assert info.value.status == "failed" and message.startswith(f"✘ {q.id} is not right yet.")
    assert f"You chose ({option}). " + q.feedback[questions.key(q.id, option)] in message
    others = [t for k, t in q.feedback.items() if k != questions.key(q.id, option)]
    assert not any(t in message for t in others)


@pytest.mark.parametrize("q", QUESTIONS, ids=lambda q: q.id)
def test_none_is_not_attempted(q, capsys):
    getattr(checks, q.kind)(q.id, None)
    assert capsys.readouterr().out.startswith(f"… {q.id}: not attempted yet.")
    assert q.judge(None).status == "not attempted"


def test_an_unknown_option_names_the_options():
    q = CHOICES[0]
    with pytest.raises(
        checks.CheckFailed, match=r"'z' is not an option of .*: the options are 'a', 'b'"
    ):
        checks.choice(q.id, "z")


class _Always(str):
    def __eq__(self, other):
        return True

    __hash__ = str.__hash__


class _Close(float):
    def __sub__(self, other):
        return 0.0


@pytest.mark.parametrize(
    "answer, match",
    [
        (2, "must be the letter of one option, as a string"),
        (["a"], "got list"),
        (b"a", "bytes"),
        (_Always("a"), "not plain data"),
        (np.str_("z"), "'z' is not an option"),
    ],
)
def test_a_choice_of_the_wrong_type_is_refused(answer, match):
    with pytest.raises(checks.CheckFailed, match=match):
        checks.choice(CHOICES[0].id, answer)


@pytest.mark.parametrize(
    "answer, match",
    [
        ("0.7", "not a string: write it without quotes"),
        (True, "got bool"),
        (1 + 0j, "complex"),
        ([0.7], "got list"),
        (np.array([0.7, 0.7]), "got ndarray"),
        (_Close(0.0), "not plain data"),
        (float("nan"), "not finite"),
    ],
)
def test_a_number_of_the_wrong_type_is_refused(answer, match):
    with pytest.raises(checks.CheckFailed, match=match):
        checks.number(NUMBERS[0].id, answer)


@pytest.mark.parametrize("q", NUMBERS, ids=lambda q: q.id)
def test_a_number_question_accepts_pdlibs_value_in_any_scalar_form(q, capsys):
    assert callable(q.reference), "the expected value is computed by pdlib, not copied"
    value = q.expected()
    for answer in (value, np.float64(value), np.array(value), value * (1 + 0.5 * q.rtol)):
        checks.number(q.id, answer)
        assert capsys.readouterr().out.startswith(f"✔ {q.id}: right")


@pytest.mark.parametrize("q", NUMBERS, ids=lambda q: q.id)
def test_each_known_wrong_number_gets_its_hint(q):
    assert len(q.hints) >= 3
    for hint in q.hints:
        assert not q.judge(hint.resolve()).status == "passed", hint.hint
        with pytest.raises(checks.CheckFailed) as info:
            checks.number(q.id, hint.resolve())
        assert f"Hint: {hint.hint}" in str(info.value)
        assert repr(q.expected()) not in str(info.value)  # the answer is never shown
        assert f"expected {q.expected():g}" not in str(info.value)
    far = q.expected() * 3 + 7
    assert q.judge(far).status == "failed" and "Hint" not in q.judge(far).message


def test_the_wrong_check_and_an_unknown_question_say_so():
    with pytest.raises(
        checks.CheckFailed,
        match=f'is a number question: check it with pdlib.checks.number\\("{NUMBERS[0].id}"',
    ):
        checks.choice(NUMBERS[0].id, "a")
    with pytest.raises(checks.CheckFailed, match="There is no question 'nope'"):
        checks.number("nope", 1.0)


def test_a_question_is_judged_on_plain_data_as_the_grader_sees_it():
    q = CHOICES[0]
    sent = transfer.decode(transfer.encode(_Always(_right_option(q))))
    assert q.judge(sent).status == "failed" and "not plain data" in q.judge(sent).message
    assert q.judge(transfer.decode(transfer.encode(_right_option(q)))).status == "passed"


def test_keys_are_not_readable_in_the_source():
    """The right option never stands next to its key: the source holds hashes, never a key()
    call."""
    source = "\n".join(Path(m.__file__).read_text(encoding="utf-8") for m in content.MODULES)
    tree = ast.parse(source)
    assert not [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and getattr(n.func, "id", getattr(n.func, "attr", "")) == "key"
    ]
    seen = set()
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and getattr(call.func, "id", "") == "Question"):
            continue
        qid = call.args[0].value
        q = checks.QUESTIONS[qid]
        seen.add(qid)
        if q.kind != "choice":
            continue
        options = next(k.value for k in call.keywords if k.arg == "options")
        inside = {id(n) for n in ast.walk(options)}
        strings = [
            n.value
            for n in ast.walk(call)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in inside
        ]
        assert _right_option(q) not in strings, qid
        assert q.key in strings, qid
    assert seen == set(checks.QUESTIONS)
    assert not any(
        f'"{_right_option(q)}"' in line and q.key in line
        for q in CHOICES
        for line in source.splitlines()
    )


def test_a_question_needs_hashed_keys_and_a_reference():
    with pytest.raises(ValueError, match="hex digests"):
        questions.Question("q", "choice", "nb", options=("a", "b"), key="b")
    with pytest.raises(ValueError, match="needs a reference"):
        questions.Question("q", "number", "nb")
    with pytest.raises(ValueError, match="answer variable"):
        questions.Question("not an id", "number", "nb", reference=1.0)
    with pytest.raises(ValueError, match="two items named"):
        questions.register(CHOICES[0])
    with pytest.raises(ValueError, match="two items named steady_state"):
        checks.register(checks.steady_state)
