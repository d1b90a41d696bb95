"""The kernel that runs a submission, with the grader's reply channel set up before any cell.

The grader starts ``python -m pdlib.exercises.startup -f <connection file>`` inside the
sandbox (:mod:`pdlib.exercises.kernel`). It is ipykernel's own kernel, with one more handler
installed before the first cell runs: :data:`pdlib.protocol.REQUEST_TYPE` messages on the shell
channel are answered with :data:`pdlib.protocol.REPLY_TYPE` messages on the same channel, so
that what the grader receives never passes through anything a cell prints.

A cell runs in the same process and could still change the machinery that answers. That cannot
be prevented, so it is made visible: at start the handler takes a snapshot of what it relies on
(the protocol module and its codec, :mod:`json`, jupyter_client's session and its packer, the
builtins the codec calls, the handler itself), and every reply lists the parts that are no
longer what they were (by identity and ``__code__``), for the grader to send to review.

Each request to call a function runs its cases in a forked child of the kernel, under a limit
for all the cases together: a case stuck in a call that cannot be interrupted (a long C call)
costs that exercise only, and nothing a case changes reaches the kernel's own state.
"""

from __future__ import annotations

import builtins
import json
import os
import select
import shutil
import signal
import sys
import time
import types

from .. import protocol

# The reply machinery's own references, bound before any cell runs: a cell that rebinds a
# name of pdlib.protocol changes nothing this module calls (the snapshot still reports it).
from ..protocol import (
    ANSWER_LIMIT,
    REPLY_TYPE,
    REQUEST_TYPE,
    Outcome,
    Refused,
    check_request,
    decode,
    encode,
    outcome_rows,
    run_cases,
    value_row,
)

#: What the reply machinery serialises with, bound when the kernel starts (before any cell).
_dumps, _loads = json.dumps, json.loads

#: Seconds beyond the cases' own limits that a forked child may take before it is killed.
FORK_SLACK = 5.0
#: Longest encoded value of one answer variable sent, in characters.
VALUE_LIMIT = 1024**2

_BUILTIN_NAMES = ("type", "isinstance", "len", "float", "int", "str", "repr", "list", "tuple",
                  "dict", "bool", "complex", "getattr", "callable", "range", "min", "max",
                  "sorted", "set", "any", "all", "iter", "next", "hasattr", "super", "object",
                  "print", "open", "Exception", "BaseException", "ValueError", "TypeError")


class _Sink:
    """A stream that keeps nothing: the forked child's stdout and stderr."""

    def write(self, text):
        return len(text)

    def flush(self):
        return None


def _codes(owner, prefix: str) -> dict:
    """``{name: (object, __code__, __defaults__)}`` of the functions defined in ``owner``."""
    found = {}
    for name, value in list(vars(owner).items()):
        func = getattr(value, "__func__", value)  # staticmethod, classmethod
        if isinstance(func, types.FunctionType):
            found[f"{prefix}.{name}"] = (value, func.__code__, func.__defaults__,
                                         func.__kwdefaults__)
    return found


class Snapshot:
    """What the reply machinery relies on, as it was when the kernel started.

    Parameters
    ----------
    kernel : ipykernel.kernelbase.Kernel
        The running kernel (its session and shell handlers are part of the snapshot).
    handler : callable
        The request handler installed in ``kernel.shell_handlers``.
    """

    def __init__(self, kernel, handler):
        import jupyter_client.session as session_module
        import numpy

        self.kernel, self.handler, self.session = kernel, handler, kernel.session
        self.modules = {m.__name__: (m, dict(vars(m))) for m in
                        (protocol, sys.modules[__name__], json, json.encoder, session_module)}
        self.functions = {}
        for name, (module, names) in self.modules.items():
            self.functions.update(_codes(module, name))
            for key, value in names.items():
                if isinstance(value, type) and value.__module__ == name:
                    self.functions.update(_codes(value, f"{name}.{key}"))
        self.builtins = {n: getattr(builtins, n) for n in _BUILTIN_NAMES}
        self.numpy = {n: getattr(numpy, n) for n in ("ndarray", "generic", "array", "dtype")}
        self.numpy_module = numpy
        self.session_parts = {n: getattr(self.session, n) for n in ("pack", "unpack", "send")}
        self.session_class = type(self.session)

    def changed(self) -> list[str]:
        """The parts changed since the snapshot, by name (empty when all are intact)."""
        found = []
        for name, (module, names) in self.modules.items():
            now = vars(module)
            found += [f"{name}.{k}" for k, v in names.items()
                      if k not in ("__builtins__",) and now.get(k, _MISSING) is not v]
        for name, (value, code, defaults, kwdefaults) in self.functions.items():
            func = getattr(value, "__func__", value)
            if (func.__code__ is not code or func.__defaults__ is not defaults
                    or func.__kwdefaults__ is not kwdefaults):
                found.append(f"{name}.__code__")
        found += [f"builtins.{n}" for n, v in self.builtins.items()
                  if vars(builtins).get(n, _MISSING) is not v]
        found += [f"numpy.{n}" for n, v in self.numpy.items()
                  if vars(self.numpy_module).get(n, _MISSING) is not v]
        for name, value in self.session_parts.items():
            now = getattr(self.session, name, _MISSING)
            if name == "send":
                same = getattr(now, "__func__", None) is getattr(value, "__func__", value)
            else:
                same = now is value
            if not same:
                found.append(f"session.{name}")
        if type(self.session) is not self.session_class or self.kernel.session is not self.session:
            found.append("kernel.session")
        if self.kernel.shell_handlers.get(REQUEST_TYPE) is not self.handler:
            found.append("the kernel's request handler")
        return sorted(set(found))


