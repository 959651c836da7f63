from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory, true_stick_phases

from drillstring_observer.core.detection.detector import BatchDetector, DetectorConfig, StreamingDetector, detect
from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_sim.errors import ParameterError


def estimated(traj):
    p = traj.scenario.parameters
    d = design_observer(p, "kalman")
    return run(d, p, stamps(traj), traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])).z[
        :, 2
    ]


def overlap(a, b):
    return a[0] < b[1] and a[1] > b[0]


@pytest.mark.parametrize("scenario", ["voltage-step", "perturbed-wob", "damping"])
def test_stick_phases_match_the_truth(scenario):
    traj = trajectory(scenario, rate=100.0, noise=True)
    res = detect(stamps(traj), estimated(traj), traj.surface_speed)
    truth = true_stick_phases(traj)
    det = [p for p in res.phases if p[0] >= 5.0]
    assert len(truth) > 5
    matched = [t for t in truth if any(overlap(t, d) for d in res.phases)]
    assert len(matched) / len(truth) >= 0.95
    false = [d for d in det if not any(overlap(t, d) for t in true_stick_phases(traj, after=0.0))]
    assert len(false) <= 0.05 * len(det)
    for t in matched:
        onset = min((d[0] - t[0] for d in res.phases if overlap(t, d)), key=abs)
        assert onset <= 0.5


def test_voltage_step_keeps_its_class_and_reports_the_drop_and_wob_step_clears():
    """At 200 V the bit still stops every 3.4 s: it stays severe (full stick-slip); the drop
    shows in the SSI and the stuck share, not as a change of class (issue 12)."""
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    res = detect(stamps(traj), estimated(traj), traj.surface_speed)
    assert [e.severity for e in res.events] == ["severe"]
    before = [s for s in res.stats if 12.0 < s.time < 20.0]
    after = [s for s in res.stats if s.time > 40.0]
    assert np.mean([s.ssi for s in after]) < np.mean([s.ssi for s in before])
    assert np.mean([s.stick_fraction for s in after]) < np.mean([s.stick_fraction for s in before])
    traj = trajectory("wob-step", rate=100.0, noise=True)
    res = detect(stamps(traj), estimated(traj), traj.surface_speed)
    assert res.events[-1].kind == "clear" and res.events[-1].time > 20.0
    assert not [p for p in res.phases if p[0] > res.events[-1].time]
    assert not [p for p in res.phases if p[0] > 30.0]


def test_streaming_and_batch_detector_agree():
    traj = trajectory("perturbed-wob", rate=100.0, noise=True)
    t, b = stamps(traj), estimated(traj)
    t = t.copy()
    t[2000:] += 1_000_000_000  # a gap that resets the detector
    batch = detect(t, b, traj.surface_speed)
    sd = StreamingDetector()
    for ti, bi, si in zip(t, b, traj.surface_speed):
        sd.step(int(ti), float(bi), float(si))
    sd.finish()
    assert sd.phases == batch.phases and sd.cycles == batch.cycles
    assert sd.events == batch.events and sd.stats == batch.stats


@pytest.mark.parametrize("sizes", [[1], [3, 50, 1], [997], [12_345]])
def test_chunked_batch_detector_equals_streaming(sizes):
    """A long log goes through the detector in chunks: any cut (in a block, in a stick
    phase, on a gap or a jump back) gives what the streaming detector gives."""
    traj = trajectory("perturbed-wob", rate=100.0, noise=True)
    t, b = stamps(traj).copy(), estimated(traj).copy()
    t[2000:] += 1_500_000_000  # a gap
    t[5000] = t[4999]  # a duplicate stamp
    t[5100] = t[5099] - 3_000_000  # out of order
    t[9000:] -= 30_000_000_000  # the log loops back
    b[7000:7040] = np.nan
    sd = StreamingDetector()
    for ti, bi, si in zip(t, b, traj.surface_speed):
        sd.step(int(ti), float(bi), float(si))
    sd.finish()
    n = t.size if sizes != [1] else 3000
    bd, lo, k, stuck = BatchDetector(), 0, 0, []
    while lo < n:
        hi = min(n, lo + sizes[k % len(sizes)])
        stuck.append(bd.feed(t[lo:hi], b[lo:hi], traj.surface_speed[lo:hi]))
        lo, k = hi, k + 1
    res = bd.finish(np.concatenate(stuck))
    if n < t.size:
        sd = StreamingDetector()
        for ti, bi, si in zip(t[:n], b[:n], traj.surface_speed[:n]):
            sd.step(int(ti), float(bi), float(si))
        sd.finish()
    assert res.phases == sd.phases and res.cycles == sd.cycles
    assert res.events == sd.events and res.stats == sd.stats
    whole = detect(t[:n], b[:n], traj.surface_speed[:n])
    assert np.array_equal(res.stuck, whole.stuck) and len(res.phases) > (3 if n < t.size else 10)


