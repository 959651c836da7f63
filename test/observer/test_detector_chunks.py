"""The detector over a 10 min log fed in random chunks gives, bit for bit, what it gives over
the whole: the block statistics computed a window at a time, the steady blocks taken without
the run walk and the windows classified in batches must not see where a chunk ends."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.detection.detector import BatchDetector, detect
from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer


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
        out.append(
            int(rng.integers(1, 4) if kind == 0 else rng.integers(4, 400) if kind == 1 else rng.integers(400, 25_000))
        )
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


@pytest.mark.parametrize(("batch", "zeros"), [(5, False), (40, False), (40, True)])
def test_a_window_that_grows_within_a_batch_is_classified_as_alone(batch, zeros):
    """When the period estimate doubles, a block's window reaches further back than the first
    window of its batch: the batch must classify it exactly as a batch of its own would
    (CI found it: a live observer on a noisy poles estimate raised ZeroDivisionError). A batch
    of 40 takes the numpy path (``window_columns``), and with signed zeros among the block
    extremes the Python one again."""
    from drillstring_observer.core.detection.config import DetectorConfig, TimeConstants
    from drillstring_observer.core.detection.window import Block, Classifier

    cfg = DetectorConfig()
    grow = 32 if batch < 32 else 42  # early in a batch: blocks 30-34 (of 5), 40-79 (of 40)
    speeds = (np.random.default_rng(3).random((2 * batch if batch > 30 else 60, 10)) * 4).tolist()
    if zeros:
        for k in range(0, len(speeds), 7):
            speeds[k][k % 10] = -0.0 if k % 2 else 0.0  # a block minimum of either sign

    def blocks():
        for k, b in enumerate(speeds):
            blk = Block(k * 10**8, (k + 1) * 10**8)
            blk.count = len(b)
            blk.add(b, [2.0] * blk.count, [])
            blk.bmin, blk.bmax = min(b), max(b)
            wb = 4 if k < grow else 16  # the window grows fourfold
            yield blk, TimeConstants(10**8, wb, 8, 2 * 10**8, 0, 10**7, 10**7, 3)

    alone, batched = Classifier(cfg), Classifier(cfg)
    for (blk, tc), (blk2, _) in zip(blocks(), blocks()):
        alone.push(blk, tc, 1.0, True)
        alone.classify()
        batched.push(blk2, tc, 1.0, True)
        if len(batched.todo) == batch:
            batched.classify()
    batched.classify()
    assert [s.__dict__ for s in batched.stats] == [s.__dict__ for s in alone.stats]
    assert batched.events == alone.events
