"""The in-page lab's data from pdlib: its constants, and golden cases for its numeric core.

``_static/pdlab/core.js`` ports pdlib's steps, closed forms, stability limits and settling times.
The constants it shares with pdlib are not copied by hand: this module reads them from pdlib and
writes ``_static/pdlab/constants.js`` (generated, not committed). The golden cases are pdlib's
answers on every method, regimes on both sides of critical damping, steps just inside each
stability limit, targets that move from step to step and non-zero desired velocities; node's test
runner checks the core against them (``tests/js/``).

As a Sphinx extension (``_config.yml``), it writes the constants when the build starts and puts
the lab's three scripts in every page in the order they need: constants, core, page.

From the command line (``make test-js``)::

    python _ext/lab_data.py constants _static/pdlab/constants.js
    python _ext/lab_data.py goldens _build/js/goldens.json
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

#: The lab's scripts under the book's ``_static/``, in the order a page must load them.
SCRIPTS = ("pdlab/constants.js", "pdlab/core.js", "pdlab/page.js")
#: Where the generated constants go, relative to the book's root.
CONSTANTS_PATH = Path("_static") / "pdlab" / "constants.js"
#: Damping ratios of the golden cases: none, light, both sides of critical, heavy.
ZETAS = [0.0, 0.3, 1.0 - 1e-6, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 1.0 + 1e-6, 2.5, 60.0]


def constants() -> dict:
    """pdlib's values that the lab's core needs, by the names ``core.js`` reads."""
    from pdlib import engines, model, settling, stability, steps

    return {
        "METHODS": list(steps.METHODS),
        "CRITICAL_RTOL": model.CRITICAL_RTOL,
        "RADIUS_TOL": stability.RADIUS_TOL,
        "TINY": float(np.finfo(float).tiny),
        "DBL_EPSILON": float(np.finfo(float).eps),
        "SETTLE_CHUNK": settling._CHUNK,
        "SETTLE_MARGIN": settling._MARGIN,
        "MAX_DOUBLINGS": settling._MAX_DOUBLINGS,
        "MAX_STEPS": inspect.signature(settling.steps_to_settle).parameters["max_steps"].default,
        "MIN_SMOOTH_TIME": engines.MIN_SMOOTH_TIME,
        "RATIONAL_COEFFICIENTS": list(engines.RATIONAL_COEFFICIENTS),
        "DECAYS": list(engines.DECAYS),
    }


def constants_js() -> str:
    """The text of ``constants.js``: a script for the page, a CommonJS module for node."""
    body = json.dumps(constants(), indent=2)
    return (
        "/* Generated from pdlib by _ext/lab_data.py when the book is built (and by\n"
        " * make test-js): do not edit; change pdlib instead. */\n"
        "(function (root, constants) {\n"
        '  "use strict";\n'
        '  if (typeof module === "object" && module.exports) module.exports = constants;\n'
        "  else root.pdlabConstants = constants;\n"
        '})(typeof globalThis !== "undefined" ? globalThis : this, ' + body + ");\n"
    )


def write_if_changed(path, text: str) -> Path:
    """Write ``text`` to ``path`` unless it holds exactly that already (keeps its time stamp)."""
    path = Path(path)
    if not (path.is_file() and path.read_text() == text):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return path


def _b_for(zeta, m, k):
    return 2.0 * zeta * math.sqrt(k * m)


def _encode(value):
    """JSON has no infinity or NaN: they travel as the strings JavaScript prints for them."""
    if isinstance(value, dict):
        return {key: _encode(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_encode(item) for item in value]
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        return value
    if isinstance(value, np.integer):
        return int(value)
    return value


def simulate_cases() -> list[dict]:
    """Arguments of ``simulate`` covering every method and regime, near-critical damping on both
    sides, steps just below each stability limit, array targets and desired velocities."""
    import pdlib
    from pdlib.stability import is_stable, stability_limit

    rng = np.random.default_rng(7)
    cases = []
    for method in pdlib.METHODS:
        for zeta in ZETAS:
            for m, k in ((1.0, 4.0), (0.3, 50.0)):
                b = _b_for(zeta, m, k)
                stable = bool(is_stable(method, m, k, b, 0.01))  # an unstable run: a few steps
                cases.append(dict(m=m, k=k, b=b, x0=1.0, v0=-0.7, dt=0.01,
                                  steps=400 if stable else 30, method=method, x_d=0.25, v_d=0.0))
        # no spring: a damper alone, and a free particle
        cases.append(dict(m=2.0, k=0.0, b=1.5, x0=0.5, v0=2.0, dt=0.05, steps=200, method=method,
                          x_d=0.0, v_d=0.3))
        cases.append(dict(m=1.0, k=0.0, b=0.0, x0=0.5, v0=-1.0, dt=0.1, steps=50, method=method))
        # on both sides of the stability limit
        for zeta in (0.0, 0.2, 1.0, 3.0):
            limit = stability_limit(method, zeta)
            m, k = 1.0, 9.0
            for factor in (0.999, 1.001):
                hw = factor * limit if np.isfinite(limit) else 2.0 * factor
                if hw > 0:
                    cases.append(dict(m=m, k=k, b=_b_for(zeta, m, k), x0=-0.4, v0=1.0,
                                      dt=hw / math.sqrt(k / m), steps=300 if factor < 1 else 60,
                                      method=method, x_d=0.1, v_d=0.5))
        # piecewise-constant targets (entry n held during step n), a moving desired velocity
        steps = 240
        keys = np.repeat(rng.uniform(-1.0, 1.0, 6), steps // 6)
        cases.append(dict(m=1.0, k=16.0, b=8.0, x0=0.0, v0=0.0, dt=0.02, steps=steps,
                          method=method, x_d=keys.tolist(), v_d=0.0))
        cases.append(dict(m=0.5, k=10.0, b=1.0, x0=0.2, v0=0.0, dt=0.03, steps=steps,
                          method=method, x_d=keys.tolist(),
                          v_d=rng.uniform(-1.0, 1.0, steps).tolist()))
        cases.append(dict(m=1.0, k=4.0, b=4.0, x0=1.0, v0=0.0, dt=0.05, steps=100, method=method,
                          x_d=[0.3], v_d=[-0.5]))
        # a few steps of an unstable run: still the same numbers while they grow
        cases.append(dict(m=1.0, k=100.0, b=0.0, x0=1.0, v0=0.0, dt=0.25, steps=40,
                          method=method))
    return cases


def _simulate_golden(case):
    import pdlib

    args = dict(case)
    x_d, v_d = np.asarray(args.pop("x_d", 0.0)), np.asarray(args.pop("v_d", 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the unstable cases are meant to be
        run = pdlib.simulate(**args, x_d=x_d, v_d=v_d)
    return {"args": case, "t": run.t, "x": run.x, "v": run.v}


def _limit_goldens():
    import pdlib
    from pdlib.stability import stability_limit

    zetas = ZETAS + [0.05, 0.7, 0.999, 1.001, 10.0, 1e3]
    return [{"method": method, "zeta": zeta, "limit": float(stability_limit(method, zeta))}
            for method in pdlib.METHODS for zeta in zetas]


def _settling_goldens():
    import pdlib
    from pdlib.settling import steps_to_settle, time_to_within
    from pdlib.stability import stability_limit

    out = []
    for zeta in (0.1, 0.5, 1.0 - 1e-7, 1.0, 1.0 + 1e-7, 3.0):
        for method in pdlib.METHODS:
            for x0, v0, v_d in ((1.0, 0.0, 0.0), (-0.5, 3.0, 0.4), (0.3, -2.0, -0.2)):
                m, k = 1.3, 7.0
                b = _b_for(zeta, m, k)
                omega = math.sqrt(k / m)
                limit = stability_limit(method, zeta)
                near = [0.9 * limit / omega, 1.001 * limit / omega] if np.isfinite(limit) else [0.5]
                for dt in [0.01, 0.1] + near:
                    rest = pdlib.steady_state(m, k, b, 0.2, v_d)
                    common = dict(eps=0.02, x0=x0, v0=v0, m=m, k=k, b=b)
                    out.append({
                        "args": dict(common, dt=dt, method=method, x_d=0.2, v_d=v_d),
                        "steps": steps_to_settle(**common, dt=dt, method=method, x_d=rest),
                        "exact": time_to_within(**common, x_d=rest),
                    })
    return out


def _special_goldens():
    """Exact settling with no damper, with no spring, and inside the band from the start."""
    from pdlib.settling import time_to_within

    cases = [dict(eps=0.01, x0=1.0, v0=0.0, m=1.0, k=4.0, b=0.0),
             dict(eps=0.01, x0=1.0, v0=0.5, m=2.0, k=0.0, b=3.0),
             dict(eps=0.5, x0=1.0, v0=0.0, m=1.0, k=0.0, b=2.0),
             dict(eps=0.5, x0=0.1, v0=0.0, m=1.0, k=4.0, b=1.0)]
    return [{"args": c, "exact": time_to_within(**c)} for c in cases]


def _response_goldens():
    """The closed form at single times, on every regime and with a desired velocity."""
    from pdlib.analytic import response

    out = []
    for zeta in ZETAS:
        m, k = 0.7, 5.0
        for t in (0.0, 1e-4, 0.37, 3.0, 40.0):
            args = dict(t=t, x0=0.6, v0=-1.1, m=m, k=k, b=_b_for(zeta, m, k), x_d=-0.2, v_d=0.3)
            x, v = response(**args)
            out.append({"args": args, "x": float(x), "v": float(v)})
    return out


def _regime_goldens():
    import pdlib

    out = []
    for zeta in ZETAS:
        m, k = 1.7, 3.0
        b = _b_for(zeta, m, k)
        out.append({"m": m, "k": k, "b": b, "regime": pdlib.regime(m, k, b),
                    "zeta": float(pdlib.damping_ratio(m, k, b)),
                    "rest": float(pdlib.steady_state(m, k, b, 0.4, -0.25))})
    return out


#: Frame rates (Hz) of the SmoothDamp cases, and their smooth times (s), down to below the floor.
FRAME_RATES = (30, 60, 144)
SMOOTH_TIMES = (0.05, 0.3, 1.0, 2.5, 5e-5)


def smooth_damp_run_cases() -> list[dict]:
    """Arguments of ``smooth_damp_run``: several smooth times at 30, 60 and 144 Hz, from rest and
    thrown at the target (the guard fires), a speed limit that clamps, the exact decay and no
    guard, and targets that move (a ramp, a swing, keyframes)."""
    rng = np.random.default_rng(24)
    cases = []
    for hz in FRAME_RATES:
        dt = 1.0 / hz
        frames = int(1.5 * hz)
        for smooth_time in SMOOTH_TIMES:
            for v0 in (0.0, -12.0, 3.0):  # at rest, thrown at the target, moving away
                for decay, guard in (("rational", True), ("exact", True), ("rational", False)):
                    cases.append(dict(current=1.0, velocity=v0, targets=[0.0] * frames,
                                      smooth_time=smooth_time, dt=dt, decay=decay, guard=guard))
            for max_speed in (0.0, 0.4, 2.0):  # the clamp acts
                cases.append(dict(current=-2.0, velocity=0.5, targets=[1.5] * frames,
                                  smooth_time=smooth_time, dt=dt, max_speed=max_speed))
        times = np.arange(1, frames + 1) * dt
        for smooth_time in (0.1, 0.3):
            cases.append(dict(current=0.0, velocity=0.0, targets=(2.0 * times).tolist(),
                              smooth_time=smooth_time, dt=dt))
            cases.append(dict(current=0.0, velocity=0.0,
                              targets=np.sin(2.0 * np.pi * times).tolist(),
                              smooth_time=smooth_time, dt=dt, max_speed=5.0))
            keys = np.repeat(rng.uniform(-1.0, 1.0, 5), -(-frames // 5))[:frames]
            cases.append(dict(current=0.3, velocity=-1.0, targets=keys.tolist(),
                              smooth_time=smooth_time, dt=dt, guard=False))
    # on the target with a velocity (the guard's comparison at equality), and at rest on it
    for velocity in (3.0, -3.0, 0.0):
        cases.append(dict(current=0.5, velocity=velocity, targets=[0.5] * 20, smooth_time=0.3,
                          dt=1.0 / 60))
    # a frame far longer than the smooth time: the rational decay's large-step regime
    cases.append(dict(current=1.0, velocity=0.0, targets=[0.0] * 10, smooth_time=0.02, dt=0.5))
    return cases


def _smooth_damp_run_golden(case):
    from pdlib import engines

    args = dict(case)
    targets = args.pop("targets")
    x, v = engines.smooth_damp_run(args.pop("current"), args.pop("velocity"), targets,
                                   args.pop("smooth_time"), args.pop("dt"), **args)
    snaps = []
    if case.get("guard", True):
        snaps = engines.guard_frames(x, v, targets, case["smooth_time"], case["dt"],
                                     case.get("max_speed", np.inf),
                                     decay=case.get("decay", "rational"))
    free = dict(case, max_speed=np.inf)
    xf, _ = engines.smooth_damp_run(free.pop("current"), free.pop("velocity"),
                                    free.pop("targets"), free.pop("smooth_time"), free.pop("dt"),
                                    **free)
    return {"args": case, "x": x, "v": v, "snaps": snaps,
            "clamped": bool(np.any(xf != x))}


def _smooth_damp_goldens():
    """Single calls of ``smooth_damp``, elementwise over arrays, with and without a speed limit."""
    from pdlib import engines

    rng = np.random.default_rng(10)
    out = []
    for hz in FRAME_RATES:
        for smooth_time in SMOOTH_TIMES:
            for max_speed in (np.inf, 1.0):
                current = rng.uniform(-2.0, 2.0, 12)
                target = rng.uniform(-2.0, 2.0, 12)
                velocity = rng.uniform(-30.0, 30.0, 12)
                args = dict(current=current.tolist(), target=target.tolist(),
                            velocity=velocity.tolist(), smooth_time=smooth_time, dt=1.0 / hz,
                            max_speed=max_speed)
                x, v = engines.smooth_damp(current, target, velocity, smooth_time, 1.0 / hz,
                                           max_speed)
                out.append({"args": args, "x": x, "v": v})
                # one component alone, and an array target for a scalar particle
                x1, v1 = engines.smooth_damp(current[0], target, velocity[0], smooth_time,
                                             1.0 / hz, max_speed)
                out.append({"args": dict(args, current=float(current[0]),
                                         velocity=float(velocity[0])), "x": x1, "v": v1})
    return out


def _rational_goldens():
    from pdlib import engines

    xs = np.concatenate([[0.0], np.geomspace(1e-6, 1e3, 40)])
    return [{"x": float(x), "value": float(engines.rational_decay(x))} for x in xs]


def goldens() -> dict:
    """pdlib's answers for the lab's core to match, with the bound they are checked to."""
    return _encode({
        "tolerance": 1e-9,
        "constants": constants(),
        "simulate": [_simulate_golden(case) for case in simulate_cases()],
        "stability_limit": _limit_goldens(),
        "settling": _settling_goldens(),
        "special": _special_goldens(),
        "response": _response_goldens(),
        "regime": _regime_goldens(),
        "smooth_damp": _smooth_damp_goldens(),
        "smooth_damp_run": [_smooth_damp_run_golden(c) for c in smooth_damp_run_cases()],
        "rational_decay": _rational_goldens(),
    })


def _add_scripts(app, config):
    """Jupyter Book lists every script under _static/ in no fixed order: the lab's three are
    taken out of that list and added again in the order they depend on each other."""
    write_if_changed(Path(app.confdir) / CONSTANTS_PATH, constants_js())
    config.html_js_files = [entry for entry in config.html_js_files
                            if (entry[0] if isinstance(entry, tuple) else entry) not in SCRIPTS]
    for priority, script in enumerate(SCRIPTS, start=500):
        app.add_js_file(script, priority=priority)


def setup(app):
    app.connect("config-inited", _add_scripts)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("what", choices=["constants", "goldens"])
    parser.add_argument("output", type=Path)
    args = parser.parse_args(argv)
    if args.what == "constants":
        write_if_changed(args.output, constants_js())
    else:
        write_if_changed(args.output, json.dumps(goldens(), allow_nan=False) + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
