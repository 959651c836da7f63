"""A fleet of logs on a Dask cluster: one task per log, one row per log (file adapter).

``connect`` starts a ``LocalCluster`` of worker processes (one thread each, one per core by
default) or joins a running scheduler (``tcp://host:8786``: ``dask scheduler`` with ``dask
worker``s, dask-kubernetes, dask-jobqueue). ``run_fleet`` submits ``fleet_task.analyze_one``
for every log not already done, takes the records back as they complete and reports each.
A worker that dies mid-task has the task rerun elsewhere by the scheduler (up to
``distributed.scheduler.allowed-failures`` deaths, then ``KilledWorker``); a task that
raises an unexpected error is retried ``RETRIES`` times; either way a log that still fails
is one ``failed`` row and the rest go on.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from drillstring_observer.io.fleet.inputs import FleetLog
from drillstring_observer.io.fleet.rows import FAILED, failed_row
from drillstring_observer.io.fleet.task import (
    Settings,
    analyze_one,
    done_before,
    input_stamp,
    log_bytes,
    remove_partials,
)
from drillstring_sim.errors import ConfigError

RETRIES = 1  # reruns of a task that raised something other than a DrillstringError
CONNECT_TIMEOUT = "10s"
POLL_S = 0.2  # seconds between two looks for finished tasks (a tick of the progress between)


@dataclass(frozen=True)
class Done:
    """One log finished (or skipped), for the progress line."""

    index: int  # 1-based count of logs finished so far
    total: int
    log: FleetLog
    record: dict
    skipped: bool
    eta_s: float | None  # remaining time at the current pace (bytes per second since the start)
    nbytes: int = 0  # the log's bytes (0 for a log done before)


class Watch(Protocol):
    """What follows a fleet run: the work planned, each log finished, and a tick while waiting."""

    def plan(self, logs: int, nbytes: int) -> None: ...

    def report(self, done: Done) -> None: ...

    def tick(self) -> None: ...


def connect(workers: int | None = None, scheduler: str | None = None):
    """A Dask ``Client``: on ``scheduler``, or on a new local cluster of ``workers`` processes."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as err:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect: {err}") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster)


def close(client) -> None:
    """The client, and the local cluster it started (a joined scheduler keeps running)."""
    cluster = client.cluster
    client.close()
    if cluster is not None:
        cluster.close()


def _reason(err: BaseException) -> str:
    from distributed.scheduler import KilledWorker

    if isinstance(err, KilledWorker):
        return f"the workers analysing it died every time it was run ({err})"
    first = str(err).splitlines()[0] if str(err) else ""
    return f"{type(err).__name__}: {first}" if first else type(err).__name__


def _pending(logs: list[FleetLog], root: Path, settings: Settings, force: bool):
    """(records of logs complete from an earlier run, indices of the logs to run)."""
    done, todo = {}, []
    for i, log in enumerate(logs):
        rec = None if force else done_before(log, root, settings.key)
        if rec is not None:
            done[i] = rec
        else:
            todo.append(i)
    return done, todo


def run_fleet(
    client, logs: list[FleetLog], root: Path, settings: Settings, force: bool = False, watch: Watch | None = None
) -> list[dict]:
    """Every log's record ({"row", "events"}), in the order of ``logs``."""
    from dask.distributed import as_completed

    done, todo = _pending(logs, root, settings, force)
    sizes = {i: log_bytes(input_stamp(logs[i].path)) for i in todo}
    total, left = len(logs), sum(sizes.values())
    if watch:
        watch.plan(total, left)
    for n, (i, rec) in enumerate(sorted(done.items()), 1):
        if watch:
            watch.report(Done(n, total, logs[i], rec, True, None))
    futures = {
        client.submit(
            analyze_one, logs[i], root, settings, key=f"analyze-{i}-{logs[i].label}", retries=RETRIES, pure=False
        ): i
        for i in todo
    }
    t0, n = time.perf_counter(), len(done)
    ready = as_completed(futures)
    while not ready.is_empty():
        if not ready.has_ready():
            if watch:
                watch.tick()
            time.sleep(POLL_S)
            continue
        fut = next(ready)
        i = futures[fut]
        try:
            rec = fut.result()
        except Exception as err:  # a log that cannot be analysed is a row, the rest go on
            rec = {"row": failed_row(logs[i], _reason(err), sizes[i] or None), "events": [], "depths": []}
        fut.release()
        done[i], n, left = rec, n + 1, left - sizes[i]
        pace = (sum(sizes.values()) - left) / max(time.perf_counter() - t0, 1e-9)
        if watch:
            watch.report(Done(n, total, logs[i], rec, False, left / pace if pace > 0 else None, sizes[i]))
    remove_partials(root)
    return [done[i] for i in range(total)]


def failed(records: list[dict]) -> list[dict]:
    return [r["row"] for r in records if r["row"]["status"] == FAILED]
