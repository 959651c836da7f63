"""Encode simulator samples as the CDR messages of the topic table (offline, no rclpy)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from . import topics as T
from .bagwriter import BagWriter, QosProfile, typestore
from .scenarios import Trajectory


def _types():
    ts = typestore()
    return ts, ts.types


def trajectory_messages(traj: Trajectory) -> Iterator[tuple[str, int, bytes]]:
    """(topic, stamp ns, CDR bytes) for every sample, in time order, 4 topics per sample."""
    ts, ty = _types()
    Time, Header = ty["builtin_interfaces/msg/Time"], ty["std_msgs/msg/Header"]
    JointState, Battery = ty[T.JOINT_STATE], ty[T.BATTERY_STATE]
    Wrench, WrenchSt, Vec = ty["geometry_msgs/msg/Wrench"], ty[T.WRENCH_STAMPED], ty["geometry_msgs/msg/Vector3"]
    s = traj.truth
    p = traj.scenario.parameters
    stamps = np.round(s.t * 1e9).astype(np.int64)
    nan = math.nan
    zero3 = Vec(x=0.0, y=0.0, z=0.0)
    empty = np.zeros(0, dtype=np.float32)
    for k in range(stamps.size):
        ns = int(stamps[k])
        header = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=T.FRAME_ID)
        top = JointState(
            header=header,
            name=[T.TOP_JOINT],
            position=np.array([s.top_angle[k]]),
            velocity=np.array([traj.surface_speed[k]]),
            effort=np.array([p.K * traj.motor_current[k]]),
        )
        yield T.SURFACE_JOINT_STATES, ns, bytes(ts.serialize_cdr(top, T.JOINT_STATE))
        power = Battery(
            header=header,
            voltage=float(s.voltage[k]),
            temperature=nan,
            current=float(traj.motor_current[k]),
            charge=nan,
            capacity=nan,
            design_capacity=nan,
            percentage=nan,
            power_supply_status=0,
            power_supply_health=0,
            power_supply_technology=0,
            present=True,
            cell_voltage=empty,
            cell_temperature=empty,
            location="top_drive",
            serial_number="",
        )
        yield T.MOTOR_POWER, ns, bytes(ts.serialize_cdr(power, T.BATTERY_STATE))
        wob = WrenchSt(header=header, wrench=Wrench(force=Vec(x=0.0, y=0.0, z=float(s.wob[k] * p.g)), torque=zero3))
        yield T.WEIGHT_ON_BIT, ns, bytes(ts.serialize_cdr(wob, T.WRENCH_STAMPED))
        truth = JointState(
            header=header,
            name=[T.BIT_JOINT],
            position=np.array([s.bit_angle[k]]),
            velocity=np.array([s.bit_speed[k]]),
            effort=np.array([s.tob[k]]),
        )
        yield T.TRUTH_BIT, ns, bytes(ts.serialize_cdr(truth, T.JOINT_STATE))


SENSOR_QOS = QosProfile(reliability="reliable", durability="volatile", depth=100)


def write_trajectory(traj: Trajectory, directory, force: bool = False) -> BagWriter:
    """Write a simulated run as a rosbag2 bag directory; log time = stamp."""
    bag = BagWriter(directory, force=force, flush_period=None)
    try:
        for name, msgtype in T.SIMULATOR_TOPICS.items():
            bag.add_topic(name, msgtype, [SENSOR_QOS])
        for topic, ns, data in trajectory_messages(traj):
            bag.write(topic, data, ns, ns)
    finally:
        bag.close()
    return bag
