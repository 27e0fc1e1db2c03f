"""The bubblewrap jail a submission runs in, and the choice of sandbox mode.

``jail_argv`` builds the ``bwrap`` command line of one run. The jail's root
is an empty tmpfs holding, read-only, only what the run needs:

* the interpreter's binary, its shared library and its standard library
  (its ``site-packages`` is covered by an empty tmpfs), the system's
  shared-library directories and ``/etc/ld.so.cache``;
* ``JAIL_PACKAGES`` from the grader's site-packages (numpy, Pillow) with
  the shared libraries their wheels carry, under ``/kit/site``;
* the kit's runtime modules under ``/kit``: ``mapping_assignment/`` and the
  core and the few grader modules of the child side (``JAIL_KIT_PATHS``); never the
  reference solutions, the tests, the cases or their expected outputs.

The submission's files and the case's input reach the child through its
settings on stdin and are written into ``/tmp``, a size-limited tmpfs that
disappears with the jail. ``/proc`` is that of the jail's own PID
namespace, with what the whole machine shares (``/proc/sys``, ``/proc/stat``,
``/proc/loadavg``, ``/proc/meminfo`` and the like, and the first process's
mount table) covered by empty files (``_proc_masks``); ``/dev`` holds
``JAIL_DEVICES`` only (no pty), there is no ``/sys`` and no home
directory, and the environment is cleared.

Namespaces: user, PID, IPC, network, UTS and cgroup, ``--die-with-parent``,
``--new-session``, every capability dropped, no nested user namespace
(``--disable-userns`` where bubblewrap has it) and a seccomp filter
(``--seccomp``, ``mapkit.grader.sandbox.seccomp_filter``). As root, the user namespace
maps the jail's root to root (so bubblewrap can reach an interpreter under
``/root``) and uid 1000 to the run's own unprivileged uid; the child keeps
only CAP_SETUID and CAP_SETGID until it drops to uid 1000 before the
submission exists in it. Without root, bubblewrap maps uid 1000 to the
grader's user, with no capability at all.

``SandboxMode`` names the three ways a run can be isolated; ``choose_mode``
picks one: bubblewrap where it works, else a dedicated uid as root, else
none (``mapkit.grader.sandbox.run`` then refuses hidden cases unless told otherwise).
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
import sysconfig
from enum import Enum
from importlib.util import find_spec
from pathlib import Path
from typing import Literal, NamedTuple

from mapkit.grader import config
from mapkit.grader.sandbox.seccomp_filter import program

__all__ = [
    "JAIL_DEVICES",
    "JAIL_ENVIRONMENT",
    "JAIL_KIT",
    "JAIL_KIT_PATHS",
    "JAIL_SITE",
    "JAIL_UID",
    "JAIL_WORKDIR",
    "MODE_NAMES",
    "MODE_VARIABLE",
    "Bind",
    "ModeChoice",
    "SandboxMode",
    "choose_mode",
    "jail_argv",
    "processes_in_pid_namespace",
    "requested_mode",
    "runtime_binds",
    "seccomp_pipe",
]

JAIL_KIT = "/kit"  # the kit's runtime modules inside the jail
JAIL_SITE = "/kit/site"  # the third-party packages the kit imports
JAIL_WORKDIR = "/tmp/submission"  # the submission's directory inside the jail
JAIL_UID = 1000  # the submission's uid and gid inside the jail
# The child's side of the grader: what a run needs to report, nothing that scores.
JAIL_KIT_PATHS = (
    "mapping_assignment",
    "mapkit/__init__.py",
    "mapkit/core",
    "mapkit/grader/__init__.py",
    "mapkit/grader/config.py",
    "mapkit/grader/errors.py",  # child_limits' IsolationError derives from the sandbox's and the grader's bases
    "mapkit/grader/sandbox/__init__.py",
    "mapkit/grader/sandbox/child.py",
    "mapkit/grader/sandbox/child_limits.py",
    "mapkit/grader/sandbox/errors.py",
    "mapkit/grader/sandbox/seccomp_filter.py",
)
# The whole environment inside the jail: one BLAS thread, so numpy starts no threads of its own.
JAIL_ENVIRONMENT = {
    "LANG": "C.UTF-8",
    "PATH": "/usr/bin:/bin",
    **{name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")},
}
# The only devices in the jail's /dev (no pty, no ptmx: opening ptys moves a machine-wide counter).
JAIL_DEVICES = ("null", "zero", "random", "urandom")
# /proc entries of the whole machine, not of the jail's namespaces, covered by an empty tmpfs or file:
# counters another run moves (CPU ticks, memory, interrupts, locks, ptys, keys) and what names host paths.
# Readable by the jail's user and moved by what other runs do; each costs bubblewrap a mount (about half a
# millisecond), so files only root may read (slabinfo, timer_list) or that never change (modules) are left.
_PROC_SHARED_FOLDERS = ("sys", "pressure")
_PROC_SHARED_FILES = (
    "stat",
    "loadavg",
    "meminfo",
    "vmstat",
    "zoneinfo",
    "buddyinfo",
    "swaps",
    "uptime",
    "interrupts",
    "softirqs",
    "diskstats",
    "schedstat",
    "locks",
    "keys",
    "key-users",
    "cpuinfo",
)
BWRAP_INSTALL_HINT = "install bubblewrap (Debian/Ubuntu: apt install bubblewrap)"

ModeName = Literal["auto", "bubblewrap", "dedicated-uid", "unsandboxed"]


class SandboxMode(str, Enum):
    """How a run is isolated."""

    BUBBLEWRAP = "bubblewrap"  # a jail of its own: allow-list root, namespaces, every process dies with it
    DEDICATED_UID = "dedicated-uid"  # root without namespaces: an unprivileged uid of its own, cleaned up after
    UNSANDBOXED = "unsandboxed"  # the grader's own user: limits only; hidden cases are refused by default


class ModeChoice(NamedTuple):
    mode: SandboxMode
    note: str  # "" when bubblewrap runs; else one line: why not, and how to fix it


class Bind(NamedTuple):
    """One read-only bind mount: ``source`` on the host appears at ``target`` in the jail."""

    source: str
    target: str


def _library_dirs() -> list[str]:
    """The system's shared-library directories (resolved, existing, no duplicates)."""
    multiarch = sysconfig.get_config_var("MULTIARCH") or ""
    arch = [f"/lib/{multiarch}", f"/usr/lib/{multiarch}"] if multiarch else ["/lib", "/usr/lib"]
    found: list[str] = []
    for candidate in ["/lib64", "/usr/lib64", *arch]:
        real = os.path.realpath(candidate)
        if os.path.isdir(real) and real not in found:
            found.append(real)
    return found


