"""Stick-slip detection on any rig's time scale, with the same defaults (issue 12).

A lab rig (0.40 s period, measured bit speed with ±4 rpm noise and single-sample spikes, 1 kHz),
the paper's four field scenarios (3.4-3.9 s, Kalman estimate from noisy surface signals, 100 Hz)
and a deep well (12 s, estimate, 100 Hz): every true stick phase found, none invented, the
period to 5 %; the class follows a change of the signal within three periods.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import NOISE, stamps, trajectory

from drillstring_observer.core.detection.detector import DetectorConfig, detect
from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_sim.core.scenarios import preset, simulate

RPM = 2 * np.pi / 60


def estimated(traj):
    p = traj.scenario.parameters
    d = design_observer(p, "kalman")
    return run(d, p, stamps(traj), traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])).z[
        :, 2
    ]


def measured(traj, seed=3, noise_rpm=4.0, spikes=0.002):
    """A downhole or lab sensor: ±4 rpm of noise and single-sample spikes of 20-80 rpm."""
    rng = np.random.default_rng(seed)
    b = traj.truth.bit_speed + rng.normal(0.0, noise_rpm * RPM, traj.t.size)
    hit = rng.random(traj.t.size) < spikes
    b[hit] += rng.choice([-1.0, 1.0], hit.sum()) * rng.uniform(20.0, 80.0, hit.sum()) * RPM
    return b


def true_phases(traj, after):
    """Runs of the simulator's own stuck state (the bit at rest), starting after ``after``."""
    st, t = traj.truth.stuck, traj.t
    on = np.flatnonzero(st & ~np.r_[False, st[:-1]])
    off = np.flatnonzero(~st & np.r_[False, st[:-1]])
    out = []
    for a in on:
        j = np.searchsorted(off, a)
        b = off[j] if j < off.size else t.size - 1
        if t[a] >= after:
            out.append((float(t[a]), float(t[b])))
    return out


def overlap(a, b):
    return a[0] < b[1] and a[1] > b[0]


CASES = {
    "lab-rig": (1000.0, "measured", 1.0),
    "voltage-step": (100.0, "estimate", 5.0),
    "wob-step": (100.0, "estimate", 5.0),
    "damping": (100.0, "estimate", 5.0),
    "perturbed-wob": (100.0, "estimate", 5.0),
    "deep-well": (100.0, "estimate", 30.0),
}


def signal(name):
    rate, source, after = CASES[name]
    traj = trajectory(name, rate=rate, noise=source == "estimate")
    return traj, (measured(traj) if source == "measured" else estimated(traj)), after


@pytest.mark.parametrize("name", list(CASES))
def test_same_defaults_on_every_scale(name):
    traj, bit, after = signal(name)
    res = detect(stamps(traj), bit, traj.surface_speed)
    truth = true_phases(traj, after)
    det = [p for p in res.phases if p[0] >= after]
    assert len(truth) >= 5
    recall = sum(any(overlap(t, d) for d in det) for t in truth) / len(truth)
    false = sum(not any(overlap(d, t) for t in true_phases(traj, 0.0)) for d in det) / max(len(det), 1)
    true_period = np.median(np.diff([a for a, _ in truth]))
    period = np.median([c.period for c in res.cycles if c.start >= after])
    assert recall >= 0.95 and false <= 0.05, (recall, false)
    assert abs(period / true_period - 1.0) <= 0.05, (period, true_period)
    assert res.events and res.events[0].severity in ("mild", "severe")


def test_spikes_and_noise_neither_make_nor_break_stick_phases():
    traj = trajectory("lab-rig", rate=1000.0)
    clean = detect(stamps(traj), traj.truth.bit_speed, traj.surface_speed).phases
    noisy = detect(stamps(traj), measured(traj), traj.surface_speed).phases
    assert len(noisy) == len(clean) > 100
    assert all(overlap(a, b) for a, b in zip(clean, noisy))


def test_the_wind_up_from_rest_is_not_stick_slip():
    """From rest the string winds up for seconds with the bit stuck: no event until the bit
    has turned and oscillated, and the first event has seen the bit spin faster than the top."""
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    res = detect(stamps(traj), estimated(traj), traj.surface_speed)
    first_slip = traj.t[np.argmax(traj.truth.bit_speed > 1.0)]
    assert res.events[0].time > first_slip + 3.0
    assert res.events[0].max_bit_speed > 1.5 * np.mean(traj.surface_speed[traj.t > 10])
    assert all(a > first_slip for a, _ in res.phases)


def one_period_ssi(traj, period):
    """The true bit speed's SSI over the last period, at every sample (the signal's own class)."""
    n = int(round(period / (traj.t[1] - traj.t[0])))
    w = np.lib.stride_tricks.sliding_window_view(traj.truth.bit_speed, n)
    ssi = (w.max(axis=1) - w.min(axis=1)) / (2 * np.maximum(w.mean(axis=1), 0.02))
    return traj.t[n - 1 :], ssi


@pytest.mark.parametrize("name,change", [("wob-step", None), ("voltage-step 250 V", 30.0), ("lab-rig 30 V", 20.0)])
def test_class_follows_the_signal_within_three_periods(name, change):
    """After the WOB drop (or a voltage set to 250 V at run time): the change of class and the
    clear come within 3 periods of the same change in the true bit speed."""
    if name == "wob-step":
        traj, bit = trajectory("wob-step", rate=100.0, noise=True), None
    elif name.startswith("voltage"):
        sc = dataclasses.replace(
            preset("voltage-step"), voltage=((0.0, 125.0), (change, 250.0)), duration=90.0, noise=NOISE
        )
        traj = simulate(sc, rate=100.0)
    else:
        sc = dataclasses.replace(preset("lab-rig"), voltage=((0.0, 20.0), (change, 30.0)), duration=30.0)
        traj = simulate(sc, rate=1000.0)
    bit = measured(traj) if name.startswith("lab") else estimated(traj)
    res = detect(stamps(traj), bit, traj.surface_speed)
    period = np.median([c.period for c in res.cycles])
    t, ssi = one_period_ssi(traj, period)
    late = t > (change or 20.0)
    stops = traj.t[(traj.truth.stuck) & (traj.t > (change or 20.0))]
    last_stop = stops.max() if stops.size else (change or 20.0)
    below = t[late & (ssi < 0.5)]
    quiet = below.min() if below.size else None
    leave = next(e for e in res.events if e.time > (change or 20.0) and e.severity != "severe")
    clear = next(e for e in res.events if e.kind == "clear")
    assert leave.time - last_stop <= 3 * period, (leave, last_stop, period)
    assert quiet is not None and clear.time - quiet <= 3 * period, (clear, quiet, period)
    assert clear is res.events[-1]


def test_every_time_constant_can_be_set():
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    cfg = DetectorConfig(period=3.5, window=7.0, dwell=1.0, min_stick=0.3, min_slip=0.3, settle=4.0)
    res = detect(stamps(traj), estimated(traj), traj.surface_speed, cfg)
    assert all(b - a >= 0.3 - 0.011 for a, b in res.phases)
    assert all(s.period == 3.5 for s in res.stats)
    assert res.events[0].time >= 4.0
