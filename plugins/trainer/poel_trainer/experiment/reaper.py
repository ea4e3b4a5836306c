"""A watchdog that leaves no Ray process behind the experiment driver, however the driver ends.

Local Ray starts a GCS server, a raylet, a dashboard agent, a runtime-env
agent and workers, some in sessions of their own; when the driver is killed
(SIGKILL, OOM) some of them outlive it. :func:`start` launches this module
as a separate process in its own session, holding the read end of a pipe
whose write end only the driver has. Every ``poll_s`` it records the
driver's descendants (PID and start time, so a reused PID is never
touched); when the pipe reaches end-of-file (the driver died, or closed it
on a normal exit) it terminates every recorded process that still runs,
and kills those that have not ended ``grace_s`` later. It only ever signals
processes that descend from the driver that started it.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
from typing import Any


def start(poll_s: float = 0.5, grace_s: float = 3.0) -> tuple[subprocess.Popen, int] | None:
    """Start the watchdog for this process; returns (its process, the pipe's write end) or None without psutil.

    Close the write end (:func:`stop`) once the driver is done: the watchdog
    then clears what is left and exits.
    """
    try:
        import psutil  # noqa: F401  (ray depends on it; checked here so the child does not fail silently)
    except ImportError:
        return None
    read, write = os.pipe()  # not inheritable: Ray's processes never hold the write end open
    proc = subprocess.Popen([sys.executable, "-m", __name__, str(os.getpid()), str(poll_s), str(grace_s)],
                            stdin=read, start_new_session=True, close_fds=True)
    os.close(read)
    return proc, write


def stop(handle: tuple[subprocess.Popen, int] | None, timeout_s: float = 15.0) -> None:
    """End of the driver's work: the watchdog reaps what Ray left and exits (waited for up to ``timeout_s``)."""
    if handle is None:
        return
    proc, write = handle
    os.close(write)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pass


def _descendants(driver: Any, me: int) -> dict[int, float]:
    import psutil

    found: dict[int, float] = {}
    try:
        for child in driver.children(recursive=True):
            if child.pid != me:
                try:
                    found[child.pid] = child.create_time()
                except psutil.Error:
                    continue
    except psutil.Error:
        pass
    return found


def _alive(pid: int, created: float) -> Any:
    """The process ``pid`` if it is still the one recorded (same start time) and not a zombie."""
    import psutil

    try:
        proc = psutil.Process(pid)
        if abs(proc.create_time() - created) > 0.01 or proc.status() == psutil.STATUS_ZOMBIE:
            return None
        return proc
    except psutil.Error:
        return None


def watch(driver_pid: int, poll_s: float, grace_s: float) -> None:
    """Snapshot the driver's descendants until stdin closes, then end them (TERM, then KILL)."""
    import psutil

    me = os.getpid()
    try:
        driver = psutil.Process(driver_pid)
    except psutil.Error:
        return
    seen: dict[int, float] = {}
    while True:
        seen |= _descendants(driver, me)
        ready, _, _ = select.select([sys.stdin.fileno()], [], [], poll_s)
        if ready and not os.read(sys.stdin.fileno(), 4096):
            break  # end of file: the driver is gone or done
    targets = {pid: created for pid, created in seen.items()}
    for pid, created in list(seen.items()):  # processes started by recorded ones after the last snapshot
        proc = _alive(pid, created)
        if proc is not None:
            targets |= _descendants(proc, me)
    live = [p for p in (_alive(pid, created) for pid, created in targets.items()) if p is not None]
    for proc in live:
        try:
            proc.terminate()
        except psutil.Error:
            pass
    _, rest = psutil.wait_procs(live, timeout=grace_s)
    for proc in rest:
        try:
            proc.kill()
        except psutil.Error:
            pass


if __name__ == "__main__":
    watch(int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]))
