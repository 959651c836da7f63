"""The observer node's advisor: the advice map computed ahead, in the background (ROS-side helper).

``update(plant, voltage, wob)`` gives the operating point in force (``plant``: ``core.advice.plant``, the
two-inertia model of the rig's parameters or a long string's distributed one; ``DrillStringParams`` are the
former). When there is no map for this plant, or the WOB has left its range, a new map (``core.advice_map``:
the stick-slip boundary over a WOB range around the WOB in force) is started; its rows are computed one at a time by a
worker process (the simulations then share no GIL with the node's estimation), driven by a daemon
thread. ``current()`` reads the advice for the point in force off the latest map, interpolated with
the margin, without simulating; None while the rows it needs are not in. Nothing waits on a
simulation; ``close()`` ends the worker process.
"""

from __future__ import annotations

import math
import os
import pickle
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from drillstring_observer.core.advice import (
    Advice,
    AdviceConfig,
    AdviceMap,
    MapConfig,
    boundary_row,
    hint_for,
    row_order,
)
from drillstring_observer.core.advice.plant import Plant, as_plant
from drillstring_sim.core.params import DrillStringParams

# the worker's command: the lowest CPU priority (nice 19) before anything is imported, then ``_serve``
WORKER = (
    "import os\ntry:\n    os.nice(19)\nexcept OSError:\n    pass\n"
    "from drillstring_observer.ros.advisor import _serve\n_serve()\n"
)


def _serve(stdin=None, stdout=None) -> None:
    """The worker process (``WORKER``, or ``python -m drillstring_observer.ros.advisor``): pickled tasks
    (gen, i, boundary_row's arguments) in on stdin, pickled (gen, i, row or error line) out on
    stdout, until EOF."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the advisor ends it (or its stdin closes); a Ctrl-C is the node's
    stdin, stdout = stdin or sys.stdin.buffer, stdout or sys.stdout.buffer
    while True:
        try:
            gen, i, args = pickle.load(stdin)
        except EOFError:
            return
        try:
            out = (gen, i, boundary_row(*args))
        except Exception as err:  # reported by the advisor; the worker goes on
            out = (gen, i, f"{type(err).__name__}: {err}")
        pickle.dump(out, stdout)
        stdout.flush()


class Advisor:
    def __init__(self, cfg: AdviceConfig | None = None, map_cfg: MapConfig | None = None, process: bool = True) -> None:
        self.cfg = cfg or AdviceConfig()
        self.map_cfg = map_cfg or MapConfig()
        self._process = process
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._gen = 0  # the map being computed; a newer one abandons it
        self._want: tuple | None = None  # (gen, plant, voltage, wob) of the map to compute
        self.map: AdviceMap | None = None
        self.point: tuple[Plant, float, float] | None = None
        self.error: str | None = None
        self.maps_started = 0
        self._closed = False
        self._retry_at = 0.0  # after a failure, no new map before then (monotonic s)
        self._worker: subprocess.Popen | None = None
        # a daemon thread: a process stopping (SIGINT) never waits for it
        self._thread = threading.Thread(target=self._work, name="advisor", daemon=True)
        self._thread.start()

    def update(self, plant: Plant | DrillStringParams, voltage: float, wob: float) -> None:
        """The operating point in force; a new map is started when the plant changed or the WOB
        left the map's range."""
        if not (math.isfinite(voltage) and math.isfinite(wob) and wob > 0 and voltage > 0):
            return
        plant = as_plant(plant)
        self.point = (plant, voltage, wob)
        if time.monotonic() < self._retry_at:
            return
        with self._lock:
            m = self.map
            if m is not None and m.plant == plant and m.covers(wob):
                return
            want = self._want
            if (
                want is not None
                and want[1] == plant
                and want[3] * self.map_cfg.low <= wob <= want[3] * self.map_cfg.high
            ):
                return  # being computed
            self._gen += 1
            self.map = AdviceMap.empty(plant, wob, self.map_cfg, self.cfg)
            self._want = (self._gen, plant, voltage, wob, self.map.wobs)
            self.maps_started += 1
        self._wake.set()

    def current(self) -> Advice | None:
        """The advice for the operating point in force, read off the map (None while not in)."""
        m, point = self.map, self.point
        if m is None or point is None or m.plant != point[0]:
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

    def _start_worker(self) -> None:
        """A fresh interpreter running ``_serve`` (no fork of a process with DDS threads, and none
        of the parent's main module run again), on the parent's import path; it lowers its own CPU
        priority to nice 19 before it imports anything (``WORKER``): the advice is computed ahead and can wait, the
        estimates cannot (on two cores at 1 kHz its simulations took the CPU the live chain needed,
        ``bench/live_chain.py``)."""
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p and os.path.isdir(p))}
        self._worker = subprocess.Popen(
            [sys.executable, "-c", WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
        )

    def _row(self, gen: int, i: int, args: tuple):
        """Row ``i`` of map ``gen``, from the worker process (or computed here without one)."""
        if not self._process:
            return boundary_row(*args)
        if self._worker is None or self._worker.poll() is not None:
            self._start_worker()
        try:
            pickle.dump((gen, i, args), self._worker.stdin)
            self._worker.stdin.flush()
            g, j, row = pickle.load(self._worker.stdout)
        except (EOFError, OSError, pickle.UnpicklingError) as err:
            if self._closed:
                return None
            raise RuntimeError(f"the advisor's worker process ended (exit code {self._worker.poll()}): {err}") from None
        if isinstance(row, str):
            raise RuntimeError(row)
        if (g, j) != (gen, i):
            raise RuntimeError(f"the advisor's worker answered row {j} of map {g} for row {i} of map {gen}")
        return row

    def _compute(self, gen: int, plant: Plant, voltage: float, wob: float, wobs: tuple[float, ...]) -> None:
        """The rows of map ``gen``, in ``row_order``; stops when a newer map is wanted."""
        done: dict[int, float] = {}
        for i in row_order(np.asarray(wobs), wob):
            if self._gen != gen or self._closed:
                return
            hint = hint_for(wobs, done, i)
            try:
                row = self._row(gen, i, (plant, wobs[i], voltage, self.cfg, hint, self.map_cfg.start_tries))
            except Exception as err:
                self.error = f"advice map at {wobs[i]:.0f} kg, {voltage:.1f} V failed: {err}"
                with self._lock:  # a later update starts it again, 10 s on
                    if self._gen == gen:
                        self._want, self.map, self._retry_at = None, None, time.monotonic() + 10.0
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
        if self._worker is not None and self._worker.poll() is None:
            self._worker.kill()  # a simulation in progress is not waited for
            try:
                self._worker.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass


if __name__ == "__main__":
    _serve()
