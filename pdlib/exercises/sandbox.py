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

import contextlib
import functools
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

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


def _cgroup_mounts() -> tuple[dict[str, tuple[str, str]], tuple[str, str] | None]:
    """The v1 mounts of the memory and pids controllers and the v2 mount, as (point, root)."""
    v1: dict[str, tuple[str, str]] = {}
    v2 = None
    for line in _read(Path("/proc/self/mountinfo")).splitlines():
        left, _, right = line.partition(" - ")
        fields, extra = left.split(), right.split()
        if len(fields) < 5 or len(extra) < 3:
            continue
        root, point = (re.sub(r"\\([0-7]{3})", lambda m: chr(int(m[1], 8)), f) for f in fields[3:5])
        if extra[0] == "cgroup":
            for controller in ("memory", "pids"):
                if controller in extra[2].split(","):
                    v1.setdefault(controller, (point, root))
        elif extra[0] == "cgroup2" and v2 is None:
            v2 = (point, root)
    return v1, v2


def _own_cgroups() -> dict[str, str]:
    """This process's cgroup per v1 controller, and its v2 cgroup under the key ``""``."""
    lines = [line.split(":", 2) for line in _read(Path("/proc/self/cgroup")).splitlines()]
    return {c: path for _, controllers, path in lines for c in (controllers.split(",") or [""])}


def _host_dir(mount: tuple[str, str], path: str | None) -> Path:
    """The folder of cgroup ``path`` in a hierarchy mounted at ``mount``; its top if unknown."""
    point, root = mount
    inside = root == "/" or path == root or (path or "").startswith(root + "/")
    if path is None or ".." in path.split("/") or not inside:
        return Path(point)
    folder = Path(point) / path[len(root.rstrip("/")):].lstrip("/")
    return folder if folder.is_dir() else Path(point)


def _counters(path: Path) -> dict[str, int]:
    """A flat-keyed cgroup file (``key value`` lines) as a dict; empty if unreadable."""
    pairs = [line.split(" ", 1) for line in _read(path).splitlines() if " " in line]
    return {key: int(value) for key, value in pairs if value.strip().isdigit()}


_OPTIONAL = {"memory.memsw.limit_in_bytes", "memory.swap.max"}


class _Cgroup:
    """A fresh cgroup for one run, with the run's memory and process limits."""

    def __init__(self, version: int, dirs: dict[str, Path]):
        self.version, self.dirs = version, dirs  # v1: {"memory": .., "pids": ..}; v2: {"": ..}

    @classmethod
    def create(cls, limits: Limits) -> "_Cgroup":
        """Make the cgroup, nested in this process's own where possible.

        Raises
        ------
        OSError
            If none can be made here; the message says why.
        """
        v1, v2 = _cgroup_mounts()
        own = _own_cgroups()
        if "memory" in v1 and "pids" in v1:
            group = cls(1, {})
            places = {c: [_host_dir(v1[c], own.get(c)), Path(v1[c][0])] for c in ("memory", "pids")}
            settings = [("memory", "memory.limit_in_bytes", limits.memory_bytes),
                        ("memory", "memory.memsw.limit_in_bytes", limits.memory_bytes),
                        ("pids", "pids.max", limits.max_processes)]
        elif v2 is not None:
            folder, top = _host_dir(v2, own.get("")), Path(v2[0])
            usable = [p for p in [folder, *folder.parents] if top in (p, *p.parents)
                      and {"memory", "pids"} <= set(_read(p / "cgroup.subtree_control").split())]
            if not usable:
                raise OSError("the cgroup2 hierarchy has no memory and pids controllers "
                              "delegated to this process's cgroup or those above it")
            group, places = cls(2, {}), {"": usable[:1]}
            settings = [("", "memory.max", limits.memory_bytes), ("", "memory.swap.max", 0),
                        ("", "pids.max", limits.max_processes)]
        else:
            raise OSError("no cgroup hierarchy with the memory and pids controllers is mounted")
        name = CGROUP_PREFIX + uuid.uuid4().hex
        try:
            for key, parents in places.items():
                group.dirs[key] = _make_child(parents, name)
            for key, file, value in settings:  # the swap limits exist only where swap is counted
                if file not in _OPTIONAL or (group.dirs[key] / file).exists():
                    _write(group.dirs[key] / file, value)
        except OSError:
            group.remove()
            raise
        return group

    @property
    def procs(self) -> list[Path]:
        """The ``cgroup.procs`` files a process joins."""
        return [folder / "cgroup.procs" for folder in self.dirs.values()]

    def verdict(self, limits: Limits) -> str:
        """The limit the run ran into, or ``""``."""
        memory, pids = (self.dirs.get(c, self.dirs.get("")) for c in ("memory", "pids"))
        events = "memory.oom_control" if self.version == 1 else "memory.events"
        if _counters(memory / events).get("oom_kill", 0):
            return f"memory limit ({limits.memory_text()})"
        if _counters(pids / "pids.events").get("max", 0):
            return f"process limit ({limits.max_processes})"
        return ""

    def kill(self, patience: float = 5.0) -> None:
        """Kill every process in the cgroup and wait until it is empty."""
        if self.version == 2 and (self.dirs[""] / "cgroup.kill").exists():
            _write(self.dirs[""] / "cgroup.kill", 1, quiet=True)
        deadline = time.monotonic() + patience
        while time.monotonic() < deadline:
            pids = {int(p) for f in self.procs for p in _read(f).split()}
            if not pids:
                return
            for pid in pids:
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGKILL)
            time.sleep(0.02)

    def remove(self, patience: float = 5.0) -> None:
        """Remove the cgroup's folders (retrying while its last processes are reaped)."""
        deadline = time.monotonic() + patience
        for folder in self.dirs.values():
            while folder.exists():
                try:
                    folder.rmdir()
                except OSError:
                    if time.monotonic() > deadline:
                        break
                    time.sleep(0.02)


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def _write(path: Path, value, quiet: bool = False) -> None:
    try:
        path.write_text(str(value))
    except OSError:
        if not quiet:
            raise


