"""Start, watch and end the node processes of one graph, isolated on its own ROS domain or namespace.

There is no ``ros2 launch`` in the PyPI wheels, so the scenario runner, the benchmarks and the graph tests start
node processes themselves. Only a distinct ``ROS_DOMAIN_ID`` isolates two graphs on one machine, so each graph
claims a free domain id with a lock file held for its lifetime, unless it joins a domain its caller holds: graphs
that share a domain are kept apart by their namespaces (every gfvsi name is relative).
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from rclpy.exceptions import InvalidNamespaceException
from rclpy.validate_namespace import validate_namespace

from gfvsi_common.config import shipped_config

SHM_DIR = Path("/dev/shm")


class DomainError(RuntimeError):
    """No ROS domain can be claimed: the lock directory is unusable or every id is held."""


def _lock_dir() -> Path:
    path = Path(tempfile.gettempdir()) / "gfvsi-domains"
    try:
        path.mkdir(exist_ok=True)
    except OSError as error:
        raise DomainError(f"cannot use {path} for the ROS domain locks ({error.strerror or error}); remove or "
                           "rename what is there, or set TMPDIR to another directory") from error
    if not path.is_dir():
        raise DomainError(f"{path} is not a directory, so no ROS domain can be claimed; remove it, or set TMPDIR "
                           "to another directory")
    return path


@dataclass
class DomainLease:
    """An exclusively held ROS domain id (1..232); released by :meth:`release`."""

    domain_id: int
    _handle: IO[bytes]

    def release(self) -> None:
        """Unlock and close the domain's lock file, so another graph can claim the id."""
        fcntl.flock(self._handle, fcntl.LOCK_UN)
        self._handle.close()

    def __enter__(self) -> DomainLease:
        """Return the lease itself, released again by ``__exit__``."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Release the lease (:meth:`release`), also when the body raised."""
        self.release()


def claim_domain_id() -> DomainLease:
    """Claim a ROS domain id no other graph on this machine holds (lock files in the temp directory).

    Raises
    ------
    DomainError
        If all 232 ids are held or the lock directory cannot be used.
    """
    # 232 ids, 1..232: 0 is the default domain other ROS programs use, and Fast DDS derives the UDP ports from the
    # id, which stay below 65535 only up to 232 (the ROS 2 documentation's limit).
    start = os.getpid() % 232
    for offset in range(232):
        domain_id = 1 + (start + offset) % 232
        handle = open(_lock_dir() / f"{domain_id}.lock", "wb")  # held open: the lock lives as long as the lease
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        return DomainLease(domain_id, handle)
    raise DomainError("no free ROS domain id: 232 graphs are running on this machine")


def check_namespace(namespace: str) -> None:
    """Raise ``ValueError`` (rcl's reason) unless ``namespace`` is ``""`` (the root) or a valid absolute namespace.

    The nodes would otherwise each die at start-up on the remap rule.
    """
    if namespace:
        try:
            validate_namespace(namespace)
        except InvalidNamespaceException as error:
            raise ValueError(str(error)) from None


#: Fast DDS reads its default profile from this variable once, when a process creates its first participant
PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def discovery_profile() -> Path:
    """Return the shipped Fast DDS profile with which a graph's participants find each other at once at start-up.

    See ``config/fastdds_discovery.xml``: each participant announces itself every 100 ms for its first 5 s.
    """
    return shipped_config("gfvsi_bringup", "fastdds_discovery.xml")


def graph_environment(domain_id: int, udp_only: bool = False) -> dict[str, str]:
    """Return the environment for node processes of one graph: its domain, discovery on this host only.

    Fast DDS gets :func:`discovery_profile` unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` names a profile already.
    ``udp_only`` disables Fast DDS shared memory, whose files a SIGKILLed process would leave in /dev/shm.
    """
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault(PROFILES_VARIABLE, str(discovery_profile()))
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    if udp_only:
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    return env


