"""The topic table: names and types shared by the simulator, observer, recorder and tools."""

from __future__ import annotations

SURFACE_JOINT_STATES = "/drillstring/surface/joint_states"  # sensor_msgs/JointState ["top_drive"]
MOTOR_POWER = "/drillstring/motor/power"  # sensor_msgs/BatteryState: voltage, current
WEIGHT_ON_BIT = "/drillstring/surface/weight_on_bit"  # geometry_msgs/WrenchStamped force.z = WOB·g
TRUTH_BIT = "/drillstring/truth/bit"  # sensor_msgs/JointState ["bit"], simulator ground truth
# sensor_msgs/JointState ["bit"], measured downhole (MWD, a rig export's bit speed and torque on bit, imported by
# drillstring_import): velocity[0] = bit speed [rad/s], effort[0] = torque on bit [N·m], position[0] NaN
DOWNHOLE_BIT = "/drillstring/downhole/bit"
# a rig recorder's channels, imported by drillstring_import (issue 25), sensor_msgs/JointState each:
# ["min", "max"]: velocity = the interval's least and largest surface speed [rad/s], effort = torque [N·m]
SURFACE_INTERVAL = "/drillstring/surface/interval"
# ["bit", "hole"]: position = the bit's and the hole's measured depth [m]
DEPTH = "/drillstring/surface/depth"
# ["min", "max", "peak_to_peak"]: velocity = a downhole tool's interval least, largest and peak-to-peak speed [rad/s]
DOWNHOLE_BIT_INTERVAL = "/drillstring/downhole/bit_interval"
ESTIMATE_BIT = "/drillstring/estimate/bit"  # sensor_msgs/JointState ["bit"]
# sensor_msgs/JointState ["bit"], the fixed-lag smoothed estimate (observer `lag` > 0 s): published `lag` s
# late, stamped with the time it is an estimate for
ESTIMATE_BIT_SMOOTHED = "/drillstring/estimate/bit_smoothed"
# sensor_msgs/JointState ["bit"], the wave relation's estimate (a long string, its geometry in `params_file`):
# published its lag (τ plus the smoothing) late, stamped with the time it is an estimate for, position[0] NaN
ESTIMATE_BIT_WAVE = "/drillstring/estimate/bit_wave"
ESTIMATE_STATE = "/drillstring/estimate/state"  # sensor_msgs/JointState, full estimated state
STICK_SLIP = "/drillstring/stick_slip"  # diagnostic_msgs/DiagnosticArray, events
# sensor_msgs/JointState, one per surface-indicator window (results.mcap; stamped at the window's end):
# position[] = INDICATOR_FIELDS (its name[] says the same)
SURFACE_INDICATORS = "/drillstring/surface_indicators"
# sensor_msgs/JointState, position[] = ssi, stuck_share, period_s, min_bit_speed, max_bit_speed,
# severity_level (0 none, 1 mild, 2 severe: the judged class), advice_motor_voltage, advice_weight_on_bit,
# cycle_severity_level (the last one-period window's own class), rig_state_level, detector_input_level,
# detector_lag_s (STATUS_FIELDS)
STICK_SLIP_STATUS = "/drillstring/stick_slip/status"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"

JOINT_STATE = "sensor_msgs/msg/JointState"
BATTERY_STATE = "sensor_msgs/msg/BatteryState"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

SIMULATOR_TOPICS = {
    SURFACE_JOINT_STATES: JOINT_STATE,
    MOTOR_POWER: BATTERY_STATE,
    WEIGHT_ON_BIT: WRENCH_STAMPED,
    TRUTH_BIT: JOINT_STATE,
}
# what drillstring_import writes besides the simulator's surface topics
MEASURED_TOPICS = {
    DOWNHOLE_BIT: JOINT_STATE,
    SURFACE_INTERVAL: JOINT_STATE,
    DEPTH: JOINT_STATE,
    DOWNHOLE_BIT_INTERVAL: JOINT_STATE,
}
OBSERVER_TOPICS = {
    ESTIMATE_BIT: JOINT_STATE,
    ESTIMATE_BIT_SMOOTHED: JOINT_STATE,
    ESTIMATE_BIT_WAVE: JOINT_STATE,
    ESTIMATE_STATE: JOINT_STATE,
    STICK_SLIP: DIAGNOSTIC_ARRAY,
    STICK_SLIP_STATUS: JOINT_STATE,
}
# what an observer takes in: drillstring_replay republishes only these by default (and its own /clock),
# so a live observer's outputs are not published next to the recorded ones
INPUT_TOPICS = (SURFACE_JOINT_STATES, MOTOR_POWER, WEIGHT_ON_BIT, CLOCK)
# the layout of STICK_SLIP_STATUS's position[] (its name[] says the same)
STATUS_FIELDS = (
    "ssi",
    "stuck_share",
    "period_s",
    "min_bit_speed",
    "max_bit_speed",
    "severity_level",
    "advice_motor_voltage",
    "advice_weight_on_bit",
    "cycle_severity_level",
    "rig_state_level",
    "detector_input_level",
    "detector_lag_s",
    "advice_surface_speed",
)  # the advice (V, kg) while stick-slip lasts, else NaN; the class of the last window alone (one period, the SSI's);
# the rig's state (0 not rotating, 1 stalled, 2 rotating, 3 off bottom, 4 on bottom); what the detector runs on
# (0 the lumped estimate, 1 the wave relation's on a long string) and how late [s] (0 lumped; NaN until known);
# the advised surface speed [rad/s] (a speed-controlled drive's only setting: its voltage is NaN), appended last
FRAME_ID = "drillstring"
TOP_JOINT = "top_drive"
BIT_JOINT = "bit"
# the layout of SURFACE_INDICATORS's position[]: class_level 0 none, 1 mild, 2 severe (the bit stopping), -1 not
# classified; on_bottom 1 where the window counted; NaN where a figure is not known
INDICATOR_FIELDS = (
    "torque_spread_index",
    "rpm_spread",
    "bit_ssi_est",
    "bit_ssi_lower_bound",
    "class_level",
    "on_bottom",
    "bit_depth_m",
    "bit_ssi_measured",
    "string_period_s",
)
