"""Issue 16, "make demo loses data and says nothing": the demo under a CPU hog (a busy loop per core)
with LOCALHOST discovery either keeps every sample or prints the loss exactly: the kept/lost counts it
prints are what an independent reader (the foxglove ``mcap`` package) finds in the bag. Slow
(`make test-slow`)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from helpers import env, tool
from ros_helpers import next_domain

pytestmark = [pytest.mark.ros, pytest.mark.slow]

HOG = "import time\nend = time.monotonic() + 600\nwhile time.monotonic() < end:\n    pass\n"
DURATION = 20.0  # s simulated
KEPT = re.compile(r"(\d+) of (\d+) on (/\S+?)(?:,|$| \()")


def bag_counts(bag: Path) -> Counter:
    """Messages per topic in every .mcap of a bag directory, read by the mcap package alone."""
    from mcap.reader import make_reader

    counts: Counter = Counter()
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _schema, channel, _message in make_reader(fh).iter_messages():
                counts[channel.topic] += 1
    return counts


def parse_recording(out: str) -> tuple[bool, dict[str, tuple[int, int]]]:
    """(every sample kept?, {topic: (kept, published)}) from the demo's recording line."""
    line = next(ln.strip() for ln in out.splitlines() if ln.strip().startswith(("every sample kept:", "LOST:")))
    complete = line.startswith("every sample kept:")
    kept_part = line.split("every sample kept:", 1)[1] if complete else line.split("; kept:", 1)[1]
    kept = {t: (int(k), int(n)) for k, n, t in KEPT.findall(kept_part.strip())}
    if not complete:
        lost_part = line.split("LOST:", 1)[1].split(" (the recording", 1)[0]
        for k, n, t in KEPT.findall(lost_part.strip() + ","):
            assert kept[t] == (int(n) - int(k), int(n)), f"{t}: lost {k} of {n}, but kept {kept[t]}"
    return complete, kept


def test_parse_recording_line():
    from drillstring_observer.cli.monitor import recording_line

    assert parse_recording(recording_line({"/a": 5, "/b": 3}, {"/a": 5, "/b": 3})) == (
        True,
        {"/a": (5, 5), "/b": (3, 3)},
    )
    assert parse_recording(recording_line({"/a": 5, "/b": 3}, {"/a": 2, "/b": 3})) == (
        False,
        {"/a": (2, 5), "/b": (3, 3)},
    )


def test_demo_under_cpu_hog_and_localhost(tmp_path):
    e = env()
    e["ROS_DOMAIN_ID"] = str(next_domain())
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(os.cpu_count() or 2)]
    t0 = time.monotonic()
    try:
        r = subprocess.run(
            [*tool("drillstring_monitor"), "demo", "--output", str(tmp_path / "out"), "--duration", str(DURATION)],
            env=e,
            capture_output=True,
            text=True,
            timeout=600,
        )
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    took = time.monotonic() - t0
    print(r.stdout)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-3000:]
    complete, kept = parse_recording(r.stdout)
    found = bag_counts(tmp_path / "out" / "demo_bag")
    print(
        f"demo under {len(hogs)} hogs: {took:.0f} s, {'complete' if complete else 'LOST'}: {kept}; bag: {dict(found)}"
    )
    assert kept and set(kept) <= set(found) | {t for t, (k, _) in kept.items() if k == 0}
    for topic, (k, _n) in kept.items():
        assert found[topic] == k, f"{topic}: the demo says {k} kept, the bag holds {found[topic]}"
    if complete:
        assert all(k == n for k, n in kept.values())
    # and the simulation itself: all of it, or the demo says how much
    cut = re.search(r"CUT SHORT: ([\d.]+) s of ([\d.]+) s simulated", r.stdout)
    simulated = float(cut.group(1)) if cut else DURATION
    assert kept["/drillstring/surface/joint_states"][1] == round(simulated * 100) + 1, r.stdout