@dataclass
class NodeProcess:
    """One node process; its stdout and stderr go to ``log_path``."""

    name: str
    process: subprocess.Popen[bytes]
    log_path: Path

    def alive(self) -> bool:
        """Return True while the process has not exited."""
        return self.process.poll() is None

    def log_tail(self, lines: int = 20) -> str:
        """Return the last ``lines`` lines of the process's log ("" if it cannot be read)."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])


@dataclass
class Graph:
    """The processes of one graph on one domain.

    Use as a context manager: every process is ended on exit, also when the body raises.

    Parameters
    ----------
    log_dir : Path
        Where each process's log goes (``<name>.log``).
    udp_only : bool
        See :func:`graph_environment`.
    namespace : str
        Every node is started in it (``-r __ns:=``); ``""`` for the root namespace.
    domain : DomainLease, optional
        Join this domain, held by the caller (who releases it), e.g. to run several graphs in one domain under
        distinct namespaces; by default the graph claims a free domain of its own for its lifetime.
    """

    log_dir: Path
    udp_only: bool = False
    namespace: str = ""
    domain: DomainLease | None = None
    processes: list[NodeProcess] = field(default_factory=list)
    _claimed: DomainLease | None = field(default=None, init=False, repr=False)
    _shm_cleaned: bool = field(default=False, init=False, repr=False)  # after the processes started so far ended

    def __post_init__(self) -> None:
        """Check the namespace (:func:`check_namespace`) before any process is started."""
        check_namespace(self.namespace)

    def claim(self) -> Graph:
        """Claim a domain unless the graph joins one (idempotent); :class:`DomainError` if none can be had."""
        if self.domain is None and self._claimed is None:
            self._claimed = claim_domain_id()
        self.log_dir.mkdir(parents=True, exist_ok=True)
        return self

    def __enter__(self) -> Graph:
        """Claim the domain (:meth:`claim`) and return the graph."""
        return self.claim()

    def __exit__(self, *exc: object) -> None:
        """End every process (:meth:`stop`) and release a domain the graph claimed itself."""
        self.stop()
        if self._claimed is not None:
            self._claimed.release()
            self._claimed = None

    @property
    def domain_id(self) -> int:
        """The ROS domain id the graph runs on (joined or claimed); RuntimeError before the graph is entered."""
        lease = self.domain or self._claimed
        if lease is None:
            raise RuntimeError("the graph has not been entered (use it as a context manager)")
        return lease.domain_id

    @property
    def env(self) -> dict[str, str]:
        """The environment the graph's node processes start with (:func:`graph_environment`)."""
        return graph_environment(self.domain_id, self.udp_only)

    def start(self, name: str, module: str, parameters: dict[str, object] | None = None,
              params_file: Path | None = None, arguments: tuple[str, ...] = ()) -> NodeProcess:
        """Start ``python -m module [arguments] --ros-args [-r __ns:=<namespace>] [--params-file F] [-p k:=v ...]``.

        A ``parameters`` value overrides the file's under the ``/**`` key (later wins), not one under the node's
        own name, which rcl ranks above every ``-p``.
        """
        command = [sys.executable, "-m", module, *arguments, "--ros-args"]
        if self.namespace:
            command += ["-r", f"__ns:={self.namespace}"]
        if params_file is not None:
            command += ["--params-file", str(params_file)]
        for key, value in (parameters or {}).items():
            command += ["-p", f"{key}:={_ros_value(value)}"]
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "wb")  # the child keeps its own descriptor; ours closes below
        process = subprocess.Popen(
            command, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True,
            preexec_fn=_terminate_with_parent,
        )
        log.close()
        node = NodeProcess(name, process, log_path)
        self.processes.append(node)
        self._shm_cleaned = False
        return node

    def dead(self) -> list[NodeProcess]:
        """Return the started processes that have exited."""
        return [node for node in self.processes if not node.alive()]

    def first_death(self) -> str | None:
        """Describe which process has ended, with its exit code and the end of its log; None while all run."""
        for node in self.dead():
            return (f"node '{node.name}' died (exit code {node.process.returncode}); last lines of its log "
                    f"{node.log_path}:\n{node.log_tail()}")
        return None

    def stop(self, timeout: float = 5.0) -> None:
        """End every process: SIGINT (a clean rclpy shutdown), then SIGTERM, then SIGKILL.

        A process that was killed cannot remove its Fast DDS shared-memory files; with shared memory in use, the
        segments whose owners are gone are removed afterwards (:func:`clean_shared_memory`).
        """
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            running = [node for node in self.processes if node.alive()]
            if not running:
                break
            for node in running:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(node.process.pid, sig)
            deadline = time.monotonic() + timeout
            for node in running:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    node.process.wait(max(0.0, deadline - time.monotonic()))
        killed = any(node.process.returncode is not None and node.process.returncode < 0 for node in self.processes)
        if killed and not self.udp_only and not self._shm_cleaned:
            # Once: a runner stops its graph and then leaves it (a second stop), and under load each clean-up took
            # seconds of the run's end.
            clean_shared_memory()
            self._shm_cleaned = True


