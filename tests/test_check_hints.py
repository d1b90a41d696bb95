"""A hint names a mistake only when the mistake explains the answer; messages read in one glance.

The three wrong answers below once got a hint for a mistake they do not make, because the
failing case was degenerate (m = k = 1, x0 = 0, k = b); each now gets the hint of the mistake
it does make, or none. Each mistake students really make is rejected with its own hint, written
as a student would write it (not as the catalogue's function).
"""

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from pdlib import checks
from pdlib.checks import engine


def message_of(check, func) -> str:
    with pytest.raises(checks.CheckFailed) as info:
        check(func)
    return str(info.value)


def hint_of(check, func) -> str:
    lines = [line for line in message_of(check, func).splitlines() if line.startswith("Hint: ")]
    return lines[0] if lines else ""


# --- the three misleading hints ----------------------------------------------------------------


def test_a_power_precedence_slip_is_not_called_half_the_critical_damping():
    def critical_damping(m, k):
        return 2 * (k * m) ** 1 / 2

    hint = hint_of(checks.critical_damping, critical_damping)
    assert "half the critical damping" not in hint
    assert "** binds tighter than /" in hint


def test_a_forgotten_v0_is_not_called_an_oscillation():
    def critically_damped_position(t, x0, v0, m, k):
        g = math.sqrt(k / m)
        return np.exp(-g * t) * (x0 + g * x0 * t)

    message = message_of(checks.critically_damped_position, critically_damped_position)
    assert "that is an oscillation" not in message
    assert "the initial velocity v0 is missing" in message


def test_m_speed_over_b_is_not_called_m_speed_over_k():
    def ramp_lag(m, k, b, speed):
        return m * speed / b

    message = message_of(checks.ramp_lag, ramp_lag)
    assert "m speed / k is not a length" not in message
    assert "m speed / b is a length, but not this one" in message


def test_a_mistake_that_matches_one_case_only_gets_no_hint():
    """Half the critical damping on the first case, something else on the others: no hint."""
    first = checks.critical_damping.cases()[0]

    def critical_damping(m, k):
        if (m, k) == tuple(first.args()):
            return math.sqrt(k * m)
        return 3.0 * math.sqrt(k * m)

    message = message_of(checks.critical_damping, critical_damping)
    assert "expected" in message and "Hint:" not in message


def test_a_mistake_needs_two_cases_that_tell_it_from_the_reference():
    """A mistake that differs from the reference on one case only is never named."""
    ex = checks.critical_damping
    only = ex.cases()[0]
    lone = engine.Mistake(
        "lone",
        lambda m, k: (
            ex.reference(m, k) + 1.0 if (m, k) == tuple(only.args()) else ex.reference(m, k)
        ),
        "LONE HINT",
    )
    probe = engine.Exercise(
        ex.name, ex.params, ex.reference, ex.make_cases, ex.kind, mistakes=[lone]
    )
    with pytest.raises(checks.CheckFailed) as info:
        probe(lone.func)
    assert "LONE HINT" not in str(info.value)


# --- mistakes students make, each with its hint --------------------------------------------------


def test_floor_division():
    def steady_state(m, k, b, x_d, v_d):
        return x_d + b * v_d // k

    assert "// is floor division" in hint_of(checks.steady_state, steady_state)


def test_degrees_for_radians_in_the_resting_angle():
    from scipy.optimize import brentq

    # The student's signature, as the exercise notebook writes it (l for the length).
    def pendulum_rest_angle(q_ref, kp, m, l, g):  # noqa: E741
        def f(q):
            return kp * (q_ref - q) - m * g * l * math.sin(q)

        q = brentq(f, q_ref - m * g * l / kp - 1e-9, q_ref + m * g * l / kp + 1e-9, xtol=1e-15)
        return q * 180 / math.pi

    assert "your angle is in degrees" in hint_of(checks.pendulum_rest_angle, pendulum_rest_angle)


def test_degrees_for_radians_in_computed_torque():
    # The student's signature, as the exercise notebook writes it (l for the length).
    def computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g):  # noqa: E741
        v = qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)
        return m * l**2 * v + m * g * l * math.sin(q * math.pi / 180)

    assert "as if it were in degrees" in hint_of(checks.computed_torque, computed_torque)


def test_an_index_counted_from_one():
    from pdlib import settling

    def slowest_segment(x0, v0, x_d, m, k, b, eps):
        times = [settling.time_to_within(eps, a, v, m, k, b, d) for a, v, d in zip(x0, v0, x_d)]
        return int(np.argmax(times)) + 1

    assert "Python counts from 0" in hint_of(checks.slowest_segment, slowest_segment)


