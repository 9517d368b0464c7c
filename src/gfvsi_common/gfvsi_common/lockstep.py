"""One executor for the lockstep nodes: the per-step topics on a lean wait set, everything else the stock way.

The graph's nodes are plain callback nodes: a subscription callback does the step's work and publishes, timers do
what waits on the wall clock (a watchdog, a recorder's idle seal). They run under any rclpy executor, but the stock
executor costs tens of microseconds per delivered message, several times the middleware itself. The
:class:`LockstepExecutor` therefore waits on the per-step subscriptions of *all* its nodes on one wait set and takes
their messages with ``take_message`` (:class:`FastTake`), calling the same callbacks, and spins the stock machinery
(parameter services, timers, other subscriptions) only when idle and every :data:`SERVE_PERIOD_S`. One node
per process or several in one process (composed) run the same way, on one thread.
"""

from __future__ import annotations

import contextlib
import math
import re
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.signals import uninstall_signal_handlers
from rclpy.subscription import Subscription
from rclpy.utilities import remove_ros_args

__all__ = ["IDLE_S", "SERVE_PERIOD_S", "FastTake", "LockstepExecutor", "fast_subscriptions", "raw_publish",
           "readers_matched", "run_nodes", "take_all"]

#: s (wall clock) without a per-step message after which the executor serves everything else (at a gate, the
#: runner's parameter request waits this long at most)
IDLE_S = 0.01
#: s (wall clock): serve the stock executor (parameters, timers, a stop request) at least this often while busy.
#: A stock spin_once costs ~0.5 ms with a graph's services and timers: every 100 messages, as before, cost a third
#: of a composed run.
SERVE_PERIOD_S = 0.02
#: After a node of a composed process raised, the others take what was delivered to them for this long (s).
DRAIN_S = 0.3
_FAST = "_gfvsi_fast_subscriptions"


def fast_subscriptions(node: Node, subscriptions: Sequence[Subscription]) -> None:
    """Mark ``subscriptions`` of ``node`` as per-step: a :class:`LockstepExecutor` takes them on its lean path."""
    setattr(node, _FAST, [*getattr(node, _FAST, []), *subscriptions])


def raw_publish(publisher: Publisher) -> Callable[[bytes], None]:
    """Return a function that publishes CDR bytes on ``publisher`` (its handle's ``publish_raw``, as rclpy does).

    For the per-step messages: ``Publisher.publish`` also type-checks the message and guards the handle on each call,
    ~1 us, for three messages a step; a lockstep node publishes bytes from the executor's thread, and
    :func:`run_nodes` destroys the nodes only after spinning (a publish after that raises ``RCLError``).
    """
    publish: Callable[[bytes], None] = publisher.handle.publish_raw  # rclpy's C extension, untyped
    return publish


def readers_matched(node: Node, publisher: Publisher, count: int) -> bool:
    """Whether ``publisher`` has matched ``count`` readers; logs once that the node waits for them.

    The per-step topics are volatile: a reader that matches after a message was published never gets it, and a
    reader seeing the writer does not mean the writer has matched the reader yet; only the writer's side can tell,
    so each publishing node holds its first message until this is true.
    """
    if publisher.get_subscription_count() >= count:
        return True
    waiting: set[str] = getattr(node, "_gfvsi_waiting_for", set())
    if publisher.topic_name not in waiting:
        node.get_logger().info(f"waiting for {count} reader(s) of {publisher.topic_name}")
        node._gfvsi_waiting_for = waiting | {publisher.topic_name}  # type: ignore[attr-defined]
    return False


