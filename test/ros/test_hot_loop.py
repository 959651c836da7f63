"""The lean spin loop of the entry points (drillstring_sim/ros/hot_loop.py), in process on a real DDS graph:
every message of the hot subscription in order, the executor's timers and other subscriptions still served."""

from __future__ import annotations

import time

import pytest

pytestmark = pytest.mark.ros


def test_hot_loop_takes_every_message_in_order_and_serves_the_rest(ctx):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Int64

    from drillstring_sim.ros.hot_loop import HotLoop

    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)

    class Sink(Node):
        def __init__(self):
            super().__init__("hot_sink", context=ctx)
            self.got, self.other, self.ticks = [], [], 0
            self.hot = self.create_subscription(Int64, "/hot", lambda m: self.got.append(m.data), qos)
            self.create_subscription(Int64, "/cold", lambda m: self.other.append(m.data), qos)
            self.create_timer(0.05, self._tick)

        def _tick(self):
            self.ticks += 1

        def hot_subscriptions(self):
            return (self.hot,)

    sink = Sink()
    src = Node("hot_source", context=ctx)
    hot, cold = src.create_publisher(Int64, "/hot", qos), src.create_publisher(Int64, "/cold", qos)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(sink)
    loop = HotLoop(ex, [sink], ctx)
    try:
        end = time.monotonic() + 20
        while (hot.get_subscription_count() < 1 or cold.get_subscription_count() < 1) and time.monotonic() < end:
            loop.run_once()
        for k in range(3000):  # a burst: far more than one wait's worth
            hot.publish(Int64(data=k))
        cold.publish(Int64(data=-1))
        end = time.monotonic() + 20
        while (len(sink.got) < 3000 or not sink.other) and time.monotonic() < end:
            loop.run_once()
        assert sink.got == list(range(3000))
        assert sink.other == [-1]
        ticks = sink.ticks
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # quiet: the executor waits on everything, the timer keeps ticking
            loop.run_once()
        assert sink.ticks >= ticks + 5
    finally:
        ex.shutdown()
        sink.destroy_node()
        src.destroy_node()
