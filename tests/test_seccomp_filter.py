"""The seccomp filter: each denied call fails with EPERM in a process that loaded it; the rest still work."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import REPO
from mapkit.grader.sandbox.seccomp_filter import program, syscall_number

needs_known_machine = pytest.mark.skipif(program(True) is None, reason="the filter knows x86-64 and arm64 only")

# Loads the filter (keyctl too unless told), then tries each call; prints {name: errno name or "ok"} as JSON.
TRY_CALLS = """
import ctypes, errno, json, os, sys
sys.path.insert(0, sys.argv[1])
from mapkit.grader.sandbox.seccomp_filter import install, join_fresh_session_keyring, program, syscall_number
said = {"keyring": join_fresh_session_keyring()}
install(program(with_keyctl=sys.argv[2] == "all"))
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
calls = {
    "add_key": (b"user", b"probe", b"secret", 6, -3),
    "request_key": (b"user", b"probe", None, -3),
    "keyctl": (0, -3, 0),
    "ptrace": (16, 1, 0, 0),
    "bpf": (0, None, 0),
    "perf_event_open": (None, 0, -1, -1, 0),
    "userfaultfd": (0,),
    "mount": (b"none", b"/", b"tmpfs", 0, None),
    "unshare": (0x10000000,),
    "clone3": (None, 0),
    "inotify_init1": (0,),
    "fanotify_init": (0, 0),
}
for name, arguments in calls.items():
    result = libc.syscall(ctypes.c_long(syscall_number(name)), *arguments)
    said[name] = "ok" if result >= 0 else errno.errorcode[ctypes.get_errno()]
pid = os.fork()
if pid == 0:
    os._exit(7)
said["fork"] = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
said["subprocess"] = __import__("subprocess").run(["true"]).returncode
print(json.dumps(said))
"""


def _try(which: str) -> dict[str, object]:
    finished = subprocess.run(
        [sys.executable, "-I", "-c", TRY_CALLS, str(REPO), which], capture_output=True, text=True, timeout=60
    )
    assert finished.returncode == 0, finished.stderr
    return json.loads(finished.stdout)


@needs_known_machine
def test_every_denied_call_fails_with_eperm_and_the_process_goes_on() -> None:
    said = _try("all")
    assert said["keyring"] == "a fresh session keyring"
    for name in ("add_key", "request_key", "keyctl", "ptrace", "bpf", "perf_event_open", "userfaultfd", "mount"):
        assert said[name] == "EPERM", (name, said)
    assert said["unshare"] == "EPERM"  # a new user namespace
    assert said["clone3"] == "ENOSYS"  # so the C library falls back to clone, whose flags the filter reads
    assert (said["fork"], said["subprocess"]) == (7, 0)


@needs_known_machine
def test_no_watch_on_files_another_process_opens() -> None:
    # The jail's read-only files are the host's: a watch on one would see every other run that opens it.
    said = _try("all")
    assert (said["inotify_init1"], said["fanotify_init"]) == ("EPERM", "EPERM")


@needs_known_machine
def test_the_jails_filter_leaves_keyctl_to_the_child_which_joins_its_keyring_first() -> None:
    said = _try("without keyctl")
    assert said["keyctl"] != "EPERM" and said["add_key"] == "EPERM"


def test_program_is_whole_instructions_and_knows_this_machines_numbers() -> None:
    filter_bytes = program(True)
    if filter_bytes is None:
        assert syscall_number("keyctl") is None
        return
    assert len(filter_bytes) % 8 == 0 and len(filter_bytes) // 8 < 64
    assert len(program(False) or b"") == len(filter_bytes) - 8  # one comparison fewer
