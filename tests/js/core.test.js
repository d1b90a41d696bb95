/* The lab's numeric core (_static/pdlab/core.js) against pdlib's golden cases.
 *
 * The cases are written by _ext/lab_data.py from pdlib (make test-js writes them to
 * _build/js/goldens.json, or to $PDLAB_GOLDENS): every method and regime, damping on both sides
 * of critical, steps on both sides of each stability limit, targets that move from step to step
 * and non-zero desired velocities. Run with node's own runner: node --test tests/js/
 */
"use strict";

const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");

const ROOT = path.resolve(__dirname, "..", "..");
const GOLDENS = process.env.PDLAB_GOLDENS || path.join(ROOT, "_build", "js", "goldens.json");
const core = require(path.join(ROOT, "_static", "pdlab", "core.js"));
const constants = require(path.join(ROOT, "_static", "pdlab", "constants.js"));

function decode(value) { // the writer sends infinities and NaN as strings
  if (value === "Infinity") return Infinity;
  if (value === "-Infinity") return -Infinity;
  if (value === "NaN") return NaN;
  if (Array.isArray(value)) return value.map(decode);
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, decode(v)]));
  }
  return value;
}

function load() {
  if (!fs.existsSync(GOLDENS)) {
    throw new Error(`no golden cases at ${GOLDENS}: run make test-js (it writes them from pdlib)`);
  }
  return decode(JSON.parse(fs.readFileSync(GOLDENS, "utf8")));
}

const G = load();
const TOL = G.tolerance;

/* max |ours - theirs| / (1 + max |theirs|), as the browser test measured it */
function relativeError(ours, theirs) {
  assert.equal(ours.length, theirs.length);
  let diff = 0, scale = 0;
  for (let i = 0; i < theirs.length; i++) {
    const d = Math.abs(ours[i] - theirs[i]);
    diff = Number.isNaN(d) ? Infinity : Math.max(diff, d);
    scale = Math.max(scale, Math.abs(theirs[i]));
  }
  return diff / (1 + scale);
}

function label(args) {
  const { x_d, v_d, ...rest } = args;
  const moving = Array.isArray(x_d) || Array.isArray(v_d) ? " (moving target)" : "";
  return JSON.stringify(rest) + moving;
}

test("the constants the core runs on are pdlib's, as the goldens were written", () => {
  assert.deepEqual(constants, G.constants);
  assert.deepEqual(core.METHODS, G.constants.METHODS);
});

test("simulate equals pdlib.simulate on every method and regime to 1e-9", () => {
  assert.ok(G.simulate.length > 100);
  const methods = new Set(G.simulate.map(c => c.args.method));
  assert.deepEqual([...methods].sort(), [...G.constants.METHODS].sort());
  let worst = 0;
  for (const c of G.simulate) {
    const got = core.simulate(c.args);
    assert.equal(got.t.length, c.args.steps + 1, label(c.args));
    got.t.forEach((t, i) => assert.ok(Math.abs(t - c.t[i]) <= 1e-15 * Math.abs(c.t[i]),
                                      `${label(c.args)}: t[${i}] = ${t}, pdlib ${c.t[i]}`));
    const ex = relativeError(got.x, c.x), ev = relativeError(got.v, c.v);
    assert.ok(ex <= TOL && ev <= TOL, `${label(c.args)}: x error ${ex}, v error ${ev}`);
    worst = Math.max(worst, ex, ev);
  }
  test.diagnostic?.(`worst relative difference ${worst}`);
});

test("stability limits equal pdlib.stability.stability_limit", () => {
  for (const c of G.stability_limit) {
    const got = core.stabilityLimit(c.method, c.zeta);
    if (c.limit === Infinity) assert.equal(got, Infinity, `${c.method} at zeta ${c.zeta}`);
    else assert.ok(Math.abs(got - c.limit) <= 1e-12 * c.limit, `${c.method} at zeta ${c.zeta}: ${got} vs ${c.limit}`);
  }
});

test("settling steps and exact settling times equal pdlib.settling", () => {
  let unstable = 0;
  for (const c of G.settling) {
    const { dt, method, ...exactArgs } = c.args;
    const steps = core.stepsToSettle(c.args), seconds = core.settlingTime(c.args);
    const exact = core.timeToWithin(exactArgs);
    assert.equal(steps, c.steps, label(c.args));
    if (c.steps === Infinity) {
      unstable += 1;
      assert.equal(seconds, Infinity, label(c.args));
    } else {
      assert.ok(Math.abs(seconds - c.steps * dt) <= 1e-15 * c.steps * dt, label(c.args));
    }
    assert.ok(Math.abs(exact - c.exact) <= 1e-9 * (1 + c.exact), `${label(c.args)}: ${exact} vs ${c.exact}`);
    if (method === "exact") { // exact samples: inside the band from the first one after T on
      assert.ok(seconds <= c.exact + dt * (1 + 1e-12), label(c.args));
    }
  }
  assert.ok(unstable > 0, "no case beyond a stability limit");
});