def _make_child(parents: list[Path], name: str) -> Path:
    """Make folder ``name`` in the first of ``parents`` that allows it; its path."""
    error: OSError | None = None
    for parent in dict.fromkeys(parents):
        try:
            (parent / name).mkdir()
            return parent / name
        except OSError as exc:
            error = error or exc
    raise error or OSError(f"cannot make cgroup {name}")


@dataclass(frozen=True)
class _Plan:
    ok: bool
    reason: str
    bwrap: str = ""
    cgroup: bool = False


def _bwrap_path() -> str | None:
    return shutil.which("bwrap") or next(
        (p for p in ("/usr/bin/bwrap", "/usr/local/bin/bwrap") if os.access(p, os.X_OK)), None)


@functools.lru_cache(maxsize=1)
def _plan() -> _Plan:
    """Find out once per process whether, and how, a sandbox can be made here."""
    bwrap = _bwrap_path()
    if bwrap is None:
        return _Plan(False, "bubblewrap is not installed: apt-get install bubblewrap")
    root = os.geteuid() == 0
    try:
        _Cgroup.create(Limits()).remove()
        cgroup = True
    except OSError as exc:
        if root:
            return _Plan(False, "the grader runs as root but cannot make a cgroup for the sandbox's "
                                f"memory and process limits ({exc}): give it a writable cgroup "
                                "hierarchy with the memory and pids controllers, or run it as an "
                                "ordinary user (memory is then limited per process)")
        cgroup = False
    # an ordinary user may make a cgroup and still not be allowed to move a process into it
    for use_cgroup in [True] if root else [True, False] if cgroup else [False]:
        failure = _probe(_Plan(True, "", bwrap, use_cgroup))
        if failure is None:
            break
    if failure is not None:
        return _Plan(False, failure)
    if use_cgroup:
        return _Plan(True, "memory and processes are limited for the whole sandbox by a cgroup",
                     bwrap, True)
    return _Plan(True, _PER_PROCESS, bwrap, False)


