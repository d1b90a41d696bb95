"""Run a submission's cells in a kernel alone in the sandbox, and ask that kernel for its answers.

The notebook client (nbclient) runs here, in the grader's process; only the kernel runs in the
sandbox (:class:`pdlib.exercises.kernel_process.KernelProcess`), and the two talk over ZeroMQ's
``ipc`` transport through socket files in the sandbox's own tmpfs. The grader's sockets refuse
any message larger than :data:`pdlib.protocol.MAX_MESSAGE` and keep short queues, so that what a
submission sends costs the grader bounded memory; a refused message stops the kernel, with a
note that says so.

:func:`run_notebook` runs every code cell, each under ``cell_timeout`` seconds and all of them
under ``timeout``: a cell past its limit is interrupted and reported, and the run goes on with
the next cell. A cell that cannot be interrupted (a long C call) is left out and the kernel is
started again, re-running the cells before it. Then it asks the kernel, one exercise at a time,
to call the student's function on the cases the grader drew, and for the values of the
questions' answer variables, through the requests of :mod:`pdlib.protocol` (answered by the
handler that :mod:`pdlib.exercises.startup` installs before any cell runs). Only the replies
received on the kernel's shell channel decide a grade; nothing is read back from the sandbox.
"""

from __future__ import annotations

import json
import re
import secrets
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
import zmq
import zmq.asyncio
from jupyter_client.asynchronous import AsyncKernelClient
from nbclient import NotebookClient
from nbclient.exceptions import DeadKernelError
from nbclient.util import run_sync

from .. import protocol
from . import kernel_process
from . import sandbox as sandboxing

#: Characters of cell outputs the executed notebook keeps; later outputs are left out.
OUTPUT_BUDGET = 4 * 1024**2
#: Characters kept of one output's text (the rest is cut, with a line saying so).
OUTPUT_CUT = 100_000
#: Cell errors recorded at most.
MAX_ERRORS = 1000
#: Seconds a kernel has to start and answer its first message.
START_SECONDS = 60.0
#: Seconds a kernel has, after a cell is interrupted, to show it is free again.
INTERRUPT_GRACE = 5.0
#: Seconds beyond the cases' own limits that the grader waits for a reply.
REPLY_SLACK = 15.0
#: Seconds the kernel has to send the values of the questions' answer variables.
VALUES_TIMEOUT = 30.0
#: Times the kernel is started again after a cell that could not be interrupted.
MAX_RESTARTS = 3
#: Messages each of the grader's sockets queues at most.
QUEUE = 16

_TIMEOUT = "PdlibCellTimeout"
_CELL_LINE = re.compile(r"Cell In\[(\d+)\], line (\d+)")
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


@dataclass
class Run:
    """What running a submission gave.

    Attributes
    ----------
    status : str
        ``"completed"`` (every cell ran, some perhaps cut by their limit), ``"timed out"``
        (the cells together ran past ``timeout``), ``"kernel died"``, ``"stalled"`` (the kernel
        was stopped, e.g. by ``SIGSTOP``, and answered nothing more) or ``"stopped"`` (by a
        limit of the sandbox or a refused message).
    note : str
        Why, for any status but ``"completed"``, and remarks (cells interrupted, a full disk).
    cells : dict
        ``{cell index: {"ename", "evalue", "line"}}`` of the cells that raised.
    answers : dict
        ``{exercise: protocol.Reply or None}``; None when no reply came (``why`` says why).
    values : protocol.Reply or None
        The questions' answer variables.
    why : dict
        ``{exercise or "values": reason}`` for each request that got no reply.
    tampered : list of str
        Parts of the reply machinery that a reply reported changed.
    executed : str
        The executed notebook, as JSON text.
    """

    status: str = "completed"
    note: str = ""
    cells: dict = field(default_factory=dict)
    answers: dict = field(default_factory=dict)
    values: protocol.Reply | None = None
    why: dict = field(default_factory=dict)
    tampered: list = field(default_factory=list)
    executed: str = ""
    notes: list = field(default_factory=list)


class KernelGone(Exception):
    """The kernel cannot answer any more: died, stalled or stopped; the message says which."""

    def __init__(self, status: str, message: str):
        super().__init__(message)
        self.status = status