test("exact settling with no damper, no spring, or inside the band from the start", () => {
  for (const c of G.special) {
    const got = core.timeToWithin(c.args);
    if (c.exact === Infinity) assert.equal(got, Infinity, label(c.args));
    else assert.ok(Math.abs(got - c.exact) <= 1e-9 * (1 + c.exact), `${label(c.args)}: ${got} vs ${c.exact}`);
  }
});

test("the closed-form response equals pdlib.analytic.response", () => {
  for (const c of G.response) {
    const got = core.response(c.args);
    assert.ok(Math.abs(got.x - c.x) <= TOL * (1 + Math.abs(c.x)), `${label(c.args)}: x ${got.x} vs ${c.x}`);
    assert.ok(Math.abs(got.v - c.v) <= TOL * (1 + Math.abs(c.v)), `${label(c.args)}: v ${got.v} vs ${c.v}`);
  }
});

test("regime, damping ratio and resting point equal pdlib's", () => {
  const seen = new Set();
  for (const c of G.regime) {
    assert.equal(core.regime(c.m, c.k, c.b), c.regime, `b = ${c.b}`);
    seen.add(c.regime);
    assert.ok(Math.abs(core.dampingRatio(c.m, c.k, c.b) - c.zeta) <= 1e-12 * (1 + c.zeta));
    assert.ok(Math.abs(core.restingPoint(c.m, c.k, c.b, 0.4, -0.25) - c.rest) <= 1e-12 * (1 + Math.abs(c.rest)));
  }
  assert.deepEqual([...seen].sort(), ["critical", "overdamped", "underdamped"]);
});

/* the argument names of pdlib.engines.smooth_damp_run, as the core's smoothDampRun takes them */
function runArgs(args) {
  return { ...args, max_speed: args.max_speed === undefined ? Infinity : args.max_speed };
}

test("the rational decay equals pdlib.engines.rational_decay", () => {
  for (const c of G.rational_decay) {
    const got = core.rationalDecay(c.x);
    assert.ok(Math.abs(got - c.value) <= 1e-15 * c.value, `x = ${c.x}: ${got} vs ${c.value}`);
  }
  assert.equal(core.MIN_SMOOTH_TIME, G.constants.MIN_SMOOTH_TIME);
});

test("smoothDamp equals pdlib.engines.smooth_damp elementwise, with and without a speed limit", () => {
  let arrays = 0;
  for (const c of G.smooth_damp) {
    const got = core.smoothDamp(c.args);
    const x = Array.isArray(c.x) ? c.x : [c.x], v = Array.isArray(c.v) ? c.v : [c.v];
    const gx = Array.isArray(got.x) ? got.x : [got.x], gv = Array.isArray(got.v) ? got.v : [got.v];
    if (x.length > 1) arrays += 1;
    const ex = relativeError(gx, x), ev = relativeError(gv, v);
    assert.ok(ex <= TOL && ev <= TOL, `${JSON.stringify(c.args)}: x error ${ex}, v error ${ev}`);
  }
  assert.ok(arrays >= 10, "too few array cases");
});

test("smoothDampRun equals pdlib.engines.smooth_damp_run at 30, 60 and 144 Hz to 1e-9", () => {
  const rates = new Set(), smoothTimes = new Set();
  let snapped = 0, clamped = 0, moving = 0, exact = 0, unguarded = 0, worst = 0;
  for (const c of G.smooth_damp_run) {
    const got = core.smoothDampRun(runArgs(c.args));
    const name = `${label({ ...c.args, targets: undefined })} (${c.args.targets.length} frames)`;
    assert.equal(got.x.length, c.args.targets.length + 1, name);
    got.t.forEach((t, i) => assert.ok(Math.abs(t - i * c.args.dt) <= 1e-15 * t, name));
    const ex = relativeError(got.x, c.x), ev = relativeError(got.v, c.v);
    assert.ok(ex <= TOL && ev <= TOL, `${name}: x error ${ex}, v error ${ev}`);
    worst = Math.max(worst, ex, ev);
    assert.deepEqual(got.snaps, c.snaps, `${name}: the frames at which the guard acted`);
    for (const n of got.snaps) { // a snap puts the particle on that frame's target at rest
      assert.equal(got.x[n], c.args.targets[n - 1], name);
      assert.equal(got.v[n], 0, name);
    }
    rates.add(Math.round(1 / c.args.dt));
    smoothTimes.add(c.args.smooth_time);
    snapped += c.snaps.length > 0;
    clamped += c.clamped;
    moving += new Set(c.args.targets).size > 1;
    exact += c.args.decay === "exact";
    unguarded += c.args.guard === false;
  }
  for (const hz of [30, 60, 144]) assert.ok(rates.has(hz), `no run at ${hz} Hz`);
  assert.ok(smoothTimes.size >= 4, "too few smooth times");
  assert.ok([...smoothTimes].some(s => s < G.constants.MIN_SMOOTH_TIME), "no smooth time below the floor");
  for (const [what, count] of Object.entries({ snapped, clamped, moving, exact, unguarded })) {
    assert.ok(count >= 5, `only ${count} runs with ${what}`);
  }
  test.diagnostic?.(`worst relative difference ${worst}`);
});

