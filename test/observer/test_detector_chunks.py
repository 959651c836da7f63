"""The detector over a 10 min log fed in random chunks gives, bit for bit, what it gives over
the whole: the block statistics computed a window at a time, the steady blocks taken without
the run walk and the windows classified in batches must not see where a chunk ends."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.batch_observer import run
from drillstring_observer.core.design import design_observer
from drillstring_observer.core.detector import BatchDetector, detect


def _log():
    """10 min at 100 Hz of the voltage-step scenario, the bit speed estimated, with a gap that
    restarts the detector, a duplicate stamp, one out of order and a run of NaNs."""
    traj = trajectory("voltage-step", rate=100.0, noise=True, duration=600.0)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman")
    t = stamps(traj).copy()
    b = run(d, p, t, traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])).z[:, 2].copy()
    t[40_000:] += 2_000_000_000  # a gap: a new stream
    t[20_000] = t[19_999]  # a duplicate stamp
    t[30_000] = t[29_999] - 3_000_000  # out of order
    b[50_000:50_037] = np.nan
    return t, b, traj.surface_speed


def _sizes(rng: np.random.Generator, n: int) -> list[int]:
    """Chunk sizes summing to n: mostly small (a block cut anywhere), some single samples, some long."""
    out = []
    while sum(out) < n:
        kind = rng.integers(3)
        out.append(int(rng.integers(1, 4) if kind == 0 else rng.integers(4, 400) if kind == 1 else rng.integers(400, 25_000)))
    out[-1] -= sum(out) - n
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_chunks_give_the_whole_bit_for_bit(seed):
    t, b, s = _log()
    whole = detect(t, b, s)
    det, lo, stuck = BatchDetector(), 0, []
    for size in _sizes(np.random.default_rng(seed), t.size):
        stuck.append(det.feed(t[lo : lo + size], b[lo : lo + size], s[lo : lo + size]))
        lo += size
    res = det.finish(np.concatenate(stuck))
    assert len(whole.phases) > 50 and len(whole.stats) > 1000 and whole.events  # a log with something to find
    assert np.array_equal(res.stuck, whole.stuck)
    for name in ("phases", "cycles", "events", "stats"):  # pickled: every float bit for bit (NaN included)
        assert pickle.dumps(getattr(res, name)) == pickle.dumps(getattr(whole, name)), name
