"""Running a sweep's cases: in this process, on a local process pool, or on a Dask cluster; resumable.

Every finished run (one case with one controller) is appended at once to ``DIR/cases.jsonl``, one JSON row per
line, so an interrupted sweep loses at most the runs in flight: the next call with the same SPEC and ``DIR`` reads
the file and computes only the runs it lacks. ``DIR`` is claimed for the sweep
(:func:`gfvsi_common.outdir.claim_output_dir`: a second sweep on it is refused at once) and its state is keyed by
the SPEC's digest: ``DIR/sweep.json`` holds the fingerprint (:meth:`~gfvsi_tools.sweep.spec.Sweep.fingerprint`), a
``DIR`` holding another SPEC's runs, or files but no ``sweep.json``, is refused rather than mixed, and so is a row
of ``cases.jsonl`` that is not one of this sweep's cases (each names its controller, case and parameter values).
Only a last line cut short by an interruption is dropped. Each run is deterministic (the draws are made once, in the
parent, from the SPEC's seed; a worker only evaluates), so the pool, Dask and the serial path give the same rows;
they are put in SPEC order (controller, then case) whatever order they finished in.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gfvsi_common.outdir import OutputDir, OutputDirError, claim_output_dir

from .evaluate import LOOP_COLUMNS, METRIC_COLUMNS, evaluate
from .spec import Sweep

__all__ = ["CASES_LOG", "SweepCaseError", "SweepDirError", "SweepInterrupted", "SweepOutcome", "run_sweep"]

CASES_LOG = "cases.jsonl"
STATE_FILE = "sweep.json"
STATE_SCHEMA = "gfvsi.sweep.state/1"

Key = tuple[str, int]


class SweepDirError(ValueError):
    """The output directory cannot be used: it holds another SPEC's runs, or cannot be written."""


class SweepCaseError(RuntimeError):
    """A run failed; the message names the controller, the case and its parameters."""


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was interrupted; ``done`` of ``total`` runs are saved in the output directory."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"{done} of {total} runs done")
        self.done, self.total = done, total


@dataclass(frozen=True)
class SweepOutcome:
    """The rows of a finished sweep.

    Attributes
    ----------
    rows : list of dict
        One per case and controller, in SPEC order (controllers as listed, then cases).
    computed : int
        Runs computed by this call.
    reused : int
        Runs read back from an earlier, interrupted call.
    seconds : float
        Wall time of this call's runs, s.
    """

    rows: list[dict[str, Any]]
    computed: int
    reused: int
    seconds: float


def _foreign(sweep: Sweep, row: Any) -> str | None:
    """Say why ``row`` is not a run of ``sweep``; None if it is one."""
    if not isinstance(row, dict):
        return "not a JSON object"
    lacking = [key for key in ("controller", "case", *LOOP_COLUMNS, *METRIC_COLUMNS) if key not in row]
    if lacking:
        return f"lacks the column(s) {', '.join(lacking)}"
    if row["controller"] not in sweep.controllers:
        return f"is a run of controller {row['controller']!r}, which the SPEC does not run"
    index = row["case"]
    if not isinstance(index, int) or not 0 <= index < len(sweep.cases):
        return f"is case {index!r}; the SPEC has cases 0 to {len(sweep.cases) - 1}"
    case = sweep.cases[index]
    differs = [f"{name} = {row.get(name)!r} (the SPEC's: {value!r})" for name, value in case.values.items()
               if row.get(name) != value]
    if case.draw is not None and row.get("draw") != case.draw:
        differs.append(f"draw = {row.get('draw')!r} (the SPEC's: {case.draw})")
    return f"holds case {index} with {', '.join(differs)}" if differs else None


