"""Encode simulator samples as the CDR messages of the topic table (offline, no rclpy)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from drillstring_sim.core.scenarios import Trajectory
from drillstring_sim.io import topics as T
from drillstring_sim.io.bag_writer import BagWriter, QosProfile, typestore


def _types():
    ts = typestore()
    return ts, ts.types


def trajectory_messages(traj: Trajectory) -> Iterator[tuple[str, int, bytes]]:
    """(topic, stamp ns, CDR bytes) for every sample, in time order, 4 topics per sample."""
    stamps, payloads = trajectory_payloads(traj)
    order = list(payloads)
    for k in range(stamps.size):
        ns = int(stamps[k])
        for topic in order:
            yield topic, ns, payloads[topic][k].tobytes()


def trajectory_payloads(traj: Trajectory) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The stamps (N,) ns and, per topic in publishing order, the (N, L) uint8 CDR messages.

    One message per topic is built with rosbags' serializer; the rest are that template
    with the numbers filled in by numpy (same bytes, ~50x faster for hour-long logs)."""
    from drillstring_sim.io.cdr import Layout, encode_like_array

    ts, ty = _types()
    stamps = np.round(traj.truth.t * 1e9).astype(np.int64)
    sec, nsec = stamps // 1_000_000_000, stamps % 1_000_000_000
    templates = _templates(ty)
    stamp_cols = {("header", "stamp", "sec"): sec, ("header", "stamp", "nanosec"): nsec}
    columns = _columns(traj)
    encoded = {}
    for topic, msg in templates.items():
        msgtype = T.SIMULATOR_TOPICS[topic]
        template = bytes(ts.serialize_cdr(msg, msgtype))
        encoded[topic] = encode_like_array(template, Layout(ts, msgtype, template), {**stamp_cols, **columns[topic]})
    return stamps, encoded


def _templates(ty: dict) -> dict:
    """Per topic in publishing order, a message of its type (rosbags' classes ``ty``) with zeros where
    the samples go: the template ``trajectory_payloads`` fills in."""
    Time, Header = ty["builtin_interfaces/msg/Time"], ty["std_msgs/msg/Header"]
    JointState, Battery = ty[T.JOINT_STATE], ty[T.BATTERY_STATE]
    Wrench, WrenchSt, Vec = ty["geometry_msgs/msg/Wrench"], ty[T.WRENCH_STAMPED], ty["geometry_msgs/msg/Vector3"]
    nan = math.nan
    one = np.array([0.0])
    header = Header(stamp=Time(sec=0, nanosec=0), frame_id=T.FRAME_ID)
    return {
        T.SURFACE_JOINT_STATES: JointState(header=header, name=[T.TOP_JOINT], position=one, velocity=one, effort=one),
        T.MOTOR_POWER: Battery(
            header=header,
            voltage=0.0,
            temperature=nan,
            current=0.0,
            charge=nan,
            capacity=nan,
            design_capacity=nan,
            percentage=nan,
            power_supply_status=0,
            power_supply_health=0,
            power_supply_technology=0,
            present=True,
            cell_voltage=np.zeros(0, dtype=np.float32),
            cell_temperature=np.zeros(0, dtype=np.float32),
            location="top_drive",
            serial_number="",
        ),
        T.WEIGHT_ON_BIT: WrenchSt(
            header=header, wrench=Wrench(force=Vec(x=0.0, y=0.0, z=0.0), torque=Vec(x=0.0, y=0.0, z=0.0))
        ),
        T.TRUTH_BIT: JointState(
            header=Header(stamp=Time(sec=0, nanosec=0), frame_id=T.FRAME_ID),
            name=[T.BIT_JOINT],
            position=one,
            velocity=one,
            effort=one,
        ),
    }


def _columns(traj: Trajectory) -> dict[str, dict[tuple, np.ndarray]]:
    """Per topic, the samples (N,) of the run for each field path of its message (the stamps aside)."""
    s = traj.truth
    p = traj.scenario.parameters
    return {
        T.SURFACE_JOINT_STATES: {
            ("position", 0): s.top_angle,
            ("velocity", 0): traj.surface_speed,
            ("effort", 0): p.K * traj.motor_current,
        },
        T.MOTOR_POWER: {("voltage",): s.voltage, ("current",): traj.motor_current},
        T.WEIGHT_ON_BIT: {("wrench", "force", "z"): s.wob * p.g},
        T.TRUTH_BIT: {("position", 0): s.bit_angle, ("velocity", 0): s.bit_speed, ("effort", 0): s.tob},
    }


SENSOR_QOS = QosProfile(reliability="reliable", durability="volatile", depth=100)


def write_trajectory(traj, directory, force: bool = False, blocks: bool = True) -> BagWriter:
    """Write a simulated run (a Trajectory, or an iterable of chunks of one) as a rosbag2
    bag directory; log time = publish time = stamp. ``blocks`` packs each chunk's messages with
    numpy (``BagWriter.write_block``); False writes them one by one through mcap's Writer
    (the same messages, for comparison)."""
    bag = BagWriter(directory, force=force, flush_period=None, blocks=blocks)
    try:
        for name, msgtype in T.SIMULATOR_TOPICS.items():
            bag.add_topic(name, msgtype, [SENSOR_QOS])
        for piece in [traj] if isinstance(traj, Trajectory) else traj:
            stamps, payloads = trajectory_payloads(piece)
            bag.write_block(stamps, payloads)
    finally:
        bag.close()
    return bag
