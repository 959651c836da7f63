"""The ``metadata.yaml`` of a rosbag2 bag directory (version 9, Jazzy): its content and its atomic write."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from drillstring_sim.errors import BagError


@dataclass(frozen=True)
class BagFileInfo:
    """One storage file of a bag as metadata.yaml lists it; times in ns (log time)."""

    path: str  # relative to the bag directory
    start: int
    end: int
    messages: int


@dataclass(frozen=True)
class BagTopicInfo:
    """One topic of a bag as metadata.yaml lists it."""

    name: str
    msgtype: str
    qos: list[dict]  # offered QoS profiles (QosProfile.as_dict)
    type_hash: str
    messages: int


def bag_metadata(files: list[BagFileInfo], topics: list[BagTopicInfo]) -> dict:
    """The ``metadata.yaml`` content of rosbag2 version 9 (Jazzy)."""
    used = [f for f in files if f.messages > 0] or files[:1]
    start = min((f.start for f in used if f.messages), default=0)
    end = max((f.end for f in used if f.messages), default=0)
    return {
        "rosbag2_bagfile_information": {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": max(0, end - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.messages for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.messages,
                }
                for t in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in files],
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": f.start if f.messages else 0},
                    "duration": {"nanoseconds": max(0, f.end - f.start) if f.messages else 0},
                    "message_count": f.messages,
                }
                for f in files
            ],
            "custom_data": {},
            "ros_distro": "jazzy",
        }
    }


def write_metadata(directory: Path, metadata: dict) -> None:
    """Write ``metadata.yaml`` atomically (temp file + rename)."""
    tmp = directory / "metadata.yaml.tmp"
    try:
        tmp.write_text(yaml.safe_dump(metadata, sort_keys=False), encoding="utf8")
        tmp.replace(directory / "metadata.yaml")
    except OSError as err:
        raise BagError(f"{directory / 'metadata.yaml'}: cannot write: {err.strerror or err}") from err
