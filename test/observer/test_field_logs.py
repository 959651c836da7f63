"""Field logs of rig shape (ROS 1 .bag and ROS 2 MCAP, Float64 in rpm and kN·m, -999.25
for missing values, no header) through the map and the analyzer."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.field_log import EPOCH_NS, FIELD_MAP, write_field_log
from drillstring_observer.io.logs.reader import align, load_map, parse_map, read_signals
from drillstring_sim.errors import BagError, ConfigError


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("field")
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    (d / "map.yaml").write_text(FIELD_MAP)
    return {
        "ros1": write_field_log(d / "hf.bag", traj, rate=50.0, null_every=97),
        "ros2": write_field_log(d / "hf_ros2", traj, rate=100.0, null_every=97),
        "edr": write_field_log(d / "edr.bag", traj, rate=1.0),
        "edr4s": write_field_log(d / "edr4s.bag", traj, rate=0.25),
        "map": d / "map.yaml",
        "traj": traj,
    }


@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_field_log_read_through_the_map(logs, kind):
    sig, stats = read_signals(logs[kind], load_map(str(logs["map"])))
    assert sig.motor_current is None and sig.surface_torque is not None
    early = (sig.t > sig.t[0] + 8) & (sig.t < sig.t[0] + 20)
    assert np.nanmedian(sig.surface_speed[early]) == pytest.approx(2.86, abs=0.05)  # rpm -> rad/s
    assert np.isnan(sig.surface_speed).sum() > 0  # -999.25 became missing
    later = early
    assert np.nanmax(sig.surface_torque[later]) < 9000 and np.nanmin(sig.surface_torque[later]) > 3000  # kN·m -> N·m
    assert sig.bit_speed_measured is not None and np.nanmax(sig.bit_speed_measured) > 5.0


@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_analyze_field_log_with_torque_variant(logs, kind, tmp_path):
    out = tmp_path / "res"
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(logs[kind]), "--map", str(logs["map"]), "--output", str(out), "--csv"],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["observer"]["estimated"] and s["observer"]["variant"] == "torque"
    assert s["observer"]["samples_skipped"]["nonfinite"] > 0
    header = (out / "estimates.csv").read_text().splitlines()[0].split(",")
    assert header == [
        "time_s",
        "surface_speed_rad_s",
        "bit_speed_est_rad_s",
        "torque_on_bit_est_N_m",
        "bit_speed_measured_rad_s",
        "flag",
    ]
    data = np.genfromtxt(out / "estimates.csv", delimiter=",", skip_header=1)
    traj = logs["traj"]
    assert s["start_time_s"] == pytest.approx(EPOCH_NS / 1e9)  # the CSV's times are from the log start
    k = np.round(data[:, 0] * 100).astype(int)  # index on the simulation's 100 Hz grid
    assert np.allclose(traj.t[k], data[:, 0], atol=1e-5)
    m = np.isfinite(data[:, 2]) & (traj.t[k] > 5.0)
    assert np.sqrt(np.mean((data[m, 2] - traj.truth.bit_speed[k][m]) ** 2)) < 1.2  # torque variant, 50-100 Hz, noisy
    assert sum(s["stick_slip"]["episodes_by_severity"].values()) >= 1 and s["stick_slip"]["stick_phases"] >= 10


def _analyze_edr(logs, name, out):
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(logs[name]), "--map", str(logs["map"]), "--output", str(out)],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    return r, json.loads((out / "summary.json").read_text())


def test_slow_edr_logs_estimated_where_the_rig_allows(logs, tmp_path):
    # the rig model's fastest mode sets the rate (Table 1's torque variant: 3.05 s), not a fixed 5 Hz: 1 Hz runs
    r, s = _analyze_edr(logs, "edr", tmp_path / "res")
    assert s["observer"]["estimated"] and s["observer"]["variant"] == "torque"
    # the surface indicators beside it: the spreads, but no bit SSI without the string's geometry, and why
    ind = s["surface_indicators"]
    assert ind["windows"] >= 2 and ind["tsi_median"] > 0.1 and ind["bit_ssi_median"] is None
    assert any("no string geometry" in why for why in ind["cannot"]) and "surface indicators" in r.stdout
    # every 4 s is slower than that period: refused, naming the period and the rate it needs
    r, s = _analyze_edr(logs, "edr4s", tmp_path / "res4")
    reason = s["observer"]["reason"]
    assert not s["observer"]["estimated"] and "every 4 s" in reason and "3.05 s" in reason and "0.328 Hz" in reason
    assert s["detector_input"] == "measured" and s["surface_indicators"]["windows"] >= 1
    assert (tmp_path / "res4" / "report.png").exists() and (tmp_path / "res4" / "indicators.csv").exists()


@pytest.mark.parametrize(
    "text,match",
    [
        (
            "signals: {surface_sped: {topic: /a, field: data}}",
            r"unknown key 'surface_sped' \(did you mean 'surface_speed'\?\)",
        ),
        ("signals: {surface_speed: {topic: /a}}", r"signals.surface_speed: field must be a dotted path"),
        ("signals: {surface_speed: {topic: /a, field: 'x[', scale: 1}}", r"field must be a dotted path"),
        ("signals: {surface_speed: {topic: /a, field: data, scale: 0}}", r"scale 0"),
        ("time: wall\nsignals: {surface_speed: {topic: /a, field: data}}", r"time must be 'header' or 'log'"),
        ("signals: {surface_speed: {topic: /a, field: data, null: abc}}", r"null must be a number"),
    ],
)
def test_bad_maps(text, match):
    import yaml

    with pytest.raises(ConfigError, match=match):
        parse_map(yaml.safe_load(text), "map.yaml")


def test_map_errors_name_signal_topic_and_field(logs, tmp_path):
    bad_topic = tmp_path / "m1.yaml"
    bad_topic.write_text("time: log\nsignals: {surface_speed: {topic: /rig/nope, field: data}}\n")
    with pytest.raises(BagError, match=r"signal surface_speed: topic /rig/nope is not in the log"):
        read_signals(logs["ros1"], load_map(str(bad_topic)))
    bad_field = tmp_path / "m2.yaml"
    bad_field.write_text("time: log\nsignals: {surface_speed: {topic: /rig/topdrive/rpm, field: 'velocity[0]'}}\n")
    with pytest.raises(
        BagError,
        match=r"signal surface_speed: topic /rig/topdrive/rpm \(std_msgs/msg/Float64\) has no field velocity\[0\]",
    ):
        read_signals(logs["ros1"], load_map(str(bad_field)))
    no_header = tmp_path / "m3.yaml"
    no_header.write_text("time: header\nsignals: {surface_speed: {topic: /rig/topdrive/rpm, field: data}}\n")
    with pytest.raises(BagError, match="has no header: use 'time: log'"):
        read_signals(logs["ros1"], load_map(str(no_header)))
    rpm = tmp_path / "m4.yaml"  # rpm left unconverted, no unit stated: refused, naming the fix
    rpm.write_text("time: log\nsignals: {surface_speed: {topic: /rig/topdrive/rpm, field: data}}\n")
    with pytest.raises(
        BagError,
        match=r"signal surface_speed \(/rig/topdrive/rpm data, scale 1\).*probably rpm \(state the unit: unit: rpm",
    ):
        read_signals(logs["ros1"], load_map(str(rpm)))
    # a scale stated (wrongly): the implausible median is a warning naming the signal, not a refusal
    rpm.write_text("time: log\nsignals: {surface_speed: {topic: /rig/topdrive/rpm, field: data, scale: 10.0}}\n")
    _, stats = read_signals(logs["ros1"], load_map(str(rpm)))
    assert any(
        "signal surface_speed (/rig/topdrive/rpm data, scale 10)" in w and "probably rpm" in w for w in stats.warnings
    )


def test_alignment_interpolates_and_holds():
    tb = np.array([0, 10, 20, 30, 40], dtype=np.int64) * 10**6
    t = np.array([0, 20, 40], dtype=np.int64) * 10**6
    v = np.array([0.0, 2.0, 4.0])
    assert np.allclose(align(tb, t, v, "linear", 10**9), [0, 1, 2, 3, 4])
    assert np.allclose(align(tb, t, v, "hold", 10**9), [0, 0, 2, 2, 4])
    far = align(np.array([10**10]), t, v, "hold", 10**8)
    assert np.isnan(far[0])


def test_topic_over_two_connections_is_read_in_log_order(tmp_path, monkeypatch):
    """One topic from two publishers (two connections in the bag), messages interleaved, more
    than one decode bucket each: the signal comes out in log order, every sample once."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    import drillstring_observer.io.logs.sources.rosbags_source as rosbags_source

    monkeypatch.setattr(rosbags_source, "CHUNK", 7)  # several buckets per connection
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    path = tmp_path / "two"
    n = 200
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def qos(reliability):
        z = QosTime(0, 0)
        return [
            Qos(QosHistory.KEEP_LAST, 10, reliability, QosDurability.VOLATILE, z, z, QosLiveliness.AUTOMATIC, z, False)
        ]

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:  # a reliable and a best-effort publisher
        a = w.add_connection(
            "/rig/rpm", "std_msgs/msg/Float64", typestore=store, offered_qos_profiles=qos(QosReliability.RELIABLE)
        )
        b = w.add_connection(
            "/rig/rpm", "std_msgs/msg/Float64", typestore=store, offered_qos_profiles=qos(QosReliability.BEST_EFFORT)
        )
        rng = np.random.default_rng(1)
        for k in range(n):
            conn = a if rng.random() < 0.5 else b
            w.write(
                conn,
                EPOCH_NS + k * 10_000_000,
                bytes(store.serialize_cdr(Float64(data=float(k) * 1e-3), "std_msgs/msg/Float64")),
            )
    fmap = parse_map({"time": "log", "signals": {"surface_speed": {"topic": "/rig/rpm", "field": "data"}}}, "map.yaml")
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as r:
        assert len([c for c in r.connections if c.topic == "/rig/rpm"]) == 2
    sig, _ = read_signals(path, fmap)
    assert np.array_equal(np.round(sig.surface_speed * 1e3), np.arange(n))
    assert np.all(np.diff(sig.t_ns) == 10_000_000)


