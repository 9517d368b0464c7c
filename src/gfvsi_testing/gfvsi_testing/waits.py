"""Waits of the graph tests that follow progress rather than the wall clock.

A :class:`gfvsi_bringup.graph_client.GraphClient` that collects the per-step topics decodes each message in Python on
the stock executor; with the machine's cores busy (``make test-stress``) its backlog of a few thousand messages
took longer than the 10 s the tests allowed, although every message was there. A wait that gives up only after a
stretch without a new message fails on a graph that stopped, never on a slow host.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from gfvsi_bringup.graph_client import GraphClient, GraphError


def spin_until_collected(client: GraphClient, condition: Callable[[], bool], what: str,
                         abort: Callable[[], str | None] | None = None, idle_s: float = 10.0,
                         count: Callable[[], int] | None = None) -> None:
    """Serve ``client`` until ``condition()`` holds, as long as it collects a new message at least every ``idle_s``.

    ``count`` says how many messages have been collected (default: the client's measurements, references and
    commands), for a test that collects with a subscription of its own.

    Raises
    ------
    GraphError
        Naming ``what``, after ``idle_s`` of wall clock without a new message; or with ``abort()``'s message (see
        :meth:`GraphClient.spin_until`).
    """

    def collected() -> int:
        if count is not None:
            return count()
        return len(client.measurements) + len(client.references) + len(client.commands)

    def progressed(seen: int) -> bool:
        return condition() or collected() > seen

    while not condition():
        seen = collected()
        try:
            client.spin_until(functools.partial(progressed, seen), idle_s, what, abort)
        except GraphError as error:
            raise GraphError(f"{error}, with no new message for {idle_s:g} s (collected {seen})") from None