@pytest.mark.parametrize(
    "steps, words", [(-1, "stops one step short of it"), (+1, "lands one step past it")]
)
def test_a_scan_one_step_off(steps, words):
    def max_stable_dt(m, k):
        grid = np.linspace(0.0, 3.7 * math.sqrt(m / k), 1001)[1:]
        x, v = np.ones_like(grid), np.zeros_like(grid)
        for _ in range(3000):  # semi-implicit Euler on every step of the grid at once
            v = v - grid * k * x / m
            x = x + grid * v
        stable = np.abs(x) < 1e3
        last = int(np.nonzero(stable)[0].max())
        return float(grid[last + 1] if steps > 0 else grid[last])

    assert words in message_of(checks.max_stable_dt, max_stable_dt)


def test_the_underdamped_formula_outside_its_regime_names_the_regime_in_one_warning_line():
    def crossing_time(x0, v0, m, k, b, x_d):
        e0 = x0 - x_d
        a, w = abs(e0), np.sign(e0) * v0
        sigma = -b / (2 * m)
        wd = np.sqrt(k / m - sigma**2)
        return float(np.arctan2(a * wd, sigma * a - w) / wd)

    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        message = message_of(checks.crossing_time, crossing_time)
    assert not escaped, [str(w.message) for w in escaped]
    assert "you used the underdamped formula" in message
    failing = message.splitlines()[1]
    regime = next(r for r in ("critical", "overdamped") if f"This case is {r}" in message)
    assert failing.startswith("For crossing_time(") and regime
    warning_lines = [line for line in message.splitlines() if "RuntimeWarning" in line]
    assert len(warning_lines) == 1, message
    assert warning_lines[0].startswith("Your code raised ") and "invalid value" in warning_lines[0]
    assert "first at " in warning_lines[0] and ", line " in warning_lines[0]
    assert (
        "wd = np.sqrt(k / m - sigma**2)" in warning_lines[0]
        or "return float(np.arctan2(a * wd, sigma * a - w) / wd)" in warning_lines[0]
    )


def test_a_passing_check_with_warnings_says_so_in_one_line(capsys):
    def critical_damping(m, k):
        np.exp(np.array([1000.0]))  # an overflow that does not change the answer
        return 2.0 * math.sqrt(k * m)

    checks.critical_damping(critical_damping)
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("✔ critical_damping: all")
    assert len(out) == 2 and out[1].startswith("Your code raised ")
    assert "RuntimeWarnings: overflow encountered in exp" in out[1]


@pytest.mark.parametrize(
    "answer",
    [lambda inertia, zeta, omega: {"k": 1.0, "b": 2.0}, lambda inertia, zeta, omega: {1.0, 2.0}],
)
def test_a_dict_where_a_tuple_is_asked_names_the_tuple(answer):
    message = message_of(checks.inertia_scaled_gains, answer)
    assert "not plain data" not in message
    assert "the gains (k, b)" in message and "return k, b" in message


def test_a_list_of_the_wrong_length_names_the_tuple():
    message = message_of(checks.semi_implicit_euler_step, lambda x, v, dt, m, k, b, x_d: [x, v, dt])
    assert "expected the new state (x_new, v_new), that is a tuple of two numbers" in message


# --- cells as the student sees them --------------------------------------------------------


def test_a_cell_is_named_by_its_prompt_and_first_line():
    assert checks.cell_name(9, "\n  import pdlib.checks  \nx = 1") == "In [9] (import pdlib.checks)"
    assert checks.cell_name(0, "x = 1") == "In [ ] (x = 1)"
    assert checks.cell_name(3, "") == "In [3]"
    long = checks.cell_name(3, "y = " + "x" * 200)
    assert long.endswith("...)") and len(long) < 80
    with pytest.raises(TypeError, match="execution_count must be an int"):
        checks.cell_name("9", "x")
    with pytest.raises(ValueError, match="execution_count must be >= 0"):
        checks.cell_name(-1, "x")
    with pytest.raises(TypeError, match="source must be a str"):
        checks.cell_name(1, None)


def test_a_line_is_found_in_the_latest_cell_that_has_it(monkeypatch):
    import IPython

    from pdlib.protocol import cell_of_line

    history = ["", "a = 1\nb = 2", "b = 2", "c = 3"]
    shell = SimpleNamespace(history_manager=SimpleNamespace(input_hist_raw=history))
    monkeypatch.setattr(IPython, "get_ipython", lambda: shell)
    assert cell_of_line(1, "  b = 2 ") == 2
    assert cell_of_line(2, "b = 2") == 1
    assert cell_of_line(1, "a = 2") == 0
    assert cell_of_line(1, "  ") == 0
    # line 0 is no line of a cell (lines[-1] would otherwise be read as the cell's last line)
    assert cell_of_line(0, "b = 2") == 0
    assert cell_of_line(0, "c = 3") == 0


def test_a_duplicate_name_is_refused_across_exercises_and_questions():
    q = next(iter(checks.QUESTIONS.values()))
    twin = engine.Exercise(q.id, ("m",), lambda m: m, lambda rng: [], "float")
    with pytest.raises(ValueError, match=f"two items named {q.id}"):
        checks.register(twin)
    assert checks.CATALOGUE.get(q.id) is None
