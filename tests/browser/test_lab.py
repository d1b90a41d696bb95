"""The PD lab (lab/pd_lab.md, _static/pdlab/page.js on _static/pdlab/core.js) in a real browser.

The lab's numbers are checked against pdlib's golden cases under node (tests/js/, make test-js);
here the widget is driven with the keyboard and the mouse, its readouts compared with pdlib, and
it is checked for accessible names, offline loading, light and dark mode, a phone-sized viewport,
and, on every page that has a lab, that it loads and answers its main control.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import pdlib
from pdlib.settling import steps_to_settle, time_to_within
from pdlib.stability import stability_limit

LAB = "lab/pd_lab.html"
TOL = 1e-9


@pytest.fixture
def lab(open_page):
    """The lab page, loaded offline, with its lab mounted."""
    page, log = open_page(LAB)
    page.wait_for_selector("div.pdlab.pdlab-ready")
    return page, log


def relative_error(ours, theirs):
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    return float(np.max(np.abs(ours - theirs)) / (1.0 + np.max(np.abs(theirs))))


# ---- the widget ----------------------------------------------------------------------------


def params(page, root):
    return json.loads(root.get_attribute("data-params"))


def field(root, name):
    return root.locator(f"[data-field='{name}']")


def press_and_wait(page, root, slider, key):
    """Press a key on a slider and wait until the lab has redrawn for the slider's new value."""
    slider.press(key)
    page.wait_for_function("el => el.dataset.shown === el.value", arg=slider.element_handle())


def keyframed_reference(p, keys, steps):
    """pdlib's run of ``steps`` steps of a lab's parameters ``p``, its target held at each of
    the ``keys`` for ``p["hold"]`` seconds (the last one kept), and the key of every step."""
    index = np.minimum(
        np.floor(np.arange(steps) * p["dt"] / p["hold"] + 1e-9), len(keys) - 1
    ).astype(int)
    ref = pdlib.simulate(
        p["m"],
        p["k"],
        p["b"],
        p["x0"],
        p["v0"],
        p["dt"],
        steps,
        p["method"],
        x_d=np.asarray(keys)[index],
        v_d=p["v_d"],
    )
    return ref, index


def test_keyboard_moves_damping_across_critical_and_the_regime_follows(lab):
    page, _ = lab
    root = page.locator("div.pdlab").first
    slider = root.get_by_role("slider", name="Damping b")
    read = """root => ({params: JSON.parse(root.dataset.params),
                        regime: root.querySelector("[data-field='regime']").dataset.value,
                        zeta: root.querySelector("[data-field='zeta']").dataset.value,
                        d: root.querySelector("path.pdlab-path-x").getAttribute("d")})"""
    shown = root.evaluate(read)  # what the lab shows, read in one go
    p = shown["params"]
    bc = 2.0 * math.sqrt(p["k"] * p["m"])
    assert p["b"] < bc and shown["regime"] == "underdamped"
    seen, last_d = set(), shown["d"]
    slider.focus()
    for _ in range(60):
        press_and_wait(page, root, slider, "ArrowRight")
        shown = root.evaluate(read)
        p, regime = shown["params"], shown["regime"]
        assert regime == pdlib.regime(p["m"], p["k"], p["b"]), (p, regime)
        seen.add(regime)
        assert shown["d"] != last_d, "the plot of x(t) did not change with b"
        last_d = shown["d"]
        assert float(shown["zeta"]) == pytest.approx(
            pdlib.damping_ratio(p["m"], p["k"], p["b"]), rel=1e-12
        )
        if p["b"] > bc + 0.5:
            break
    assert seen == {"underdamped", "critical", "overdamped"}
    assert "overdamped" in field(root, "regime").inner_text()