def _probe(plan: _Plan) -> str | None:
    """Why a trivial command cannot run in the sandbox ``plan`` describes; None if it can."""
    with tempfile.TemporaryDirectory(prefix="pdlib-sandbox-probe-") as tmp:
        try:
            probe = _sandboxed(plan, [sys.executable, "-c", "pass"], Path(tmp), 60.0, Limits(),
                               _environment(Path(tmp), None))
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
    plan = _plan()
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
    """
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    env = _environment(folder, None)
    env["MPLCONFIGDIR"] = str(folder)
    subprocess.run([sys.executable, "-c", "import matplotlib.font_manager"], cwd=folder, env=env,
                   check=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=600)
    return folder


def _environment(workdir: Path, extra: dict | None) -> dict[str, str]:
    """The whole environment of a run: a clean minimal one, then ``extra``."""
    path = [str(Path(sys.prefix) / "bin"), "/usr/local/bin", "/usr/bin", "/bin"]
    return {"PATH": os.pathsep.join(path), "HOME": str(workdir), "LANG": "C.UTF-8",
            "TMPDIR": "/tmp", "PYTHONDONTWRITEBYTECODE": "1", "JUPYTER_PLATFORM_DIRS": "1",
            "JUPYTER_RUNTIME_DIR": str(workdir / ".jupyter" / "runtime"),
            "IPYTHONDIR": str(workdir / ".ipython"), "MPLCONFIGDIR": str(workdir / ".matplotlib"),
            **{name: "1" for name in _THREADS}, **{str(k): str(v) for k, v in (extra or {}).items()}}


def _python_paths() -> list[tuple[str, str]]:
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


def _bwrap_argv(bwrap: str, workdir: Path, limits: Limits) -> list[str]:
    """bubblewrap's options for a run in ``workdir``."""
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
    size = str(limits.memory_bytes)
    argv += ["--proc", "/proc", "--dev", "/dev", "--size", size, "--tmpfs", "/dev/shm",
             "--size", size, "--tmpfs", "/tmp"]
    # after the private /tmp, so that a Python environment or a checkout under /tmp stays visible
    for source, dest in _python_paths():
        argv += ["--ro-bind", source, dest]
    return argv + ["--bind", str(workdir), str(workdir),
                   "--remount-ro", "/dev", "--remount-ro", "/", "--chdir", str(workdir), "--"]


def _user_tasks() -> int:
    """How many tasks (threads included) this process's real user runs now."""
    count = 0
    for entry in filter(str.isdigit, os.listdir("/proc")):
        status = dict(line.split(":", 1) for line in _read(Path(f"/proc/{entry}/status"))
                      .splitlines() if ":" in line)
        if status.get("Uid", "").split()[:1] == [str(os.getuid())]:
            count += int(status.get("Threads", "1"))
    return count


