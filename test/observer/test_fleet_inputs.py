"""Whose a fleet's log is: the map's fleet.path_pattern, --pattern, the folders; and the progress
meter written where no terminal is (fast, no cluster)."""

from __future__ import annotations

import io

import pytest

from drillstring_observer.io.fleet.inputs import find_logs
from drillstring_observer.io.fleet.progress import FleetProgress
from drillstring_observer.io.logs.field_map import load_map, path_template
from drillstring_sim.errors import ConfigError

MAP = """time: header
signals:
  surface_speed: {topic: /drillstring/surface/joint_states, field: "velocity[0]"}
fleet:
  path_pattern: "{rig}/{well}/*.mcap"
"""


@pytest.fixture
def logs(tmp_path):
    """data/<rig>/<well>/<day>.mcap, two levels below where the default looks for the rig."""
    for rig, well, day in (("R12", "W3", "2026-11-01"), ("R12", "W4", "2026-11-02"), ("R7", "W1", "2026-11-01")):
        p = tmp_path / "data" / rig / well / f"{day}.mcap"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"")
    return tmp_path / "data"


def test_map_path_pattern_names_rig_and_well(logs, tmp_path):
    (tmp_path / "map.yaml").write_text(MAP)
    fmap = load_map(str(tmp_path / "map.yaml"))
    assert fmap.path_pattern == "{rig}/{well}/*.mcap"
    got = {(log.rig, log.well, log.name) for log in find_logs([str(logs)], template=fmap.path_pattern)}
    assert got == {("R12", "W3", "2026-11-01"), ("R12", "W4", "2026-11-02"), ("R7", "W1", "2026-11-01")}


def test_pattern_option_wins_over_the_map(logs):
    got = {
        (log.rig, log.well)
        for log in find_logs(
            [str(logs)], pattern=r"(?P<well>W\d+)/(?P<rig>[^/]+)\.mcap$", template="{rig}/{well}/*.mcap"
        )
    }
    assert got == {("2026-11-01", "W3"), ("2026-11-02", "W4"), ("2026-11-01", "W1")}


@pytest.mark.parametrize(
    ("template", "path", "want"),
    [
        ("{rig}/{well}/*.mcap", "/x/R1/W2/a.mcap", {"rig": "R1", "well": "W2"}),
        ("rigs/{rig}/*", "/data/rigs/R5/bag_0", {"rig": "R5"}),
        ("{rig}-{well}.mcap", "/logs/R9-W1.mcap", {"rig": "R9", "well": "W1"}),
        ("{rig}/**/{well}.db3", "/d/R3/2026/11/W8.db3", {"rig": "d", "well": "W8"}),  # ** from the leftmost match
        ("{rig}/{well}/*.mcap", "/a.mcap", None),  # too few folders: not matched (rig and well unknown)
        ("{rig}/{well}/*.mcap", "/x/R1/W2/a.db3", None),
    ],
)
def test_path_template(template, path, want):
    m = path_template(template).search(path)
    assert (m.groupdict() if m else None) == want


@pytest.mark.parametrize(
    ("fleet", "match"),
    [
        ("{well}/*", "fleet: expected a mapping"),
        ({"path_pattern": "{well}/*"}, r"fleet.path_pattern: '\{well\}/\*' needs \{rig\}"),
        ({"path_pattern": "{rig}/{site}/*"}, r"\{site\} in .*the placeholders are \{rig\} and \{well\}"),
        ({"path_pattern": "{rig}/{rig}"}, r"\{rig\} appears twice"),
        ({"pattern": "{rig}/*"}, "pattern"),
    ],
)
def test_bad_fleet_section_is_one_line_naming_the_key(tmp_path, fleet, match):
    import yaml

    doc = yaml.safe_load(MAP)
    doc["fleet"] = fleet
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=match):
        load_map(str(tmp_path / "map.yaml"))


def test_progress_without_a_terminal_is_plain_lines():
    out = io.StringIO()
    p = FleetProgress(3, 3_000_000, out, tty=False, every_s=0.0)
    p.done("[1/3] R1/a: ok", True, 1_000_000)
    p.done("[2/3] R1/b: FAILED: not a log", False, 1_000_000)
    p.done("[3/3] R2/c: ok", True, 1_000_000)
    p.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and "[2/3] R1/b: FAILED: not a log" in lines
    assert not any(ln.startswith("[1/3]") or ln.startswith("[3/3]") for ln in lines)  # good logs: no line of their own
    meter = [ln for ln in lines if ln.startswith("progress: ")]
    assert meter[0].startswith("progress: 1/3 logs:  33%") and meter[-1].startswith("progress: 3/3 logs: 100%")
    assert all(
        "3.00M" in ln and "B/s]" in ln for ln in meter
    )  # bytes of the total, a rate (and the ETA in [elapsed<left])
