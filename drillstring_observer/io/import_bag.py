"""A rig export (CSV, WITSML, LAS; one file or several) written as a rosbag2 MCAP bag in our
topic table (``drillstring_import``; file adapter).

The log is read as the analysis reads it (``log_reader.with_chunks``: the same sources, unit
table and unit check, the signals aligned on the surface speed's rows) and each aligned
sample becomes one message per topic, stamped (header stamp = log time) with the row's
index time:

- ``/drillstring/surface/joint_states`` (JointState ``top_drive``): velocity = surface speed
  [rad/s], effort = surface torque [N·m] (NaN when the map has none), position NaN;
- ``/drillstring/motor/power`` (BatteryState): voltage [V], current [A] (when either is mapped);
- ``/drillstring/surface/weight_on_bit`` (WrenchStamped): force.z = WOB [N] (when mapped);
- ``/drillstring/downhole/bit`` (JointState ``bit``): velocity = measured bit speed [rad/s],
  effort = measured torque on bit [N·m] (when either is mapped);
- a recorder's channels (when mapped): ``/drillstring/surface/interval`` (JointState ``min``, ``max``:
  velocity = the interval's surface speed extremes, effort = its torque extremes), ``/drillstring/surface/depth``
  (``bit``, ``hole``: position = depths [m]) and ``/drillstring/downhole/bit_interval`` (``min``, ``max``,
  ``peak_to_peak``: velocity = a downhole tool's speed figures [rad/s]). The averaging interval a map states
  (``average:``) is not in the bag: the tool warns, and a map must state it again to analyse the bag.

The bag is written in a hidden folder next to the output and renamed into place when whole:
the output appears complete or not at all.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drillstring_observer.core.analysis import FIELD_OF, Signals
from drillstring_observer.io.logs import ChunkRead, FieldMap, ReadStats, log_paths, with_chunks
from drillstring_sim.errors import BagError
from drillstring_sim.io import topics as T
from drillstring_sim.io.bag_writer import BagWriter, typestore
from drillstring_sim.io.cdr import Layout, encode_like_array
from drillstring_sim.io.sim_bag import SENSOR_QOS

# topic: (message type, {field path in the message: Signals field}, the Signals fields that make the topic written)
TOPIC_FIELDS: dict[str, tuple[str, dict[tuple, str], tuple[str, ...]]] = {
    T.SURFACE_JOINT_STATES: (
        T.JOINT_STATE,
        {("velocity", 0): "surface_speed", ("effort", 0): "surface_torque"},
        ("surface_speed",),
    ),
    T.MOTOR_POWER: (
        T.BATTERY_STATE,
        {("voltage",): "motor_voltage", ("current",): "motor_current"},
        ("motor_voltage", "motor_current"),
    ),
    T.WEIGHT_ON_BIT: (T.WRENCH_STAMPED, {("wrench", "force", "z"): "weight_on_bit"}, ("weight_on_bit",)),
    T.DOWNHOLE_BIT: (
        T.JOINT_STATE,
        {("velocity", 0): "bit_speed_measured", ("effort", 0): "torque_on_bit"},
        ("bit_speed_measured", "torque_on_bit"),
    ),
    T.SURFACE_INTERVAL: (
        T.JOINT_STATE,
        {
            ("velocity", 0): "surface_speed_min",
            ("velocity", 1): "surface_speed_max",
            ("effort", 0): "surface_torque_min",
            ("effort", 1): "surface_torque_max",
        },
        ("surface_speed_min", "surface_speed_max", "surface_torque_min", "surface_torque_max"),
    ),
    T.DEPTH: (
        T.JOINT_STATE,
        {("position", 0): "bit_depth", ("position", 1): "hole_depth"},
        ("bit_depth", "hole_depth"),
    ),
    T.DOWNHOLE_BIT_INTERVAL: (
        T.JOINT_STATE,
        {("velocity", 0): "bit_speed_min", ("velocity", 1): "bit_speed_max", ("velocity", 2): "bit_speed_pp"},
        ("bit_speed_min", "bit_speed_max", "bit_speed_pp"),
    ),
}
# the joints of the recorder topics' JointState (their arrays one value per joint)
JOINTS = {
    T.SURFACE_INTERVAL: ["min", "max"],
    T.DEPTH: ["bit", "hole"],
    T.DOWNHOLE_BIT_INTERVAL: ["min", "max", "peak_to_peak"],
}


def _template(topic: str):
    """One message of the topic, every number NaN (or 0), built with rosbags' types."""
    ty = typestore().types
    Time, Header = ty["builtin_interfaces/msg/Time"], ty["std_msgs/msg/Header"]
    header = Header(stamp=Time(sec=0, nanosec=0), frame_id=T.FRAME_ID)
    nan1 = np.array([math.nan])
    if topic in (T.SURFACE_JOINT_STATES, T.DOWNHOLE_BIT):
        joint = T.TOP_JOINT if topic == T.SURFACE_JOINT_STATES else T.BIT_JOINT
        return ty[T.JOINT_STATE](header=header, name=[joint], position=nan1, velocity=nan1, effort=nan1)
    if topic in JOINTS:
        nan = np.full(len(JOINTS[topic]), math.nan)
        return ty[T.JOINT_STATE](
            header=header, name=JOINTS[topic], position=nan, velocity=nan.copy(), effort=nan.copy()
        )
    if topic == T.MOTOR_POWER:
        nan = math.nan
        return ty[T.BATTERY_STATE](
            header=header,
            voltage=nan,
            temperature=nan,
            current=nan,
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
        )
    Wrench, Vec = ty["geometry_msgs/msg/Wrench"], ty["geometry_msgs/msg/Vector3"]
    zero = Vec(x=0.0, y=0.0, z=0.0)
    return ty[T.WRENCH_STAMPED](header=header, wrench=Wrench(force=Vec(x=0.0, y=0.0, z=math.nan), torque=zero))


