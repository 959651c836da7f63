"""drillstring_fleet with real processes: a local cluster, and a scheduler with 2 workers one of
which is SIGKILLed mid-run. Rows and outputs are checked against serial drillstring_analyze runs."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from helpers import env, tool

from drillstring_sim.core.scenarios import preset, simulate
from drillstring_sim.io.sim_bag import write_trajectory

DASK = Path(sys.executable).parent / "dask"
NUMBERS = {
    "duration_s": ("duration_s",),
    "sample_rate_hz": ("sample_rate_hz",),
    "samples": ("samples",),
    "time_none_s": ("stick_slip", "time_by_severity_s", "none"),
    "time_mild_s": ("stick_slip", "time_by_severity_s", "mild"),
    "time_severe_s": ("stick_slip", "time_by_severity_s", "severe"),
    "stuck_share": ("stick_slip", "stuck_share"),
    "ssi_mean": ("ssi", "mean"),
    "ssi_p95": ("ssi", "p95"),
    "events": ("stick_slip", "events"),
    "stick_phases": ("stick_slip", "stick_phases"),
    "bit_speed_rms_error": ("estimation_error", "bit_speed_rms"),
    "torque_on_bit_rms_error": ("estimation_error", "torque_on_bit_rms"),
    "start_time_s": ("start_time_s",),
}


def _good(path: Path, name: str) -> Path:
    traj = simulate(dataclasses.replace(preset(name), duration=20.0))
    write_trajectory(traj, path)
    return path


@pytest.fixture(scope="module")
def fleet_dir(tmp_path_factory) -> Path:
    """rigs/<rig>/<well>/: two good logs, one cut short, one file that is not a log."""
    root = tmp_path_factory.mktemp("fleet") / "rigs"
    _good(root / "rig1" / "wellA" / "run1", "stick-slip")
    _good(root / "rig2" / "wellB" / "run2", "voltage-step")
    cut = root / "rig1" / "wellA" / "cut"
    shutil.copytree(root / "rig1" / "wellA" / "run1", cut)
    mcap = next(cut.glob("*.mcap"))
    # a quarter: no whole chunk with the channels survives (at a half it depended on the compressed size: the
    # simulator's last-digit changes moved the cut past a whole chunk and the log became salvageable)
    os.truncate(mcap, mcap.stat().st_size // 4)
    (root / "rig2" / "wellB" / "notes.mcap").write_text("field notes, not a log\n")
    return root


def _analyze(log: Path, out: Path) -> tuple[int, dict | None, str]:
    """A serial drillstring_analyze run: (exit code, its summary.json, its error line)."""
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(log), "--output", str(out), "--no-figure", "--quiet"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    summary = json.loads((out / "summary.json").read_text()) if r.returncode == 0 else None
    return r.returncode, summary, r.stderr.strip().removeprefix("drillstring_analyze: error: ")


def _dig(doc: dict, keys: tuple[str, ...]):
    for k in keys:
        doc = doc[k]
    return doc


def _fleet(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*tool("drillstring_fleet"), *args, "--no-figure"], capture_output=True, text=True, env=env(), timeout=timeout
    )


def _same_as_serial(row: dict, serial: dict, fleet_summary: dict) -> None:
    for col, keys in NUMBERS.items():
        assert row[col] == _dig(serial, keys), col
    drop = ("timing_s",)
    assert {k: v for k, v in fleet_summary.items() if k not in drop} == {
        k: v for k, v in serial.items() if k not in drop
    }


def test_folder_of_good_cut_and_junk_logs(fleet_dir, tmp_path):
    out = tmp_path / "out"
    r = _fleet(str(fleet_dir), "--output", str(out), "--workers", "2", "--progress-every", "0.5")
    assert r.returncode == 0, r.stderr
    table = {row["log"]: row for row in pq.read_table(out / "fleet.parquet").to_pylist()}
    assert len(table) == 4 and pacsv.read_csv(out / "fleet.csv").num_rows == 4
    assert (
        len([ln for ln in r.stderr.splitlines() if ln.startswith("[")]) == 2
    )  # one line per failed log, none per good one
    meter = [
        ln for ln in r.stderr.splitlines() if ln.startswith("progress: ")
    ]  # not a terminal: plain lines, the last at the end
    assert (
        meter and meter[-1].startswith("progress: 4/4 logs: 100%") and all("logs" in ln and "B/s" in ln for ln in meter)
    )
    for log in (fleet_dir / "rig1" / "wellA" / "run1", fleet_dir / "rig2" / "wellB" / "run2"):
        rc, serial, _ = _analyze(log, tmp_path / f"serial-{log.name}")
        row = table[str(log)]
        assert (
            rc == 0 and row["status"] == "ok" and row["rig"] == log.parents[1].name and row["well"] == log.parent.name
        )
        _same_as_serial(row, serial, json.loads((out / row["output"] / "summary.json").read_text()))
        assert (out / row["output"] / "events.csv").read_text() == (
            tmp_path / f"serial-{log.name}" / "events.csv"
        ).read_text()
    events = pq.read_table(out / "fleet_events.parquet").to_pylist()
    assert sum(row["events"] for row in table.values() if row["status"] == "ok") == len(events) > 0
    for bad in (fleet_dir / "rig1" / "wellA" / "cut", fleet_dir / "rig2" / "wellB" / "notes.mcap"):
        rc, _, message = _analyze(bad, tmp_path / f"serial-{bad.name}")
        row = table[str(bad)]
        assert rc == 2 and row["status"] == "failed" and row["reason"] == message and row["duration_s"] is None
        assert f"FAILED: {message}" in r.stderr
    assert not list(out.glob("*/.*")) and not (out / "rig1" / "cut").exists()  # no temporary or half-written outputs

    # a rerun keeps what is complete and unchanged; a log touched since is analysed again
    kept = (out / "rig2" / "run2" / "fleet_log.json").stat().st_mtime_ns
    log1 = fleet_dir / "rig1" / "wellA" / "run1" / "metadata.yaml"
    os.utime(log1, ns=(time.time_ns(), time.time_ns()))
    r2 = _fleet(str(fleet_dir), "--output", str(out), "--workers", "1", "--verbose")
    assert r2.returncode == 0, r2.stderr
    assert "rig2/run2: ok" in r2.stderr and "done before, kept" in r2.stderr.split("rig2/run2", 1)[1].splitlines()[0]
    assert "done before" not in r2.stderr.split("rig1/run1", 1)[1].splitlines()[0]
    assert (out / "rig2" / "run2" / "fleet_log.json").stat().st_mtime_ns == kept

    def same(rows):
        return [{k: v for k, v in row.items() if k != "elapsed_s"} for row in rows]

    assert same(pq.read_table(out / "fleet.parquet").to_pylist()) == same(table.values())


def _scheduler_address(path: Path, proc: subprocess.Popen, timeout: float = 300.0) -> str:
    """The address a scheduler started with ``--port 0 --scheduler-file PATH`` wrote (it picks its own free port:
    a port found free here and handed to it could be taken by another process, a DDS participant say, meanwhile)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            return json.loads(path.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not there yet, or being written
            time.sleep(0.1)
    raise AssertionError(f"the scheduler wrote no {path.name} within {timeout:g} s (exit code {proc.poll()})")


def _start(cmd: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env(), start_new_session=True
    )


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _processing_on(client, address: str, deadline: float) -> bool:
    while time.monotonic() < deadline:
        if client.processing().get(address):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.slow  # a fault test (a worker and the scheduler killed): make test-slow
def test_scheduler_and_workers_one_killed_mid_run(fleet_dir, tmp_path):
    from dask.distributed import Client

    logs = tmp_path / "logs" / "rig9" / "wellZ"
    for k in range(6):  # copies of one log: every row must be the same
        shutil.copytree(fleet_dir / "rig1" / "wellA" / "run1", logs / f"copy{k}")
    info = tmp_path / "scheduler.json"
    procs = [
        _start(
            [
                str(DASK),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(info),
            ]
        )
    ]
    try:
        address = _scheduler_address(info, procs[0])
        with Client(address, timeout="120s") as client:
            procs += [
                _start(
                    [str(DASK), "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{k}"]
                )
                for k in range(2)
            ]
            client.wait_for_workers(2, timeout=300)
            pids = client.run(os.getpid)
            fleet = subprocess.Popen(
                [
                    *tool("drillstring_fleet"),
                    str(tmp_path / "logs"),
                    "--output",
                    str(tmp_path / "out"),
                    "--scheduler",
                    address,
                ],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=env(),
            )
            victim = next(a for a, pid in pids.items() if pid == procs[1].pid)
            assert _processing_on(client, victim, time.monotonic() + 120), "no task reached the worker"
            time.sleep(0.5)  # well inside the analysis of its log
            os.kill(procs[1].pid, signal.SIGKILL)
            stdout, stderr = fleet.communicate(timeout=600)
            assert fleet.returncode == 0, stderr
    finally:
        _stop(procs)
    rows = pq.read_table(tmp_path / "out" / "fleet.parquet").to_pylist()
    rc, serial, _ = _analyze(logs / "copy0", tmp_path / "serial")
    assert rc == 0 and len(rows) == 6 and all(r["status"] == "ok" for r in rows), stderr
    for row in rows:
        for col, keys in NUMBERS.items():
            assert row[col] == _dig(serial, keys), col
    assert not list((tmp_path / "out").glob("*/.*"))  # the killed task's temporary folder is gone


def _run_in_terminal(cmd: list[str], timeout: float) -> tuple[int, str]:
    """``cmd`` with stdout and stderr on a pseudo-terminal, as a user at a console runs it: (exit code, all it
    wrote)."""
    import pty
    import select

    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, env=env(), close_fds=True)
    os.close(slave)
    out = bytearray()
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.2)
            if ready:
                try:
                    data = os.read(master, 65536)
                except OSError:  # EIO: the terminal's other end is closed, the process is gone
                    break
                if not data:
                    break
                out += data
            elif proc.poll() is not None:
                break
        rc = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    return rc, out.decode(errors="replace")


def test_progress_bar_on_a_terminal(fleet_dir, tmp_path):
    """On a terminal the progress is one tqdm bar redrawn in place (carriage returns, no new line per
    redraw) over the logs' bytes with an ETA, and each failed log still gets a line of its own."""
    rc, text = _run_in_terminal(
        [
            *tool("drillstring_fleet"),
            str(fleet_dir),
            "--output",
            str(tmp_path / "out"),
            "--workers",
            "2",
            "--no-figure",
        ],
        timeout=600,
    )
    assert rc == 0, text
    assert "progress: " not in text  # the plain lines are for logs and pipes only
    redraws = [seg for seg in text.split("\r") if re.match(r"\d+/4 logs:", seg)]
    assert len(redraws) >= 2, text  # redrawn in place
    last = redraws[-1]
    assert "4/4 logs" in last and "100%" in last and "B/s" in last, last
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d", text), text  # elapsed < ETA
    failed = [ln for ln in text.replace("\r", "\n").splitlines() if "FAILED: " in ln]
    assert len(failed) == 2, text
