"""Runs a command and writes its exit status and peak RSS to a file, for run.py.

Usage: python3 -S spawn.py STATUS_FILE COMMAND [ARG...]

Linux carries a process's peak RSS across fork and exec, so a command spawned straight
from the harness would report at least the harness's own RSS; started from this small
process (-S: about 8 MiB, no more than the binary's own start-up) it reports its own.
STATUS_FILE gets `pid PID` at the start, then `EXIT MAXRSS_KIB` (EXIT negative: killed
by that signal) when the command ends.
"""

import os
import signal
import sys

status, argv = sys.argv[1], sys.argv[2:]
pid = os.posix_spawn(argv[0], argv, os.environ, setsigdef=(signal.SIGPIPE, signal.SIGXFSZ))
with open(status, "w") as f:
    f.write("pid %d\n" % pid)
_, st, usage = os.wait4(pid, 0)
with open(status, "a") as f:
    f.write("%d %d\n" % (os.waitstatus_to_exitcode(st), usage.ru_maxrss))