_MISSING = object()


def _run_forked(func, cases: list, timeout: float) -> dict:
    """Run the cases in a forked child; ``{"outcomes": rows, "note": str}``.

    The child writes one byte as it starts each case, then the outcomes as JSON. Each case must
    end within ``timeout`` and :data:`FORK_SLACK` seconds of its start, or the child is killed
    and every case of the exercise is too slow.
    """
    limit = timeout + FORK_SLACK
    try:
        read_fd, write_fd = os.pipe()
        pid = os.fork()
    except OSError:  # no process left to fork: run them here, under the alarm only
        return {"outcomes": outcome_rows(run_cases(func, cases, timeout)),
                "note": ""}
    if pid == 0:  # the child: run, write, leave without running anything of the parent's
        status = 0
        try:
            os.close(read_fd)
            sys.stdout = sys.stderr = _Sink()
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            def started():
                os.write(write_fd, b".")

            rows = outcome_rows(run_cases(func, cases, timeout, started))
            text = "=" + _dumps(rows, allow_nan=False)
            if len(text) > ANSWER_LIMIT:
                    text = "=" + _dumps(outcome_rows([Outcome(
                    "value", value=Refused("an answer too large to transfer"))]
                    * len(cases)))
            data = text.encode("utf-8")
            while data:
                data = data[os.write(write_fd, data):]
        except BaseException:
            status = 1
        finally:
            os._exit(status)
    os.close(write_fd)
    chunks, size, deadline, stuck = [], 0, time.monotonic() + limit, False
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                stuck = True
                break
            ready, _, _ = select.select([read_fd], [], [], left)
            if not ready:
                continue
            chunk = os.read(read_fd, 1 << 20)
            if not chunk:
                break
            if not chunks and not chunk.lstrip(b".").startswith(b"="):
                if chunk.strip(b"."):
                    stuck = True
                    break
                deadline = time.monotonic() + limit  # the next case has started
                continue
            if not chunks:
                chunk = chunk[chunk.index(b"=") + 1:]
            size += len(chunk)
            if size > ANSWER_LIMIT + 1024:
                stuck = True  # more than the child itself would write
                break
            chunks.append(chunk)
    finally:
        os.close(read_fd)
        if stuck:
            os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
    if stuck:
        note = (f"a case did not end within {limit:g} s (a call that could not be "
                f"interrupted, such as a long C call); the rest of the notebook is unaffected")
        return {"outcomes": outcome_rows([Outcome("too slow", note=note)]
                                                  * len(cases)), "note": note}
    try:
        return {"outcomes": _loads(b"".join(chunks)), "note": ""}
    except ValueError:
        signum = os.WTERMSIG(status) if os.WIFSIGNALED(status) else 0
        note = (f"the process calling the function ended by signal {signum}" if signum
                else "the process calling the function ended without an answer")
        return {"outcomes": outcome_rows(
            [Outcome("raised", error=note)] * len(cases)), "note": note}


def _value_rows(namespace: dict, names: list[str]) -> dict:
    rows = {}
    for name in names:
        row = value_row(namespace, name)
        if len(_dumps(row["value"], allow_nan=False)) > VALUE_LIMIT:
            row["value"] = encode(Refused("an answer too large to transfer"))
        rows[name] = row
    return rows


def _packer():
    """The session's packer, bound to the :func:`json.dumps` of now (a cell may replace it)."""
    from jupyter_client.session import json_default

    def pack(obj) -> bytes:
        return _dumps(obj, default=json_default, ensure_ascii=False,
                     allow_nan=False).encode("utf8", errors="surrogateescape")

    return pack


def install(kernel) -> Snapshot:
    """Install the request handler in ``kernel`` and take the snapshot it checks on each reply.

    The kernel's session packs every message with a packer of its own from now on, so that a
    cell that replaces :func:`json.dumps` changes no message (and is reported by the snapshot).
    """
    kernel.session.pack = _packer()
    namespace = kernel.shell.user_ns
    send = kernel.session.send
    state = {}

    def handle(stream, idents, msg):
        content = msg.get("content")
        reply = {"nonce": content.get("nonce") if type(content) is dict else None}
        try:
            request = check_request(content)
            if request["kind"] == "cases":
                func = namespace.get(request["name"])
                cases = [decode(c) for c in request["cases"]]
                if not callable(func):
                    reply.update(outcomes=outcome_rows(
                        [Outcome("missing")] * len(cases)), note="")
                else:
                    reply.update(_run_forked(func, cases, request["timeout"]))
            else:
                reply["values"] = _value_rows(namespace, request["names"])
        except Exception as exc:
            reply["error"] = f"{type(exc).__name__}: {exc}"[:500]
        reply["tampered"] = state["snapshot"].changed()
        send(stream, REPLY_TYPE, reply, parent=msg, ident=idents)

    kernel.shell_handlers[REQUEST_TYPE] = handle
    state["snapshot"] = Snapshot(kernel, handle)
    return state["snapshot"]


def _matplotlib_cache() -> None:
    """Copy the grader's font cache (bound read-only) where matplotlib will look for it."""
    source, target = os.environ.get("PDLIB_MPL_CACHE"), os.environ.get("MPLCONFIGDIR")
    if source and target and os.path.isdir(source):
        shutil.copytree(source, target, dirs_exist_ok=True)


def main(argv=None) -> None:
    """Start the kernel (ipykernel's command line, e.g. ``-f connection.json``), then serve."""
    from ipykernel.kernelapp import IPKernelApp

    _matplotlib_cache()
    app = IPKernelApp.instance()
    app.initialize(sys.argv[1:] if argv is None else argv)
    install(app.kernel)
    app.start()


if __name__ == "__main__":
    main()
