"""Run a function in a forked child process with a wall-clock limit (slycot routines can hang without a message)."""

from __future__ import annotations

import multiprocessing
import traceback
from collections.abc import Callable
from typing import Any


class TimeLimitExceeded(RuntimeError):
    """The guarded computation did not finish in time; the message says what was running and what to check."""


def _child(conn: Any, function: Callable[..., Any], args: tuple[Any, ...]) -> None:
    try:
        conn.send(("ok", function(*args)))
    except BaseException as error:
        conn.send(("error", f"{type(error).__name__}: {error}\n{traceback.format_exc()}"))
    finally:
        conn.close()


def run_with_time_limit(function: Callable[..., Any], args: tuple[Any, ...], seconds: float, what: str,
                        hint: str = "") -> Any:
    """``function(*args)`` in a child process; its (picklable) result, or :class:`TimeLimitExceeded`.

    Parameters
    ----------
    function : callable
        Module-level function (it is called in a forked copy of this process).
    seconds : float
        Wall-clock limit in s.
    what : str
        Names the computation in the error message.
    hint : str
        What the user should check when the limit is hit.
    """
    context = multiprocessing.get_context("fork")
    parent, child = context.Pipe(duplex=False)
    process = context.Process(target=_child, args=(child, function, args), daemon=True)
    process.start()
    child.close()
    try:
        if not parent.poll(seconds):
            raise TimeLimitExceeded(f"{what} did not finish within {seconds:g} s and was stopped. {hint}".strip())
        status, payload = parent.recv()
    except EOFError as error:
        raise RuntimeError(f"{what} crashed (exit code {process.exitcode}) without a result") from error
    finally:
        if process.is_alive():
            process.terminate()
        process.join(5.0)
        if process.is_alive():
            process.kill()
            process.join()
        parent.close()
    if status == "error":
        raise RuntimeError(f"{what} failed: {payload}")
    return payload
