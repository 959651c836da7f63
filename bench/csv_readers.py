"""CSV exports against bags, and pyarrow's CSV reader against pandas.read_csv.

Simulates ``--hours`` of the voltage-step run at 100 Hz (sensor noise) in 10-minute pieces and
writes each piece both to our bag and to a recorder CSV (header, units row: rpm, kN.m, A, V,
klbf; values rounded as a recorder prints them), so neither has to fit in memory. Then, each in
its own child process (peak RSS from ``getrusage(RUSAGE_CHILDREN)``):

- ``drillstring_analyze`` on the bag and on the CSV (``--no-figure --quiet``; the same code);
- the raw read of the CSV by pyarrow's streaming reader (``open_csv``, blocks) and by
  ``pandas.read_csv`` (the whole file).

    PYTHONPATH=. python bench/csv_readers.py [--hours 1] [--work /tmp/csv_bench] [--runs 1]

The logs are made once per ``--hours`` in ``--work`` (kept for re-runs; delete it after).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np

from bags.rig_exports import CSV_MAP, KLBF, RPM
from drillstring_sim.core.scenarios import SensorNoise, preset, simulate_chunks
from drillstring_sim.io.sim_bag import write_trajectory

HEADER = "Time,SURF_RPM,TORQUE_AVG,MOTOR_I,MOTOR_V,WOB_AVG\ns,rpm,kN.m,A,V,klbf\n"
DECIMALS = (3, 4, 5, 3, 3, 5)  # time s, rpm, kN·m, A, V, klbf: what a recorder prints
CHILD = (
    "import resource, subprocess, sys, time; t0 = time.perf_counter(); "
    "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
    "print(json.dumps({'rc': r.returncode, 'err': r.stderr[-500:], 'out': r.stdout[-500:], "
    "'wall': time.perf_counter() - t0, "
    "'rss_mb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))"
)
READ_PYARROW = (
    "import sys, pyarrow.csv as c; n = 0\n"
    "for b in c.open_csv(sys.argv[1], read_options=c.ReadOptions(skip_rows_after_names=1)): n += b.num_rows\n"
    "print(n)"
)
READ_PANDAS = "import sys, pandas as pd; print(len(pd.read_csv(sys.argv[1], skiprows=[1])))"


def _csv_piece(traj, offset: float = 0.0, rows: int | None = None) -> bytes:
    """One piece of the log as CSV rows (no header), through pyarrow's writer (C++, fast);
    times shifted by ``offset`` seconds; the first ``rows`` rows (None: all)."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    tr = traj.truth
    cols = [
        traj.t + offset,
        traj.surface_speed / RPM,
        traj.motor_torque / 1000.0,
        traj.motor_current,
        tr.voltage,
        tr.wob / KLBF,
    ]
    names = HEADER.splitlines()[0].split(",")
    table = pa.table({n: np.round(c[:rows], d) for n, c, d in zip(names, cols, DECIMALS)})
    sink = pa.BufferOutputStream()
    pcsv.write_csv(table, sink, pcsv.WriteOptions(include_header=False))
    return sink.getvalue().to_pybytes()


def make_logs(hours: float, work: Path) -> tuple[Path, Path]:
    """The bag and the CSV of the same run (made once per ``hours`` in ``work``)."""
    bag, csv, done = work / "bag", work / "log.csv", work / f"made_{hours:g}h"
    if done.exists():
        return bag, csv
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    sc = dataclasses.replace(preset("voltage-step"), noise=SensorNoise(surface_speed=0.01, motor_current=0.1))
    t0 = time.perf_counter()
    with open(csv, "wb") as fh:
        fh.write(HEADER.encode())

        def pieces():
            for piece in simulate_chunks(sc, rate=100.0, duration=hours * 3600.0, chunk=600.0):
                fh.write(_csv_piece(piece))
                yield piece

        write_trajectory(pieces(), bag)
    (work / "map.yaml").write_text(CSV_MAP)
    done.write_text("")
    print(f"made the logs in {time.perf_counter() - t0:.0f} s")
    return bag, csv


