"""The table of whole-run covariance schedules the stick/slip-aware passes reuse
(``stick_passes``: a run's covariances depend only on its mode, length, edge type and Δ_0)."""

from __future__ import annotations

from collections import deque
from weakref import WeakKeyDictionary

import numpy as np


class Schedules:
    """Covariance schedules of whole runs already computed, for reuse: a run of the same mode
    and edge type, no longer than a stored one, whose Δ_0 is within ``tol``·max|P̄_m| of the
    stored one's gets the stored P⁻, P, K, S... of its first samples (the schedule of a run is
    the prefix of a longer run's from the same Δ_0; the Riccati map contracts, so schedules from
    starts that close differ by no more than that). The stick-slip cycle repeats, so most runs
    of a log find one. At most ``per_key`` entries per (mode, edge) and ``max_bytes`` in all,
    the oldest dropped first (memory stays bounded; the recent ones are kept, so the second
    pass over a window reuses the runs of the first that the edge refinement left alone)."""

    def __init__(self, tol: float, per_key: int = 512, max_bytes: int = 64 << 20) -> None:
        self.tol, self.per_key, self.max_bytes = tol, per_key, max_bytes
        self.table: dict[tuple[int, bool], list[tuple]] = {}  # (serial, (Δ_0, arrays...), length) by group, oldest first
        self.starts: dict[tuple[int, bool], tuple[np.ndarray, np.ndarray]] = {}  # stacked Δ_0 and lengths per group
        self.order: deque = deque()  # (group, serial) in the order stored
        self.dead: set[int] = set()  # serials in order already dropped (a group's oldest, past per_key)
        self.nbytes, self.serial = 0, 0
        self.hits = 0  # runs that reused a stored schedule

    @property
    def size(self) -> int:
        return len(self.order) - len(self.dead)

    def entries(self) -> list[tuple]:
        """The stored entries (Δ_0, arrays...), oldest first per group."""
        return [e for group in self.table.values() for _, e, _ in group]

    def find(self, key: tuple[int, bool, int], D0: np.ndarray, scale: float):
        """A stored entry for a run of ``key`` = (mode, edge, length) from Δ_0 = D0, or None;
        its arrays are at least that long (the run's schedule is their first length rows)."""
        hit = self.starts.get(key[:2])
        if hit is None:
            return None
        starts, lengths = hit
        dist = np.where(lengths >= key[2], np.abs(starts - D0).max(axis=(1, 2)), np.inf)
        best = int(np.argmin(dist))
        if not dist[best] <= self.tol * scale:
            return None
        self.hits += 1
        return self.table[key[:2]][best][1]

    def add(self, key: tuple[int, bool, int], entry: tuple) -> None:
        size = sum(a.nbytes for a in entry)
        if self.tol <= 0.0 or size > self.max_bytes:
            return
        group = key[:2]
        if len(self.table.get(group, ())) >= self.per_key:  # the group's oldest: dropped, its place in order left dead
            oldest = self.table[group][0][0]
            self._drop(group, oldest)
            self.dead.add(oldest)
        while self.nbytes + size > self.max_bytes:
            g, serial = self.order.popleft()
            if serial in self.dead:
                self.dead.discard(serial)
            else:
                self._drop(g, serial)
        self.serial += 1
        self.table.setdefault(group, []).append((self.serial, entry, key[2]))
        self.order.append((group, self.serial))
        self.nbytes += size
        self._restack(group)

    def _drop(self, group: tuple[int, bool], serial: int) -> None:
        entries = self.table[group]
        i = next(i for i, (n, _, _) in enumerate(entries) if n == serial)
        self.nbytes -= sum(a.nbytes for a in entries.pop(i)[1])
        if entries:
            self._restack(group)
        else:
            del self.table[group], self.starts[group]

    def _restack(self, group: tuple[int, bool]) -> None:
        entries = self.table[group]
        self.starts[group] = (np.array([e[0] for _, e, _ in entries]), np.array([n for _, _, n in entries]))


_SCHED: WeakKeyDictionary = WeakKeyDictionary()


def schedules(M) -> Schedules:
    """The run schedules of a ``StickModel`` (tolerance ``M.reuse_tol``, 0: never reused)."""
    hit = _SCHED.get(M)
    if hit is None:
        hit = _SCHED[M] = Schedules(float(getattr(M, "reuse_tol", 0.0)))
    return hit
