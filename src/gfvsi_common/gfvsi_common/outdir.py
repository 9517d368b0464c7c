"""An output folder belongs to one run: claim it with a lock, refuse a second run at once, never clobber files.

Every tool that writes a folder of results (``run_scenario``, ``sweep``, ``bag_export``, ``analyze_bag``,
``loop_margins``, ``hinf_design``, ``hinf_tune``) claims it first with :func:`claim_output_dir`: the folder is
created if missing and locked (``flock`` on :data:`LOCK_FILE` inside it, held while the claim lives and released by
the kernel when the process dies, so a lock never goes stale). A second claim while the first lives is refused at
once, naming the first (tool, pid, command, start time). A folder that holds files already is refused unless the
caller passes ``force`` (then the tool overwrites the files it writes, and touches nothing else) or accepts what is
there (``reuse``, e.g. a sweep resuming its own runs). The lock file stays in the folder: removing it would let two
later claims lock two different files.
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import json
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["LOCK_FILE", "OutputDir", "OutputDirError", "claim_output_dir"]

LOCK_FILE = ".gfvsi-lock"
_HOLDER_WAIT_S = 0.3  # a claim that just locked writes its holder at once; wait this long to name it


class OutputDirError(ValueError):
    """The output folder cannot be used; the message says why and what to do (one line)."""


class OutputDir:
    """A claimed output folder; the claim ends with :meth:`release` (or the ``with`` block, or the process).

    Attributes
    ----------
    path : Path
        The folder.
    created : bool
        The folder did not exist before the claim.
    existing : tuple of str
        What the folder held at the claim (the lock file left out), sorted.
    """

    def __init__(self, path: Path, fd: int, created: bool, existing: tuple[str, ...]) -> None:
        self.path, self._fd, self.created, self.existing = path, fd, created, existing

    def release(self) -> None:
        """Unlock the folder (idempotent)."""
        if self._fd >= 0:
            with contextlib.suppress(OSError):
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> OutputDir:
        """Return the claim itself, released by ``__exit__``."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Release the claim, also when the body raised."""
        self.release()

    def __del__(self) -> None:
        """Release a claim nobody released."""
        with contextlib.suppress(Exception):
            self.release()


def _holder(fd: int) -> str:
    """Describe who holds the lock of ``fd``'s file, as written there by its claim."""
    deadline = time.monotonic() + _HOLDER_WAIT_S
    while True:
        with contextlib.suppress(OSError, ValueError):
            found = json.loads(os.pread(fd, 65536, 0).decode())
            return (f"{found['tool']} (pid {found['pid']}, started {found['started']}: "
                    f"{found['command']})")
        if time.monotonic() > deadline:
            return "another process"
        time.sleep(0.02)


def claim_output_dir(path: str | Path, tool: str, *, force: bool = False, option: str = "--out",
                     reuse: Callable[[Sequence[str]], bool] | None = None,
                     force_option: str | None = "--force") -> OutputDir:
    """Create (if missing) and lock the output folder ``path`` for ``tool``.

    Parameters
    ----------
    path : str or Path
        The folder.
    tool : str
        The claiming tool's name, for the messages and for a second claim to read.
    force : bool
        Accept a folder that holds files already (the tool then overwrites the files it writes).
    option : str
        The command-line option that gave ``path``, for the messages.
    reuse : callable, optional
        ``reuse(existing)`` -> whether the tool can use a folder holding ``existing`` (names, sorted) without
        ``force``; it checks the contents itself then.
    force_option : str or None
        The option that sets ``force``, for the messages; None if the tool has none.

    Returns
    -------
    OutputDir
        The claim; hold it while the tool writes.

    Raises
    ------
    OutputDirError
        ``path`` is empty or a file, cannot be created or locked, is claimed by a live process (naming it), or holds
        files and neither ``force`` nor ``reuse`` accepts them.
    """
    if str(path) == "":
        raise OutputDirError(f"{option} is empty; give a directory")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputDirError(f"{option} {path} is a file, not a directory; give a directory")
    created = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd = os.open(path / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as error:
        raise OutputDirError(f"cannot write the directory {path}: {error.strerror or error}; choose another "
                             f"{option}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _holder(fd)
        os.close(fd)
        raise OutputDirError(f"{path} is in use by {holder}; choose another {option}, or wait until it ends"
                             ) from None
    except OSError as error:
        os.close(fd)
        raise OutputDirError(f"cannot lock the directory {path}: {error.strerror or error}; choose another "
                             f"{option}") from None
    record = {"tool": tool, "pid": os.getpid(), "started": datetime.datetime.now().isoformat(timespec="seconds"),
              "command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]])}
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
    claim = OutputDir(path, fd, created, tuple(sorted(p.name for p in path.iterdir() if p.name != LOCK_FILE)))
    if claim.existing and not force and not (reuse is not None and reuse(claim.existing)):
        claim.release()
        shown = ", ".join(claim.existing[:5]) + (", ..." if len(claim.existing) > 5 else "")
        hint = (f", or pass {force_option} to overwrite the files {tool} writes there (nothing else is touched)"
                if force_option else "")
        raise OutputDirError(f"{path} holds files already ({shown}); choose another {option}{hint}")
    return claim
