"""One run's cgroup: a bound on the memory and the number of tasks of every process of the run together.

Per-process resource limits bound each process, not the run: four processes
each under ``RLIMIT_AS`` held 3.2 GiB. A cgroup counts them together.

``RunCgroup.create`` makes ``<our cgroup>/<name>`` below the cgroup this
process is in, preferring cgroup v2 (``memory.max``, ``memory.swap.max`` 0,
``pids.max``) and falling back to the v1 ``memory`` and ``pids`` hierarchies
(``memory.limit_in_bytes``, ``memory.memsw.limit_in_bytes`` where swap
accounting exists, ``pids.max``), with the ``cpuacct`` hierarchy too where
it can be made: ``cpu_seconds`` is then the CPU time of every process that
was ever in the group, dead or alive (v2: ``cpu.stat``). It never raises for a machine where no
such cgroup can be made (no root, a read-only cgroupfs, a controller
missing): it returns ``None`` and a one-line reason. What holds once made:

* every process ``add``-ed (and every process it starts afterwards) is
  charged to the group; when the group needs more than ``memory_bytes`` the
  kernel reclaims and then OOM-kills inside the group, and ``fork`` fails
  once the group has ``pids`` tasks (threads count);
* ``kill_and_remove`` leaves no process of the group alive (a ``setsid``
  or double fork does not leave a cgroup) and removes its directories.

A process should be added before it allocates or forks: in v1 memory it
already holds stays charged where it was, and children it already has stay
behind. cgroup v2 is used only where the parent's ``cgroup.subtree_control``
has, or can be given, ``memory`` and ``pids``; the v2 "no internal
processes" rule means that fails in a non-root cgroup that holds processes
(ours, at least), and this module does not move the grader's own processes
to make room.

``available_cores`` reads the other limit a cgroup sets, the CPU quota of a
container, for the number of runs at a time.

>>> RunCgroup.create("grader-run-0", 2**30, 16, root="/nonexistent")[1][:15]
'not available: '
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import signal
import time
from pathlib import Path
from typing import NamedTuple

__all__ = ["RunCgroup", "available_cores"]

_KILL_SECONDS = 5.0  # how long kill_and_remove keeps trying before it gives up
_V1_CONTROLLERS = ("memory", "pids")


class _Mount(NamedTuple):
    root: str  # the part of the hierarchy mounted here ("/" unless a subtree is bind-mounted)
    point: str  # where it is mounted
    fstype: str
    options: frozenset[str]  # super options: a v1 hierarchy's controllers are among them


def _unescape(field: str) -> str:
    # mountinfo writes space, tab, newline and backslash as octal escapes.
    return re.sub(r"\\([0-7]{3})", lambda match: chr(int(match.group(1), 8)), field)


def _read(path: str) -> str:
    with open(path, encoding="utf-8", errors="replace") as stream:
        return stream.read()


def _write(path: str, text: str) -> None:
    # Never O_CREAT: a control file that the kernel did not make means this is no cgroup.
    fd = os.open(path, os.O_WRONLY)
    try:
        os.write(fd, text.encode())
    finally:
        os.close(fd)


def _mounts(text: str) -> list[_Mount]:
    mounts = []
    for line in text.splitlines():
        fields = line.split()
        if "-" not in fields:
            continue
        dash = fields.index("-")
        if dash < 5 or len(fields) < dash + 2:
            continue
        options = frozenset((fields[dash + 3] if len(fields) > dash + 3 else "").split(","))
        mounts.append(_Mount(_unescape(fields[3]), _unescape(fields[4]), fields[dash + 1], options))
    return mounts


def _own_cgroups(text: str) -> dict[str, str]:
    """This process's path in each hierarchy, by controller; "" is the v2 hierarchy."""
    paths: dict[str, str] = {}
    for line in text.splitlines():
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        hierarchy, controllers, path = parts
        if hierarchy == "0" and not controllers:
            paths[""] = path
        for controller in filter(None, controllers.split(",")):
            paths[controller] = path
    return paths


def _directory(mounts: list[_Mount], fstype: str, option: str | None, path: str, root: str) -> str | None:
    """Where ``path`` of the hierarchy is, through the first mount of it that shows that path."""
    for mount in mounts:
        if mount.fstype != fstype or (option is not None and option not in mount.options):
            continue
        base = mount.root.rstrip("/")
        if path != base and not path.startswith(base + "/"):
            continue
        directory = os.path.join(root, mount.point.lstrip("/"), path[len(base) :].lstrip("/"))
        if os.path.isdir(directory):
            return os.path.normpath(directory)
    return None


