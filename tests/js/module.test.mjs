/* The lab's core loads from an ES module too, with no page: a CommonJS module, it comes in as the
 * default export. */
import test from "node:test";
import assert from "node:assert/strict";

import core from "../../_static/pdlab/core.js";

const { simulate, stabilityLimit } = core;

test("core.js imports into an ES module and computes there", () => {
  assert.equal(typeof globalThis.document, "undefined"); // no DOM here
  assert.equal(typeof simulate, "function");
  // semi-implicit Euler, undamped: the stability limit is h omega_0 < 2 (pdlib.stability)
  assert.equal(stabilityLimit("semi_implicit_euler", 0), 2);
  const run = simulate({ m: 1, k: 4, b: 0, x0: 1, v0: 0, dt: 0.1, steps: 2 });
  // two steps by hand: v1 = -0.4, x1 = 0.96; v2 = -0.4 - 0.1*4*0.96 = -0.784, x2 = 0.8816
  assert.ok(Math.abs(run.x[2] - 0.8816) < 1e-15 && Math.abs(run.v[2] + 0.784) < 1e-15);
});
