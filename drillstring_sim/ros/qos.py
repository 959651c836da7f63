"""The QoS profiles of the nodes' publishers and subscriptions (ROS adapter code)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

RELIABLE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def sensor_qos(reliable: bool, depth: int = 1000) -> QoSProfile:
    """Subscriptions: best effort matches best-effort and reliable publishers alike."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


# the stick-slip events and status: the last ones wait for a late joiner (a recorder started mid-run,
# Foxglove connected later, a restarted HMI)
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=20,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


# the current status only: a late joiner gets the last one, not a history of stale ones
LATCHED_LAST = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def offered(transient_local: bool) -> QoSProfile:
    """A replay's publisher offering what the recorded one offered (durability, reliable)."""
    return LATCHED if transient_local else RELIABLE