def test_stability_warning_appears_beyond_the_limit_and_disappears_below(lab):
    page, _ = lab
    root = page.locator("div.pdlab").first
    select = root.get_by_role("combobox", name="Integrator")
    before = root.locator("path.pdlab-path-x").get_attribute("d")
    limit_text = field(root, "limit").inner_text()
    select.click()
    select.select_option("explicit_euler")
    page.wait_for_function(
        "root => JSON.parse(root.dataset.params).method === 'explicit_euler'",
        arg=root.element_handle(),
    )
    assert root.locator("path.pdlab-path-x").get_attribute("d") != before
    assert (
        field(root, "limit").inner_text() != limit_text
        and "explicit Euler" in field(root, "limit").inner_text()
    )

    warning = root.locator(".pdlab-warning")
    slider = root.get_by_role("slider", name="Time step Δt")
    slider.focus()
    p = params(page, root)
    limit = stability_limit("explicit_euler", pdlib.damping_ratio(p["m"], p["k"], p["b"]))
    assert p["dt"] * math.sqrt(p["k"] / p["m"]) < limit and warning.is_hidden()
    for _ in range(200):
        press_and_wait(page, root, slider, "ArrowRight")
        p = params(page, root)
        beyond = p["dt"] * math.sqrt(p["k"] / p["m"]) >= limit
        assert warning.is_visible() == beyond, p
        if beyond:
            break
    assert warning.is_visible() and "stability limit" in warning.inner_text()
    assert root.get_attribute("data-stable") == "false"
    assert "never" in field(root, "settle-sim").inner_text()
    press_and_wait(page, root, slider, "ArrowLeft")
    p = params(page, root)
    assert p["dt"] * math.sqrt(p["k"] / p["m"]) < limit
    assert warning.is_hidden() and root.get_attribute("data-stable") == "true"
    assert float(field(root, "limit").get_attribute("data-value")) == pytest.approx(
        limit, rel=1e-12
    )


def test_desired_velocity_moves_the_resting_point_readout(lab):
    page, _ = lab
    root = page.locator("div.pdlab").first
    slider = root.get_by_role("slider", name="Desired velocity v_d")
    slider.focus()
    rests = []
    for key in ["ArrowRight"] * 4 + ["ArrowLeft"] * 9:
        press_and_wait(page, root, slider, key)
        p = params(page, root)
        shown = float(field(root, "rest").get_attribute("data-value"))
        assert shown == pytest.approx(
            pdlib.steady_state(p["m"], p["k"], p["b"], p["x_d"], p["v_d"]), rel=1e-12, abs=1e-15
        )
        assert shown == pytest.approx(p["x_d"] + p["b"] * p["v_d"] / p["k"], rel=1e-12, abs=1e-15)
        rests.append(shown)
    assert len(set(rests)) >= 5  # it moved with v_d
    # the widget's own settling readouts are pdlib's
    p = params(page, root)
    rest = pdlib.steady_state(p["m"], p["k"], p["b"], p["x_d"], p["v_d"])
    common = dict(eps=p["eps"], x0=p["x0"], v0=p["v0"], m=p["m"], k=p["k"], b=p["b"], x_d=rest)
    exact = time_to_within(**common)
    sim = steps_to_settle(**common, dt=p["dt"], method=p["method"]) * p["dt"]
    assert float(field(root, "settle-exact").get_attribute("data-value")) == pytest.approx(
        exact, rel=1e-9
    )
    assert float(field(root, "settle-sim").get_attribute("data-value")) == pytest.approx(
        sim, rel=1e-12
    )


def test_pause_and_resume_the_animation(lab):
    page, _ = lab
    root = page.locator("div.pdlab").first
    root.scroll_into_view_if_needed()  # the animation runs while the lab is on screen
    clock = root.locator(".pdlab-clock")
    root.get_by_role(
        "button", name="Restart"
    ).click()  # from t = 0: the run lasts longer than the test
    button = root.get_by_role("button", name="Pause the animation")
    page.wait_for_timeout(400)
    first = clock.inner_text()
    page.wait_for_timeout(400)
    assert clock.inner_text() != first, "the animation does not run"
    button.click()
    resume = root.get_by_role("button", name="Resume the animation")
    assert resume.inner_text() == "Resume"
    stopped = clock.inner_text()
    page.wait_for_timeout(500)
    assert clock.inner_text() == stopped, "the animation did not pause"
    resume.click()
    assert root.get_by_role("button", name="Pause the animation").inner_text() == "Pause"
    page.wait_for_timeout(500)
    assert clock.inner_text() != stopped, "the animation did not resume"
    summary = root.locator(".pdlab-summary")
    canvas = root.locator("canvas")
    assert canvas.get_attribute("role") == "img" and canvas.get_attribute("aria-label")
    assert canvas.get_attribute("aria-describedby") == summary.get_attribute("id")
    assert summary.get_attribute("aria-live") == "polite" and len(summary.inner_text()) > 40


NAME = """el => {
    if (el.getAttribute('aria-label')) return el.getAttribute('aria-label');
    if (el.labels && el.labels.length) return [...el.labels].map(l => l.textContent).join(' ');
    return el.textContent;
}"""


