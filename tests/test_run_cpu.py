"""mapkit.grader.sandbox.run_cpu: the CPU time of every process of a run, the dead ones included."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from mapkit.grader.sandbox.run_cpu import RunCpu

# Three children that each use 0.3 s of CPU and then wait; once they all have, the parent prints their pids.
BURNERS = """
import os, signal, sys, time
done_read, done_write = os.pipe()
children = []
for _ in range(3):
    pid = os.fork()
    if pid == 0:
        while time.process_time() < 0.3:
            pass
        os.write(done_write, b"B")
        signal.pause()
    children.append(pid)
burned = b""
while len(burned) < 3:
    burned += os.read(done_read, 3)
print(*children, flush=True)
sys.stdin.read()
"""


def test_the_cpu_of_forked_children_counts_and_stays_counted_once_they_are_gone() -> None:
    with subprocess.Popen(
        [sys.executable, "-c", BURNERS], stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True
    ) as process:
        _check_burners(process)


def _check_burners(process: subprocess.Popen[bytes]) -> None:
    try:
        assert process.stdout is not None
        children = [int(word) for word in process.stdout.readline().split()]
        assert len(children) == 3
        cpu = RunCpu(process.pid, look_every_s=0.0)
        seen = cpu.seconds()
        assert seen is not None and seen >= 0.9 - 0.05, seen  # three times 0.3 s, to a clock tick each
        for pid in children:
            os.kill(pid, signal.SIGKILL)
        assert (cpu.final_seconds() or 0.0) >= seen  # the dead keep their count
        assert "summed" in cpu.how
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
