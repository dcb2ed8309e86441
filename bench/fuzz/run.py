"""Runs one command in its own process group under a time limit and reports its exit, peak
RSS, wall time and stderr.

The command is started by spawn.py, which waits for it with os.wait4 and writes its exit
status and the rusage's ru_maxrss (KiB on Linux: that one process's peak RSS). spawn.py is
waited for through a pidfd (no polling) and reaped only after the deadline check, so
killing the process group on a timeout can never hit a recycled pid; a command killed so
has its peak RSS read from /proc first (VmHWM). Address-space and file-size limits are set
once on the harness process (see `limit`) and inherited.
"""

import os
import re
import resource
import select
import signal
import subprocess
import sys
import time

SPAWN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "spawn.py")

STDERR_KEEP = 64 << 20  # bytes of stderr searched for a panic (head and tail beyond this)


def limit(as_bytes, fsize_bytes):
    """Safety nets for the whole run: address space, file size, no core files."""
    resource.setrlimit(resource.RLIMIT_AS, (as_bytes, as_bytes))
    resource.setrlimit(resource.RLIMIT_FSIZE, (fsize_bytes, fsize_bytes))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


class Result:
    __slots__ = ("code", "timed_out", "maxrss_kib", "seconds", "stderr")


def _wait(pid, timeout):
    """True if `pid` exited within `timeout` seconds; the child is not reaped."""
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):
        fd = None
    if fd is not None:
        try:
            ready, _, _ = select.select([fd], [], [], timeout)
            return bool(ready)
        finally:
            os.close(fd)
    # Without pidfd: waitid(WNOWAIT) leaves the child unreaped.
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
            return True
        time.sleep(0.01)
    return False


def _stderr(path):
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        if size <= STDERR_KEEP:
            return f.read()
        head = f.read(STDERR_KEEP // 2)
        f.seek(size - STDERR_KEEP // 2)
        return head + b"\n[... stderr cut ...]\n" + f.read()


def _hwm_kib(pid):
    """Peak RSS of a live process (VmHWM, KiB), 0 if unknown."""
    try:
        with open("/proc/%d/status" % pid) as f:
            m = re.search(r"^VmHWM:\s+(\d+) kB", f.read(), re.M)
        return int(m.group(1)) if m else 0
    except OSError:
        return 0


def run(argv, stderr_path, timeout, live):
    """Runs argv (stdout discarded, stderr to `stderr_path`); `live` is a set the group is
    kept in while it runs (for the harness to kill on an interrupt)."""
    status_path = stderr_path + ".status"
    start = time.monotonic()
    with open(stderr_path, "wb") as err:
        p = subprocess.Popen([sys.executable, "-S", "-E", SPAWN, status_path] + argv,
                             stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                             start_new_session=True)
    live.add(p.pid)
    hwm = 0
    try:
        exited = _wait(p.pid, timeout)
        if not exited:
            m = re.match(r"pid (\d+)", _read(status_path))
            hwm = _hwm_kib(int(m.group(1))) if m else 0
        # The group: every process the case started (the leader, even as a zombie, holds it).
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        _, status, _ = os.wait4(p.pid, 0)
    finally:
        live.discard(p.pid)
    p.returncode = os.waitstatus_to_exitcode(status)  # Popen must not reap it again
    r = Result()
    r.seconds = time.monotonic() - start
    r.timed_out = not exited
    m = re.search(r"^(-?\d+) (\d+)$", _read(status_path), re.M)
    if m:
        r.code, r.maxrss_kib = int(m.group(1)), int(m.group(2))
    else:
        # Killed on the deadline, or spawn.py itself failed (then its exit and stderr say so).
        r.code, r.maxrss_kib = p.returncode, hwm
    r.stderr = _stderr(stderr_path)
    return r


def _read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""
