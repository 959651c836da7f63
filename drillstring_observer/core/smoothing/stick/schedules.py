"""The table of whole-run covariance schedules the stick/slip-aware passes reuse
(``stick_passes``: a run's covariances depend only on its mode, length, edge type and Δ_0)."""

from __future__ import annotations

from collections import deque
from weakref import WeakKeyDictionary

import numpy as np


class _Group:
    """The entries of one (mode, edge type) in slots: their Δ_0 stacked (for one vectorised
    distance per look-up), their lengths (0: a free slot) and age serials."""

    def __init__(self, cap: int, n: int) -> None:
        self.starts = np.zeros((cap, n, n))
        self.lengths = np.zeros(cap, np.int64)
        self.entries: list = [None] * cap
        self.serials = np.zeros(cap, np.int64)
        self.free = list(range(cap - 1, -1, -1))
        self.hi = 0  # slots in use lie below this

    def put(self, serial: int, entry: tuple, length: int) -> None:
        i = self.free.pop()
        self.starts[i], self.lengths[i], self.entries[i], self.serials[i] = entry[0], length, entry, serial
        self.hi = max(self.hi, i + 1)

    def take(self, serial: int) -> tuple:
        i = int(np.flatnonzero((self.serials[: self.hi] == serial) & (self.lengths[: self.hi] > 0))[0])
        entry, self.entries[i], self.lengths[i] = self.entries[i], None, 0
        self.free.append(i)
        return entry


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
        self.groups: dict[tuple[int, bool], _Group] = {}
        self.order: deque = deque()  # (group, serial) in the order stored
        self.dead: set[int] = set()  # serials in order already dropped (a group's oldest, past per_key)
        self.nbytes, self.serial = 0, 0
        self.hits = 0  # runs that reused a stored schedule

    @property
    def size(self) -> int:
        return len(self.order) - len(self.dead)

    @property
    def table(self) -> dict[tuple[int, bool], list[tuple]]:
        """(serial, entry, length) of the stored entries per (mode, edge type), oldest first."""
        out = {}
        for key, g in self.groups.items():
            used = [i for i in range(g.hi) if g.lengths[i] > 0]
            if used:
                out[key] = [
                    (int(g.serials[i]), g.entries[i], int(g.lengths[i]))
                    for i in sorted(used, key=lambda i: g.serials[i])
                ]
        return out

    def entries(self) -> list[tuple]:
        """The stored entries (Δ_0, arrays...)."""
        return [e for group in self.table.values() for _, e, _ in group]

    def find(self, key: tuple[int, bool, int], D0: np.ndarray, scale: float):
        """A stored entry for a run of ``key`` = (mode, edge, length) from Δ_0 = D0, or None;
        its arrays are at least that long (the run's schedule is their first length rows)."""
        g = self.groups.get(key[:2])
        if g is None or g.hi == 0:
            return None
        dist = np.abs(g.starts[: g.hi] - D0).reshape(g.hi, -1).max(axis=1)
        dist[g.lengths[: g.hi] < key[2]] = np.inf
        best = int(np.argmin(dist))
        if not dist[best] <= self.tol * scale:
            return None
        self.hits += 1
        return g.entries[best]

    def add(self, key: tuple[int, bool, int], entry: tuple) -> None:
        size = sum(a.nbytes for a in entry)
        if self.tol <= 0.0 or size > self.max_bytes:
            return
        group = key[:2]
        g = self.groups.get(group)
        if g is None:
            g = self.groups[group] = _Group(self.per_key, entry[0].shape[0])
        if not g.free:  # the group's oldest: dropped, its place in order left dead
            live = g.lengths > 0
            oldest = int(g.serials[live].min())
            self.nbytes -= sum(a.nbytes for a in g.take(oldest))
            self.dead.add(oldest)
        while self.nbytes + size > self.max_bytes:
            k, serial = self.order.popleft()
            if serial in self.dead:
                self.dead.discard(serial)
            else:
                self.nbytes -= sum(a.nbytes for a in self.groups[k].take(serial))
        self.serial += 1
        g.put(self.serial, entry, key[2])
        self.order.append((group, self.serial))
        self.nbytes += size


_SCHED: WeakKeyDictionary = WeakKeyDictionary()


def schedules(M) -> Schedules:
    """The run schedules of a ``StickModel`` (tolerance ``M.reuse_tol``, 0: never reused)."""
    hit = _SCHED.get(M)
    if hit is None:
        hit = _SCHED[M] = Schedules(float(getattr(M, "reuse_tol", 0.0)))
    return hit