test("with the exact decay and no guard, SmoothDamp is the exact critically damped step", () => {
  // m = 1, k = omega^2, b = 2 omega: the core's exact map of the PD particle, a separate code path
  for (const hz of [30, 60, 144]) {
    const dt = 1 / hz, smooth_time = 0.3, omega = 2 / smooth_time, steps = 2 * hz;
    const sd = core.smoothDampRun({ current: 1, velocity: -4, targets: new Array(steps).fill(0.25),
                                    smooth_time, dt, decay: "exact", guard: false });
    const pd = core.simulate({ m: 1, k: omega * omega, b: 2 * omega, x0: 1, v0: -4, dt, steps,
                               method: "exact", x_d: 0.25 });
    assert.ok(relativeError(sd.x, pd.x) <= 1e-12 && relativeError(sd.v, pd.v) <= 1e-12, `${hz} Hz`);
  }
});

const BAD = [
  ["simulate", { m: -1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 10 }, "m must be > 0, got -1"],
  ["simulate", { m: 1, k: -2, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 10 }, "k must be >= 0, got -2"],
  ["simulate", { m: 1, k: 1, b: -0.5, x0: 0, v0: 0, dt: 0.1, steps: 10 }, "b must be >= 0, got -0.5"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0, steps: 10 }, "dt must be > 0, got 0"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 2.5 }, "steps must be an integer >= 1, got 2.5"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 0 }, "steps must be >= 1, got 0"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 10, method: "euler" },
   "method must be one of explicit_euler, semi_implicit_euler, rk4, stable_pd, exact; got 'euler'"],
  ["simulate", { m: 1, k: 1, b: 1, x0: "1", v0: 0, dt: 0.1, steps: 10 }, "x0 must be a real number, got '1'"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: NaN, dt: 0.1, steps: 10 },
   "v0 must be finite (no NaN or infinity), got NaN"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 10, x_d: [1, 2, 3] },
   "x_d must be a number or an array with one entry per step (length 1 or steps=10); got length 3"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, steps: 2, v_d: [0, Infinity] },
   "v_d must be finite (no NaN or infinity), got an array containing Infinity at index 1"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1, step: 10 }, "unknown argument 'step'"],
  ["simulate", { m: 1, k: 1, b: 1, x0: 0, v0: 0, dt: 0.1 }, "steps is required"],
  ["stabilityLimit", ["rk4", -1], "zeta must be >= 0, got -1"],
  ["stabilityLimit", ["midpoint", 0.5], "method must be one of"],
  ["stepsToSettle", { eps: 0.01, x0: 1, v0: 0, m: 1, k: 1, b: 0, dt: 0.1 }, "b must be > 0, got 0"],
  ["timeToWithin", { eps: 0, x0: 1, v0: 0, m: 1, k: 1, b: 1 }, "eps must be > 0, got 0"],
  ["timeToWithin", { eps: 0.1, x0: 1, v0: 0, m: 1, k: 0, b: 1, v_d: 1 }, "k must be > 0 when b * v_d != 0"],
  ["rationalDecay", [-0.5], "x must be >= 0, got -0.5"],
  ["smoothDamp", { current: 0, target: 1, velocity: 0, smooth_time: 0.3, dt: 0 }, "dt must be > 0, got 0"],
  ["smoothDamp", { current: 0, target: 1, velocity: 0, smooth_time: -1, dt: 0.1 },
   "smooth_time must be >= 0, got -1"],
  ["smoothDamp", { current: 0, target: 1, velocity: 0, smooth_time: 0.3, dt: 0.1, max_speed: -2 },
   "max_speed must be >= 0 (Infinity allowed), got -2"],
  ["smoothDamp", { current: [0, 1], target: [1, 2, 3], velocity: 0, smooth_time: 0.3, dt: 0.1 },
   "target must have the length of the other arrays (2) or be a number; got length 3"],
  ["smoothDampRun", { current: 0, velocity: 0, targets: [], smooth_time: 0.3, dt: 0.1 },
   "targets must be an array with one target per frame, at least one"],
  ["smoothDampRun", { current: 0, velocity: 0, targets: [1], smooth_time: 0.3, dt: 0.1, decay: "exp" },
   "decay must be one of rational, exact; got 'exp'"],
  ["smoothDampRun", { current: 0, velocity: 0, targets: [1], smooth_time: 0.3, dt: 0.1, guard: 1 },
   "guard must be true or false, got 1"],
];

test("bad input raises a RangeError or TypeError naming the argument and the rule", () => {
  for (const [fn, args, message] of BAD) {
    const call = Array.isArray(args) ? args : [args];
    assert.throws(() => core[fn](...call), err => {
      assert.ok(err instanceof RangeError || err instanceof TypeError, `${fn}: ${err.name}`);
      assert.ok(err.message.includes(message), `${fn}: ${JSON.stringify(err.message)} lacks ${JSON.stringify(message)}`);
      return true;
    }, `${fn}(${JSON.stringify(args)}) did not raise`);
  }
});