def _error_line(content: dict, count) -> int | None:
    """The line of the cell's own code where an error was raised, from its traceback."""
    text = _ANSI.sub("", "\n".join(str(t) for t in content.get("traceback", [])))
    frames = [(int(c), int(n)) for c, n in _CELL_LINE.findall(text)]
    own = [n for c, n in frames if c == count] or [n for _, n in frames]
    if own:
        return own[-1]
    match = re.search(r"line (\d+)\)?$", str(content.get("evalue", "")))
    return int(match[1]) if match else None


def _cut(text: str) -> str:
    if len(text) <= OUTPUT_CUT:
        return text
    return text[:OUTPUT_CUT] + f"\n[... {len(text) - OUTPUT_CUT} characters left out ...]\n"


class _Client(NotebookClient):
    """nbclient's client, keeping at most :data:`OUTPUT_BUDGET` characters of outputs."""

    def __init__(self, nb, **kwargs):
        super().__init__(nb, **kwargs)
        self.budget, self.left_out = OUTPUT_BUDGET, set()

    def output(self, outs, msg, display_id, cell_index):
        """Keep an output while the budget lasts (nbclient's hook for every output message)."""
        content = msg.get("content", {})
        data = content.get("data", {}) if isinstance(content.get("data"), dict) else {}
        size = (len(str(content.get("text", ""))) + sum(len(str(v)) for v in data.values())
                + sum(len(str(t)) for t in content.get("traceback", []) or []))
        if size > self.budget:
            if cell_index not in self.left_out:
                self.left_out.add(cell_index)
                outs.append(nbformat.v4.new_output("stream", name="stderr", text=(
                    f"[output left out: the notebook's outputs passed {OUTPUT_BUDGET} "
                    f"characters]\n")))
            return None
        self.budget -= size
        if isinstance(content.get("text"), str):
            content["text"] = _cut(content["text"])
        for key, value in list(data.items()):
            if isinstance(value, str) and key.startswith("text/"):
                data[key] = _cut(value)
        return super().output(outs, msg, display_id, cell_index)


class _Manager:
    """What nbclient asks of a kernel manager: interrupt (by message) and whether it is alive."""

    def __init__(self, session: "_Session"):
        self.session = session
        self.has_kernel = True

    async def interrupt_kernel(self):
        kc = self.session.kc
        kc.control_channel.send(kc.session.msg("interrupt_request", {}))

    async def is_alive(self) -> bool:
        return self.session.box.alive() and not self.session.box.stalled()


