"""results.mcap: the observer's outputs over a whole log, to open beside it in Foxglove (file adapter)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring_observer.core.analysis import Part
from drillstring_observer.core.lowrate import IndicatorRows
from drillstring_observer.io.outputs.files import open_output
from drillstring_sim.errors import BagError

RESULTS_CHUNK = 1 << 20  # uncompressed bytes per MCAP chunk (the mcap library's default)
# zstd level of its chunks: level 1 compresses these chunks (repeating JointState records) to
# the same size as the library's default level 3 in about 0.6x the time (bench/io_speed.py)
RESULTS_LEVEL = 1
# results.mcap's modes (``drillstring_analyze --results-mcap``): every sample, the first sample of each
# DECIMATED_NS (10 Hz: 39 points a stick-slip period of Table 1's rig, what a Foxglove plot needs; the
# estimates of every sample are in estimates.parquet), or no file
FULL, DECIMATED, NONE = "full", "decimated", "none"
RESULTS_MODES = (FULL, DECIMATED, NONE)
DECIMATED_NS = 100_000_000


class ResultsMcap:
    """results.mcap: the live observer's topics (estimate/bit, estimate/state, stick_slip)
    for the whole log, stamped as the input (profile ros2, to open beside the log in
    Foxglove), written chunk by chunk; an event goes in after the first sample at or
    past its time. ``every_ns`` > 0: the estimates of the first sample in each ``every_ns`` of log
    time only (the events and the surface indicators all the same)."""

    def __init__(self, path: Path, names: tuple[str, ...], every_ns: int = 0) -> None:
        from drillstring_sim.io import topics as T
        from drillstring_sim.io.bag_writer import SENSOR_QOS_YAML, message_definition
        from drillstring_sim.io.mcap_blocks import BlockWriter

        self.path = path
        self.names = list(names)
        self.fh = open_output(path, "wb")
        try:
            self.w = w = BlockWriter(
                self.fh,
                profile="ros2",
                library="drillstring_monitor analyze",
                chunk_size=RESULTS_CHUNK,
                level=RESULTS_LEVEL,
            )
            js = w.register_schema(T.JOINT_STATE, "ros2msg", message_definition(T.JOINT_STATE).encode())
            da = w.register_schema(T.DIAGNOSTIC_ARRAY, "ros2msg", message_definition(T.DIAGNOSTIC_ARRAY).encode())
            meta = {"offered_qos_profiles": SENSOR_QOS_YAML}
            self.c_bit = w.register_channel(T.ESTIMATE_BIT, "cdr", js, meta)
            self.c_state = w.register_channel(T.ESTIMATE_STATE, "cdr", js, meta)
            self.c_ev = w.register_channel(T.STICK_SLIP, "cdr", da, meta)
            self.c_ind = w.register_channel(T.SURFACE_INDICATORS, "cdr", js, meta)
        except OSError as err:
            raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
        self.n = 0
        self.ei = 0  # events written
        self.every_ns = every_ns
        self.last_bin: int | None = None  # the decimation bin of the last sample kept

    def add(self, part: Part, events: list) -> None:
        from drillstring_observer.io.outputs.event_messages import event_array_cdr
        from drillstring_sim.io import topics as T
        from drillstring_sim.io.cdr import encode_joint_states_array

        if part.z is None:  # no observer estimate (a slow log): the surface indicators only, at the end
            return
        ok = np.all(np.isfinite(part.z), axis=1)
        t_ns, z = part.signals.t_ns[ok], part.z[ok]
        if self.every_ns and t_ns.size:
            t_ns, z = self._decimate(t_ns, z)
        if not t_ns.size:
            return
        names = self.names
        iw, ib, it = names.index("twist"), names.index("bit_speed"), names.index("torque_on_bit")
        bit = encode_joint_states_array(
            t_ns, T.FRAME_ID, [T.BIT_JOINT], [np.full(t_ns.size, np.nan) - z[:, iw]], [z[:, ib]], [z[:, it]]
        )
        state = encode_joint_states_array(t_ns, T.FRAME_ID, names, [z[:, j] for j in range(len(names))], None, None)
        # events due in this part: after the first sample at or past their time
        due = []
        while self.ei < len(events) and events[self.ei].time * 1e9 <= t_ns[-1]:
            due.append(events[self.ei])
            self.ei += 1
        at = np.searchsorted(t_ns, [e.time * 1e9 for e in due], side="left").tolist()
        lo = 0
        try:
            for e, k in zip(due, at):
                self.w.add_block(t_ns[lo : k + 1], [(self.c_bit, bit[lo : k + 1]), (self.c_state, state[lo : k + 1])])
                t = int(t_ns[k])
                self.w.add_message(self.c_ev, t, event_array_cdr(e, t))
                lo = k + 1
            self.w.add_block(t_ns[lo:], [(self.c_bit, bit[lo:]), (self.c_state, state[lo:])])
        except OSError as err:
            raise BagError(f"{self.path}: cannot write: {err.strerror or err}") from None
        self.n += 2 * t_ns.size + len(due)

    def _decimate(self, t_ns: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The first sample of each ``every_ns`` bin of log time (bins carried from part to part)."""
        bins = t_ns // self.every_ns
        first = np.empty(bins.size, bool)
        first[0] = self.last_bin is None or bins[0] != self.last_bin
        first[1:] = bins[1:] != bins[:-1]
        self.last_bin = int(bins[-1])
        return t_ns[first], z[first]

    def close(self, events: list, indicators: IndicatorRows | None = None) -> int:
        from drillstring_observer.io.outputs.event_messages import event_array_cdr

        try:
            if indicators is not None and len(indicators):
                self._indicators(indicators)
            for e in events[self.ei :]:
                t = int(round(e.time * 1e9))
                self.w.add_message(self.c_ev, t, event_array_cdr(e, t))
                self.n += 1
            self.ei = len(events)
            self.w.finish()
            self.fh.close()
        except OSError as err:
            raise BagError(f"{self.path}: cannot write: {err.strerror or err}") from None
        return self.n

    def _indicators(self, rows: IndicatorRows) -> None:
        """One JointState a window on /drillstring/surface_indicators, stamped at its end (INDICATOR_FIELDS)."""
        from drillstring_sim.io import topics as T
        from drillstring_sim.io.cdr import encode_joint_states_array

        values = {
            "torque_spread_index": rows.tsi,
            "rpm_spread": rows.rpm_spread,
            "bit_ssi_est": rows.bit_ssi,
            "bit_ssi_lower_bound": rows.lower_bound.astype(float),
            "class_level": rows.cls.astype(float),
            "on_bottom": rows.on_bottom.astype(float),
            "bit_depth_m": rows.depth_m,
            "bit_ssi_measured": rows.measured_ssi,
            "string_period_s": rows.period_s,
        }
        names = list(T.INDICATOR_FIELDS)
        t = rows.end_ns.astype(np.int64)
        msgs = encode_joint_states_array(t, T.FRAME_ID, names, [values[k] for k in names], None, None)
        self.w.add_block(t, [(self.c_ind, msgs)])
        self.n += t.size

    def abort(self) -> None:
        """A pass abandoned part-way: let go of the file without finishing it."""
        self.fh.close()
