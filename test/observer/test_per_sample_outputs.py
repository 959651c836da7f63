"""The per-sample outputs for long logs: estimates.parquet (every sample) and results.mcap's modes
(``--results-mcap decimated|full|none``)."""

from __future__ import annotations

import subprocess
from csv import DictReader
from pathlib import Path

import numpy as np
import pytest
from helpers import env, tool

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "bags" / "voltage-step"
ESTIMATES = ("/drillstring/estimate/bit", "/drillstring/estimate/state")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The sample bag analysed in each mode: {mode: output folder}."""
    base = tmp_path_factory.mktemp("per_sample")
    outs = {}
    for mode in ("decimated", "full", "none"):
        outs[mode] = base / mode
        extra = ["--csv"] if mode == "full" else ["--no-parquet"] if mode == "none" else []
        r = subprocess.run(
            [*tool("drillstring_analyze"), str(BAG), "--output", str(outs[mode]), "--no-figure", "--quiet"]
            + ["--results-mcap", mode, *extra],
            capture_output=True,
            text=True,
            env=env(),
        )
        assert r.returncode == 0, r.stderr
    return outs


def _messages(path: Path) -> list[tuple[str, int, bytes]]:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return [(c.topic, m.log_time, bytes(m.data)) for _, c, m in make_reader(fh).iter_messages(log_time_order=False)]


def test_parquet_holds_every_sample_of_the_csv(runs):
    import pyarrow.parquet as pq

    out = runs["full"]
    table = pq.read_table(out / "estimates.parquet")
    csv = np.genfromtxt(out / "estimates.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    cols = [c for c in table.column_names if c not in ("t_ns", "flag")]
    assert table.column_names[0] == "t_ns" and table.column_names[-1] == "flag"
    assert cols == [c for c in csv.dtype.names if c != "flag"]  # the CSV's columns, SI
    assert table.num_rows == csv.size
    for c in cols:
        a = table.column(c).to_numpy(zero_copy_only=False).astype(float)
        assert np.allclose(a, csv[c].astype(float), rtol=1e-8, atol=1e-6, equal_nan=True), c  # the CSV has 9 digits
    with open(out / "estimates.csv") as fh:
        flags = [row["flag"] for row in DictReader(fh)]
    assert table.column("flag").to_pylist() == flags
    t = table.column("t_ns").to_numpy()
    assert np.all(np.diff(t) > 0) and np.allclose((t - t[0]) * 1e-9, table.column("time_s").to_numpy(), atol=1e-6)


def test_decimated_results_are_the_full_ones_at_10_hz(runs):
    full, dec = (_messages(runs[m] / "results.mcap") for m in ("full", "decimated"))
    for topic in ESTIMATES:
        f = [(t, d) for top, t, d in full if top == topic]
        d = [(t, x) for top, t, x in dec if top == topic]
        stamps = np.array([t for t, _ in f])
        bins = stamps // 100_000_000
        first = np.r_[True, bins[1:] != bins[:-1]]
        assert d == [m for m, keep in zip(f, first) if keep]  # the first sample of each 100 ms, bytes and all
        assert 0.09 < len(d) / len(f) < 0.11
    events = [sum(top == "/drillstring/stick_slip" for top, _, _ in m) for m in (full, dec)]
    assert events[0] == events[1] > 0  # every event, in either mode


def test_none_writes_no_results_mcap(runs):
    names = sorted(p.name for p in runs["none"].iterdir())
    assert "results.mcap" not in names and "estimates.parquet" not in names
    assert "summary.json" in names and "events.csv" in names