def clean_shared_memory() -> list[str]:
    """Remove the Fast DDS shared-memory files whose owners are gone (after a process was killed).

    Segments: ``fastdds shm clean`` (the tool ships with Fast DDS: ``fastdds`` on a ROS install's PATH,
    ``tools/fastdds`` in the venv of the PyPI wheels) removes every segment and port whose lock file no live
    process holds. A port whose listener was killed can also be left as its file and mutex with no lock file at
    all, which the tool does not recognise: such a port is removed when no live process maps it
    (``/proc/<pid>/maps``). Returns the names of the port files removed that way.
    """
    tool = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"
    command = ([sys.executable, str(tool), "shm", "clean"] if tool.is_file()
               else [found, "shm", "clean"] if (found := shutil.which("fastdds")) else None)
    if command is not None:
        subprocess.run(command, capture_output=True, text=True, timeout=60, check=False)
    # Listed before the look at who maps them: a port another graph opens meanwhile is not taken for a dead one.
    ports = [port for port in SHM_DIR.glob("fastrtps_port*") if port.name[len("fastrtps_port"):].isdigit()]
    mapped = shm_files_in_use()
    removed = []
    for port in ports:
        files = [port, SHM_DIR / f"sem.{port.name}_mutex"]
        locks = [SHM_DIR / f"{port.name}_el", SHM_DIR / f"{port.name}_sl"]
        if any(lock.exists() for lock in locks) or any(file.name in mapped for file in files):
            continue
        for file in files:
            with contextlib.suppress(FileNotFoundError):
                file.unlink()
                removed.append(file.name)
    return removed


def _fastdds_files() -> set[str]:
    return {path.name for path in SHM_DIR.glob("*") if "fastrtps" in path.name or "fastdds" in path.name}


def clean_stale_shared_memory() -> list[str]:
    """Remove the Fast DDS files in /dev/shm that no live process uses (:func:`clean_shared_memory`); name them.

    A run does this as it starts: a runner that was SIGKILLed cannot clean up after its own participant, so its
    files are left for the next run to remove. Files of live graphs are kept (their owners hold their locks).
    """
    if not SHM_DIR.is_dir():
        return []
    unused = _fastdds_files() - shm_files_in_use()
    if not unused:
        return []
    clean_shared_memory()
    return sorted(unused - _fastdds_files())


def shm_files_in_use() -> set[str]:
    """Name the /dev/shm files that some live process has mapped or open (``/proc/<pid>/maps``, ``fd``)."""
    names: set[str] = set()
    prefix = str(SHM_DIR) + "/"
    for process in Path("/proc").glob("[0-9]*"):
        with contextlib.suppress(OSError):
            names.update(line.rsplit("/", 1)[1].strip() for line in (process / "maps").read_text().splitlines()
                         if prefix in line)
        with contextlib.suppress(OSError):
            for fd in (process / "fd").iterdir():
                with contextlib.suppress(OSError):
                    target = os.readlink(fd)
                    if target.startswith(prefix):
                        names.add(target[len(prefix):])
    return names


def shm_stem(name: str) -> str:
    """Return the Fast DDS segment or port a /dev/shm file belongs to.

    ``sem.fastrtps_port7000_mutex``, ``fastrtps_port7000_el`` and ``fastrtps_port7000`` all give ``fastrtps_port7000``.
    """
    name = name.removeprefix("sem.")
    for suffix in ("_mutex", "_el", "_sl"):
        name = name.removesuffix(suffix)
    return name


def shm_owned_by(pids: list[int]) -> set[str]:
    """Name the Fast DDS segments and ports (:func:`shm_stem`) that these live processes own.

    A segment's or port's owner holds its lock file (``_el``, or ``_sl`` for a shared port) open; a process that
    only writes to another's port maps it without the lock. The ports' numbers do not tell graphs apart (the
    shared-memory ports from 7000 up are taken in turn by the participants of every domain), their owners do.
    """
    prefix = str(SHM_DIR) + "/fastrtps_"
    owned = set()
    for pid in pids:
        with contextlib.suppress(OSError):
            for fd in Path(f"/proc/{pid}/fd").iterdir():
                with contextlib.suppress(OSError):
                    target = os.readlink(fd)
                    if target.startswith(prefix) and target.endswith(("_el", "_sl")):
                        owned.add(shm_stem(target[len(str(SHM_DIR)) + 1:]))
    return owned


def _terminate_with_parent() -> None:
    """Ask, in the child before exec, for SIGTERM when the starting process dies, even by SIGKILL (Linux prctl).

    A killed runner so leaves no graph behind, and the recorder still closes its bag.
    """
    pr_set_pdeathsig = 1
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(pr_set_pdeathsig, signal.SIGTERM)


def _ros_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return value if value else "''"
    return str(value)