class ImportWriter:
    """Our topics for the signals of the first chunk, then every chunk's samples as messages."""

    def __init__(self, directory: Path, present: set[str]) -> None:
        """``present``: the Signals fields the log has (``alignment.FIELD_OF`` of its mapped signals)."""
        self.bag = BagWriter(directory, flush_period=None, blocks=True)  # packed with numpy: ~10x mcap's Writer
        self.topics: dict[str, tuple[bytes, Layout, dict[tuple, str]]] = {}
        ts = typestore()
        for topic, (msgtype, fields, needs) in TOPIC_FIELDS.items():
            if not any(f in present for f in needs):
                continue
            template = bytes(ts.serialize_cdr(_template(topic), msgtype))
            self.topics[topic] = (template, Layout(ts, msgtype, template), fields)
            self.bag.add_topic(topic, msgtype, [SENSOR_QOS])
        self.samples = 0
        self.first_ns: int | None = None
        self.last_ns: int | None = None

    def add(self, sig: Signals) -> None:
        n = sig.t_ns.size
        if n == 0:
            return
        t = sig.t_ns.astype(np.int64)
        stamp = {("header", "stamp", "sec"): t // 1_000_000_000, ("header", "stamp", "nanosec"): t % 1_000_000_000}
        payloads = {}
        for topic, (template, layout, fields) in self.topics.items():
            cols = {
                path: (getattr(sig, f) if getattr(sig, f) is not None else np.full(n, np.nan))
                for path, f in fields.items()
            }
            payloads[topic] = encode_like_array(template, layout, {**stamp, **cols})
        self.bag.write_block(t, payloads)
        self.samples += n
        self.first_ns = int(t[0]) if self.first_ns is None else self.first_ns
        self.last_ns = int(t[-1])

    def close(self) -> None:
        self.bag.close()


@dataclass(frozen=True)
class ImportReport:
    """What an import wrote: samples, topics (with messages each), the read stats of the log."""

    output: Path
    samples: int
    topics: dict[str, int]
    first_ns: int
    last_ns: int
    stats: ReadStats


@contextmanager
def staged_bag(output: Path, force: bool, keep: tuple[Path, ...] = ()) -> Iterator[Path]:
    """A path to write the bag at, renamed to ``output`` when the block ends without an error
    (replacing an earlier bag there, whole, with ``force``); nothing is left behind otherwise."""
    if output.exists():
        if not force:
            raise BagError(f"{output}: exists (use --force to replace it)")
        if not (output.is_dir() and (output / "metadata.yaml").exists()):
            raise BagError(f"{output}: exists and is not a bag directory: not replaced")
        for p in keep:
            if p.resolve() == output.resolve() or output.resolve() in p.resolve().parents:
                raise BagError(f"{output}: holds the input {p}: not replaced")
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{output.name}.importing-", dir=output.parent))
    except OSError as err:
        raise BagError(f"{output}: cannot write here: {err.strerror or err}") from None
    try:
        yield stage / output.name
        if output.exists():
            output.rename(stage / "replaced")
        (stage / output.name).rename(output)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def import_log(log, fmap: FieldMap, output: str | Path, force: bool = False, progress=None) -> ImportReport:
    """Write the table log ``log`` (a path or several paths of one log) as a bag at ``output``."""
    paths = log_paths(log)
    if not fmap.tabular:
        raise BagError(
            f"{paths[0]}: drillstring_import reads rig exports (CSV, WITSML, LAS): the map needs "
            "time: {column: ...} and signal columns (a bag is already a bag)"
        )
    output = Path(output)
    with staged_bag(output, force, keep=paths) as bag_dir:

        def consume(chunks: ChunkRead):
            writer = None
            try:
                for sig in chunks:
                    if writer is None:
                        writer = ImportWriter(bag_dir, {FIELD_OF[n] for n in chunks.signals})
                    writer.add(sig)
            finally:
                if writer is not None:
                    writer.close()
            return writer

        writer, stats = with_chunks(paths if len(paths) > 1 else paths[0], consume, fmap, progress=progress)
        if writer is None or writer.samples == 0:
            raise BagError(f"{paths[0]}: no samples to import")
    topics = {name: t.count for name, t in writer.bag.topics.items()}
    return ImportReport(output, writer.samples, topics, writer.first_ns or 0, writer.last_ns or 0, stats)