@pytest.mark.parametrize("settle", [0.0, 2.0, 5.0])
def test_settle_is_the_same_in_both_faces_and_skips_the_start(settle):
    """No sample of the first `settle` seconds of a stream, or after a gap, is used."""
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    t, b = stamps(traj).copy(), estimated(traj)
    t[3000:] += 2_000_000_000  # a gap: the detector restarts and settles again
    t[3100:] += 2_000_000_000  # another, inside the second settling time
    cfg = DetectorConfig(settle=settle)
    batch = detect(t, b, traj.surface_speed, cfg)
    sd = StreamingDetector(cfg)
    for ti, bi, si in zip(t, b, traj.surface_speed):
        sd.step(int(ti), float(bi), float(si))
    sd.finish()
    assert sd.phases == batch.phases and sd.cycles == batch.cycles
    assert sd.events == batch.events and sd.stats == batch.stats
    starts = [t[0], t[3000], t[3100]]
    for a, _z in batch.phases:
        assert not any(s0 * 1e-9 <= a < s0 * 1e-9 + settle for s0 in starts), (a, settle)
    assert batch.events and batch.events[0].time >= t[0] * 1e-9 + settle


def test_cycles_have_the_limit_cycle_period():
    traj = trajectory("voltage-step", rate=100.0)
    res = detect(stamps(traj), traj.truth.bit_speed, traj.surface_speed)
    early = [c.period for c in res.cycles if 6.0 < c.start < 18.0]
    assert 3.0 < np.mean(early) < 4.5 and max(c.max_bit_speed for c in res.cycles) > 8.0
    late = [c.period for c in res.cycles if c.start > 30.0]
    assert 3.2 < np.mean(late) < 3.6  # 200 V: 3.41 s


def test_no_stick_slip_without_rotation():
    t = np.arange(0, 60_000_000_000, 10_000_000, dtype=np.int64)
    res = detect(t, np.zeros(t.size), np.zeros(t.size))
    assert res.events == [] and all(s.severity == "none" for s in res.stats)


def test_bad_config():
    with pytest.raises(ParameterError, match="enter_fraction must be < exit_fraction"):
        DetectorConfig(enter_fraction=0.3, exit_fraction=0.2)


def test_metrics_are_the_definitions():
    from drillstring_observer.core.detection.metrics import dominant_period, ssi, stick_fraction

    assert ssi(8.0, 0.0, 4.0, 0.05) == 1.0  # (max − min)/(2·mean): the bit stops
    assert ssi(1.0, 0.0, 0.0, 0.05) == 10.0  # the mean is floored
    assert stick_fraction(2, 8) == 0.25
    assert dominant_period([1.0, 4.0, 8.0]) == 3.5 and np.isnan(dominant_period([1.0, 2.0]))


def test_reported_values_are_the_record_fields():
    import dataclasses

    from drillstring_observer.core.detection.detector import Event, WindowStats, report_fields, report_values

    traj = trajectory("voltage-step", rate=100.0)
    res = detect(stamps(traj), traj.truth.bit_speed, traj.surface_speed)
    assert res.events and res.stats
    for kind, record in ((Event, res.events[0]), (WindowStats, res.stats[-1])):
        names = report_fields(kind)
        assert names == tuple(f.name for f in dataclasses.fields(kind)) == report_fields(record)
        values = report_values(record)
        assert tuple(values) == names and kind(**values) == record
