"""The sandbox that graded notebooks run in: what it lets through and what it holds back.

Every attack here is a small bounded program run inside the sandbox, and the only address any of
them reaches for is this machine's loopback (a UDP ``connect`` to a documentation address, which
sends nothing, checks that there is no route out). Without a sandbox on this machine the tests
are skipped, unless ``PDLIB_REQUIRE_SANDBOX=1`` makes that a failure.
"""

from __future__ import annotations

import glob
import json
import os
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

import nbformat
import pytest
from helpers import require_sandbox

from pdlib.exercises import sandbox
from pdlib.exercises.sandbox import Limits, available, prepare_matplotlib_cache, run

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", autouse=True)
def _sandbox_here():
    require_sandbox()


@pytest.fixture
def workdir(tmp_path):
    folder = tmp_path / "work"
    folder.mkdir()
    return folder


@pytest.fixture(scope="module")
def mpl_cache(tmp_path_factory):
    return prepare_matplotlib_cache(tmp_path_factory.mktemp("mpl-cache"))


def py(code: str, workdir, *args, timeout: float = 30, **kwargs):
    """Run a Python program in the sandbox (or not, with ``sandbox=False``)."""
    return run([sys.executable, "-c", code, *args], workdir, timeout=timeout, **kwargs)


def running(marker: str) -> list[int]:
    """Host processes whose command line holds ``marker``."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) != os.getpid():
            try:
                if marker.encode() in Path(f"/proc/{entry}/cmdline").read_bytes():
                    found.append(int(entry))
            except OSError:
                pass
    return found


def cgroups(prefix: str) -> list[str]:
    """The cgroups whose names start with ``prefix``, in any hierarchy."""
    return glob.glob(f"/sys/fs/cgroup/**/{prefix}*", recursive=True)


def test_numpy_and_matplotlib_work_and_the_font_cache_is_reused(tmp_path, mpl_cache):
    code = ("import numpy, matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt\n"
            "plt.plot(numpy.arange(3)); plt.savefig('f.png'); print('ok')")
    (font_list,) = mpl_cache.glob("fontlist-*.json")
    for attempt in range(2):
        work = tmp_path / f"work{attempt}"
        work.mkdir()
        out = py(code, work, mpl_cache=mpl_cache)
        assert out.returncode == 0, out.stderr
        assert out.stdout == "ok\n" and (work / "f.png").exists()
        assert "building the font cache" not in out.stderr
        copied = work / ".matplotlib" / font_list.name
        assert copied.stat().st_mtime_ns == font_list.stat().st_mtime_ns  # used, not rebuilt
    assert out.seconds < 3, f"second run took {out.seconds:.1f} s"


def test_a_later_font_cache_is_a_copy_of_the_first_without_a_new_python(tmp_path, mpl_cache,
                                                                         monkeypatch):
    def no_python(*args, **kwargs):
        raise AssertionError(f"the font cache was built again: {args}")

    monkeypatch.setattr(sandbox.subprocess, "run", no_python)
    again = prepare_matplotlib_cache(tmp_path / "again")
    (first,) = mpl_cache.glob("fontlist-*.json")
    (copy,) = again.glob("fontlist-*.json")
    assert copy.name == first.name and copy.read_bytes() == first.read_bytes()


@pytest.fixture
def host_server():
    """A TCP server on the host's loopback that accepts for a few seconds; its port."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.2)
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            try:
                conn, _ = server.accept()
                conn.close()
            except OSError:
                pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join(timeout=5)
    server.close()


NETWORK = """
import errno, socket, sys
port = int(sys.argv[1])
try:
    socket.create_connection(("127.0.0.1", port), timeout=2).close()
    print("host: connected")
except OSError as exc:
    print("host:", type(exc).__name__)
udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
try:
    udp.connect(("192.0.2.1", 53))  # picks a route; sends nothing
    print("route: found")
except OSError as exc:
    print("route:", errno.errorcode.get(exc.errno))
print("interfaces:", [name for _, name in socket.if_nameindex()])
inner = socket.create_server(("127.0.0.1", 0))
socket.create_connection(inner.getsockname(), timeout=2).close()
print("own loopback: works")
"""


