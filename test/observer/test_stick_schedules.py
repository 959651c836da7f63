"""The table of reusable run schedules stays within its byte bound, drops the oldest
entries first, and still finds the entries it keeps, for runs of their length or shorter."""

from __future__ import annotations

import numpy as np

from drillstring_observer.core.smoothing.stick.passes import Schedules


def _entry(value: float, length: int = 10) -> tuple:
    return (np.full((4, 4), value), np.full((length, 4, 4), value), np.zeros((length, 4, 4)))


def test_schedules_bounded_oldest_first():
    one = sum(a.nbytes for a in _entry(0.0))
    sch = Schedules(1e-9, per_key=3, max_bytes=5 * one)
    for i in range(8):  # keys 0, 1 alternate: 4 entries each offered
        sch.add((i % 2, False, 10), _entry(float(i)))
        assert sch.nbytes <= 5 * one
    assert sch.size == 5 and sch.nbytes == 5 * one
    # key 0 was offered 0, 2, 4, 6 and key 1 1, 3, 5, 7; the bound dropped the oldest: 0, 1, 2
    assert [e[0][0, 0] for _, e, _ in sch.table[(0, False)]] == [4.0, 6.0]
    assert [e[0][0, 0] for _, e, _ in sch.table[(1, False)]] == [3.0, 5.0, 7.0]
    assert sch.find((0, False, 10), np.full((4, 4), 2.0), 1.0) is None  # dropped
    hit = sch.find((1, False, 10), np.full((4, 4), 5.0 + 1e-12), 1.0)
    assert hit is not None and hit[1][0, 0, 0] == 5.0
    assert sch.find((1, False, 10), np.full((4, 4), 5.0 + 1e-6), 1.0) is None  # beyond tol × scale
    assert sch.find((1, False, 11), np.full((4, 4), 5.0), 1.0) is None  # longer than every stored run
    assert sch.find((1, True, 10), np.full((4, 4), 5.0), 1.0) is None  # another edge type
    short = sch.find((1, False, 7), np.full((4, 4), 5.0), 1.0)  # a shorter run: the stored one's first 7 rows
    assert short is hit and sch.hits == 2


def test_schedules_never_store_at_zero_tolerance():
    sch = Schedules(0.0)
    sch.add((0, False, 10), _entry(1.0))
    assert sch.size == 0 and sch.find((0, False, 10), np.full((4, 4), 1.0), 1.0) is None


def test_schedules_per_key_drop_then_bound():
    """A key's oldest entry dropped past ``per_key`` is skipped when the byte bound later
    drops the oldest entries of all."""
    one = sum(a.nbytes for a in _entry(0.0))
    sch = Schedules(1e-9, per_key=2, max_bytes=4 * one)
    for key, value in ((0, 1.0), (0, 2.0), (0, 3.0), (1, 4.0), (1, 5.0), (1, 6.0), (2, 7.0)):
        sch.add((key, True, 10), _entry(value))
        assert sch.nbytes <= 4 * one
    kept = {k[0]: [e[0][0, 0] for _, e, _ in v] for k, v in sch.table.items()}
    assert kept == {0: [3.0], 1: [5.0, 6.0], 2: [7.0]}  # 1, 4: past per_key; 2: the oldest left, for the bound
    assert sch.size == 4 and sch.nbytes == 4 * one
