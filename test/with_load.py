"""Run a command with one CPU-bound process per core beside it: ``make test-stress``'s load.

``python test/with_load.py [--per-core N] -- COMMAND...``: N busy processes per core available to this process
(default 1) start first and end when COMMAND ends, however it ends: its exit, a failure, Ctrl-C, or SIGTERM to
this script (passed on to COMMAND, which is then waited for). Each busy process also gets SIGKILL from the kernel
if this script dies first (``PR_SET_PDEATHSIG``), so no load outlives it. Exit status: COMMAND's (2: no command).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import signal
import subprocess
import sys
import time

_BUSY = "while True:\n    pass"


def _killed_with_parent() -> None:
    """In the child before exec: SIGKILL when this script dies, even by SIGKILL."""
    pr_set_pdeathsig = 1
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL)


def main(argv: list[str] | None = None) -> int:
    """Run the command under load; return its exit status."""
    parser = argparse.ArgumentParser(prog="with_load", description=__doc__.split("\n\n")[1].replace("\n", " "))
    parser.add_argument("--per-core", type=int, default=1, help="busy processes per core (default 1)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- the command to run")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command or args.per_core < 1:
        parser.print_usage(sys.stderr)
        print("with_load: give a command after --, and --per-core of at least 1", file=sys.stderr)
        return 2
    cores = len(os.sched_getaffinity(0))
    busy = [subprocess.Popen([sys.executable, "-c", _BUSY], preexec_fn=_killed_with_parent)
            for _ in range(cores * args.per_core)]
    start = time.monotonic()
    try:
        child = subprocess.Popen(command)

        def terminate(_signum: int, _frame: object) -> None:
            child.send_signal(signal.SIGTERM)

        signal.signal(signal.SIGTERM, terminate)
        while True:
            try:
                code = child.wait()
                break
            except KeyboardInterrupt:
                continue  # Ctrl-C reached the command too (one process group): let it end its own way
    finally:
        for process in busy:
            process.kill()
        for process in busy:
            process.wait()
    print(f"with_load: {len(busy)} busy processes on {cores} cores beside `{' '.join(command)}` for "
          f"{time.monotonic() - start:.0f} s; exit status {code}", file=sys.stderr)
    return code if code >= 0 else 128 - code  # ended by a signal: the shell's convention


if __name__ == "__main__":
    sys.exit(main())