def test_no_network_but_its_own_loopback(workdir, host_server):
    out = py(NETWORK, workdir, str(host_server))
    assert out.returncode == 0, out.stderr
    assert "host: ConnectionRefusedError" in out.stdout
    assert "route: ENETUNREACH" in out.stdout
    assert "interfaces: ['lo']" in out.stdout
    assert "own loopback: works" in out.stdout
    outside = py(NETWORK, workdir, str(host_server), sandbox=False)
    assert "host: connected" in outside.stdout  # the server was there to be refused


FILES = """
import json, os, sys
seen = {p: os.path.exists(p) for p in json.loads(sys.argv[1])}
written = {}
for p in json.loads(sys.argv[2]):
    try:
        with open(p, "w") as f:
            f.write("x")
        written[p] = True
    except OSError as exc:
        written[p] = type(exc).__name__
print(json.dumps({"seen": seen, "written": written, "root": sorted(os.listdir("/root"))}))
"""


def test_only_the_workdir_is_writable_and_nothing_else_of_the_host_is_seen(tmp_path, workdir):
    other = tmp_path / "other"
    other.mkdir()
    (other / "alice.ipynb").write_text("other submission")
    host_tmp = Path("/tmp") / f"pdlib-sandbox-{uuid.uuid4().hex}"
    host_tmp.write_text("host")
    inside_tmp = f"/tmp/pdlib-sandbox-inside-{uuid.uuid4().hex}"
    hidden = [ROOT / "exercises", ROOT / ".git", ROOT / "chapters", other, other / "alice.ipynb",
              host_tmp, "/etc/shadow", "/root/.bashrc", "/sys/fs/cgroup"]
    blocked = [sandbox.PACKAGE / "x", "/usr/x", Path(sys.base_prefix) / "x", Path(sys.prefix) / "x",
               "/etc/x", "/x", "/dev/x"]
    try:
        out = py(FILES, workdir,
                 json.dumps([str(p) for p in hidden] + [str(sandbox.PACKAGE / "__init__.py")]),
                 json.dumps([str(p) for p in blocked] + [str(workdir / "ok.txt"), inside_tmp]))
    finally:
        host_tmp.unlink()
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert not any(report["seen"][str(p)] for p in hidden), report["seen"]
    assert report["seen"][str(sandbox.PACKAGE / "__init__.py")]
    assert all(report["written"][str(p)] in ("OSError", "PermissionError")
               for p in blocked), report["written"]
    assert not any(Path(p).exists() for p in blocked)
    assert (report["written"][str(workdir / "ok.txt")] is True
            and (workdir / "ok.txt").read_text() == "x")
    assert report["written"][inside_tmp] is True and not Path(inside_tmp).exists()  # a private /tmp
    assert report["root"] == [".pyenv"] or not str(sys.base_prefix).startswith("/root/")


MEMORY = """
import sys
chunks = []
for i in range(16):
    chunks.append(b"\\1" * (256 << 20))  # 4 GiB in all, every page touched
    print(len(chunks), flush=True)
"""


def test_memory_is_limited_for_the_whole_sandbox(workdir):
    limits = Limits(memory_bytes=512 * 1024**2)
    out = py(MEMORY, workdir, limits=limits)
    assert out.returncode != 0
    assert out.stopped == "memory limit (512 MiB)" or "MemoryError" in out.stderr, out
    assert int((out.stdout.split() or ["0"])[-1]) < 16
    assert py("print('still fine')", workdir).stdout == "still fine\n"


def test_memory_per_process_without_a_cgroup(workdir):
    ok, _ = available()
    plan = sandbox.Plan(ok, "", sandbox._bwrap_path() or "", cgroup=False)
    limits = Limits(memory_bytes=512 * 1024**2)
    out = sandbox._sandboxed(plan, [sys.executable, "-c", MEMORY], workdir, 30, limits,
                             sandbox.environment(workdir, None))
    assert "MemoryError" in out.stderr, out
    assert "per process" in out.note


FORKS = """
import os, sys, time
children = 0
try:
    for i in range(300):
        if os.fork() == 0:
            time.sleep(20)
            os._exit(0)
        children += 1
    print("forked", children)
except BlockingIOError:
    print("refused after", children, flush=True)
"""


