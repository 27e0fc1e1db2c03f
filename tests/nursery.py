"""A test workload run under a subreaper of its own, so every process it leaves is reaped.

PID 1 of some machines reaps orphans late or never (this kit's VMs: late),
so a test that double-forks would leave zombies behind for a while. ``Nursery``
starts a root helper with ``PR_SET_CHILD_SUBREAPER``; it forks the
workload (optionally held until ``go``, optionally as another uid), adopts
whatever the workload orphans, reaps everything and exits once no
descendant is left. It never kills anything itself: a test that sees its
processes die saw the code under test kill them.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time

__all__ = ["Nursery", "is_dead", "live_pids_of", "root_kill_uid"]

_HELPER = """
import ctypes, json, os, signal, sys, time  # all imported while root: the uid may not reach the standard library
ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
uid, gid, hold, code = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4]
say = lambda item: print(json.dumps(item), flush=True)  # noqa: E731
pid = os.fork()
if pid == 0:
    status = 0
    try:
        if uid >= 0:
            os.setgroups([])
            os.setresgid(gid, gid, gid)
            os.setresuid(uid, uid, uid)
        if hold:
            sys.stdin.readline()
        exec(code)
    except BaseException as error:
        print(json.dumps({"error": repr(error)}), flush=True)
        status = 1
    finally:
        os._exit(status)
print(json.dumps({"nursery": "started", "pid": pid}), flush=True)
while True:
    try:
        child, status = os.wait()
    except ChildProcessError:
        break
    print(json.dumps({"nursery": "reaped", "pid": child, "status": status}), flush=True)
"""


class Nursery:
    """Run ``code`` under a subreaper: Python with ``os``, ``sys``, ``time``, ``signal``, ``ctypes`` and ``say``.

    ``say(item)`` sends one JSON line to the test (``said_next``).
    """

    def __init__(self, code: str, *, uid: int | None = None, gid: int | None = None, hold: bool = False) -> None:
        ids = [str(-1 if uid is None else uid), str(gid or 0)]
        self.process = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", _HELPER, *ids, "1" if hold else "0", code],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            cwd="/",
        )
        self._buffer = b""
        self.statuses: dict[int, int] = {}  # wait status of every process reaped
        self.said: list[dict[str, object]] = []  # the workload's JSON lines
        self._heard = 0  # how many of them said_next has handed out
        started = self._next("started")
        self.pid = int(started["pid"])  # the workload's first process

    def go(self) -> None:
        """Let a held workload run."""
        assert self.process.stdin is not None
        self.process.stdin.write(b"go\n")
        self.process.stdin.flush()

    def _lines(self, timeout: float) -> list[dict[str, object]]:
        assert self.process.stdout is not None
        fd = self.process.stdout.fileno()
        ready, _, _ = select.select([fd], [], [], max(timeout, 0))
        if not ready:
            return []
        chunk = os.read(fd, 65536)
        if not chunk:
            raise EOFError("the nursery closed its output")
        self._buffer += chunk
        *lines, self._buffer = self._buffer.split(b"\n")
        parsed = [json.loads(line) for line in lines if line.strip()]
        for item in parsed:
            if item.get("nursery") == "reaped":
                self.statuses[int(item["pid"])] = int(item["status"])
            elif "nursery" not in item:
                self.said.append(item)
        return parsed

    def _next(self, kind: str, timeout: float = 30.0) -> dict[str, object]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for item in self._lines(deadline - time.monotonic()):
                if item.get("nursery") == kind:
                    return item
        raise TimeoutError(f"the nursery said no {kind!r} in {timeout} s")

    def said_next(self, timeout: float = 30.0) -> dict[str, object]:
        """The workload's next JSON line (its errors raise)."""
        deadline = time.monotonic() + timeout
        while len(self.said) <= self._heard:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the workload said nothing in {timeout} s")
            self._lines(deadline - time.monotonic())
        item = self.said[self._heard]
        self._heard += 1
        if "error" in item:
            raise AssertionError(f"the workload failed: {item['error']}")
        return item

    def finish(self, timeout: float = 20.0) -> dict[int, int]:
        """Wait until every descendant is reaped and the nursery is gone; the wait statuses."""
        deadline = time.monotonic() + timeout
        try:
            while True:
                self._lines(deadline - time.monotonic())
                if time.monotonic() > deadline:
                    raise TimeoutError(f"descendants still running after {timeout} s")
        except EOFError:
            pass
        self.process.wait(timeout=max(deadline - time.monotonic(), 1))
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                stream.close()
        return self.statuses

    def abandon(self) -> None:
        """Last resort after a failed test: kill the nursery itself (its descendants go to PID 1)."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                stream.close()


def is_dead(pid: int) -> bool:
    """No process ``pid``, or only its zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            state = stat.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state in ("Z", "X")


def live_pids_of(uid: int) -> list[int]:
    """Non-zombie processes with ``uid`` as real, effective or saved uid, read from /proc here (not by the module)."""
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/status") as status:
                lines = status.read().splitlines()
        except OSError:
            continue
        uids = next((line.split()[1:4] for line in lines if line.startswith("Uid:")), [])
        if str(uid) in uids and not is_dead(int(name)):
            found.append(int(name))
    return found


def root_kill_uid(uid: int, seconds: float = 10.0) -> None:
    """Clean-up after a failed test: SIGKILL from root, by pid, until the uid has no live process."""
    deadline = time.monotonic() + seconds
    while (pids := live_pids_of(uid)) and time.monotonic() < deadline:
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.01)