def take_all(subscriptions: Sequence[Subscription]) -> int:
    """Hand every message already delivered to ``subscriptions`` to their callbacks; returns how many.

    For a callback that decides on what has arrived so far (a controller's swap at a gate): the executor's rounds
    leave messages queued between them, this takes them now, on the executor's thread.
    """
    taken = 0
    for sub in subscriptions:
        with sub.handle:
            while (result := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                sub.callback(result[0])
                taken += 1
    return taken


class FastTake:
    """Waits on a fixed set of subscriptions and hands every message to its subscription's callback.

    Parameters
    ----------
    context : rclpy.context.Context
    subscriptions : sequence of Subscription
        Created with ``node.create_subscription`` as usual; their callbacks receive the messages taken here,
        so a message is handled the same way whether the executor or this class takes it.
    """

    def __init__(self, context: Any, subscriptions: Sequence[Subscription]) -> None:
        self._context = context
        self._subscriptions = list(subscriptions)
        self._wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0, self._context.handle)
        self._handles = contextlib.ExitStack()
        for sub in self._subscriptions:
            self._handles.enter_context(sub.handle)
        self._takes = [(sub.handle.take_message, sub.msg_type, sub.raw, sub.callback) for sub in self._subscriptions]

    def close(self) -> None:
        """Release the subscription handles held since construction."""
        self._handles.close()

    def take_ready(self, until: float = math.inf) -> int:
        """Take the messages already queued, without waiting; returns how many were taken.

        Round robin, one message per subscription per round, until a round finds none or ``time.monotonic()``
        passes ``until`` (so the executor serves parameters and timers in between, however busy the topics are): a
        callback's publication usually reaches a later subscription of the same round (in one process the
        middleware delivers it at once), and a subscription is not asked again just to learn that it is empty.
        A node that must hold its whole backlog before deciding something takes it itself (:func:`take_all`).
        """
        taken = 0
        while True:
            before = taken
            for take, msg_type, raw, callback in self._takes:
                result = take(msg_type, raw)
                if result is not None:
                    callback(result[0])
                    taken += 1
            if taken == before or time.monotonic() >= until:
                return taken

    def wait(self, timeout: float, until: float = math.inf) -> int:
        """Wait up to ``timeout`` seconds (wall clock) for messages, take them; returns how many were taken.

        Taking stops at ``until`` (:meth:`take_ready`). Returns 0 on time-out or when the context is shutting down
        (check ``context.ok()``).
        """
        taken = self.take_ready(until)
        if taken:
            return taken
        deadline = time.monotonic() + timeout
        while self._context.ok():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return 0
            self._wait_set.clear_entities()
            for sub in self._subscriptions:
                self._wait_set.add_subscription(sub.handle)
            # Wake at least every 0.1 s so a shutdown or a stop request is noticed.
            self._wait_set.wait(int(min(remaining, 0.1) * 1e9))
            taken = self.take_ready(until)
            if taken:
                return taken
        return 0


class LockstepExecutor(SingleThreadedExecutor):
    """A single-threaded executor with a lean path for the per-step subscriptions of its nodes.

    Subscriptions marked with :func:`fast_subscriptions` are waited on together and taken with ``take_message``;
    the stock :meth:`spin_once` serves the rest when no per-step message came for :data:`IDLE_S` and at least every
    :data:`SERVE_PERIOD_S`. A message the stock path happens to take reaches the same callback.
    """

    def __init__(self, *, context: Any = None) -> None:
        super().__init__(context=context)
        self._stop_requested = False

    def request_stop(self) -> None:
        """End :meth:`spin` after the messages in hand (safe to call from a signal handler)."""
        self._stop_requested = True

    def spin(self) -> None:
        """Run the nodes until shutdown or :meth:`request_stop`."""
        subscriptions = [sub for node in self.get_nodes() for sub in getattr(node, _FAST, [])]
        fast = FastTake(self._context, subscriptions)
        served = time.monotonic()
        try:
            while self._context.ok() and not self._stop_requested:
                taken = fast.wait(IDLE_S, served + SERVE_PERIOD_S)
                if not taken or time.monotonic() - served >= SERVE_PERIOD_S:
                    self.spin_once(timeout_sec=0.0)
                    served = time.monotonic()
        finally:
            with contextlib.suppress(Exception):  # the context may be gone already; hand on what is queued
                fast.take_ready()
            fast.close()