class _Session:
    """One kernel in one sandbox, with its client."""

    def __init__(self, limits, use_sandbox: bool, mpl_cache):
        self.tmp = tempfile.TemporaryDirectory(prefix="pdlib-k-")
        folder = Path(self.tmp.name)
        key = secrets.token_hex(32)
        inside = (sandboxing.KERNEL_RUN if use_sandbox else str(folder)) + "/k"
        info = {"shell_port": 1, "iopub_port": 2, "stdin_port": 3, "control_port": 4,
                "hb_port": 5, "ip": inside, "key": key, "transport": "ipc",
                "signature_scheme": "hmac-sha256", "kernel_name": "python3"}
        connection = folder / "kernel.json"
        connection.write_text(json.dumps(info))
        connection.chmod(0o444)
        self.box = kernel_process.KernelProcess(connection, limits, sandbox=use_sandbox,
                                            workdir=folder, mpl_cache=mpl_cache)
        try:
            outside = (self.box.socket_folder() + "/k") if use_sandbox else inside
            self.context = zmq.asyncio.Context()
            self.context.setsockopt(zmq.MAXMSGSIZE, protocol.MAX_MESSAGE)
            self.context.setsockopt(zmq.RCVHWM, QUEUE)
            self.context.setsockopt(zmq.SNDHWM, QUEUE)
            self.kc = AsyncKernelClient(context=self.context)
            self.kc.load_connection_info({**info, "ip": outside})
            self.kc.start_channels(hb=False)
            plain = zmq.Context.shadow(self.context.underlying)
            self.monitors = []
            for channel in (self.kc.shell_channel, self.kc.iopub_channel):
                address = f"inproc://pdlib-monitor-{secrets.token_hex(8)}"
                channel.socket.monitor(address, zmq.EVENT_DISCONNECTED)
                monitor = plain.socket(zmq.PAIR)
                monitor.connect(address)
                self.monitors.append(monitor)
        except BaseException:
            self.box.close()
            self.tmp.cleanup()
            raise
        self.km = _Manager(self)
        self.kc.is_alive = self.km.is_alive  # what nbclient polls while a cell runs

    def refused(self) -> bool:
        """Whether one of the grader's sockets dropped its connection (a message too large)."""
        for monitor in self.monitors:
            try:
                monitor.recv_multipart(flags=zmq.NOBLOCK)
                return True
            except zmq.Again:
                continue
            except zmq.ZMQError:
                return True
        return False

    def gone(self) -> KernelGone | None:
        """Why the kernel can no longer answer, or None while it can."""
        if self.refused():
            # a kernel that ends drops its connections too: tell the two apart by its process
            deadline = time.monotonic() + 2.0
            while self.box.alive() and time.monotonic() < deadline:
                time.sleep(0.05)
            if self.box.alive():
                self.box.close()
                return KernelGone("stopped", "the kernel sent a message larger than "
                                  f"{protocol.MAX_MESSAGE // 1024**2} MiB, which the grader "
                                  "refuses; the kernel was stopped")
        if not self.box.alive():
            limit = self.box.verdict()
            if limit:
                return KernelGone("stopped", f"stopped by the sandbox: {limit}")
            last = kernel_process.last_line(self.box.stderr.text())
            return KernelGone("kernel died", f"the kernel died (exit code "
                              f"{self.box.proc.returncode}: {last})")
        if self.box.stalled():
            return KernelGone("stalled", "the kernel was stopped (a SIGSTOP or a debugger) "
                              "and answered nothing more")
        return None

    async def wait_ready(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while True:
            msg_id = self.kc.kernel_info()
            while True:
                left = min(1.0, deadline - time.monotonic())
                if left <= 0:
                    gone = self.gone()
                    raise gone or KernelGone("kernel died", "the kernel did not start within "
                                             f"{timeout:g} s: {self.box.stderr.text()[-300:]}")
                try:
                    msg = await self.kc.shell_channel.get_msg(timeout=left)
                except Exception:
                    gone = self.gone()
                    if gone:
                        raise gone from None
                    break
                if msg["parent_header"].get("msg_id") == msg_id:
                    # the iopub socket may join a little later: drain what it has
                    while True:
                        try:
                            await self.kc.iopub_channel.get_msg(timeout=0.2)
                        except Exception:
                            return

    async def request(self, content: dict, timeout: float) -> dict:
        """Send a request, wait up to ``timeout`` s for its reply; the reply's content."""
        msg = self.kc.session.msg(protocol.REQUEST_TYPE, content)
        self.kc.shell_channel.send(msg)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no reply within {timeout:g} s")
            try:
                reply = await self.kc.shell_channel.get_msg(timeout=min(left, 1.0))
            except Exception:
                gone = self.gone()
                if gone:
                    raise gone from None
                continue
            if (reply["parent_header"].get("msg_id") == msg["header"]["msg_id"]
                    and reply["header"].get("msg_type") == protocol.REPLY_TYPE):
                return reply["content"]

    async def responsive(self, timeout: float) -> bool:
        """Whether the kernel answers a request for its info within ``timeout`` s."""
        msg_id = self.kc.kernel_info()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                msg = await self.kc.shell_channel.get_msg(timeout=0.5)
            except Exception:
                if self.gone():
                    return False
                continue
            if msg["parent_header"].get("msg_id") == msg_id:
                return True
        return False

    def close(self) -> None:
        try:
            self.kc.stop_channels()
            for monitor in self.monitors:
                monitor.close(linger=0)
            self.context.destroy(linger=0)
        finally:
            self.box.close()
            self.tmp.cleanup()


async def _run_cells(session: _Session, client: _Client, nb, skip: dict, run: Run,
                     deadline: float, cell_timeout: float) -> int | None:
    """Run the code cells not in ``skip``; the index of one that could not be interrupted."""
    client.kc, client.km = session.kc, session.km
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        if index in skip:
            cell.outputs = [nbformat.v4.new_output("stream", name="stderr", text=skip[index])]
            continue
        left = deadline - time.monotonic()
        if left <= 0:
            run.status = "timed out"
            run.notes.append(f"the cells ran past their limit together (--timeout); cell {index} "
                             "and those after it were not run")
            return None
        limit = min(cell_timeout, left)
        client.timeout = max(1, int(limit + 0.999))
        client.error_on_timeout = {"ename": _TIMEOUT, "evalue": f"{limit:g}", "traceback": []}
        timed_out = {"hit": False}
        client.on_cell_error = _on_error(run, timed_out)
        try:
            await client.async_execute_cell(cell, index)
        except DeadKernelError:
            raise session.gone() or KernelGone("kernel died", "the kernel died") from None
        gone = session.gone()
        if gone:
            raise gone
        if timed_out["hit"]:
            cause = ("--cell-timeout" if limit == cell_timeout else "--timeout")
            cell.outputs.append(nbformat.v4.new_output("stream", name="stderr", text=(
                f"[this cell ran past its limit of {limit:g} s ({cause}) and was interrupted]\n")))
            if not await session.responsive(INTERRUPT_GRACE):
                gone = session.gone()
                if gone:
                    raise gone
                return index
            run.notes.append(f"cell {index} ran past its limit of {limit:g} s and was "
                             "interrupted")
    return None


def _on_error(run: Run, timed_out: dict):
    def on_error(cell, cell_index, execute_reply):
        content = execute_reply.get("content", {})
        if content.get("ename") == _TIMEOUT:
            timed_out["hit"] = True
            return
        if len(run.cells) < MAX_ERRORS:
            run.cells.setdefault(cell_index, {
                "ename": str(content.get("ename", ""))[:200],
                "evalue": re.sub(r" \([^()]*\.py, line \d+\)$", "",
                                 str(content.get("evalue", "")))[:1000],
                "line": _error_line(content, cell.get("execution_count"))})
        if content.get("ename") == "OSError" and "No space left" in str(content.get("evalue")):
            note = "a cell filled the sandbox's disk (--disk): its write failed inside the sandbox"
            if note not in run.notes:
                run.notes.append(note)
    return on_error


async def _start(limits, use_sandbox, mpl_cache) -> _Session:
    session = _Session(limits, use_sandbox, mpl_cache)
    try:
        await session.wait_ready(START_SECONDS)
    except BaseException:
        session.close()
        raise
    return session


async def _run(nb, cases: dict, question_names: list, *, limits, use_sandbox, mpl_cache,
               timeout, cell_timeout, case_timeout) -> Run:
    run = Run()
    budget = protocol.Budget(protocol.SUBMISSION_ITEMS)
    deadline = time.monotonic() + timeout
    skip: dict[int, str] = {}
    client = _Client(nb, timeout=max(1, int(cell_timeout)), kernel_name="python3",
                     allow_errors=True, record_timing=False, interrupt_on_timeout=True,
                     iopub_timeout=2, resources={"metadata": {"path": None}})
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    session = None
    pending = list(cases)
    try:
        for attempt in range(MAX_RESTARTS + 1):
            began = time.monotonic()
            session = await _start(limits, use_sandbox, mpl_cache)
            if attempt == 0:  # --timeout is for the cells: the kernel's start is not theirs
                deadline = time.monotonic() + timeout
            else:
                deadline += time.monotonic() - began
            client.budget, client.left_out = OUTPUT_BUDGET, set()
            run.cells.clear()
            stuck = await _run_cells(session, client, nb, skip, run, deadline, cell_timeout)
            if stuck is None:
                break
            skip[stuck] = ("[left out: this cell ran past its limit and could not be "
                           "interrupted; the kernel was started again without it]\n")
            run.notes.append(f"cell {stuck} could not be interrupted: the kernel was started "
                             "again and the cells before it run again, without it")
            session.close()
            session = None
            deadline += time.monotonic() - began  # running the cells again is the grader's time
            began = time.monotonic()
        else:
            run.status = "timed out"
        if session is None:
            session = await _start(limits, use_sandbox, mpl_cache)
        while pending:
            name = pending.pop(0)
            request = protocol.cases_request(secrets.token_hex(16), name, cases[name],
                                             case_timeout)
            wait = len(cases[name]) * case_timeout + REPLY_SLACK
            try:
                content = await session.request(request, wait)
            except TimeoutError:
                run.answers[name] = None
                run.why[name] = (f"no answer within {wait:g} s: a case could not be "
                                 "interrupted; the kernel was started again for the rest")
                session.close()
                session = None
                session = await _restart(limits, use_sandbox, mpl_cache, client, nb, skip, run,
                                         cell_timeout)
                continue
            _read(run, name, content, request, budget)
        if question_names:
            request = protocol.values_request(secrets.token_hex(16), question_names)
            try:
                content = await session.request(request, VALUES_TIMEOUT)
                _read(run, "values", content, request, budget)
            except TimeoutError:
                run.why["values"] = f"no answer within {VALUES_TIMEOUT:g} s"
    except (KernelGone, Exception) as exc:
        if not isinstance(exc, KernelGone):  # a message nbclient could not take
            if isinstance(exc, sandboxing.SandboxUnavailable):
                raise
            exc = KernelGone("stopped", "the kernel sent a message the grader could not read "
                             f"({type(exc).__name__}: {str(exc)[:200]}); the kernel was stopped")
        run.status = exc.status
        run.notes.append(str(exc))
        for name in pending:
            run.why.setdefault(name, str(exc))
        run.why.setdefault("values", str(exc))
    finally:
        if session is not None:
            session.close()
    run.note = "; ".join(dict.fromkeys(run.notes))
    run.executed = nbformat.writes(nb)
    return run


async def _restart(limits, use_sandbox, mpl_cache, client, nb, skip, run, cell_timeout):
    """A fresh kernel with the notebook's cells run again (their errors already recorded)."""
    session = await _start(limits, use_sandbox, mpl_cache)
    copy = nbformat.from_dict(json.loads(nbformat.writes(nb)))
    spare = Run()
    await _run_cells(session, _Client(copy, timeout=client.timeout, kernel_name="python3",
                                      allow_errors=True, record_timing=False,
                                      interrupt_on_timeout=True, iopub_timeout=2),
                     copy, skip, spare, time.monotonic() + 600, cell_timeout)
    return session


def _read(run: Run, name: str, content, request: dict, budget: protocol.Budget) -> None:
    try:
        if type(content) is dict and content.get("error"):
            raise ValueError(f"the kernel could not answer: {content['error']}")
        reply = protocol.read_reply(content, request, budget)
    except (ValueError, TypeError, KeyError, OverflowError, RecursionError) as exc:
        if name == "values":
            run.values = None
        else:
            run.answers[name] = None
        run.why[name] = f"the answer could not be read ({str(exc)[:200]})"
        return
    for part in reply.tampered:
        if part not in run.tampered:
            run.tampered.append(part)
    if name == "values":
        run.values = reply
    else:
        run.answers[name] = reply


def run_notebook(nb, cases: dict, question_names: list, *, limits=None, use_sandbox=True,
                 mpl_cache=None, timeout: float = 120.0, cell_timeout: float = 60.0,
                 case_timeout: float = 3.0) -> Run:
    """Run a submission in a kernel alone in a sandbox, and collect its answers.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The submission (its outputs are replaced by those of this run).
    cases : dict
        ``{exercise: [encoded argument list, ...]}``, drawn by the grader.
    question_names : list of str
        The answer variables whose values are asked for.
    limits : pdlib.exercises.sandbox.Limits, optional
    use_sandbox : bool
    mpl_cache : path, optional
    timeout, cell_timeout : float
        Seconds for all the cells together, and for each cell.
    case_timeout : float
        Seconds for each case of an exercise.

    Returns
    -------
    Run

    Raises
    ------
    pdlib.exercises.sandbox.SandboxUnavailable
        If no sandbox can be made, or a kernel cannot be started in it.
    """
    limits = limits or sandboxing.Limits()
    return run_sync(_run)(nb, cases, question_names, limits=limits, use_sandbox=use_sandbox,
                          mpl_cache=mpl_cache, timeout=timeout, cell_timeout=cell_timeout,
                          case_timeout=case_timeout)


__all__ = ["Run", "run_notebook", "OUTPUT_BUDGET", "MAX_ERRORS"]