def _words(path: str) -> set[str]:
    try:
        return set(_read(path).split())
    except OSError:
        return set()


def _mib(size: int) -> str:
    return f"{size / 2**20:g} MiB"


def _remove_dirs(paths: list[str]) -> None:
    for path in reversed(paths):
        with contextlib.suppress(OSError):
            os.rmdir(path)


def _v1_cpuacct(name: str, mounts: list[_Mount], own: dict[str, str], root: str) -> str | None:
    """The run's directory in the v1 cpuacct hierarchy, made now; None where there is none (CPU is then summed)."""
    path = own.get("cpuacct")
    parent = None if path is None else _directory(mounts, "cgroup", "cpuacct", path, root)
    if parent is None:
        return None
    directory = os.path.join(parent, name)
    try:
        os.mkdir(directory)
    except OSError:
        return None
    if not os.path.isfile(os.path.join(directory, "cpuacct.usage")):
        _remove_dirs([directory])
        return None
    return directory


class RunCgroup:
    """One run's cgroup (v2: one directory; v1: one in the memory and one in the pids hierarchy)."""

    def __init__(self, version: int, memory_dir: str, pids_dir: str, cpu_dir: str | None = None) -> None:
        self.version = version
        self.memory_dir = memory_dir
        self.pids_dir = pids_dir
        self.cpu_dir = cpu_dir  # where the group's CPU time is counted (v1: cpuacct, where it can be made)

    @property
    def paths(self) -> tuple[str, ...]:
        """The group's directories (one in v2, two or three in v1)."""
        return tuple(dict.fromkeys(path for path in (self.memory_dir, self.pids_dir, self.cpu_dir) if path))

    def cpu_seconds(self) -> float | None:
        """The CPU seconds every process that was ever in the group used (dead ones too); None if not counted."""
        if self.cpu_dir is None:
            return None
        try:
            if self.version == 2:
                for line in _read(os.path.join(self.cpu_dir, "cpu.stat")).splitlines():
                    name, _, value = line.partition(" ")
                    if name == "usage_usec":
                        return int(value) / 1e6
                return None
            return int(_read(os.path.join(self.cpu_dir, "cpuacct.usage")).split()[0]) / 1e9
        except (OSError, ValueError, IndexError):
            return None

    def __repr__(self) -> str:
        return f"RunCgroup(v{self.version}, {', '.join(self.paths)})"

    @classmethod
    def create(cls, name: str, memory_bytes: int, pids: int, *, root: str = "/") -> tuple[RunCgroup | None, str]:
        """Make the group, limited to ``memory_bytes`` and ``pids`` tasks; or ``None`` and why not.

        ``root`` is where the filesystem is taken to start: ``/proc/self/...``
        and every cgroup mount point are read below it (a seam for tests).
        """
        if not name or "/" in name or name in (".", "..") or "\0" in name:
            raise ValueError(f"a cgroup name is one path component, not {name!r}")
        if memory_bytes <= 0 or pids <= 0:
            raise ValueError(f"limits must be positive, not {memory_bytes} bytes and {pids} pids")
        proc = os.path.join(root, "proc/self")
        try:
            mounts = _mounts(_read(os.path.join(proc, "mountinfo")))
            own = _own_cgroups(_read(os.path.join(proc, "cgroup")))
        except OSError as error:
            return None, f"not available: cannot read {error.filename}: {error.strerror}"
        created, why_v2 = cls._create_v2(name, memory_bytes, pids, mounts, own, root)
        if created is not None:
            return created, why_v2
        created, why_v1 = cls._create_v1(name, memory_bytes, pids, mounts, own, root)
        if created is not None:
            return created, why_v1
        return None, f"not available: {why_v2}; {why_v1}"

    @classmethod
    def _create_v2(
        cls, name: str, memory_bytes: int, pids: int, mounts: list[_Mount], own: dict[str, str], root: str
    ) -> tuple[RunCgroup | None, str]:
        if "" not in own:
            return None, "cgroup v2: this process is in no v2 cgroup"
        parent = _directory(mounts, "cgroup2", None, own[""], root)
        if parent is None:
            return None, f"cgroup v2: no mount shows {own['']}"
        needed = {"memory", "pids"}
        offered = _words(os.path.join(parent, "cgroup.controllers"))
        if not needed <= offered:
            shown = " ".join(sorted(offered)) or "none"
            return None, f"cgroup v2: {parent} offers controllers {shown}, not memory and pids"
        missing = needed - _words(os.path.join(parent, "cgroup.subtree_control"))
        if missing:
            try:
                _write(os.path.join(parent, "cgroup.subtree_control"), " ".join(f"+{c}" for c in sorted(missing)))
            except OSError as error:
                # EBUSY: a non-root cgroup with processes in it cannot also hand controllers to children.
                rule = " (it holds processes: no internal processes rule)" if error.errno == errno.EBUSY else ""
                return None, f"cgroup v2: cannot enable memory and pids below {parent}: {error.strerror}{rule}"
        directory = os.path.join(parent, name)
        try:
            os.mkdir(directory)
        except OSError as error:
            return None, f"cgroup v2: cannot create {directory}: {error.strerror}"
        try:
            _write(os.path.join(directory, "memory.max"), str(memory_bytes))
            _write(os.path.join(directory, "pids.max"), str(pids))
        except OSError as error:
            _remove_dirs([directory])
            return None, f"cgroup v2: cannot set the limits of {directory}: {error.strerror}"
        swap = ""
        with contextlib.suppress(OSError):
            # Else a run could hold memory.max in RAM and as much again in swap.
            _write(os.path.join(directory, "memory.swap.max"), "0")
            swap = ", memory.swap.max 0"
        cpu = directory if os.path.isfile(os.path.join(directory, "cpu.stat")) else None
        description = f"cgroup v2: memory.max {_mib(memory_bytes)}{swap}, pids.max {pids}"
        return cls(2, directory, directory, cpu), description

    @classmethod
    def _create_v1(
        cls, name: str, memory_bytes: int, pids: int, mounts: list[_Mount], own: dict[str, str], root: str
    ) -> tuple[RunCgroup | None, str]:
        parents = {}
        for controller in _V1_CONTROLLERS:
            path = own.get(controller)
            parent = None if path is None else _directory(mounts, "cgroup", controller, path, root)
            if parent is None:
                return None, f"cgroup v1: no {controller} hierarchy holds this process"
            parents[controller] = parent
        created: list[str] = []
        try:
            for controller in _V1_CONTROLLERS:
                directory = os.path.join(parents[controller], name)
                os.mkdir(directory)
                created.append(directory)
            memory_dir, pids_dir = created
            _write(os.path.join(memory_dir, "memory.limit_in_bytes"), str(memory_bytes))
            _write(os.path.join(pids_dir, "pids.max"), str(pids))
        except OSError as error:
            _remove_dirs(created)
            return None, f"cgroup v1: cannot create or limit {error.filename or name}: {error.strerror}"
        swap = ""
        with contextlib.suppress(OSError):
            # memory and swap together; the file exists only with swap accounting.
            _write(os.path.join(memory_dir, "memory.memsw.limit_in_bytes"), str(memory_bytes))
            swap = f", memory.memsw.limit_in_bytes {_mib(memory_bytes)}"
        description = f"cgroup v1: memory.limit_in_bytes {_mib(memory_bytes)}{swap}, pids.max {pids}"
        return cls(1, memory_dir, pids_dir, _v1_cpuacct(name, mounts, own, root)), description

    def add(self, pid: int) -> None:
        """Move process ``pid`` (all its threads) into the group; ``OSError`` if the kernel refuses."""
        for directory in self.paths:
            _write(os.path.join(directory, "cgroup.procs"), str(pid))

    def pids(self) -> list[int]:
        """The processes in the group now (in v1, in either of its directories)."""
        found: set[int] = set()
        for directory in self.paths:
            with contextlib.suppress(OSError, ValueError):
                found.update(int(word) for word in _read(os.path.join(directory, "cgroup.procs")).split())
        return sorted(found)

    def _counter(self, file: str, key: str | None = None) -> int:
        try:
            text = _read(os.path.join(self.memory_dir, file))
            if key is None:
                return int(text.split()[0])
            return sum(int(value) for name, value in (line.split() for line in text.splitlines()) if name == key)
        except (OSError, ValueError, IndexError):
            return 0

    def memory_limit_hit(self) -> bool:
        """Did the group reach its memory limit (reclaim was forced there, or the OOM killer ran)?"""
        if self.version == 2:
            return any(self._counter("memory.events", key) > 0 for key in ("max", "oom", "oom_kill"))
        # With swap accounting the memory+swap limit (set equal) may be the one met: its own counter.
        failures = self._counter("memory.failcnt") + self._counter("memory.memsw.failcnt")
        return failures > 0 or self._counter("memory.oom_control", "oom_kill") > 0

    def peak_memory_bytes(self) -> int | None:
        """The most memory the group held at once, where the kernel keeps it."""
        file = "memory.peak" if self.version == 2 else "memory.max_usage_in_bytes"
        try:
            return int(_read(os.path.join(self.memory_dir, file)).split()[0])
        except (OSError, ValueError, IndexError):
            return None

    def kill_and_remove(self) -> None:
        """Kill every process in the group and remove its directories; never raises, gives up after a few seconds."""
        deadline = time.monotonic() + _KILL_SECONDS
        cgroup_kill = os.path.join(self.memory_dir, "cgroup.kill")
        if self.version == 2 and os.path.exists(cgroup_kill):
            with contextlib.suppress(OSError):
                _write(cgroup_kill, "1")
        pause = 0.001
        while True:
            try:
                members = self.pids()
                if members:
                    self._kill(members)
                else:
                    # rmdir fails (EBUSY) until the last member has finished exiting.
                    _remove_dirs(list(self.paths))
                    if not any(os.path.isdir(path) for path in self.paths):
                        return
            except Exception:
                pass  # never raise: the caller is cleaning up after a run, and tries the rest
            if time.monotonic() > deadline:
                return
            time.sleep(pause)
            pause = min(pause * 2, 0.05)

    def _kill(self, members: list[int]) -> None:
        # A pid read from cgroup.procs may be reused by an unrelated process before it is signalled:
        # hold each process by a pidfd, then signal only those still listed after the pidfds were taken.
        handles: dict[int, int] = {}
        unheld: list[int] = []
        try:
            for pid in members:
                try:
                    handles[pid] = os.pidfd_open(pid)
                except AttributeError:
                    unheld.append(pid)  # a Python without pidfds
                except OSError as error:
                    if error.errno == errno.ENOSYS:
                        unheld.append(pid)  # a kernel before 5.3
            still = set(self.pids())
            for pid, handle in handles.items():
                if pid in still:
                    with contextlib.suppress(OSError):
                        signal.pidfd_send_signal(handle, signal.SIGKILL)
            for pid in unheld:
                if pid in still:
                    with contextlib.suppress(OSError):
                        os.kill(pid, signal.SIGKILL)
        finally:
            for handle in handles.values():
                os.close(handle)