def run_nodes(makers: Sequence[Callable[[], Node]], name: str, args: list[str] | None = None) -> int:
    """Run nodes on one :class:`LockstepExecutor` as a process's ``main``; return the exit code.

    Init, build every node, spin until SIGINT, SIGTERM or shutdown, destroy the nodes (in reverse order; a recorder
    closes its bag there), shut down. The signals stop the loop between messages rather than raising inside a
    callback, so no callback (e.g. a bag write) is cut in half. A ``ValueError`` while building (a bad file,
    parameter or set-point) or a start-up value rclpy refuses (out of its declared range, of the wrong type) is
    printed and gives exit code 2, and so do ROS arguments rcl cannot take (a ``--params-file`` that is missing or
    not valid YAML): one line each, no traceback.
    """
    try:
        rclpy.init(args=args)
    except _rclpy.RCLError as error:
        print(f"{name}: cannot start: {_rcl_reason(error)}", file=sys.stderr)
        return 2
    nodes: list[Node] = []
    try:
        for make in makers:
            nodes.append(make())
    except (ValueError, ParameterException) as error:
        print(f"{name}: {error}", file=sys.stderr)
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
        return 2
    executor = LockstepExecutor()

    def stop(_signum: int, _frame: FrameType | None) -> None:
        executor.request_stop()

    uninstall_signal_handlers()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    for node in nodes:
        executor.add_node(node)
    code = 0
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except _rclpy.RCLError:
        # A shutdown of the context under a running wait set: the end asked for, not a fault.
        if rclpy.ok():
            raise
    except Exception as error:
        # Several nodes may share the process: name the one whose callback raised, after the traceback.
        traceback.print_exc()
        culprit = _raising_node(error, nodes)
        print(f"{name}: node '{culprit.get_name()}' raised {type(error).__name__}: {error}" if culprit else
              f"{name}: {type(error).__name__}: {error}", file=sys.stderr, flush=True)
        code = 1
        if culprit is not None:
            _drain(executor, culprit)
    finally:
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def non_ros_args(argv: Sequence[str], name: str) -> list[str]:
    """Return ``argv`` without its ROS arguments (:func:`rclpy.utilities.remove_ros_args`), the program name left out.

    ROS arguments rcl cannot take (a ``--params-file`` that is missing or not valid YAML) end the process here with
    one line and exit code 2, as :func:`run_nodes` does for the nodes that have no arguments of their own.
    """
    try:
        return remove_ros_args(list(argv))[1:]
    except _rclpy.RCLError as error:
        print(f"{name}: cannot start: {_rcl_reason(error)}", file=sys.stderr)
        raise SystemExit(2) from None


def _rcl_reason(error: BaseException) -> str:
    """Return rcl's message in one line, without its C source locations (``, at /project/src/parse.c:841``)."""
    text = " ".join(str(error).split())
    text = re.sub(r",? at [^ ,]+\.c:\d+", "", text)
    return text.removeprefix("failed to initialize rcl: ")


def _raising_node(error: BaseException, nodes: Sequence[Node]) -> Node | None:
    """Return the innermost of ``nodes`` whose method is on ``error``'s traceback, if any."""
    found = None
    tb = error.__traceback__
    while tb is not None:
        owner: Any = tb.tb_frame.f_locals.get("self")
        if any(owner is node for node in nodes):
            found = owner
        tb = tb.tb_next
    return found


def _drain(executor: LockstepExecutor, culprit: Node) -> None:
    """Let the other nodes take what has been delivered to them already, for :data:`DRAIN_S`, before the end.

    A node of a composed process raising took a message its neighbours had not taken yet (the recorder lost the step
    before a controller's fault under load); the raising node is removed first, so it cannot raise again.
    """
    executor.remove_node(culprit)
    deadline = time.monotonic() + DRAIN_S
    with contextlib.suppress(Exception):  # the end goes on whatever a neighbour does now
        while time.monotonic() < deadline and rclpy.ok():
            executor.spin_once(timeout_sec=IDLE_S)
