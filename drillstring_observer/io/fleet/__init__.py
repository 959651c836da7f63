"""Fleet runs: many logs analysed on a Dask cluster, one row per log, the fleet table and figure."""

from __future__ import annotations

from drillstring_observer.io.fleet.figure import draw_fleet
from drillstring_observer.io.fleet.inputs import find_logs
from drillstring_observer.io.fleet.progress import EVERY_S, FleetProgress
from drillstring_observer.io.fleet.rows import OK, write_tables
from drillstring_observer.io.fleet.run import Done, close, connect, failed, run_fleet
from drillstring_observer.io.fleet.task import Settings
from drillstring_observer.io.logs.field_map import path_template

__all__ = [
    "EVERY_S",
    "OK",
    "Done",
    "FleetProgress",
    "Settings",
    "close",
    "connect",
    "draw_fleet",
    "failed",
    "find_logs",
    "path_template",
    "run_fleet",
    "write_tables",
]