@pytest.mark.parametrize("chunk", [5, 64, 10_000])
def test_streamed_alignment_equals_whole_log_alignment(tmp_path, monkeypatch, chunk):
    """The reader aligns as it goes, in chunks: a 1 Hz base beside a 100 Hz signal that
    drops out for 30 s and one that stops early, each read with small decode batches and
    small chunks, equals aligning the whole arrays at once."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    import drillstring_observer.io.logs.reader as bagio
    import drillstring_observer.io.logs.sources.base as sources

    monkeypatch.setattr(sources, "BATCH", 300)
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    ser = lambda v: bytes(store.serialize_cdr(Float64(data=v), "std_msgs/msg/Float64"))
    path = tmp_path / "mixed"
    base_t = EPOCH_NS + np.arange(0, 600) * 1_000_000_000 + 3_000_000
    dense_t = EPOCH_NS + np.arange(0, 60_000) * 10_000_000
    dense_t = dense_t[(dense_t < EPOCH_NS + 200 * 10**9) | (dense_t > EPOCH_NS + 230 * 10**9)]
    early_t = EPOCH_NS + np.arange(0, 3000) * 100_000_000  # 10 Hz, stops at 300 s
    events = sorted(
        [(int(t), "/a", 3 + 1e-3 * k) for k, t in enumerate(base_t)]
        + [(int(t), "/b", 100 + 1e-3 * k) for k, t in enumerate(dense_t)]
        + [(int(t), "/c", 5000 + 2e-3 * k) for k, t in enumerate(early_t)]
    )
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {tp: w.add_connection(tp, "std_msgs/msg/Float64", typestore=store) for tp in ("/a", "/b", "/c")}
        for t, tp, v in events:
            w.write(conns[tp], t, ser(v))
    fmap = parse_map(
        {
            "time": "log",
            "signals": {
                "surface_speed": {"topic": "/a", "field": "data"},
                "motor_current": {"topic": "/b", "field": "data"},
                "surface_torque": {"topic": "/c", "field": "data"},
            },
        },
        "map.yaml",
    )
    sig, _ = bagio.with_chunks(path, lambda chunks: bagio.concat_signals(list(chunks)), fmap, chunk=chunk)
    assert np.array_equal(sig.t_ns, base_t)
    vb = 100 + 1e-3 * np.arange(dense_t.size)
    vc = 5000 + 2e-3 * np.arange(early_t.size)
    assert np.array_equal(sig.motor_current, align(base_t, dense_t, vb, "linear", 500_000_000), equal_nan=True)
    assert np.array_equal(sig.surface_torque, align(base_t, early_t, vc, "linear", 500_000_000), equal_nan=True)
    assert np.isnan(sig.motor_current[201:230]).all() and np.isfinite(sig.motor_current[:200]).all()
    assert np.isnan(sig.surface_torque[300:]).all()


def test_replay_with_a_map_streams_the_mapped_signals(monkeypatch):
    """drillstring_replay --map publishes our topics from a field log chunk by chunk: every
    sample of the window once, in order, with the values the analysis reads."""
    import drillstring_observer.io.logs.reader as bagio
    from drillstring_observer.ros.replay import mapped_messages

    root = Path(__file__).resolve().parents[2] / "bags"
    sig, _ = read_signals(root / "field_hf.bag", load_map(str(root / "field_map.yaml")))
    monkeypatch.setattr(bagio, "OUT_CHUNK", 250)  # 12 chunks
    msgs = list(mapped_messages(root / "field_hf.bag", str(root / "field_map.yaml"), start=10.0, duration=30.0))
    tops = [(t, m) for topic, _, t, m in msgs if topic == "/drillstring/surface/joint_states"]
    window = (sig.t_ns >= sig.t_ns[0] + 10 * 10**9) & (sig.t_ns < sig.t_ns[0] + 40 * 10**9)
    assert [t for t, _ in tops] == sig.t_ns[window].tolist()
    assert np.array_equal([m.velocity[0] for _, m in tops], sig.surface_speed[window], equal_nan=True)
    assert np.array_equal([m.effort[0] for _, m in tops], sig.surface_torque[window], equal_nan=True)


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_chunk_reader_reads_what_rosbags_reads(tmp_path, monkeypatch, compression):
    """Indexed MCAP bags are read a chunk at a time (bag_chunks), not message by message
    through rosbags: over a bag split into 6 files of small chunks, with log times out of
    order inside chunks, the signals are those rosbags' reader gives."""
    from rosbags.highlevel import AnyReader

    import drillstring_observer.io.logs.mcap_chunks as bag_chunks
    from drillstring_sim.io.bag_writer import BagWriter

    src = Path(__file__).resolve().parents[2] / "bags" / "voltage-step"
    out = tmp_path / "split"
    w = BagWriter(out, max_bag_duration=10.0, flush_period=None, chunk_size=8 * 1024, compression=compression)
    with AnyReader([src]) as r:
        for c in r.connections:
            w.add_topic(c.topic, c.msgtype)
        rows = [(c.topic, t, bytes(raw)) for c, t, raw in r.messages()]
    rng = np.random.default_rng(2)
    jitter = rng.integers(0, 6_000_000, len(rows))  # log (receive) times not in order
    for (topic, t, raw), j in zip(rows, jitter):
        w.write(topic, raw, int(t) + int(j))
    w.close()
    assert len(list(out.glob("*.mcap"))) >= 6
    fast, fs = read_signals(out)
    monkeypatch.setattr(bag_chunks, "plan", lambda *a: None)
    slow, ss = read_signals(out)
    assert (
        fs.reader == "chunks" and ss.reader == "rosbags" and fs.messages == ss.messages == 4 * fast.t_ns.size
    )  # joint states, power, WOB, truth
    for f in (
        "t_ns",
        "surface_speed",
        "motor_current",
        "motor_voltage",
        "surface_torque",
        "bit_speed_true",
        "torque_on_bit_true",
    ):
        a, b = getattr(fast, f), getattr(slow, f)
        assert (a is None and b is None) or np.array_equal(a, b, equal_nan=True), f


