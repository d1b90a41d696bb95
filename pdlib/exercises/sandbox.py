"""Run untrusted code in a sandbox: bubblewrap namespaces, a cgroup, resource limits.

The grader starts each submission's kernel, alone, as a :class:`KernelProcess`: the notebook
client stays in the grader's process and reaches the kernel's socket files through
``/proc/<pid>/root``. Inside the sandbox the kernel sees, read-only, the system (``/usr`` and a
few files of ``/etc``), the Python installation and the pdlib package folder; its only writable
places, the working folder and ``/tmp``, are one tmpfs of :attr:`Limits.disk_bytes`, in memory
and charged to the cgroup. :func:`run` runs any command the same way, with a folder of the
host's as its working folder. Either has no network but a loopback of its own, its own
``/proc`` and ``/dev``, and its own process tree, all of which ends with it.

Memory and the number of processes are limited for the whole sandbox by a fresh cgroup (v1 or
v2) where one can be made (as root, or in a cgroup delegated to the user); elsewhere memory is
limited per process (``RLIMIT_AS``) and processes per user (``RLIMIT_NPROC``). CPU time and file
size are limited per process (``RLIMIT_CPU``, ``RLIMIT_FSIZE``) everywhere.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .cgroups import Cgroup, read_text

#: The pdlib package folder (the one holding ``pdlib/__init__.py``), bound read-only at its path.
PACKAGE = Path(__file__).resolve().parents[1]

#: Bytes kept from the start of each of stdout and stderr.
OUTPUT_HEAD = 1024**2
#: Bytes kept from the end of each, after the start, so that the last lines are never lost.
OUTPUT_TAIL = 64 * 1024

#: Files and folders of ``/etc`` visible in the sandbox: what the dynamic loader, name lookup of
#: ``localhost``, fonts and ``/usr/bin`` alternatives need, and nothing secret.
ETC = ("alternatives", "fonts", "group", "host.conf", "hosts", "ld.so.cache", "ld.so.conf",
       "ld.so.conf.d", "localtime", "mime.types", "nsswitch.conf", "os-release", "passwd",
       "protocols", "services", "ssl/certs", "timezone")

#: Names of the cgroups made for each run start with this.
CGROUP_PREFIX = "pdlib-grade-"

#: Thread-count variables of numerical libraries, set to 1 in a run.
_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")


class SandboxUnavailable(RuntimeError):
    """No sandbox can be made on this machine; the message says why and what to do."""


@dataclass(frozen=True)
class Limits:
    """Limits of one run.

    Attributes
    ----------
    memory_bytes : int
        Memory of the whole sandbox, all its processes together (per process where no cgroup can
        be made).
    cpu_seconds : int
        CPU time of each process.
    max_processes : int
        Processes and threads of the whole sandbox (per user where no cgroup can be made). A
        notebook's client and kernel with numpy and matplotlib, one BLAS thread and bubblewrap's
        own 2 processes use 22.
    max_file_bytes : int
        Size of each file written.
    disk_bytes : int
        Size of the one tmpfs that holds a kernel's working folder and ``/tmp``
        (:class:`KernelProcess`); it lives in memory and is charged to the sandbox's cgroup.
    user : int or None
        Without a sandbox only: the user id the kernel runs as (the grader must be root), for a
        grader on a machine of its own without bubblewrap (Gradescope's container); its
        working folder is handed to that user.
    """

    memory_bytes: int = 2 * 1024**3
    cpu_seconds: int = 600
    max_processes: int = 64
    max_file_bytes: int = 256 * 1024**2
    disk_bytes: int = 256 * 1024**2
    user: int | None = None

    def memory_text(self) -> str:
        """The memory limit for people: ``"2.0 GiB"``, ``"512 MiB"``."""
        if self.memory_bytes >= 1024**3:
            return f"{self.memory_bytes / 1024**3:.1f} GiB"
        return f"{self.memory_bytes / 1024**2:.0f} MiB"


@dataclass
class Outcome:
    """How a run ended.

    Attributes
    ----------
    returncode : int or None
        Exit status of the command. Inside the sandbox a command killed by signal ``N`` gives
        ``128 + N`` (bubblewrap passes it on so); outside it gives ``-N``.
    stdout, stderr : str
        The output, decoded with replacement characters; of a longer one the first
        :data:`OUTPUT_HEAD` and last :data:`OUTPUT_TAIL` bytes, and a line between them.
    seconds : float
        Wall-clock time of the run.
    stopped : str
        ``""`` if the command ended by itself within its limits; else the limit that stopped it
        or that it ran into: ``"time limit"``, ``"memory limit (2.0 GiB)"``, ``"process limit
        (64)"``, ``"cpu time limit (600 s)"``.
    note : str
        How the limits were enforced when that is weaker than asked (no cgroup), else ``""``.
    """

    returncode: int | None
    stdout: str
    stderr: str
    seconds: float
    stopped: str = ""
    note: str = ""


@dataclass(frozen=True)
class Plan:
    ok: bool
    reason: str
    bwrap: str = ""
    cgroup: bool = False


def _bwrap_path() -> str | None:
    return shutil.which("bwrap") or next(
        (p for p in ("/usr/bin/bwrap", "/usr/local/bin/bwrap") if os.access(p, os.X_OK)), None)


@functools.lru_cache(maxsize=1)
def sandbox_plan() -> Plan:
    """Find out once per process whether, and how, a sandbox can be made here."""
    bwrap = _bwrap_path()
    if bwrap is None:
        return Plan(False, "bubblewrap is not installed: apt-get install bubblewrap")
    root = os.geteuid() == 0
    try:
        Cgroup.create(Limits(), CGROUP_PREFIX).remove()
        cgroup = True
    except OSError as exc:
        if root:
            return Plan(False, "the grader runs as root but cannot make a cgroup for the sandbox's "
                                f"memory and process limits ({exc}): give it a writable cgroup "
                                "hierarchy with the memory and pids controllers, or run it as an "
                                "ordinary user (memory is then limited per process)")
        cgroup = False
    # an ordinary user may make a cgroup and still not be allowed to move a process into it
    for use_cgroup in [True] if root else [True, False] if cgroup else [False]:
        failure = _probe(Plan(True, "", bwrap, use_cgroup))
        if failure is None:
            break
    if failure is not None:
        return Plan(False, failure)
    if use_cgroup:
        return Plan(True, "memory and processes are limited for the whole sandbox by a cgroup",
                     bwrap, True)
    return Plan(True, _PER_PROCESS, bwrap, False)


def _probe(plan: Plan) -> str | None:
    """Why a trivial command cannot run in the sandbox ``plan`` describes; None if it can."""
    with tempfile.TemporaryDirectory(prefix="pdlib-sandbox-probe-") as tmp:
        try:
            probe = _sandboxed(plan, [sys.executable, "-c", "pass"], Path(tmp), 60.0, Limits(),
                               environment(Path(tmp), None))
        except (OSError, subprocess.SubprocessError) as exc:
            return f"the sandbox could not be started: {exc}"
    if probe.returncode == 0:
        return None
    last = (probe.stderr.strip().splitlines() or [f"exit code {probe.returncode}"])[-1]
    hint = ""
    if "namespace" in last or "Operation not permitted" in last or "Permission denied" in last:
        hint = (" (user namespaces may be disabled: allow them with "
                "sysctl kernel.unprivileged_userns_clone=1, or run the grader as root)")
    return f"bubblewrap cannot create a sandbox here: {last}{hint}"


_PER_PROCESS = ("no cgroup can be made without root: memory is limited per process (RLIMIT_AS), "
                "not for the whole sandbox, and processes per user (RLIMIT_NPROC)")


def available() -> tuple[bool, str]:
    """Whether a sandbox can be made here.

    Returns
    -------
    ok : bool
        True if :func:`run` can sandbox a command: bubblewrap is installed, its namespaces work
        and the limits can be enforced.
    reason : str
        If not, why, in a sentence an instructor can act on. If so, how the limits hold.
    """
    plan = sandbox_plan()
    return plan.ok, plan.reason


def prepare_matplotlib_cache(folder) -> Path:
    """Build matplotlib's font cache once, into ``folder``.

    Parameters
    ----------
    folder : str or Path
        Where to build it (made if missing).

    Returns
    -------
    Path
        ``folder``, for :func:`run`'s ``mpl_cache``: each run gets a copy, never rebuilds it.

    Notes
    -----
    The cache is built by a Python of its own once per process (half a second here); later
    calls copy that first one, kept in a temporary folder removed when the process ends.
    """
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    with _BUILT_LOCK:
        if _BUILT and any(_BUILT[0].glob("fontlist-*.json")):
            shutil.copytree(_BUILT[0], folder, dirs_exist_ok=True)
            return folder
        env = environment(folder, None)
        env["MPLCONFIGDIR"] = str(folder)
        subprocess.run([sys.executable, "-c", "import matplotlib.font_manager"], cwd=folder,
                       env=env, check=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=600)
        kept = Path(tempfile.mkdtemp(prefix="pdlib-mpl-cache-"))
        atexit.register(shutil.rmtree, kept, ignore_errors=True)
        shutil.copytree(folder, kept, dirs_exist_ok=True)
        _BUILT[:] = [kept]
    return folder


#: The first font cache this process built (see :func:`prepare_matplotlib_cache`).
_BUILT: list[Path] = []
_BUILT_LOCK = threading.Lock()


def environment(workdir: Path, extra: dict | None) -> dict[str, str]:
    """The whole environment of a run: a clean minimal one, then ``extra``."""
    path = [str(Path(sys.prefix) / "bin"), "/usr/local/bin", "/usr/bin", "/bin"]
    return {"PATH": os.pathsep.join(path), "HOME": str(workdir), "LANG": "C.UTF-8",
            "TMPDIR": "/tmp", "PYTHONDONTWRITEBYTECODE": "1", "JUPYTER_PLATFORM_DIRS": "1",
            "JUPYTER_RUNTIME_DIR": str(workdir / ".jupyter" / "runtime"),
            "IPYTHONDIR": str(workdir / ".ipython"), "MPLCONFIGDIR": str(workdir / ".matplotlib"),
            **{name: "1" for name in _THREADS},
            **{str(k): str(v) for k, v in (extra or {}).items()}}


def python_paths() -> list[tuple[str, str]]:
    """(source, destination) binds that make the running Python and pdlib visible."""
    wanted = [sys.base_prefix, sys.base_exec_prefix, sys.prefix, sys.exec_prefix, str(PACKAGE),
              str(Path(sys.executable).resolve().parent)]
    paths = dict.fromkeys(os.path.abspath(p) for p in wanted)
    binds = [(os.path.realpath(p), d) for p in paths for d in {p, os.path.realpath(p)}
             if not d.startswith("/usr/")]

    def covered(bind, other):  # ``bind`` shows nothing that ``other`` does not show already
        return (bind != other and bind[1].startswith(other[1] + "/")
                and bind[0] == other[0] + bind[1][len(other[1]):])

    return [b for b in binds if not any(covered(b, o) for o in binds)]


def bwrap_base(bwrap: str) -> list[str]:
    """bubblewrap's options that every sandboxed run starts with: no namespace shared, no
    capability, and the system's programs, libraries and the :data:`ETC` files read-only."""
    argv = [bwrap, "--unshare-all", "--unshare-user", "--disable-userns", "--die-with-parent",
            "--new-session", "--cap-drop", "ALL", "--hostname", "sandbox",
            "--ro-bind", "/usr", "/usr"]
    for name in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        path = Path("/") / name
        if path.is_symlink():
            argv += ["--symlink", os.readlink(path), str(path)]
        elif path.is_dir():
            argv += ["--ro-bind", str(path), str(path)]
    for name in ETC:
        argv += ["--ro-bind-try", f"/etc/{name}", f"/etc/{name}"]
    return argv


def bwrap_argv(bwrap: str, workdir: Path, limits: Limits) -> list[str]:
    """bubblewrap's options for a run in ``workdir``."""
    argv = bwrap_base(bwrap)
    size = str(limits.memory_bytes)
    argv += ["--proc", "/proc", "--dev", "/dev", "--size", size, "--tmpfs", "/dev/shm",
             "--size", size, "--tmpfs", "/tmp"]
    # after the private /tmp, so that a Python environment or a checkout under /tmp stays visible
    for source, dest in python_paths():
        argv += ["--ro-bind", source, dest]
    return argv + ["--bind", str(workdir), str(workdir),
                   "--remount-ro", "/dev", "--remount-ro", "/", "--chdir", str(workdir), "--"]


def user_tasks() -> int:
    """How many tasks (threads included) this process's real user runs now."""
    count = 0
    for entry in filter(str.isdigit, os.listdir("/proc")):
        status = dict(line.split(":", 1) for line in read_text(Path(f"/proc/{entry}/status"))
                      .splitlines() if ":" in line)
        if status.get("Uid", "").split()[:1] == [str(os.getuid())]:
            count += int(status.get("Threads", "1"))
    return count


def preexec_for(limits: Limits, cgroup_fds: list[int], per_process: bool, nproc: int,
             user: int | None = None):
    """The function a run's first process calls before it execs: join the cgroup, set limits,
    and, given ``user``, drop every privilege to that user id."""
    rlimits = [(resource.RLIMIT_CPU, (limits.cpu_seconds, limits.cpu_seconds + 5)),
               (resource.RLIMIT_FSIZE, (limits.max_file_bytes, limits.max_file_bytes)),
               (resource.RLIMIT_CORE, (0, 0))]
    if per_process:
        rlimits += [(resource.RLIMIT_AS, (limits.memory_bytes, limits.memory_bytes)),
                    (resource.RLIMIT_NPROC, (nproc, nproc))]

    def preexec() -> None:
        pid = str(os.getpid()).encode()
        for fd in cgroup_fds:
            os.write(fd, pid)
        for which, value in rlimits:
            resource.setrlimit(which, value)
        if user is not None:
            os.setgroups([])
            os.setresgid(user, user, user)
            os.setresuid(user, user, user)

    return preexec


class Capture(threading.Thread):
    """Read a pipe to its end, keeping its start and its end."""

    def __init__(self, stream):
        super().__init__(daemon=True)
        self.stream, self.head, self.tail, self.total = stream, bytearray(), b"", 0
        self.start()

    def run(self) -> None:
        fd = self.stream.fileno()
        while True:
            try:
                chunk = os.read(fd, 65536)
            except OSError:
                chunk = b""
            if not chunk:
                break
            self.total += len(chunk)
            room = OUTPUT_HEAD - len(self.head)
            if room > 0:
                self.head += chunk[:room]
                chunk = chunk[room:]
            if chunk:
                self.tail = (self.tail + chunk)[-OUTPUT_TAIL:]

    def text(self) -> str:
        left_out = self.total - len(self.head) - len(self.tail)
        middle = f"\n[... {left_out} bytes of output left out ...]\n" if left_out > 0 else ""
        return bytes(self.head + middle.encode() + self.tail).decode("utf-8", errors="replace")


def kill_group(pgid: int) -> None:
    with contextlib.suppress(OSError):
        os.killpg(pgid, signal.SIGKILL)


def _execute(command: list[str], workdir: Path, env: dict, timeout: float, limits: Limits,
             preexec, cgroup: Cgroup | None = None) -> Outcome:
    """Run ``command`` in its own session under ``timeout``, capturing its output."""
    start = time.monotonic()
    proc = subprocess.Popen(command, cwd=workdir, env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=preexec)
    out, err = Capture(proc.stdout), Capture(proc.stderr)
    stopped = ""
    try:
        returncode = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        stopped = "time limit"
        kill_group(proc.pid)
        if cgroup is not None:
            cgroup.kill()
        returncode = proc.wait()
    seconds = time.monotonic() - start
    kill_group(proc.pid)  # whatever it left in its session
    if cgroup is not None:
        cgroup.kill()
    for capture in (out, err):
        capture.join(timeout=5)
    proc.stdout.close()
    proc.stderr.close()
    if not stopped and cgroup is not None:
        stopped = cgroup.verdict(limits)
    if not stopped and returncode in (-signal.SIGXCPU, 128 + signal.SIGXCPU):
        stopped = f"cpu time limit ({limits.cpu_seconds} s)"
    return Outcome(returncode, out.text(), err.text(), seconds, stopped)


def _sandboxed(plan: Plan, argv: list[str], workdir: Path, timeout: float, limits: Limits,
               env: dict) -> Outcome:
    """Run ``argv`` in bubblewrap, with a cgroup if ``plan`` says one can be made."""
    cgroup = Cgroup.create(limits, CGROUP_PREFIX) if plan.cgroup else None
    fds: list[int] = []
    try:
        if cgroup is not None:
            fds = [os.open(path, os.O_WRONLY) for path in cgroup.procs]
        nproc = 0 if cgroup is not None else user_tasks() + limits.max_processes
        preexec = preexec_for(limits, fds, cgroup is None, nproc)
        outcome = _execute(bwrap_argv(plan.bwrap, workdir, limits) + argv, workdir, env,
                           timeout, limits, preexec, cgroup)
        outcome.note = "" if cgroup is not None else _PER_PROCESS
        return outcome
    finally:
        for fd in fds:
            os.close(fd)
        if cgroup is not None:
            cgroup.kill()
            cgroup.remove()


def run(argv, workdir, *, timeout, limits=Limits(), env=None, sandbox=True,
        mpl_cache=None) -> Outcome:
    """Run a command in a sandbox, in ``workdir``, under limits.

    Parameters
    ----------
    argv : sequence of str
        The command, e.g. ``[sys.executable, "-c", "print(1)"]``.
    workdir : str or Path
        An existing folder: the command's working folder and ``HOME`` at its own path, and the
        only place it can write, so a results file to read back belongs in it. Treat what is
        left there as untrusted (a file may have become a symbolic link).
    timeout : float
        Seconds of wall-clock time, after which every process of the run is killed.
    limits : Limits
    env : dict, optional
        Added to the run's clean environment (``PATH``, ``HOME``, ``LANG``, ``TMPDIR``,
        ``JUPYTER_RUNTIME_DIR``, ``IPYTHONDIR`` and ``MPLCONFIGDIR`` in ``workdir``,
        ``PYTHONDONTWRITEBYTECODE=1``, one BLAS thread); nothing else of the caller's passes in.
    sandbox : bool
        False runs the command without namespaces or cgroup, still in ``workdir`` with the same
        environment, the timeout and the CPU-time and file-size limits.
    mpl_cache : str or Path, optional
        A folder from :func:`prepare_matplotlib_cache`, copied into the run's ``MPLCONFIGDIR``.

    Returns
    -------
    Outcome

    Raises
    ------
    SandboxUnavailable
        If ``sandbox`` is true and no sandbox can be made here (see :func:`available`).
    """
    workdir = Path(workdir).resolve(strict=True)
    if not workdir.is_dir():
        raise NotADirectoryError(f"workdir is not a folder: {workdir}")
    argv = [str(a) for a in argv]
    environ = environment(workdir, env)
    for name in ("JUPYTER_RUNTIME_DIR", "IPYTHONDIR", "MPLCONFIGDIR"):
        Path(environ[name]).mkdir(parents=True, exist_ok=True)
    if mpl_cache is not None:
        shutil.copytree(mpl_cache, environ["MPLCONFIGDIR"], dirs_exist_ok=True)
    if not sandbox:
        return _execute(argv, workdir, environ, timeout, limits, preexec_for(limits, [], False, 0))
    plan = sandbox_plan()
    if not plan.ok:
        raise SandboxUnavailable(plan.reason)
    try:
        return _sandboxed(plan, argv, workdir, timeout, limits, environ)
    except (OSError, subprocess.SubprocessError) as exc:
        raise SandboxUnavailable(f"the sandbox could not be started: {exc}") from exc


#: Where a kernel's sandbox keeps its one tmpfs: the working folder, /tmp and the sockets.
SANDBOX_ROOT = "/sandbox"
#: The kernel's working folder and HOME inside the sandbox.
KERNEL_HOME = SANDBOX_ROOT + "/work"
#: The folder of the kernel's socket files (and its connection file) inside the sandbox.
KERNEL_RUN = SANDBOX_ROOT + "/run"

#: How the kernel is started: ipykernel with the reply channel of pdlib (by module name, so
#: that the startup module is never the kernel's ``__main__``).
KERNEL_ENTRY = "from pdlib.exercises.startup import main; main()"
