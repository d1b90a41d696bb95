/* questions: the exercise pages' checked questions, answered in the page.
 *
 * _ext/checked_questions.py puts a <form class="checked-question" data-question="<id>"> under
 * each check cell of a question, with the payload of pdlib/exercises/site_keys.py in its
 * data-check attribute: the right option only as its salted SHA-256 hash, each option's message
 * sealed (XORed with a SHA-256 keystream), a number only as hashes of places on a logarithmic
 * grid. This file repeats site_keys.py's routines line by line (gridToken, salted, opened) and
 * shows the verdict, the notebook's own message, in the form's role="status" element.
 * No network and no crypto.subtle: SHA-256 comes from sha256.js.
 *
 * API (window.pdlibQuestions):
 *   gridToken(value, rtol, atol) -> "zero" or sign + q     (site_keys.grid_token)
 *   formatG(value)               -> Python's f"{value:g}"
 *   verdict(payload, answer)     -> {status, message}      (site_keys.site_verdict)
 *   init(root)                   -> mounts every form under root (done once the page loads)
 */
(function () {
  "use strict";
  if (window.pdlibQuestions) return;

  var ZERO = "zero";
  var CHOICE_STREAM = "message";
  var HINT_STREAM = "hint";
  var NUMBER = /^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$/;

  function sha() {
    if (!window.pdlibSha256) throw new Error("sha256.js is not loaded");
    return window.pdlibSha256;
  }

  /* ---- the grid: site_keys.grid_token, line by line ---- */
  function place(magnitude, rtol) {
    return Math.floor(Math.log(magnitude) / Math.log1p(rtol) + 0.5);
  }

  function gridToken(value, rtol, atol) {
    if (!isFinite(value)) throw new RangeError("value must be finite, got " + value);
    if (!(isFinite(rtol) && rtol > 0)) throw new RangeError("rtol must be > 0, got " + rtol);
    if (!(isFinite(atol) && atol >= 0)) throw new RangeError("atol must be >= 0, got " + atol);
    if (Math.abs(value) <= atol) return ZERO;
    return (value < 0 ? "-" : "+") + String(place(Math.abs(value), rtol));
  }

  /* ---- hashes and sealed messages: site_keys.salted, keystream, opened ---- */
  function salted(salt, questionId, text) {
    return sha().hex(salt + "\u0000" + questionId + "\u0000" + text);
  }

  function keystream(salt, questionId, stream, label, length) {
    var out = new Uint8Array(length), count = 0;
    while (32 * count < length) {
      var text = [salt, questionId, stream, label, String(count)].join("\u0000");
      var block = sha().digest(sha().utf8(text));
      for (var i = 0; i < 32 && 32 * count + i < length; i++) out[32 * count + i] = block[i];
      count++;
    }
    return out;
  }

  function opened(salt, questionId, label, sealed, stream) {
    var n = sealed.length / 2, plain = new Uint8Array(n);
    var key = keystream(salt, questionId, stream, label, n);
    for (var i = 0; i < n; i++) plain[i] = parseInt(sealed.substr(2 * i, 2), 16) ^ key[i];
    while (n > 0 && plain[n - 1] === 0) n--;
    return new TextDecoder("utf-8").decode(plain.subarray(0, n));
  }

  /* ---- Python's f"{value:g}": six significant digits, half-way cases to even ---- */
  function formatG(value) {
    if (isNaN(value)) return "nan";
    if (!isFinite(value)) return value > 0 ? "inf" : "-inf";
    if (value === 0) return 1 / value < 0 ? "-0" : "0";
    var sign = value < 0 ? "-" : "", x = Math.abs(value);
    var parts = x.toExponential(5).split("e");
    var digits = parts[0].replace(".", ""), exp = parseInt(parts[1], 10);
    // toExponential takes the larger of two equally near results; Python takes the even one.
    var long = x.toExponential(20).split("e"), longDigits = long[0].replace(".", "");
    if (/^50*$/.test(longDigits.slice(6)) && parseInt(longDigits.charAt(5), 10) % 2 === 0) {
      digits = longDigits.slice(0, 6);
      exp = parseInt(long[1], 10);
    }
    var text;
    if (exp >= -4 && exp < 6) {
      if (exp >= 0) {
        text = digits.slice(0, exp + 1) + "." + digits.slice(exp + 1);
      } else {
        text = "0." + new Array(-exp).join("0") + digits;
      }
      text = text.replace(/0+$/, "").replace(/\.$/, "");
    } else {
      var mantissa = digits.charAt(0) + "." + digits.slice(1);
      mantissa = mantissa.replace(/0+$/, "").replace(/\.$/, "");
      var e = Math.abs(exp);
      text = mantissa + "e" + (exp < 0 ? "-" : "+") + (e < 10 ? "0" : "") + e;
    }
    return sign + text;
  }

  /* ---- the verdict: site_keys.site_verdict ---- */
  function verdict(data, answer) {
    var id = data.id, salt = data.salt;
    if (data.kind === "choice") {
      if (data.options.indexOf(answer) < 0) {
        throw new RangeError("answer must be one of " + data.options + ", got " + answer);
      }
      return {
        status: salted(salt, id, answer) === data.key ? "passed" : "failed",
        message: opened(salt, id, answer, data.sealed[answer], CHOICE_STREAM)
      };
    }
    var value = Number(answer), shown = formatG(value);
    var token = gridToken(value, data.rtol, data.atol), digest = salted(salt, id, token);
    if (data.keys.indexOf(digest) >= 0) {
      return {status: "passed", message: data.passed.replace("{value}", shown)};
    }
    if (Object.prototype.hasOwnProperty.call(data.hints, digest)) {
      var hint = opened(salt, id, token, data.hints[digest], HINT_STREAM);
      return {status: "failed", message: hint.replace("{value}", shown)};
    }
    return {status: "failed", message: data.failed.replace("{value}", shown)};
  }

  /* ---- the forms ---- */
  function answerOf(form, data) {
    if (data.kind === "choice") {
      var picked = form.querySelector("input[type=radio]:checked");
      if (!picked) return {error: "Choose one of the options (" + data.options.map(function (o) {
        return "(" + o + ")"; }).join(", ") + "), then press Check."};
      return {value: picked.value};
    }
    var field = form.querySelector("input.checked-question-value");
    var text = field.value.trim();
    if (text === "") {
      var unit = data.unit ? ", in " + data.unit : "";
      return {error: "Type your answer (a number" + unit + "), then press Check."};
    }
    if (!NUMBER.test(text)) {
      return {error: "✘ " + data.id + " is not right yet.\n" + JSON.stringify(field.value) +
                     " is not a number: write it with digits, a point and an optional exponent " +
                     "(1.5, -2e-3)."};
    }
    var value = Number(text);
    if (!isFinite(value)) return {error: "✘ " + data.id + " is not right yet.\nYour answer " +
                                         formatG(value) + " is not finite."};
    return {value: value};
  }

  function show(form, status, message) {
    var out = form.querySelector("[role=status]");
    out.textContent = message;
    out.setAttribute("data-status", status);
    form.setAttribute("data-status", status);
  }

  function mount(form) {
    if (form.getAttribute("data-ready") === "1") return;
    var data = JSON.parse(form.getAttribute("data-check"));
    form.addEventListener("submit", function (event) {
      event.preventDefault();
      var answer = answerOf(form, data);
      if (answer.error) {
        show(form, answer.error.charAt(0) === "✘" ? "failed" : "not attempted", answer.error);
        return;
      }
      var result = verdict(data, answer.value);
      show(form, result.status, result.message);
    });
    form.hidden = false;
    form.setAttribute("data-ready", "1");
  }

  function init(root) {
    var forms = (root || document).querySelectorAll("form.checked-question[data-check]");
    for (var i = 0; i < forms.length; i++) mount(forms[i]);
  }

  window.pdlibQuestions = {gridToken: gridToken, formatG: formatG, verdict: verdict, salted: salted,
                           opened: opened, init: init};
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { init(document); });
  } else {
    init(document);
  }
})();