def _package_binds(names: tuple[str, ...]) -> list[Bind]:
    binds: list[Bind] = []
    for name in names:
        spec = find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            continue
        package = os.path.realpath(next(iter(spec.submodule_search_locations)))
        binds.append(Bind(package, f"{JAIL_SITE}/{name}"))
        site = os.path.dirname(package)
        # Wheels vendor their shared libraries beside the package (numpy.libs, pillow.libs),
        # found through a relative RPATH, so they keep their place next to it.
        for entry in sorted(os.listdir(site)):
            if entry.endswith(".libs") and os.path.isdir(os.path.join(site, entry)):
                bind = Bind(os.path.join(site, entry), f"{JAIL_SITE}/{entry}")
                if bind not in binds:
                    binds.append(bind)
    return binds


def _interpreter_binds() -> tuple[list[Bind], list[str]]:
    """The interpreter's binary, shared library and standard library; and the folders to cover."""
    binary = os.path.realpath(sys.executable)
    stdlib = os.path.realpath(os.path.dirname(os.__file__))
    binds = [Bind(binary, binary), Bind(stdlib, stdlib)]
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    library = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY") or ""
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and libdir and library:
        path = os.path.join(libdir, library)
        if os.path.isfile(path) and not any(path.startswith(d + "/") for d in _library_dirs()):
            binds.append(Bind(os.path.realpath(path), path))
    covered = [os.path.join(stdlib, "site-packages"), os.path.join(stdlib, "dist-packages")]
    return binds, [path for path in covered if os.path.isdir(path)]


def runtime_binds(kit_root: Path) -> tuple[list[Bind], list[str]]:
    """Every read-only bind of the jail, and the folders inside them covered by an empty tmpfs.

    ``kit_root`` is the folder holding ``mapping_assignment/`` and ``mapkit/``.
    """
    binds = [Bind(path, path) for path in _library_dirs()]
    if os.path.isfile("/etc/ld.so.cache"):
        binds.append(Bind("/etc/ld.so.cache", "/etc/ld.so.cache"))
    interpreter, covered = _interpreter_binds()
    binds += interpreter
    binds += _package_binds(config.JAIL_PACKAGES)
    binds += [Bind(str(kit_root / path), f"{JAIL_KIT}/{path}") for path in JAIL_KIT_PATHS]
    return binds, covered


def _parents(path: str) -> list[str]:
    parts = Path(path).parts[1:-1]
    return ["/" + "/".join(parts[: index + 1]) for index in range(len(parts))]


