"""Rig-style field logs made from a simulated run (for tests, samples and benchmarks).

Real rig exports: one channel per signal, ``std_msgs/Float64`` without header, in rpm and
kN·m, at 50-100 Hz from a high-frequency top-drive recorder or ~1 Hz from an EDR, with
-999.25 standing for a missing value. Written with rosbags' writers as a ROS 1 ``.bag``
or a ROS 2 bag (MCAP). File adapter.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring_sim.core.scenarios import Trajectory

RPM = 2 * np.pi / 60  # rad/s per rpm
NULL = -999.25
EPOCH_NS = 1_797_000_000 * 10**9  # a 2026 wall-clock start, as a rig logger would stamp

FIELD_MAP = """\
# where each signal is in a rig export (made by bags.field_log)
time: log
signals:
  surface_speed:  {topic: /rig/topdrive/rpm, field: data, scale: 0.10471975512, null: -999.25}
  surface_torque: {topic: /rig/topdrive/torque, field: data, scale: 1000.0, null: [-999.25, -999]}
  bit_speed:      {topic: /mwd/rpm, field: data, scale: 0.10471975512, null: -999.25}
"""


def channels(traj: Trajectory, rate: float, bit_rate: float = 1.0, null_every: int = 0):
    """{topic: (log times ns, values)} in rig units, decimated from the trajectory."""
    t = traj.t
    step = max(1, int(round((1.0 / rate) / (t[1] - t[0]))))
    idx = np.arange(0, t.size, step)
    bstep = max(1, int(round((1.0 / bit_rate) / (t[1] - t[0]))))
    bidx = np.arange(0, t.size, bstep)
    rpm = traj.surface_speed[idx] / RPM
    knm = traj.motor_torque[idx] / 1000.0
    bit = traj.truth.bit_speed[bidx] / RPM
    if null_every:
        rpm[null_every // 2 :: null_every] = NULL
        knm[null_every // 3 :: null_every] = -999.0
        bit[3::7] = NULL
    times = EPOCH_NS + np.round(t[idx] * 1e9).astype(np.int64)
    btimes = EPOCH_NS + np.round(t[bidx] * 1e9).astype(np.int64)
    return {
        "/rig/topdrive/rpm": (times, rpm),
        "/rig/topdrive/torque": (times, knm),
        "/mwd/rpm": (btimes, bit),
    }


def write_field_log(
    path: str | Path, traj: Trajectory, rate: float = 50.0, bit_rate: float = 1.0, null_every: int = 0
) -> Path:
    """A ROS 1 ``.bag`` (path ending in .bag) or a ROS 2 MCAP bag directory."""
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    chans = channels(traj, rate, bit_rate, null_every)
    events = sorted((int(t), topic, float(v)) for topic, (ts, vs) in chans.items() for t, v in zip(ts, vs))
    if path.suffix == ".bag":
        from rosbags.rosbag1 import Writer

        store = get_typestore(Stores.ROS1_NOETIC)
        writer = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        store = get_typestore(Stores.ROS2_JAZZY)
        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    Float64 = store.types["std_msgs/msg/Float64"]
    with writer:
        conns = {topic: writer.add_connection(topic, "std_msgs/msg/Float64", typestore=store) for topic in chans}
        ser = store.serialize_ros1 if path.suffix == ".bag" else store.serialize_cdr
        for t, topic, v in events:
            writer.write(conns[topic], t, bytes(ser(Float64(data=v), "std_msgs/msg/Float64")))
    return path