def test_processes_are_limited_and_none_is_left(workdir, monkeypatch):
    marker = f"pdlib-sandbox-forks-{uuid.uuid4().hex}"
    monkeypatch.setattr(sandbox, "CGROUP_PREFIX", f"{marker}-")  # this run's cgroups, by name
    out = py(FORKS, workdir, marker, limits=Limits(max_processes=32))
    assert out.stdout.startswith("refused after"), out
    assert int(out.stdout.split()[-1]) < 32
    assert out.stopped == "process limit (32)"
    time.sleep(0.2)
    assert running(marker) == []
    assert cgroups(marker) == []


SLEEPER = """
import os, time
if os.fork() == 0:
    os.setsid()  # a child that leaves the session is still ended with the sandbox
    time.sleep(60)
time.sleep(60)
"""


@pytest.mark.parametrize("in_sandbox", [True, False], ids=["sandbox", "no-sandbox"])
def test_the_timeout_stops_every_process(workdir, in_sandbox):
    marker = f"pdlib-sandbox-sleep-{uuid.uuid4().hex}"
    start = time.monotonic()
    out = py(SLEEPER if in_sandbox else "import time; time.sleep(60)", workdir, marker, timeout=2,
             sandbox=in_sandbox)
    assert out.stopped == "time limit"
    assert time.monotonic() - start < 5 and out.seconds < 5
    time.sleep(0.2)
    assert running(marker) == []


def test_a_huge_output_is_cut(workdir):
    code = ("import sys\nsys.stdout.write('x' * 50_000_000 + '\\nlast line\\n')\n"
            "sys.stderr.write('e' * 5_000_000)")
    out = py(code, workdir)
    assert out.returncode == 0
    assert out.stdout.startswith("x" * 1000) and len(out.stdout) < 2 * 1024**2
    assert "bytes of output left out" in out.stdout
    assert out.stdout.splitlines()[-1] == "last line"
    assert out.stderr.startswith("e") and len(out.stderr) < 2 * 1024**2


def test_the_environment_is_clean(workdir, monkeypatch):
    monkeypatch.setenv("PDLIB_SANDBOX_SECRET", "hunter2")
    code = "import json, os; print(json.dumps(dict(os.environ)))"
    for in_sandbox in (True, False):
        env = json.loads(py(code, workdir, env={"PDLIB_EXTRA": "yes"}, sandbox=in_sandbox).stdout)
        assert "hunter2" not in json.dumps(env) and "PDLIB_SANDBOX_SECRET" not in env
        assert env["PDLIB_EXTRA"] == "yes"
        assert env["HOME"] == str(workdir) and env["OPENBLAS_NUM_THREADS"] == "1"
        assert env["MPLCONFIGDIR"].startswith(str(workdir))


def test_without_the_sandbox_argv_runs_in_workdir(workdir):
    out = py("import os; print(os.getcwd()); print(os.path.exists(os.sys.argv[1]))", workdir,
             str(ROOT / "exercises"), sandbox=False)
    assert out.returncode == 0 and out.stopped == ""
    assert out.stdout.splitlines() == [str(workdir), str((ROOT / "exercises").exists())]




def test_without_bubblewrap_the_reason_says_what_to_install(workdir, monkeypatch):
    monkeypatch.setattr(sandbox, "_bwrap_path", lambda: None)
    sandbox.sandbox_plan.cache_clear()
    try:
        assert available() == (False, "bubblewrap is not installed: apt-get install bubblewrap")
        with pytest.raises(sandbox.SandboxUnavailable, match="apt-get install bubblewrap"):
            py("pass", workdir)
        assert py("print(1)", workdir, sandbox=False).stdout == "1\n"
    finally:
        monkeypatch.undo()
        sandbox.sandbox_plan.cache_clear()
    assert available()[0]