def test_every_control_is_labelled_and_focusable(lab):
    page, _ = lab
    root = page.locator("div.pdlab").first
    controls = root.locator("input, select, button")
    assert controls.count() >= 14
    for i in range(controls.count()):
        control = controls.nth(i)
        if not control.is_visible():
            continue
        name = control.evaluate(NAME).strip()
        assert len(name) >= 4, control.evaluate("el => el.outerHTML")
        control.focus()
        assert control.evaluate("el => document.activeElement === el"), name
    for label in (
        "Mass m",
        "Stiffness k",
        "Damping b",
        "Initial position x0",
        "Initial velocity v0",
        "Target x_d",
        "Desired velocity v_d",
        "Band half-width ε",
        "Time step Δt",
    ):
        assert root.get_by_role("slider", name=label).count() == 1, label
    assert root.get_by_role("combobox", name="Integrator").count() == 1
    assert root.get_by_role("button", name="Pause the animation").count() == 1
    for svg in root.locator("svg.pdlab-svg").all():
        assert svg.get_attribute("role") == "img" and len(svg.get_attribute("aria-label")) > 30
    # Tab moves through the controls in order
    first = root.locator("input").first
    first.focus()
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.dataset.param") == "k"


@pytest.mark.parametrize("scheme", ["light", "dark"])
def test_lab_loads_offline_without_errors_in_light_and_dark(open_page, scheme):
    page, log = open_page(LAB, color_scheme=scheme)
    page.wait_for_selector("div.pdlab.pdlab-ready")
    page.evaluate(f"document.documentElement.dataset.theme = '{scheme}'")
    page.wait_for_timeout(300)
    assert log.external == [], f"requests outside localhost: {log.external}"
    assert log.failed == [], f"failed requests: {log.failed}"
    assert log.console_errors == [], f"console errors: {log.console_errors}"
    colours = page.evaluate("""() => {
        const lab = document.querySelector('div.pdlab');
        const css = getComputedStyle(document.documentElement);
        return {text: getComputedStyle(lab.querySelector('dd')).color,
                base: css.getPropertyValue('--pst-color-text-base').trim(),
                path: getComputedStyle(lab.querySelector('path.pdlab-path-x')).stroke,
                primary: css.getPropertyValue('--pst-color-primary').trim(),
                background: getComputedStyle(lab).backgroundColor};
    }""")
    assert colours["base"] and colours["primary"], "the theme's colour variables are missing"
    probe = page.evaluate(
        """c => { const d = document.createElement('div'); d.style.color = c;
        document.body.appendChild(d); const out = getComputedStyle(d).color; d.remove();
        return out; }""",
        colours["base"],
    )
    assert colours["text"] == probe, colours
    lum = [
        int(v)
        for v in colours["background"]
        .replace("rgba(", "")
        .replace("rgb(", "")
        .rstrip(")")
        .split(",")[:3]
    ]
    assert (sum(lum) / 3 > 128) == (scheme == "light"), colours
    from built_site import SCREENSHOTS

    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.locator("div.pdlab").first.screenshot(path=str(SCREENSHOTS / f"pd_lab-{scheme}.png"))


def test_lab_fits_a_phone_without_sideways_scrolling(open_page):
    page, log = open_page(LAB, width=390)
    page.wait_for_selector("div.pdlab.pdlab-ready")
    page.wait_for_timeout(300)
    found = page.evaluate("""() => {
        const width = document.documentElement.clientWidth;
        const out = [...document.querySelectorAll('div.pdlab *')]
            .filter(el => el.getBoundingClientRect().right > width + 1)
            .map(el => el.tagName + '.' + el.className);
        return {scroll: document.documentElement.scrollWidth, width, out: out.slice(0, 5)};
    }""")
    assert found["scroll"] <= found["width"] and found["out"] == [], found
    assert log.console_errors == []


PRESETS = ["full", "regimes", "desired-velocity", "stability", "tracking", "smoothdamp"]


