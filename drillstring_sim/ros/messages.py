"""Stamps and the messages of the topic table, built in one place (ROS adapter code).

Time inside is integer nanoseconds; ``stamp``/``stamp_ns`` convert at the edge. The
builders make the messages the simulator, the observer and the replay publish, with the
layouts of ``drillstring_sim.io.topics`` (units SI: rad, rad/s, N·m, V, A, N).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3, Wrench, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import Header

from drillstring_sim.io import topics as T

NS_PER_S = 1_000_000_000
TRUTH_FRAME_ID = T.FRAME_ID + "_truth"


def ns(sec: int, nanosec: int) -> int:
    """A stamp's (sec, nanosec) as integer nanoseconds."""
    return int(sec) * NS_PER_S + int(nanosec)


def stamp(t_ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(t: Time) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return ns(t.sec, t.nanosec)


def header(t_ns: int, frame_id: str = T.FRAME_ID) -> Header:
    return Header(stamp=stamp(t_ns), frame_id=frame_id)


def clock(t_ns: int) -> Clock:
    """The ``/clock`` message of simulated (or log) time ``t_ns``."""
    return Clock(clock=stamp(t_ns))


def surface_joint_state(hdr: Header, angle: float, speed: float, torque: float) -> JointState:
    """``/drillstring/surface/joint_states``: top-drive angle [rad], speed Ωt [rad/s], torque [N·m] (NaN: unknown)."""
    return JointState(
        header=hdr, name=[T.TOP_JOINT], position=[float(angle)], velocity=[float(speed)], effort=[float(torque)]
    )


def bit_joint_state(hdr: Header, angle: float, speed: float, tob: float) -> JointState:
    """The bit joint (truth or estimate): angle [rad], speed Ωb [rad/s], torque on bit Tob [N·m]."""
    return JointState(
        header=hdr, name=[T.BIT_JOINT], position=[float(angle)], velocity=[float(speed)], effort=[float(tob)]
    )


def motor_power(hdr: Header, voltage: float, current: float, location: str = "") -> BatteryState:
    """``/drillstring/motor/power``: armature voltage [V] and current [A]; the battery fields NaN/unknown."""
    nan = math.nan
    return BatteryState(
        header=hdr,
        voltage=float(voltage),
        temperature=nan,
        current=float(current),
        charge=nan,
        capacity=nan,
        design_capacity=nan,
        percentage=nan,
        power_supply_status=BatteryState.POWER_SUPPLY_STATUS_UNKNOWN,
        power_supply_health=BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN,
        power_supply_technology=BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN,
        present=True,
        location=location,
    )


def weight_on_bit(hdr: Header, force: float) -> WrenchStamped:
    """``/drillstring/weight_on_bit``: the axial force on the bit [N] as force.z."""
    return WrenchStamped(header=hdr, wrench=Wrench(force=Vector3(x=0.0, y=0.0, z=float(force)), torque=Vector3()))


def mapped_sample(
    t_ns: int,
    speed: float,
    torque: float | None,
    voltage: float | None,
    current: float | None,
    bit_speed: float | None,
    tob: float | None,
):
    """The messages of one sample of mapped log signals (``drillstring_replay --map``):
    (topic, message class, message) for the surface joint state, the motor power when
    both voltage and current are known, and the truth when the bit speed is known and
    finite. Missing values (None) of the torque and the torque on bit are NaN."""
    nan = math.nan
    hdr = header(t_ns)
    yield T.SURFACE_JOINT_STATES, JointState, surface_joint_state(hdr, nan, speed, nan if torque is None else torque)
    if current is not None and voltage is not None:
        yield T.MOTOR_POWER, BatteryState, motor_power(hdr, voltage, current)
    if bit_speed is not None and math.isfinite(bit_speed):
        yield (
            T.TRUTH_BIT,
            JointState,
            bit_joint_state(header(t_ns, TRUTH_FRAME_ID), nan, bit_speed, nan if tob is None else tob),
        )