_CGROUP_V2_CPU = Path("/sys/fs/cgroup/cpu.max")
_CGROUP_V1_QUOTA = Path("/sys/fs/cgroup/cpu/cpu.cfs_quota_us")
_CGROUP_V1_PERIOD = Path("/sys/fs/cgroup/cpu/cpu.cfs_period_us")


def _cgroup_cpus() -> float | None:
    """The CPUs the container's cgroup quota allows, or None when there is no quota."""
    try:
        if _CGROUP_V2_CPU.is_file():
            quota, period = _CGROUP_V2_CPU.read_text().split()[:2]
            return None if quota == "max" else int(quota) / int(period)
        if _CGROUP_V1_QUOTA.is_file() and _CGROUP_V1_PERIOD.is_file():
            quota_us = int(_CGROUP_V1_QUOTA.read_text())
            return None if quota_us <= 0 else quota_us / int(_CGROUP_V1_PERIOD.read_text())
    except (OSError, ValueError):
        return None
    return None


def available_cores() -> int:
    """The cores this process may use: the affinity mask, capped by a container's CPU quota.

    A container sees every core of its host in its affinity mask; running
    that many sandboxes on a one-CPU quota would make each run wait and
    fail its wall-time limit.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    quota = _cgroup_cpus()
    if quota is not None:
        cores = min(cores, max(1, int(quota + 0.5)))
    return max(1, cores)