def test_many_labs_of_every_preset_on_one_page(lab):
    page, log = lab
    on_page = page.locator("div.pdlab.pdlab-ready").count()
    # the script loaded a second time changes nothing: one copy numbers every lab
    page_js = "document.querySelector('script[src*=\"pdlab/page.js\"]').src"
    page.add_script_tag(url=page.evaluate(page_js))
    page.evaluate(
        """presets => {
        const host = document.querySelector('article');
        for (const p of presets) for (const c of ['', ' data-compact'])
            host.insertAdjacentHTML('beforeend',
                `<div class="pdlab" data-preset="${p}"${c}></div>`);
        window.pdlab.init();
    }""",
        PRESETS,
    )
    labs = page.locator("div.pdlab.pdlab-ready")
    assert labs.count() == on_page + 2 * len(PRESETS)
    clash = page.evaluate("""() => {
        const ids = [...document.querySelectorAll('[id]')].map(e => e.id);
        const dup = ids.filter((id, i) => ids.indexOf(id) !== i);
        const orphan = [...document.querySelectorAll('div.pdlab label')].filter(l =>
            !l.closest('div.pdlab').contains(document.getElementById(l.htmlFor)));
        return {dup, orphan: orphan.length};
    }""")
    assert clash == {"dup": [], "orphan": 0}
    counts = {}
    for i in range(on_page, labs.count()):
        lab_el = labs.nth(i)
        key = (
            lab_el.get_attribute("data-preset"),
            lab_el.get_attribute("data-compact") is not None,
        )
        counts[key] = lab_el.locator("input, select").count()
        assert lab_el.locator("path.pdlab-path-x").count() == 1
        assert lab_el.locator("path.pdlab-path-phase").count() == 1
    for preset in PRESETS:
        assert counts[(preset, True)] < counts[(preset, False)], preset
    # driving one lab leaves the others alone
    second, third = labs.nth(on_page), labs.nth(on_page + 1)
    before = third.locator("path.pdlab-path-x").get_attribute("d")
    slider = second.locator("input[type=range]").first
    slider.focus()
    press_and_wait(page, second, slider, "ArrowRight")
    assert third.locator("path.pdlab-path-x").get_attribute("d") == before
    # the keyframed lab simulates pdlib's run with the target stepping between its keyframes
    tracking = page.locator("div.pdlab[data-preset='tracking']").first
    p = params(page, tracking)
    keys = page.evaluate("window.pdlab.KEYFRAMES")
    sim = tracking.evaluate(
        "el => ({x: Array.from(el.pdlab.sim.x), v: Array.from(el.pdlab.sim.v)})"
    )
    ref, index = keyframed_reference(p, keys, len(sim["x"]) - 1)
    assert relative_error(sim["x"], ref.x) <= TOL and relative_error(sim["v"], ref.v) <= TOL
    assert len(set(index)) == len(keys)
    # data-* attributes set a lab's starting values
    page.evaluate("""() => {
        document.querySelector('article').insertAdjacentHTML('beforeend',
            '<div class="pdlab" id="custom" data-preset="stability" '
            + 'data-method="explicit_euler" data-k="9" data-b="0.6">');
        window.pdlab.init();
    }""")
    custom = page.locator("#custom")
    p = params(page, custom)
    assert (p["method"], p["k"], p["b"]) == ("explicit_euler", 9, 0.6)
    assert custom.get_by_role("combobox", name="Integrator").input_value() == "explicit_euler"
    assert log.console_errors == []


def test_full_lab_switches_to_a_keyframed_target(lab):
    page, log = lab
    root = page.locator("div.pdlab").first
    hold = root.get_by_role("slider", name="Time per keyframe")
    assert hold.is_hidden() and root.get_by_role("slider", name="Target x_d").is_visible()
    target_d = root.locator("path.pdlab-target").get_attribute("d")
    root.get_by_role("combobox", name="Target").select_option("keyframes")
    page.wait_for_function(
        "root => JSON.parse(root.dataset.params).target === 'keyframes'", arg=root.element_handle()
    )
    assert hold.is_visible() and root.get_by_role("slider", name="Target x_d").is_hidden()
    keys = page.evaluate("window.pdlab.KEYFRAMES")
    p = params(page, root)
    new_d = root.locator("path.pdlab-target").get_attribute("d")
    assert new_d != target_d and new_d.count("L") == 2 * len(keys) - 1  # one level per keyframe
    rest = float(field(root, "rest").get_attribute("data-value"))
    assert rest == pytest.approx(
        pdlib.steady_state(p["m"], p["k"], p["b"], keys[-1], p["v_d"]), abs=1e-15
    )
    assert "after the last keyframe" in field(root, "settle-exact").inner_text()
    hold.focus()
    press_and_wait(page, root, hold, "ArrowLeft")
    p = params(page, root)
    sim = root.evaluate("el => Array.from(el.pdlab.sim.x)")
    ref, _ = keyframed_reference(p, keys, len(sim) - 1)
    assert relative_error(sim, ref.x) <= TOL
    assert log.console_errors == []