def jail_argv(
    kit_root: Path,
    as_root: bool,
    info_fd: int,
    block_fd: int | None,
    command: list[str],
    bwrap: str = "bwrap",
    seccomp_fd: int | None = None,
) -> list[str]:
    """The ``bwrap`` command line that runs ``command`` in a jail of its own.

    As root, ``block_fd`` holds the jail until the grader has written its
    uid map (``--userns-block-fd``); ``info_fd`` gets the jail's pid and
    namespaces as JSON; ``seccomp_fd`` holds the seccomp filter bubblewrap
    loads before it starts ``command`` (``mapkit.grader.sandbox.seccomp_filter``).
    """
    binds, covered = runtime_binds(kit_root)
    # --as-pid-1: the child is the namespace's first process, so bubblewrap waits for it and its CPU time
    # reaches the grader, and when it dies the kernel kills every process left in the namespace.
    argv = [bwrap, "--unshare-all", "--unshare-user", "--die-with-parent", "--new-session", "--as-pid-1"]
    argv += ["--cap-drop", "ALL"]
    if block_fd is None and _bwrap_disables_userns(bwrap):
        # A second wall behind the filter's: no nested user namespace at all. bubblewrap refuses it beside
        # --userns-block-fd, which the root grader needs to map the run's uid: there the filter alone holds.
        argv.append("--disable-userns")
    if seccomp_fd is not None:
        argv += ["--seccomp", str(seccomp_fd)]
    if as_root:
        # The child drops to JAIL_UID itself; these two capabilities exist only until then.
        argv += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
        if block_fd is not None:
            argv += ["--userns-block-fd", str(block_fd)]
    else:
        argv += ["--uid", str(JAIL_UID), "--gid", str(JAIL_UID)]
    argv += ["--info-fd", str(info_fd), "--hostname", "jail", "--clearenv", "--chdir", "/"]
    for name, value in sorted(JAIL_ENVIRONMENT.items()):
        argv += ["--setenv", name, value]
    made: set[str] = set()
    for bind in binds:
        for parent in _parents(bind.target):
            if parent not in made:
                # bubblewrap would copy a locked parent's mode (/root is 0700); the jail's own are open.
                argv += ["--perms", "0755", "--dir", parent]
                made.add(parent)
        argv += ["--ro-bind", bind.source, bind.target]
        made.add(bind.target)
    for folder in covered:
        argv += ["--perms", "0555", "--size", "4096", "--tmpfs", folder, "--remount-ro", folder]
    for link in ("/bin", "/lib", "/lib64", "/sbin"):
        if os.path.islink(link) and link not in made:
            argv += ["--symlink", os.readlink(link), link]
    argv += ["--proc", "/proc", *_proc_masks()]
    argv += ["--perms", "0755", "--dir", "/dev"]
    for device in JAIL_DEVICES:
        argv += ["--dev-bind", f"/dev/{device}", f"/dev/{device}"]
    argv += ["--perms", "1777", "--size", str(config.JAIL_TMP_BYTES), "--tmpfs", "/tmp"]
    argv += ["--perms", "1777", "--size", str(config.JAIL_SHM_BYTES), "--tmpfs", "/dev/shm"]
    argv += ["--remount-ro", "/"]
    return [*argv, "--", *command]


def _proc_masks() -> list[str]:
    """bubblewrap options that cover the jail's /proc files shared with the whole machine.

    A machine-wide counter (ptys opened, CPU ticks, free memory, interrupts,
    file locks) is a channel from one run to another running at the same
    time; an empty file or folder is read in its place. What does not exist
    on this kernel is left out (bubblewrap cannot make a file in /proc).
    """
    options: list[str] = []
    for name in _PROC_SHARED_FOLDERS:
        if os.path.isdir(f"/proc/{name}"):
            options += [
                "--perms",
                "0555",
                "--size",
                "4096",
                "--tmpfs",
                f"/proc/{name}",
                "--remount-ro",
                f"/proc/{name}",
            ]
    for name in _PROC_SHARED_FILES:
        if os.path.isfile(f"/proc/{name}"):
            options += ["--ro-bind", "/dev/null", f"/proc/{name}"]
    # The first process's own mount table names the host folders the jail binds: during bubblewrap's setup
    # /proc/self is the process that becomes the child (--as-pid-1), pid 1.
    for name in ("mountinfo", "mounts", "mountstats"):
        options += ["--ro-bind", "/dev/null", f"/proc/1/{name}"]
    return options