def _read_log(sweep: Sweep, path: Path) -> dict[Key, dict[str, Any]]:
    """Rows of ``cases.jsonl``, each checked to be one of ``sweep``'s runs.

    A last line without its newline (cut short by an interruption) is cut off the file; any other line that is not
    a row of this sweep is refused (:class:`SweepDirError`), the file left as it is.
    """
    if not path.exists():
        return {}
    data = path.read_bytes()
    whole = data[: data.rfind(b"\n") + 1]
    rows: dict[Key, dict[str, Any]] = {}
    for number, line in enumerate(whole.decode("utf-8", errors="replace").splitlines(), start=1):
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            row = line
        if (reason := _foreign(sweep, row)) is not None:
            raise SweepDirError(f"{path}:{number}: not a run of this sweep: the row {reason}; use another --out")
        rows[(row["controller"], row["case"])] = row
    if len(whole) != len(data):
        with path.open("r+b") as file:  # this sweep's own line, cut short when it was interrupted
            file.truncate(len(whole))
    return rows


def _prepare(sweep: Sweep, claim: OutputDir) -> dict[Key, dict[str, Any]]:
    """Check that the claimed folder belongs to this SPEC (or is new), and return the runs already in it."""
    out = claim.path
    try:
        state_file = out / STATE_FILE
        state = {"schema": STATE_SCHEMA, "spec": str(sweep.path), "fingerprint": sweep.fingerprint()}
        if state_file.exists():
            try:
                found = json.loads(state_file.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError):
                found = {}
            if not isinstance(found, dict) or found.get("fingerprint") != state["fingerprint"]:
                spec = found.get("spec") if isinstance(found, dict) else None
                raise SweepDirError(f"{out} holds the runs of another sweep (SPEC {spec}, or this SPEC "
                                    "before a change); use another --out or remove that directory")
        else:
            state_file.write_text(json.dumps(state, indent=1) + "\n", encoding="utf-8")
        return _read_log(sweep, out / CASES_LOG)
    except OSError as error:
        raise SweepDirError(f"cannot use {out}: {error.strerror}") from error


def claim_sweep_dir(out: Path | str, force: bool = False) -> OutputDir:
    """Claim ``out`` for a sweep: new, empty, or holding a sweep's state (``sweep.json``); with ``force``, any folder.

    Raises
    ------
    SweepDirError
        ``out`` is another live tool's, a file, cannot be written, or holds files but no sweep state.
    """
    try:
        return claim_output_dir(out, "sweep", force=force, reuse=lambda existing: STATE_FILE in existing)
    except OutputDirError as error:
        raise SweepDirError(str(error)) from None


# The sweep a pool worker evaluates, set once per process by the pool's initializer.
_WORKER_SWEEP: Sweep | None = None


def _init_worker(sweep: Sweep) -> None:
    global _WORKER_SWEEP
    _WORKER_SWEEP = sweep


def _pool_task(controller: str, index: int) -> dict[str, Any]:
    assert _WORKER_SWEEP is not None, "the pool's initializer did not run"
    return evaluate(_WORKER_SWEEP, controller, _WORKER_SWEEP.cases[index])


def _dask_task(sweep: Sweep, controller: str, index: int) -> dict[str, Any]:
    return evaluate(sweep, controller, sweep.cases[index])


def _describe(sweep: Sweep, key: Key) -> str:
    values = ", ".join(f"{name} = {value:g}" for name, value in sweep.cases[key[1]].values.items())
    return f"{key[0]} case {key[1]} ({values})"


def _serial(sweep: Sweep, tasks: list[Key]) -> Iterator[tuple[Key, dict[str, Any]]]:
    for key in tasks:
        try:
            row = evaluate(sweep, key[0], sweep.cases[key[1]])
        except Exception as error:
            raise SweepCaseError(f"{_describe(sweep, key)}: {type(error).__name__}: {error}") from error
        yield key, row


def _pool(sweep: Sweep, tasks: list[Key], workers: int) -> Iterator[tuple[Key, dict[str, Any]]]:
    # forkserver: workers fork from a clean server process that has imported the evaluation code once, not from
    # this process (which may hold threads: the progress bar's monitor).
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["gfvsi_tools.sweep.evaluate"])
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_init_worker,
                                   initargs=(sweep,))
    try:
        pending: dict[Future[dict[str, Any]], Key] = {executor.submit(_pool_task, *key): key for key in tasks}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                key = pending.pop(future)
                yield key, _row(sweep, key, future)
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def _row(sweep: Sweep, key: Key, future: Any) -> dict[str, Any]:
    """Return the row a finished future (local pool or Dask) holds; a case that raised names itself."""
    try:
        row: dict[str, Any] = future.result()
        return row
    except Exception as error:
        raise SweepCaseError(f"{_describe(sweep, key)}: {type(error).__name__}: {error}") from error


