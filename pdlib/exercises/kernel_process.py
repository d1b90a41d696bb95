"""A kernel alone in a sandbox: the process the grader's notebook client talks to.

:class:`KernelProcess` starts ipykernel with pdlib's reply channel (:data:`KERNEL_ENTRY`) under
bubblewrap, in a cgroup where one can be made, its only writable places one tmpfs; the grader
reaches its socket files through ``/proc/<pid>/root``. Without a sandbox it starts the kernel as
a plain process (optionally as another user). The sandbox itself, its limits and its command
runner are :mod:`pdlib.exercises.sandbox`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from . import sandbox as sandboxing
from .cgroups import Cgroup, read_text
from .sandbox import (
    KERNEL_ENTRY,
    KERNEL_HOME,
    KERNEL_RUN,
    PACKAGE,
    SANDBOX_ROOT,
    Capture,
    Limits,
    SandboxUnavailable,
    bwrap_base,
    environment,
    kill_group,
    preexec_for,
    python_paths,
    sandbox_plan,
    user_tasks,
)


def _kernel_bwrap_argv(bwrap: str, limits: Limits, connection: Path, mpl_cache) -> list[str]:
    """bubblewrap's options for a kernel: as :func:`bwrap_argv`, its writable places one tmpfs."""
    argv = bwrap_base(bwrap) + ["--unsetenv", "JPY_PARENT_PID"]
    argv += ["--proc", "/proc", "--dev", "/dev",
             "--size", str(limits.disk_bytes), "--tmpfs", SANDBOX_ROOT,
             "--dir", KERNEL_HOME, "--dir", SANDBOX_ROOT + "/tmp", "--dir", KERNEL_RUN,
             "--symlink", SANDBOX_ROOT + "/tmp", "/tmp",
             "--ro-bind", str(connection), KERNEL_RUN + "/kernel.json"]
    if mpl_cache is not None:
        argv += ["--ro-bind", str(mpl_cache), SANDBOX_ROOT + "/mpl-cache"]
    for source, dest in python_paths():
        if not dest.startswith("/tmp/") and dest != "/tmp":
            argv += ["--ro-bind", source, dest]
        else:  # under the symbolic link /tmp: bound at the folder it points into
            argv += ["--ro-bind", source, SANDBOX_ROOT + dest]
    return argv + ["--remount-ro", "/dev", "--remount-ro", "/", "--chdir", KERNEL_HOME, "--"]


def kernel_environment(home: str, mpl_cache: bool) -> dict[str, str]:
    """The whole environment of a kernel whose working folder is ``home``."""
    env = environment(Path(home), {"PYTHONSAFEPATH": "1", "PYTHONPATH": str(PACKAGE.parent)})
    if mpl_cache:
        env["PDLIB_MPL_CACHE"] = (SANDBOX_ROOT + "/mpl-cache") if home == KERNEL_HOME else ""
    return env