@functools.lru_cache(maxsize=4)
def _bwrap_disables_userns(bwrap: str) -> bool:
    """Whether this bubblewrap has ``--disable-userns`` (0.8.0 and later)."""
    try:
        said = subprocess.run([bwrap, "--help"], capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return False
    return "--disable-userns" in said.stdout + said.stderr


def seccomp_pipe() -> int | None:
    """A pipe's read end holding the jail's seccomp filter, for ``--seccomp``; None on a machine it does not know.

    ``keyctl`` stays allowed here: the child joins a keyring of its own, then loads the whole filter itself.
    """
    filter_bytes = program(with_keyctl=False)
    if filter_bytes is None:
        return None
    read_end, write_end = os.pipe()
    try:
        os.write(write_end, filter_bytes)  # a few hundred bytes: far below a pipe's buffer
    finally:
        os.close(write_end)
    return read_end


def processes_in_pid_namespace(namespace: int) -> list[int]:
    """The live processes (not zombies) of the PID namespace with inode ``namespace``, by host pid."""
    found = []
    wanted = f"pid:[{namespace}]"
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            if os.readlink(f"{entry.path}/ns/pid") != wanted:
                continue
            state = Path(entry.path, "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue  # it ended while we looked
        if state not in ("Z", "X"):
            found.append(int(entry.name))
    return sorted(found)


def _probe(bwrap: str, kit_root: Path, as_root: bool) -> str:
    """'' when a jail starts and runs Python here; else bubblewrap's own words."""
    read_end, write_end = os.pipe()
    filter_fd = seccomp_pipe()
    try:
        command = [os.path.realpath(sys.executable), "-I", "-S", "-c", "pass"]
        argv = jail_argv(kit_root, as_root, write_end, None, command, bwrap, filter_fd)
        try:
            result = subprocess.run(
                argv,
                pass_fds=(write_end,) if filter_fd is None else (write_end, filter_fd),
                stdin=subprocess.DEVNULL,
                capture_output=True,
                timeout=30,
                check=False,
            )
        except (OSError, subprocess.SubprocessError) as error:
            return str(error)
        if result.returncode == 0:
            return ""
        text = result.stderr.decode("utf-8", "replace").strip().splitlines()
        return text[-1] if text else f"bwrap exited with code {result.returncode}"
    finally:
        os.close(read_end)
        os.close(write_end)
        if filter_fd is not None:
            os.close(filter_fd)


@functools.lru_cache(maxsize=4)
def _bubblewrap_problem(kit_root: Path, as_root: bool) -> str:
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        return f"bubblewrap is not installed; {BWRAP_INSTALL_HINT}"
    problem = _probe(bwrap, kit_root, as_root)
    if problem:
        return (
            f"bubblewrap cannot start a jail here ({problem}); allow user namespaces "
            "(a container needs CAP_SYS_ADMIN or a seccomp profile that permits them)"
        )
    return ""


MODE_VARIABLE = "GRADER_SANDBOX"  # an environment variable that picks the mode, as --sandbox does
MODE_NAMES: tuple[ModeName, ...] = ("auto", "bubblewrap", "dedicated-uid", "unsandboxed")


def requested_mode() -> ModeName:
    """The mode $GRADER_SANDBOX asks for ("auto" when unset); ``ValueError`` for an unknown one."""
    value = os.environ.get(MODE_VARIABLE, "auto") or "auto"
    for name in MODE_NAMES:
        if value == name:
            return name
    raise ValueError(f"{MODE_VARIABLE}={value!r} is not a sandbox mode; use one of {', '.join(MODE_NAMES)}")


def choose_mode(requested: ModeName, kit_root: Path) -> ModeChoice:
    """The sandbox mode to use: ``requested``, or for "auto" the strongest that works here.

    A requested bubblewrap that cannot run is an error the caller reports
    (``ModeChoice`` with the note); "dedicated-uid" needs root.
    """
    as_root = os.geteuid() == 0
    if requested in ("dedicated-uid", "unsandboxed"):
        if requested == "dedicated-uid" and not as_root:
            raise PermissionError("the dedicated-uid sandbox needs the grader to run as root")
        return ModeChoice(SandboxMode(requested), f"sandbox mode {requested} was asked for")
    problem = _bubblewrap_problem(kit_root, as_root)
    if not problem:
        return ModeChoice(SandboxMode.BUBBLEWRAP, "")
    if requested == "bubblewrap":
        raise RuntimeError(problem)
    if as_root:
        return ModeChoice(SandboxMode.DEDICATED_UID, f"{problem}; running each submission as a dedicated uid")
    return ModeChoice(SandboxMode.UNSANDBOXED, f"{problem}; grading public cases without a sandbox")
