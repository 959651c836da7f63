"""The logs rigs keep (issue 25): surface indicators from 1 Hz and slower logs, the string as it grows with depth.

The core on numbers (the string at depth, the attenuation, the windows, chunking), then simulated field wells
(the distributed string) kept as an EDR keeps them, and what the tool says of partial input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bags.edr_logs import Well, simulate, to_edr
from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
from drillstring_observer.core.detection.rig_state import ON_BOTTOM
from drillstring_observer.core.lowrate import (
    CLASSES,
    UNCLASSIFIED,
    IndicatorConfig,
    IndicatorStream,
    attenuation,
    string_at,
)
from drillstring_sim.core.distributed import analytic_frequencies, impedance, rig_geometry
from drillstring_sim.core.params import from_geometry

SEVERE, NONE = CLASSES.index("severe"), CLASSES.index("none")


def test_string_grows_with_depth_and_its_gain_has_both_limits():
    g = rig_geometry(3000.0)
    s = string_at(g)
    assert s.period_s == pytest.approx(2 * math.pi / analytic_frequencies(g, 1)[0])
    shallow, deep = string_at(g, 1200.0), string_at(g, 5200.0)
    assert shallow.pipe_length_m == pytest.approx(1000.0) and deep.pipe_length_m == pytest.approx(5000.0)
    assert shallow.period_s < s.period_s < deep.period_s and shallow.stiffness > s.stiffness > deep.stiffness
    # a short stiff string: the two-inertia model's 1/√(k·Jb); a long pipe over a light BHA: 1/Z
    short = string_at(rig_geometry(200.0))
    assert short.gain == pytest.approx(1 / math.sqrt(short.stiffness * short.bha_inertia), rel=0.03)
    light = string_at(rig_geometry(5000.0, collars=1.0))
    assert light.gain == pytest.approx(1 / impedance(rig_geometry(5000.0)), rel=0.01)
    assert string_at(g, 100.0).clipped  # shallower than the BHA: said, not hidden


def test_attenuation_of_an_average():
    assert attenuation(0.0, 5.0) == 1.0
    assert attenuation(1.0, 8.0) == pytest.approx(math.sin(math.pi / 8) / (math.pi / 8))
    assert attenuation(3.0, 4.3) < 0.5  # a 3 s average of a 1 km string's swing: a lower bound only
    assert math.isnan(attenuation(3.0, math.nan))


def _sine_log(rate: float, duration: float, period: float, mean: float, dT: float, dS: float = 0.0):
    t = np.arange(0.0, duration, 1.0 / rate)
    ph = 2 * math.pi * t / period
    cols = {
        "t_ns": np.round(t * 1e9).astype(np.int64),
        "surface_speed": mean + 0.5 * dS * np.sin(ph),
        "surface_torque": 8000.0 + 0.5 * dT * np.sin(ph + 0.3),
    }
    return cols, np.full(t.size, ON_BOTTOM, np.int8)


def test_bit_ssi_of_a_linear_swing_and_any_chunking_gives_the_same_windows():
    g = rig_geometry(3000.0)
    s = string_at(g)
    dT = 2 * 0.4 * 2.0 / s.gain  # a surface torque swing that means a bit SSI of 0.4 at 2 rad/s
    cols, states = _sine_log(10.0, 400.0, s.period_s, 2.0, dT)
    rows = []
    for size in (7, 1000, 4000):
        st = IndicatorStream(IndicatorConfig(), g, 0.1, {"surface_torque", "weight_on_bit"})
        for lo in range(0, states.size, size):
            st.feed({k: v[lo : lo + size] for k, v in cols.items()}, states[lo : lo + size])
        st.finish()
        rows.append(st.all_rows())
    for other in rows[1:]:
        for k, v in vars(rows[0]).items():
            np.testing.assert_array_equal(v, getattr(other, k), err_msg=k)
    r = rows[0]
    assert np.nanmedian(r.bit_ssi) == pytest.approx(0.4, rel=0.02)
    assert set(r.cls[r.on_bottom]) == {CLASSES.index("none")}  # 0.4 < mild 0.5
    assert np.nanmedian(r.resolved_period_s) == pytest.approx(s.period_s, rel=0.05)  # 10 Hz resolves it


@pytest.fixture(scope="module")
def well():
    """3 km of pipe: stick-slip at 2 rad/s, smooth drilling after the step to 6 rad/s at 90 s."""
    w = Well("test-3km", 3000.0, ((0.0, 2.0), (90.0, 6.0)), duration=170.0)
    return w, simulate(w)


def _analyze(edr, w, **ind):
    cfg = AnalysisConfig(geometry=w.geometry)
    indicators = dataclasses.replace(cfg.indicators, torque_average_s=edr.average, speed_average_s=edr.average, **ind)
    cfg = dataclasses.replace(cfg, indicators=indicators)
    return analyze(edr.signals(), from_geometry(w.geometry), cfg)


@pytest.mark.parametrize("kind", ["raw-1hz", "mma-3s"])
def test_a_field_well_at_1_hz_and_every_3_s(well, kind):
    w, log = well
    res = _analyze(to_edr(log, kind, w.depth), w)
    s = res.summary
    assert not s.observer.estimated and "too slow for the wave relation" in s.observer.reason  # 8 samples a period
    rows, ind = res.indicators, s.indicators
    t_mid = 0.5 * (rows.start_ns + rows.end_ns) * 1e-9
    stick = rows.on_bottom & (t_mid > 20) & (rows.end_ns * 1e-9 < 90)  # the bit stops every cycle here
    smooth = rows.on_bottom & (rows.start_ns * 1e-9 > 120)
    assert stick.sum() >= 2 and np.all(rows.cls[stick] == SEVERE)
    assert smooth.sum() >= 1 and np.all(rows.cls[smooth] == NONE)
    assert ind.on_bottom_from == "wob" and ind.episodes and ind.episodes[0].severity == "severe"
    assert ind.depth_ranges and ind.depth_ranges[0].from_m == pytest.approx(w.depth)
    assert ind.cannot == []  # torque, rpm, WOB, depths and the geometry: everything could be computed


def test_a_3_s_average_of_a_short_period_is_a_lower_bound(well):
    w, log = well
    short = dataclasses.replace(w, length=700.0)  # a 0.9 km string's 3.6 s period under a 3 s average
    res = _analyze(to_edr(log, "avg-3s", short.depth), short)
    assert res.indicators.lower_bound[res.indicators.on_bottom].all()
    assert any("lower bound" in why for why in res.summary.indicators.cannot)


def test_partial_logs_say_what_they_cannot_give(well):
    w, log = well
    edr = to_edr(log, "raw-1hz", w.depth)
    # rpm only: no torque spread, no bit SSI, no class: none invented
    sig = Signals(t_ns=np.round(edr.t * 1e9).astype(np.int64), surface_speed=edr.rpm, weight_on_bit=edr.wob)
    res = analyze(sig, from_geometry(w.geometry), AnalysisConfig(geometry=w.geometry))
    ind = res.summary.indicators
    assert ind.bit_ssi_median is None and ind.tsi_median is None and ind.rpm_spread_median is not None
    assert set(res.indicators.cls) == {UNCLASSIFIED}
    assert any("no surface torque" in why for why in ind.cannot) and any("no bit depth" in why for why in ind.cannot)
    # no geometry: the spreads, no bit SSI
    sig = Signals(t_ns=np.round(edr.t * 1e9).astype(np.int64), surface_speed=edr.rpm, surface_torque=edr.torque)
    ind = analyze(sig, from_geometry(w.geometry), AnalysisConfig()).summary.indicators
    assert ind.bit_ssi_median is None and ind.tsi_median > 0 and ind.on_bottom_from == "rotating"
    assert any("no string geometry" in why for why in ind.cannot) and any("no WOB" in why for why in ind.cannot)


def test_tripping_and_a_stopped_rig_are_not_counted(well):
    w, log = well
    edr = to_edr(log, "raw-1hz", w.depth)
    n = edr.t.size
    bit = np.full(n, w.depth)
    bit[120:] = w.depth - 0.5 * (edr.t[120:] - edr.t[120])  # pulling out of hole from 120 s
    rpm = edr.rpm.copy()
    rpm[40:60] = 0.0  # the top drive stopped for a connection
    res = _analyze(dataclasses.replace(edr, bit_depth=bit, hole_depth=np.full(n, w.depth), rpm=rpm), w)
    rows = res.indicators
    mid = 0.5 * (rows.start_ns + rows.end_ns) * 1e-9
    assert not rows.on_bottom[mid > 130].any() and rows.tripping[mid > 130].all()  # the bit went up
    assert res.summary.indicators.tripping_windows == int(rows.tripping.sum()) > 0
    stopped = (rows.start_ns * 1e-9 >= 40) & (rows.end_ns * 1e-9 <= 60)
    assert not rows.on_bottom[stopped].any()
    by = res.summary.rig_states.time_by_state_s
    assert by["not rotating"] + by["stalled"] > 10  # the torque held with the rpm at 0: stalled


def test_a_downhole_tools_ssi_beside_the_estimate(well):
    w, log = well
    edr = to_edr(log, "mma-3s", w.depth, downhole=True)
    res = analyze(edr.signals(), from_geometry(w.geometry), AnalysisConfig(geometry=w.geometry))
    m = res.summary.indicators.measured
    assert m is not None and m["windows"] >= 5 and m["class_agreement"] >= 0.8
    assert np.isfinite(res.indicators.measured_ssi[res.indicators.on_bottom]).all()


@pytest.mark.parametrize("n", [0, 1, 2, 3, 50])
def test_a_log_of_a_few_samples_on_a_long_string(n):
    """A few samples (a log cut short) give an answer, not a traceback: the wave relation's kernel is longer than
    the log (it was numpy's "same" length before), and the indicators have no whole window."""
    g = rig_geometry(3000.0)
    t = np.arange(n) * 10_000_000
    sig = Signals(t_ns=t, surface_speed=np.full(n, 2.0), surface_torque=np.full(n, 8000.0))
    res = analyze(sig, from_geometry(g), AnalysisConfig(geometry=g))
    assert res.summary.samples == n
    ind = res.summary.indicators
    assert ind is None or ind.windows == 0


def test_the_operators_3_s_window_is_available_and_said_to_be_a_lower_bound(well):
    w, log = well
    res = _analyze(to_edr(log, "raw-1hz", w.depth), w, window_s=3.0)
    ind, rows = res.summary.indicators, res.indicators
    assert ind.window_s == 3.0 and rows.lower_bound[np.isfinite(rows.bit_ssi)].all()
    assert any("shorter than the string's first-mode period" in why for why in ind.cannot)


def test_a_log_slower_than_0_2_hz_gets_no_indicators_and_says_why(well):
    w, log = well
    i = np.arange(0, log.t.size, 1000)  # one sample every 10 s
    sig = Signals(
        t_ns=np.round(log.t[i] * 1e9).astype(np.int64),
        surface_speed=log.surface_speed_measured[i],
        surface_torque=log.drive_torque_measured[i],
    )
    res = analyze(sig, from_geometry(w.geometry), AnalysisConfig(geometry=w.geometry))
    ind = res.summary.indicators
    assert res.indicators is None and ind.windows == 0 and ind.lower_bound_windows == 0 and ind.depth_ranges == []
    assert "slower than 0.2 Hz" in ind.cannot[0] and not res.summary.observer.estimated
