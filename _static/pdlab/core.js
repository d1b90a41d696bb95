/* pdlab core: the numbers of the in-page PD lab, with no page in sight.
 *
 * m x'' + b (x' - v_d) + k (x - x_d) = 0, computed as pdlib computes it: the one-step maps of
 * pdlib/steps.py, the cancellation-free closed form of pdlib/analytic.py (flow, forced, response),
 * the stability limits of pdlib/stability.py and the settling times of pdlib/settling.py, ported
 * line by line. Pure functions only: no DOM, no timers, no network.
 *
 * pdlib's own constants (tolerances, chunk sizes, the list of methods) are not written here: they
 * come from constants.js beside this file, which the book's build writes from pdlib
 * (_ext/lab_data.py). In a page, load constants.js first (it sets globalThis.pdlabConstants);
 * under node, require("./core.js") or import it from an ES module, and it reads constants.js.
 *
 * API (the module's exports; in a page, globalThis.pdlabCore):
 *   simulate({m, k, b, x0, v0, dt, steps, method, x_d, v_d})  -> {t, x, v}
 *   stabilityLimit(method, zeta)                               -> largest stable h*omega_0
 *   stepsToSettle({eps, x0, v0, m, k, b, dt, method, x_d, v_d, max_steps}) -> steps
 *   settlingTime({... same ...})                               -> steps * dt (seconds)
 *   timeToWithin({eps, x0, v0, m, k, b, x_d, v_d})             -> exact settling time (seconds)
 *   response({t, x0, v0, m, k, b, x_d, v_d})                   -> {x, v} of the exact motion
 *   regime(m, k, b), restingPoint(m, k, b, x_d, v_d), dampingRatio(m, k, b)
 *   rationalDecay(x)                                           -> the engine's 1/(1+x+0.48x^2+0.235x^3)
 *   smoothDamp({current, target, velocity, smooth_time, dt, max_speed}) -> {x, v}, elementwise
 *   smoothDampRun({current, velocity, targets, smooth_time, dt, max_speed, decay, guard})
 *                                                              -> {t, x, v, snaps} (pdlib.engines)
 *   unchecked: the same computations without argument checks, for the page's own use
 */
