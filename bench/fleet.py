"""Fleet on Dask vs a serial loop of drillstring_analyze (issue 15): `python bench/fleet.py [--logs 8] [--minutes 10]`.

Makes LOGS logs of MINUTES at 100 Hz (stick-slip and voltage-step, alternating; cached in
$TMPDIR/fleet_bench_logs), then times on this machine:
  * serial: one `drillstring_analyze LOG --output ... --quiet` process per log, one after another;
  * fleet: `drillstring_fleet DIR --output ... --workers 2 --force` (LocalCluster start-up included);
  * Dask's own per-task cost: 400 no-op tasks on a 2-process LocalCluster;
and works out what a 100-rig x 30-day month of 24 h logs costs on N workers from the
measured per-log cost (each task's `elapsed_s`, scaled by the log length: the pipeline is linear).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
PY = sys.executable


def make_logs(root: Path, n: int, minutes: float) -> list[Path]:
    from drillstring_sim.core.scenarios import preset, simulate_chunks
    from drillstring_sim.io.sim_bag import write_trajectory

    logs = []
    for k in range(n):
        name = ("stick-slip", "voltage-step")[k % 2]
        log = root / f"rig{k % 4}" / "well1" / f"log{k}"
        if not (log / "metadata.yaml").exists():
            shutil.rmtree(log, ignore_errors=True)
            sc = dataclasses.replace(preset(name), duration=60.0 * minutes, seed=k + 1)
            write_trajectory(simulate_chunks(sc, rate=100.0), log)
        logs.append(log)
    return logs


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def dask_overhead(n: int = 400) -> tuple[float, float]:
    """(LocalCluster start-up [s], wall per no-op task [ms]) on 2 processes."""
    from dask.distributed import Client, LocalCluster, wait

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    client.wait_for_workers(2)
    start = time.perf_counter() - t0
    wait([client.submit(abs, -k, pure=False) for k in range(20)])  # warm
    t0 = time.perf_counter()
    futs = [client.submit(abs, -k, pure=False) for k in range(n)]
    wait(futs)
    per = (time.perf_counter() - t0) / n
    client.close()
    cluster.close()
    return start, 1e3 * per


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--logs", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=10.0)
    args = ap.parse_args()
    import pyarrow.parquet as pq

    data = Path(tempfile.gettempdir()) / "fleet_bench_logs" / f"{args.logs}x{args.minutes:g}min"
    t0 = time.perf_counter()
    logs = make_logs(data, args.logs, args.minutes)
    print(
        f"{len(logs)} logs of {args.minutes:g} min at 100 Hz in {data} ({time.perf_counter() - t0:.0f} s to make or "
        "find)"
    )
    work = Path(tempfile.mkdtemp(prefix="fleet_bench_"))
    try:
        serial = sum(
            timed(
                [
                    PY,
                    "-m",
                    "drillstring_observer.cli.analyze",
                    str(log),
                    "--output",
                    str(work / "serial" / log.name),
                    "--quiet",
                ]
            )
            for log in logs
        )
        fleet = timed(
            [
                PY,
                "-m",
                "drillstring_observer.cli.fleet",
                str(data),
                "--output",
                str(work / "fleet"),
                "--workers",
                "2",
                "--force",
                "--quiet",
            ]
        )
        rows = pq.read_table(work / "fleet" / "fleet.parquet").to_pylist()
        timings = [json.loads((work / "fleet" / r["output"] / "summary.json").read_text())["timing_s"] for r in rows]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    assert all(r["status"] == "ok" for r in rows), [r["reason"] for r in rows]
    start, per_task = dask_overhead()
    busy = sum(r["elapsed_s"] for r in rows)
    per_log = busy / len(rows)
    print(
        f"serial loop of drillstring_analyze: {serial:.1f} s ({serial / len(logs):.2f} s per log, process start-up "
        "included)"
    )
    print(f"drillstring_fleet --workers 2:      {fleet:.1f} s = {fleet / serial:.2f}x the serial loop (target <= 0.6x)")
    print(
        f"  tasks' own analysis time: {busy:.1f} s in all, {per_log:.2f} s per log on a worker; "
        f"fleet wall - busy/2 = {fleet - busy / 2:.1f} s of start-up, imports, tables and fleet.png"
    )
    print(f"Dask: LocalCluster of 2 processes up in {start:.2f} s; {per_task:.2f} ms per no-op task (submit to result)")
    figure = sum(t["figure"] for t in timings) / len(timings)
    linear = sum(t["total"] - t["figure"] for t in timings) / len(timings)  # grows with the samples
    day = linear * (86400.0 / (60.0 * args.minutes)) + figure
    print(
        f"  per log (summary.json timing_s): {linear:.2f} s that grows with the log + {figure:.2f} s report.png; "
        f"load average during the run {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (shared machine)"
    )
    month = 100 * 30 * day
    print(
        f"24 h log at this per-log cost (linear part x {86400 / (60 * args.minutes):.0f} + figure): {day:.0f} s; 100 "
        f"rigs x 30 days = 3000 logs = {month / 3600:.0f} CPU-hours"
    )
    for n in (2, 16, 64, 256):
        print(
            f"  on {n:>3} workers: {month / n / 3600:7.2f} h wall (perfect packing; 3000 tasks, Dask's own cost "
            f"{3000 * per_task / 1e3:.0f} s in all)"
        )


if __name__ == "__main__":
    main()