def _dask(sweep: Sweep, tasks: list[Key], address: str | None, local_workers: int | None
          ) -> Iterator[tuple[Key, dict[str, Any]]]:
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = (LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=True, dashboard_address=None,
                            silence_logs=logging.ERROR) if local_workers else None)
    client = Client(cluster if cluster is not None else address)
    try:
        shared = client.scatter(sweep, broadcast=True)
        futures = {client.submit(_dask_task, shared, *key, pure=False): key for key in tasks}
        for future in as_completed(futures):
            key = futures[future]
            yield key, _row(sweep, key, future)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(sweep: Sweep, out: Path, *, workers: int | None = None, dask_address: str | None = None,
              dask_local: int | None = None, progress: bool = True,
              on_row: Callable[[dict[str, Any]], None] | None = None, claim: OutputDir | None = None
              ) -> SweepOutcome:
    """Run every case of ``sweep`` with every controller that ``out`` does not hold yet.

    Parameters
    ----------
    sweep : Sweep
    out : Path
        Output directory: ``cases.jsonl`` (the runs so far) and ``sweep.json`` (the SPEC's fingerprint).
    workers : int, optional
        Local worker processes (default: the cores this process may use); 1 runs in this process.
    dask_address : str, optional
        A Dask scheduler (``tcp://host:8786``) to run on instead.
    dask_local : int, optional
        Start a local Dask cluster of this many single-threaded worker processes instead.
    progress : bool
        Show a progress bar (runs done / total, rate, ETA) on stderr.
    on_row : callable, optional
        Called with each new row once it is saved.
    claim : OutputDir, optional
        ``out`` as the caller claimed it (:func:`claim_sweep_dir`), to write more there after the runs; by default
        the sweep claims ``out`` itself for the runs.

    Returns
    -------
    SweepOutcome

    Raises
    ------
    SweepDirError
        ``out`` is another live tool's, holds another SPEC's runs or rows, files but no sweep state, or cannot be
        written.
    SweepCaseError
        A run failed (the runs finished before it are saved).
    SweepInterrupted
        On Ctrl-C (the runs finished before it are saved).
    """
    if claim is None:
        with claim_sweep_dir(out) as own:
            return run_sweep(sweep, out, workers=workers, dask_address=dask_address, dask_local=dask_local,
                             progress=progress, on_row=on_row, claim=own)
    from tqdm import tqdm

    out = claim.path
    done = _prepare(sweep, claim)
    keys = [(controller, case.index) for controller in sweep.controllers for case in sweep.cases]
    tasks = [key for key in keys if key not in done]
    reused = len(keys) - len(tasks)
    if not tasks:
        runs: Iterator[tuple[Key, dict[str, Any]]] = iter(())
    elif dask_address or dask_local:
        runs = _dask(sweep, tasks, dask_address, dask_local)
    else:
        count = workers or len(os.sched_getaffinity(0))
        runs = _serial(sweep, tasks) if count == 1 or len(tasks) <= 1 else _pool(sweep, tasks, count)
    start = time.perf_counter()
    bar = tqdm(total=len(keys), initial=reused, unit="run", desc="sweep", disable=not progress, dynamic_ncols=True,
               smoothing=0.05)
    try:
        with (out / CASES_LOG).open("a", encoding="utf-8") as log:
            for key, row in runs:
                log.write(json.dumps(row) + "\n")
                log.flush()
                done[key] = row
                bar.update(1)
                if on_row is not None:
                    on_row(row)
    except KeyboardInterrupt:
        raise SweepInterrupted(len(done), len(keys)) from None
    finally:
        bar.close()
        if hasattr(runs, "close"):
            runs.close()
    return SweepOutcome([done[key] for key in keys], len(tasks), reused, time.perf_counter() - start)
