"""The observer node's advisor: the advice map computed ahead, in the background (ROS-side helper).

``update(params, voltage, wob)`` gives the operating point in force. When there is no map for these
parameters, or the WOB has left its range, a new map (``core.advice_map``: the stick-slip boundary
over a WOB range around the WOB in force) is started; its rows are computed one at a time by a
worker process (the simulations then share no GIL with the node's estimation), driven by a daemon
thread. ``current()`` reads the advice for the point in force off the latest map, interpolated with
the margin, without simulating; None while the rows it needs are not in. Nothing waits on a
simulation; ``close()`` ends the worker process.
"""

from __future__ import annotations

import math
import multiprocessing
import queue
import threading

import numpy as np

from drillstring_observer.core.advice import Advice, AdviceConfig
from drillstring_observer.core.advice_map import AdviceMap, MapConfig, boundary_row, hint_for, row_order
from drillstring_sim.core.params import DrillStringParams


def _serve(tasks, results) -> None:
    """The worker process: rows in, rows (or an error line) out, until None."""
    while True:
        task = tasks.get()
        if task is None:
            return
        gen, i, args = task
        try:
            results.put((gen, i, boundary_row(*args)))
        except Exception as err:  # reported by the advisor, the process goes on
            results.put((gen, i, f"{type(err).__name__}: {err}"))


class Advisor:
    def __init__(self, cfg: AdviceConfig | None = None, map_cfg: MapConfig | None = None, process: bool = True) -> None:
        self.cfg = cfg or AdviceConfig()
        self.map_cfg = map_cfg or MapConfig()
        self._process = process
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._gen = 0  # the map being computed; a newer one abandons it
        self._want: tuple | None = None  # (gen, params, voltage, wob) of the map to compute
        self.map: AdviceMap | None = None
        self.point: tuple[DrillStringParams, float, float] | None = None
        self.error: str | None = None
        self.maps_started = 0
        self._closed = False
        self._worker = None
        # a daemon thread: a process stopping (SIGINT) never waits for it
        self._thread = threading.Thread(target=self._work, name="advisor", daemon=True)
        self._thread.start()

    def update(self, params: DrillStringParams, voltage: float, wob: float) -> None:
        """The operating point in force; a new map is started when the parameters changed or the WOB
        left the map's range."""
        if not (math.isfinite(voltage) and math.isfinite(wob) and wob > 0 and voltage > 0):
            return
        self.point = (params, voltage, wob)
        with self._lock:
            m = self.map
            if m is not None and m.params == params and m.covers(wob):
                return
            want = self._want
            if want is not None and want[1] == params and want[3] * self.map_cfg.low <= wob <= want[3] * self.map_cfg.high:
                return  # being computed
            self._gen += 1
            self.map = AdviceMap.empty(params, wob, self.map_cfg, self.cfg)
            self._want = (self._gen, params, voltage, wob, self.map.wobs)
            self.maps_started += 1
        self._wake.set()

    def current(self) -> Advice | None:
        """The advice for the operating point in force, read off the map (None while not in)."""
        m, point = self.map, self.point
        if m is None or point is None or m.params != point[0]:
            return None
        return m.advice(point[1], point[2])

    # ------------------------------------------------------------------ background
    def _work(self) -> None:
        while not self._closed:
            self._wake.wait()
            self._wake.clear()
            with self._lock:
                want = self._want
            if want is not None and not self._closed:
                self._compute(*want)

    def _row(self, gen: int, i: int, args: tuple):
        if not self._process:
            return boundary_row(*args)
        if self._worker is None:
            ctx = multiprocessing.get_context("spawn")  # no fork of a process with DDS threads
            self._tasks, self._results = ctx.Queue(), ctx.Queue()
            self._worker = ctx.Process(target=_serve, args=(self._tasks, self._results), name="advisor-worker", daemon=True)
            self._worker.start()
        self._tasks.put((gen, i, args))
        while not self._closed:
            try:
                g, j, row = self._results.get(timeout=0.5)
            except queue.Empty:
                if not self._worker.is_alive():
                    raise RuntimeError(f"the advisor's worker process ended (exit code {self._worker.exitcode})") from None
                continue
            if (g, j) == (gen, i):
                if isinstance(row, str):
                    raise RuntimeError(row)
                return row
        return None

    def _compute(self, gen: int, params: DrillStringParams, voltage: float, wob: float, wobs: tuple[float, ...]) -> None:
        """The rows of map ``gen``, in ``row_order``; stops when a newer map is wanted."""
        done: dict[int, float] = {}
        for i in row_order(np.asarray(wobs), wob):
            if self._gen != gen or self._closed:
                return
            hint = hint_for(wobs, done, i)
            try:
                row = self._row(gen, i, (params, wobs[i], voltage, self.cfg, hint, self.map_cfg.start_tries))
            except Exception as err:
                self.error = f"advice map at {wobs[i]:.0f} kg, {voltage:.1f} V failed: {err}"
                return
            if row is None:
                return
            done[i] = row.voltage
            with self._lock:
                if self._gen == gen:
                    self.map = self.map.with_row(i, row)

    def close(self) -> None:
        self._closed = True
        self._wake.set()
        if self._worker is not None and self._worker.is_alive():
            self._worker.terminate()
