"""``drillstring_record --repair``: a healthy bag is left as it is ("nothing to repair"); a bag
cut short or with a stale metadata.yaml is repaired (issue 16)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from helpers import env, tool

from drillstring_observer.io.logs.reader import read_signals

ROOT = Path(__file__).resolve().parents[2]


def repair(bag: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*tool("drillstring_record"), "--repair", str(bag)], capture_output=True, text=True, env=env(), timeout=600
    )


def snapshot(d: Path) -> dict:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in d.iterdir()}


def test_a_healthy_bag_is_left_as_it_is(tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(ROOT / "bags" / "voltage-step", bag)
    before = snapshot(bag)
    r = repair(bag)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{bag}: nothing to repair") and "24004 messages" in r.stdout, r.stdout
    assert snapshot(bag) == before  # no .mcap.orig, not a byte rewritten


def _cut_short(bag: Path) -> None:
    f = next(bag.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[: f.stat().st_size * 2 // 3])
    (bag / "metadata.yaml").unlink()


def _stale_count(bag: Path) -> None:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["message_count"] += 1
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))


@pytest.mark.parametrize("damage", [_cut_short, _stale_count], ids=["cut-short", "stale-metadata"])
def test_a_damaged_bag_is_repaired(tmp_path, damage):
    bag = tmp_path / "bag"
    shutil.copytree(ROOT / "bags" / "voltage-step", bag)
    damage(bag)
    r = repair(bag)
    assert r.returncode == 0 and ": repaired in " in r.stdout, (r.stdout, r.stderr)
    assert (bag / "voltage-step_0.mcap.orig").exists()
    sig, stats = read_signals(bag)
    assert sig.t_ns.size > 1000 and stats.salvaged is None
    assert repair(bag).stdout.startswith(f"{bag}: nothing to repair")  # and now it is healthy