class KernelProcess:
    """A kernel started alone in a sandbox (or, for ``--no-sandbox``, as a plain process).

    The sandbox has a cgroup (where one can be made), no network, the system and Python
    read-only and, as its only writable places, one tmpfs of ``limits.disk_bytes`` holding the
    working folder, ``/tmp`` and the kernel's socket files. The grader reaches those sockets
    through ``/proc/<pid>/root`` (:attr:`socket_folder`); nothing of the sandbox is read back.

    Parameters
    ----------
    connection : Path
        The connection file, written by the grader (bound read-only into the sandbox).
    limits : Limits
    sandbox : bool
        False starts the kernel with the grader's rights, its sockets in ``workdir``.
    workdir : Path, optional
        Without a sandbox: the working folder (a fresh temporary one of the grader's).
    mpl_cache : Path, optional
        A folder from :func:`prepare_matplotlib_cache`.

    Raises
    ------
    SandboxUnavailable
        If ``sandbox`` is true and no sandbox can be made here, or the kernel cannot start.
    """

    def __init__(self, connection: Path, limits: Limits, *, sandbox: bool = True,
                 workdir: Path | None = None, mpl_cache=None):
        self.limits, self.cgroup, self.stop_reason = limits, None, ""
        argv = [sys.executable, "-c", KERNEL_ENTRY, "-f", None,
                "--HistoryManager.enabled=False", "--IPKernelApp.trio_loop=False"]
        fds: list[int] = []
        if sandbox:
            plan = sandbox_plan()
            if not plan.ok:
                raise SandboxUnavailable(plan.reason)
            argv[4] = KERNEL_RUN + "/kernel.json"
            env = kernel_environment(KERNEL_HOME, mpl_cache is not None)
            command = _kernel_bwrap_argv(plan.bwrap, limits, connection, mpl_cache) + argv
            cwd = "/"
            try:
                self.cgroup = (Cgroup.create(limits, sandboxing.CGROUP_PREFIX)
                               if plan.cgroup else None)
                if self.cgroup is not None:
                    fds = [os.open(path, os.O_WRONLY) for path in self.cgroup.procs]
            except OSError as exc:
                raise SandboxUnavailable(f"the sandbox could not be started: {exc}") from exc
            nproc = 0 if self.cgroup is not None else user_tasks() + limits.max_processes
            preexec = preexec_for(limits, fds, self.cgroup is None, nproc)
        else:
            argv[4] = str(connection)
            env = kernel_environment(str(workdir), mpl_cache is not None)
            if mpl_cache is not None:
                env["PDLIB_MPL_CACHE"] = str(mpl_cache)
            for name in ("JUPYTER_RUNTIME_DIR", "IPYTHONDIR", "MPLCONFIGDIR"):
                Path(env[name]).mkdir(parents=True, exist_ok=True)
            command, cwd = argv, str(workdir)
            if limits.user is not None:  # the kernel's own folder is all it may write
                for path in (workdir, *workdir.rglob("*")):
                    os.lchown(path, limits.user, limits.user)
            preexec = preexec_for(limits, [], False, 0, limits.user)
        self.sandboxed = sandbox
        try:
            self.proc = subprocess.Popen(command, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                         start_new_session=True, preexec_fn=preexec)
        except (OSError, subprocess.SubprocessError) as exc:
            self.close()
            raise SandboxUnavailable(f"the kernel could not be started: {exc}") from exc
        finally:
            for fd in fds:
                os.close(fd)
        self.stderr = Capture(self.proc.stderr)
        self._inner: int | None = None

    def inner_pid(self, patience: float = 10.0) -> int | None:
        """The host pid of the process inside the sandbox (the kernel), once it exists."""
        if self._inner is not None or not self.sandboxed:
            return self._inner if self.sandboxed else self.proc.pid
        deadline = time.monotonic() + patience
        while time.monotonic() < deadline and self.proc.poll() is None:
            found = _descendant(self.proc.pid)
            if found is not None:
                self._inner = found
                return found
            time.sleep(0.01)
        return None

    def socket_folder(self) -> str:
        """Where the grader finds the kernel's socket files."""
        if not self.sandboxed:
            return ""
        pid = self.inner_pid()
        if pid is None:
            raise SandboxUnavailable("the sandbox ended before its kernel started: "
                                     + last_line(self.stderr.text()))
        return f"/proc/{pid}/root{KERNEL_RUN}"

    def alive(self) -> bool:
        """Whether the kernel's process is still running."""
        return self.proc.poll() is None

    def stalled(self) -> bool:
        """Whether the kernel is stopped (e.g. by ``SIGSTOP``) or traced, so it cannot answer."""
        pid = self.inner_pid(0.0) if self.sandboxed else self.proc.pid
        pids = [pid] + (_descendants(pid) if pid else [])
        return any(_state(p) in ("T", "t") for p in pids if p)

    def verdict(self) -> str:
        """The sandbox limit the kernel ran into, or ``""``."""
        if self.cgroup is not None:
            found = self.cgroup.verdict(self.limits)
            if found:
                return found
        if self.proc.returncode in (-signal.SIGXCPU, 128 + signal.SIGXCPU):
            return f"cpu time limit ({self.limits.cpu_seconds} s)"
        return ""

    def close(self) -> None:
        """Kill every process of the kernel and remove its cgroup."""
        proc = getattr(self, "proc", None)
        if proc is not None:
            kill_group(proc.pid)
            if self.cgroup is not None:
                self.cgroup.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=5)
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            self.stderr.join(timeout=5)
            proc.stderr.close()
        if self.cgroup is not None:
            self.cgroup.kill()
            self.cgroup.remove()
            self.cgroup = None


def _children(pid: int) -> list[int]:
    text = read_text(Path(f"/proc/{pid}/task/{pid}/children"))
    return [int(p) for p in text.split()]


def _descendant(pid: int) -> int | None:
    """The first process in the sandbox: bubblewrap's child's child (or its child)."""
    first = _children(pid)
    if not first:
        return None
    second = _children(first[0])  # bubblewrap's init in the new pid namespace runs the command
    return second[0] if second else None


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo and len(out) < 1000:
        for child in _children(todo.pop()):
            out.append(child)
            todo.append(child)
    return out


def _state(pid: int) -> str:
    text = read_text(Path(f"/proc/{pid}/stat"))
    return text.rpartition(")")[2].split()[0] if ")" in text else ""


def last_line(text: str) -> str:
    """The last line of ``text`` that is not blank (at most 300 characters)."""
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else "no message"
