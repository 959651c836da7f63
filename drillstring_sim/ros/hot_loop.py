"""The spin loop of the entry points, with a lean path for the high-rate subscriptions.

rclpy's (Jazzy) executor rebuilds its wait set in Python for every wait and hands out one
message per ready subscription each time. On the 2-core rig computer that costs 0.5 ms a
message (the echo peer in ``bench/run.py`` alone: 10 s of CPU for 20 000 messages), more than the
observer's own work, so at 1 kHz (two input messages a sample) the observer used a whole core
and fell behind (`bench/JOURNAL.md`, 2026-12-24). A node names its high-rate subscriptions in
``hot_subscriptions()``; while they carry traffic this loop waits on them alone, in a wait set
it keeps, takes everything each holds (up to ``DRAIN_BATCH``) in order and calls their
callbacks, and gives the executor a turn at least every ``POLL_S`` for the rest: timers,
services, parameter and QoS events, other subscriptions. When the hot subscriptions fall quiet
for a whole ``POLL_S`` the executor waits on everything, as before, so an idle node costs nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

DRAIN_BATCH = 256  # messages taken from one subscription per wait at most
POLL_S = 0.01  # the executor's turn comes at least this often while the hot path is busy
IDLE_WAIT_S = 0.2  # the executor's wait when the hot path is quiet (a stop request is seen within it)


def hot_subscriptions(nodes: Sequence) -> list:
    """The nodes' high-rate subscriptions (a node without ``hot_subscriptions`` has none)."""
    out = []
    for n in nodes:
        named = getattr(n, "hot_subscriptions", None)
        if named is not None:
            out.extend(s for s in named() if s is not None)
    return out


class HotLoop:
    """``run_once()`` repeatedly until ``stopped()``: see the module's text."""

    def __init__(self, executor, nodes: Sequence, context) -> None:
        self.executor, self.nodes, self.context = executor, list(nodes), context
        self.busy = False
        self.next_poll = 0.0
        self._ws = None
        self._ws_for: tuple = ()

    def run(self, stopped: Callable[[], bool]) -> None:
        while self.context.ok() and not stopped():
            self.run_once()

    def run_once(self) -> None:
        subs = hot_subscriptions(self.nodes)
        if not subs or not self.busy:
            self.executor.spin_once(timeout_sec=IDLE_WAIT_S)  # everything, hot subscriptions too
            self.busy = bool(subs)
            self.next_poll = time.monotonic() + POLL_S
            return
        now = time.monotonic()
        if now >= self.next_poll:
            self.executor.spin_once(timeout_sec=0.0)
            self.next_poll = now + POLL_S
        self.busy = self._take(subs, max(0.0, self.next_poll - time.monotonic()))

    def _wait_set(self, subs: list):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        key = tuple(id(s) for s in subs)
        if self._ws is None or key != self._ws_for:
            with self.context.handle:
                self._ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, self.context.handle)
            self._ws_for = key
        return self._ws

    def _take(self, subs: list, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for the hot subscriptions, run what they hold; True if any."""
        from rclpy.exceptions import InvalidHandle
        from rclpy.subscription import Subscription

        ws = self._wait_set(subs)
        try:
            ws.clear_entities()
            for s in subs:
                with s.handle:
                    ws.add_subscription(s.handle)
            with self.context.handle:
                ws.wait(int(timeout_s * 1e9))
            ready = ws.get_ready_entities("subscription")
        except InvalidHandle:  # a subscription destroyed meanwhile (a node reconfigured): next round
            self._ws = None
            return True
        took = False
        for s in subs:
            if s.handle.pointer not in ready:
                continue
            whole = s._callback_type is not Subscription.CallbackType.MessageOnly
            for _ in range(DRAIN_BATCH):
                try:
                    with s.handle:
                        info = s.handle.take_message(s.msg_type, s.raw)
                except InvalidHandle:
                    break
                if info is None:
                    break
                took = True
                if whole:
                    s.callback(*info)
                else:
                    s.callback(info[0])
        return took
