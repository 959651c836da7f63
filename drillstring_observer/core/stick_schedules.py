"""The table of whole-run covariance schedules the stick/slip-aware passes reuse
(``stick_passes``: a run's covariances depend only on its mode, length, edge type and Δ_0)."""

from __future__ import annotations

from collections import deque
from weakref import WeakKeyDictionary

import numpy as np


class Schedules:
    """Covariance schedules of whole runs already computed, for reuse: a run of the same mode,
    length and edge type whose Δ_0 is within ``tol``·max|P̄_m| of a stored one gets the stored
    P⁻, P, K, S (the Riccati map contracts, so the schedules differ by no more than that).
    The stick-slip cycle repeats, so most runs of a log find one. At most ``per_key`` entries
    per (mode, bump, length) and ``max_bytes`` in all, the oldest dropped first (memory stays
    bounded; the recent ones are kept, so the second pass over a window reuses the runs of the
    first that the edge refinement left as they were)."""

    def __init__(self, tol: float, per_key: int = 16, max_bytes: int = 64 << 20) -> None:
        self.tol, self.per_key, self.max_bytes = tol, per_key, max_bytes
        self.table: dict[tuple[int, bool, int], list[tuple]] = {}  # (serial, (Δ_0, arrays...)) by key, oldest first
        self.starts: dict[tuple[int, bool, int], np.ndarray] = {}  # the stacked Δ_0 of each key's entries
        self.order: deque = deque()  # (key, serial) in the order stored
        self.dead: set[int] = set()  # serials in order already dropped (a key's oldest, past per_key)
        self.nbytes, self.serial = 0, 0
        self.hits = 0  # runs that reused a stored schedule

    @property
    def size(self) -> int:
        return len(self.order) - len(self.dead)

    def find(self, key: tuple[int, bool, int], D0: np.ndarray, scale: float):
        starts = self.starts.get(key)
        if starts is None:
            return None
        dist = np.abs(starts - D0).max(axis=(1, 2))
        best = int(np.argmin(dist))
        if dist[best] > self.tol * scale:
            return None
        self.hits += 1
        return self.table[key][best][1]

    def add(self, key: tuple[int, bool, int], entry: tuple) -> None:
        size = sum(a.nbytes for a in entry)
        if self.tol <= 0.0 or size > self.max_bytes:
            return
        if len(self.table.get(key, ())) >= self.per_key:  # the key's oldest: dropped, its place in order left dead
            oldest = self.table[key][0][0]
            self._drop(key, oldest)
            self.dead.add(oldest)
        while self.nbytes + size > self.max_bytes:
            k, serial = self.order.popleft()
            if serial in self.dead:
                self.dead.discard(serial)
            else:
                self._drop(k, serial)
        self.serial += 1
        self.table.setdefault(key, []).append((self.serial, entry))
        self.order.append((key, self.serial))
        self.nbytes += size
        self.starts[key] = np.array([e[0] for _, e in self.table[key]])

    def _drop(self, key: tuple[int, bool, int], serial: int) -> None:
        entries = self.table[key]
        i = next(i for i, (n, _) in enumerate(entries) if n == serial)
        self.nbytes -= sum(a.nbytes for a in entries.pop(i)[1])
        if entries:
            self.starts[key] = np.array([e[0] for _, e in entries])
        else:
            del self.table[key], self.starts[key]


_SCHED: WeakKeyDictionary = WeakKeyDictionary()


def schedules(M) -> Schedules:
    """The run schedules of a ``StickModel`` (tolerance ``M.reuse_tol``, 0: never reused)."""
    hit = _SCHED.get(M)
    if hit is None:
        hit = _SCHED[M] = Schedules(float(getattr(M, "reuse_tol", 0.0)))
    return hit