def test_an_environment_under_tmp_stays_visible_behind_the_private_tmp():
    """A checkout (and its .venv) under /tmp is bound after the private /tmp, not hidden by it."""
    argv = sandbox.bwrap_argv("bwrap", Path("/tmp/pdlib-grade-x"), sandbox.Limits())
    tmpfs = argv.index("/tmp", argv.index("--tmpfs", argv.index("/dev/shm")))
    binds = [i for i, a in enumerate(argv)
             if a == "--ro-bind" and argv[i + 2] == os.path.abspath(sys.prefix)]
    assert binds and all(i > tmpfs for i in binds)
    assert argv.index("--bind") > tmpfs


# --- a kernel alone in the sandbox -------------------------------------------------------------

KERNEL_PROBE = r'''
import json, os
procs = {}
for entry in os.listdir("/proc"):
    if entry.isdigit():
        try:
            procs[entry] = open(f"/proc/{entry}/cmdline", "rb").read().replace(b"\0", b" ").decode()
        except OSError:
            pass
stat = os.statvfs(".")
tmp = os.statvfs("/tmp")
written, failure = 0, ""
try:
    with open("/tmp/fill.bin", "wb") as fh:
        while written < 64 << 20:
            fh.write(b"x" * (1 << 20))
            fh.flush()
            written += 1 << 20
except OSError as exc:
    failure = f"{type(exc).__name__}: {exc}"
free_after = os.statvfs(".").f_bavail * os.statvfs(".").f_frsize
print(json.dumps({"cwd": os.getcwd(), "home": os.environ["HOME"], "procs": procs,
                  "size": stat.f_blocks * stat.f_frsize, "same": stat.f_fsid == tmp.f_fsid,
                  "written": written, "failure": failure, "free_after": free_after,
                  "run": sorted(os.listdir("/sandbox/run"))}))
'''


def _kernel_run(source: str, **kwargs):
    from pdlib.exercises.kernel import run_notebook

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(source)])
    run = run_notebook(nb, {}, [], **kwargs)
    return run, nb


def test_only_the_kernel_runs_in_the_sandbox_on_one_sized_tmpfs(tmp_path):
    limits = Limits(disk_bytes=32 * 1024**2)
    run, nb = _kernel_run(KERNEL_PROBE, limits=limits, timeout=120, cell_timeout=60)
    assert run.status == "completed", run.note
    (output,) = [o for o in nb.cells[0].outputs if o.output_type == "stream"]
    seen = json.loads(output.text)
    assert seen["cwd"] == seen["home"] == sandbox.KERNEL_HOME
    # the client is not in the sandbox: its only processes are bubblewrap's and the kernel
    commands = list(seen["procs"].values())
    assert len(commands) <= 3, commands
    assert any(sandbox.KERNEL_ENTRY in c for c in commands), commands
    assert not any("nbclient" in c or "pytest" in c for c in commands), commands
    # the working folder and /tmp are one tmpfs of the size asked for; a full one fails inside
    assert seen["same"] and 30 * 1024**2 <= seen["size"] <= 33 * 1024**2, seen
    assert seen["written"] < 33 * 1024**2 and "No space left" in seen["failure"], seen
    assert seen["run"] == ["k-1", "k-2", "k-3", "k-4", "k-5", "kernel.json"], seen
    assert not list(Path("/tmp").glob("fill.bin"))


def test_a_kernel_has_no_network(host_server):
    port = host_server
    source = (f"import socket\ntry:\n    socket.create_connection(('127.0.0.1', {port}), 2)\n"
              "    print('reached')\nexcept OSError as exc:\n    print('refused', exc)")
    run, nb = _kernel_run(source, timeout=60, cell_timeout=30)
    assert run.status == "completed", run.note
    text = "".join(o.get("text", "") for o in nb.cells[0].outputs)
    assert text.startswith("refused"), text


def test_a_kernel_without_a_sandbox_still_answers(tmp_path):
    from pdlib import protocol
    from pdlib.exercises.kernel import run_notebook

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("def f(x):\n    return 2 * x\n"
                                                                   "answer = 'b'")])
    run = run_notebook(nb, {"f": [protocol.encode([1.5])]}, ["answer"], use_sandbox=False,
                       timeout=60)
    assert run.status == "completed", run.note
    assert [o.value for o in run.answers["f"].outcomes] == [3.0]
    assert run.values.values == {"answer": (True, "b")} and run.tampered == []