def _preexec(limits: Limits, cgroup_fds: list[int], per_process: bool, nproc: int,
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


class _Capture(threading.Thread):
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


def _kill_group(pgid: int) -> None:
    with contextlib.suppress(OSError):
        os.killpg(pgid, signal.SIGKILL)


def _execute(command: list[str], workdir: Path, env: dict, timeout: float, limits: Limits,
             preexec, cgroup: _Cgroup | None = None) -> Outcome:
    """Run ``command`` in its own session under ``timeout``, capturing its output."""
    start = time.monotonic()
    proc = subprocess.Popen(command, cwd=workdir, env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=preexec)
    out, err = _Capture(proc.stdout), _Capture(proc.stderr)
    stopped = ""
    try:
        returncode = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        stopped = "time limit"
        _kill_group(proc.pid)
        if cgroup is not None:
            cgroup.kill()
        returncode = proc.wait()
    seconds = time.monotonic() - start
    _kill_group(proc.pid)  # whatever it left in its session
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


def _sandboxed(plan: _Plan, argv: list[str], workdir: Path, timeout: float, limits: Limits,
               env: dict) -> Outcome:
    """Run ``argv`` in bubblewrap, with a cgroup if ``plan`` says one can be made."""
    cgroup = _Cgroup.create(limits) if plan.cgroup else None
    fds: list[int] = []
    try:
        if cgroup is not None:
            fds = [os.open(path, os.O_WRONLY) for path in cgroup.procs]
        nproc = 0 if cgroup is not None else _user_tasks() + limits.max_processes
        preexec = _preexec(limits, fds, cgroup is None, nproc)
        outcome = _execute(_bwrap_argv(plan.bwrap, workdir, limits) + argv, workdir, env,
                           timeout, limits, preexec, cgroup)
        outcome.note = "" if cgroup is not None else _PER_PROCESS
        return outcome
    finally:
        for fd in fds:
            os.close(fd)
        if cgroup is not None:
            cgroup.kill()
            cgroup.remove()


def run(argv, workdir, *, timeout, limits=Limits(), env=None, sandbox=True, mpl_cache=None) -> Outcome:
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
    environ = _environment(workdir, env)
    for name in ("JUPYTER_RUNTIME_DIR", "IPYTHONDIR", "MPLCONFIGDIR"):
        Path(environ[name]).mkdir(parents=True, exist_ok=True)
    if mpl_cache is not None:
        shutil.copytree(mpl_cache, environ["MPLCONFIGDIR"], dirs_exist_ok=True)
    if not sandbox:
        return _execute(argv, workdir, environ, timeout, limits, _preexec(limits, [], False, 0))
    plan = _plan()
    if not plan.ok:
        raise SandboxUnavailable(plan.reason)
    try:
        return _sandboxed(plan, argv, workdir, timeout, limits, environ)
    except (OSError, subprocess.SubprocessError) as exc:
        raise SandboxUnavailable(f"the sandbox could not be started: {exc}") from exc


# --- a kernel alone in the sandbox -----------------------------------------------------------

#: Where a kernel's sandbox keeps its one tmpfs: the working folder, /tmp and the sockets.
SANDBOX_ROOT = "/sandbox"
#: The kernel's working folder and HOME inside the sandbox.
KERNEL_HOME = SANDBOX_ROOT + "/work"
#: The folder of the kernel's socket files (and its connection file) inside the sandbox.
KERNEL_RUN = SANDBOX_ROOT + "/run"

#: How the kernel is started: ipykernel with the reply channel of pdlib (by module name, so
#: that the startup module is never the kernel's ``__main__``).
KERNEL_ENTRY = "from pdlib.exercises.startup import main; main()"


def _kernel_bwrap_argv(bwrap: str, limits: Limits, connection: Path, mpl_cache) -> list[str]:
    """bubblewrap's options for a kernel: as :func:`_bwrap_argv`, its writable places one tmpfs."""
    argv = [bwrap, "--unshare-all", "--unshare-user", "--disable-userns", "--die-with-parent",
            "--new-session", "--cap-drop", "ALL", "--hostname", "sandbox",
            "--unsetenv", "JPY_PARENT_PID", "--ro-bind", "/usr", "/usr"]
    for name in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        path = Path("/") / name
        if path.is_symlink():
            argv += ["--symlink", os.readlink(path), str(path)]
        elif path.is_dir():
            argv += ["--ro-bind", str(path), str(path)]
    for name in ETC:
        argv += ["--ro-bind-try", f"/etc/{name}", f"/etc/{name}"]
    argv += ["--proc", "/proc", "--dev", "/dev",
             "--size", str(limits.disk_bytes), "--tmpfs", SANDBOX_ROOT,
             "--dir", KERNEL_HOME, "--dir", SANDBOX_ROOT + "/tmp", "--dir", KERNEL_RUN,
             "--symlink", SANDBOX_ROOT + "/tmp", "/tmp",
             "--ro-bind", str(connection), KERNEL_RUN + "/kernel.json"]
    if mpl_cache is not None:
        argv += ["--ro-bind", str(mpl_cache), SANDBOX_ROOT + "/mpl-cache"]
    for source, dest in _python_paths():
        if not dest.startswith("/tmp/") and dest != "/tmp":
            argv += ["--ro-bind", source, dest]
        else:  # under the symbolic link /tmp: bound at the folder it points into
            argv += ["--ro-bind", source, SANDBOX_ROOT + dest]
    return argv + ["--remount-ro", "/dev", "--remount-ro", "/", "--chdir", KERNEL_HOME, "--"]


def kernel_environment(home: str, mpl_cache: bool) -> dict[str, str]:
    """The whole environment of a kernel whose working folder is ``home``."""
    env = _environment(Path(home), {"PYTHONSAFEPATH": "1", "PYTHONPATH": str(PACKAGE.parent)})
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
            plan = _plan()
            if not plan.ok:
                raise SandboxUnavailable(plan.reason)
            argv[4] = KERNEL_RUN + "/kernel.json"
            env = kernel_environment(KERNEL_HOME, mpl_cache is not None)
            command = _kernel_bwrap_argv(plan.bwrap, limits, connection, mpl_cache) + argv
            cwd = "/"
            try:
                self.cgroup = _Cgroup.create(limits) if plan.cgroup else None
                if self.cgroup is not None:
                    fds = [os.open(path, os.O_WRONLY) for path in self.cgroup.procs]
            except OSError as exc:
                raise SandboxUnavailable(f"the sandbox could not be started: {exc}") from exc
            nproc = 0 if self.cgroup is not None else _user_tasks() + limits.max_processes
            preexec = _preexec(limits, fds, self.cgroup is None, nproc)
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
            preexec = _preexec(limits, [], False, 0, limits.user)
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
        self.stderr = _Capture(self.proc.stderr)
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
            _kill_group(proc.pid)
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
    text = _read(Path(f"/proc/{pid}/task/{pid}/children"))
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
    text = _read(Path(f"/proc/{pid}/stat"))
    return text.rpartition(")")[2].split()[0] if ")" in text else ""


def last_line(text: str) -> str:
    """The last line of ``text`` that is not blank (at most 300 characters)."""
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else "no message"