(function (root, factory) {
  "use strict";
  if (typeof module === "object" && module.exports) {
    module.exports = factory(require("./constants.js"));
  } else {
    if (!root.pdlabConstants) {
      throw new Error("pdlab core: load _static/pdlab/constants.js before core.js");
    }
    root.pdlabCore = factory(root.pdlabConstants);
  }
})(typeof globalThis !== "undefined" ? globalThis : this, function (C) {
  "use strict";

  var METHODS = C.METHODS.slice(); // pdlib.METHODS
  var CRITICAL_RTOL = C.CRITICAL_RTOL; // pdlib.model.CRITICAL_RTOL
  var RADIUS_TOL = C.RADIUS_TOL; // pdlib.stability.RADIUS_TOL
  var TINY = C.TINY; // np.finfo(float).tiny
  var DBL_EPSILON = C.DBL_EPSILON; // np.finfo(float).eps
  var SETTLE_CHUNK = C.SETTLE_CHUNK; // pdlib.settling._CHUNK
  var SETTLE_MARGIN = C.SETTLE_MARGIN; // pdlib.settling._MARGIN
  var MAX_DOUBLINGS = C.MAX_DOUBLINGS; // pdlib.settling._MAX_DOUBLINGS
  var MAX_STEPS = C.MAX_STEPS; // the default max_steps of pdlib.settling.steps_to_settle
  var MIN_SMOOTH_TIME = C.MIN_SMOOTH_TIME; // pdlib.engines.MIN_SMOOTH_TIME
  var RATIONAL = C.RATIONAL_COEFFICIENTS.slice(); // pdlib.engines.RATIONAL_COEFFICIENTS
  var DECAYS = C.DECAYS.slice(); // pdlib.engines.DECAYS

  /* ---- argument checks: messages name the argument and the rule, as pdlib's do ---- */

  function show(value) {
    if (typeof value === "string") return "'" + value + "'";
    if (Array.isArray(value)) return "an array";
    try { return JSON.stringify(value) || String(value); } catch (e) { return String(value); }
  }

  function realNumber(name, value) {
    if (typeof value !== "number") {
      throw new TypeError(name + " must be a real number, got " + show(value));
    }
    if (!isFinite(value)) {
      throw new RangeError(name + " must be finite (no NaN or infinity), got " + String(value));
    }
    return value;
  }

  function positive(name, value) {
    realNumber(name, value);
    if (!(value > 0)) throw new RangeError(name + " must be > 0, got " + String(value));
    return value;
  }

  function nonnegative(name, value) {
    realNumber(name, value);
    if (!(value >= 0)) throw new RangeError(name + " must be >= 0, got " + String(value));
    return value;
  }

  function checkMethod(method) {
    if (typeof method !== "string" || METHODS.indexOf(method) < 0) {
      throw new RangeError("method must be one of " + METHODS.join(", ") + "; got " + show(method));
    }
    return method;
  }

  function checkInteger(name, value) {
    if (typeof value !== "number" || !Number.isInteger(value)) {
      throw new RangeError(name + " must be an integer >= 1, got " + show(value));
    }
    if (value < 1) throw new RangeError(name + " must be >= 1, got " + String(value));
    return value;
  }

  function isArrayLike(value) {
    return Array.isArray(value) || (ArrayBuffer.isView(value) && !(value instanceof DataView));
  }

  /* A target: a number (constant), or an array of length steps (entry n held during step n) or 1. */
  function target(name, value, steps) {
    if (typeof value === "number") return realNumber(name, value);
    if (!isArrayLike(value)) {
      throw new TypeError(name + " must be a number or an array of numbers, got " + show(value));
    }
    if (value.length !== 1 && value.length !== steps) {
      throw new RangeError(name + " must be a number or an array with one entry per step (length 1 or " +
                           "steps=" + steps + "); got length " + value.length);
    }
    var out = new Float64Array(value.length);
    for (var i = 0; i < value.length; i++) {
      var e = value[i];
      if (typeof e !== "number") {
        throw new TypeError(name + " must be an array of real numbers, got " + show(e) + " at index " + i);
      }
      if (!isFinite(e)) {
        throw new RangeError(name + " must be finite (no NaN or infinity), got an array containing " +
                             String(e) + " at index " + i);
      }
      out[i] = e;
    }
    return out.length === 1 ? out[0] : out;
  }

  function options(fname, opts, required, optional) {
    if (opts === null || typeof opts !== "object" || isArrayLike(opts)) {
      throw new TypeError(fname + " takes one object of named arguments {" +
                          required.concat(optional).join(", ") + "}, got " + show(opts));
    }
    var known = required.concat(optional);
    Object.keys(opts).forEach(function (key) {
      if (known.indexOf(key) < 0) {
        throw new TypeError(fname + ": unknown argument '" + key + "'; the arguments are " + known.join(", "));
      }
    });
    required.forEach(function (key) {
      if (opts[key] === undefined) throw new TypeError(fname + ": " + key + " is required");
    });
  }

  /* ---- pdlib.analytic: modes, flow, forced, response (scalar ports) ---- */

  function modes(m, k, b) {
    var sigma = -b / (2.0 * m);
    var d2 = (b * b - 4.0 * k * m) / (4.0 * m * m);
    var delta = d2 > 0 ? Math.sqrt(d2) : NaN;
    var slow = -(k / m) / (-sigma + delta); // sigma + delta without cancellation
    var fast = sigma - delta;
    return { sigma: sigma, d2: d2, slow: slow, fast: fast };
  }

  function npSinc(x) { // numpy.sinc: sin(pi x) / (pi x)
    var y = Math.PI * (x === 0 ? 1.0e-20 : x);
    return Math.sin(y) / y;
  }

  function exprel(x) { // scipy.special.exprel: (e^x - 1) / x
    if (Math.abs(x) < DBL_EPSILON) return 1.0;
    if (x > 717) return Infinity;
    return Math.expm1(x) / x;
  }

  /* The state-transition matrix e^{A t} of the unforced particle: [p00, p01, p10, p11]. */
  function flowMd(t, m, k, md) {
    var sigma = md.sigma, d2 = md.d2;
    var w2 = k / m;
    var q = d2 * t * t;
    var root = Math.sqrt(Math.abs(q));
    var c = q >= 0 ? Math.cosh(Math.min(root, 1.0)) : Math.cos(root);
    var sincH = root > 0 ? Math.sinh(Math.min(root, 1.0)) / (root > 0 ? root : 1.0) : 1.0;
    var sOverT = q >= 0 ? sincH : npSinc(root / Math.PI);
    var e = Math.exp(sigma * t);
    var es = e * c, s = e * sOverT * t; // e^{sigma t} C and e^{sigma t} S
    var p00 = es - sigma * s;
    var p01 = s;
    var p11 = es + sigma * s;
    if (q > 1.0) { // two well-separated real exponentials, written without overflow
      var slow = md.slow, fast = md.fast;
      var eS = Math.exp(slow * t), eF = Math.exp(fast * t);
      var twoDelta = 2.0 * Math.sqrt(d2);
      p00 = (-fast * eS + slow * eF) / twoDelta;
      p01 = (eS - eF) / twoDelta;
      p11 = (slow * eS - fast * eF) / twoDelta;
    }
    var p10 = -w2 * p01;
    return [p00, p01, p10, p11];
  }

  /* I(t): position reached from rest under a unit constant force per unit mass. */
  function forcedMd(t, m, k, b, md, p00) {
    var alpha = b / m, w2 = k / m;
    var q = md.d2 * t * t;
    var out = (1.0 - p00) / w2;
    var big = q > 1.0;
    if (big) {
      var slow = md.slow, fast = md.fast;
      out = t * (exprel(fast * t) - exprel(slow * t)) / (fast - slow);
    }
    if (w2 * t * t < 1e-2 && !big) { // power series
      var aT = alpha * t, wT2 = w2 * t * t;
      var prev = 0.0, cur = 0.5 * t * t;
      var total = cur;
      for (var n = 1; n < 40; n++) {
        var next = (-aT * (n + 1) * cur - wT2 * prev) / ((n + 2) * (n + 1));
        prev = cur;
        cur = next;
        total += cur;
      }
      out = total;
    }
    return out;
  }

  function responseUnchecked(t, x0, v0, m, k, b, xd, vd) {
    var md = modes(m, k, b);
    var p = flowMd(t, m, k, md);
    var force = (k * xd + b * vd) / m; // the target and desired velocity act as a constant force
    var x = p[0] * x0 + p[1] * v0 + force * forcedMd(t, m, k, b, md, p[0]);
    var v = p[2] * x0 + p[3] * v0 + force * p[1];
    return [x, v];
  }

  /* ---- pdlib.steps: the one-step maps ---- */

  function accel(x, v, m, k, b, xd, vd) {
    return (k * (xd - x) + b * (vd - v)) / m;
  }

  var STEPS = {
    explicit_euler: function (x, v, h, m, k, b, xd, vd) {
      var a = accel(x, v, m, k, b, xd, vd);
      return [x + h * v, v + h * a];
    },
    semi_implicit_euler: function (x, v, h, m, k, b, xd, vd) {
      var vNew = v + h * accel(x, v, m, k, b, xd, vd);
      return [x + h * vNew, vNew];
    },
    rk4: function (x, v, h, m, k, b, xd, vd) {
      var k1x = v, k1v = accel(x, v, m, k, b, xd, vd);
      var x2 = x + 0.5 * h * k1x, v2 = v + 0.5 * h * k1v;
      var k2x = v2, k2v = accel(x2, v2, m, k, b, xd, vd);
      var x3 = x + 0.5 * h * k2x, v3 = v + 0.5 * h * k2v;
      var k3x = v3, k3v = accel(x3, v3, m, k, b, xd, vd);
      var x4 = x + h * k3x, v4 = v + h * k3v;
      var k4x = v4, k4v = accel(x4, v4, m, k, b, xd, vd);
      return [x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
              v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)];
    },
    stable_pd: function (x, v, h, m, k, b, xd, vd) {
      var a = (-k * (x + h * v - xd) - b * (v - vd)) / (m + b * h);
      var vNew = v + h * a;
      return [x + h * vNew, vNew];
    },
    exact: function (x, v, h, m, k, b, xd, vd) {
      return responseUnchecked(h, x, v, m, k, b, xd, vd);
    }
  };

  /* pdlib.steps.update_coefficients: the affine map read off the step by linearity. */
  function coefficients(method, m, k, b, dt) {
    var step = STEPS[method];
    var a = step(1.0, 0.0, dt, m, k, b, 0.0, 0.0);
    var c = step(0.0, 1.0, dt, m, k, b, 0.0, 0.0);
    var d = step(0.0, 0.0, dt, m, k, b, 1.0, 0.0);
    var e = step(0.0, 0.0, dt, m, k, b, 0.0, 1.0);
    return { xx: a[0], vx: a[1], xv: c[0], vv: c[1], x_xd: d[0], v_xd: d[1], x_vd: e[0], v_vd: e[1] };
  }

  /* pdlib.integrators.simulate_unchecked for one particle, on typed arrays. */
  function run(m, k, b, x0, v0, dt, steps, method, xd, vd) {
    var c = coefficients(method, m, k, b, dt);
    var xdMoves = typeof xd !== "number", vdMoves = typeof vd !== "number";
    var t = new Float64Array(steps + 1), x = new Float64Array(steps + 1), v = new Float64Array(steps + 1);
    x[0] = x0;
    v[0] = v0;
    var dx = c.x_xd * (xdMoves ? 0 : xd) + c.x_vd * (vdMoves ? 0 : vd);
    var dv = c.v_xd * (xdMoves ? 0 : xd) + c.v_vd * (vdMoves ? 0 : vd);
    for (var n = 0; n < steps; n++) {
      if (xdMoves || vdMoves) {
        var xdn = xdMoves ? xd[n] : xd, vdn = vdMoves ? vd[n] : vd;
        dx = c.x_xd * xdn + c.x_vd * vdn;
        dv = c.v_xd * xdn + c.v_vd * vdn;
      }
      x[n + 1] = (c.xx * x[n] + c.xv * v[n]) + dx;
      v[n + 1] = (c.vx * x[n] + c.vv * v[n]) + dv;
    }
    for (var i = 0; i <= steps; i++) t[i] = i * dt;
    return { t: t, x: x, v: v };
  }

  var SIMULATE_ARGS = ["m", "k", "b", "x0", "v0", "dt", "steps"];

  function simulate(opts) {
    options("simulate", opts, SIMULATE_ARGS, ["method", "x_d", "v_d"]);
    var method = checkMethod(opts.method === undefined ? "semi_implicit_euler" : opts.method);
    var m = positive("m", opts.m), k = nonnegative("k", opts.k), b = nonnegative("b", opts.b);
    var x0 = realNumber("x0", opts.x0), v0 = realNumber("v0", opts.v0);
    var dt = positive("dt", opts.dt), steps = checkInteger("steps", opts.steps);
    var xd = target("x_d", opts.x_d === undefined ? 0.0 : opts.x_d, steps);
    var vd = target("v_d", opts.v_d === undefined ? 0.0 : opts.v_d, steps);
    var r = run(m, k, b, x0, v0, dt, steps, method, xd, vd);
    return { t: Array.from(r.t), x: Array.from(r.x), v: Array.from(r.v) };
  }

  function response(opts) {
    options("response", opts, ["t", "x0", "v0", "m", "k", "b"], ["x_d", "v_d"]);
    var t = realNumber("t", opts.t), x0 = realNumber("x0", opts.x0), v0 = realNumber("v0", opts.v0);
    var m = positive("m", opts.m), k = nonnegative("k", opts.k), b = nonnegative("b", opts.b);
    var xd = realNumber("x_d", opts.x_d === undefined ? 0.0 : opts.x_d);
    var vd = realNumber("v_d", opts.v_d === undefined ? 0.0 : opts.v_d);
    var r = responseUnchecked(t, x0, v0, m, k, b, xd, vd);
    return { x: r[0], v: r[1] };
  }

  /* ---- pdlib.model ---- */

  function dampingRatio(m, k, b) {
    var bc = 2.0 * Math.sqrt(k * m);
    return bc > 0 ? b / bc : (b > 0 ? Infinity : 0.0);
  }

  function regimeUnchecked(m, k, b) {
    var bc = 2.0 * Math.sqrt(k * m);
    if (Math.abs(b - bc) <= CRITICAL_RTOL * Math.max(bc, TINY)) return "critical";
    return b > bc ? "overdamped" : "underdamped";
  }

  function regime(m, k, b) {
    return regimeUnchecked(positive("m", m), nonnegative("k", k), nonnegative("b", b));
  }

  function restUnchecked(k, b, xd, vd) {
    if (k === 0 && b * vd !== 0) {
      throw new RangeError("k must be > 0 when b * v_d != 0: with no spring the particle never comes " +
                           "to rest, it keeps moving at v_d");
    }
    return xd + (k > 0 ? b * vd / k : 0.0);
  }

  function restingPoint(m, k, b, xd, vd) {
    positive("m", m);
    return restUnchecked(nonnegative("k", k), nonnegative("b", b), realNumber("x_d", xd),
                         realNumber("v_d", vd === undefined ? 0.0 : vd));
  }

  /* ---- pdlib.stability ---- */

  function bisect(f, lo, hi, flo) {
    // the sign change of f on [lo, hi], to the last bit; f(lo) = flo != 0
    var fl = flo === undefined ? f(lo) : flo, fh = f(hi);
    for (var i = 0; i < 2200; i++) {
      var mid = 0.5 * (lo + hi);
      if (!(mid > lo && mid < hi)) break;
      var fm = f(mid);
      if (fm === 0) return mid;
      if ((fm < 0) === (fl < 0)) { lo = mid; fl = fm; } else { hi = mid; fh = fm; }
    }
    return Math.abs(fl) <= Math.abs(fh) ? lo : hi;
  }

  // RK4 on the negative real axis: the real root of z^3 + 4 z^2 + 12 z + 24
  var RK4_REAL_EDGE = -bisect(function (z) { return ((z + 4.0) * z + 12.0) * z + 24.0; }, -3.0, -2.0);

  function rk4Limit(zeta) {
    if (zeta < 1.0) {
      var z = Math.min(zeta, 1.0);
      var coeffs = [1.0, -8.0 * z, 48.0 * z * z - 8.0, -192.0 * z * z * z + 48.0 * z,
                    384.0 * z * z * z * z, -768.0 * z * z * z, 1152.0 * z * z, -1152.0 * z];
      var poly = function (u) { // Horner, highest power first (numpy.polynomial.polynomial.polyval)
        var acc = coeffs[0];
        for (var i = 1; i < coeffs.length; i++) acc = coeffs[i] + acc * u;
        return acc;
      };
      return bisect(poly, 2.0, 3.0);
    }
    var fastest = zeta + Math.sqrt(Math.max(zeta * zeta - 1.0, 0.0));
    return RK4_REAL_EDGE / Math.max(fastest, 1.0);
  }

  function limitUnchecked(method, zeta) {
    switch (method) {
      case "explicit_euler":
        return zeta <= 1.0 ? 2.0 * zeta : 2.0 * (zeta - Math.sqrt(Math.max(zeta * zeta - 1.0, 0)));
      case "semi_implicit_euler":
        return 2.0 / (Math.sqrt(zeta * zeta + 1.0) + zeta);
      case "stable_pd":
        return 2.0 / 3.0 * (zeta + Math.sqrt(zeta * zeta + 3.0));
      case "rk4":
        return rk4Limit(zeta);
      default:
        return Infinity; // exact
    }
  }

  function stabilityLimit(method, zeta) {
    checkMethod(method);
    return limitUnchecked(method, nonnegative("zeta", zeta));
  }

  function isStableUnchecked(method, m, k, b, dt) {
    if (k > 0) return dt * Math.sqrt(k / m) < limitUnchecked(method, dampingRatio(m, k, b));
    return Math.abs(coefficients(method, m, k, b, dt).vv) <= 1.0 + RADIUS_TOL;
  }

  /* ---- pdlib.settling ---- */

  function solve3(A, rhs) { // Gaussian elimination with partial pivoting
    var M = A.map(function (row, i) { return row.concat([rhs[i]]); });
    for (var col = 0; col < 3; col++) {
      var piv = col;
      for (var r = col + 1; r < 3; r++) if (Math.abs(M[r][col]) > Math.abs(M[piv][col])) piv = r;
      var tmp = M[col]; M[col] = M[piv]; M[piv] = tmp;
      for (var r2 = col + 1; r2 < 3; r2++) {
        var f = M[r2][col] / M[col][col];
        for (var c = col; c < 4; c++) M[r2][c] -= f * M[col][c];
      }
    }
    var out = [0, 0, 0];
    for (var i = 2; i >= 0; i--) {
      var s = M[i][3];
      for (var j = i + 1; j < 3; j++) s -= M[i][j] * out[j];
      out[i] = s / M[i][i];
    }
    return out;
  }

  function stepsUnchecked(eps, e0, v0, m, k, b, dt, method, maxSteps) {
    if (!isStableUnchecked(method, m, k, b, dt)) return e0 === 0 && v0 === 0 ? 0.0 : Infinity;
    var c = coefficients(method, m, k, b, dt);
    var a = c.xx, bb = c.xv, cc = c.vx, d = c.vv;
    var p = solve3([[1.0 - a * a, -2.0 * a * cc, -cc * cc],
                    [-a * bb, 1.0 - a * d - bb * cc, -cc * d],
                    [-bb * bb, -2.0 * bb * d, 1.0 - d * d]], [1.0, 0.0, m / k]);
    var p11 = p[0], p12 = p[1], p22 = p[2];
    var det = p11 * p22 - p12 * p12;
    if (!(p11 > 0 && det > 0)) throw new Error("stepsToSettle: no Lyapunov bound for a step inside the limit");
    var gain = p22 / det; // (P^-1)_11
    var limit = Math.pow(eps * (1.0 - SETTLE_MARGIN), 2);
    var e = e0, v = v0, last = -1, n = 0;
    for (;;) {
      var tail = gain * (p11 * e * e + 2.0 * p12 * e * v + p22 * v * v);
      if (!(tail > limit)) break;
      if (n >= maxSteps) {
        throw new RangeError("stepsToSettle: the run is not certified within max_steps=" + maxSteps +
                             "; raise max_steps or shorten the step");
      }
      var chunk = Math.min(SETTLE_CHUNK, maxSteps - n);
      for (var i = 0; i < chunk; i++) {
        if (Math.abs(e) > eps) last = n;
        var en = a * e + bb * v;
        v = cc * e + d * v;
        e = en;
        n += 1;
      }
    }
    return last + 1.0;
  }

  var SETTLE_ARGS = ["eps", "x0", "v0", "m", "k", "b", "dt"];

  function stepsToSettle(opts) {
    options("stepsToSettle", opts, SETTLE_ARGS, ["method", "x_d", "v_d", "max_steps"]);
    var eps = positive("eps", opts.eps);
    var x0 = realNumber("x0", opts.x0), v0 = realNumber("v0", opts.v0);
    var m = positive("m", opts.m), k = positive("k", opts.k), b = positive("b", opts.b);
    var dt = positive("dt", opts.dt);
    var method = checkMethod(opts.method === undefined ? "semi_implicit_euler" : opts.method);
    var xd = realNumber("x_d", opts.x_d === undefined ? 0.0 : opts.x_d);
    var vd = realNumber("v_d", opts.v_d === undefined ? 0.0 : opts.v_d);
    var maxSteps = checkInteger("max_steps", opts.max_steps === undefined ? MAX_STEPS : opts.max_steps);
    return stepsUnchecked(eps, x0 - restUnchecked(k, b, xd, vd), v0, m, k, b, dt, method, maxSteps);
  }

  function settlingTime(opts) {
    var n = stepsToSettle(opts);
    return n * opts.dt;
  }

  function errorAt(t, e0, v0, m, k, b) {
    var p = flowMd(t, m, k, modes(m, k, b));
    return p[0] * e0 + p[1] * v0;
  }

  function freeParticle(eps, e0, v0, m, b) {
    var inside = Math.abs(e0) <= eps;
    if (b === 0) return v0 === 0 && inside ? 0.0 : Infinity;
    var rest = e0 + m * v0 / b; // e(t) = rest - (m v0 / b) exp(-b t / m), monotone in t
    var side = Math.sign(e0);
    var enter = m / b * Math.log((rest - e0) / (rest - side * eps));
    var settles = Math.abs(rest) <= eps;
    var res = settles && inside ? 0.0 : (settles ? enter : Infinity);
    return isNaN(res) ? Infinity : res;
  }

  function decaying(eps, e0, v0, m, k, b) {
    var md = modes(m, k, b);
    var sigma = md.sigma, d2 = md.d2;
    var rate = Math.sqrt(Math.abs(d2));
    var under = d2 < 0;
    var den = sigma * v0 - (k / m) * e0; // v(t) = e^{sigma t} (C(t) v0 + S(t) den)
    var r = den !== 0 ? -v0 / den : (-v0 < 0 || Object.is(-v0, -0) ? -Infinity : Infinity);
    if (v0 === 0 && den === 0) r = 0.0;
    var y = rate * r;
    var ratioH = y === 0 ? 1.0 : Math.atanh(Math.min(Math.max(y, -1.0), 1.0)) / y;
    var ratioT = y === 0 ? 1.0 : Math.atan(y) / y;
    var hasT1 = !under && r > 0 && y < 1.0 && isFinite(r);
    var t1 = hasT1 ? r * ratioH : Infinity;
    var half = under ? Math.PI / rate : Infinity;
    var t0Pos = isFinite(r) ? r * ratioT : 0.5 * half;
    var t0 = r > 0 ? t0Pos : half + (isFinite(r) ? r * ratioT : -0.5 * half);
    var first = under ? t0 : t1;
    var firstPeak = isFinite(first) ? Math.abs(errorAt(first, e0, v0, m, k, b)) : 0.0;

    var lo = 0.0, hi = first;
    var peakAbove = firstPeak > eps;
    if (peakAbove && !under) { lo = first; hi = Infinity; }
    if (peakAbove && under) {
      var decrement = -sigma * half; // log of the ratio of consecutive peaks
      var logExcess = Math.log(firstPeak / eps);
      var j = Math.max(Math.ceil(logExcess / decrement) - 1.0, 0.0);
      if (logExcess - j * decrement <= 0) j -= 1.0;
      if (logExcess - (j + 1.0) * decrement > 0) j += 1.0;
      j = Math.max(j, 0.0);
      lo = first + j * half;
      hi = lo + half;
    }
    if (!(peakAbove || Math.abs(e0) > eps)) return 0.0; // inside the band from t = 0 on
    var side = Math.sign(errorAt(lo, e0, v0, m, k, b));
    var crossing = function (t) { return side * errorAt(t, e0, v0, m, k, b) - eps; };
    var fLo = crossing(lo);
    if (!isFinite(hi)) { // e decays monotonically: double the span until inside
      var slow = d2 > 0 ? md.slow : sigma;
      var span = 1.0 / -slow;
      hi = lo + span;
      for (var i = 0; i < MAX_DOUBLINGS && crossing(hi) > 0; i++) {
        lo = hi;
        span = 2.0 * span;
        hi = lo + span;
      }
      fLo = crossing(lo);
    }
    var fHi = crossing(hi);
    if (fLo <= 0) return lo; // the peak is at eps to rounding: the band is (re)entered right there
    if (fHi === 0) return hi;
    return bisect(crossing, lo, hi, fLo);
  }

  function timeToWithin(opts) {
    options("timeToWithin", opts, ["eps", "x0", "v0", "m", "k", "b"], ["x_d", "v_d"]);
    var eps = positive("eps", opts.eps);
    var x0 = realNumber("x0", opts.x0), v0 = realNumber("v0", opts.v0);
    var m = positive("m", opts.m), k = nonnegative("k", opts.k), b = nonnegative("b", opts.b);
    var xd = realNumber("x_d", opts.x_d === undefined ? 0.0 : opts.x_d);
    var vd = realNumber("v_d", opts.v_d === undefined ? 0.0 : opts.v_d);
    var e0 = x0 - restUnchecked(k, b, xd, vd);
    if (k === 0) return freeParticle(eps, e0, v0, m, b);
    if (b === 0) return Math.hypot(e0, v0 * Math.sqrt(m / k)) <= eps ? 0.0 : Infinity;
    return decaying(eps, e0, v0, m, k, b);
  }

  /* ---- pdlib.engines: the game engines' SmoothDamp, step for step ---- */

  function rationalUnchecked(x) {
    return 1.0 / (RATIONAL[0] + x * (RATIONAL[1] + x * (RATIONAL[2] + x * RATIONAL[3])));
  }

  function rationalDecay(x) {
    return rationalUnchecked(nonnegative("x", x));
  }

  /* One call of pdlib.engines._step on numbers: [position, velocity, whether the guard acted]. */
  function smoothDampUnchecked(current, target, velocity, smoothTime, dt, maxSpeed, decay, guard) {
    smoothTime = Math.max(MIN_SMOOTH_TIME, smoothTime);
    var omega = 2.0 / smoothTime;
    var x = omega * dt;
    var factor = decay === "rational" ? rationalUnchecked(x) : Math.exp(-x);
    var change = current - target;
    var originalTo = target;
    var maxChange = maxSpeed * smoothTime;
    change = Math.min(Math.max(change, -maxChange), maxChange); // numpy.clip
    target = current - change;
    var temp = (velocity + omega * change) * dt;
    var newVelocity = (velocity - omega * temp) * factor;
    var output = target + (change + temp) * factor;
    var snapped = false; // whether the guard changed the step (not merely held a particle at rest)
    if (guard && (originalTo - current > 0.0) === (output > originalTo)) {
      var velocityThere = (originalTo - originalTo) / dt;
      snapped = output !== originalTo || newVelocity !== velocityThere;
      output = originalTo;
      newVelocity = velocityThere;
    }
    return [output, newVelocity, snapped];
  }

  function maxSpeedArg(value) {
    if (value === undefined) return Infinity;
    if (typeof value !== "number") {
      throw new TypeError("max_speed must be a real number >= 0 (Infinity allowed), got " + show(value));
    }
    if (isNaN(value) || value < 0) {
      throw new RangeError("max_speed must be >= 0 (Infinity allowed), got " + String(value));
    }
    return value;
  }

  /* A number or an array of numbers, as a Float64Array (or the number itself). */
  function numbers(name, value) {
    if (typeof value === "number") return realNumber(name, value);
    return target(name, value, value && value.length);
  }

  function smoothDamp(opts) {
    options("smoothDamp", opts, ["current", "target", "velocity", "smooth_time", "dt"], ["max_speed"]);
    var cur = numbers("current", opts.current), tgt = numbers("target", opts.target);
    var vel = numbers("velocity", opts.velocity);
    var st = nonnegative("smooth_time", opts.smooth_time), dt = positive("dt", opts.dt);
    var ms = maxSpeedArg(opts.max_speed);
    var size = -1;
    [["current", cur], ["target", tgt], ["velocity", vel]].forEach(function (pair) {
      var v = pair[1];
      if (typeof v === "number" || v.length === 1) return;
      if (size >= 0 && v.length !== size) {
        throw new RangeError(pair[0] + " must have the length of the other arrays (" + size +
                             ") or be a number; got length " + v.length);
      }
      size = v.length;
    });
    var at = function (v, i) { return typeof v === "number" ? v : v.length === 1 ? v[0] : v[i]; };
    if (size < 0) {
      var r = smoothDampUnchecked(at(cur, 0), at(tgt, 0), at(vel, 0), st, dt, ms, "rational", true);
      return { x: r[0], v: r[1] };
    }
    var xs = [], vs = [];
    for (var i = 0; i < size; i++) {
      var s = smoothDampUnchecked(at(cur, i), at(tgt, i), at(vel, i), st, dt, ms, "rational", true);
      xs.push(s[0]);
      vs.push(s[1]);
    }
    return { x: xs, v: vs };
  }

  /* pdlib.engines.smooth_damp_run for one particle: frame n (from 1) aims at targets[n - 1] (or a
   * fixed target, a number). snaps lists the frames at which the guard changed the step. */
  function smoothDampRunUnchecked(current, velocity, targets, frames, smoothTime, dt, maxSpeed,
                                  decay, guard) {
    var t = new Float64Array(frames + 1), x = new Float64Array(frames + 1);
    var v = new Float64Array(frames + 1), snaps = [];
    x[0] = current;
    v[0] = velocity;
    var fixedTarget = typeof targets === "number";
    for (var n = 0; n < frames; n++) {
      var g = fixedTarget ? targets : targets[n];
      var r = smoothDampUnchecked(x[n], g, v[n], smoothTime, dt, maxSpeed, decay, guard);
      x[n + 1] = r[0];
      v[n + 1] = r[1];
      if (r[2]) snaps.push(n + 1);
    }
    for (var i = 0; i <= frames; i++) t[i] = i * dt;
    return { t: t, x: x, v: v, snaps: snaps };
  }

  function smoothDampRun(opts) {
    options("smoothDampRun", opts, ["current", "velocity", "targets", "smooth_time", "dt"],
            ["max_speed", "decay", "guard"]);
    var cur = realNumber("current", opts.current), vel = realNumber("velocity", opts.velocity);
    if (!isArrayLike(opts.targets) || opts.targets.length === 0) {
      throw new RangeError("targets must be an array with one target per frame, at least one; got " +
                           show(opts.targets));
    }
    var targets = target("targets", opts.targets, opts.targets.length);
    if (typeof targets === "number") targets = [targets];
    var st = nonnegative("smooth_time", opts.smooth_time), dt = positive("dt", opts.dt);
    var ms = maxSpeedArg(opts.max_speed);
    var decay = opts.decay === undefined ? "rational" : opts.decay;
    if (DECAYS.indexOf(decay) < 0) {
      throw new RangeError("decay must be one of " + DECAYS.join(", ") + "; got " + show(decay));
    }
    var guard = opts.guard === undefined ? true : opts.guard;
    if (typeof guard !== "boolean") throw new TypeError("guard must be true or false, got " + show(guard));
    var r = smoothDampRunUnchecked(cur, vel, targets, targets.length, st, dt, ms, decay, guard);
    return { t: Array.from(r.t), x: Array.from(r.x), v: Array.from(r.v), snaps: r.snaps };
  }

  return {
    METHODS: METHODS,
    simulate: simulate,
    response: response,
    stabilityLimit: stabilityLimit,
    stepsToSettle: stepsToSettle,
    settlingTime: settlingTime,
    timeToWithin: timeToWithin,
    regime: regime,
    restingPoint: restingPoint,
    dampingRatio: dampingRatio,
    MIN_SMOOTH_TIME: MIN_SMOOTH_TIME,
    rationalDecay: rationalDecay,
    smoothDamp: smoothDamp,
    smoothDampRun: smoothDampRun,
    unchecked: {
      run: run,
      response: responseUnchecked,
      regime: regimeUnchecked,
      restingPoint: restUnchecked,
      limit: limitUnchecked,
      isStable: isStableUnchecked,
      stepsToSettle: stepsUnchecked,
      timeToWithin: decaying,
      rationalDecay: rationalUnchecked,
      smoothDamp: smoothDampUnchecked,
      smoothDampRun: smoothDampRunUnchecked
    }
  };
});
