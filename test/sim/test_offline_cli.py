"""drillstring_sim --output: a rosbag2 bag read back by two independent readers."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import yaml
from helpers import env, tool

TOPICS = {
    "/drillstring/surface/joint_states": "sensor_msgs/msg/JointState",
    "/drillstring/motor/power": "sensor_msgs/msg/BatteryState",
    "/drillstring/surface/weight_on_bit": "geometry_msgs/msg/WrenchStamped",
    "/drillstring/truth/bit": "sensor_msgs/msg/JointState",
}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "bag"
    r = subprocess.run(
        [
            *tool("drillstring_sim"),
            "--scenario",
            "voltage-step",
            "--duration",
            "5",
            "--rate",
            "100",
            "--output",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    return out


def test_layout_and_metadata(bag):
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    assert {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in meta["topics_with_message_count"]
    } == TOPICS
    assert all(t["message_count"] == 501 for t in meta["topics_with_message_count"])
    assert all((bag / f).exists() for f in meta["relative_file_paths"])


def test_mcap_reader_decodes_every_message(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcap = next(bag.glob("*.mcap"))
    with open(mcap, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert all("MSG: std_msgs/Header" in s.data.decode() for s in summary.schemas.values())
        assert all(
            c.message_encoding == "cdr" and "offered_qos_profiles" in c.metadata for c in summary.channels.values()
        )
        n = 0
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
            assert message.log_time == stamp == message.publish_time
            if channel.topic == "/drillstring/motor/power":
                assert np.isnan(decoded.temperature) and np.isnan(decoded.percentage)
            if channel.topic == "/drillstring/surface/joint_states":
                assert list(decoded.name) == ["top_drive"]
            n += 1
        assert n == 4 * 501


def test_rosbags_reads_the_same_values(bag):
    from rosbags.highlevel import AnyReader

    from drillstring_sim.core.scenarios import preset, simulate

    traj = simulate(preset("voltage-step"), rate=100.0, duration=5.0)
    with AnyReader([bag]) as r:
        speeds = [
            r.deserialize(raw, c.msgtype).velocity[0]
            for c, _, raw in r.messages()
            if c.topic == "/drillstring/surface/joint_states"
        ]
        truth = [
            r.deserialize(raw, c.msgtype).effort[0] for c, _, raw in r.messages() if c.topic == "/drillstring/truth/bit"
        ]
    assert np.array_equal(speeds, traj.surface_speed)
    assert np.array_equal(truth, traj.truth.tob)


def test_refuses_to_overwrite(bag):
    r = subprocess.run(
        [*tool("drillstring_sim"), "--duration", "1", "--output", str(bag)], capture_output=True, text=True, env=env()
    )
    assert r.returncode == 2 and "use --force" in r.stderr
