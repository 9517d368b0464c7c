"""The lean per-step path of the lockstep nodes: an rclpy wait set plus ``take_message``, outside the executor.

The stock executor costs about 90 us per delivered callback (a one-off measurement on the development machine that
no benchmark repeats); waiting on the per-step subscriptions directly and taking their messages costs a fraction of
that. Everything else a node has (parameter services, timers) is
still served by the executor, spun between steps.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription


class FastTake:
    """Waits on a fixed set of subscriptions and hands every message to its subscription's callback.

    Parameters
    ----------
    node : rclpy.node.Node
    subscriptions : sequence of Subscription
        Created with ``node.create_subscription`` as usual; their callbacks receive the messages taken here,
        so a message is handled the same way whether the executor or this class takes it.
    """

    def __init__(self, node: Node, subscriptions: Sequence[Subscription]) -> None:
        self._context = node.context
        self._subscriptions = list(subscriptions)
        self._callbacks: list[Callable[[Any], None]] = [sub.callback for sub in self._subscriptions]
        self._wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0, self._context.handle)
        self._handles = contextlib.ExitStack()
        for sub in self._subscriptions:
            self._handles.enter_context(sub.handle)

    def close(self) -> None:
        """Release the subscription handles held since construction."""
        self._handles.close()

    def take_ready(self) -> int:
        """Take every message already queued, without waiting; returns how many were taken."""
        taken = 0
        for sub, callback in zip(self._subscriptions, self._callbacks, strict=True):
            while True:
                result = sub.handle.take_message(sub.msg_type, sub.raw)
                if result is None:
                    break
                callback(result[0])
                taken += 1
        return taken

    def wait(self, timeout: float) -> int:
        """Wait up to ``timeout`` seconds (wall clock) for messages, take them; returns how many were taken.

        Returns 0 on time-out or when the context is shutting down (check ``context.ok()``).
        """
        taken = self.take_ready()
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
            # Wake at least every 0.1 s so a shutdown (Ctrl-C) is noticed.
            self._wait_set.wait(int(min(remaining, 0.1) * 1e9))
            taken = self.take_ready()
            if taken:
                return taken
        return 0


def wait_for_readers(node: Node, publisher: Publisher, count: int, executor: SingleThreadedExecutor) -> None:
    """Hold, serving the executor, until ``publisher`` has matched ``count`` readers.

    The per-step topics are volatile: a reader that matches after a message was published never gets it, and
    a reader seeing the writer does not mean the writer has matched the reader yet; only the writer's side can
    tell, so each publishing node waits here before its first message.
    """
    logged = False
    while rclpy.ok() and publisher.get_subscription_count() < count:
        if not logged:
            node.get_logger().info(f"waiting for {count} reader(s) of {publisher.topic_name}")
            logged = True
        executor.spin_once(timeout_sec=0.02)


class LockstepNode(Protocol):
    """A node with a lean per-step loop that spins ``executor`` between steps for everything else."""

    def run(self, executor: SingleThreadedExecutor) -> None:
        """Run the per-step loop until shutdown, spinning ``executor`` between steps."""

    def destroy_node(self) -> None:
        """Destroy the node and what it holds (the rclpy ``Node`` method)."""


def run_node(make_node: Callable[[], LockstepNode], name: str, args: list[str] | None = None) -> int:
    """Run a lockstep node as its ``main``: init, build, run until Ctrl-C or shutdown, clean up; return the exit code.

    A ``ValueError`` while building (a bad file, parameter or set-point) or a start-up value rclpy refuses (out of
    its declared range, of the wrong type, e.g. from ``--params-file``) is printed and gives exit code 2.
    """
    rclpy.init(args=args)
    try:
        node = make_node()
    except (ValueError, ParameterException) as error:
        print(f"{name}: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        node.run(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except _rclpy.RCLError:
        # SIGTERM/SIGINT shut the context down under a running wait set: the end asked for, not a fault.
        if rclpy.ok():
            raise
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