def test_smoothdamp_mode_runs_pdlib_engines_against_the_exact_critically_damped_motion(lab):
    from pdlib import engines

    page, log = lab
    root = page.locator("div.pdlab[data-preset='smoothdamp']")
    assert root.count() == 1
    slider = root.get_by_role("slider", name=re.compile("Smooth time"))
    path = root.locator("path.pdlab-path-x")

    def check(guard=True):
        p = params(page, root)
        omega = 2.0 / p["smooth_time"]
        assert (p["m"], p["k"], p["b"]) == pytest.approx((1.0, omega**2, 2.0 * omega), rel=1e-15)
        sim = root.evaluate(
            "el => ({x: Array.from(el.pdlab.sim.x), v: Array.from(el.pdlab.sim.v),"
            " snaps: el.pdlab.sim.snaps})"
        )
        frames = len(sim["x"]) - 1
        x, v = engines.smooth_damp_run(
            p["x0"], p["v0"], np.full(frames, p["x_d"]), p["smooth_time"], p["dt"], guard=guard
        )
        assert relative_error(sim["x"], x) <= TOL and relative_error(sim["v"], v) <= TOL
        # the exact curve: e(t) = (e0 + (v0 + omega e0) t) exp(-omega t), written out here
        ex = root.evaluate("el => ({t: el.pdlab.exact.t, x: el.pdlab.exact.x})")
        t, e0 = np.asarray(ex["t"]), p["x0"] - p["x_d"]
        closed = p["x_d"] + (e0 + (p["v0"] + omega * e0) * t) * np.exp(-omega * t)
        assert relative_error(ex["x"], closed) <= TOL
        exact = time_to_within(p["eps"], p["x0"], p["v0"], 1.0, omega**2, 2.0 * omega, p["x_d"])
        assert float(field(root, "settle-exact").get_attribute("data-value")) == pytest.approx(
            exact, rel=1e-9
        )
        snaps = engines.guard_frames(x, v, p["x_d"], p["smooth_time"], p["dt"]) if guard else []
        assert sim["snaps"] == snaps
        return p, sim

    p, sim = check()
    assert sim["snaps"] == [] and "did not act" in field(root, "guard").inner_text()
    before = path.get_attribute("d")
    slider.focus()
    press_and_wait(page, root, slider, "ArrowRight")
    assert path.get_attribute("d") != before
    assert params(page, root)["smooth_time"] > p["smooth_time"]
    check()
    # thrown at the target faster than omega times the distance: the guard snaps it onto it
    throw = root.get_by_role("slider", name=re.compile("Initial velocity"))
    throw.focus()
    press_and_wait(page, root, throw, "Home")
    p, sim = check()
    assert p["v0"] < -2.0 / p["smooth_time"] * (p["x0"] - p["x_d"]) and sim["snaps"]
    assert "snapped onto the target" in field(root, "guard").inner_text()
    assert min(sim["x"]) >= p["x_d"]  # never past it
    # without the guard the same throw crosses the target, as the exact motion does
    root.get_by_role("combobox", name="Overshoot guard").select_option("off")
    page.wait_for_function(
        "root => JSON.parse(root.dataset.params).guard === 'off'", arg=root.element_handle()
    )
    p, sim = check(guard=False)
    assert min(sim["x"]) < p["x_d"] and "off" in field(root, "guard").inner_text()
    assert log.console_errors == []


# ---- every page with a lab: the lab page and the labs embedded in the chapters ---------------

EMBEDDED = {
    "lab/pd_lab": ("full", "Damping b"),
    "chapters/01_spring_mass": ("regimes", "Damping b"),
    "chapters/05_misconception_desired_velocity": ("desired-velocity", "Desired velocity v_d"),
    "chapters/06_discrete_simulation": ("stability", "Time step"),
    "chapters/07_tracking": ("tracking", "Time per keyframe"),
    "chapters/10_engine_springs": ("smoothdamp", "Smooth time"),
}


@pytest.mark.parametrize("page_name", list(EMBEDDED))
def test_each_chapter_lab_runs_and_answers_its_main_control(open_page, page_name):
    preset, control = EMBEDDED[page_name]
    page, log = open_page(f"{page_name}.html")
    root = page.locator(f"div.pdlab[data-preset='{preset}']")
    assert root.count() == 1, f"no {preset} lab on {page_name}"
    slider = root.get_by_role("slider", name=re.compile(re.escape(control)))
    assert slider.count() == 1, f"the {preset} lab has no slider named {control!r}"
    path = root.locator("path.pdlab-path-x")
    before = path.get_attribute("d")
    assert before and len(before) > 20, "the lab drew no x(t)"
    slider.focus()
    press_and_wait(page, root, slider, "ArrowRight")
    assert path.get_attribute("d") != before, f"x(t) did not change with {control!r}"
    assert log.external == [] and log.console_errors == []
