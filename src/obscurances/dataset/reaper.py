"""A watchdog that stops the Ray processes a run started, however the run ends (issue 23).

``ray.shutdown()`` stops a local Ray instance when the run ends by returning, raising or Ctrl-C.
A run killed outright (SIGKILL, or a SIGTERM Python does not catch) runs no cleanup, and Ray's
node agents (``ray::DashboardAgent``, ``ray::RuntimeEnvAgent``, about 200 MB) were seen to
outlive it by 20 to 40 s. The reaper is a small process of its own session that the run starts
after ``ray.init``: once a second it notes the run's descendants whose command line names ray
(process id and start time, from /proc), and when the run's end of its stdin pipe closes (the
run ended: the kernel closes it whatever the signal) it SIGKILLs those still alive with the same
start time (never a process that reused an id), then exits. It touches no process that was not
the run's descendant. Linux only (/proc); elsewhere there is no reaper.
"""

from __future__ import annotations

import os
import subprocess
import sys

_CODE = r"""
import os, select, signal, sys

def table():
    parent, start = {}, {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat", "rb") as f:
                    fields = f.read().rsplit(b")", 1)[1].split()
            except OSError:
                continue
            parent[int(name)], start[int(name)] = int(fields[1]), fields[19]
    return parent, start

def ray_process(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return b"ray" in f.read()
    except OSError:
        return False

root, seen = int(sys.argv[1]), {}
while True:
    parent, start = table()
    children = {}
    for pid, ppid in parent.items():
        children.setdefault(ppid, []).append(pid)
    todo, found = [root], {}
    while todo:
        for pid in children.get(todo.pop(), []):
            found[pid] = start[pid]
            todo.append(pid)
    for pid, began in found.items():
        if pid not in seen and ray_process(pid):
            seen[pid] = began
    if select.select([sys.stdin], [], [], 1.0)[0] and not os.read(sys.stdin.fileno(), 4096):
        break
_, start = table()
for pid, began in seen.items():
    if start.get(pid) == began and pid != os.getpid():
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
"""


def start_reaper() -> subprocess.Popen | None:
    """Start the watchdog of this process's descendants (None where there is no /proc)."""
    if not os.path.isdir("/proc/self"):  # pragma: no cover - not Linux
        return None
    return subprocess.Popen(
        [sys.executable, "-c", _CODE, str(os.getpid())],
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # a Ctrl-C to the terminal's process group does not reach it
    )


def stop_reaper(reaper: subprocess.Popen | None) -> None:
    """The run's normal end: close the pipe, so that the reaper stops what ``ray.shutdown``
    left (the agents), and wait for it briefly."""
    if reaper is None:
        return
    reaper.stdin.close()  # type: ignore[union-attr]
    try:
        reaper.wait(timeout=10)
    except subprocess.TimeoutExpired:  # pragma: no cover - it only reads /proc and kills
        reaper.kill()
