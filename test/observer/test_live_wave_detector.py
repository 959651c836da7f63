"""The live chain's stick-slip detector on a long string (``core.live.LiveChain`` with the rig's geometry): it runs
on the wave relation's estimate, stamped with the samples' own stamps and its stated lag (≥ τ) late, and finds the
stick phases of a simulated 3 km string that the lumped (two-inertia) estimate does not; without a geometry, or on a
short string, it stays on the lumped estimate (as before).

The figures are against the simulator's true stuck flags after the start-up (the bit's first breakaway from rest,
plus a second) up to 3 s before the end (the last lag of samples has no wave estimate yet): ``recall`` the share of
the truly stuck samples inside a stick phase the live detector found, ``precision`` the share of the samples inside
its phases where the bit was truly stuck, ``phase_precision`` the share of its phases that overlap a true one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_observer.core.estimation import Variant
from drillstring_observer.core.live import LiveChain, LiveConfig, LiveSample
from drillstring_observer.core.wave import WaveString, choose_estimator
from drillstring_sim.core.distributed import rig_geometry, simulate_string, string_preset
from drillstring_sim.core.params import from_geometry

DURATION = 60.0  # s of the string-3km preset (stick-slip every ~10.7 s, the bit stuck about half the time)


@pytest.fixture(scope="module")
def log3km():
    scn = string_preset("string-3km").replace(duration=DURATION)
    return scn, simulate_string(scn)


def run_chain(scn, log, geometry):
    """The live chain fed the log sample by sample (torque variant); (chain, the wave rows it handed out)."""
    chain = LiveChain(from_geometry(scn.geometry), LiveConfig(variant=Variant.TORQUE), geometry)
    rows = []
    for k in range(log.t.size):
        speed, torque = float(log.surface_speed_measured[k]), float(log.drive_torque_measured[k])
        chain.step(LiveSample(int(round(log.t[k] * 1e9)), torque, (speed,), math.nan, speed))
        rows.extend(chain.input.rows)
    return chain, rows


def true_phases(t, stuck):
    edges = np.diff(np.r_[0, stuck.astype(int), 0])
    return list(zip(t[np.flatnonzero(edges == 1)], t[np.flatnonzero(edges == -1) - 1]))


def figures(log, phases) -> dict:
    """The module docstring's figures of the detector's stick phases (start, end) [s]."""
    t = log.t
    start = t[np.argmax(~log.stuck)]  # the first breakaway from rest: the start-up is over
    window = (t >= start + 1.0) & (t <= t[-1] - 3.0)
    marked = np.zeros(t.size, bool)
    for a, b in phases:
        marked |= (t >= a) & (t <= b)
    truly, found = log.stuck[window], marked[window]
    truth = true_phases(t, log.stuck)
    after = [(a, b) for a, b in phases if a >= start]
    real = [any(a <= d and c <= b for c, d in truth) for a, b in after]
    return {
        "recall": float(found[truly].mean()),
        "precision": float(truly[found].mean()) if found.any() else math.nan,
        "phases": len(after),
        "true_phases": sum(1 for a, b in truth if a >= start),
        "phase_precision": float(np.mean(real)) if real else math.nan,
    }


def test_the_live_detector_runs_on_the_wave_estimate_of_a_long_string(log3km):
    scn, log = log3km
    assert choose_estimator(scn.geometry).kind == "wave"
    wave, rows = run_chain(scn, log, scn.geometry)
    lumped, _ = run_chain(scn, log, None)
    tau = WaveString.from_geometry(scn.geometry).total_travel_time
    assert wave.input.kind == "wave" and "τ" in wave.input.why
    assert lumped.input.kind == "lumped" and lumped.input.lag == 0.0
    assert wave.input.lag >= tau  # an exact estimate is at least τ late: so is the detector's input
    stamps = np.array([r.t_ns for r in rows])
    assert np.all(np.diff(stamps) > 0) and np.isin(stamps, np.round(log.t * 1e9).astype(np.int64)).all()
    assert wave.detector.t_prev is not None and wave.detector.t_prev * 1e-9 <= log.t[-1] - wave.input.lag
    on_wave = figures(log, wave.detector.result().phases)
    on_lumped = figures(log, lumped.detector.result().phases)
    print(f"lag {wave.input.lag:.2f} s (τ {tau:.2f} s); wave {on_wave}; lumped {on_lumped}")
    assert on_wave["recall"] >= 0.9 and on_wave["precision"] >= 0.9, on_wave
    assert on_wave["phase_precision"] == 1.0 and on_wave["phases"] == on_wave["true_phases"], on_wave
    assert on_lumped["recall"] < 0.9 and on_lumped["phase_precision"] < 0.8, on_lumped  # stops made up, stops missed
    assert all(e.time * 1e9 <= stamps[-1] for e in wave.detector.events)  # events at the wave estimate's times


def test_a_short_string_or_no_geometry_stays_on_the_lumped_estimate(log3km):
    """The chain's geometry only chooses the detector's input: a short string's (τ under 2 % of its period) keeps
    the lumped estimate, and every stop and event is the one without a geometry (the same log fed to both)."""
    scn, log = log3km
    short = rig_geometry(30.0)  # a 30 m string: the lumped model's own
    assert choose_estimator(short).kind == "lumped"
    found = {}
    for geometry in (None, short):
        chain, rows = run_chain(scn, log, geometry)
        assert chain.input.kind == "lumped" and chain.input.wave is None and chain.input.lag == 0.0 and not rows
        found[geometry is None] = (chain.detector.result().phases, chain.detector.events)
    assert found[True] == found[False]