def test_a_new_log_format_is_one_source_class_in_the_table(tmp_path, monkeypatch):
    """The extension point for formats: a class with the LogSource face, put in front of
    the table, reads its files (the others are left to the sources after it); what it hands
    out goes through the same aligner and unit check as a bag's samples."""
    import drillstring_observer.io.logs.sources as sources
    from drillstring_observer.io.logs.read_stats import SourceStats

    base_t = EPOCH_NS + np.arange(200, dtype=np.int64) * 10_000_000
    cur_t = EPOCH_NS + 5_000_000 + np.arange(100, dtype=np.int64) * 20_000_000

    class ArraySource:
        kind = "arrays"
        speed = 2.0  # rad/s

        def __init__(self):
            self.stats = SourceStats(self.kind)

        @classmethod
        def open(cls, path, fmap, label):
            return cls() if path.suffix == ".arrays" else None

        def counts(self):
            return {"surface_speed": base_t.size, "motor_current": cur_t.size}

        def batches(self, progress=None):
            self.stats.messages = base_t.size + cur_t.size
            yield sources.Batch({"surface_speed": (base_t[:120], np.full(120, self.speed))})
            yield sources.Batch(
                {
                    "surface_speed": (base_t[120:], np.full(80, self.speed)),
                    "motor_current": (cur_t, 1e-3 * np.arange(cur_t.size)),
                },
                final=True,
            )

        def close(self):
            pass

    monkeypatch.setattr(sources, "SOURCES", (ArraySource, *sources.SOURCES))
    log = tmp_path / "rig.arrays"
    log.write_text("")
    fmap = parse_map(
        {
            "time": "log",
            "signals": {
                "surface_speed": {"topic": "/a", "field": "data"},
                "motor_current": {"topic": "/b", "field": "data"},
            },
        },
        "map.yaml",
    )
    sig, stats = read_signals(log, fmap)
    assert stats.messages == 300 and stats.base_messages == 200 and stats.reader == "arrays"
    assert np.array_equal(sig.t_ns, base_t) and np.all(sig.surface_speed == 2.0)
    assert np.array_equal(
        sig.motor_current, align(base_t, cur_t, 1e-3 * np.arange(cur_t.size), "linear", 500_000_000), equal_nan=True
    )
    bag = Path(__file__).resolve().parents[2] / "bags" / "voltage-step"
    assert read_signals(bag)[1].reader == "chunks"  # the table's own sources read the rest
    monkeypatch.setattr(ArraySource, "speed", 200.0)  # an rpm the source left unconverted
    with pytest.raises(BagError, match=r"signal surface_speed \(/a data, scale 1\).*probably rpm"):
        read_signals(log, fmap)
