"""The cgroups a sandbox is charged to: memory and processes for a whole sandbox, v1 or v2.

:class:`Cgroup` makes a fresh child of the grader's own cgroup (as root, or where one is
delegated to the user), limits it, tells why it stopped (:meth:`Cgroup.verdict`), kills what is
left in it and removes it. :mod:`pdlib.exercises.sandbox` puts each sandbox in one; the
``limits`` arguments are its :class:`~pdlib.exercises.sandbox.Limits`.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import time
import uuid
from pathlib import Path


def _cgroup_mounts() -> tuple[dict[str, tuple[str, str]], tuple[str, str] | None]:
    """The v1 mounts of the memory and pids controllers and the v2 mount, as (point, root)."""
    v1: dict[str, tuple[str, str]] = {}
    v2 = None
    for line in read_text(Path("/proc/self/mountinfo")).splitlines():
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
    lines = [line.split(":", 2) for line in read_text(Path("/proc/self/cgroup")).splitlines()]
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
    pairs = [line.split(" ", 1) for line in read_text(path).splitlines() if " " in line]
    return {key: int(value) for key, value in pairs if value.strip().isdigit()}


_OPTIONAL = {"memory.memsw.limit_in_bytes", "memory.swap.max"}


class Cgroup:
    """A fresh cgroup for one run, with the run's memory and process limits."""

    def __init__(self, version: int, dirs: dict[str, Path]):
        self.version, self.dirs = version, dirs  # v1: {"memory": .., "pids": ..}; v2: {"": ..}

    @classmethod
    def create(cls, limits, prefix: str) -> "Cgroup":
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
                      and {"memory", "pids"}
                      <= set(read_text(p / "cgroup.subtree_control").split())]
            if not usable:
                raise OSError("the cgroup2 hierarchy has no memory and pids controllers "
                              "delegated to this process's cgroup or those above it")
            group, places = cls(2, {}), {"": usable[:1]}
            settings = [("", "memory.max", limits.memory_bytes), ("", "memory.swap.max", 0),
                        ("", "pids.max", limits.max_processes)]
        else:
            raise OSError("no cgroup hierarchy with the memory and pids controllers is mounted")
        name = prefix + uuid.uuid4().hex
        try:
            for key, parents in places.items():
                group.dirs[key] = _make_child(parents, name)
            for key, file, value in settings:  # the swap limits exist only where swap is counted
                if file not in _OPTIONAL or (group.dirs[key] / file).exists():
                    write_text(group.dirs[key] / file, value)
        except OSError:
            group.remove()
            raise
        return group

    @property
    def procs(self) -> list[Path]:
        """The ``cgroup.procs`` files a process joins."""
        return [folder / "cgroup.procs" for folder in self.dirs.values()]

    def verdict(self, limits) -> str:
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
            write_text(self.dirs[""] / "cgroup.kill", 1, quiet=True)
        deadline = time.monotonic() + patience
        while time.monotonic() < deadline:
            pids = {int(p) for f in self.procs for p in read_text(f).split()}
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


def read_text(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def write_text(path: Path, value, quiet: bool = False) -> None:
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