def make_tiled_csv(hours: float, work: Path) -> Path:
    """A CSV of ``hours`` made of copies of one simulated hour, times continued (each hour
    starts from rest again): for the memory of a day-long CSV when a day of bag cannot be
    written in the time at hand (the bag writer's 34.6 M messages)."""
    csv, done = work / "tiled.csv", work / f"tiled_{hours:g}h"
    if done.exists():
        return csv
    work.mkdir(parents=True, exist_ok=True)
    sc = dataclasses.replace(preset("voltage-step"), noise=SensorNoise(surface_speed=0.01, motor_current=0.1))
    pieces = list(simulate_chunks(sc, rate=100.0, duration=3600.0, chunk=600.0))
    n = int(round(hours))
    with open(csv, "wb") as fh:
        fh.write(HEADER.encode())
        for h in range(n):
            for k, piece in enumerate(pieces):
                last = k == len(pieces) - 1 and h < n - 1  # t = 3600 s is the next hour's first row
                fh.write(_csv_piece(piece, 3600.0 * h, piece.t.size - 1 if last else None))
    (work / "map.yaml").write_text(CSV_MAP)
    done.write_text("")
    return csv


def child(cmd: list[str]) -> dict:
    """Wall time and peak RSS of ``cmd`` run in a child of a child (nothing else counted)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run(
        [sys.executable, "-c", "import json; " + CHILD, *cmd], capture_output=True, text=True, env=env, check=True
    )
    out = json.loads(r.stdout)
    if out["rc"] != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {out['err']}")
    return out


def analyse(log: Path, out: Path, extra: list[str]) -> dict:
    cmd = [
        sys.executable,
        "-m",
        "drillstring_observer.cli.analyze",
        str(log),
        "--output",
        str(out),
        "--force",
        "--no-figure",
        "--quiet",
        *extra,
    ]
    res = child(cmd)
    res["summary"] = json.loads((out / "summary.json").read_text())
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--hours", type=float, default=1.0, help="simulated hours at 100 Hz (24: 8.64 M rows)")
    ap.add_argument("--work", default="/tmp/csv_bench")
    ap.add_argument("--runs", type=int, default=1, help="runs of each analysis (the fastest is kept)")
    ap.add_argument("--no-pandas", action="store_true", help="skip pandas.read_csv (it holds the whole file in memory)")
    ap.add_argument(
        "--tiled",
        action="store_true",
        help="CSV only, made of copies of one simulated hour (memory of a long CSV; no bag, no ratio)",
    )
    args = ap.parse_args()
    work = Path(args.work)
    if args.tiled:
        csv = make_tiled_csv(args.hours, work)
        res = analyse(csv, work / "out_tiled", ["--map", str(work / "map.yaml")])
        s = res["summary"]
        print(
            f"{args.hours:g} h tiled CSV ({csv.stat().st_size / 1e6:.0f} MB): drillstring_analyze {res['wall']:.1f} s, "
            f"peak RSS {res['rss_mb']:.0f} MB, {s['samples']} samples, skipped rows {s['source'].get('skipped_rows')}, "
            f"timing {s['timing_s']}"
        )
        return
    bag, csv = make_logs(args.hours, work)
    bag_mb = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
    print(f"{args.hours:g} h: CSV {csv.stat().st_size / 1e6:.0f} MB, bag {bag_mb:.0f} MB")
    runs = {}
    for name, log, extra in (("bag", bag, []), ("csv", csv, ["--map", str(work / "map.yaml")])):
        best = min((analyse(log, work / f"out_{name}", extra) for _ in range(args.runs)), key=lambda r: r["wall"])
        runs[name] = best
        s = best["summary"]
        print(
            f"drillstring_analyze {name}: {best['wall']:.2f} s, peak RSS {best['rss_mb']:.0f} MB, {s['samples']} "
            "samples, "
            f"SSI mean {s['ssi']['mean']}, timing {s['timing_s']}"
        )
    print(f"CSV/bag wall = {runs['csv']['wall'] / runs['bag']['wall']:.2f}")
    pa_res = child([sys.executable, "-c", READ_PYARROW, str(csv)])
    print(
        f"pyarrow streaming read: {pa_res['wall']:.2f} s, peak RSS {pa_res['rss_mb']:.0f} MB, {pa_res['out'].strip()} "
        "rows"
    )
    if args.no_pandas:
        return
    try:
        pd_res = child([sys.executable, "-c", READ_PANDAS, str(csv)])
    except SystemExit as err:
        print(f"pandas.read_csv: {err}")
        return
    print(f"pandas.read_csv: {pd_res['wall']:.2f} s, peak RSS {pd_res['rss_mb']:.0f} MB, {pd_res['out'].strip()} rows")


if __name__ == "__main__":
    main()
