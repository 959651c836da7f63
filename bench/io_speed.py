"""Where reading a log and writing the outputs spend their time, and the libraries beside our code.

    python bench/io_speed.py split LOG [--trees A B ...] [-n RUNS] [--csv] [--cpu]
    python bench/io_speed.py read LOG [--messages N]
    python bench/io_speed.py write OUT_DIR

``split``: ``drillstring_analyze LOG --no-figure --quiet`` of each tree (PYTHONPATH=tree, in turn,
A B A B ...), the medians of summary.json's ``timing_s`` (read, decode, align, write, total)
and of read+decode, and the outputs of every run compared byte for byte with the first tree's.
``read``: the stages of reading an indexed MCAP bag in this tree (rosbags' typestore and
AnyReader opening, our chunk reader: decompress + CRC, record parse, CDR decode) and the
``mcap`` library's own reader over the first N messages, per message.
Stage figures are the best of 3 in CPU seconds (process time).
``write``: zstd levels and lz4 on the chunks of a results.mcap (time, size), and
``np.savetxt`` against one ``%`` per block on estimates.csv-like rows (same bytes).
"""

from __future__ import annotations

import argparse
import filecmp
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("read", "decode", "align", "write", "total")


def split(log: Path, trees: list[Path], runs: int, csv: bool, cpu: bool = False) -> None:
    got: dict[Path, list[dict]] = {t: [] for t in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            for i, tree in enumerate(trees):
                out = Path(tmp) / f"{i}-{k}"
                # --cpu: timing_s in CPU seconds of the process (perf_counter read as process_time), a figure
                # a busy shared machine moves less than wall seconds
                run = (
                    "import runpy, sys, time; time.perf_counter = time.process_time; "
                    "sys.argv = ['drillstring_analyze'] + sys.argv[1:]; "
                    "runpy.run_module('drillstring_observer.cli.analyze', run_name='__main__')"
                )
                head = (
                    [sys.executable, "-c", run] if cpu else [sys.executable, "-m", "drillstring_observer.cli.analyze"]
                )
                cmd = head + [str(log), "--output", str(out), "--no-figure", "--quiet"]
                env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
                subprocess.run(cmd + (["--csv"] if csv else []), env=env, check=True, cwd=tmp)
                timing = json.loads((out / "summary.json").read_text())["timing_s"]
                timing["read+decode"] = timing["read"] + timing["decode"] + timing.get("align", 0.0)
                got[tree].append(timing)
                ref = Path(tmp) / f"0-{k}"
                for name in ("estimates.csv", "events.csv", "stick_phases.csv"):
                    if (ref / name).exists() and not filecmp.cmp(ref / name, out / name, shallow=False):
                        print(f"DIFFERENT: {name} of {tree} run {k}")
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {runs} runs [{'CPU ' if cpu else ''}s]")
    for tree, ts in got.items():
        cells = [f"{key} {statistics.median(t[key] for t in ts):.3f}" for key in (*KEYS, "read+decode")]
        print(f"{tree}: " + ", ".join(cells))


def read_stages(log: Path, n_messages: int) -> None:
    t0 = time.perf_counter()
    from drillstring_sim.io.bag_writer import typestore

    typestore()
    t1 = time.perf_counter()
    from drillstring_observer.io.logs import mcap_chunks
    from drillstring_observer.io.logs.decode import Bucket, Decoder, decode_all
    from drillstring_observer.io.logs.field_map import default_map
    from drillstring_observer.io.logs.read_stats import SourceStats
    from drillstring_observer.io.logs.sources.rosbags_source import opened_selection

    t2 = time.perf_counter()
    reader, sel = opened_selection(log, default_map(), log)
    t3 = time.perf_counter()
    plan = mcap_chunks.plan(reader, sel.conns)
    print(f"rosbags typestore (import) {t1 - t0:.3f} s, AnyReader open + select {t3 - t2:.3f} s")
    path, groups, channels = plan[0]
    with open(path, "rb") as fh:
        t0 = time.perf_counter()
        raws = [mcap_chunks._read_chunk(fh, g[0]) for g in groups if len(g) == 1]
        t1 = time.perf_counter()
    parse, msgs = best_of(lambda: [mcap_chunks._messages([r], channels) for r in raws])
    n = sum(m[1] for m in msgs)
    dec = Decoder(reader, default_map(), log, SourceStats())

    def decode() -> None:
        for per_channel, _ in msgs:
            buckets = {c.id: Bucket(c) for c in sel.conns}
            for m in per_channel.values():
                buckets[m.conn.id].extend(m.datas, m.log_ns, m.positions)
            decode_all(dec, buckets, sel.by_topic)

    t2, t3, t4 = 0.0, parse, 0.0
    t5, _ = best_of(decode)
    mb = sum(len(r) for r in raws) / 1e6
    print(
        f"{n} messages in {len(raws)} chunks ({mb:.0f} MB uncompressed): read + decompress + CRC {t1 - t0:.3f} s, "
        f"record parse {t3 - t2:.3f} s, CDR decode {t5 - t4:.3f} s; our reader "
        f"{1e6 * (t5 - t4 + t3 - t2 + t1 - t0) / n:.2f} us/message"
    )
    reader.close()
    from mcap.reader import make_reader

    k = 0
    t0 = time.perf_counter()
    with open(path, "rb") as fh:
        for _ in make_reader(fh).iter_messages():
            k += 1
            if k >= n_messages:
                break
    dt = time.perf_counter() - t0
    print(f"mcap's reader (iter_messages, no decode): {k} messages in {dt:.3f} s, {1e6 * dt / k:.2f} us/message")


def write_stages(out: Path) -> None:
    import lz4.frame
    import zstandard
    from mcap.reader import make_reader

    from drillstring_observer.io.logs import mcap_chunks
    from drillstring_observer.io.outputs.estimates_csv import _format_rows

    with open(out / "results.mcap", "rb") as fh:
        summary = make_reader(fh).get_summary()
        raws = [
            mcap_chunks._read_chunk(fh, c) for c in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        ]
    print(f"results.mcap: {len(raws)} chunks, {sum(map(len, raws)) / 1e6:.0f} MB uncompressed")
    for name, compress in [
        *((f"zstd {lvl}", zstandard.ZstdCompressor(level=lvl).compress) for lvl in (3, 1, -1, -3)),
        ("lz4", lz4.frame.compress),
    ]:
        best, size = best_of(lambda compress=compress: sum(len(compress(r)) for r in raws))
        print(f"  {name}: {best:.3f} s, {size / 1e6:.1f} MB")
    rng = np.random.default_rng(0)
    n = 100_000
    cols = [np.arange(n) * 0.01] + [rng.normal(size=n) * 10.0 ** rng.integers(-3, 5, size=n) for _ in range(5)]
    cols[2][::97] = np.nan
    code = np.zeros(n, dtype=np.int64)
    fmt = ["%.6f"] + ["%.9g"] * 5 + ["%d"]

    def savetxt() -> str:
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack(cols + [code]), delimiter=",", fmt=fmt)
        return buf.getvalue().replace("nan", "").replace(",0\n", ",\n")

    t_old, a = best_of(savetxt)
    t_new, b = best_of(lambda: _format_rows(",".join(fmt[:-1] + ["%s"]) + "\n", [], cols, code))
    print(f"estimates.csv rows ({n} x 7): np.savetxt {t_old:.3f} s, one % per block {t_new:.3f} s, same text: {a == b}")


def best_of(f, k: int = 3):
    best, out = float("inf"), None
    for _ in range(k):
        t0 = time.process_time()
        out = f()
        best = min(best, time.process_time() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("split", "read", "write"))
    ap.add_argument("path", type=Path)
    ap.add_argument("--trees", type=Path, nargs="+", default=[ROOT])
    ap.add_argument("-n", type=int, default=3)
    ap.add_argument("--csv", action="store_true")
    ap.add_argument("--cpu", action="store_true", help="split: timing_s in CPU seconds (process time), not wall")
    ap.add_argument("--messages", type=int, default=100_000)
    a = ap.parse_args()
    if a.mode == "split":
        split(a.path, a.trees, a.n, a.csv, a.cpu)
    elif a.mode == "read":
        read_stages(a.path, a.messages)
    else:
        write_stages(a.path)


if __name__ == "__main__":
    main()
