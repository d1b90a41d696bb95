/* pdlab: the PD-controlled particle, simulated in the page.
 *
 * The widget only: controls, readouts, plots and the animation. Every number comes from the lab's
 * core (core.js beside this file, loaded before it with the generated constants.js), which
 * computes as pdlib does. Any <div class="pdlab" data-preset="..."> on a page becomes a lab when
 * the page has loaded (data-compact for a smaller one). No framework, no network: plots are
 * hand-made SVG, the particle is drawn on a canvas.
 *
 * The smoothdamp preset is the lab's SmoothDamp mode: the game engines' smoothing (the core's
 * smoothDampRun, as pdlib.engines computes it) on the particle m = 1, k = omega^2, b = 2 omega with
 * omega = 2 / smoothTime, drawn against the exact critically damped motion of that particle.
 *
 * API (window.pdlab): the core's simulate, response, stabilityLimit, stepsToSettle, settlingTime,
 * timeToWithin, regime and restingPoint, and mount(element), init(root).
 */
(function () {
  "use strict";
  if (window.pdlab && typeof window.pdlab.mount === "function") return; // loaded twice: one copy serves
  var core = window.pdlabCore;
  if (!core) throw new Error("pdlab: load _static/pdlab/core.js before page.js");

  var METHODS = core.METHODS;
  var METHOD_NAMES = {
    explicit_euler: "explicit Euler",
    semi_implicit_euler: "semi-implicit Euler",
    rk4: "RK4",
    stable_pd: "stable PD",
    exact: "exact"
  };
  var U = core.unchecked;
  var run = U.run, responseUnchecked = U.response, regimeUnchecked = U.regime;
  var restUnchecked = U.restingPoint, limitUnchecked = U.limit, isStableUnchecked = U.isStable;
  var stepsUnchecked = U.stepsToSettle, decaying = U.timeToWithin;
  var dampingRatio = core.dampingRatio;
  var rationalUnchecked = U.rationalDecay, smoothDampRunUnchecked = U.smoothDampRun;
  var SMOOTH_DAMP = "SmoothDamp";

  /* ======================================================================================
   * The lab widget
   * ====================================================================================== */

  var SVGNS = "http://www.w3.org/2000/svg";
  var KEYFRAMES = [1.0, -0.5, 0.8, 0.2]; // target positions (m) of the keyframed preset
  var LOG_STEPS = 240; // positions of the logarithmic time-step slider

  var PARAMS = {
    m: { label: "Mass m", unit: "kg", min: 0.1, max: 5, step: 0.1 },
    k: { label: "Stiffness k", unit: "N/m", min: 0.5, max: 50, step: 0.5 },
    b: { label: "Damping b", unit: "N·s/m", min: 0, max: 20, step: 0.1 },
    x0: { label: "Initial position x0", unit: "m", min: -2, max: 2, step: 0.05 },
    v0: { label: "Initial velocity v0", unit: "m/s", min: -5, max: 5, step: 0.1 },
    x_d: { label: "Target x_d", unit: "m", min: -2, max: 2, step: 0.05 },
    v_d: { label: "Desired velocity v_d", unit: "m/s", min: -2, max: 2, step: 0.05 },
    eps: { label: "Band half-width ε", unit: "m", min: 0.005, max: 0.2, step: 0.005 },
    dt: { label: "Time step Δt", unit: "s", log: true, min: 0.001, max: 1 },
    hold: { label: "Time per keyframe", unit: "s", min: 0.2, max: 5, step: 0.1 },
    duration: { label: "Duration shown", unit: "s", min: 2, max: 30, step: 1 },
    smooth_time: { label: "Smooth time", unit: "s", min: 0.05, max: 2, step: 0.01 },
    guard: { label: "Overshoot guard", select: [["on", "on (as the engines ship it)"], ["off", "off"]] },
    method: { label: "Integrator", select: METHODS.map(function (mth) { return [mth, METHOD_NAMES[mth]]; }) },
    target: { label: "Target", select: [["constant", "constant x_d"], ["keyframes", "keyframes (a step at each keyframe)"]] }
  };

  var BASE = { m: 1, k: 4, b: 1, x0: 1, v0: 0, x_d: 0, v_d: 0, eps: 0.02, dt: 0.05, hold: 2, duration: 10,
               method: "semi_implicit_euler", target: "constant", smooth_time: 0.3, guard: "on" };

  var PRESETS = {
    full: {
      title: "PD lab",
      controls: ["m", "k", "b", "x0", "v0", "x_d", "v_d", "eps", "dt", "method", "target", "hold", "duration"],
      compact: ["k", "b", "v_d", "dt", "method"],
      values: {}
    },
    regimes: {
      title: "Damping regimes",
      controls: ["b", "k", "m", "x0", "v0", "eps", "method", "dt"],
      compact: ["b", "k"],
      values: { b: 2, dt: 0.02, method: "exact", duration: 8 }
    },
    "desired-velocity": {
      title: "The desired velocity moves the resting point",
      controls: ["v_d", "b", "k", "x_d", "m", "x0", "v0", "eps", "method", "dt"],
      compact: ["v_d", "b"],
      values: { b: 4, x0: 0, x_d: 1, v_d: -0.5, dt: 0.02, method: "exact", duration: 8 }
    },
    stability: {
      title: "Time step and stability",
      controls: ["dt", "method", "k", "b", "m", "x0", "v0", "eps"],
      compact: ["dt", "method"],
      values: { k: 16, b: 2, dt: 0.3, duration: 10 },
      dtRange: [0.01, 1]
    },
    tracking: {
      title: "Tracking keyframes",
      controls: ["hold", "b", "k", "m", "v_d", "eps", "method", "dt"],
      compact: ["hold", "b"],
      values: { target: "keyframes", k: 16, b: 4, x0: 0, hold: 1.5, dt: 0.01, method: "exact" }
    },
    smoothdamp: {
      title: "SmoothDamp, the game engines' spring",
      mode: "smoothdamp",
      controls: ["smooth_time", "dt", "v0", "x0", "x_d", "eps", "guard", "duration"],
      compact: ["smooth_time", "v0", "guard"],
      values: { x0: 1, x_d: 0, v0: 0, smooth_time: 0.5, dt: 0.0167, eps: 0.01, duration: 3 },
      ranges: { v0: [-15, 15] }, // a throw at the target faster than 2 / smooth time
      dtRange: [0.004, 0.5]
    }
  };

  var counter = 0;

  function el(tag, attrs, text) {
    var node = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (key) { node.setAttribute(key, attrs[key]); });
    if (text !== undefined) node.textContent = text;
    return node;
  }

  function svgEl(tag, attrs) {
    var node = document.createElementNS(SVGNS, tag);
    Object.keys(attrs || {}).forEach(function (key) { node.setAttribute(key, attrs[key]); });
    return node;
  }

  function fmt(value, digits) {
    if (value === Infinity) return "∞";
    if (value === -Infinity) return "−∞";
    if (isNaN(value)) return "—";
    if (Math.abs(value) < 1e-12) return "0";
    var s = Number(value.toPrecision(digits || 3));
    var str = Math.abs(s) >= 1e5 || Math.abs(s) < 1e-3 ? s.toExponential(2) : String(s);
    return str.replace("-", "−");
  }

  function fixed(value, places) {
    if (!isFinite(value)) return fmt(value);
    var s = value.toFixed(places);
    if (Number(s) === 0) s = (0).toFixed(places);
    return s.replace("-", "−");
  }

  function logDt(range, index) {
    var lo = Math.log10(range[0]), hi = Math.log10(range[1]);
    return Number(Math.pow(10, lo + (hi - lo) * index / LOG_STEPS).toPrecision(3));
  }

  function logIndex(range, dt) {
    var lo = Math.log10(range[0]), hi = Math.log10(range[1]);
    return Math.max(0, Math.min(LOG_STEPS, Math.round((Math.log10(dt) - lo) / (hi - lo) * LOG_STEPS)));
  }

  function niceTicks(lo, hi, count) {
    var span = hi - lo;
    if (!(span > 0)) return [lo];
    var raw = span / count, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    var unit = [1, 2, 2.5, 5, 10].map(function (f) { return f * mag; }).filter(function (u) { return u >= raw; })[0];
    var ticks = [];
    for (var v = Math.ceil(lo / unit) * unit; v <= hi + unit * 1e-9; v += unit) ticks.push(Math.abs(v) < unit * 1e-9 ? 0 : v);
    return ticks;
  }

  function Lab(root) {
    this.root = root;
    this.id = "pdlab-" + (++counter);
    var name = root.getAttribute("data-preset") || "full";
    if (!PRESETS[name]) name = "full";
    this.presetName = name;
    this.preset = PRESETS[name];
    this.smooth = this.preset.mode === "smoothdamp";
    this.compact = root.hasAttribute("data-compact");
    this.dtRange = this.preset.dtRange || [PARAMS.dt.min, PARAMS.dt.max];
    this.values = {};
    var self = this;
    Object.keys(BASE).forEach(function (key) {
      var v = self.preset.values[key] !== undefined ? self.preset.values[key] : BASE[key];
      var given = root.getAttribute("data-" + key.replace("_", "-"));
      if (given === null) given = root.getAttribute("data-" + key);
      if (given !== null) v = typeof BASE[key] === "number" ? Number(given) : given;
      self.values[key] = v;
    });
    if (METHODS.indexOf(this.values.method) < 0) this.values.method = BASE.method;
    if (this.values.target !== "keyframes") this.values.target = "constant";
    if (this.values.guard !== "off") this.values.guard = "on";
    Object.keys(PARAMS).forEach(function (key) { // values from data-* attributes stay within the sliders' ranges
      var spec = PARAMS[key], range = key === "dt" ? self.dtRange : self.range(key);
      if (spec.select) return;
      var v = self.values[key];
      self.values[key] = isFinite(v) ? Math.min(Math.max(v, range[0]), range[1]) : BASE[key];
    });
    this.playing = !(window.matchMedia && window.matchMedia("(prefers-reduced-motion: reduce)").matches);
    this.visible = true;
    this.clockStart = performance.now();
    this.pausedAt = 0;
    this.build();
    this.update();
    this.observe();
    if (this.playing) this.loop();
    else this.drawFrame(0);
  }

  /* A slider's [min, max]: the preset's own range where it has one. */
  Lab.prototype.range = function (key) {
    var own = this.preset.ranges && this.preset.ranges[key];
    return own ? own.slice() : [PARAMS[key].min, PARAMS[key].max];
  };

  Lab.prototype.build = function () {
    var self = this, root = this.root, id = this.id;
    root.textContent = "";
    root.classList.add("pdlab-ready");
    if (this.compact) root.classList.add("pdlab-compact");
    root.setAttribute("role", "group");
    root.setAttribute("aria-label", "PD lab: " + this.preset.title);
    root.appendChild(el("p", { "class": "pdlab-title" }, this.preset.title));

    var controls = el("div", { "class": "pdlab-controls" });
    this.inputs = {};
    this.rows = {};
    var names = this.compact ? this.preset.compact : this.preset.controls;
    names.forEach(function (key) {
      var spec = PARAMS[key], cid = id + "-" + key.replace("_", "");
      var row = el("div", { "class": "pdlab-control" });
      var label = el("label", { "for": cid }, spec.label + (spec.unit ? " (" + spec.unit + ")" : ""));
      row.appendChild(label);
      var input;
      if (spec.select) {
        input = el("select", { id: cid, "data-param": key });
        spec.select.forEach(function (opt) {
          var o = el("option", { value: opt[0] }, opt[1]);
          input.appendChild(o);
        });
        input.value = self.values[key];
      } else {
        input = el("input", { type: "range", id: cid, "data-param": key });
        if (spec.log) {
          input.min = 0; input.max = LOG_STEPS; input.step = 1;
          input.value = logIndex(self.dtRange, self.values.dt);
          self.values.dt = logDt(self.dtRange, Number(input.value));
        } else {
          var range = self.range(key);
          input.min = range[0]; input.max = range[1]; input.step = spec.step;
          input.value = self.values[key];
          self.values[key] = Number(input.value);
        }
        var out = el("output", { "for": cid, "class": "pdlab-value", "aria-hidden": "true" });
        row.appendChild(input);
        row.appendChild(out);
        self.rows[key] = row;
        self.inputs[key] = input;
        input.addEventListener("input", function () { self.read(key); });
        return controls.appendChild(row);
      }
      row.appendChild(input);
      self.rows[key] = row;
      self.inputs[key] = input;
      input.addEventListener("change", function () { self.read(key); });
      input.addEventListener("input", function () { self.read(key); });
      controls.appendChild(row);
    });
    root.appendChild(controls);

    var readout = el("dl", { "class": "pdlab-readout" });
    this.fields = {};
    var names = this.smooth ?
      [["regime", "Regime"], ["zeta", "Damping ratio ζ = b / (2√(k m))"],
       ["omega0", "ω = 2 / smooth time (m = 1, k = ω², b = 2ω)"], ["rest", "Resting point (the target)"],
       ["settle-sim", "Settling time, SmoothDamp"], ["settle-exact", "Settling time, exact"],
       ["step", "Step ω Δt"], ["limit", "Decay of one frame: rational against exact"],
       ["guard", "Overshoot guard"]] :
      [["regime", "Regime"], ["zeta", "Damping ratio ζ = b / (2√(k m))"], ["omega0", "Natural frequency ω₀ = √(k / m)"],
       ["rest", "Resting point x_d + b v_d / k"], ["settle-sim", "Settling time, simulated"],
       ["settle-exact", "Settling time, exact"], ["step", "Step h ω₀ = Δt √(k / m)"],
       ["limit", "Stability limit"]];
    names.forEach(function (pair) {
      var box = el("div", { "class": "pdlab-field" });
      box.appendChild(el("dt", {}, pair[1]));
      var dd = el("dd", { "data-field": pair[0] });
      box.appendChild(dd);
      readout.appendChild(box);
      self.fields[pair[0]] = dd;
    });
    root.appendChild(readout);
    this.warning = el("p", { "class": "pdlab-warning", role: "status", "aria-live": "polite" });
    this.warning.hidden = true;
    root.appendChild(this.warning);

    var anim = el("div", { "class": "pdlab-anim" });
    var bar = el("div", { "class": "pdlab-bar" });
    this.playButton = el("button", { type: "button", "class": "pdlab-play" }, "Pause");
    this.playButton.addEventListener("click", function () { self.toggle(); });
    this.restartButton = el("button", { type: "button", "class": "pdlab-restart" }, "Restart");
    this.restartButton.addEventListener("click", function () { self.restart(); });
    this.clock = el("span", { "class": "pdlab-clock", "aria-hidden": "true" }, "t = 0.0 s");
    bar.appendChild(this.playButton);
    bar.appendChild(this.restartButton);
    bar.appendChild(this.clock);
    anim.appendChild(bar);
    this.summaryId = id + "-summary";
    this.canvas = el("canvas", { "class": "pdlab-canvas", role: "img",
                                 "aria-label": "Animation of the mass on its spring, in real time",
                                 "aria-describedby": this.summaryId });
    anim.appendChild(this.canvas);
    this.summary = el("p", { "class": "pdlab-summary", id: this.summaryId, "aria-live": "polite" });
    anim.appendChild(this.summary);
    root.appendChild(anim);

    var plots = el("div", { "class": "pdlab-plots" });
    this.plotX = el("figure", { "class": "pdlab-plot pdlab-plot-x" });
    this.plotV = el("figure", { "class": "pdlab-plot pdlab-plot-phase" });
    plots.appendChild(this.plotX);
    plots.appendChild(this.plotV);
    root.appendChild(plots);
    this.plots = plots;
    this.setPlayLabel();
  };

  Lab.prototype.read = function (key) {
    var input = this.inputs[key];
    if (PARAMS[key].select) this.values[key] = input.value;
    else if (PARAMS[key].log) this.values.dt = logDt(this.dtRange, Number(input.value));
    else this.values[key] = Number(input.value);
    this.schedule();
  };

  Lab.prototype.schedule = function () {
    var self = this;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(function () { self.pending = false; self.update(); });
  };

  Lab.prototype.setPlayLabel = function () {
    this.playButton.textContent = this.playing ? "Pause" : "Resume";
    this.playButton.setAttribute("aria-label", (this.playing ? "Pause" : "Resume") + " the animation");
  };

  Lab.prototype.simTime = function () {
    var total = this.T + 1.0; // one second at rest before the run starts again
    var s = this.playing ? (performance.now() - this.clockStart) / 1000.0 : this.pausedAt;
    return s % total;
  };

  Lab.prototype.toggle = function () {
    if (this.playing) {
      this.pausedAt = this.simTime();
      this.playing = false;
    } else {
      this.clockStart = performance.now() - this.pausedAt * 1000.0;
      this.playing = true;
      this.loop();
    }
    this.setPlayLabel();
  };

  Lab.prototype.restart = function () {
    this.clockStart = performance.now();
    this.pausedAt = 0;
    this.drawFrame(0);
  };

  /* The target (and resting point) as pieces [t_start, t_end, x_d] in continuous time. */
  Lab.prototype.pieces = function () {
    var p = this.values;
    if (p.target !== "keyframes") return [[0, this.T, p.x_d]];
    return KEYFRAMES.map(function (key, i) {
      return [i * p.hold, i === KEYFRAMES.length - 1 ? Infinity : (i + 1) * p.hold, key];
    });
  };

  Lab.prototype.update = function () {
    var p = this.values, self = this;
    Object.keys(this.inputs).forEach(function (key) {
      var spec = PARAMS[key], row = self.rows[key];
      self.inputs[key].setAttribute("data-shown", self.inputs[key].value);
      if (!spec.select) {
        var text = fmt(key === "dt" ? p.dt : p[key], 3) + " " + spec.unit;
        row.querySelector("output").textContent = text;
        self.inputs[key].setAttribute("aria-valuetext", text);
      }
    });
    var keyed = p.target === "keyframes";
    if (this.rows.hold) this.rows.hold.hidden = !keyed;
    if (this.rows.x_d) this.rows.x_d.hidden = keyed;
    if (this.smooth) return this.updateSmooth();

    var omega0 = Math.sqrt(p.k / p.m), zeta = dampingRatio(p.m, p.k, p.b);
    var lastKey = keyed ? KEYFRAMES[KEYFRAMES.length - 1] : p.x_d;
    var rest = restUnchecked(p.k, p.b, lastKey, p.v_d);
    this.T = keyed ? p.hold * (KEYFRAMES.length - 1) + Math.max(4.0, 2.0 * p.hold) : p.duration;
    var steps = Math.max(1, Math.min(40000, Math.round(this.T / p.dt)));
    this.T = steps * p.dt;
    var xd = p.x_d;
    var pieces = this.pieces();
    var switchStep = 0;
    if (keyed) {
      xd = new Float64Array(steps);
      for (var n = 0; n < steps; n++) {
        var j = Math.min(KEYFRAMES.length - 1, Math.floor(n * p.dt / p.hold + 1e-9));
        xd[n] = KEYFRAMES[j];
        if (j === KEYFRAMES.length - 1 && !switchStep) switchStep = n;
      }
    }
    var sim = run(p.m, p.k, p.b, p.x0, p.v0, p.dt, steps, p.method, xd, p.v_d);
    this.sim = sim;
    this.switchStep = switchStep;
    this.exact = this.exactPath(pieces, 600);
    this.rest = rest;
    this.pieceRest = pieces.map(function (pc) { return [pc[0], pc[1], restUnchecked(p.k, p.b, pc[2], p.v_d)]; });

    var stable = isStableUnchecked(p.method, p.m, p.k, p.b, p.dt);
    var limit = limitUnchecked(p.method, zeta);
    var hw = p.dt * omega0;

    // settling: in keyframe mode, after the last keyframe (from the state there)
    var xs = sim.x[switchStep], vs = sim.v[switchStep];
    var simSteps;
    try {
      simSteps = p.b > 0 ? stepsUnchecked(p.eps, xs - rest, vs, p.m, p.k, p.b, p.dt, p.method, 200000)
                         : (xs - rest === 0 && vs === 0 ? 0 : Infinity);
    } catch (err) {
      simSteps = NaN;
    }
    var exactStart = keyed ? this.exactState(pieces, pieces[pieces.length - 1][0]) : [p.x0, p.v0];
    var tExact = p.b > 0 ? decaying(p.eps, exactStart[0] - rest, exactStart[1], p.m, p.k, p.b)
                         : (Math.hypot(exactStart[0] - rest, exactStart[1] * Math.sqrt(p.m / p.k)) <= p.eps ? 0 : Infinity);
    var tSim = simSteps * p.dt;
    var after = keyed ? " after the last keyframe" : "";

    var reg = regimeUnchecked(p.m, p.k, p.b);
    var regText = { underdamped: "underdamped (ζ < 1): it oscillates about the resting point, ever less",
                    critical: "critically damped (ζ = 1): no oscillation, and the fastest decay rate, ω₀",
                    overdamped: "overdamped (ζ > 1): no oscillation, a slower creep" }[reg];
    if (p.b === 0) regText = "undamped (ζ = 0): it oscillates for ever";
    this.setField("regime", reg, regText);
    this.setField("zeta", zeta, fmt(zeta, 4));
    this.setField("omega0", omega0, fmt(omega0, 4) + " rad/s");
    this.setField("rest", rest, fmt(rest, 4) + " m" + (p.v_d !== 0 ? " (target " + fmt(lastKey, 3) + " m, shifted by " +
                  fmt(p.b * p.v_d / p.k, 3) + " m)" : ""));
    var simText = isNaN(tSim) ? "not certified within 200000 steps" :
                  (isFinite(tSim) ? fmt(tSim, 4) + " s" + after + " (" + simSteps + " steps of " + fmt(p.dt, 3) + " s, " +
                   METHOD_NAMES[p.method] + ")" : (stable ? "never (no damping)" : "never: the run is unstable"));
    this.setField("settle-sim", tSim, simText);
    this.setField("settle-exact", tExact, isFinite(tExact) ? fmt(tExact, 4) + " s" + after : "never (no damping)");
    this.setField("step", hw, fmt(hw, 4));
    var limitText = isFinite(limit) ? "h ω₀ < " + fmt(limit, 4) + " for " + METHOD_NAMES[p.method] + " at ζ = " + fmt(zeta, 3) +
                    ", so Δt < " + fmt(limit / omega0, 4) + " s" : "none: the exact map is stable at every step";
    this.setField("limit", limit, limitText);
    this.fields.limit.setAttribute("data-dt-limit", String(limit / omega0));
    if (stable) {
      this.warning.hidden = true;
      this.warning.textContent = "";
    } else {
      this.warning.hidden = false;
      this.warning.textContent = "Unstable: Δt = " + fmt(p.dt, 3) + " s gives h ω₀ = " + fmt(hw, 4) +
        ", at or beyond the stability limit " + fmt(limit, 4) + " of " + METHOD_NAMES[p.method] +
        ". The simulated motion grows without bound; shorten the step or change the integrator.";
    }
    this.root.setAttribute("data-stable", String(stable));
    this.root.setAttribute("data-params", JSON.stringify(p));
    this.stable = stable;
    this.summary.textContent = this.describe(stable, tSim, rest, keyed);
    this.render();
  };

  /* The SmoothDamp mode: the engine's run (rational decay, guard) against the exact motion of the
   * critically damped particle it stands for. */
  Lab.prototype.updateSmooth = function () {
    var p = this.values;
    var omega = 2.0 / Math.max(core.MIN_SMOOTH_TIME, p.smooth_time);
    p.m = 1; p.k = omega * omega; p.b = 2.0 * omega; p.v_d = 0; p.target = "constant";
    var steps = Math.max(1, Math.min(40000, Math.round(p.duration / p.dt)));
    this.T = steps * p.dt;
    var guard = p.guard !== "off";
    var sim = smoothDampRunUnchecked(p.x0, p.v0, p.x_d, steps, p.smooth_time, p.dt, Infinity, "rational", guard);
    this.sim = sim;
    this.switchStep = 0;
    this.rest = p.x_d;
    this.exact = this.exactPath(this.pieces(), 600);
    this.pieceRest = this.pieces();
    this.stable = true;

    // SmoothDamp's settling: from the first frame after which every frame shown is within the band
    var last = -1;
    for (var n = 0; n < sim.x.length; n++) if (Math.abs(sim.x[n] - p.x_d) > p.eps) last = n;
    var tSim = last === sim.x.length - 1 ? NaN : (last + 1) * p.dt;
    var tExact = decaying(p.eps, p.x0 - p.x_d, p.v0, p.m, p.k, p.b);
    var x = omega * p.dt, rational = rationalUnchecked(x), exp = Math.exp(-x);
    this.setField("regime", regimeUnchecked(p.m, p.k, p.b),
                  "critically damped (ζ = 1), whatever the smooth time: only ω changes");
    this.setField("zeta", dampingRatio(p.m, p.k, p.b), fmt(dampingRatio(p.m, p.k, p.b), 4));
    this.setField("omega0", omega, fmt(omega, 4) + " rad/s, so k = " + fmt(p.k, 4) + " and b = " + fmt(p.b, 4));
    this.setField("rest", p.x_d, fmt(p.x_d, 4) + " m");
    this.setField("settle-sim", tSim, isNaN(tSim) ? "not within the " + fmt(this.T, 3) + " s shown" :
                  fmt(tSim, 4) + " s (" + (last + 1) + " frames of " + fmt(p.dt, 3) + " s), " +
                  fmt(tSim / p.smooth_time, 3) + " smooth times");
    this.setField("settle-exact", tExact, fmt(tExact, 4) + " s, " + fmt(tExact / p.smooth_time, 3) + " smooth times");
    this.setField("step", x, fmt(x, 4));
    this.setField("limit", rational / exp - 1, fmt(rational, 6) + " against e^(−ωΔt) = " + fmt(exp, 6) + " (" +
                  fmt(100 * (rational / exp - 1), 3) + " %)");
    var snap = sim.snaps.length ? sim.snaps[0] : 0;
    this.fields.guard.setAttribute("data-snaps", JSON.stringify(sim.snaps));
    this.setField("guard", snap * p.dt, !guard ? "off: the particle may cross the target" :
                  snap ? "snapped onto the target at t = " + fmt(snap * p.dt, 4) + " s, its velocity jumping from " +
                  fmt(sim.v[snap - 1], 3) + " m/s to 0 in one frame" : "did not act");
    this.warning.hidden = true;
    this.warning.textContent = "";
    this.root.setAttribute("data-stable", "true");
    this.root.setAttribute("data-params", JSON.stringify(p));
    this.summary.textContent = this.describeSmooth(tSim, snap, guard);
    this.render();
  };

  Lab.prototype.describeSmooth = function (tSim, snap, guard) {
    var p = this.values, sim = this.sim, crossings = 0;
    for (var i = 1; i < sim.x.length; i++) {
      if ((sim.x[i] - p.x_d) * (sim.x[i - 1] - p.x_d) < 0) crossings++;
    }
    var text = "SmoothDamp with a smooth time of " + fmt(p.smooth_time, 3) + " s moves the mass from " + fmt(p.x0, 3) +
               " m, at " + fmt(p.v0, 3) + " m/s, towards the target " + fmt(p.x_d, 3) + " m";
    if (guard && snap) text += "; the guard puts it onto the target at " + fmt(snap * p.dt, 3) + " s and stops it dead";
    else if (crossings) text += " and passes it " + (crossings === 1 ? "once" : crossings + " times");
    else text += " without passing it";
    return text + (isNaN(tSim) ? ", and is not within ±" + fmt(p.eps, 2) + " m of it by the end." :
                   ", and stays within ±" + fmt(p.eps, 2) + " m of it from " + fmt(tSim, 3) + " s on.");
  };

  Lab.prototype.setField = function (name, value, text) {
    var dd = this.fields[name];
    dd.setAttribute("data-value", String(value));
    dd.textContent = text;
  };

  /* Exact state at time t, chaining the closed form over the target's pieces. */
  Lab.prototype.exactState = function (pieces, t) {
    var p = this.values, x = p.x0, v = p.v0;
    for (var i = 0; i < pieces.length; i++) {
      var t0 = pieces[i][0], t1 = Math.min(pieces[i][1], t);
      if (t1 <= t0) break;
      var r = responseUnchecked(t1 - t0, x, v, p.m, p.k, p.b, pieces[i][2], p.v_d);
      x = r[0]; v = r[1];
      if (t1 >= t) break;
    }
    return [x, v];
  };

  Lab.prototype.exactPath = function (pieces, count) {
    var p = this.values, T = this.T, t = [], x = [], v = [];
    var starts = pieces.map(function (pc) { return pc[0]; });
    var states = [[p.x0, p.v0]];
    for (var i = 1; i < pieces.length; i++) {
      var prev = states[i - 1], dur = pieces[i][0] - pieces[i - 1][0];
      var r = responseUnchecked(dur, prev[0], prev[1], p.m, p.k, p.b, pieces[i - 1][2], p.v_d);
      states.push(r);
    }
    var times = [];
    for (var n = 0; n <= count; n++) times.push(T * n / count);
    starts.forEach(function (s) { if (s > 0 && s < T) times.push(s); });
    times.sort(function (a, c) { return a - c; });
    times.forEach(function (tt) {
      var j = 0;
      while (j + 1 < starts.length && starts[j + 1] <= tt) j++;
      var st = states[j];
      var r = responseUnchecked(tt - starts[j], st[0], st[1], p.m, p.k, p.b, pieces[j][2], p.v_d);
      t.push(tt); x.push(r[0]); v.push(r[1]);
    });
    return { t: t, x: x, v: v };
  };

  Lab.prototype.describe = function (stable, tSim, rest, keyed) {
    var p = this.values, sim = this.sim;
    if (!stable) {
      return "The simulated mass swings away from the resting point further and further: the time step is beyond " +
             "the stability limit of " + METHOD_NAMES[p.method] + ", so the run grows without bound.";
    }
    var from = this.switchStep;
    var crossings = 0, lo = Infinity, hi = -Infinity, sign = 0;
    for (var i = from; i < sim.x.length; i++) {
      var e = sim.x[i] - rest;
      lo = Math.min(lo, sim.x[i]); hi = Math.max(hi, sim.x[i]);
      if (Math.abs(e) > p.eps / 2) {
        var s = Math.sign(e);
        if (sign && s !== sign) crossings++;
        sign = s;
      }
    }
    var start = keyed ? "The target steps through " + KEYFRAMES.map(function (kf) { return fmt(kf, 2); }).join(", ") +
                " m, one keyframe every " + fmt(p.hold, 2) + " s, and the mass follows each step. After the last one it"
                : "The mass starts at " + fmt(p.x0, 3) + " m moving at " + fmt(p.v0, 3) + " m/s and";
    var cross = crossings === 0 ? " approaches the resting point " + fmt(rest, 3) + " m without passing it"
                : " passes the resting point " + fmt(rest, 3) + " m " + (crossings === 1 ? "once" : crossings + " times");
    if (!isFinite(tSim)) {
      return start + " swings between " + fmt(lo, 3) + " m and " + fmt(hi, 3) + " m without settling (no damping).";
    }
    return start + cross + ", and stays within ±" + fmt(p.eps, 2) + " m of it from " + fmt(tSim, 3) + " s" +
           (keyed ? " after that keyframe." : " on.");
  };

  /* ---- plots ---- */

  function pathData(xs, ys, sx, sy, stride) {
    var d = "", pen = false;
    for (var i = 0; i < xs.length; i += stride) {
      var X = sx(xs[i]), Y = sy(ys[i]);
      if (!isFinite(X) || !isFinite(Y)) { pen = false; continue; }
      X = Math.max(-5000, Math.min(5000, X));
      Y = Math.max(-5000, Math.min(5000, Y));
      d += (pen ? "L" : "M") + X.toFixed(1) + " " + Y.toFixed(1);
      pen = true;
    }
    return d;
  }

  function extent(values, lo, hi) {
    for (var i = 0; i < values.length; i++) {
      if (isFinite(values[i])) { lo = Math.min(lo, values[i]); hi = Math.max(hi, values[i]); }
    }
    return [lo, hi];
  }

  function padded(r) {
    var span = r[1] - r[0];
    if (!(span > 1e-3)) { // a particle at rest: a range around where it rests
      var mid = 0.5 * (r[0] + r[1]), half = Math.max(0.05, Math.abs(mid) * 0.1);
      return [mid - half, mid + half];
    }
    return [r[0] - 0.08 * span, r[1] + 0.08 * span];
  }

  /* Axes, ticks and labels into the plot's SVG; returns scale functions. */
  function axes(svg, width, height, xr, yr, xlabel, ylabel) {
    var left = 48, right = 10, top = 10, bottom = 36;
    var w = width - left - right, h = height - top - bottom;
    var sx = function (x) { return left + (x - xr[0]) / (xr[1] - xr[0]) * w; };
    var sy = function (y) { return top + (yr[1] - y) / (yr[1] - yr[0]) * h; };
    var g = svgEl("g", { "class": "pdlab-axes", "aria-hidden": "true" });
    g.appendChild(svgEl("rect", { x: left, y: top, width: w, height: h, "class": "pdlab-frame" }));
    niceTicks(xr[0], xr[1], Math.max(3, Math.floor(w / 70))).forEach(function (t) {
      g.appendChild(svgEl("line", { x1: sx(t), x2: sx(t), y1: top, y2: top + h, "class": "pdlab-grid" }));
      var tx = svgEl("text", { x: sx(t), y: top + h + 14, "text-anchor": "middle" });
      tx.textContent = fmt(t, 3);
      g.appendChild(tx);
    });
    niceTicks(yr[0], yr[1], Math.max(3, Math.floor(h / 45))).forEach(function (t) {
      g.appendChild(svgEl("line", { x1: left, x2: left + w, y1: sy(t), y2: sy(t), "class": "pdlab-grid" }));
      var ty = svgEl("text", { x: left - 5, y: sy(t) + 4, "text-anchor": "end" });
      ty.textContent = fmt(t, 3);
      g.appendChild(ty);
    });
    var lx = svgEl("text", { x: left + w / 2, y: height - 4, "text-anchor": "middle", "class": "pdlab-label" });
    lx.textContent = xlabel;
    g.appendChild(lx);
    var ly = svgEl("text", { x: 12, y: top + h / 2, "text-anchor": "middle", "class": "pdlab-label",
                             transform: "rotate(-90 12 " + (top + h / 2) + ")" });
    ly.textContent = ylabel;
    g.appendChild(ly);
    svg.appendChild(g);
    // an inner viewport clips whatever leaves the axes (an unstable run)
    var inner = svgEl("svg", { x: left, y: top, width: w, height: h, viewBox: left + " " + top + " " + w + " " + h,
                               overflow: "hidden" });
    svg.appendChild(inner);
    return { sx: sx, sy: sy, inner: inner, left: left, top: top, w: w, h: h };
  }

  function legend(items) {
    var ul = el("ul", { "class": "pdlab-legend" });
    items.forEach(function (item) {
      var li = el("li", {});
      li.appendChild(el("span", { "class": "pdlab-swatch " + item[0], "aria-hidden": "true" }));
      li.appendChild(document.createTextNode(item[1]));
      ul.appendChild(li);
    });
    return ul;
  }

  Lab.prototype.render = function () {
    var p = this.values, sim = this.sim, ex = this.exact, T = this.T;
    var width = Math.max(260, Math.floor(this.plotX.clientWidth || this.root.clientWidth || 600));
    var pieces = this.pieceRest, eps = p.eps;
    var targets = this.pieces().map(function (pc) { return pc[2]; });
    var rests = pieces.map(function (pc) { return pc[2]; });
    var base = extent(ex.x, Math.min(p.x0, Math.min.apply(null, targets)), Math.max(p.x0, Math.max.apply(null, targets)));
    base = extent(rests.map(function (r) { return r - eps; }).concat(rests.map(function (r) { return r + eps; })), base[0], base[1]);
    var full = extent(sim.x, base[0], base[1]);
    var span = base[1] - base[0];
    var offScale = full[0] < base[0] - 1.5 * span || full[1] > base[1] + 1.5 * span;
    var yr = padded(offScale ? base : full);
    this.xRange = yr;
    var stride = Math.max(1, Math.ceil(sim.t.length / 4000));
    var mname = this.smooth ? SMOOTH_DAMP : METHOD_NAMES[p.method];

    // x(t)
    var height = this.compact ? 200 : 250;
    var svg = svgEl("svg", { width: width, height: height, viewBox: "0 0 " + width + " " + height, role: "img",
                             "class": "pdlab-svg",
                             "aria-label": "Position x against time t: the run simulated with " + mname + " (Δt = " +
                               fmt(p.dt, 3) + " s), the exact motion, the target, the resting point and the band of ±" +
                               fmt(eps, 2) + " m around it" + (offScale ? "; the simulated run leaves the plot" : "") });
    var A = axes(svg, width, height, [0, T], yr, "t (s)", "x (m)");
    var inner = A.inner;
    pieces.forEach(function (pc) {
      var t1 = Math.min(pc[1], T);
      inner.appendChild(svgEl("rect", { x: A.sx(pc[0]), width: Math.max(0, A.sx(t1) - A.sx(pc[0])),
                                        y: A.sy(pc[2] + eps), height: Math.max(0.5, A.sy(pc[2] - eps) - A.sy(pc[2] + eps)),
                                        "class": "pdlab-band" }));
    });
    var stepPath = function (pcs) {
      var d = "";
      pcs.forEach(function (pc, i) {
        var t1 = Math.min(pc[1], T);
        d += (i ? "L" : "M") + A.sx(pc[0]).toFixed(1) + " " + A.sy(pc[2]).toFixed(1) + "L" + A.sx(t1).toFixed(1) + " " + A.sy(pc[2]).toFixed(1);
      });
      return d;
    };
    inner.appendChild(svgEl("path", { d: stepPath(pieces), "class": "pdlab-rest" }));
    inner.appendChild(svgEl("path", { d: stepPath(this.pieces()), "class": "pdlab-target" }));
    inner.appendChild(svgEl("path", { d: pathData(ex.t, ex.x, A.sx, A.sy, 1), "class": "pdlab-exact" }));
    inner.appendChild(svgEl("path", { d: pathData(sim.t, sim.x, A.sx, A.sy, stride), "class": "pdlab-sim pdlab-path-x" }));
    this.cursor = svgEl("line", { x1: A.sx(0), x2: A.sx(0), y1: A.top, y2: A.top + A.h, "class": "pdlab-cursor" });
    inner.appendChild(this.cursor);
    this.cursorScale = A.sx;
    this.plotX.textContent = "";
    this.plotX.appendChild(svg);
    var cap = el("figcaption", {});
    cap.appendChild(legend([["pdlab-sim", "simulated (" + mname + ")"],
                            ["pdlab-exact", this.smooth ? "exact critically damped motion" : "exact"],
                            ["pdlab-target", "target x_d"], ["pdlab-rest", "resting point"], ["pdlab-band", "± ε band"]]));
    this.plotX.appendChild(cap);

    // phase plane
    var vbase = extent(ex.v, Math.min(0, p.v0), Math.max(0, p.v0));
    var vfull = extent(sim.v, vbase[0], vbase[1]);
    var vspan = vbase[1] - vbase[0];
    var vOff = offScale || vfull[0] < vbase[0] - 1.5 * vspan || vfull[1] > vbase[1] + 1.5 * vspan;
    var vr = padded(vOff ? vbase : vfull);
    var ph = this.compact ? 200 : 250;
    var pw = Math.max(260, Math.min(520, Math.floor(this.plotV.clientWidth || width)));
    var svg2 = svgEl("svg", { width: pw, height: ph, viewBox: "0 0 " + pw + " " + ph, role: "img", "class": "pdlab-svg",
                              "aria-label": "Phase plane: velocity v against position x along the run simulated with " +
                                mname + ", and along the exact motion, ending at the resting point (x = " + fmt(this.rest, 3) +
                                " m, v = 0)" });
    var B = axes(svg2, pw, ph, yr, vr, "x (m)", "v (m/s)");
    B.inner.appendChild(svgEl("path", { d: pathData(ex.x, ex.v, B.sx, B.sy, 1), "class": "pdlab-exact" }));
    B.inner.appendChild(svgEl("path", { d: pathData(sim.x, sim.v, B.sx, B.sy, stride), "class": "pdlab-sim pdlab-path-phase" }));
    B.inner.appendChild(svgEl("circle", { cx: B.sx(p.x0), cy: B.sy(p.v0), r: 4, "class": "pdlab-start" }));
    B.inner.appendChild(svgEl("circle", { cx: B.sx(this.rest), cy: B.sy(0), r: 4, "class": "pdlab-end" }));
    this.plotV.textContent = "";
    this.plotV.appendChild(svg2);
    var cap2 = el("figcaption", {});
    cap2.appendChild(legend([["pdlab-sim", "simulated"], ["pdlab-exact", "exact"], ["pdlab-start-swatch", "start"],
                             ["pdlab-end-swatch", "resting point"]]));
    this.plotV.appendChild(cap2);
    this.sizeCanvas();
    if (!this.playing) this.drawFrame(this.pausedAt);
  };

  /* ---- the animated particle ---- */

  Lab.prototype.colors = function () {
    if (this.palette) return this.palette;
    var cs = getComputedStyle(this.root);
    var get = function (name, fallback) { return (cs.getPropertyValue(name) || "").trim() || fallback; };
    this.palette = { fg: get("--pdlab-fg", "#222"), muted: get("--pdlab-muted", "#777"), sim: get("--pdlab-sim", "#0a7d91"),
                     target: get("--pdlab-target", "#c7581c"), rest: get("--pdlab-rest", "#2b8a3e"),
                     bg: get("--pdlab-bg", "#fff") };
    return this.palette;
  };

  Lab.prototype.sizeCanvas = function () {
    var c = this.canvas, dpr = window.devicePixelRatio || 1;
    var w = Math.max(200, Math.round(c.clientWidth || 300)), h = this.compact ? 70 : 90;
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr);
      c.height = Math.round(h * dpr);
    }
    this.cw = w; this.ch = h; this.dpr = dpr;
  };

  Lab.prototype.stateAt = function (s) {
    var sim = this.sim, dt = this.values.dt, n = sim.x.length - 1;
    var f = Math.min(s / dt, n), i = Math.min(Math.floor(f), n - 1), a = f - i;
    if (i < 0) return sim.x[0];
    return sim.x[i] * (1 - a) + sim.x[i + 1] * a;
  };

  Lab.prototype.drawFrame = function (s) {
    var ctx = this.canvas.getContext("2d");
    if (!ctx || !this.sim) return;
    var C = this.colors(), w = this.cw, h = this.ch, dpr = this.dpr;
    var t = Math.min(s, this.T);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    var wall = 14, margin = 26;
    var xr = this.xRange, px = function (x) { return wall + margin + (x - xr[0]) / (xr[1] - xr[0]) * (w - wall - 2 * margin); };
    var ground = h - 16, size = Math.min(30, h - 34), cy = ground - size / 2;
    ctx.strokeStyle = C.muted;
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(0, ground + 0.5); ctx.lineTo(w, ground + 0.5);
    ctx.moveTo(wall + 0.5, 6); ctx.lineTo(wall + 0.5, ground);
    for (var y = 8; y < ground; y += 8) { ctx.moveTo(wall, y); ctx.lineTo(wall - 8, y + 8); }
    ctx.stroke();
    // target and resting point markers
    var piece = this.pieces().filter(function (pc) { return t >= pc[0] && t < pc[1]; })[0] || this.pieces()[0];
    var restHere = restUnchecked(this.values.k, this.values.b, piece[2], this.values.v_d);
    ctx.fillStyle = C.target;
    var tx = px(piece[2]);
    ctx.beginPath(); ctx.moveTo(tx, ground + 1); ctx.lineTo(tx - 6, ground + 12); ctx.lineTo(tx + 6, ground + 12); ctx.fill();
    ctx.strokeStyle = C.rest;
    ctx.setLineDash([4, 3]);
    ctx.beginPath(); ctx.moveTo(px(restHere), 4); ctx.lineTo(px(restHere), ground); ctx.stroke();
    ctx.setLineDash([]);
    // spring and mass (clipped to the canvas when an unstable run leaves it)
    var x = this.stateAt(t);
    var mx = Math.max(wall + 4, Math.min(w - 4, px(x)));
    var left = mx - size / 2, coils = 10, x0 = wall;
    ctx.strokeStyle = C.fg;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(x0, cy);
    var len = Math.max(4, left - x0);
    for (var i = 1; i <= coils * 2; i++) {
      ctx.lineTo(x0 + len * (i - 0.5) / (coils * 2), cy + (i % 2 ? -7 : 7));
    }
    ctx.lineTo(left, cy);
    ctx.stroke();
    ctx.fillStyle = C.sim;
    ctx.fillRect(left, cy - size / 2, size, size);
    this.clock.textContent = "t = " + fixed(t, 1) + " s";
    if (this.cursor) {
      var cx = this.cursorScale(t).toFixed(1);
      this.cursor.setAttribute("x1", cx);
      this.cursor.setAttribute("x2", cx);
    }
  };

  Lab.prototype.loop = function () {
    var self = this;
    if (this.looping) return;
    this.looping = true;
    var tick = function () {
      if (!self.playing || !self.root.isConnected) { self.looping = false; return; }
      if (self.visible) self.drawFrame(self.simTime());
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  };

  Lab.prototype.observe = function () {
    var self = this;
    if (window.ResizeObserver) {
      var lastWidth = 0;
      new ResizeObserver(function () {
        var w = self.plots.clientWidth;
        if (Math.abs(w - lastWidth) >= 2) { lastWidth = w; self.schedule(); }
      }).observe(this.plots);
    }
    if (window.IntersectionObserver) {
      new IntersectionObserver(function (entries) {
        self.visible = entries[entries.length - 1].isIntersecting;
      }).observe(this.root);
    }
    new MutationObserver(function () {
      self.palette = null;
      if (!self.playing) self.drawFrame(self.pausedAt);
    }).observe(document.documentElement, { attributes: true, attributeFilter: ["data-theme", "data-mode"] });
  };

  function mount(node) {
    if (!node || node.pdlab) return node && node.pdlab;
    node.pdlab = new Lab(node);
    return node.pdlab;
  }

  function init(root) {
    var nodes = (root || document).querySelectorAll("div.pdlab");
    return Array.prototype.map.call(nodes, mount);
  }

  window.pdlab = {
    METHODS: METHODS.slice(),
    PRESETS: Object.keys(PRESETS),
    KEYFRAMES: KEYFRAMES.slice(),
    simulate: core.simulate,
    response: core.response,
    stabilityLimit: core.stabilityLimit,
    stepsToSettle: core.stepsToSettle,
    settlingTime: core.settlingTime,
    timeToWithin: core.timeToWithin,
    smoothDamp: core.smoothDamp,
    smoothDampRun: core.smoothDampRun,
    regime: core.regime,
    restingPoint: core.restingPoint,
    mount: mount,
    init: init
  };

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { init(document); });
  } else {
    init(document);
  }
})();
